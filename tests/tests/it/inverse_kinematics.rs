//! Closed-form inverse kinematics of the paper's arm: FK∘IK is the identity on reachable
//! points, the selected elbow branch is the paper's (θ3 ∈ (0, π), eqs. 7–10), and targets
//! outside the workspace — or on its boundary — are errors, not NaN.
//!
//! The general IK (`control::ik::solve_target`) on the UR5 and the Panda, imported from their
//! URDFs: random joint states within the limits give reachable targets (position, and
//! position with orientation); every solution is within the limits and reproduces its target
//! by the emitted forward kinematics (position) and the symbolic link frames of mechanics
//! (orientation), neither of which the solver's orientation code shares. Targets beyond the
//! arm's length, reachable only outside the limits, or not rotations are clear errors.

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

// The general IK.

use arm_codegen::control::ik::{self, IkError, IkTarget, Method, Seeds};
use arm_codegen::expr::{SignalKind, Symbol};
use arm_codegen::program::Inputs;
use arm_codegen::Analysis;
use arm_tests::workspace_root;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

/// The reproduction asked of every solution, by FK (m; rad for the orientation).
const REPRODUCED: f64 = 1e-6;

fn urdf_arm(file: &str) -> Analysis {
    let path = workspace_root().join("models").join(file);
    arm_codegen::analyze(arm_codegen::model::Model::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

/// The emitted forward kinematics.
fn position(a: &Analysis, q: &[f64]) -> [f64; 3] {
    let p = a
        .functions
        .get("forward_kinematics")
        .unwrap()
        .run(&Inputs {
            q,
            ..Default::default()
        })
        .unwrap()
        .remove(0);
    [p[0], p[1], p[2]]
}

/// The tool link's rotation from mechanics' symbolic link frames, evaluated at q.
fn rotation(a: &Analysis, q: &[f64]) -> nalgebra::Matrix3<f64> {
    let frame = &a.derivation.kinematics.link_frames[a.model.end_effector.0];
    let exprs: Vec<_> = frame.rotation.iter().flatten().copied().collect();
    let v = a
        .derivation
        .pool
        .eval_many(&exprs, &|s: Symbol| match s.kind {
            SignalKind::Q => q[s.index as usize],
            _ => 0.0,
        });
    nalgebra::Matrix3::from_row_slice(&v)
}

/// The angle θ between two rotations (rad), from |A Bᵀ − I|_F = 2√2 sin(θ/2) (acos of the
/// trace would lose half the digits near θ = 0).
fn angle_between(a: &nalgebra::Matrix3<f64>, b: &nalgebra::Matrix3<f64>) -> f64 {
    let d = (a * b.transpose() - nalgebra::Matrix3::identity()).norm();
    2.0 * (d / (2.0 * std::f64::consts::SQRT_2)).min(1.0).asin()
}

fn within_limits(a: &Analysis, q: &[f64]) -> bool {
    q.iter()
        .zip(&a.model.joints)
        .all(|(v, j)| (j.limits.0..=j.limits.1).contains(v))
}

/// Random joint states uniformly within the limits give targets; each is solved, and the
/// solution must be within the limits and reproduce the target.
fn random_targets_round_trip(file: &str, oriented: bool, cases: u32, seed: u64) {
    let a = urdf_arm(file);
    let limits: Vec<(f64, f64)> = a
        .model
        .joints
        .iter()
        .map(|j| (j.limits.0, j.limits.1))
        .collect();
    assert!(limits
        .iter()
        .all(|(lo, hi)| lo.is_finite() && hi.is_finite()));
    let strategy = proptest::collection::vec(0.0..1.0f64, limits.len());
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        max_shrink_iters: 20,
        ..Config::default()
    });
    let result = runner.run(&strategy, |u| {
        let q: Vec<f64> = u
            .iter()
            .zip(&limits)
            .map(|(u, (lo, hi))| lo + u * (hi - lo))
            .collect();
        let p = position(&a, &q);
        let target = if oriented {
            let r = rotation(&a, &q);
            IkTarget {
                position: p,
                rotation: Some([0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)]))),
            }
        } else {
            IkTarget::position(p)
        };
        let s = ik::solve_target(&a, &target, &Seeds::default())
            .map_err(|e| TestCaseError::fail(format!("{file}: q = {q:?}: {e}")))?;
        let reached = position(&a, &s.q);
        let miss = (0..3)
            .map(|i| (reached[i] - p[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let fail = |m: String| {
            Err(TestCaseError::fail(format!(
                "{file}: q = {q:?}, solution {:?}: {m}",
                s.q
            )))
        };
        if !within_limits(&a, &s.q) {
            return fail("outside the limits".into());
        }
        if miss > REPRODUCED || (miss - s.position_error).abs() > 1e-9 {
            return fail(format!(
                "FK misses by {miss:e} m (reported {:e})",
                s.position_error
            ));
        }
        if oriented {
            let off = angle_between(&rotation(&a, &s.q), &rotation(&a, &q));
            if off > REPRODUCED || s.orientation_error.is_none_or(|r| (r - off).abs() > 1e-9) {
                return fail(format!(
                    "orientation off by {off:e} rad (reported {:?})",
                    s.orientation_error
                ));
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn ur5_reaches_random_positions_within_its_limits() {
    random_targets_round_trip("ur5.urdf", false, 24, 0x1c_0001);
}

#[test]
fn ur5_reaches_random_poses_within_its_limits() {
    random_targets_round_trip("ur5.urdf", true, 16, 0x1c_0002);
}

#[test]
fn panda_reaches_random_positions_within_its_limits() {
    random_targets_round_trip("panda.urdf", false, 24, 0x1c_0003);
}

#[test]
fn panda_reaches_random_poses_within_its_limits() {
    random_targets_round_trip("panda.urdf", true, 16, 0x1c_0004);
}

#[test]
fn panda_targets_beyond_its_length_or_not_rotations_are_refused() {
    let a = urdf_arm("panda.urdf");
    let e = ik::solve(&a, [2.0, 0.0, 0.5]).unwrap_err();
    assert!(matches!(e, IkError::OutsideWorkspace { .. }), "{e}");
    assert!(e.to_string().contains("outside the workspace"), "{e}");
    let not_rotation = IkTarget {
        position: [0.4, 0.0, 0.4],
        rotation: Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.1, 1.0]]),
    };
    let e = ik::solve_target(&a, &not_rotation, &Seeds::default()).unwrap_err();
    assert!(e.to_string().contains("not a rotation matrix"), "{e}");
    let nan = IkTarget::position([f64::NAN, 0.0, 0.4]);
    let e = ik::solve_target(&a, &nan, &Seeds::default()).unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
}

#[test]
fn an_orientation_needs_six_joints() {
    let a = arm_codegen::analyze(load_model("planar2"));
    let t = IkTarget::with_rpy([0.6, 0.3, 0.0], [0.0, 0.0, 0.3]);
    let e = ik::solve_target(&a, &t, &Seeds::default()).unwrap_err();
    assert!(
        e.to_string().contains("at least 6 joints") && e.to_string().contains("has 2"),
        "{e}"
    );
}

/// The UR5 with every joint held within ±0.02 rad of zero: the tool then moves at most
/// Σ 0.02·(distance of the tool from joint k's axis) ≤ 0.02·n·L from FK(0) (L the arm's length),
/// so a target farther than that from FK(0) has no solution within the limits, while the joint
/// state it came from reaches it outside them.
#[test]
fn a_target_reachable_only_outside_the_limits_is_an_error_naming_the_joints() {
    let mut model = arm_codegen::model::Model::load(workspace_root().join("models/ur5.urdf"))
        .unwrap_or_else(|e| panic!("{e}"));
    for j in &mut model.joints {
        j.limits.0 = -0.02;
        j.limits.1 = 0.02;
    }
    let a = arm_codegen::analyze(model);
    let home = position(&a, &[0.0; 6]);
    let length: f64 = (0..6)
        .map(|k| {
            let v = a.model.joints[k].xyz;
            v[0].hypot(v[1]).hypot(v[2])
        })
        .sum::<f64>()
        + {
            let v = a.model.end_effector.1;
            v[0].hypot(v[1]).hypot(v[2])
        };
    let q = [0.0, -1.0, 1.2, 0.0, 0.0, 0.0];
    let target = position(&a, &q);
    let away = (0..3)
        .map(|i| (target[i] - home[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        away > 0.02 * 6.0 * length,
        "the test's target is not provably out of the limits: {away} m"
    );
    let e = ik::solve(&a, target).unwrap_err();
    let IkError::OutsideLimits {
        q: outside,
        violations,
        ..
    } = &e
    else {
        panic!("{e}")
    };
    let miss = position(&a, outside);
    assert!(
        (0..3).all(|i| (miss[i] - target[i]).abs() < REPRODUCED),
        "{e}"
    );
    assert!(!violations.is_empty() && violations.len() <= 6, "{e}");
    for v in violations {
        assert!(!(v.lower..=v.upper).contains(&v.value), "{e}");
        assert!(
            e.to_string().contains(&format!("joint `{}`", v.joint)),
            "{e}"
        );
    }
    assert!(
        e.to_string()
            .contains("no joint solution within the joint limits"),
        "{e}"
    );
}

/// The paper's arm with its elbow limited to θ3 < 0: the closed form's positive branch is
/// outside, and the search finds the mirrored elbow within; with the elbow held in a band no
/// reachable target's elbow angle falls in, the error says the limits are the reason.
#[test]
fn the_closed_form_is_checked_against_the_limits() {
    let mut model = load_model("sofyan3dof");
    model.joints[2].limits.0 = -3.0;
    model.joints[2].limits.1 = 0.0;
    let a = arm_codegen::analyze(model);
    for w in &a.model.waypoints {
        let s = ik::solve_target(&a, &IkTarget::position(w.xyz), &Seeds::default())
            .unwrap_or_else(|e| panic!("waypoint {}: {e}", w.name));
        assert_eq!(s.method, Method::LevenbergMarquardt);
        assert!(within_limits(&a, &s.q) && s.q[2] < 0.0, "{:?}", s.q);
        let q = [s.q[0], s.q[1], s.q[2]];
        assert!(dist(&fk(&q), &w.xyz) < REPRODUCED, "waypoint {}", w.name);
    }
    let mut model = load_model("sofyan3dof");
    model.joints[2].limits.0 = 0.1;
    model.joints[2].limits.1 = 0.2;
    let a = arm_codegen::analyze(model);
    let q = [0.3, 0.2, 1.5];
    let e = ik::solve(&a, fk(&q)).unwrap_err();
    assert!(matches!(e, IkError::OutsideLimits { .. }), "{e}");
    // Without limits the closed form is used as before, bit for bit.
    let a = arm_codegen::analyze(load_model("sofyan3dof"));
    for w in &a.model.waypoints {
        let s = ik::solve_target(&a, &IkTarget::position(w.xyz), &Seeds::default()).unwrap();
        assert_eq!(s.method, Method::ClosedForm);
        assert_eq!(s.q, arm::inverse_kinematics(&w.xyz).unwrap().to_vec());
    }
}

/// Waypoints on a circle in front of the Panda, solved in order with each previous solution
/// as the first seed: every solution within the limits and reproducing its point, and, the
/// points being close together, each next solution found from the previous one and near it
/// (no jump to another branch).
#[test]
fn panda_waypoints_in_sequence_stay_on_one_branch() {
    let a = urdf_arm("panda.urdf");
    let points: Vec<[f64; 3]> = (0..12)
        .map(|k| {
            let t = k as f64 * std::f64::consts::TAU / 12.0;
            [0.45 + 0.1 * t.cos(), 0.1 * t.sin(), 0.4]
        })
        .collect();
    let s = ik::solve_sequence(&a, &points).unwrap_or_else(|(k, e)| panic!("point {k}: {e}"));
    for (k, (s, p)) in s.iter().zip(&points).enumerate() {
        assert!(within_limits(&a, &s.q), "point {k}: {:?}", s.q);
        let r = position(&a, &s.q);
        assert!(
            (0..3).all(|i| (r[i] - p[i]).abs() < REPRODUCED),
            "point {k}"
        );
    }
    for (k, w) in s.windows(2).enumerate() {
        assert_eq!(w[1].seed, ik::Seed::Given(1), "point {}", k + 1);
        let jump = w[0]
            .q
            .iter()
            .zip(&w[1].q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(jump < 0.5, "point {}: a joint moves {jump} rad", k + 1);
    }
}
