//! The controller section `armgen import` scaffolds, on the UR5 and the Panda: the operating
//! point inside the limits, the weights by Bryson's rule (recomputed here from the URDF's
//! numbers), the waypoints reproduced by an independent forward kinematics (nalgebra
//! transforms of the joint origins) and sensibly apart, the written file loading back, and
//! the LQR closed loop at the operating point stable, continuous and discrete.

use std::collections::BTreeMap;

use arm_codegen::control::design::{self, Law};
use arm_codegen::control::scaffold::{self, Scaffold};
use arm_codegen::model::schema::Weight;
use arm_codegen::model::urdf::{import, ImportOptions};
use arm_codegen::model::{JointKind, Model};
use arm_codegen::program::Lowered;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Rotation3, Translation3, Unit, Vector3};

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// The URDF's text, the scaffold of its import and the RON text `armgen import` writes.
fn scaffolded(name: &str) -> (String, Scaffold, String, Lowered) {
    let path = format!("models/{name}.urdf");
    let text = std::fs::read_to_string(format!("{WORKSPACE}/{path}")).unwrap();
    let imported = import(&text, &path, &ImportOptions::default()).unwrap();
    let lowered = Lowered::new(imported.clone().into_model().unwrap());
    let s = scaffold::scaffold(&lowered);
    let ron = scaffold::to_ron(&imported, &s);
    (text, s, ron, lowered)
}

/// (lower, upper, effort, velocity) of every joint with a `<limit>`, by name, read from the
/// URDF text directly.
fn urdf_limits(text: &str) -> BTreeMap<String, [f64; 4]> {
    let doc = roxmltree::Document::parse(text).unwrap();
    let mut out = BTreeMap::new();
    for joint in doc.descendants().filter(|n| n.has_tag_name("joint")) {
        let Some(limit) = joint.children().find(|n| n.has_tag_name("limit")) else {
            continue;
        };
        let get = |a: &str| limit.attribute(a).unwrap().parse::<f64>().unwrap();
        out.insert(
            joint.attribute("name").unwrap().to_string(),
            [get("lower"), get("upper"), get("effort"), get("velocity")],
        );
    }
    out
}

/// The tool position at q by composing the joints' transforms (origin, rpy, then the motion
/// about or along the axis) with nalgebra: independent of the symbolic FK.
fn independent_fk(model: &Model, q: &[f64]) -> [f64; 3] {
    let (link, point) = model.end_effector;
    let mut pose = Isometry3::identity();
    for j in model.chain_to(link) {
        let joint = model.full_joint(j);
        assert!(joint.mimic.is_none(), "no mimic joints on these chains");
        let [roll, pitch, yaw] = joint.rpy;
        let origin = Isometry3::from_parts(
            Translation3::from(Vector3::from(joint.xyz)),
            Rotation3::from_euler_angles(roll, pitch, yaw).into(),
        );
        let axis = Vector3::from(joint.axis);
        let motion = match joint.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                Rotation3::from_axis_angle(&Unit::new_normalize(axis), q[j]).into(),
            ),
            JointKind::Prismatic => {
                Isometry3::translation(axis[0] * q[j], axis[1] * q[j], axis[2] * q[j])
            }
        };
        pose = pose * origin * motion;
    }
    let p = pose * Point3::from(point);
    [p.x, p.y, p.z]
}

fn diagonal(w: &Option<Weight>) -> Vec<f64> {
    match w {
        Some(Weight::Diagonal(d)) => d.clone(),
        other => panic!("expected a diagonal, got {other:?}"),
    }
}

fn check(name: &str) {
    let (text, s, ron, lowered) = scaffolded(name);
    let model = &lowered.model;
    let limits = urdf_limits(&text);
    let q_star = s
        .controller
        .operating_point
        .as_ref()
        .unwrap()
        .q
        .clone()
        .unwrap();
    let q_diag = diagonal(&s.controller.weights.as_ref().unwrap()[0].q);
    let r_diag = diagonal(&s.controller.weights.as_ref().unwrap()[0].r);
    let n = model.dof();
    for (k, joint) in model.joints.iter().enumerate() {
        let [lower, upper, effort, velocity] = limits[&joint.name];
        // Bryson's rule from the URDF's numbers: Δq = min(10 % of the range, 0.3 rad).
        let dq = (0.1 * (upper - lower)).min(0.3);
        let expect = [
            (q_diag[k], 1.0 / (dq * dq)),
            (q_diag[n + k], 1.0 / (velocity * velocity)),
            (r_diag[k], 1.0 / (effort * effort)),
        ];
        for (got, want) in expect {
            assert!(
                (got - want).abs() <= 5e-4 * want,
                "{name} {}: weight {got} is not {want} to 4 digits",
                joint.name
            );
        }
        // The operating point at least 2Δq inside the limits, so every waypoint
        // configuration q* ± Δq is inside them too.
        assert!(
            lower + 2.0 * dq <= q_star[k] + 1e-12 && q_star[k] <= upper - 2.0 * dq + 1e-12,
            "{name} {}: q* = {} too near [{lower}, {upper}]",
            joint.name,
            q_star[k]
        );
        for q in &s.configurations {
            assert!(
                lower < q[k] && q[k] < upper,
                "{name}: {q:?} outside the limits"
            );
        }
    }
    // Reachable: each waypoint is the independent FK of its configuration.
    assert_eq!(s.waypoints.len(), s.configurations.len());
    assert_eq!(
        s.configurations[0], q_star,
        "the first waypoint is home, FK(q*)"
    );
    for (w, q) in s.waypoints.iter().zip(&s.configurations) {
        let fk = independent_fk(model, q);
        let gap = scaffold::distance(&fk, &w.xyz);
        assert!(gap < 1e-9, "{name} {}: FK is {gap} m away", w.name);
    }
    // Sensibly apart: no two within 5 cm, none more than a metre from home (both arms reach
    // under a metre).
    for i in 0..s.waypoints.len() {
        for k in i + 1..s.waypoints.len() {
            let d = scaffold::distance(&s.waypoints[i].xyz, &s.waypoints[k].xyz);
            assert!(d > 0.05, "{name}: waypoints {i} and {k} are {d} m apart");
        }
        let from_home = scaffold::distance(&s.waypoints[0].xyz, &s.waypoints[i].xyz);
        assert!(
            from_home < 1.0,
            "{name}: waypoint {i} is {from_home} m from home"
        );
    }
    // The written file loads back with the same controller, and the loop at q* is stable.
    let back = Model::parse(&ron, &format!("{name}.ron")).unwrap_or_else(|e| panic!("{e}\n{ron}"));
    let ctl = back.controller.clone().expect("a controller section");
    assert_eq!(ctl.operating_q, q_star);
    assert_eq!(back.waypoints.len(), s.waypoints.len());
    let a = arm_codegen::analyze(back);
    let q = DMatrix::from_diagonal(&DVector::from_vec(q_diag));
    let r = DMatrix::from_diagonal(&DVector::from_vec(r_diag));
    let d = design::design(
        &a,
        Law::Feedforward,
        &q_star,
        &q,
        &r,
        Some(ctl.sample_period),
    )
    .unwrap();
    assert!(d
        .continuous
        .closed_loop_eigenvalues
        .iter()
        .all(|l| l.re < 0.0));
    let z = &d.discrete.as_ref().unwrap().closed_loop_eigenvalues;
    assert!(z.iter().all(|z| z.norm() < 1.0), "{name}: {z:?}");
    // The holding torque at q* is within the effort limits.
    for (k, joint) in model.joints.iter().enumerate() {
        assert!(
            d.model.u_star[k].abs() < limits[&joint.name][2],
            "{name}: u* = {:?}",
            d.model.u_star
        );
    }
    // Deterministic: the same import gives the same text.
    assert_eq!(scaffolded(name).2, ron);
}

#[test]
fn the_ur5_scaffold_follows_its_rules() {
    check("ur5");
}

#[test]
fn the_panda_scaffold_follows_its_rules() {
    check("panda");
}
