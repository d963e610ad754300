//! The joint-torque regressor Y(q, q̇, q̈) (τ = Y π, 13 standard parameters per joint) against
//! Pinocchio's `computeJointTorqueRegressor` for the UR5 and the Franka Panda: fixtures
//! `tests/fixtures/pinocchio/regressor_<model>.json`, written by
//! `tools/oracle/regressor_fixtures.py` (Pinocchio's n × 10n, its standard parameters π, rnea,
//! and τ with chosen friction and armature).
//!
//! [`check_regressor`] compares a regressor of armgen's (n × 13n, armgen's joint order) with
//! them, [`check_prior`] standard parameters (13 per joint) with Pinocchio's π: here the
//! lowered `regressor` program and `mechanics::regressor::standard_parameters`.

use arm_codegen::identify::PER_JOINT;
use arm_codegen::mechanics::COULOMB_WIDTH;
use arm_codegen::model::Model;
use arm_tests::{assert_close, workspace_root};
use serde_json::Value;

/// Pinocchio's parameters per body: m, m·c, inertia about the joint frame's origin.
const PINOCCHIO: usize = 10;

/// One state of a fixture, in the fixture's (Pinocchio's) joint order.
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// n × 10n, row-major.
    regressor: Vec<f64>,
    rnea: Vec<f64>,
    tau_friction: Vec<f64>,
}

/// A regressor fixture.
struct Fixture {
    model: String,
    joint_names: Vec<String>,
    /// π: 10 per joint.
    parameters: Vec<f64>,
    /// Per joint: viscous, Coulomb friction and armature (the fixture's choice, not the model's).
    friction: [Vec<f64>; 3],
    states: Vec<State>,
}

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        other => vec![other.as_f64().expect("a number")],
    }
}

fn load_fixture(name: &str) -> Fixture {
    let path = workspace_root().join(format!("tests/fixtures/pinocchio/regressor_{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let fx: Value = serde_json::from_str(&text).expect("fixture JSON");
    assert_eq!(
        fx["friction"]["coulomb_width"].as_f64(),
        Some(COULOMB_WIDTH)
    );
    let states = fx["states"].as_array().unwrap().iter().map(|s| State {
        q: numbers(&s["q"]),
        qd: numbers(&s["qd"]),
        qdd: numbers(&s["qdd"]),
        regressor: numbers(&s["regressor"]),
        rnea: numbers(&s["rnea"]),
        tau_friction: numbers(&s["tau_friction"]),
    });
    Fixture {
        model: fx["model"].as_str().unwrap().to_string(),
        joint_names: fx["joint_names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect(),
        parameters: numbers(&fx["parameters"]),
        friction: ["fv", "fc", "ia"].map(|k| numbers(&fx["friction"][k])),
        states: states.collect(),
    }
}

fn mat_vec(m: &[f64], cols: usize, v: &[f64]) -> Vec<f64> {
    m.chunks(cols)
        .map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum())
        .collect()
}

impl Fixture {
    fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// π with armgen's 13 per joint: Pinocchio's ten, then fv, fc, ia.
    fn standard_parameters(&self) -> Vec<f64> {
        (0..self.dof())
            .flat_map(|j| {
                let ten = &self.parameters[PINOCCHIO * j..PINOCCHIO * (j + 1)];
                ten.iter()
                    .copied()
                    .chain(self.friction.iter().map(move |f| f[j]))
            })
            .collect()
    }

    /// The n × 13n regressor Pinocchio's gives with the friction and armature columns added by
    /// hand: joint j's are zero except in row j, where they are q̇_j, tanh(q̇_j / ε), q̈_j.
    fn extended(&self, s: &State) -> Vec<f64> {
        let n = self.dof();
        let mut y = vec![0.0; n * PER_JOINT * n];
        for r in 0..n {
            for j in 0..n {
                let at = r * PER_JOINT * n + PER_JOINT * j;
                let from = r * PINOCCHIO * n + PINOCCHIO * j;
                y[at..at + PINOCCHIO].copy_from_slice(&s.regressor[from..from + PINOCCHIO]);
            }
            let at = r * PER_JOINT * n + PER_JOINT * r + PINOCCHIO;
            y[at..at + 3].copy_from_slice(&[s.qd[r], (s.qd[r] / COULOMB_WIDTH).tanh(), s.qdd[r]]);
        }
        y
    }
}

#[test]
fn pinocchio_regressor_times_its_parameters_is_its_rnea() {
    for name in ["ur5", "panda"] {
        let fx = load_fixture(name);
        let n = fx.dof();
        let pi = fx.standard_parameters();
        for (k, s) in fx.states.iter().enumerate() {
            let at = format!("{name} state {k}");
            let y_pi = mat_vec(&s.regressor, PINOCCHIO * n, &fx.parameters);
            assert_close(&format!("{at}: Y π = rnea"), &y_pi, &s.rnea, 1e-10);
            let with_friction = mat_vec(&fx.extended(s), PER_JOINT * n, &pi);
            assert_close(
                &format!("{at}: Y π = τ with friction and armature"),
                &with_friction,
                &s.tau_friction,
                1e-10,
            );
        }
    }
}

fn load_model(fx: &Fixture) -> Model {
    Model::load(workspace_root().join(&fx.model)).unwrap_or_else(|e| panic!("{e}"))
}

/// Armgen's joint i is the fixture's joint `order[i]`.
fn joint_order(model: &Model, fx: &Fixture) -> Vec<usize> {
    let order: Vec<usize> = model
        .joints
        .iter()
        .map(|j| {
            fx.joint_names
                .iter()
                .position(|n| *n == j.name)
                .unwrap_or_else(|| panic!("{}: joint {} not in the fixture", fx.model, j.name))
        })
        .collect();
    assert_eq!(order.len(), fx.dof(), "{}: joint count", fx.model);
    order
}

/// Compares `prior` (13 standard parameters per joint in armgen's joint order, as
/// `identify::Parameters::prior`) with the fixture's π for the model as written: the first ten
/// of each joint to 1e-12 (norm-wise relative), and friction and armature zero (the UR5's and
/// the Panda's URDFs have none). `model` must be the fixture's model.
fn check_prior(name: &str, model: &Model, prior: &[f64]) {
    let fx = load_fixture(name);
    assert_eq!(
        prior.len(),
        PER_JOINT * fx.dof(),
        "{name}: the prior's size"
    );
    for (i, &f) in joint_order(model, &fx).iter().enumerate() {
        let at = format!("{name}: {}'s standard parameters", model.joints[i].name);
        let block = &prior[PER_JOINT * i..PER_JOINT * (i + 1)];
        let want = &fx.parameters[PINOCCHIO * f..PINOCCHIO * (f + 1)];
        assert_close(&at, &block[..PINOCCHIO], want, 1e-12);
        assert_eq!(block[PINOCCHIO..], [0.0; 3], "{at}: friction and armature");
    }
}

/// Compares `regressor` (q, q̇, q̈ in armgen's joint order ↦ Y row-major n × 13n, rows and
/// parameter blocks in armgen's joint order, 13 per joint as `identify::STANDARD_SUFFIXES`)
/// with the fixture `regressor_<name>.json` at every state: the first ten columns of each joint
/// against Pinocchio's, the friction and armature columns against q̇_j, tanh(q̇_j / ε), q̈_j, to
/// 1e-10 (norm-wise relative); and Y π (fixture π, friction and armature) against the fixture's
/// τ. `model` must be the fixture's model (its joint names give the order).
fn check_regressor(
    name: &str,
    model: &Model,
    regressor: impl Fn(&[f64], &[f64], &[f64]) -> Vec<f64>,
) {
    let fx = load_fixture(name);
    let n = fx.dof();
    let order = joint_order(model, &fx);
    let to_armgen = |v: &[f64]| order.iter().map(|&f| v[f]).collect::<Vec<f64>>();
    let pi = fx.standard_parameters();
    let pi_armgen: Vec<f64> = order
        .iter()
        .flat_map(|&f| pi[PER_JOINT * f..PER_JOINT * (f + 1)].to_vec())
        .collect();
    for (k, s) in fx.states.iter().enumerate() {
        let got = regressor(&to_armgen(&s.q), &to_armgen(&s.qd), &to_armgen(&s.qdd));
        assert_eq!(got.len(), n * PER_JOINT * n, "{name}: the regressor's size");
        let want = fx.extended(s);
        let reordered: Vec<f64> = (0..n * PER_JOINT * n)
            .map(|e| {
                let (r, c) = (e / (PER_JOINT * n), e % (PER_JOINT * n));
                want[order[r] * PER_JOINT * n + order[c / PER_JOINT] * PER_JOINT + c % PER_JOINT]
            })
            .collect();
        assert_close(&format!("{name} state {k}: Y"), &got, &reordered, 1e-10);
        let tau = mat_vec(&got, PER_JOINT * n, &pi_armgen);
        assert_close(
            &format!("{name} state {k}: Y π"),
            &tau,
            &to_armgen(&s.tau_friction),
            1e-10,
        );
    }
}

#[test]
fn armgens_regressor_and_standard_parameters_match_pinocchios() {
    for name in ["ur5", "panda"] {
        let model = load_model(&load_fixture(name));
        let prior = arm_codegen::mechanics::regressor::standard_parameters(&model);
        check_prior(name, &model, &prior);
        let mut lowered = arm_codegen::program::Lowered::new(model.clone());
        let id = lowered.identification();
        check_regressor(name, &model, |q, qd, qdd| {
            let inputs = arm_codegen::program::Inputs {
                q,
                qd,
                qdd,
                ..Default::default()
            };
            id.regressor.run(&inputs).unwrap().remove(0)
        });
    }
}
