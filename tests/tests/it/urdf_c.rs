//! The emitted C of the URDF arms (UR5, Franka Panda, and a gripper with mimic joints), every function, compiled with
//! `-Wall -Wextra -Werror -pedantic` and run, against the interpreter (the program the emitted
//! Rust is checked against in `emitted_rust.rs`). A consistency check of the C back end on
//! recursive-form code; the numbers themselves are checked against Pinocchio in
//! `recursive.rs`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::process::{Command, Stdio};

use arm_codegen::emit::c::{self, COptions};
use arm_codegen::emit::Precision;
use arm_codegen::expr::SignalKind;
use arm_codegen::model::Model;
use arm_codegen::program::Inputs;
use arm_codegen::{analyze, Analysis};
use arm_tests::workspace_root;

/// A `main` that reads q, q̇, q̈, τ (and a point) from stdin and prints every function's
/// status and outputs, one line per function.
fn driver(a: &Analysis) -> String {
    let name = &a.model.name;
    let n = a.model.dof();
    let mut out = format!("#include <stdio.h>\n#include \"{name}.h\"\n\n");
    let _ = writeln!(
        out,
        "static double q[{n}], qd[{n}], qdd[{n}], tau[{n}], p[3];\n\
         static void read(double *v, int len) {{\n    int i;\n    for (i = 0; i < len; ++i) {{\n        if (scanf(\"%lf\", &v[i]) != 1) {{\n            v[i] = 0.0;\n        }}\n    }}\n}}\n\
         static void print(const double *v, int len) {{\n    int i;\n    for (i = 0; i < len; ++i) {{\n        printf(\" %.17g\", v[i]);\n    }}\n}}\n\
         int main(void) {{\n    read(q, {n});\n    read(qd, {n});\n    read(qdd, {n});\n    read(tau, {n});\n    read(p, 3);"
    );
    for prog in &a.functions.programs {
        let mut args: Vec<String> = prog
            .inputs
            .iter()
            .map(|k| match k {
                SignalKind::Q => "q".to_string(),
                SignalKind::Qd => "qd".to_string(),
                SignalKind::Qdd => "qdd".to_string(),
                SignalKind::Tau => "tau".to_string(),
                SignalKind::Point => "p".to_string(),
                other => panic!("unexpected input {other:?}"),
            })
            .collect();
        let _ = writeln!(out, "    {{");
        for (k, o) in prog.outputs.iter().enumerate() {
            let _ = writeln!(out, "        double o{k}[{}] = {{0}};", o.rows * o.cols);
            args.push(format!("o{k}"));
        }
        let call = format!("{name}_{}({})", prog.name, args.join(", "));
        if prog.fallible {
            let _ = writeln!(out, "        int status = {call};");
        } else {
            let _ = writeln!(out, "        int status = 0;\n        {call};");
        }
        let _ = writeln!(out, "        printf(\"{} %d\", status);", prog.name);
        for (k, o) in prog.outputs.iter().enumerate() {
            let _ = writeln!(out, "        print(o{k}, {});", o.rows * o.cols);
        }
        let _ = writeln!(out, "        printf(\"\\n\");\n    }}");
    }
    out += "    return 0;\n}\n";
    out
}

/// Compiles one arm's header with a driver and compares every function with the
/// interpreter. One function on purpose: one compile and run per arm, then one comparison
/// loop over the functions it printed.
fn check(file: &str) {
    check_model(file, &workspace_root().join("models").join(file));
}

/// [`check`] of the model at `path`, named `file` in messages.
fn check_model(file: &str, path: &std::path::Path) {
    let model = Model::load(path).unwrap_or_else(|e| panic!("{e}"));
    let a = analyze(model);
    let n = a.model.dof();
    // One directory per file: two files may hold models of the same name.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("urdf_c_{file}"));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let header = c::emit(
        &a,
        &COptions {
            precision: Precision::F64,
        },
    )
    .unwrap();
    std::fs::write(dir.join(format!("{}.h", a.model.name)), header).expect("write header");
    std::fs::write(dir.join("driver.c"), driver(&a)).expect("write driver");
    let exe = dir.join("driver");
    let compiled = Command::new(env!("ARMTEST_CC"))
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O0",
            "-ffp-contract=off",
        ])
        .arg("-I")
        .arg(&dir)
        .arg(dir.join("driver.c"))
        .arg("-o")
        .arg(&exe)
        .arg("-lm")
        .output()
        .expect("run the C compiler");
    assert!(
        compiled.status.success(),
        "{file}: the header does not compile cleanly:\n{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
    let states: [[f64; 4]; 3] = [
        [0.3, -0.7, 1.1, 0.5],
        [-1.2, 0.4, -0.2, 2.0],
        [0.9, 1.3, -0.8, -1.5],
    ];
    for s in states {
        let v = |k: usize, scale: f64| -> Vec<f64> {
            (0..n)
                .map(|i| scale * s[(i + k) % 4] * (1.0 + 0.1 * i as f64))
                .collect()
        };
        let (q, qd, qdd, tau) = (v(0, 1.0), v(1, 1.5), v(2, 2.0), v(3, 4.0));
        let point = [0.3, 0.1, 0.4];
        let mut input = String::new();
        for x in q.iter().chain(&qd).chain(&qdd).chain(&tau).chain(&point) {
            let _ = write!(input, "{x:e} ");
        }
        let mut child = Command::new(&exe)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("run the driver");
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(input.as_bytes())
            .expect("write inputs");
        let output = child.wait_with_output().expect("driver output");
        assert!(output.status.success(), "{file}: driver failed");
        let text = String::from_utf8(output.stdout).expect("utf-8");
        let inputs = Inputs {
            q: &q,
            qd: &qd,
            qdd: &qdd,
            tau: &tau,
            point: &point,
            ..Default::default()
        };
        let mut seen = 0;
        for line in text.lines() {
            let mut words = line.split_whitespace();
            let name = words.next().expect("function name");
            let status: i32 = words
                .next()
                .expect("status")
                .parse()
                .expect("status number");
            let values: Vec<f64> = words.map(|w| w.parse().expect("number")).collect();
            let program = a.functions.get(name).unwrap();
            match program.run(&inputs) {
                Ok(want) => {
                    assert_eq!(status, 0, "{file}: {name} failed in C only");
                    let what = format!("{file}: {name}, C against the interpreter");
                    arm_tests::assert_close(&what, &values, &want.concat(), 1e-12);
                }
                Err(failure) => assert_ne!(status, 0, "{file}: {name}: C missed {failure:?}"),
            }
            seen += 1;
        }
        assert_eq!(
            seen,
            a.functions.programs.len(),
            "{file}: every function ran"
        );
    }
}

#[test]
fn ur5_header_compiles_cleanly_and_equals_the_interpreter() {
    check("ur5.urdf");
}

#[test]
fn panda_header_compiles_cleanly_and_equals_the_interpreter() {
    check("panda.urdf");
}

/// A model with mimic joints (projected dynamics, sin and cos calls of the coupled angle).
#[test]
fn mimic_gripper_header_compiles_cleanly_and_equals_the_interpreter() {
    check_model(
        "mimic_gripper.urdf",
        &workspace_root().join("tests/fixtures/pinocchio/mimic_gripper.urdf"),
    );
}

/// Coulomb friction (`tanh` in the emitted C): the gripper with `<dynamics friction>` on its
/// leading finger.
#[test]
fn coulomb_friction_header_compiles_cleanly_and_equals_the_interpreter() {
    let text = std::fs::read_to_string(
        workspace_root().join("tests/fixtures/pinocchio/mimic_gripper.urdf"),
    )
    .unwrap()
    .replace(
        r#"velocity="0.2"/></joint>"#,
        r#"velocity="0.2"/><dynamics damping="0.1" friction="0.4"/></joint>"#,
    );
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("coulomb_gripper.urdf");
    std::fs::write(&path, text).unwrap();
    check_model("coulomb_gripper.urdf", &path);
}
