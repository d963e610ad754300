//! Bad, extreme and faulty input, one test per class of issue 11: each class fixed at its
//! cause (a validation rule, a capped iteration, a checked result) and shown here. The
//! generated corpus (`corpus.rs`) drives the same rules with hundreds of mutated models.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

use arm_codegen::model::Model;
use arm_codegen::program::{Inputs, RunError};

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
const PENDULUM: &str = include_str!("../../../models/pendulum.ron");
const PLANAR2: &str = include_str!("../../../models/planar2.ron");
const PAPER: &str = include_str!("../../../models/sofyan3dof.ron");

fn armgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(args)
        .current_dir(WORKSPACE)
        .output()
        .expect("armgen runs")
}

/// A new empty directory (the caller removes it).
fn scratch(name: &str) -> PathBuf {
    let prefix = format!("armgen-robust-{name}-");
    tempfile::Builder::new()
        .prefix(&prefix)
        .tempdir()
        .unwrap()
        .keep()
}

fn problem(text: &str) -> String {
    Model::parse(text, "m.ron")
        .expect_err("the model is invalid")
        .to_string()
}

// 1. A joint that moves no mass, coincident axes, overflowing constants.

#[test]
fn a_joint_that_moves_no_mass_is_a_validation_error_naming_it() {
    for text in [
        PENDULUM.replace("mass: 0.5", "mass: 0.0"),
        PENDULUM.replace("mass: 0.5", "mass: 1e-320"),
        PENDULUM.replace("mass: 0.5", "mass: -0.0"),
        PENDULUM.replace("com: (0.4, 0.0, 0.0)", "com: (0.0, 0.0, 0.4)"),
    ] {
        let e = problem(&text);
        assert!(
            e.contains("m.ron: joints[0]: joint `pivot` moves no mass") && e.contains("`armature`"),
            "{e}"
        );
    }
    // With an armature the same joint is fine.
    let text = PENDULUM
        .replace("mass: 0.5", "mass: 0.0")
        .replace("friction: 0.01", "friction: 0.01, armature: 0.02");
    assert!(Model::parse(&text, "m.ron").is_ok());
    // A massless last link without inertia: its joint moves nothing.
    let last = PLANAR2.replacen("mass: 0.8,", "mass: 0.0,", 1).replacen(
        "inertia: (ixx: 0.001, iyy: 0.011, izz: 0.0115, ixy: -0.0004, ixz: 0.0002, iyz: 0.0001)",
        "inertia: (ixx: 0.0, iyy: 0.0, izz: 0.0, ixy: 0.0, ixz: 0.0, iyz: 0.0)",
        1,
    );
    assert!(problem(&last).contains("joints[1]: joint `elbow` moves no mass"));
}

#[test]
fn two_joints_that_move_the_arm_alike_are_named() {
    // The elbow at the shoulder's origin, on the same axis, the upper arm without mass: both
    // joints turn the forearm alone, so M is singular everywhere.
    let text = PLANAR2
        .replacen("origin: (xyz: (0.5, 0.0, 0.0)), ", "", 1)
        .replacen("mass: 1.2,", "mass: 0.0,", 1)
        .replacen(
            "inertia: (ixx: 0.002, iyy: 0.021, izz: 0.022, ixy: 0.0005, ixz: -0.0003, iyz: 0.0002)",
            "inertia: (ixx: 0.0, iyy: 0.0, izz: 0.0, ixy: 0.0, ixz: 0.0, iyz: 0.0)",
            1,
        );
    let e = problem(&text);
    assert!(
        e.contains("joints[1]: joint `elbow` moves the arm exactly as `shoulder` does"),
        "{e}"
    );
}

#[test]
fn constants_past_the_stated_limit_are_refused_with_their_field() {
    for (text, field) in [
        (
            PENDULUM.replace("mass: 0.5", "mass: 1e308"),
            "links[1].mass",
        ),
        (
            PENDULUM.replace("friction: 0.01", "friction: 1e308"),
            "joints[0].friction",
        ),
        (PENDULUM.replace("-9.81", "-1e308"), "gravity"),
        (
            PENDULUM.replace("(0.4, 0.0, 0.0)),", "(1e7, 0.0, 0.0)),"),
            "links[1].com",
        ),
    ] {
        let e = problem(&text);
        assert!(
            e.contains(&format!("m.ron: {field}: ")) && e.contains("at most 1e6"),
            "{field}: {e}"
        );
        // The value is printed short, not with 309 digits.
        assert!(!e.contains("0000000000"), "{e}");
    }
}

#[test]
fn the_waypoint_experiment_needs_two_waypoints() {
    let start = PAPER.find("    waypoints: [").unwrap();
    let end = PAPER.rfind("    ],").unwrap();
    let one = format!(
        "{}    waypoints: [(name: \"only\", xyz: (0.2, 0.0, 0.2))],\n{}",
        &PAPER[..start],
        &PAPER[end + 7..]
    );
    let dir = scratch("waypoints");
    let path = dir.join("one.ron");
    std::fs::write(&path, one).unwrap();
    let o = armgen(&[
        "simulate",
        path.to_str().unwrap(),
        "--experiment",
        "waypoints",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "one.ron: waypoint experiment: the waypoint experiment needs at least two waypoints"
        ) && err.contains("lists 1"),
        "{err}"
    );
}

// 3. Failing output streams.

#[test]
fn a_full_stdout_is_an_error_and_a_full_stderr_keeps_the_status() {
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let o = Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(["derive", "models/pendulum.ron"])
        .current_dir(WORKSPACE)
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("error: writing to stdout:"));
    let o = Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(["check", "models/missing.ron"])
        .current_dir(WORKSPACE)
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "bad input keeps its status");
}

#[test]
fn a_closed_pipe_ends_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(["derive", "models/sofyan3dof.ron", "--program"])
        .current_dir(WORKSPACE)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the program writes (it derives first).
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

// 4. No hang on a non-finite linearisation.

#[test]
fn lqr_at_a_point_where_the_model_overflows_is_an_error_not_a_hang() {
    for extra in [&[][..], &["--discrete"][..]] {
        let mut args = vec!["lqr", "models/sofyan3dof.ron", "--at", "1e308,1e308,1e308"];
        args.extend_from_slice(extra);
        let o = armgen(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("not finite"), "{err}");
    }
    let a = nalgebra::DMatrix::from_element(2, 2, f64::NAN);
    assert!(arm_codegen::control::lqr::eigenvalues(&a).is_none());
}

// 5. NaN and null in output.

#[test]
fn a_step_that_never_settles_has_no_nan_or_null() {
    let o = armgen(&[
        "simulate",
        "models/sofyan3dof.ron",
        "--experiment",
        "step",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("null") && !text.contains("NaN"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // θ2 of the paper's weights is still outside 2 % at the end of the run (section 7 of the
    // report): `settles` is false and there is no settling time.
    let j2 = &v["joints"][1];
    assert_eq!(j2["settles"], false, "{j2}");
    assert!(j2.get("settling_time").is_none());
    let o = armgen(&["simulate", "models/sofyan3dof.ron", "--experiment", "step"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        !text.contains("NaN") && text.contains("—: not within"),
        "{text}"
    );
}

#[test]
fn an_overflowing_result_is_an_input_error_naming_the_inputs() {
    let o = armgen(&[
        "eval",
        "models/pendulum.ron",
        "--q",
        "0.1",
        "--qd",
        "1e200",
        "--tau",
        "0",
        "--json",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(o.stdout.is_empty());
    assert!(
        err.contains("overflows") && err.contains("--qd [1e200]"),
        "{err}"
    );
}

// 6. An axis whose norm overflows.

#[test]
fn a_huge_axis_is_normalised_without_overflow() {
    let m = Model::parse(
        &PENDULUM.replace("axis: (0.0, 0.0, 1.0)", "axis: (0.0, 0.0, 1e200)"),
        "m.ron",
    )
    .unwrap();
    assert_eq!(m.joints[0].axis, [0.0, 0.0, 1.0]);
    let m = Model::parse(
        &PENDULUM.replace("axis: (0.0, 0.0, 1.0)", "axis: (1e300, 0.0, 1e300)"),
        "m.ron",
    )
    .unwrap();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!((m.joints[0].axis[0] - h).abs() < 1e-15 && (m.joints[0].axis[2] - h).abs() < 1e-15);
}

// 9. Files and exit codes.

#[test]
fn an_output_set_is_written_all_or_nothing_and_bad_paths_exit_2() {
    let dir = scratch("files");
    let a = dir.join("a.rs");
    let missing = dir.join("missing").join("b.h");
    let o = armgen(&[
        "emit",
        "models/pendulum.ron",
        "--rust",
        a.to_str().unwrap(),
        "--c",
        missing.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("b.h: cannot write"), "{err}");
    assert!(
        !a.exists(),
        "the first file was written although the second failed"
    );
    // A directory as the target, and a report onto a file.
    let o = armgen(&["emit", "models/pendulum.ron", "--c", dir.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let file = dir.join("file.txt");
    std::fs::write(&file, "x").unwrap();
    let o = armgen(&["report", "--out", file.to_str().unwrap(), "--quiet"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is a file"), "{err}");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

// 10. The library API.

#[test]
fn a_wrong_input_length_and_an_unknown_function_are_errors() {
    let a = arm_codegen::analyze(Model::parse(PLANAR2, "planar2.ron").unwrap());
    assert!(a.functions.get("no_such_function").is_none());
    let m = a.functions.get("mass_matrix").unwrap();
    let e = m
        .run(&Inputs {
            q: &[0.1],
            ..Default::default()
        })
        .unwrap_err();
    assert_eq!(
        e,
        RunError::Input {
            signal: "q",
            expected: 2,
            got: 1
        }
    );
    assert!(m
        .run(&Inputs {
            q: &[0.1, 0.2, 0.3],
            ..Default::default()
        })
        .is_err());
}

#[test]
fn inverse_kinematics_tells_its_failures_apart_by_code() {
    let a = arm_codegen::analyze(Model::parse(PAPER, "sofyan3dof.ron").unwrap());
    let far = arm_codegen::control::ik::solve(&a, [1.0, 0.0, 0.2])
        .unwrap_err()
        .to_string();
    assert!(far.contains("beyond the reach"), "{far}");
    // At the shoulder itself: closer than the arm can fold.
    let near = arm_codegen::control::ik::solve(&a, [0.0, 0.0, 0.133])
        .unwrap_err()
        .to_string();
    assert!(near.contains("inside the inner reach"), "{near}");
}

// 11. Messages.

#[test]
fn messages_locate_bad_bytes_accept_a_bom_and_print_numbers_short() {
    let dir = scratch("messages");
    let bad = dir.join("bad.ron");
    let mut bytes = PENDULUM.as_bytes().to_vec();
    let at = PENDULUM.find("point-mass").unwrap();
    bytes.insert(at, 0xff);
    std::fs::write(&bad, &bytes).unwrap();
    let e = Model::load(&bad).unwrap_err();
    let line = PENDULUM[..at].matches('\n').count() + 1;
    assert_eq!(e.location().map(|l| l.0), Some(line));
    assert!(e.to_string().contains("not UTF-8"), "{e}");
    let bom = dir.join("bom.ron");
    std::fs::write(&bom, format!("\u{feff}{PENDULUM}")).unwrap();
    assert!(Model::load(&bom).is_ok());

    let o = armgen(&["ik", "models/sofyan3dof.ron", "--xyz", "1e308,0,0"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("1e308") && !err.contains("00000000000"),
        "{err}"
    );
    assert!(err.contains("models/sofyan3dof.ron: --xyz"), "{err}");

    // Damped least squares (no closed form for planar2) names the target and the reach.
    let o = armgen(&["ik", "models/planar2.ron", "--xyz", "3,0,0"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("(3.0, 0.0, 0.0)") && err.contains("reaches at most 0.9000 m"),
        "{err}"
    );
}

#[test]
fn a_long_list_of_problems_is_capped() {
    let mut text = String::from("(name: \"big\", description: \"\", gravity: (0.0, 0.0, -9.81), links: [(name: \"base\")], joints: [");
    for k in 0..5000 {
        text +=
            &format!("(name: \"j{k}\", parent: \"base\", child: \"l{k}\", axis: (0.0, 0.0, 1.0)),");
    }
    text += "], end_effector: (link: \"base\", point: (0.0, 0.0, 0.0)))";
    let e = problem(&text);
    assert!(e.lines().count() <= 25, "{} lines", e.lines().count());
    assert!(
        e.contains("problems in m.ron (the first 20 shown"),
        "{}",
        e.lines().last().unwrap()
    );
}
