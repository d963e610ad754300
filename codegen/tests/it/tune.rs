//! `armgen tune` (issue 12): the search meets a spec the paper's `initial` set misses, and the
//! written model is re-simulated here with the experiments themselves (not through `tune`) to
//! check every item of the spec, and a second run gives the same weights; an impossible spec
//! exits 2 naming the conflict.

use std::process::Command;

use arm_codegen::control::design::Law;
use arm_codegen::control::experiments::{step_test, waypoint_test};
use arm_codegen::control::simulate::{with_payload, SimConfig};
use arm_codegen::model::Model;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn armgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(args)
        .current_dir(WORKSPACE)
        .output()
        .expect("armgen runs")
}

/// The spec of models/specs/sofyan3dof_waypoints.ron, checked independently: each joint's
/// step (0 → 90°, the others at q*) at the model's 100 Hz with 1 ms RK4 steps, and the
/// waypoint test with a 50 g payload, 12-bit encoders and ±1.5 N·m.
fn failed_items(model: &Model, set: &str) -> Vec<String> {
    let a = arm_codegen::analyze(model.clone());
    let ctl = model.controller.as_ref().unwrap();
    let w = ctl.weights.iter().find(|w| w.name == set).unwrap();
    let law = Law::from(ctl.form);
    let mut failed = Vec::new();
    let cfg = SimConfig::step_test((ctl.sample_period, 1e-3, 5.0));
    match step_test(&a, w, law, &cfg) {
        Err(e) => failed.push(format!("step test: {e}")),
        Ok(e) => {
            for (j, m) in e.metrics.iter().enumerate() {
                if !m.rise_time.is_some_and(|t| t <= 0.5) {
                    failed.push(format!("rise θ{}: {:?}", j + 1, m.rise_time));
                }
                if !(m.overshoot <= 5.0) {
                    failed.push(format!("overshoot θ{}: {}", j + 1, m.overshoot));
                }
                if !(m.peak_torque <= 10.0) {
                    failed.push(format!("peak torque θ{}: {}", j + 1, m.peak_torque));
                }
            }
        }
    }
    let plant = arm_codegen::analyze(with_payload(model, 0.05));
    let mut cfg = SimConfig::new(0.0);
    cfg.period = ctl.sample_period;
    cfg.encoder_bits = Some(12);
    cfg.torque_limits = Some(vec![1.5; 3]);
    match waypoint_test(&a, &plant, w, law, &cfg, 1.5, 1.5) {
        Err(e) => failed.push(format!("waypoint test: {e}")),
        Ok(e) => {
            let worst = e
                .rows
                .iter()
                .flat_map(|r| r.error())
                .fold(0.0_f64, f64::max);
            if !(worst <= 0.01) {
                failed.push(format!("waypoint error {worst}"));
            }
        }
    }
    failed
}

#[test]
fn tune_meets_a_spec_the_paper_s_initial_set_misses_and_the_written_model_checks_out() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let out = dir.join("tuned.ron");
    let o = armgen(&[
        "tune",
        "models/sofyan3dof.ron",
        "--spec",
        "models/specs/sofyan3dof_waypoints.ron",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        dir.join("tradeoff.svg").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    // The trade-off as a table on stdout and as a plot.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("| ρ (R × ρ) |") && stdout.matches("\n| ").count() >= 9,
        "{stdout}"
    );
    let svg = std::fs::read_to_string(dir.join("tradeoff.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("peak |τ| (N·m)"));
    let text = std::fs::read_to_string(&out).unwrap();
    // The copy keeps the original's comments and labels the new set as armgen's own.
    assert!(text.contains("// The 3-DOF yaw–pitch–pitch arm of Sofyan et al."));
    assert!(text.contains("Tuned by `armgen tune"));
    let tuned = Model::parse(&text, "tuned.ron").unwrap();
    let paper = Model::load(format!("{WORKSPACE}/models/sofyan3dof.ron")).unwrap();
    assert!(
        failed_items(&tuned, "tuned").is_empty(),
        "{:?}",
        failed_items(&tuned, "tuned")
    );
    let initial = failed_items(&paper, "initial");
    assert!(
        !initial.is_empty(),
        "the paper's initial set already meets the spec"
    );
    // The same spec gives the same weights: a second run, printing JSON, against the copy.
    let o = armgen(&[
        "tune",
        "models/sofyan3dof.ron",
        "--spec",
        "models/specs/sofyan3dof_waypoints.ron",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let diagonal = |key: &str| -> Vec<f64> {
        json[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let w = tuned
        .controller
        .as_ref()
        .unwrap()
        .weights
        .iter()
        .find(|w| w.name == "tuned")
        .unwrap();
    let q: Vec<f64> = (0..w.q.len()).map(|i| w.q[i][i]).collect();
    let r: Vec<f64> = (0..w.r.len()).map(|i| w.r[i][i]).collect();
    assert_eq!((diagonal("q_diagonal"), diagonal("r_diagonal")), (q, r));
}

#[test]
fn an_impossible_spec_exits_2_naming_the_conflict() {
    // The example spec with a smaller search cap: the conflict is the same at any cap.
    let scratch = tempfile::tempdir().unwrap();
    let spec = scratch.path().join("impossible.ron");
    let text = std::fs::read_to_string(format!(
        "{WORKSPACE}/models/specs/sofyan3dof_impossible.ron"
    ))
    .unwrap();
    assert!(text.contains("max_evaluations: 150,"));
    std::fs::write(
        &spec,
        text.replace("max_evaluations: 150,", "max_evaluations: 30,"),
    )
    .unwrap();
    let o = armgen(&[
        "tune",
        "models/sofyan3dof.ron",
        "--spec",
        spec.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot be met") && err.contains("not met:"),
        "{err}"
    );
    assert!(
        err.contains("waypoint error") || err.contains("peak torque"),
        "{err}"
    );
}

#[test]
fn a_bad_spec_is_located() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let spec = dir.join("bad.ron");
    std::fs::write(
        &spec,
        "(all_joints: (rise_time: -1.0), waypoint_eror: 0.01)",
    )
    .unwrap();
    let o = armgen(&[
        "tune",
        "models/sofyan3dof.ron",
        "--spec",
        spec.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.ron:1:"), "{err}");
    std::fs::write(&spec, "(all_joints: (rise_time: -1.0))").unwrap();
    let o = armgen(&[
        "tune",
        "models/sofyan3dof.ron",
        "--spec",
        spec.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.ron: all_joints.rise_time: must be a positive number"),
        "{err}"
    );
}

/// `--out` and `--plot` naming one file are refused before the search, and the file is left
/// alone (the plot used to be written and then replaced by the model's copy).
#[test]
fn the_copy_and_the_plot_need_two_paths() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let x = dir.join("x");
    std::fs::write(&x, "the user's own file").unwrap();
    let o = armgen(&[
        "tune",
        "models/sofyan3dof.ron",
        "--spec",
        "models/specs/sofyan3dof_waypoints.ron",
        "--out",
        x.to_str().unwrap(),
        "--plot",
        dir.join(".").join("x").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error:") && err.contains("are the same file"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&x).unwrap(), "the user's own file");
}

/// models/planar2.ron (two joints, not the paper's three) with a controller section.
fn planar2_with_controller() -> Model {
    let text = std::fs::read_to_string(format!("{WORKSPACE}/models/planar2.ron")).unwrap();
    let end = text.trim_end().strip_suffix(')').unwrap();
    let text = format!(
        "{end}    controller: (
        operating_point: (q: [0.0, 0.0]),
        sample_period: 0.01,
        default_weights: \"unit\",
        weights: [(name: \"unit\", q: Diagonal([1.0, 1.0, 1.0, 1.0]), r: Diagonal([1.0, 1.0]))],
    ),
)
"
    );
    Model::parse(&text, "planar2_controller.ron").unwrap()
}

/// `tune` on a two-joint arm: the search (4 + 2 log-weights here, not 9) meets a spec the
/// starting point misses, and each item is checked again by the step test itself; a second
/// search gives the same weights.
#[test]
fn tune_meets_a_spec_on_a_two_joint_arm() {
    use arm_codegen::control::tune;
    let model = planar2_with_controller();
    let spec = "(all_joints: (rise_time: 0.4, overshoot: 5.0, peak_torque: 50.0), step_duration: 3.0, max_evaluations: 200)";
    let plan = tune::load_spec(spec, "spec.ron", &model).unwrap();
    assert_eq!(plan.items.len(), 6);
    let a = arm_codegen::analyze(model.clone());
    let tuned = tune::tune(&a, &plan, None, "tuned", &mut |_| {}).unwrap();
    assert!(!tuned.start.met(), "Bryson's rule already meets the spec");
    assert!(tuned.best.met(), "{:?}", tuned.best.measured);
    let w = &tuned.best.weights;
    assert_eq!((w.q.len(), w.r.len()), (4, 2));
    let cfg = SimConfig::step_test((0.01, 1e-3, 3.0));
    let e = step_test(&a, w, Law::Feedforward, &cfg).unwrap();
    for (j, m) in e.metrics.iter().enumerate() {
        assert!(m.rise_time.is_some_and(|t| t <= 0.4), "θ{}: {m:?}", j + 1);
        assert!(
            m.overshoot <= 5.0 && m.peak_torque <= 50.0,
            "θ{}: {m:?}",
            j + 1
        );
    }
    let again = tune::tune(&a, &plan, None, "tuned", &mut |_| {}).unwrap();
    assert_eq!(again.best.weights.q, w.q);
    assert_eq!(again.evaluations, tuned.evaluations);
}

/// The search's shortcuts (points remembered, runs stopped once a candidate cannot win)
/// change its time, not its result: the best point's evaluation is a complete one.
#[test]
fn the_best_point_is_measured_in_full() {
    use arm_codegen::control::tune;
    let model = planar2_with_controller();
    let spec = "(all_joints: (rise_time: 0.2, overshoot: 1.0, peak_torque: 20.0), step_duration: 2.0, max_evaluations: 40)";
    let plan = tune::load_spec(spec, "spec.ron", &model).unwrap();
    let a = arm_codegen::analyze(model);
    let tuned = tune::tune(&a, &plan, None, "tuned", &mut |_| {}).unwrap();
    let full = tune::evaluate(&a, &plan, &tuned.best.weights);
    assert_eq!(full.measured, tuned.best.measured);
    assert_eq!(full.violation, tuned.best.violation);
}

/// The Panda's spec (models/specs/panda_step.ron) against its model: 4 items per joint,
/// the peak torque bounded by each joint's effort limit (87 N·m on joints 1–4, 12 N·m on
/// 5–7, models/panda.urdf); a stated bound above a joint's effort limit is held at it.
#[test]
fn the_panda_spec_bounds_each_joint_by_its_effort_limit() {
    use arm_codegen::control::tune;
    let model = Model::load(format!("{WORKSPACE}/models/specs/panda.ron")).unwrap();
    assert_eq!(model.dof(), 7);
    let text = std::fs::read_to_string(format!("{WORKSPACE}/models/specs/panda_step.ron")).unwrap();
    let plan = tune::load_spec(&text, "panda_step.ron", &model).unwrap();
    assert_eq!(plan.items.len(), 28);
    let peaks = |plan: &tune::Plan| -> Vec<f64> {
        plan.items
            .iter()
            .filter(|i| i.label.starts_with("peak torque"))
            .map(|i| i.limit)
            .collect()
    };
    let effort = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
    assert_eq!(peaks(&plan), effort);
    let plan = tune::load_spec("(all_joints: (peak_torque: 50.0))", "s.ron", &model).unwrap();
    assert_eq!(peaks(&plan), [50.0, 50.0, 50.0, 50.0, 12.0, 12.0, 12.0]);
}
