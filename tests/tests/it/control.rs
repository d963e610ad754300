//! Control on the paper's arm: the Riccati solutions are accurate and stabilising, x* with
//! u* = G(q*) is an equilibrium, the nonlinear closed loop decays as the linearisation
//! predicts, LQR's Pareto trade-off holds, and the waypoint test meets the paper's 1 cm.

use arm_codegen::control::design::{self, Law};
use arm_codegen::control::experiments::{self, LqrControl};
use arm_codegen::control::lqr;
use arm_codegen::control::simulate::{simulate, with_mass_error, with_payload, SimConfig};
use arm_codegen::model::NamedWeights;
use arm_tests::Arm;
use nalgebra::{DMatrix, DVector};

fn paper() -> Arm {
    Arm::new("sofyan3dof")
}

fn weight_sets(arm: &Arm) -> Vec<NamedWeights> {
    arm.analysis
        .model
        .controller
        .as_ref()
        .expect("controller")
        .weights
        .clone()
}

/// exp([[A, B], [0, 0]] T) = [[A_d, B_d], [0, I]]: the zero-order-hold discretisation.
fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    big.view_mut((0, n), (n, m)).copy_from(&(b * t));
    let e = big.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// max |AᵀP + PA − PBR⁻¹BᵀP + Q| and max |K − R⁻¹BᵀP|, relative to the size of Q and P.
fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &lqr::LqrSolution,
) -> f64 {
    let p = &s.p;
    let r_inv = r.clone().try_inverse().unwrap();
    let riccati = a.transpose() * p + p * a - p * b * &r_inv * b.transpose() * p + q;
    let gain = &s.k - &r_inv * b.transpose() * p;
    let scale = q.amax().max(p.amax());
    riccati.amax().max(gain.amax() * r.amax()) / scale
}

/// max |AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q| and the gain's, relative to the size of Q and P.
fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &lqr::LqrSolution,
) -> f64 {
    let p = &s.p;
    let inner = (r + b.transpose() * p * b).try_inverse().unwrap();
    let k = &inner * b.transpose() * p * a;
    let riccati = a.transpose() * p * a - p - a.transpose() * p * b * &k + q;
    let scale = q.amax().max(p.amax());
    riccati.amax().max((&s.k - k).amax() * r.amax()) / scale
}

#[test]
fn riccati_solutions_are_accurate_and_stabilising_for_every_weight_set() {
    let arm = paper();
    let ctl = arm.analysis.model.controller.clone().unwrap();
    for w in weight_sets(&arm) {
        let (q, r) = design::weights(&w);
        for law in [Law::Feedforward, Law::GravityCompensation] {
            let d = design::design(
                &arm.analysis,
                law,
                &ctl.operating_q,
                &q,
                &r,
                Some(ctl.sample_period),
            )
            .unwrap();
            // The residuals are computed here from A, B, Q, R and P, not read from the
            // solver; the discrete plant is the ZOH of (A, B) by the matrix exponential.
            let (ad, bd) = zoh(&d.model.a, &d.model.b, ctl.sample_period);
            let residuals = [
                care_residual(&d.model.a, &d.model.b, &q, &r, &d.continuous),
                dare_residual(&ad, &bd, &q, &r, d.discrete.as_ref().unwrap()),
            ];
            for ((kind, s), residual) in [
                ("CARE", &d.continuous),
                ("DARE", d.discrete.as_ref().unwrap()),
            ]
            .into_iter()
            .zip(residuals)
            {
                assert!(
                    residual <= 1e-10,
                    "{} {law:?} {kind}: residual {residual:e}",
                    w.name,
                );
                assert!((&s.p - s.p.transpose()).amax() <= 1e-12 * s.p.amax());
                let smallest = s.p.clone().symmetric_eigenvalues().min();
                assert!(
                    smallest >= -1e-12 * s.p.amax(),
                    "{} {kind}: P not PSD ({smallest:e})",
                    w.name
                );
                assert!(s.stabilising, "{} {law:?} {kind}", w.name);
            }
            assert!(d
                .continuous
                .closed_loop_eigenvalues
                .iter()
                .all(|l| l.re < 0.0));
            assert!(d
                .discrete
                .as_ref()
                .unwrap()
                .closed_loop_eigenvalues
                .iter()
                .all(|l| l.norm() < 1.0));
            // The DARE gain tends to the CARE gain as the period shrinks.
            let mut last = f64::INFINITY;
            for t in [1e-2, 1e-3, 1e-4, 1e-5] {
                let (ad, bd) = lqr::discretize(&d.model.a, &d.model.b, t);
                let kd = lqr::dare(&ad, &bd, &(&q * t), &(&r * t)).unwrap().k;
                let err = (&kd - &d.continuous.k).amax() / d.continuous.k.amax();
                assert!(
                    err < last,
                    "{}: DARE gain does not approach CARE gain at T = {t}",
                    w.name
                );
                last = err;
            }
            assert!(last < 1e-2, "{}: {last}", w.name);
        }
    }
}

#[test]
fn holding_input_makes_the_operating_point_an_equilibrium() {
    let arm = paper();
    let q_star = arm
        .analysis
        .model
        .controller
        .as_ref()
        .unwrap()
        .operating_q
        .clone();
    for law in [Law::Feedforward, Law::GravityCompensation] {
        let m = design::design_model(&arm.analysis, law, &q_star).unwrap();
        assert!(m.drift < 1e-13, "{law:?}: |f(x*, u*)| = {:e}", m.drift);
        // u* = G(q*), which the paper's u* = 0 is not.
        assert!((m.u_star[1] - arm.gravity(&q_star)[1]).abs() < 1e-15 && m.u_star[1] > 0.4);
    }
}

/// The feedforward law holding `target` at rest with one gain.
fn hold<'a>(arm: &'a Arm, target: &[f64], gain: &DMatrix<f64>) -> LqrControl<'a> {
    let tg = target.to_vec();
    LqrControl {
        model: &arm.analysis,
        law: Law::Feedforward,
        schedule: vec![(target.to_vec(), gain.clone())],
        reference: Box::new(move |_| (tg.clone(), vec![0.0; tg.len()])),
        feedforward: None,
    }
}

/// From a small offset, the nonlinear closed loop decays at the rate of the slowest
/// closed-loop eigenvalue of the linearisation.
#[test]
fn small_offsets_decay_as_the_linearisation_predicts() {
    let arm = paper();
    let ctl = arm.analysis.model.controller.clone().unwrap();
    let w = &ctl.weights[ctl.default_weights];
    let (q, r) = design::weights(w);
    let d = design::design(
        &arm.analysis,
        Law::Feedforward,
        &ctl.operating_q,
        &q,
        &r,
        Some(ctl.sample_period),
    )
    .unwrap();
    let disc = d.discrete.as_ref().unwrap();
    // The slowest discrete mode, as a continuous rate: ln|z| / T.
    let slowest = disc
        .closed_loop_eigenvalues
        .iter()
        .map(|z| z.norm())
        .fold(0.0_f64, f64::max);
    let predicted = slowest.ln() / ctl.sample_period;
    let target = ctl.operating_q.clone();
    let mut control = hold(&arm, &target, d.gain());
    let start = [target[0] + 1e-3, target[1] + 1e-3, target[2] - 1e-3];
    let mut cfg = SimConfig::new(6.0);
    cfg.period = ctl.sample_period;
    let run = simulate(&arm.analysis, &mut control, &start, &[0.0; 3], &cfg).unwrap();
    let err = |k: usize| {
        (0..3)
            .map(|i| (run.q[k][i] - target[i]).powi(2) + run.qd[k][i].powi(2))
            .sum::<f64>()
            .sqrt()
    };
    // Once the fast modes have died out, the error shrinks like exp(predicted · t).
    let (k1, k2) = (
        run.t.iter().position(|&t| t >= 3.0).unwrap(),
        run.t.len() - 1,
    );
    let measured = (err(k2) / err(k1)).ln() / (run.t[k2] - run.t[k1]);
    assert!(err(k2) < err(0), "the loop must converge");
    assert!(
        (measured - predicted).abs() < 0.03 * predicted.abs(),
        "decay rate {measured} vs slowest eigenvalue {predicted}"
    );
}

/// ∫ xᵀWx dt along ẋ = A_cl x from x0: x0ᵀ X x0 with A_clᵀX + XA_cl = −W.
fn quadratic_cost(acl: &DMatrix<f64>, w: &DMatrix<f64>, x0: &DVector<f64>) -> f64 {
    let n = acl.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let big = id.kronecker(&acl.transpose()) + acl.transpose().kronecker(&id);
    let rhs = DVector::from_iterator(n * n, w.iter().map(|v| -v));
    let x = DMatrix::from_column_slice(n, n, big.lu().solve(&rhs).unwrap().as_slice());
    (x0.transpose() * x * x0)[(0, 0)]
}

/// LQR's Pareto trade-off: scaling R by ρ > 1 (equivalently Q by 1/ρ) never increases the
/// control energy ∫uᵀR₀u and never decreases the state cost ∫xᵀQ₀x of the linearised loop.
#[test]
fn scaling_r_trades_state_cost_for_control_energy() {
    let arm = paper();
    let ctl = arm.analysis.model.controller.clone().unwrap();
    let x0 = DVector::from_vec(vec![0.3, -0.2, 0.25, 0.0, 0.1, -0.1]);
    for w in weight_sets(&arm) {
        let (q0, r0) = design::weights(&w);
        let mut last: Option<(f64, f64)> = None;
        for rho in [1.0, 1.5, 2.0, 4.0, 10.0] {
            let d = design::design(
                &arm.analysis,
                Law::Feedforward,
                &ctl.operating_q,
                &q0,
                &(&r0 * rho),
                None,
            )
            .unwrap();
            let k = &d.continuous.k;
            let acl = &d.model.a - &d.model.b * k;
            let ju = quadratic_cost(&acl, &(k.transpose() * &r0 * k), &x0);
            let jx = quadratic_cost(&acl, &q0, &x0);
            if let Some((pu, px)) = last {
                assert!(
                    ju <= pu * (1.0 + 1e-9),
                    "{}: ρ = {rho}: control energy rose {pu} → {ju}",
                    w.name
                );
                assert!(
                    jx >= px * (1.0 - 1e-9),
                    "{}: ρ = {rho}: state cost fell {px} → {jx}",
                    w.name
                );
            }
            last = Some((ju, jx));
        }
    }
}

/// The nonlinear arm shows the same direction: from the same offset of (0.3, −0.2, 0.25) rad
/// from x*, the loop with 4R spends less control energy ∫uᵀR₀u (on the deviation from the
/// holding torque) and more state cost ∫xᵀQ₀x, over a horizon long enough for both to settle.
#[test]
fn nonlinear_loop_shows_the_same_trade_off() {
    let arm = paper();
    let ctl = arm.analysis.model.controller.clone().unwrap();
    let base = ctl.weights[ctl.default_weights].clone();
    let (q0, r0) = design::weights(&base);
    let target = ctl.operating_q.clone();
    let g = design::gravity(&arm.analysis, &target);
    let cost = |rho: f64| {
        let d = design::design(
            &arm.analysis,
            Law::Feedforward,
            &target,
            &q0,
            &(&r0 * rho),
            Some(1e-3),
        )
        .unwrap();
        let mut control = hold(&arm, &target, d.gain());
        let cfg = SimConfig::step_test((1e-3, 1e-3, 40.0));
        let start = [target[0] + 0.3, target[1] - 0.2, target[2] + 0.25];
        let run = simulate(&arm.analysis, &mut control, &start, &[0.0; 3], &cfg).unwrap();
        let (mut ju, mut jx) = (0.0, 0.0);
        for k in 0..run.t.len() - 1 {
            let du = DVector::from_iterator(3, (0..3).map(|i| run.u[k][i] - g[i]));
            let dx = DVector::from_iterator(
                6,
                (0..3)
                    .map(|i| run.q[k][i] - target[i])
                    .chain((0..3).map(|i| run.qd[k][i])),
            );
            ju += (du.transpose() * &r0 * &du)[(0, 0)] * cfg.period;
            jx += (dx.transpose() * &q0 * &dx)[(0, 0)] * cfg.period;
        }
        (ju, jx)
    };
    let (ju1, jx1) = cost(1.0);
    let (ju4, jx4) = cost(4.0);
    assert!(ju4 < ju1, "control energy {ju1} → {ju4}");
    assert!(jx4 > jx1, "state cost {jx1} → {jx4}");
}

/// The model's waypoint weights and a simulation at its sample period.
fn waypoint_setup(arm: &Arm) -> (NamedWeights, SimConfig) {
    let ctl = arm.analysis.model.controller.clone().unwrap();
    let mut cfg = SimConfig::new(0.0);
    cfg.period = ctl.sample_period;
    (ctl.weights[ctl.waypoint_weights].clone(), cfg)
}

#[test]
fn waypoint_test_meets_one_centimetre_nominally_and_disturbed() {
    let arm = paper();
    let (w, mut cfg) = waypoint_setup(&arm);
    let w = &w;
    let nominal = experiments::waypoint_test(
        &arm.analysis,
        &arm.analysis,
        w,
        Law::Feedforward,
        &cfg,
        1.5,
        1.5,
    )
    .unwrap();
    assert_eq!(nominal.rows.len(), 7);
    for r in &nominal.rows {
        assert!(
            r.error().iter().all(|&e| e <= 1e-4),
            "nominal {}: {:?} m",
            r.name,
            r.error()
        );
    }
    let plant = arm_codegen::analyze(with_payload(&arm.analysis.model, 0.05));
    cfg.encoder_bits = Some(12);
    cfg.torque_limits = Some(vec![1.5; 3]);
    let disturbed =
        experiments::waypoint_test(&arm.analysis, &plant, w, Law::Feedforward, &cfg, 1.5, 1.5)
            .unwrap();
    for r in &disturbed.rows {
        assert!(
            r.error().iter().all(|&e| e <= 0.01),
            "disturbed {}: {:?} m",
            r.name,
            r.error()
        );
    }
    // The payload does show: the disturbed arm sags.
    assert!(disturbed.rows.iter().any(|r| r.error()[2] > 1e-3));
    // The paper's law (no gravity term) misses the requirement even nominally.
    let paper_law = experiments::waypoint_test(
        &arm.analysis,
        &arm.analysis,
        w,
        Law::PaperZeroInput,
        &SimConfig {
            encoder_bits: None,
            differenced_velocity: false,
            torque_limits: None,
            ..cfg.clone()
        },
        1.5,
        1.5,
    )
    .unwrap();
    assert!(
        paper_law
            .rows
            .iter()
            .any(|r| r.error().iter().any(|&e| e > 0.01)),
        "without gravity feedforward the arm should sag beyond 1 cm"
    );
}

/// Model-parameter errors: links 10 % lighter or heavier than the controller believes still
/// leave the tool within 1 cm of every waypoint.
#[test]
fn waypoint_test_tolerates_mass_errors() {
    let arm = paper();
    let (w, cfg) = waypoint_setup(&arm);
    let w = &w;
    for factor in [0.9, 1.1] {
        let plant = arm_codegen::analyze(with_mass_error(&arm.analysis.model, factor));
        let e =
            experiments::waypoint_test(&arm.analysis, &plant, w, Law::Feedforward, &cfg, 1.5, 1.5)
                .unwrap();
        for r in &e.rows {
            assert!(
                r.error().iter().all(|&x| x <= 0.01),
                "mass ×{factor}, waypoint {}: {:?} m",
                r.name,
                r.error()
            );
        }
        assert!(
            e.rows.iter().any(|r| r.error()[2] > 1e-4),
            "the error must show"
        );
    }
}
