//! The experiments on any arm: the batched simulation equals the scalar RK4 plant to the bit,
//! the step rule keeps every step inside the joint limits (and the paper's 0 → 90° where a
//! joint has none), effort saturation and position-limit crossings are reported as the
//! recorded run shows them, and the Panda's waypoints go through IK within its limits.

use arm_codegen::control::design::{self, Law};
use arm_codegen::control::experiments::{self, step_endpoints, LqrControl};
use arm_codegen::control::simulate::{simulate, Control, Measurement, Plant, SimConfig};
use arm_codegen::model::Model;
use arm_tests::{workspace_root, Arm};

/// The Panda of models/panda.urdf with a hand-written controller section.
fn panda() -> Arm {
    let path = workspace_root().join("tests/fixtures/ron/panda_controller.ron");
    Arm::from_model(Model::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

/// The step run of joint `j` of `arm` by the experiment, and the same loop written out with
/// the scalar plant ([`Plant::advance`], the RK4 the simulation always had).
#[test]
fn batched_runs_equal_the_scalar_plant_to_the_bit() {
    let arm = Arm::new("sofyan3dof");
    let a = &arm.analysis;
    let ctl = a.model.controller.as_ref().unwrap();
    let w = &ctl.weights[ctl.default_weights];
    let cfg = SimConfig::step_test((1e-3, 5e-4, 0.3));
    let (q, r) = design::weights(w);
    let d = design::design(
        a,
        Law::Feedforward,
        &ctl.operating_q,
        &q,
        &r,
        Some(cfg.period),
    )
    .unwrap();
    for j in 0..3 {
        let (run, start, target) =
            experiments::step_run(a, Law::Feedforward, d.gain(), &cfg, j).unwrap();
        assert_eq!((start[j], target[j]), (0.0, std::f64::consts::FRAC_PI_2));
        let tg = target.clone();
        let mut law = LqrControl::new(
            a,
            Law::Feedforward,
            vec![(ctl.operating_q.clone(), d.gain().clone())],
            Box::new(move |_| (tg.clone(), vec![0.0; 3])),
        );
        let mut plant = Plant::new(a, &start, &[0.0; 3]);
        for (k, &t) in run.t.iter().enumerate() {
            assert_eq!(run.q[k], plant.q, "joint {j}'s run at t = {t}");
            assert_eq!(run.qd[k], plant.qd, "joint {j}'s run at t = {t}");
            let (u, _) = law.control(&Measurement {
                t,
                q: &plant.q.clone(),
                qd: &plant.qd.clone(),
            });
            assert_eq!(run.u[k], u);
            plant.advance(&u, cfg.period, 2).unwrap();
        }
    }
}

/// The stated rule on the Panda: each target lies inside the joint's range by at least a tenth
/// of it, the step is min(90°, 0.4 × range), and it starts at q*.
#[test]
fn every_step_stays_inside_the_joint_limits() {
    let arm = panda();
    let m = &arm.analysis.model;
    let q_star = &m.controller.as_ref().unwrap().operating_q;
    for j in 0..m.dof() {
        let (lo, hi, _) = m.joints[j].limits;
        let (start, target) = step_endpoints(m, q_star, j);
        let range = hi - lo;
        assert_eq!(start, *q_star, "joint {j} starts at q*");
        assert!(
            target[j] >= lo + 0.1 * range - 1e-12 && target[j] <= hi - 0.1 * range + 1e-12,
            "joint {j}: target {} in [{lo}, {hi}]",
            target[j]
        );
        let size = (target[j] - start[j]).abs();
        assert!((size - (0.4 * range).min(std::f64::consts::FRAC_PI_2)).abs() < 1e-12);
        for i in (0..m.dof()).filter(|&i| i != j) {
            assert_eq!(
                target[i], q_star[i],
                "joint {i} stays at q* in joint {j}'s step"
            );
        }
    }
}

/// The Panda's step runs clamp every input to the effort limits of the URDF, and the notes
/// say exactly what the record shows: the saturated ticks (|u| at the limit) times the period,
/// the first of them, a demand beyond the limit, and the first sample beyond a position limit.
#[test]
fn saturation_and_limit_notes_match_the_recorded_runs() {
    let arm = panda();
    let a = &arm.analysis;
    let ctl = a.model.controller.as_ref().unwrap();
    let cfg = SimConfig::step_test((1e-3, 1e-3, 1.0));
    let e = experiments::step_test(a, &ctl.weights[0], Law::Feedforward, &cfg).unwrap();
    let efforts: Vec<f64> = a.model.joints.iter().map(|j| j.limits.2).collect();
    let mut saturated_runs = 0;
    for (r, run) in e.runs.iter().enumerate() {
        for (i, &limit) in efforts.iter().enumerate() {
            assert!(
                run.u.iter().all(|u| u[i].abs() <= limit),
                "run {r}, joint {i}"
            );
            let at_limit: Vec<usize> = (0..run.t.len())
                .filter(|&k| run.u[k][i].abs() == limit)
                .collect();
            let note = run.notes.saturation.iter().find(|s| s.joint == i);
            match note {
                None => assert!(at_limit.is_empty(), "run {r}, joint {i}: unreported"),
                Some(s) => {
                    let duration = at_limit.len() as f64 * cfg.period;
                    assert!((s.duration - duration).abs() < 1e-9, "run {r}, joint {i}");
                    assert_eq!(s.first, run.t[at_limit[0]]);
                    assert!(s.peak_demand > limit && s.limit == limit);
                }
            }
        }
        saturated_runs += usize::from(!run.notes.saturation.is_empty());
        let crossing = run.q.iter().enumerate().find_map(|(k, q)| {
            (0..q.len()).find_map(|i| {
                let (lo, hi, _) = a.model.joints[i].limits;
                (q[i] < lo || q[i] > hi).then_some((run.t[k], i))
            })
        });
        let noted = run.notes.position_limit.as_ref().map(|c| (c.time, c.joint));
        assert_eq!(noted, crossing, "run {r}");
    }
    // A 90° step demands far more than 12 N·m of the wrist: saturation must show up.
    assert!(saturated_runs > 0);
}

/// A model without effort limits is not clamped, and a config's limits replace the model's.
#[test]
fn effort_limits_come_from_the_config_or_the_model() {
    let arm = Arm::new("sofyan3dof");
    let a = &arm.analysis;
    let ctl = a.model.controller.as_ref().unwrap();
    // The paper's arm needs the fast controller of the report (its fast modes).
    let mut cfg = SimConfig::step_test((1e-4, 1e-4, 0.05));
    let e = experiments::step_test(a, &ctl.weights[0], Law::Feedforward, &cfg).unwrap();
    assert!(e.runs.iter().all(|r| r.notes.saturation.is_empty()));
    let free = &e.runs[1];
    let limit = e.metrics[1].peak_torque / 2.0;
    cfg.torque_limits = Some(vec![limit; 3]);
    let e = experiments::step_test(a, &ctl.weights[0], Law::Feedforward, &cfg).unwrap();
    // Until the first demand beyond the limit the two runs are the same run.
    let k = free.u.iter().position(|u| u[1].abs() > limit).unwrap();
    let s = e.runs[1]
        .notes
        .saturation
        .iter()
        .find(|s| s.joint == 1)
        .unwrap();
    assert_eq!(s.first, free.t[k]);
    assert!(s.peak_demand >= free.u[k][1].abs() && s.limit == limit);
    assert!(e.runs[1].u.iter().all(|u| u[1].abs() <= limit));
}

/// Without a closed form, the waypoints go through the general IK, seeded from q* and then
/// from the previous waypoint: inside the limits, FK back on the target to 1e-6 m; the
/// waypoint run tracks them to a stated 1 mm with the hand-written weights.
#[test]
fn panda_waypoints_go_through_ik_within_the_limits() {
    let arm = panda();
    let a = &arm.analysis;
    let targets = experiments::waypoint_joints(a).unwrap();
    for (w, q) in a.model.waypoints.iter().zip(&targets) {
        for (j, v) in a.model.joints.iter().zip(q) {
            assert!((j.limits.0..=j.limits.1).contains(v), "{}: {v}", j.name);
        }
        let p = design::tool_position(a, q);
        let err = (0..3)
            .map(|i| (p[i] - w.xyz[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(err <= 1e-6, "waypoint {}: {err} m", w.name);
    }
    let ctl = a.model.controller.as_ref().unwrap();
    let mut cfg = SimConfig::new(0.0);
    cfg.period = ctl.sample_period;
    let e = experiments::waypoint_test(a, a, &ctl.weights[0], Law::Feedforward, &cfg, 1.0, 1.0)
        .unwrap();
    assert!(e.worst_error() < 1e-3, "{} m", e.worst_error());
}

/// `simulate` of one run equals the same run among several (`simulate_many` is one group).
#[test]
fn a_run_alone_equals_the_run_in_a_group() {
    let arm = panda();
    let a = &arm.analysis;
    let ctl = a.model.controller.as_ref().unwrap();
    let cfg = SimConfig::step_test((1e-3, 1e-3, 0.2));
    let e = experiments::step_test(a, &ctl.weights[0], Law::Feedforward, &cfg).unwrap();
    let j = 3;
    let tg = e.targets[j].clone();
    let mut law = LqrControl::new(
        a,
        Law::Feedforward,
        vec![(ctl.operating_q.clone(), e.gain.clone())],
        Box::new(move |_| (tg.clone(), vec![0.0; 7])),
    );
    let alone = simulate(a, &mut law, &e.starts[j], &[0.0; 7], &cfg).unwrap();
    assert_eq!(alone.q, e.runs[j].q);
    assert_eq!(alone.notes, e.runs[j].notes);
}
