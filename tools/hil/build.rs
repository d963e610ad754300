//! Build script of armgen-hil: compiles src/simavr_shim.c against libsimavr (found with
//! pkg-config) and sets `cfg(has_simavr)`. Without libsimavr the crate still builds, and the
//! binary says what to install; with ARMGEN_REQUIRE_AVR set (as .ci/run does) a missing
//! libsimavr fails the build instead.

use std::process::Command;

fn on_path(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn main() {
    println!("cargo::rustc-check-cfg=cfg(has_simavr)");
    println!("cargo::rustc-check-cfg=cfg(has_avr_toolchain)");
    // The tests also need what the runner uses at run time: avr-gcc, avr-g++, binutils-avr
    // and Debian's Arduino core.
    let toolchain = ["avr-gcc", "avr-g++", "avr-size", "avr-nm", "avr-gcc-ar"]
        .iter()
        .all(|t| on_path(t))
        && std::path::Path::new("/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h")
            .exists();
    if toolchain {
        println!("cargo:rustc-cfg=has_avr_toolchain");
    } else if std::env::var_os("ARMGEN_REQUIRE_AVR").is_some() {
        panic!("ARMGEN_REQUIRE_AVR is set and the AVR toolchain or the Arduino core is missing: apt-get install gcc-avr avr-libc binutils-avr arduino-core-avr");
    }
    println!("cargo:rerun-if-changed=src/simavr_shim.c");
    println!("cargo:rerun-if-env-changed=ARMGEN_REQUIRE_AVR");
    let flags = Command::new("pkg-config")
        .args(["--cflags", "--libs", "simavr"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
    let libelf = ["/usr/include/libelf.h", "/usr/include/libelf/libelf.h"]
        .iter()
        .any(|p| std::path::Path::new(p).exists());
    let Some(flags) = flags.filter(|_| libelf) else {
        let why = "libsimavr (with pkg-config) or libelf is missing: apt-get install libsimavr-dev libelf-dev pkg-config";
        if std::env::var_os("ARMGEN_REQUIRE_AVR").is_some() {
            panic!("ARMGEN_REQUIRE_AVR is set and {why}");
        }
        println!("cargo:warning=armgen-hil is built without the simulator: {why}");
        return;
    };
    let mut build = cc::Build::new();
    build
        .file("src/simavr_shim.c")
        .warnings(true)
        .flag_if_supported("-std=gnu99");
    for f in flags.split_whitespace() {
        if let Some(dir) = f.strip_prefix("-I") {
            build.include(dir);
        }
    }
    build.compile("armgen_simavr_shim");
    for f in flags.split_whitespace() {
        if let Some(dir) = f.strip_prefix("-L") {
            println!("cargo:rustc-link-search=native={dir}");
        } else if let Some(lib) = f.strip_prefix("-l") {
            println!("cargo:rustc-link-lib={lib}");
        }
    }
    println!("cargo:rustc-link-lib=elf");
    println!("cargo:rustc-cfg=has_simavr");
}
