//! The float header on the Arduino Uno's compiler: `avr-gcc -mmcu=atmega328p -Os -Wall
//! -Wextra -Werror` compiles a program that calls every function of each model (written by
//! build.rs as `avr_<model>.c`, on global arrays so nothing is folded or dropped), and
//! `avr-size` reports the flash the functions take (text + data of the object) and the flash
//! of the linked program (with avr-libc's float and trigonometric routines).
//!
//! Without the AVR toolchain (gcc-avr, avr-libc, binutils-avr) or Debian's Arduino core
//! (arduino-core-avr) the tests that need them are *ignored*, with the reason, in cargo's
//! summary (tests/build.rs probes the tools and sets `has_avr` and `has_arduino_core`); with
//! `ARMGEN_REQUIRE_AVR=1` (set by .ci/run, which installs them) a missing tool fails the build.
//!
//! `-Wdouble-promotion` is left out on purpose: avr-libc defines `sinf` and friends as macros
//! for the (32-bit) double functions, so it warns about correct float code there.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The Uno's flash less the 512 B bootloader.
const UNO_FLASH: u64 = 32_256;
/// The Uno's RAM.
const UNO_RAM: u64 = 2_048;

const AVR_FLAGS: &[&str] = &[
    "-mmcu=atmega328p",
    "-Os",
    "-std=c99",
    "-pedantic",
    "-Wall",
    "-Wextra",
    "-Werror",
];

/// Runs a command; panics with its output when it fails.
fn run(command: &mut Command) -> String {
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("run {command:?}: {e}"));
    assert!(
        output.status.success(),
        "{command:?} failed:\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// `avr-size` (Berkeley format) of a file: (text, data, bss).
fn size(file: &Path) -> (u64, u64, u64) {
    let text = run(Command::new("avr-size").arg(file));
    let line = text
        .lines()
        .nth(1)
        .unwrap_or_else(|| panic!("avr-size printed no sizes:\n{text}"));
    let numbers: Vec<u64> = line
        .split_whitespace()
        .take(3)
        .map(|n| n.parse().expect("a size in bytes"))
        .collect();
    (numbers[0], numbers[1], numbers[2])
}

/// Links an object for the Uno with avr-libc's libm.
fn link(object: &Path, elf: &Path) {
    run(Command::new("avr-gcc")
        .args(&AVR_FLAGS[..2])
        .arg(object)
        .arg("-o")
        .arg(elf)
        .arg("-lm"));
}

/// The version line of avr-gcc.
fn avr_gcc_version() -> String {
    run(Command::new("avr-gcc").arg("--version"))
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

#[test]
#[cfg_attr(
    not(has_avr),
    ignore = "needs gcc-avr, avr-libc and binutils-avr (see README, Run the tests)"
)]
fn float_header_compiles_for_the_uno() {
    let version = avr_gcc_version();
    let out_dir = Path::new(env!("OUT_DIR"));
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("avr");
    std::fs::create_dir_all(&dir).expect("create a scratch directory");
    println!("{version}, flags {}", AVR_FLAGS.join(" "));
    for model in arm_tests::model_names() {
        let source = out_dir.join(format!("avr_{model}.c"));
        let object = dir.join(format!("{model}.o"));
        let elf = dir.join(format!("{model}.elf"));
        run(Command::new("avr-gcc")
            .args(AVR_FLAGS)
            .arg("-I")
            .arg(out_dir)
            .arg("-c")
            .arg(&source)
            .arg("-o")
            .arg(&object));
        link(&object, &elf);
        let (text, data, _) = size(&object);
        let (elf_text, elf_data, elf_bss) = size(&elf);
        println!(
            "{model}: every float function {} B of flash (object text+data); linked with avr-libc {} B of {UNO_FLASH}; static RAM (the test's arrays) {} B",
            text + data,
            elf_text + elf_data,
            elf_data + elf_bss
        );
        assert!(
            text > 0,
            "{model}: the object has no code: were the calls dropped?"
        );
        assert!(
            elf_text + elf_data <= UNO_FLASH,
            "{model}: {} B of flash do not fit the Uno",
            elf_text + elf_data
        );
        assert!(
            elf_data + elf_bss < UNO_RAM,
            "{model}: {} B of static RAM do not fit the Uno",
            elf_data + elf_bss
        );
    }
}

/// The example sketch `generated/c/sofyan3dof/sofyan3dof.ino` builds headless for the Uno
/// against Debian's Arduino core (`arduino-core-avr`), through the project's own Makefile
/// `tools/arduino-build/Makefile` (which carries the `-DDECIMAL_DIG` fix for avr-gcc 5.4),
/// with no warning from the sketch or the header, and fits the Uno.
#[test]
#[cfg_attr(
    not(all(has_avr, has_arduino_core)),
    ignore = "needs gcc-avr, avr-libc, binutils-avr and arduino-core-avr (see README, Run the tests)"
)]
fn example_sketch_builds_for_the_uno() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let makefile = root.join("tools/arduino-build/Makefile");
    let build_tmp = tempfile::tempdir().unwrap();
    let build = build_tmp.path().join("armgen-sketch");
    let sketch = root.join("generated/c/sofyan3dof/sofyan3dof.ino");
    let output = Command::new("make")
        .arg("-s")
        .arg("-f")
        .arg(&makefile)
        .arg(format!("SKETCH={}", sketch.display()))
        .arg(format!("OUT={}", build.display()))
        .output()
        .expect("make runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        output.status.success(),
        "the sketch does not build:\n{text}"
    );
    let ours: Vec<&str> = text
        .lines()
        .filter(|l| {
            l.contains("warning") && (l.contains("sofyan3dof.ino") || l.contains("sofyan3dof.h"))
        })
        .collect();
    assert!(
        ours.is_empty(),
        "warnings from the sketch or the header:\n{}",
        ours.join("\n")
    );
    let (text_size, data, bss) = size(&build.join("sofyan3dof.elf"));
    println!(
        "sketch: {} B of flash, {} B of static RAM",
        text_size + data,
        data + bss
    );
    assert!(text_size + data <= UNO_FLASH && data + bss <= UNO_RAM);
    let _ = std::fs::remove_dir_all(&build);
}

/// The checked-in Arduino header (`generated/c/sofyan3dof/sofyan3dof.h`, the functions a
/// sketch needs) fits the budget of 6 KB of flash for all its functions together (object
/// text + data at -Os, every function and every table accessor called), and its tables stay
/// in flash: the linked program has no initialised RAM (`.data`), although it reads every
/// table at a run-time index (without PROGMEM they would take 684 B of the Uno's 2 KB).
#[test]
#[cfg_attr(
    not(has_avr),
    ignore = "needs gcc-avr, avr-libc and binutils-avr (see README, Run the tests)"
)]
fn arduino_header_functions_fit_in_six_kilobytes() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let source = dir.join("calls.c");
    std::fs::write(
        &source,
        r#"#include "sofyan3dof.h"
float q[3], qd[3], tau[3], m[9], c[3], g[3], x[6], x_ref[6], u[3], p[3], k[18];
sofyan3dof_reference r;
volatile int entry;
int main(void) {
    int s = 0;
    sofyan3dof_gain(k);
    sofyan3dof_q_star(q);
    sofyan3dof_u_star(u);
    sofyan3dof_gain_table_q(entry, q);
    sofyan3dof_gain_table(entry, k);
    sofyan3dof_gravity(q, g);
    sofyan3dof_mass_coriolis_gravity(q, qd, m, c, g);
    s |= sofyan3dof_forward_dynamics(q, qd, tau, u);
    s |= sofyan3dof_inverse_kinematics(p, u);
    sofyan3dof_forward_kinematics(q, p);
    sofyan3dof_control_feedforward(x_ref, g);
    sofyan3dof_control_tick(x, x_ref, g, u);
    sofyan3dof_control_step(x, x_ref, u);
    sofyan3dof_set_reference(&r, x_ref);
    sofyan3dof_control_reference(&r, x, u);
    return s;
}
"#,
    )
    .unwrap();
    let object = dir.join("calls.o");
    run(Command::new("avr-gcc")
        .args(AVR_FLAGS)
        .arg(format!(
            "-I{}",
            root.join("generated/c/sofyan3dof").display()
        ))
        .arg("-c")
        .arg(&source)
        .arg("-o")
        .arg(&object));
    let (text, data, _) = size(&object);
    let elf = dir.join("calls.elf");
    link(&object, &elf);
    let (_, ram_data, ram_bss) = size(&elf);
    println!(
        "Arduino header: {} B of flash for all its functions; linked: {ram_data} B of .data, {ram_bss} B of .bss (the test's arrays)",
        text + data
    );
    assert_eq!(
        ram_data, 0,
        "{ram_data} B of initialised RAM: the tables must stay in flash (PROGMEM under __AVR__)"
    );
    assert!(
        text + data <= 6 * 1024,
        "{} B of flash: over the 6 KB budget",
        text + data
    );
}
