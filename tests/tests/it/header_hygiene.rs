//! Header hygiene on the host: every emitted header (each model, float and double) compiles
//! with clang under `-std=c99 -Wall -Wextra -Werror -pedantic -Wdouble-promotion -Wconversion
//! -Wshadow`, included twice, and a random sweep calling every function runs clean under
//! `-fsanitize=address,undefined` (no out-of-bounds access, no undefined behaviour).
//!
//! gcc and g++ builds with the same warnings are in build.rs (the FFI wrappers). Without
//! clang the clang test is ignored, with the reason, in cargo's summary (tests/build.rs sets
//! `has_clang`); with `ARMGEN_REQUIRE_CLANG=1` (set by .ci/run) a missing clang fails the build.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

use arm_codegen::emit::c::{self, COptions};
use arm_codegen::emit::Precision;
use arm_codegen::program::signal_name;
use arm_tests::{load_model, model_names};

const WARNINGS: &[&str] = &[
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-Wdouble-promotion",
    "-Wconversion",
    "-Wshadow",
];

fn headers(dir: &Path) -> Vec<(String, Precision, String)> {
    let mut out = Vec::new();
    for name in model_names() {
        let analysis = arm_codegen::analyze(load_model(&name));
        for precision in [Precision::F32, Precision::F64] {
            let file = format!("{name}_{}.h", precision.rust_name());
            std::fs::write(
                dir.join(&file),
                c::emit(&analysis, &COptions { precision }).unwrap(),
            )
            .unwrap();
            // A driver calling every function on pseudo-random inputs, 200 times.
            let real = if precision == Precision::F32 {
                "float"
            } else {
                "double"
            };
            let mut d = format!("#include <stdio.h>\n#include \"{file}\"\n#include \"{file}\"\n\nstatic unsigned long seed = 12345;\nstatic {real} rnd(double scale) {{\n    seed = seed * 1103515245UL + 12345UL;\n    return ({real})(scale * ((double)((seed >> 8) % 20001UL) / 10000.0 - 1.0));\n}}\n\nint main(void) {{\n    volatile {real} sink = 0;\n    int it, i, status = 0;\n    for (it = 0; it < 200; ++it) {{\n");
            for p in &analysis.functions.programs {
                let n = analysis.model.dof();
                let mut args = Vec::new();
                let _ = writeln!(d, "        {{");
                for k in &p.inputs {
                    let (v, len) = (signal_name(*k), k.len(n));
                    let scale = if v == "p" { 0.4 } else { 3.0 };
                    let _ = writeln!(d, "            {real} {v}[{len}];\n            for (i = 0; i < {len}; ++i) {v}[i] = rnd({scale});");
                    args.push(v.to_string());
                }
                for (k, o) in p.outputs.iter().enumerate() {
                    let len = o.rows * o.cols;
                    let _ = writeln!(d, "            {real} o{k}[{len}];\n            for (i = 0; i < {len}; ++i) o{k}[i] = 0;");
                    args.push(format!("o{k}"));
                }
                let call = format!("{name}_{}({})", p.name, args.join(", "));
                if p.fallible {
                    let _ = writeln!(d, "            status += {call} != 0;");
                } else {
                    let _ = writeln!(d, "            {call};");
                }
                for (k, o) in p.outputs.iter().enumerate() {
                    let _ = writeln!(
                        d,
                        "            for (i = 0; i < {}; ++i) sink += o{k}[i];",
                        o.rows * o.cols
                    );
                }
                let _ = writeln!(d, "        }}");
            }
            if let Some(Ok(c)) = &analysis.control {
                // The table accessors copy out every entry (memcpy bounds under ASan).
                let n = analysis.model.dof();
                let upper = name.to_uppercase();
                let _ = writeln!(d, "        {{\n            {real} k[{}], v[{n}];\n            {name}_gain(k);\n            sink += k[{}];\n            {name}_q_star(v);\n            sink += v[{}];\n            {name}_u_star(v);\n            sink += v[{}];", 2 * n * n, 2 * n * n - 1, n - 1, n - 1);
                if !c.table.is_empty() {
                    let _ = writeln!(d, "            for (i = 0; i < {upper}_GAIN_TABLE_SIZE; ++i) {{\n                {name}_gain_table(i, k);\n                {name}_gain_table_q(i, v);\n                sink += k[{}] + v[{}];\n            }}", 2 * n * n - 1, n - 1);
                }
                let _ = writeln!(d, "        }}");
            }
            let _ = writeln!(d, "    }}\n    printf(\"%d failed calls\\n\", status);\n    (void)sink;\n    return 0;\n}}");
            let driver = format!("{name}_{}_driver.c", precision.rust_name());
            std::fs::write(dir.join(&driver), d).unwrap();
            out.push((name.clone(), precision, driver));
        }
    }
    out
}

fn run(cmd: &mut Command) -> (bool, String) {
    let o = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    (
        o.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
    )
}

/// A new empty directory (the caller removes it).
fn scratch(tag: &str) -> std::path::PathBuf {
    let prefix = format!("armgen-hygiene-{tag}-");
    tempfile::Builder::new()
        .prefix(&prefix)
        .tempdir()
        .unwrap()
        .keep()
}

#[test]
#[cfg_attr(not(has_clang), ignore = "needs clang (see README, Run the tests)")]
fn headers_compile_with_clang_warning_free_included_twice() {
    let dir = scratch("clang");
    for (name, precision, driver) in headers(&dir) {
        let (ok, text) = run(Command::new("clang")
            .args(WARNINGS)
            .arg("-fsyntax-only")
            .arg(dir.join(&driver)));
        assert!(ok, "clang rejects the {name} {precision:?} header:\n{text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn random_sweep_is_clean_under_address_and_undefined_behaviour_sanitizers() {
    let dir = scratch("asan");
    for (name, precision, driver) in headers(&dir) {
        let exe = dir.join(format!("{name}_{}", precision.rust_name()));
        let (ok, text) = run(Command::new("gcc")
            .args(WARNINGS)
            // -O0: every access instrumented as written (nothing optimised away before the
            // sanitizers see it), and a quarter of -O1's compile time on these headers.
            .args([
                "-g",
                "-O0",
                "-fsanitize=address,undefined",
                "-fno-sanitize-recover=all",
                "-fno-omit-frame-pointer",
            ])
            .arg(dir.join(&driver))
            .arg("-lm")
            .arg("-o")
            .arg(&exe));
        assert!(
            ok,
            "gcc with sanitizers rejects the {name} {precision:?} driver:\n{text}"
        );
        let (ok, text) = run(&mut Command::new(&exe));
        assert!(
            ok && !text.contains("runtime error") && !text.contains("AddressSanitizer"),
            "{name} {precision:?}: sanitizer report:\n{text}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
