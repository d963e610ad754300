//! Build script of armgen-hil: compiles src/simavr_shim.c against libsimavr (found with the
//! pkg-config crate) and sets `cfg(has_simavr)`. Without libsimavr the crate still builds, and
//! the binary says what to install; with ARMGEN_REQUIRE_AVR set (as .ci/run does) a missing
//! libsimavr fails the build instead.
//!
//! The probe runs again whenever a Debian package is installed or removed (dpkg rewrites its
//! status file), so installing libsimavr-dev after a first build and rebuilding finds it.

use std::path::Path;
use std::process::Command;

fn on_path(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

const REQUIRE: &str = "ARMGEN_REQUIRE_AVR";

/// A missing tool: a failed build under ARMGEN_REQUIRE_AVR, else a warning.
fn missing(why: &str) {
    if std::env::var_os(REQUIRE).is_some() {
        panic!("{REQUIRE} is set and {why}");
    }
    println!("cargo:warning=armgen-hil is built without the simulator: {why}");
}

/// The probes' inputs: what installing or removing a tool changes.
fn rerun_on_tool_changes() {
    println!("cargo:rerun-if-changed=src/simavr_shim.c");
    println!("cargo:rerun-if-env-changed={REQUIRE}");
    println!("cargo:rerun-if-env-changed=PATH");
    // (The pkg-config crate prints the variables it reads, PKG_CONFIG_PATH and the rest.)
    // Installing or removing a Debian package rewrites dpkg's status file: probe again then.
    // (A path that does not exist would make Cargo rerun the script on every build.)
    let status = "/var/lib/dpkg/status";
    if Path::new(status).is_file() {
        println!("cargo:rerun-if-changed={status}");
    }
}

fn main() {
    println!("cargo::rustc-check-cfg=cfg(has_simavr)");
    println!("cargo::rustc-check-cfg=cfg(has_avr_toolchain)");
    rerun_on_tool_changes();
    // The tests also need what the runner uses at run time: avr-gcc, avr-g++, binutils-avr
    // and Debian's Arduino core.
    let toolchain = ["avr-gcc", "avr-g++", "avr-size", "avr-nm", "avr-gcc-ar"]
        .iter()
        .all(|t| on_path(t))
        && Path::new("/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h").exists();
    if toolchain {
        println!("cargo:rustc-cfg=has_avr_toolchain");
    } else if std::env::var_os(REQUIRE).is_some() {
        panic!("{REQUIRE} is set and the AVR toolchain or the Arduino core is missing: apt-get install gcc-avr avr-libc binutils-avr arduino-core-avr");
    }
    // Linking is printed below, after the shim compiled, in the order the linker needs; the
    // system library folders are the linker's default, not added as search paths.
    let simavr = pkg_config::Config::new()
        .cargo_metadata(false)
        .print_system_libs(false)
        .probe("simavr");
    let libelf = ["/usr/include/libelf.h", "/usr/include/libelf/libelf.h"]
        .iter()
        .any(|p| Path::new(p).exists());
    let Some(simavr) = simavr.ok().filter(|_| libelf) else {
        missing("libsimavr (with pkg-config) or libelf is missing: apt-get install libsimavr-dev libelf-dev pkg-config");
        return;
    };
    let mut build = cc::Build::new();
    build
        .file("src/simavr_shim.c")
        .warnings(true)
        .flag_if_supported("-std=gnu99")
        .includes(&simavr.include_paths);
    build.compile("armgen_simavr_shim");
    for dir in &simavr.link_paths {
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    for lib in &simavr.libs {
        println!("cargo:rustc-link-lib={lib}");
    }
    println!("cargo:rustc-link-lib=elf");
    println!("cargo:rustc-cfg=has_simavr");
}
