//! `armgen excite`, `armgen simulate --experiment excitation` and `armgen identify` from the
//! command line: the chain runs on the paper's arm and writes a model that loads, with the
//! identified values labelled and the file's comments kept; a bad log is one located error
//! (exit 2) and changes no output file.

use std::path::Path;

use serde_json::Value;

use crate::cli::{armgen, WORKSPACE};

fn ok(args: &[&str]) -> String {
    let o = armgen(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "armgen {args:?}: {err}");
    String::from_utf8(o.stdout).unwrap()
}

fn path(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

#[test]
fn excite_simulate_identify_writes_a_model_that_loads() {
    let dir = tempfile::tempdir().unwrap();
    let (traj, log, out) = (
        path(dir.path(), "traj.csv"),
        path(dir.path(), "log.csv"),
        path(dir.path(), "id.ron"),
    );
    let m = "models/sofyan3dof.ron";
    let printed = ok(&["excite", m, "--out", &traj, "--budget", "3000"]);
    assert!(printed.contains("cond(W_b)"), "{printed}");
    ok(&[
        "simulate",
        m,
        "--experiment",
        "excitation",
        "--trajectory",
        &traj,
        "--log",
        &log,
        "--duration",
        "30",
        "--payload",
        "0.05",
        "--armature",
        "2e-4,2e-4,2e-4",
        "--encoder-bits",
        "12",
        "--torque-noise",
        "0.005",
    ]);
    let json: Value = serde_json::from_str(&ok(&[
        "identify",
        m,
        "--data",
        &log,
        "--validate",
        &log,
        "--out",
        &out,
        "--json",
    ]))
    .unwrap();
    let base = json["base_parameters"].as_array().unwrap();
    assert_eq!(base.len(), 22, "the paper arm's base parameters");
    for b in base {
        for key in ["name", "expression", "value", "sigma"] {
            assert!(!b[key].is_null(), "{key} in {b}");
        }
    }
    assert_eq!(json["fit_rms"].as_array().unwrap().len(), 3);
    assert_eq!(json["validation_rms"].as_array().unwrap().len(), 3);
    assert_eq!(json["physically_consistent"], true);
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.contains("identified from log.csv"), "labelled");
    let original = std::fs::read_to_string(Path::new(WORKSPACE).join(m)).unwrap();
    let first_comment = original
        .lines()
        .find(|l| l.trim_start().starts_with("//"))
        .unwrap();
    assert!(written.contains(first_comment), "comments kept");
    // The written model is a model: the next command uses it.
    ok(&["check", &out]);
    ok(&["lqr", &out]);
}

#[test]
fn a_bad_log_is_one_located_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bad.csv");
    std::fs::write(
        &log,
        "t,q1,q2,q3,tau1,tau2,tau3\n0,0,0,0,0,0,0\n0.01,0,0,x,0,0,0\n",
    )
    .unwrap();
    let out = path(dir.path(), "id.ron");
    let o = armgen(&[
        "identify",
        "models/sofyan3dof.ron",
        "--data",
        &log.display().to_string(),
        "--out",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with("error:") && err.contains("bad.csv:3:"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "one message: {err}");
    assert!(!Path::new(&out).exists(), "no output written");
    for args in [
        vec![
            "excite",
            "models/sofyan3dof.ron",
            "--out",
            &out,
            "--rate",
            "0",
        ],
        vec![
            "simulate",
            "models/sofyan3dof.ron",
            "--experiment",
            "excitation",
        ],
    ] {
        let o = armgen(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&o.stderr).starts_with("error:"));
    }
}
