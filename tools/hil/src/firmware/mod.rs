//! Building the firmware: the Arduino sketch (by default the example sketch of
//! generated/c/sofyan3dof/, for the model's header), with the simulator's I/O in place of the
//! board's, compiled for the Uno exactly as tools/arduino-build/Makefile compiles a sketch:
//! Debian's Arduino core, the same avr-gcc flags, LTO, `-lm`. The compiled core is cached
//! ([`core`]).

mod core;
pub mod excite;

pub use self::core::cache_dir;
use self::core::core_archive;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use arm_codegen::emit::c::{emit_functions, COptions};
use arm_codegen::emit::Precision;
use arm_codegen::Analysis;

use crate::Error;

/// The example sketch, its control loop and the simulator's I/O, as shipped.
pub const SKETCH: &str = include_str!("../../../../generated/c/sofyan3dof/sofyan3dof.ino");
/// The control loop the sketch includes.
pub const LOOP: &str = include_str!("../../../../generated/c/sofyan3dof/armgen_loop.h");
/// The I/O boundary for the simulator.
pub const HIL_IO: &str = include_str!("../../firmware/armgen_hil_io.h");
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
    /// The step test of one joint (0-based) to `target` (rad), the others at q*.
    Step { joint: usize, target: f64 },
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
        Program::Step { joint, target } => {
            let _ = writeln!(d, "#define ARMGEN_STEP_JOINT {}", joint + 1);
            // The float nearest the host's target: the firmware holds what the host run does.
            let _ = writeln!(d, "#define ARMGEN_STEP_TARGET {:?}f", target as f32);
        }
    }
    d
}

/// What one firmware build compiles: the defines before the sketch, the header's functions
/// (a comma-separated list) and further files written beside the sketch (name, text).
struct Sources<'a> {
    defines: String,
    functions: &'a str,
    extra: Vec<(String, String)>,
}

/// Writes the sketch's sources into `work`: the model's float header, the loop and the
/// example sketch (unless the user gave a sketch folder), the simulator's I/O, the extra
/// files, and the wrapper that defines the program and includes the sketch. Returns the
/// sketch's .ino.
fn write_sources(
    analysis: &Analysis,
    sources: &Sources<'_>,
    sketch: Option<&Path>,
    work: &Path,
) -> Result<PathBuf, Error> {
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
            let functions: Vec<String> = sources.functions.split(',').map(String::from).collect();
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
    for (file, text) in &sources.extra {
        write(file, text)?;
    }
    // The sketch itself is included unchanged after the defines.
    let wrapper = format!(
        "// armgen-hil: {} with the simulator's I/O.\n{}#include \"{}\"\n",
        ino.display(),
        sources.defines,
        ino.display()
    );
    write("armgen_hil.ino", &wrapper)?;
    Ok(ino)
}

/// Compiles the wrapper in `work` (the sketch `ino`) with the Uno's flags and links it with
/// the compiled core: returns the ELF.
fn compile_and_link(work: &Path, ino: &Path, core: &Path) -> Result<PathBuf, Error> {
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
            .arg(core)
            .arg("-lm"),
        "linking the firmware",
    )?;
    Ok(elf)
}

/// Flash (.text + .data) and static RAM (.data + .bss) of the ELF, from avr-size.
fn sizes(elf: &Path) -> Result<(u64, u64), Error> {
    let sizes = run(Command::new("avr-size").arg(elf), "avr-size")?;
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
    Ok((text + data, data + bss))
}

/// The data-space address of `symbol` in avr-nm's listing `symbols`.
fn address(symbols: &str, symbol: &str) -> Result<u32, Error> {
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
    let sources = Sources {
        defines: defines(program),
        functions: FUNCTIONS,
        extra: Vec::new(),
    };
    build_sources(analysis, &sources, sketch, work).map(|(fw, _)| fw)
}

/// Builds the firmware of `sources` in `work`: the firmware and avr-nm's symbol listing.
fn build_sources(
    analysis: &Analysis,
    sources: &Sources<'_>,
    sketch: Option<&Path>,
    work: &Path,
) -> Result<(Firmware, String), Error> {
    let ino = write_sources(analysis, sources, sketch, work)?;
    let core = core_archive(&cache_dir())?;
    let elf = compile_and_link(work, &ino, &core)?;
    let (flash_bytes, ram_bytes) = sizes(&elf)?;
    let symbols = run(Command::new("avr-nm").arg(&elf), "avr-nm")?;
    let fw = Firmware {
        flash_bytes,
        ram_bytes,
        q_address: address(&symbols, "armgen_hil_q")?,
        tau_address: address(&symbols, "armgen_hil_tau")?,
        overruns_address: address(&symbols, "armgen_overruns")?,
        elf,
    };
    Ok((fw, symbols))
}
