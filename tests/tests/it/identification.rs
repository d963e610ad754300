//! Identification end to end, on the models' real base regressors (the lowered programs):
//!
//! - a log computed from the true arm's own inverse dynamics along an excitation trajectory
//!   (exact q̇, q̈ columns, no noise) gives back the true arm's base parameters to 1e-8;
//! - the loop closed on the paper's arm: a true arm that differs from the model (a 50 g
//!   payload, link masses +20 %, −20 %, +20 %, rotor inertia), excited in simulation with
//!   12-bit encoders and actuation noise, identified; the identified model is physically
//!   consistent, its gravity parameters are the true arm's, and the controller designed on it
//!   puts the true arm's tool closer to the waypoints than the one designed on the model.

use arm_codegen::control::design::Law;
use arm_codegen::control::experiments::waypoint_test;
use arm_codegen::control::simulate::{with_link_errors, with_payload, SimConfig};
use arm_codegen::identify::experiment::{self, Conditions};
use arm_codegen::identify::model::{apply, joint_limits, Setup};
use arm_codegen::identify::{
    consistent_fit, design_excitation, fit, is_physically_consistent, samples, ConsistentOptions,
    Derivatives, ExciteOptions, Fourier, Log,
};
use arm_codegen::mechanics::regressor::standard_parameters;
use arm_codegen::model::Model;
use arm_codegen::program::{Inputs, Lowered};
use arm_tests::workspace_root;

fn load(file: &str) -> Model {
    Model::load(workspace_root().join("models").join(file)).unwrap_or_else(|e| panic!("{e}"))
}

/// The paper's arm as it "really" is.
fn true_arm(model: &Model) -> Model {
    let m = with_link_errors(model, &[1.2, 0.8, 1.2], &[2e-4; 3]);
    with_payload(&m, 0.05)
}

/// An excitation trajectory of the model, with a small search budget (the test's time).
fn excitation(setup: &Setup) -> Fourier {
    let options = ExciteOptions {
        budget: 4000,
        ..ExciteOptions::default()
    };
    let beta = setup.parameters.base_values(&setup.parameters.prior);
    let limits = joint_limits(&setup.lowered.model);
    design_excitation(&setup.regressor, &beta, &limits, &options)
        .unwrap()
        .trajectory
}

fn names(model: &Model) -> Vec<String> {
    model.joints.iter().map(|j| j.name.clone()).collect()
}

#[test]
fn an_exact_log_gives_back_the_true_base_parameters() {
    for file in ["sofyan3dof.ron", "ur5.urdf"] {
        let model = load(file);
        let truth = true_arm_of(&model);
        let setup = Setup::new(model.clone());
        let f = excitation(&setup);
        let id = Lowered::new(truth.clone());
        let rnea = id.functions.get("inverse_dynamics").unwrap();
        let n = model.dof();
        let head = ["q", "qd", "qdd", "tau"]
            .iter()
            .flat_map(|p| (1..=n).map(move |j| format!("{p}{j}")))
            .collect::<Vec<_>>()
            .join(",");
        let mut csv = format!("t,{head}\n");
        for s in f.sample(50.0) {
            let inputs = Inputs {
                q: &s.q,
                qd: &s.qd,
                qdd: &s.qdd,
                ..Default::default()
            };
            let tau = rnea.run(&inputs).unwrap().remove(0);
            let row: Vec<String> = [&s.q, &s.qd, &s.qdd, &tau]
                .iter()
                .flat_map(|v| v.iter().map(|x| format!("{x:e}")))
                .collect();
            csv += &format!("{:e},{}\n", s.t, row.join(","));
        }
        let log = Log::parse(&csv, "exact.csv", &names(&model)).unwrap();
        let (data, filter) = samples(&log, Derivatives { cutoff: None }).unwrap();
        assert!(filter.is_none(), "q̇ and q̈ are given: nothing is filtered");
        let fitted = fit(&setup.regressor, &setup.parameters, &data).unwrap();
        let want = setup.parameters.base_values(&standard_parameters(&truth));
        let scale = want.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for (k, (got, want)) in fitted.beta.iter().zip(&want).enumerate() {
            assert!(
                (got - want).abs() <= 1e-8 * scale,
                "{file}: {} = {got:e}, true {want:e}",
                setup.parameters.base_name(k)
            );
        }
    }
}

/// A true arm for any model: every moving link 10 % heavier, rotor inertia and friction on
/// every joint.
fn true_arm_of(model: &Model) -> Model {
    let n = model.dof();
    let mut m = with_link_errors(model, &vec![1.1; n], &vec![1e-3; n]);
    for (j, joint) in m.joints.iter_mut().enumerate() {
        joint.friction += 0.01 * (j + 1) as f64;
        joint.coulomb += 0.02;
    }
    m
}

/// The largest tool error over the waypoints (m) with the controller designed on `design`
/// driving the true arm `plant`.
fn waypoint_error(design: &Model, plant: &Lowered) -> f64 {
    let analysis = Lowered::new(design.clone());
    let ctl = design.controller.as_ref().unwrap();
    let mut config = SimConfig::new(0.0);
    config.period = ctl.sample_period;
    config.encoder_bits = Some(12);
    config.differenced_velocity = true;
    let weights = &ctl.weights[ctl.waypoint_weights];
    let e = waypoint_test(
        &analysis,
        plant,
        weights,
        Law::from(ctl.form),
        &config,
        1.5,
        1.5,
    )
    .unwrap();
    e.rows
        .iter()
        .map(|r| r.error().iter().map(|v| v * v).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
}

#[test]
fn the_loop_closes_on_the_paper_arm() {
    let model = load("sofyan3dof.ron");
    let truth = true_arm(&model);
    let setup = Setup::new(model.clone());
    let f = excitation(&setup);
    let plant = Lowered::new(truth.clone());
    let conditions = |duration: f64, seed: u64| Conditions {
        duration,
        period: 0.01,
        encoder_bits: Some(12),
        torque_noise: 0.005,
        seed,
    };
    let simulated = |c: Conditions| {
        let run = experiment::run(&setup.lowered, &plant, &f, &c).unwrap();
        Log::parse(
            &experiment::to_csv(&run, "simulated"),
            "sim.csv",
            &names(&model),
        )
        .unwrap()
    };
    let (fit_log, held_log) = (
        simulated(conditions(60.0, 1)),
        simulated(conditions(20.0, 2)),
    );
    let derivatives = Derivatives { cutoff: None };
    let (data, _) = samples(&fit_log, derivatives).unwrap();
    let fitted = fit(&setup.regressor, &setup.parameters, &data).unwrap();
    let consistent = consistent_fit(&fitted, &setup.parameters, &ConsistentOptions::default());
    assert!(is_physically_consistent(&consistent.pi));
    // The gravity parameters (the first moments the controller's G uses) are the true arm's
    // within 1 %; the held-out log's torques are predicted within 0.05 N·m RMS per joint
    // (the actuation noise is 0.005 N·m; the rest is the encoders' steps through the filter
    // and the torque held over each 10 ms period).
    let truth_beta = setup.parameters.base_values(&standard_parameters(&truth));
    for name in ["upper_arm.mxR", "forearm.mx"] {
        let k = (0..setup.parameters.base_count())
            .find(|&k| setup.parameters.base_name(k) == name)
            .unwrap();
        let (got, want) = (consistent.beta[k], truth_beta[k]);
        assert!(
            (got - want).abs() <= 0.01 * want.abs(),
            "{name}: {got} against {want}"
        );
    }
    let (held, _) = samples(&held_log, derivatives).unwrap();
    for rms in fitted.validate(&setup.regressor, &held) {
        assert!(rms < 0.05, "held-out RMS {rms} N·m");
    }
    // The controller designed on the identified model puts the tool closer to every
    // waypoint than the one designed on the model.
    let identified = apply(&model, &consistent.pi);
    let (before, after) = (
        waypoint_error(&model, &plant),
        waypoint_error(&identified, &plant),
    );
    eprintln!(
        "paper arm: largest waypoint error {before:.4} m before identification, {after:.4} m after"
    );
    assert!(
        after < 0.5 * before,
        "waypoint error {after} m after, {before} m before"
    );
}

#[test]
fn the_batched_base_regressor_is_the_scalar_one_to_the_bit() {
    use arm_codegen::identify::BaseRegressor;
    let setup = Setup::new(load("panda.urdf"));
    let reg = &setup.regressor;
    let (n, r) = (reg.dof(), reg.base_count());
    // 11 states: one full batch of 8 lanes and a partial one.
    let states: Vec<f64> = (0..11 * n)
        .map(|i| ((i * 7919) % 1000) as f64 / 400.0 - 1.2)
        .collect();
    let (qd, qdd): (Vec<f64>, Vec<f64>) = states.iter().map(|v| (0.5 * v, -0.3 * v)).unzip();
    let mut block = vec![0.0; 11 * n * r];
    reg.eval_block(&states, &qd, &qdd, &mut block);
    for k in 0..11 {
        let at = k * n..(k + 1) * n;
        let mut one = vec![0.0; n * r];
        reg.eval(&states[at.clone()], &qd[at.clone()], &qdd[at], &mut one);
        assert_eq!(one, block[k * n * r..(k + 1) * n * r], "state {k}");
    }
}
