//! The `armgen` binary's contract: exit status 2 with one `error:` message on stderr and nothing
//! on stdout for bad input, JSON output for `eval --json`, and byte-identical output from run to
//! run. Every command runs from the workspace root, so paths are like `models/pendulum.ron`.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

pub(crate) const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// The binary run from the workspace root.
pub(crate) fn armgen(args: &[&str]) -> Output {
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
    assert_eq!(
        o.status.code(),
        Some(2),
        "armgen {args:?}\nstderr: {}",
        stderr(&o)
    );
    assert!(
        o.stdout.is_empty(),
        "armgen {args:?} printed on stdout: {}",
        stdout(&o)
    );
    let message = stderr(&o).to_string();
    assert!(
        message.starts_with("error:"),
        "armgen {args:?}: stderr is {message:?}"
    );
    message
}

/// The files of `dir` (relative to the workspace root) ending in `.{extension}`, relative to
/// the workspace root, sorted; there must be some.
fn files_in(dir: &str, extension: &str) -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(PathBuf::from(WORKSPACE).join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| {
            e.expect("a directory entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|name| name.ends_with(&format!(".{extension}")))
        .map(|name| format!("{dir}/{name}"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no .{extension} file in {dir}");
    files
}

/// Runs `armgen eval` with `--json` and parses the single line it prints.
fn eval_json(args: &[&str]) -> serde_json::Map<String, Value> {
    let mut all = vec!["eval", "models/sofyan3dof.ron"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = armgen(&all);
    assert_eq!(
        o.status.code(),
        Some(0),
        "armgen {all:?}\nstderr: {}",
        stderr(&o)
    );
    let text = stdout(&o);
    assert_eq!(
        text.lines().count(),
        1,
        "one JSON object on one line: {text}"
    );
    match serde_json::from_str(text).expect("stdout is JSON") {
        Value::Object(map) => map,
        other => panic!("expected a JSON object, got {other}"),
    }
}

fn vector(v: &Value, n: usize) -> Vec<f64> {
    let items = v
        .as_array()
        .unwrap_or_else(|| panic!("expected an array, got {v}"));
    assert_eq!(items.len(), n, "{v}");
    items
        .iter()
        .map(|x| {
            x.as_f64()
                .unwrap_or_else(|| panic!("expected a number, got {x}"))
        })
        .collect()
}

#[test]
fn every_invalid_model_is_rejected_by_check_and_eval() {
    for model in files_in("models/invalid", "ron") {
        let message = assert_input_error(&["check", &model]);
        assert!(
            message.contains(&model),
            "the message names the file: {message}"
        );
        assert_input_error(&["eval", &model, "--q", "0"]);
    }
}

#[test]
fn eval_json_has_the_dynamics_at_the_state() {
    let out = eval_json(&["--q", "0,0,1"]);
    let mut keys: Vec<&str> = out.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "coriolis",
            "gravity",
            "kinetic_energy",
            "mass_matrix",
            "potential_energy"
        ]
    );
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
    assert!(out["potential_energy"]
        .as_f64()
        .expect("a number")
        .is_finite());
}

/// At rest C·q̇ is exactly zero, and prints as 0.0: the sign a program's additions leave on
/// a zero (here −0.0 from the first entry) is not shown.
#[test]
fn eval_prints_no_negative_zero() {
    let o = armgen(&[
        "eval",
        "models/sofyan3dof.ron",
        "--q",
        "0,0,1.5707963267948966",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains(r#""coriolis":[0.0,0.0,0.0]"#), "{text}");
    assert!(!text.contains("-0.0"), "{text}");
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
    // Not a number, not finite, or a flag given twice (not two vectors appended).
    for (args, expected) in [
        (
            &["--q", "0,x,0"][..],
            "--q: expected 3 comma-separated numbers, got `0,x,0`",
        ),
        (
            &["--q", "0,inf,0"],
            "--q: every value must be finite, got inf",
        ),
        (&["--q", "0,0,0", "--tau", "1,2"], "--tau: expected 3"),
        (&["--q", "0", "--q", "0,0"], "cannot be used multiple times"),
    ] {
        let mut all = vec!["eval", "models/sofyan3dof.ron"];
        all.extend_from_slice(args);
        let message = assert_input_error(&all);
        assert!(message.contains(expected), "{all:?}: {message}");
    }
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
            assert_eq!(
                first.status.code(),
                Some(0),
                "armgen {args:?}\nstderr: {}",
                stderr(&first)
            );
            assert_eq!(
                second.status.code(),
                Some(0),
                "armgen {args:?}\nstderr: {}",
                stderr(&second)
            );
            assert!(!first.stdout.is_empty(), "armgen {args:?} printed nothing");
            assert!(
                first.stdout == second.stdout,
                "armgen {args:?} printed different text on two runs"
            );
        }
    }
}

fn json_of(args: &[&str]) -> Value {
    let o = armgen(args);
    assert!(o.status.success(), "armgen {args:?} failed: {}", stderr(&o));
    serde_json::from_str(stdout(&o))
        .unwrap_or_else(|e| panic!("armgen {args:?}: not JSON ({e}): {}", stdout(&o)))
}

#[test]
fn lqr_json_has_the_design() {
    for discrete in [false, true] {
        let mut args = vec!["lqr", "models/sofyan3dof.ron", "--json"];
        if discrete {
            args.push("--discrete");
        }
        let v = json_of(&args);
        for key in [
            "A",
            "B",
            "K",
            "P",
            "u_star",
            "closed_loop_eigenvalues",
            "residual",
        ] {
            assert!(v.get(key).is_some(), "lqr --json lacks `{key}`");
        }
        assert_eq!(v["A"].as_array().unwrap().len(), 6);
        assert_eq!(v["K"].as_array().unwrap().len(), 3);
        assert_eq!(v["K"][0].as_array().unwrap().len(), 6);
        assert!(v["residual"].as_f64().unwrap() < 1e-10);
        assert!(v["stabilising"].as_bool().unwrap());
        for e in v["closed_loop_eigenvalues"].as_array().unwrap() {
            let (re, im) = (e[0].as_f64().unwrap(), e[1].as_f64().unwrap());
            assert!(if discrete {
                (re * re + im * im).sqrt() < 1.0
            } else {
                re < 0.0
            });
        }
        // u* = G(q*): the holding torque of the shoulder.
        assert!((v["u_star"][1].as_f64().unwrap() - 0.453222).abs() < 1e-6);
    }
    let v = json_of(&[
        "lqr",
        "models/sofyan3dof.ron",
        "--weights",
        "r_up",
        "--at",
        "0,0.3,1.2",
        "--law",
        "gravity-compensation",
        "--json",
    ]);
    assert_eq!(v["weights"], "r_up");
    let msg = assert_input_error(&[
        "lqr",
        "models/sofyan3dof.ron",
        "--weights",
        "nope",
        "--json",
    ]);
    assert!(msg.contains("nope") && msg.contains("initial"), "{msg}");
    assert_input_error(&["lqr", "models/pendulum.ron", "--json"]);
}

#[test]
fn ik_json_round_trips_and_unreachable_is_bad_input() {
    let v = json_of(&[
        "ik",
        "models/sofyan3dof.ron",
        "--xyz",
        "0.12,-0.11,0.049",
        "--json",
    ]);
    let q: Vec<String> = v["q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().to_string())
        .collect();
    let p = json_of(&["fk", "models/sofyan3dof.ron", "--q", &q.join(","), "--json"]);
    for (a, b) in p["position"]
        .as_array()
        .unwrap()
        .iter()
        .zip([0.12, -0.11, 0.049])
    {
        assert!((a.as_f64().unwrap() - b).abs() < 1e-12);
    }
    let msg = assert_input_error(&[
        "ik",
        "models/sofyan3dof.ron",
        "--xyz",
        "0.5,0,0.133",
        "--json",
    ]);
    assert!(
        msg.contains("0.5000 m from the shoulder") && msg.contains("reach l2 + l3 = 0.35"),
        "{msg}"
    );
    // A model without closed-form IK uses damped least squares.
    let v = json_of(&["ik", "models/planar2.ron", "--xyz", "0.6,0.3,0", "--json"]);
    let q: Vec<String> = v["q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().to_string())
        .collect();
    let p = json_of(&["fk", "models/planar2.ron", "--q", &q.join(","), "--json"]);
    assert!(
        (p["position"][0].as_f64().unwrap() - 0.6).abs() < 1e-9
            && (p["position"][1].as_f64().unwrap() - 0.3).abs() < 1e-9
    );
}

/// The numbers of a JSON array as `a,b,c`, for `--q`.
fn joined(v: &Value) -> String {
    let parts: Vec<String> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().to_string())
        .collect();
    parts.join(",")
}

/// `armgen ik` on the Panda's URDF: positional X Y Z (negative ones too) and `--rpy`; the
/// solution is within the URDF's limits (read here from the file by hand) and `armgen fk`
/// reproduces the target; a target beyond the arm's length, an orientation for a 2-joint arm
/// or a short position is bad input (exit 2). (Targets reachable only outside the limits:
/// tests/tests/it/inverse_kinematics.rs; every IK error takes the same exit path.)
#[test]
fn ik_on_a_urdf_arm_respects_its_limits_and_reports_the_search() {
    let text = std::fs::read_to_string(format!("{WORKSPACE}/models/panda.urdf")).unwrap();
    let limits: Vec<(f64, f64)> = text
        .lines()
        .filter(|l| l.contains("<limit "))
        .map(|l| {
            let attr = |name: &str| -> f64 {
                let at = l.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
                l[at..at + l[at..].find('"').unwrap()].parse().unwrap()
            };
            (attr("lower"), attr("upper"))
        })
        .collect();
    assert_eq!(limits.len(), 7);
    for (args, oriented) in [
        (vec!["0.4", "-0.2", "0.5"], false),
        (vec!["0.3", "0.3", "0.3"], false),
        (
            vec!["0.5", "0.0", "0.3", "--rpy", "3.14159", "0", "0"],
            true,
        ),
    ] {
        let mut all = vec!["ik", "models/panda.urdf"];
        all.extend(args.iter().copied());
        all.push("--json");
        let v = json_of(&all);
        let q = v["q"].as_array().unwrap();
        for (x, (lo, hi)) in q.iter().zip(&limits) {
            let x = x.as_f64().unwrap();
            assert!(*lo <= x && x <= *hi, "{args:?}: q = {q:?}");
        }
        let p = json_of(&["fk", "models/panda.urdf", "--q", &joined(&v["q"]), "--json"]);
        for k in 0..3 {
            let want: f64 = args[k].parse().unwrap();
            assert!(
                (p["position"][k].as_f64().unwrap() - want).abs() < 1e-6,
                "{args:?}: {p}"
            );
        }
        assert!(v["position_residual"].as_f64().unwrap() < 1e-6, "{v}");
        assert_eq!(v["orientation_residual"].is_number(), oriented, "{v}");
        assert_eq!(v["method"], "levenberg-marquardt");
        assert!(
            v["iterations"].as_u64().unwrap() > 0 && v["seed"].is_string(),
            "{v}"
        );
    }
    let o = armgen(&["ik", "models/panda.urdf", "0.4", "-0.2", "0.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for want in [
        "q: ",
        "position residual: ",
        " m\n",
        "iterations: ",
        "seed: ",
    ] {
        assert!(out.contains(want), "{out}");
    }
    let msg = assert_input_error(&["ik", "models/panda.urdf", "2", "0", "0.3"]);
    assert!(msg.contains("outside the workspace"), "{msg}");
    let msg = assert_input_error(&[
        "ik",
        "models/planar2.ron",
        "0.6",
        "0.3",
        "0",
        "--rpy",
        "0,0,1",
    ]);
    assert!(msg.contains("at least 6 joints"), "{msg}");
    let msg = assert_input_error(&["ik", "models/panda.urdf", "0.4", "0.1"]);
    assert!(msg.contains("expected 3"), "{msg}");
}

#[test]
fn simulate_runs_both_experiments() {
    let v = json_of(&[
        "simulate",
        "models/sofyan3dof.ron",
        "--experiment",
        "waypoints",
        "--json",
    ]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 7);
    for r in rows {
        assert!(r["error"]
            .as_array()
            .unwrap()
            .iter()
            .all(|e| e.as_f64().unwrap() <= 0.01));
    }
    let v = json_of(&[
        "simulate",
        "models/sofyan3dof.ron",
        "--experiment",
        "step",
        "--weights",
        "q_up",
        "--json",
    ]);
    assert_eq!(v["joints"].as_array().unwrap().len(), 3);
    assert_input_error(&["simulate", "models/sofyan3dof.ron", "--experiment", "dance"]);
}

/// The main job: every promised file is written and parses; the tables have their rows.
#[test]
fn report_writes_every_promised_file() {
    let run = crate::paper_report::paper_report();
    let md = run.markdown();
    assert!(
        md.contains("## 10. Firmware in the loop (`armgen-hil`)\n\nstand-in section for sofyan3dof.ron --report"),
        "the firmware section"
    );
    for section in [
        "## 2. Derived equations",
        "## 3. Errata of the paper",
        "## 4. Operating point",
        "## 5. LQR gains",
        "## 6. Step test",
        "## 7. Table 2",
        "## 8. Waypoint test",
    ] {
        assert!(md.contains(section), "report.md lacks `{section}`");
    }
    assert!(md.contains("$$M_{11} ="), "equations in LaTeX");
    assert!(md.contains("E4, c11"), "the errata are included");
    let count = |prefix: &str| md.lines().filter(|l| l.starts_with(prefix)).count();
    // five paper weight sets × three joints in the step table, three laws × three joints
    for w in ["initial", "q_up", "q_down", "r_up", "r_down"] {
        assert_eq!(count(&format!("| {w} | θ")), 3, "step rows of `{w}`");
    }
    for j in 1..=3 {
        assert!(
            md.contains(&format!("](step_joint{j}.svg)")),
            "step plot of joint {j}"
        );
    }
    // the waypoint tables: 7 rows nominal and 7 disturbed
    assert_eq!(
        count("| 5 place |"),
        3,
        "IK table + nominal + disturbed rows of waypoint 5"
    );
    let mut svgs = 0;
    for (name, text) in &run.files {
        if name.ends_with(".svg") {
            let doc =
                roxmltree::Document::parse(text).unwrap_or_else(|e| panic!("{name}: not XML: {e}"));
            assert_eq!(doc.root_element().tag_name().name(), "svg");
            assert!(md.contains(name.as_str()), "{name} is not referenced");
            svgs += 1;
        }
    }
    assert_eq!(
        svgs, 6,
        "a step plot per joint, the waypoint path, the waypoint errors and the tuned set's trade-off"
    );
    assert_eq!(
        run.files.len(),
        svgs + 1,
        "report.md and the plots, nothing else"
    );
}

/// A controller section without a stabilising LQR (an unstable mode with no weight in Q) is
/// bad input for `check`, and `emit` says why no controller was emitted.
#[test]
fn a_controller_without_a_stabilising_design_is_reported() {
    let text =
        std::fs::read_to_string(PathBuf::from(WORKSPACE).join("models/pendulum.ron")).unwrap();
    let text = text.trim_end().trim_end_matches(')').to_string()
        + "    controller: (operating_point: (q: [1.5707963267948966]), default_weights: \"none\",\n        weights: [(name: \"none\", q: Diagonal([0.0, 0.0]), r: Diagonal([1.0]))]),\n)\n";
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let path = dir.join("pendulum_up.ron");
    std::fs::write(&path, text).unwrap();
    let msg = assert_input_error(&["check", path.to_str().unwrap()]);
    assert!(msg.contains("not detectable"), "{msg}");
    let rust = dir.join("out.rs");
    let o = armgen(&[
        "emit",
        path.to_str().unwrap(),
        "--rust",
        rust.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("warning") && stderr(&o).contains("no controller emitted"),
        "{}",
        stderr(&o)
    );
    assert!(!std::fs::read_to_string(&rust)
        .unwrap()
        .contains("pub fn control_step"));
}

#[test]
fn emit_rejects_unknown_functions() {
    let out_tmp = tempfile::tempdir().unwrap();
    let out = out_tmp.path().join("armgen-sel.h");
    let msg = assert_input_error(&[
        "emit",
        "models/sofyan3dof.ron",
        "--c",
        out.to_str().unwrap(),
        "--functions",
        "gravity,nope",
    ]);
    assert!(
        msg.contains("`nope`") && msg.contains("mass_matrix"),
        "{msg}"
    );
    assert!(!out.exists(), "nothing is written on bad input");
}

/// Two outputs that name one file, literally or through `.` and `..`, are refused before
/// anything is written: the file keeps its content and the status is 2 (they used to share
/// one temporary name, so the write failed only after the file had been replaced).
#[test]
fn emit_refuses_two_outputs_with_one_path() {
    let dir_tmp = tempfile::tempdir().unwrap();
    let dir = dir_tmp.path().join("armgen-one-path");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let x = dir.join("x");
    std::fs::write(&x, "the user's own file").unwrap();
    let spellings = [x.clone(), dir.join(".").join("x"), dir.join("sub/../x")];
    for other in &spellings {
        let message = assert_input_error(&[
            "emit",
            "models/pendulum.ron",
            "--rust",
            x.to_str().unwrap(),
            "--c",
            other.to_str().unwrap(),
        ]);
        assert_eq!(
            std::fs::read_to_string(&x).unwrap(),
            "the user's own file",
            "--rust {} --c {} changed the file",
            x.display(),
            other.display()
        );
        assert!(message.contains("are the same file"), "{message}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .filter(|n| n != "x" && n != "sub")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn import_writes_a_ron_model_that_loads() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    for (urdf, tool, dof, link) in [
        ("models/ur5.urdf", None, 6, "wrist_3_link"),
        ("models/panda.urdf", None, 7, "panda_link7"),
        ("models/ur5.urdf", Some("forearm_link"), 6, "forearm_link"),
    ] {
        let out = dir.join("imported.ron");
        let _ = std::fs::remove_file(&out);
        let mut args = vec!["import", urdf, "--out", out.to_str().unwrap()];
        if let Some(tool) = tool {
            args.extend(["--tool", tool]);
        }
        let o = armgen(&args);
        assert_eq!(o.status.code(), Some(0), "armgen {args:?}\n{}", stderr(&o));
        assert!(o.stdout.is_empty(), "{}", stdout(&o));
        assert!(
            stderr(&o).starts_with(&format!("wrote {}", out.display())),
            "{}",
            stderr(&o)
        );
        let text = std::fs::read_to_string(&out).expect("the RON file is written");
        assert!(
            text.starts_with(&format!("// Imported from {urdf}")),
            "{text}"
        );
        let m = arm_codegen::model::Model::load(&out).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(m.dof(), dof);
        assert_eq!(m.links[m.end_effector.0].name, link);
        // The written file checks like any model.
        let o = armgen(&["check", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
}

#[test]
fn import_of_a_refused_file_is_bad_input_located_in_the_file() {
    let out_tmp = tempfile::tempdir().unwrap();
    let out = out_tmp.path().join("armgen-import-bad.ron");
    let message = assert_input_error(&[
        "import",
        "models/invalid/urdf/mimic_joint.urdf",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        message.starts_with(
            "error: models/invalid/urdf/mimic_joint.urdf:31:5: joint `elbow` mimics itself"
        ),
        "{message}"
    );
    assert!(
        message.contains("<mimic joint=\"elbow\""),
        "the line is quoted: {message}"
    );
    let message = assert_input_error(&[
        "import",
        "models/ur5.urdf",
        "--out",
        out.to_str().unwrap(),
        "--tool",
        "gripper",
    ]);
    assert!(
        message.contains("the tool link `gripper` is not a link of the robot"),
        "{message}"
    );
    let message = assert_input_error(&[
        "import",
        "models/no_such.urdf",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        message.contains("models/no_such.urdf: cannot read"),
        "{message}"
    );
    assert!(!out.exists(), "nothing is written on bad input");
}

#[test]
fn warnings_go_to_stderr_check_and_the_ron_and_strict_makes_them_exit_2() {
    let urdf = "tests/fixtures/urdf/warnings/inertia_triangle.urdf";
    let warning = format!("warning: {urdf}:");
    let o = armgen(&["check", urdf]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).starts_with(&warning), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(&warning),
        "check lists it: {}",
        stdout(&o)
    );
    let scratch = tempfile::tempdir().unwrap();
    let out = scratch.path().join("camera.ron");
    let o = armgen(&["import", urdf, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains(&warning), "{}", stderr(&o));
    let ron = std::fs::read_to_string(&out).unwrap();
    assert!(ron.contains(&format!("// Warning: {urdf}:")), "{ron}");
    std::fs::remove_file(&out).unwrap();
    // --strict, before or after the subcommand: exit 2, one error per warning, nothing written.
    for args in [
        vec!["check", "--strict", urdf],
        vec!["--strict", "check", urdf],
        vec!["import", "--strict", urdf, "--out", out.to_str().unwrap()],
        vec!["derive", "--strict", urdf],
    ] {
        let message = assert_input_error(&args);
        assert!(
            message.starts_with(&format!("error: {urdf}:"))
                && message.contains("(a warning, refused in strict mode)"),
            "armgen {args:?}: {message}"
        );
    }
    assert!(!out.exists(), "nothing is written under --strict");
    // A model without warnings is not affected.
    let o = armgen(&["check", "--strict", "models/ur5.urdf"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn every_refused_urdf_is_rejected_by_check_with_its_line_and_column() {
    for model in files_in("models/invalid/urdf", "urdf") {
        let message = assert_input_error(&["check", &model]);
        assert!(
            message.starts_with(&format!("error: {model}:")),
            "the message is located in the file: {message}"
        );
    }
}

#[test]
fn check_notes_the_snapped_rotations_of_the_ur5() {
    let o = armgen(&["check", "models/ur5.urdf"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let notes: Vec<&str> = stdout(&o)
        .lines()
        .filter(|l| l.starts_with("note: "))
        .collect();
    assert_eq!(
        notes,
        [
            "note: joint `shoulder_lift_joint`: 2 rotation entries within 1e-9 of 0/±1 snapped (largest change 4.9e-12)",
            "note: joint `wrist_1_joint`: 2 rotation entries within 1e-9 of 0/±1 snapped (largest change 4.9e-12)",
        ]
    );
    // Exact quarter turns (the Panda's) and models without rotations have no notes.
    for model in ["models/panda.urdf", "models/sofyan3dof.ron"] {
        let o = armgen(&["check", model]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(!stdout(&o).contains("note:"), "{}", stdout(&o));
    }
}

#[test]
fn stats_shows_both_forms_and_form_forces_one() {
    let v = json_of(&["stats", "models/ur5.urdf", "--json"]);
    let forms = v["forms"].as_object().expect("forms");
    let mass = &forms["mass_matrix"];
    let (l, r) = (
        mass["lagrangian"].as_u64().unwrap(),
        mass["recursive"].as_u64().unwrap(),
    );
    assert_eq!(
        mass["chosen"],
        if l <= r { "lagrangian" } else { "recursive" }
    );
    assert!(forms.values().any(|f| f["chosen"] == "recursive"));
    assert!(v["lagrangian_stopped"].is_null());
    let forced = json_of(&["stats", "models/ur5.urdf", "--json", "--form", "recursive"]);
    for (name, f) in forced["forms"].as_object().unwrap() {
        assert_eq!(f["chosen"], "recursive", "{name}");
        assert!(
            f.get("lagrangian").is_none(),
            "{name}: only one form derived"
        );
    }
    let text = stdout(&armgen(&["stats", "models/panda.urdf"])).to_string();
    assert!(text.contains("note: the Lagrangian form stopped"), "{text}");
    // clap refuses the value, naming it and the possible ones.
    let message = assert_input_error(&["stats", "models/ur5.urdf", "--form", "hamilton"]);
    assert!(
        message.contains("'hamilton'") && message.contains("auto, lagrangian, recursive"),
        "{message}"
    );
}

#[test]
fn derive_prints_the_structure_of_a_big_model() {
    let o = armgen(&["derive", "models/panda.urdf"]);
    assert!(o.status.success());
    let text = stdout(&o);
    assert!(text.contains("formulas not printed"), "{text}");
    assert!(text.len() < 10_000, "{} bytes", text.len());
    // The paper's arm keeps its formulas.
    let small = armgen(&["derive", "models/sofyan3dof.ron"]);
    assert!(stdout(&small).contains("M11 = "));
}

#[test]
fn a_constant_beyond_float_is_bad_input_naming_model_function_and_value() {
    // A 1e-40 kg bob: valid, and fine in double, but 1/M ≈ 6e40 is beyond float.
    let text =
        std::fs::read_to_string(PathBuf::from(WORKSPACE).join("models/pendulum.ron")).unwrap();
    let text = text.replace("mass: 0.5", "mass: 1e-40");
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let model = dir.join("pendulum.ron");
    std::fs::write(&model, text).unwrap();
    let (header, rust) = (dir.join("out.h"), dir.join("out.rs"));
    for output in [
        ["--c", header.to_str().unwrap()],
        ["--rust", rust.to_str().unwrap()],
    ] {
        let mut args = vec!["emit", model.to_str().unwrap(), "--real", "f32"];
        args.extend(output);
        let message = assert_input_error(&args);
        assert_eq!(message.lines().count(), 1, "one message: {message}");
        assert!(
            message.contains("model `pendulum`: function `forward_dynamics` has the constant 6.2")
                && message.contains("which float (f32) cannot represent; emit in double precision or rescale the model"),
            "{message}"
        );
    }
    assert!(!header.exists() && !rust.exists(), "nothing is written");
    let o = armgen(&[
        "emit",
        model.to_str().unwrap(),
        "--c",
        header.to_str().unwrap(),
        "--rust",
        rust.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!std::fs::read_to_string(&header).unwrap().contains("inf"));
}

#[test]
fn import_keeps_the_selected_chain_and_refuses_a_bad_name() {
    let scratch = tempfile::tempdir().unwrap();
    let out = scratch.path().join("left_arm.ron");
    let urdf = "tests/fixtures/urdf/branched.urdf";
    let path = out.to_str().unwrap();
    let args = [
        "import",
        urdf,
        "--out",
        path,
        "--root",
        "torso",
        "--tip",
        "l_hand",
        "--lock",
        "l_elbow=0.5,r_shoulder=-1",
    ];
    let o = armgen(&args);
    assert_eq!(o.status.code(), Some(0), "armgen {args:?}\n{}", stderr(&o));
    let text = std::fs::read_to_string(&out).expect("the RON file is written");
    // The header, its lines joined: the command that repeats the import.
    let header: Vec<&str> = text.lines().map_while(|l| l.strip_prefix("// ")).collect();
    assert!(
        header.join(" ").starts_with(&format!("Imported from {urdf} (URDF robot `branched`) by `armgen import {urdf} --root torso --tip l_hand --lock l_elbow=0.5,r_shoulder=-1.0`. Importing again rewrites this whole file")),
        "{text}"
    );
    let m = arm_codegen::model::Model::load(&out).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let joints: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(joints, ["l_shoulder", "l_wrist"]);
    assert_eq!(m.links[m.end_effector.0].name, "l_hand");
    std::fs::remove_file(&out).unwrap();
    for (flags, expected) in [
        (
            ["--root", "torsoo"],
            "error: tests/fixtures/urdf/branched.urdf: root: `torsoo` is not a link of the robot; did you mean `torso`?",
        ),
        (
            ["--lock", "l_elbw=0.1"],
            "error: tests/fixtures/urdf/branched.urdf: lock: `l_elbw` is not a joint of the robot; did you mean `l_elbow`?",
        ),
        (
            ["--lock", "l_elbow"],
            "error: invalid value 'l_elbow' for '--lock <JOINT=VALUE,…>': `l_elbow` is not JOINT=VALUE",
        ),
    ] {
        let mut args = vec!["import", urdf, "--out", path];
        args.extend(flags);
        let message = assert_input_error(&args);
        assert!(message.starts_with(expected), "{message}");
    }
    assert!(!out.exists(), "nothing is written on bad input");
}

/// `armgen import` scaffolds a controller section that `armgen lqr` designs with straight
/// away: a stable loop, text lines a terminal shows with units, the same file from run to
/// run; `--no-controller` leaves it out, and lqr then says how to get one.
#[test]
fn imported_arms_get_a_controller_that_lqr_designs_with() {
    let scratch = tempfile::tempdir().unwrap();
    for name in ["ur5", "panda"] {
        let urdf = format!("models/{name}.urdf");
        let out = scratch.path().join(format!("{name}.ron"));
        let out = out.to_str().unwrap();
        let o = armgen(&["import", &urdf, "--out", out]);
        assert!(o.status.success(), "{}", stderr(&o));
        let first = std::fs::read_to_string(out).unwrap();
        assert!(
            first.contains("controller: (") && first.contains("Bryson"),
            "{first}"
        );
        std::fs::remove_file(out).unwrap();
        assert!(armgen(&["import", &urdf, "--out", out]).status.success());
        assert_eq!(
            std::fs::read_to_string(out).unwrap(),
            first,
            "{name}: not deterministic"
        );
        for discrete in [false, true] {
            let mut args = vec!["lqr", out];
            if discrete {
                args.push("--discrete");
            }
            let o = armgen(&args);
            assert!(o.status.success(), "{}", stderr(&o));
            let text = stdout(&o);
            for needle in [
                "u* (N·m)",
                "(N·m/rad)",
                "(N·m·s/rad)",
                "ω_n (rad/s)",
                "ζ",
                "stabilising: true",
            ] {
                assert!(
                    text.contains(needle),
                    "{name}: lqr text lacks {needle}:\n{text}"
                );
            }
            assert!(
                text.lines().all(|l| l.chars().count() <= 100),
                "{name}: a line over 100 characters:\n{text}"
            );
            args.push("--json");
            let v = json_of(&args);
            assert!(v["stabilising"].as_bool().unwrap());
            let modes = v["modes"].as_array().unwrap();
            assert!(!modes.is_empty());
            for m in modes {
                let zeta = m["damping_ratio"].as_f64().unwrap();
                assert!(zeta > 0.0 && zeta <= 1.0 + 1e-12, "{name}: {m}");
                assert_eq!(m.get("z").is_some(), discrete);
            }
        }
        let bare = scratch.path().join(format!("{name}_bare.ron"));
        let bare = bare.to_str().unwrap();
        let o = armgen(&["import", &urdf, "--out", bare, "--no-controller"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(bare).unwrap();
        assert!(
            !text.contains("\n    controller: (") && !text.contains("waypoints: ["),
            "{text}"
        );
        let msg = assert_input_error(&["lqr", bare]);
        for needle in [
            "no controller section",
            "armgen import",
            "controller.operating_point",
            "controller.default_weights",
            "controller.weights",
        ] {
            assert!(msg.contains(needle), "{msg}");
        }
    }
    let msg = assert_input_error(&["lqr", "models/panda.urdf"]);
    assert!(
        msg.contains("`armgen import models/panda.urdf --out panda.ron`"),
        "{msg}"
    );
}

/// The paper's arm's lqr text: its holding torque u* = G(q*) and both gain blocks, in lines
/// under 100 characters.
#[test]
fn lqr_text_shows_u_star_gain_blocks_and_modes() {
    let o = armgen(&["lqr", "models/sofyan3dof.ron", "--discrete"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let shoulder = text
        .lines()
        .find(|l| l.starts_with("shoulder ") && l.contains("0.4532"))
        .unwrap_or_else(|| panic!("no u* row for the shoulder:\n{text}"));
    assert!(shoulder.split_whitespace().count() == 3, "{shoulder}");
    assert!(text.contains("K_q, position block (N·m/rad)"), "{text}");
    assert!(text.contains("K_q̇, velocity block (N·m·s/rad)"), "{text}");
    assert!(text.contains("s = ln(z)/T"), "{text}");
    assert!(text.lines().all(|l| l.chars().count() <= 100), "{text}");
}
