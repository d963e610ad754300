//! Closed-form inverse kinematics of the paper's arm: FK∘IK is the identity on reachable
//! points, the selected elbow branch is the paper's (θ3 ∈ (0, π), eqs. 7–10), and targets
//! outside the workspace — or on its boundary — are errors, not NaN.

use arm_generated::sofyan3dof as arm;
use arm_tests::{load_model, random_vec, rng};

fn fk(q: &[f64; 3]) -> [f64; 3] {
    arm::forward_kinematics(q)
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The paper's eqs. 7–10 as printed (with eq. 9's `L13` read as L1), for comparison.
fn paper_ik(p: [f64; 3]) -> [f64; 3] {
    let (l1, l2, l3) = (0.133, 0.150, 0.200);
    let [x, y, z] = p;
    let r1 = (x * x + y * y).sqrt();
    let r3 = (x * x + y * y + (z - l1) * (z - l1)).sqrt();
    let t1 = y.atan2(x);
    let a = ((z - l1) / r1).atan();
    let b = ((l2 * l2 + r3 * r3 - l3 * l3) / (2.0 * l2 * r3)).acos();
    let c = ((l2 * l2 + l3 * l3 - r3 * r3) / (2.0 * l2 * l3)).acos();
    [t1, a - b, std::f64::consts::PI - c]
}

#[test]
fn waypoints_round_trip_and_match_the_papers_equations() {
    let model = load_model("sofyan3dof");
    assert_eq!(model.waypoints.len(), 7);
    for w in &model.waypoints {
        let q = arm::inverse_kinematics(&w.xyz)
            .unwrap_or_else(|e| panic!("waypoint {}: {e:?}", w.name));
        assert!(
            dist(&fk(&q), &w.xyz) < 1e-12,
            "waypoint {}: FK(IK(p)) = {:?}",
            w.name,
            fk(&q)
        );
        assert!(
            q[2] > 0.0 && q[2] < std::f64::consts::PI,
            "waypoint {}: θ3 = {} is not the paper's branch",
            w.name,
            q[2]
        );
        let paper = paper_ik(w.xyz);
        // The paper's tan⁻¹(y/x) forms agree where x > 0 (every waypoint but x = 0 ones, where
        // atan2 and the printed formula coincide as well).
        for k in 0..3 {
            assert!(
                (q[k] - paper[k]).abs() < 1e-9,
                "waypoint {}: θ{} = {} vs paper {}",
                w.name,
                k + 1,
                q[k],
                paper[k]
            );
        }
    }
}

#[test]
fn random_reachable_points_round_trip() {
    let mut r = rng(50);
    let mut tested = 0;
    while tested < 500 {
        let v = random_vec(&mut r, 3, 3.1);
        // Joint states of the selected branch (θ3 ∈ (0, π)), away from the boundary.
        let q = [v[0], v[1], 0.05 + (v[2].abs() / 3.1) * 3.0];
        let p = fk(&q);
        let Ok(back) = arm::inverse_kinematics(&p) else {
            panic!("reachable point {p:?} (q = {q:?}) rejected")
        };
        assert!(
            dist(&fk(&back), &p) < 1e-12,
            "{p:?}: FK(IK(p)) = {:?}",
            fk(&back)
        );
        // The same joint angles, modulo 2π (θ1 is ambiguous only on the yaw axis).
        let wrap = |a: f64| {
            (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
        };
        if (p[0] * p[0] + p[1] * p[1]).sqrt() > 1e-6
            && q[1].cos() * 0.15 + (q[1] + q[2]).cos() * 0.2 > 1e-6
        {
            for k in 0..3 {
                assert!(
                    wrap(back[k] - q[k]).abs() < 1e-9,
                    "{q:?} -> {p:?} -> {back:?}"
                );
            }
        }
        tested += 1;
    }
}

#[test]
fn unreachable_and_boundary_targets_are_errors() {
    let (h, l2, l3) = (0.133, 0.150, 0.200);
    // Too far: beyond l2 + l3 from the shoulder.
    assert_eq!(arm::inverse_kinematics(&[0.4, 0.0, h]).unwrap_err().code, 1);
    assert_eq!(
        arm::inverse_kinematics(&[0.0, 0.0, 1.0]).unwrap_err().code,
        1
    );
    // Too close: inside |l2 − l3| of the shoulder.
    assert_eq!(
        arm::inverse_kinematics(&[0.02, 0.0, h + 0.01])
            .unwrap_err()
            .code,
        2
    );
    // Exactly on the outer and inner boundaries (the stretched and folded arm).
    assert_eq!(
        arm::inverse_kinematics(&[l2 + l3, 0.0, h])
            .unwrap_err()
            .code,
        1
    );
    assert_eq!(
        arm::inverse_kinematics(&[0.0, l3 - l2, h])
            .unwrap_err()
            .code,
        2
    );
    // Just inside: fine, and no NaN anywhere.
    let q = arm::inverse_kinematics(&[l2 + l3 - 1e-6, 0.0, h]).unwrap();
    assert!(q.iter().all(|v| v.is_finite()));
}

/// The other elbow branch (θ3 < 0) of the same arm also round-trips, through the interpreter
/// of a model that selects it.
#[test]
fn the_negative_elbow_branch_round_trips() {
    use arm_codegen::program::Inputs;
    let mut model = load_model("sofyan3dof");
    model.ik.as_mut().unwrap().branch = arm_codegen::model::ElbowBranch::Negative;
    let a = arm_codegen::analyze(model);
    let ik = a.functions.get("inverse_kinematics").unwrap();
    for w in &a.model.waypoints {
        let q = ik
            .run(&Inputs {
                point: &w.xyz,
                ..Default::default()
            })
            .unwrap()
            .remove(0);
        let q: [f64; 3] = [q[0], q[1], q[2]];
        assert!(
            q[2] < 0.0,
            "waypoint {}: θ3 = {} is not the negative branch",
            w.name,
            q[2]
        );
        assert!(dist(&fk(&q), &w.xyz) < 1e-12, "waypoint {}", w.name);
        let positive = arm::inverse_kinematics(&w.xyz).unwrap();
        assert!(
            (q[2] + positive[2]).abs() < 1e-12,
            "the branches mirror the elbow angle"
        );
    }
}
