//! Coulomb friction (`coulomb`, URDF `<dynamics friction>`): f·tanh(q̇/ε) with
//! ε = `COULOMB_WIDTH` in the inverse dynamics, h and the forward dynamics (so the simulation
//! plant), and not in the linearisation.

use arm_codegen::mechanics::{Form, FormChoice, COULOMB_WIDTH};
use arm_codegen::model::urdf::{self, ImportOptions};
use arm_codegen::model::{Model, ModelError};
use arm_codegen::program::Inputs;
use arm_codegen::{analyze_with, Analysis};
use arm_tests::{load_model, random_vec, rng};

const F: f64 = 0.35;

fn pendulum(coulomb: f64, form: Form) -> Analysis {
    let mut model = load_model("pendulum");
    model.joints[0].coulomb = coulomb;
    analyze_with(model, FormChoice::Only(form))
}

fn run(a: &Analysis, name: &str, inputs: &Inputs<'_>) -> Vec<f64> {
    a.functions
        .get(name)
        .unwrap()
        .run(inputs)
        .unwrap_or_else(|g| panic!("{name}: {g:?}"))
        .concat()
}

/// τ = m l² θ̈ + m g l cos θ + b θ̇ + f tanh(θ̇/ε) by hand, and the forward dynamics inverts it.
#[test]
fn the_pendulum_with_coulomb_friction_matches_hand_computation() {
    let (m, l, g, b) = (0.5, 0.4, 9.81, 0.01);
    for form in [Form::Lagrangian, Form::Recursive] {
        let a = pendulum(F, form);
        let mut r = rng(31);
        // Speeds well beyond ε (the force is ±f to 1e-4) and within it.
        for scale in [3.0, 3.0 * COULOMB_WIDTH] {
            for _ in 0..20 {
                let v = random_vec(&mut r, 3, 3.0);
                let (th, thd, thdd) = (v[0], v[1] * scale / 3.0, v[2]);
                let inputs = Inputs {
                    q: &[th],
                    qd: &[thd],
                    qdd: &[thdd],
                    ..Default::default()
                };
                let want = m * l * l * thdd
                    + m * g * l * th.cos()
                    + b * thd
                    + F * (thd / COULOMB_WIDTH).tanh();
                let got = run(&a, "inverse_dynamics", &inputs)[0];
                assert!(
                    (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                    "{form:?}: {got} vs {want}"
                );
                let h = run(&a, "nonlinear_effects", &inputs)[0];
                assert!((h - (want - m * l * l * thdd)).abs() <= 1e-13 * want.abs().max(1.0));
                let back = run(
                    &a,
                    "forward_dynamics",
                    &Inputs {
                        q: &[th],
                        qd: &[thd],
                        tau: &[got],
                        ..Default::default()
                    },
                )[0];
                assert!(
                    (back - thdd).abs() <= 1e-12 * thdd.abs().max(1.0),
                    "{form:?}: {back} vs {thdd}"
                );
            }
        }
        // Beyond 5ε the force is f·sign(θ̇) to 1e-4 of f.
        let at = |thd: f64| {
            let q = Inputs {
                q: &[0.3],
                qd: &[thd],
                qdd: &[0.0],
                ..Default::default()
            };
            run(&a, "inverse_dynamics", &q)[0]
                - run(&pendulum(0.0, form), "inverse_dynamics", &q)[0]
        };
        assert!((at(5.0 * COULOMB_WIDTH) - F).abs() < 1e-4 * F);
        assert!((at(-0.2) + F).abs() < 1e-12);
    }
}

/// The linearisation is that of the model without Coulomb friction, at every state.
#[test]
fn coulomb_friction_leaves_the_linearisation_unchanged() {
    let mut model = load_model("sofyan3dof");
    for (k, j) in model.joints.iter_mut().enumerate() {
        j.coulomb = 0.1 * (k + 1) as f64;
    }
    let mut plain = model.clone();
    for j in &mut plain.joints {
        j.coulomb = 0.0;
    }
    for form in [Form::Lagrangian, Form::Recursive] {
        let with = analyze_with(model.clone(), FormChoice::Only(form));
        let without = analyze_with(plain.clone(), FormChoice::Only(form));
        let mut r = rng(32);
        for _ in 0..10 {
            let (q, qd, tau) = (
                random_vec(&mut r, 3, 1.0),
                random_vec(&mut r, 3, 1.0),
                random_vec(&mut r, 3, 1.0),
            );
            let inputs = Inputs {
                q: &q,
                qd: &qd,
                tau: &tau,
                ..Default::default()
            };
            let (a, b) = (
                run(&with, "linearize", &inputs),
                run(&without, "linearize", &inputs),
            );
            arm_tests::assert_close(&format!("{form:?} linearize"), &a, &b, 1e-12);
            // … while the forward dynamics does feel it.
            let (fa, fb) = (
                run(&with, "forward_dynamics", &inputs),
                run(&without, "forward_dynamics", &inputs),
            );
            assert!(fa.iter().zip(&fb).any(|(x, y)| (x - y).abs() > 1e-3));
        }
    }
}

#[test]
fn urdf_dynamics_friction_is_imported_as_coulomb_friction() {
    let text = r#"<robot name="p"><link name="a"/>
<link name="b"><inertial><origin xyz="0.4 0 0"/><mass value="0.5"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><dynamics damping="0.01" friction="0.35"/></joint>
</robot>"#;
    let imported = urdf::import(text, "p.urdf", &ImportOptions::default()).unwrap();
    let ron = imported.to_ron();
    assert!(ron.contains("friction: 0.01, coulomb: 0.35"), "{ron}");
    assert!(!ron.contains("Dropped: the Coulomb"), "{ron}");
    let model = imported.into_model().unwrap();
    assert_eq!(
        (model.joints[0].friction, model.joints[0].coulomb),
        (0.01, 0.35)
    );
    let reread = Model::parse(&ron, "p.ron").unwrap();
    assert_eq!(reread.joints[0].coulomb, 0.35);
}

#[test]
fn negative_coulomb_friction_is_refused_at_its_field() {
    let text = r#"(name: "p", gravity: (0.0, -9.81, 0.0), links: [(name: "a"), (name: "b", mass: 1.0, com: (0.3, 0.0, 0.0))],
        joints: [(name: "j", parent: "a", child: "b", axis: (0.0, 0.0, 1.0), coulomb: -0.1)], end_effector: (link: "b"))"#;
    match Model::parse(text, "p.ron") {
        Err(ModelError::Invalid { problems, .. }) => {
            assert_eq!(problems.len(), 1);
            assert_eq!(problems[0].field, "joints[0].coulomb");
            assert_eq!(
                problems[0].message,
                "joint `j`: Coulomb friction must be non-negative, got -0.1"
            );
        }
        other => panic!("expected a validation problem, got {other:?}"),
    }
}

/// The simulation plant feels Coulomb friction: a pendulum without gravity or damping,
/// spinning at 1 rad/s, slows at the constant rate f / (m l²) (|θ̇| ≫ ε, so the force is f to
/// 1e-200), which RK4 integrates exactly: θ̇(t) = 1 − f t / (m l²), θ(t) = t − f t² / (2 m l²);
/// once stopped it stays stopped (the smooth sign is a stiff viscous term near rest).
#[test]
fn the_simulation_plant_slows_and_stops_under_coulomb_friction() {
    let (m, l) = (0.5, 0.4);
    for form in [Form::Lagrangian, Form::Recursive] {
        let mut model = load_model("pendulum");
        model.joints[0].coulomb = F;
        model.joints[0].friction = 0.0;
        model.gravity = [0.0; 3];
        let a = analyze_with(model, FormChoice::Only(form));
        let mut plant = arm_codegen::control::simulate::Plant::new(&a, &[0.0], &[1.0]);
        let t = 0.1;
        plant.advance(&[0.0], t, 1000).unwrap();
        let rate = F / (m * l * l);
        let (v, p) = (1.0 - rate * t, t - rate * t * t / 2.0);
        assert!(
            (plant.qd[0] - v).abs() <= 1e-12,
            "{form:?}: θ̇ {} vs {v}",
            plant.qd[0]
        );
        assert!(
            (plant.q[0] - p).abs() <= 1e-12,
            "{form:?}: θ {} vs {p}",
            plant.q[0]
        );
        // It stops at 1 / rate ≈ 0.23 s and stays there.
        plant.advance(&[0.0], 0.4, 4000).unwrap();
        assert!(
            plant.qd[0].abs() <= 1e-6,
            "{form:?}: still moving at {}",
            plant.qd[0]
        );
        let stop = 1.0 / (2.0 * rate);
        assert!(
            (plant.q[0] - stop).abs() <= 1e-3,
            "{form:?}: stopped at {} vs {stop}",
            plant.q[0]
        );
    }
}
