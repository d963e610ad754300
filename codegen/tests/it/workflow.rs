//! The controller workflow on the arms users import (issue 23): the UR5 and the Panda from
//! `models/*.urdf`, their controller sections scaffolded by `armgen import`, then `lqr`, `ik`
//! on every scaffolded waypoint, both experiments and `report`, through the binary. Checked
//! against independent truth where there is one: each IK solution within the URDF's limits and
//! reproducing its target through `fk` (a different program) to 1e-6 m; the discrete closed loop
//! stable (|z| < 1); every step's endpoints inside the limits; the waypoint run within 1 cm.

use std::path::Path;
use std::process::{Command, Output};

use arm_codegen::model::Model;
use serde_json::Value;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn armgen(args: &[&str]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(args)
        .current_dir(WORKSPACE)
        // The report's firmware-in-the-loop section is armgen-hil's own test's business.
        .env("ARMGEN_HIL", "/nonexistent/armgen-hil")
        .output()
        .expect("armgen runs");
    assert!(
        o.status.success(),
        "armgen {args:?}: {}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn json(args: &[&str]) -> Value {
    serde_json::from_slice(&armgen(args).stdout).expect("JSON on stdout")
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

fn within(model: &Model, j: usize, q: f64) -> bool {
    let (lower, upper, _) = model.joints[j].limits;
    (lower - 1e-12..=upper + 1e-12).contains(&q)
}

fn workflow(arm: &str) {
    let dir = tempfile::tempdir().unwrap();
    let ron = dir.path().join(format!("{arm}.ron"));
    let ron_s = ron.to_str().unwrap();
    armgen(&["import", &format!("models/{arm}.urdf"), "--out", ron_s]);
    let model = Model::load(&ron).unwrap_or_else(|e| panic!("{e}"));
    let n = model.dof();
    assert!(
        model.controller.is_some(),
        "{arm}: import scaffolds a controller"
    );
    assert!(model.waypoints.len() >= 3, "{arm}: scaffolded waypoints");

    // The discrete closed loop at the operating point is stable, with the scaffolded law and
    // with gravity compensation (whose design model has every mode at z = 1, in Jordan blocks:
    // the UR5's once defeated the eigenvalue iteration).
    for law in ["feedforward", "gravity-compensation"] {
        let lqr = json(&["lqr", ron_s, "--discrete", "--law", law, "--json"]);
        assert_eq!(lqr["stabilising"], Value::Bool(true), "{arm} {law}");
        let eigen = lqr["closed_loop_eigenvalues"].as_array().unwrap();
        assert_eq!(eigen.len(), 2 * n);
        for z in eigen {
            let z = numbers(z);
            assert!(
                z[0].hypot(z[1]) < 1.0,
                "{arm} {law}: |z| = {}",
                z[0].hypot(z[1])
            );
        }
    }

    // IK of every waypoint: within the limits, and FK (another program) gives the target back.
    for w in &model.waypoints {
        let target = format!("{},{},{}", w.xyz[0], w.xyz[1], w.xyz[2]);
        let ik = json(&["ik", ron_s, "--xyz", &target, "--json"]);
        let q = numbers(&ik["q"]);
        assert_eq!(q.len(), n);
        for (j, &qj) in q.iter().enumerate() {
            assert!(within(&model, j, qj), "{arm} {}: q{} = {qj}", w.name, j + 1);
        }
        let q_text: Vec<String> = q.iter().map(|v| format!("{v:?}")).collect();
        let fk = json(&["fk", ron_s, "--q", &q_text.join(","), "--json"]);
        let p = numbers(&fk["position"]);
        let miss = (0..3).map(|i| (p[i] - w.xyz[i]).abs()).fold(0.0, f64::max);
        assert!(miss <= 1e-6, "{arm} {}: FK misses by {miss:e} m", w.name);
    }

    // The step test: every step starts and ends inside the limits, and settles.
    let step = json(&["simulate", ron_s, "--experiment", "step", "--json"]);
    let joints = step["joints"].as_array().unwrap();
    assert_eq!(joints.len(), n);
    for (j, r) in joints.iter().enumerate() {
        for end in ["start", "target"] {
            let q = r[end].as_f64().unwrap();
            assert!(within(&model, j, q), "{arm}: q{} {end} {q}", j + 1);
        }
        assert_eq!(r["settles"], Value::Bool(true), "{arm}: q{} {r}", j + 1);
    }

    // The waypoint test: the tool reaches every waypoint within 1 cm.
    let way = json(&["simulate", ron_s, "--experiment", "waypoints", "--json"]);
    let rows = way["rows"].as_array().unwrap();
    assert_eq!(rows.len(), model.waypoints.len());
    for r in rows {
        let e = numbers(&r["error"]);
        let e = e.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(e < 0.01, "{arm} {}: {e} m", r["waypoint"]);
    }

    // The report: every controller section present, none replaced by a missing-input line.
    let out = dir.path().join("report");
    armgen(&["report", ron_s, "--out", out.to_str().unwrap(), "--quiet"]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in ["## 5. LQR gains", "## 6. Step test", "## 8. Waypoint test"] {
        assert!(md.contains(section), "{arm}: no {section}");
    }
    assert!(!md.contains("no controller section"), "{arm}");
    assert!(
        Path::new(&out.join("waypoints.svg")).is_file(),
        "{arm}: the path plot"
    );
}

#[test]
fn the_ur5_goes_from_its_urdf_to_a_report() {
    workflow("ur5");
}

#[test]
fn the_panda_goes_from_its_urdf_to_a_report() {
    workflow("panda");
}
