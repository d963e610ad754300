//! Building the firmware: the Arduino sketch (by default the example sketch of
//! generated/c/sofyan3dof/, for the model's header), with the simulator's I/O in place of the
//! board's, compiled for the Uno exactly as tools/arduino-build/Makefile compiles a sketch:
//! Debian's Arduino core, the same avr-gcc flags, LTO, `-lm`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use arm_codegen::emit::c::{emit_functions, COptions};
use arm_codegen::emit::Precision;
use arm_codegen::Analysis;

use crate::Error;

/// The example sketch, its control loop and the simulator's I/O, as shipped.
pub const SKETCH: &str = include_str!("../../../generated/c/sofyan3dof/sofyan3dof.ino");
/// The control loop the sketch includes.
pub const LOOP: &str = include_str!("../../../generated/c/sofyan3dof/armgen_loop.h");
/// The I/O boundary for the simulator.
pub const HIL_IO: &str = include_str!("../firmware/armgen_hil_io.h");
/// The functions the sketch's header carries (those of generated/c/sofyan3dof/sofyan3dof.h).
pub const FUNCTIONS: &str = "gravity,mass_coriolis_gravity,forward_dynamics,inverse_kinematics,forward_kinematics,control_feedforward,control_tick,control_step";

/// The Uno's compiler flags: tools/arduino-build/Makefile's TARGET, C_FLAGS, CXX_FLAGS (with
/// its CXX_FIX) and LD_FLAGS (`makefile_flags_agree` in tests/hil.rs compares them).
pub const TARGET: &[&str] = &[
    "-mmcu=atmega328p",
    "-DF_CPU=16000000L",
    "-DARDUINO=10807",
    "-DARDUINO_AVR_UNO",
    "-DARDUINO_ARCH_AVR",
];
/// C flags of the core.
pub const C_FLAGS: &[&str] = &[
    "-g",
    "-Os",
    "-Wall",
    "-std=gnu11",
    "-ffunction-sections",
    "-fdata-sections",
    "-flto",
    "-fno-fat-lto-objects",
];
/// C++ flags of the core and the sketch.
pub const CXX_FLAGS: &[&str] = &[
    "-g",
    "-Os",
    "-Wall",
    "-std=gnu++11",
    "-fpermissive",
    "-fno-exceptions",
    "-ffunction-sections",
    "-fdata-sections",
    "-fno-threadsafe-statics",
    "-Wno-error=narrowing",
    "-flto",
    "-DDECIMAL_DIG=__DECIMAL_DIG__",
];
/// Link flags.
pub const LD_FLAGS: &[&str] = &[
    "-Os",
    "-g",
    "-flto",
    "-fuse-linker-plugin",
    "-Wl,--gc-sections",
    "-mmcu=atmega328p",
];

/// Where Debian's arduino-core-avr puts the core.
pub const ARDUINO: &str = "/usr/share/arduino/hardware/arduino/avr";

/// What the firmware runs (compile-time defines of armgen_loop.h).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Program {
    /// The waypoint task, with move and hold times (s).
    Waypoints { move_time: f64, hold_time: f64 },
    /// The step test of one joint (0-based).
    Step { joint: usize },
}

/// A built firmware.
#[derive(Clone, Debug)]
pub struct Firmware {
    /// The ELF.
    pub elf: PathBuf,
    /// Flash used: .text + .data (B).
    pub flash_bytes: u64,
    /// Static RAM: .data + .bss (B).
    pub ram_bytes: u64,
    /// Data-space address of `armgen_hil_q`.
    pub q_address: u32,
    /// Data-space address of `armgen_hil_tau`.
    pub tau_address: u32,
    /// Data-space address of `armgen_overruns` (uint16).
    pub overruns_address: u32,
}

fn tool_error(what: &str) -> Error {
    Error::input(format!(
        "armgen-hil: {what}: apt-get install gcc-avr avr-libc binutils-avr arduino-core-avr"
    ))
}

fn run(command: &mut Command, what: &str) -> Result<String, Error> {
    let program = command.get_program().to_string_lossy().into_owned();
    let out = command
        .output()
        .map_err(|e| tool_error(&format!("cannot run {program} ({e})")))?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    if !out.status.success() {
        return Err(Error::input(format!("armgen-hil: {what} failed:\n{text}")));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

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

/// The Arduino core compiled into an archive, once per core, compiler and flags (cached).
fn core_archive(cache: &Path) -> Result<PathBuf, Error> {
    let core = Path::new(ARDUINO).join("cores/arduino");
    let variant = Path::new(ARDUINO).join("variants/standard");
    if !core.join("Arduino.h").exists() {
        return Err(tool_error(&format!(
            "the Arduino core is not at {}",
            core.display()
        )));
    }
    let version = run(
        Command::new("avr-gcc").arg("--version"),
        "avr-gcc --version",
    )?;
    let mut sources: Vec<PathBuf> = std::fs::read_dir(&core)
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
    let mut listing = String::new();
    for s in &sources {
        let len = std::fs::metadata(s).map(|m| m.len()).unwrap_or(0);
        let _ = writeln!(listing, "{} {len}", s.display());
    }
    let flags = [TARGET, C_FLAGS, CXX_FLAGS].concat().join(" ");
    let key = fnv(&[version.as_bytes(), listing.as_bytes(), flags.as_bytes()]);
    let dir = cache.join(format!("core-{key:016x}"));
    let archive = dir.join("core.a");
    if archive.exists() {
        return Ok(archive);
    }
    // Built in a private folder, then renamed into place: concurrent runs never see half an
    // archive (the loser of a race keeps the winner's).
    static BUILDS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let tmp = cache.join(format!(
        "core-{key:016x}.tmp{}-{}",
        std::process::id(),
        BUILDS.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&tmp)
        .map_err(|e| Error::input(format!("armgen-hil: {}: {e}", tmp.display())))?;
    let includes = [
        format!("-I{}", core.display()),
        format!("-I{}", variant.display()),
    ];
    let objects: Vec<PathBuf> = sources
        .iter()
        .map(|s| tmp.join(format!("{}.o", s.file_name().unwrap().to_string_lossy())))
        .collect();
    let compile = |(source, object): (&PathBuf, &PathBuf)| -> Result<(), Error> {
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
            .args(&includes)
            .arg(source)
            .arg("-o")
            .arg(object);
        run(
            &mut c,
            &format!("compiling the Arduino core's {}", source.display()),
        )
        .map(|_| ())
    };
    // Two compilers at a time (the machine's cores); the core has about 20 files.
    let pairs: Vec<(&PathBuf, &PathBuf)> = sources.iter().zip(&objects).collect();
    let (a, b) = pairs.split_at(pairs.len() / 2);
    std::thread::scope(|s| -> Result<(), Error> {
        let h = s.spawn(|| a.iter().try_for_each(|&p| compile(p)));
        b.iter().try_for_each(|&p| compile(p))?;
        h.join().expect("a compile thread")
    })?;
    let tmp_archive = tmp.join("core.a");
    run(
        Command::new("avr-gcc-ar")
            .arg("rcs")
            .arg(&tmp_archive)
            .args(&objects),
        "archiving the Arduino core",
    )?;
    if std::fs::rename(&tmp, &dir).is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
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

/// The example sketch for the model `name`: the shipped text with the example's name
/// replaced (for sofyan3dof, the shipped sketch byte for byte).
pub fn sketch_for(name: &str) -> String {
    SKETCH
        .replace("sofyan3dof", name)
        .replace("SOFYAN3DOF", &name.to_uppercase())
}

/// The defines that select the program and the simulator's I/O, prepended to the sketch.
pub fn defines(program: Program) -> String {
    let mut d = String::from("#define ARMGEN_HIL 1\n");
    match program {
        Program::Waypoints {
            move_time,
            hold_time,
        } => {
            let _ = writeln!(d, "#define ARMGEN_MOVE_TIME {move_time:?}f");
            let _ = writeln!(d, "#define ARMGEN_HOLD_TIME {hold_time:?}f");
        }
        Program::Step { joint } => {
            let _ = writeln!(d, "#define ARMGEN_STEP_JOINT {}", joint + 1);
        }
    }
    d
}

/// Builds the firmware for `analysis` running `program` in `work` (a fresh folder).
/// `sketch`: a sketch folder of the user's (its .ino, named like the folder, and the headers
/// it includes); by default the example sketch with a header emitted from the model.
pub fn build(
    analysis: &Analysis,
    program: Program,
    sketch: Option<&Path>,
    work: &Path,
) -> Result<Firmware, Error> {
    let name = &analysis.model.name;
    let err =
        |p: &Path, e: std::io::Error| Error::input(format!("armgen-hil: {}: {e}", p.display()));
    std::fs::create_dir_all(work).map_err(|e| err(work, e))?;
    let write = |file: &str, text: &str| -> Result<(), Error> {
        let p = work.join(file);
        std::fs::write(&p, text).map_err(|e| err(&p, e))
    };
    let ino = match sketch {
        Some(dir) => {
            let folder = dir
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            let ino = dir.join(format!("{folder}.ino"));
            if !ino.is_file() {
                return Err(Error::input(format!(
                    "armgen-hil: --sketch {}: no {folder}.ino in it (an Arduino sketch folder holds a .ino named like the folder)",
                    dir.display()
                )));
            }
            std::fs::canonicalize(&ino).map_err(|e| err(&ino, e))?
        }
        None => {
            let functions: Vec<String> = FUNCTIONS.split(',').map(String::from).collect();
            let header = emit_functions(
                analysis,
                &COptions {
                    precision: Precision::F32,
                },
                Some(&functions),
            )
            .map_err(|e| Error::input(format!("armgen-hil: {e}")))?;
            write(&format!("{name}.h"), &header)?;
            write("armgen_loop.h", LOOP)?;
            write(&format!("{name}.ino"), &sketch_for(name))?;
            work.join(format!("{name}.ino"))
        }
    };
    write("armgen_hil_io.h", HIL_IO)?;
    // The sketch itself is included unchanged after the defines.
    let wrapper = format!(
        "// armgen-hil: {} with the simulator's I/O.\n{}#include \"{}\"\n",
        ino.display(),
        defines(program),
        ino.display()
    );
    write("armgen_hil.ino", &wrapper)?;
    let core = core_archive(&cache_dir())?;
    let object = work.join("armgen_hil.ino.o");
    let elf = work.join("armgen_hil.elf");
    let sketch_dir = ino.parent().unwrap_or(work).to_path_buf();
    let core_dir = Path::new(ARDUINO).join("cores/arduino");
    let variant = Path::new(ARDUINO).join("variants/standard");
    run(
        Command::new("avr-g++")
            .arg("-c")
            .args(CXX_FLAGS)
            .args(TARGET)
            .arg(format!("-I{}", core_dir.display()))
            .arg(format!("-I{}", variant.display()))
            .arg(format!("-I{}", work.display()))
            .arg(format!("-I{}", sketch_dir.display()))
            .args(["-x", "c++", "-include", "Arduino.h"])
            .arg(work.join("armgen_hil.ino"))
            .arg("-o")
            .arg(&object),
        &format!("compiling the sketch {}", ino.display()),
    )?;
    run(
        Command::new("avr-gcc")
            .args(LD_FLAGS)
            .arg("-o")
            .arg(&elf)
            .arg(&object)
            .arg(&core)
            .arg("-lm"),
        "linking the firmware",
    )?;
    let sizes = run(Command::new("avr-size").arg(&elf), "avr-size")?;
    let numbers: Vec<u64> = sizes
        .lines()
        .nth(1)
        .unwrap_or("")
        .split_whitespace()
        .take(3)
        .filter_map(|w| w.parse().ok())
        .collect();
    let [text, data, bss] = numbers[..] else {
        return Err(Error::input(format!(
            "armgen-hil: cannot read avr-size's output:\n{sizes}"
        )));
    };
    let symbols = run(Command::new("avr-nm").arg(&elf), "avr-nm")?;
    let address = |symbol: &str| -> Result<u32, Error> {
        symbols
            .lines()
            .find_map(|l| {
                let mut w = l.split_whitespace();
                let (a, _, s) = (w.next()?, w.next()?, w.next()?);
                (s == symbol).then(|| u32::from_str_radix(a, 16).ok())?
            })
            // Data-space symbols carry avr-ld's 0x800000 offset.
            .map(|a| a & 0xffff)
            .ok_or_else(|| {
                Error::input(format!(
                    "armgen-hil: the firmware has no symbol `{symbol}`: the sketch must include armgen_loop.h and, under ARMGEN_HIL, armgen_hil_io.h"
                ))
            })
    };
    Ok(Firmware {
        elf,
        flash_bytes: text + data,
        ram_bytes: data + bss,
        q_address: address("armgen_hil_q")?,
        tau_address: address("armgen_hil_tau")?,
        overruns_address: address("armgen_overruns")?,
    })
}
