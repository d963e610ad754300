//! The Arduino core compiled into an archive once per core, compiler and flags, and cached
//! (~/.cache/armgen-hil, or $ARMGEN_HIL_CACHE): the sketch links against it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::{run, tool_error, ARDUINO, CXX_FLAGS, C_FLAGS, TARGET};
use crate::Error;

/// FNV-1a, for cache keys (stable across runs and Rust versions).
fn fnv(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The cache of compiled Arduino cores: $ARMGEN_HIL_CACHE, else ~/.cache/armgen-hil.
pub fn cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("ARMGEN_HIL_CACHE") {
        return PathBuf::from(d);
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("armgen-hil")
}

/// The core's sources (.c, .cpp, .S), sorted.
fn core_sources(core: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut sources: Vec<PathBuf> = std::fs::read_dir(core)
        .map_err(|e| Error::input(format!("armgen-hil: {}: {e}", core.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("c" | "cpp" | "S")
            )
        })
        .collect();
    sources.sort();
    Ok(sources)
}

/// The cache key of a compiled core: the compiler's version, the sources' names and sizes,
/// and the flags.
fn core_key(sources: &[PathBuf]) -> Result<u64, Error> {
    let version = run(
        Command::new("avr-gcc").arg("--version"),
        "avr-gcc --version",
    )?;
    let mut listing = String::new();
    for s in sources {
        let len = std::fs::metadata(s).map(|m| m.len()).unwrap_or(0);
        let _ = writeln!(listing, "{} {len}", s.display());
    }
    let flags = [TARGET, C_FLAGS, CXX_FLAGS].concat().join(" ");
    Ok(fnv(&[
        version.as_bytes(),
        listing.as_bytes(),
        flags.as_bytes(),
    ]))
}

/// Compiles one source of the core (C, C++ or assembly, by its extension) into `object`.
fn compile(source: &Path, object: &Path, includes: &[String]) -> Result<(), Error> {
    let mut c = match source.extension().and_then(|e| e.to_str()) {
        Some("cpp") => {
            let mut c = Command::new("avr-g++");
            c.arg("-c").args(CXX_FLAGS);
            c
        }
        Some("S") => {
            let mut c = Command::new("avr-gcc");
            c.args(["-c", "-g", "-x", "assembler-with-cpp", "-flto"]);
            c
        }
        _ => {
            let mut c = Command::new("avr-gcc");
            c.arg("-c").args(C_FLAGS);
            c
        }
    };
    c.args(TARGET)
        .args(includes)
        .arg(source)
        .arg("-o")
        .arg(object);
    run(
        &mut c,
        &format!("compiling the Arduino core's {}", source.display()),
    )
    .map(|_| ())
}

/// Compiles every source into `dir`, two compilers at a time (the machine's cores; the core
/// has about 20 files), and archives the objects as `dir/core.a`.
fn build_core(sources: &[PathBuf], dir: &Path) -> Result<(), Error> {
    let core = Path::new(ARDUINO).join("cores/arduino");
    let variant = Path::new(ARDUINO).join("variants/standard");
    let includes = [
        format!("-I{}", core.display()),
        format!("-I{}", variant.display()),
    ];
    let objects: Vec<PathBuf> = sources
        .iter()
        .map(|s| dir.join(format!("{}.o", s.file_name().unwrap().to_string_lossy())))
        .collect();
    let pairs: Vec<(&PathBuf, &PathBuf)> = sources.iter().zip(&objects).collect();
    let (a, b) = pairs.split_at(pairs.len() / 2);
    std::thread::scope(|s| -> Result<(), Error> {
        let h = s.spawn(|| {
            a.iter()
                .try_for_each(|(src, obj)| compile(src, obj, &includes))
        });
        b.iter()
            .try_for_each(|(src, obj)| compile(src, obj, &includes))?;
        h.join().expect("a compile thread")
    })?;
    run(
        Command::new("avr-gcc-ar")
            .arg("rcs")
            .arg(dir.join("core.a"))
            .args(&objects),
        "archiving the Arduino core",
    )
    .map(|_| ())
}

/// The Arduino core compiled into an archive, once per core, compiler and flags (cached).
pub(super) fn core_archive(cache: &Path) -> Result<PathBuf, Error> {
    let core = Path::new(ARDUINO).join("cores/arduino");
    if !core.join("Arduino.h").exists() {
        return Err(tool_error(&format!(
            "the Arduino core is not at {}",
            core.display()
        )));
    }
    let sources = core_sources(&core)?;
    let key = core_key(&sources)?;
    let dir = cache.join(format!("core-{key:016x}"));
    let archive = dir.join("core.a");
    if archive.exists() {
        return Ok(archive);
    }
    // Built in a private temporary folder beside it, then renamed into place: concurrent
    // runs never see half an archive (the loser of a race keeps the winner's, and its own
    // folder is removed when dropped).
    let io = |e: std::io::Error| Error::input(format!("armgen-hil: {}: {e}", cache.display()));
    std::fs::create_dir_all(cache).map_err(io)?;
    let tmp = tempfile::Builder::new()
        .prefix(&format!("core-{key:016x}.tmp"))
        .tempdir_in(cache)
        .map_err(io)?;
    build_core(&sources, tmp.path())?;
    if std::fs::rename(tmp.path(), &dir).is_ok() {
        let _ = tmp.keep();
    }
    if archive.exists() {
        Ok(archive)
    } else {
        Err(Error::input(format!(
            "armgen-hil: cannot put the compiled Arduino core at {}",
            dir.display()
        )))
    }
}
