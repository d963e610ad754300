//! The `armgen` binary's contract: exit status 2 with one `error:` message on stderr and nothing
//! on stdout for bad input, JSON output for `eval --json`, and byte-identical output from run to
//! run. Every command runs from the workspace root, so paths are like `models/pendulum.ron`.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn armgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(args)
        .current_dir(WORKSPACE)
        .output()
        .expect("armgen runs")
}

fn stdout(o: &Output) -> &str {
    std::str::from_utf8(&o.stdout).expect("stdout is UTF-8")
}

fn stderr(o: &Output) -> &str {
    std::str::from_utf8(&o.stderr).expect("stderr is UTF-8")
}

/// Asserts a bad-input failure: status 2, empty stdout, a message starting with `error:`.
fn assert_input_error(args: &[&str]) -> String {
    let o = armgen(args);
    assert_eq!(o.status.code(), Some(2), "armgen {args:?}\nstderr: {}", stderr(&o));
    assert!(o.stdout.is_empty(), "armgen {args:?} printed on stdout: {}", stdout(&o));
    let message = stderr(&o).to_string();
    assert!(message.starts_with("error:"), "armgen {args:?}: stderr is {message:?}");
    message
}

/// The invalid corpus, relative to the workspace root, sorted.
fn invalid_models() -> Vec<String> {
    let dir = PathBuf::from(WORKSPACE).join("models/invalid");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("models/invalid exists")
        .map(|e| e.expect("a directory entry").file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".ron"))
        .map(|name| format!("models/invalid/{name}"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    files
}

/// Runs `armgen eval` with `--json` and parses the single line it prints.
fn eval_json(args: &[&str]) -> serde_json::Map<String, Value> {
    let mut all = vec!["eval", "models/sofyan3dof.ron"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = armgen(&all);
    assert_eq!(o.status.code(), Some(0), "armgen {all:?}\nstderr: {}", stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.lines().count(), 1, "one JSON object on one line: {text}");
    match serde_json::from_str(text).expect("stdout is JSON") {
        Value::Object(map) => map,
        other => panic!("expected a JSON object, got {other}"),
    }
}

fn vector(v: &Value, n: usize) -> Vec<f64> {
    let items = v.as_array().unwrap_or_else(|| panic!("expected an array, got {v}"));
    assert_eq!(items.len(), n, "{v}");
    items.iter().map(|x| x.as_f64().unwrap_or_else(|| panic!("expected a number, got {x}"))).collect()
}

#[test]
fn every_invalid_model_is_rejected_by_check_and_eval() {
    for model in invalid_models() {
        let message = assert_input_error(&["check", &model]);
        assert!(message.contains(&model), "the message names the file: {message}");
        assert_input_error(&["eval", &model, "--q", "0"]);
    }
}

#[test]
fn eval_json_has_the_dynamics_at_the_state() {
    let out = eval_json(&["--q", "0,0,1"]);
    let mut keys: Vec<&str> = out.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["coriolis", "gravity", "kinetic_energy", "mass_matrix", "potential_energy"]);
    let rows = out["mass_matrix"].as_array().expect("mass_matrix is rows");
    assert_eq!(rows.len(), 3);
    let m: Vec<Vec<f64>> = rows.iter().map(|r| vector(r, 3)).collect();
    for i in 0..3 {
        assert!(m[i][i] > 0.0, "M has a positive diagonal: {m:?}");
        for j in 0..3 {
            assert_eq!(m[i][j], m[j][i], "M is symmetric: {m:?}");
        }
    }
    // At rest there is no velocity product and no kinetic energy.
    assert_eq!(vector(&out["coriolis"], 3), [0.0; 3]);
    assert_eq!(out["kinetic_energy"].as_f64(), Some(0.0));
    vector(&out["gravity"], 3);
    assert!(out["potential_energy"].as_f64().expect("a number").is_finite());
}

#[test]
fn eval_adds_inverse_dynamics_with_qdd_and_forward_dynamics_with_tau() {
    let out = eval_json(&["--q", "0,0,1", "--qdd", "0.1,0.2,0.3"]);
    vector(&out["inverse_dynamics"], 3);
    assert!(!out.contains_key("forward_dynamics"));

    let out = eval_json(&["--q", "0,0,1", "--tau", "0,0.6,0.2"]);
    vector(&out["forward_dynamics"], 3);
    assert!(!out.contains_key("inverse_dynamics"));
}

#[test]
fn a_vector_of_the_wrong_length_is_bad_input() {
    let message = assert_input_error(&["eval", "models/sofyan3dof.ron", "--q", "0,0"]);
    assert!(message.contains("--q"), "{message}");
}

#[test]
fn a_missing_model_file_is_bad_input() {
    let message = assert_input_error(&["check", "models/no_such_model.ron"]);
    assert!(message.contains("models/no_such_model.ron"), "{message}");
    assert_input_error(&["eval", "models/no_such_model.ron", "--q", "0"]);
}

#[test]
fn forward_dynamics_where_the_mass_matrix_is_singular_is_bad_input() {
    // Upper arm and forearm straight up: every point mass lies on the yaw axis, so M's first
    // row is zero.
    let message = assert_input_error(&[
        "eval",
        "models/sofyan3dof.ron",
        "--q",
        "0,1.5707963267948966,0",
        "--tau",
        "0,0,0",
    ]);
    assert!(message.contains("singular"), "{message}");
}

#[test]
fn derive_output_is_byte_identical_from_run_to_run() {
    for model in ["models/sofyan3dof.ron", "models/planar2.ron"] {
        for args in [vec!["derive", model, "--program"], vec!["derive", model]] {
            let first = armgen(&args);
            let second = armgen(&args);
            assert_eq!(first.status.code(), Some(0), "armgen {args:?}\nstderr: {}", stderr(&first));
            assert_eq!(second.status.code(), Some(0), "armgen {args:?}\nstderr: {}", stderr(&second));
            assert!(!first.stdout.is_empty(), "armgen {args:?} printed nothing");
            assert!(first.stdout == second.stdout, "armgen {args:?} printed different text on two runs");
        }
    }
}
