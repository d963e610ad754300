//! The recursive derivation (RNEA, CRBA, LDLᵀ forward dynamics, linearisation by
//! differentiating the recursive DAG) against independent truths: Pinocchio's numbers for the
//! UR5 and the Franka Panda (fixtures written by tools/oracle/pinocchio_fixtures.py), a
//! hand-derived cart-pole (a prismatic joint), central finite differences of the forward
//! dynamics, and the Lagrangian form on every model where both exist.

use arm_codegen::expr::{ExprId, SignalKind, Symbol};
use arm_codegen::mechanics::{Form, FormChoice};
use arm_codegen::model::Model;
use arm_codegen::program::Inputs;
use arm_codegen::{analyze_with, Analysis};
use arm_tests::{assert_close as close, workspace_root};
use serde_json::Value;

fn load(file: &str) -> Model {
    Model::load(workspace_root().join("models").join(file)).unwrap_or_else(|e| panic!("{e}"))
}

fn run(a: &Analysis, name: &str, inputs: &Inputs<'_>) -> Vec<Vec<f64>> {
    a.functions
        .get(name)
        .unwrap_or_else(|| panic!("no function {name}"))
        .run(inputs)
        .unwrap_or_else(|g| panic!("{name}: {g:?}"))
}

/// Seeded states: q, q̇, q̈, τ with entries in ±1.5, ±2, ±2, ±5.
fn states(n: usize, count: usize) -> Vec<[Vec<f64>; 4]> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    (0..count)
        .map(|_| {
            let mut v = |s: f64| (0..n).map(|_| rng.gen_range(-s..s)).collect::<Vec<_>>();
            [v(1.5), v(2.0), v(2.0), v(5.0)]
        })
        .collect()
}

/// Every model file in models/ that the Lagrangian form derives within its budget.
fn models_with_both_forms() -> Vec<&'static str> {
    vec!["sofyan3dof.ron", "pendulum.ron", "planar2.ron", "ur5.urdf"]
}

#[test]
fn lagrangian_and_recursive_forms_agree_on_every_model() {
    // Each model as written, and with rotor inertia (armature) and friction on every joint.
    let variants = models_with_both_forms().into_iter().flat_map(|file| {
        let plain = load(file);
        let mut geared = plain.clone();
        for (i, j) in geared.joints.iter_mut().enumerate() {
            j.armature += 0.01 * (i + 1) as f64;
            j.friction += 0.02;
        }
        [(file, plain), (file, geared)]
    });
    for (file, model) in variants {
        let n = model.dof();
        let lag = analyze_with(model.clone(), FormChoice::Only(Form::Lagrangian));
        let rec = analyze_with(model, FormChoice::Only(Form::Recursive));
        assert!(
            lag.derivation.stopped.is_none(),
            "{file}: Lagrangian form stopped"
        );
        assert_eq!(lag.derivation.dynamics.form, Form::Lagrangian);
        assert_eq!(rec.derivation.dynamics.form, Form::Recursive);
        for [q, qd, qdd, tau] in states(n, 6) {
            let x: Vec<f64> = q.iter().chain(&qd).copied().collect();
            let inputs = Inputs {
                q: &q,
                qd: &qd,
                qdd: &qdd,
                tau: &tau,
                x: &x,
                x_ref: &x,
                g_ref: &tau,
                ..Default::default()
            };
            for p in &lag.functions.programs {
                if p.name == "inverse_kinematics" {
                    continue;
                }
                let (Ok(x), Ok(y)) = (
                    p.run(&inputs),
                    rec.functions.get(&p.name).unwrap().run(&inputs),
                ) else {
                    panic!("{file}: {} failed a guard", p.name);
                };
                let scale = x.iter().flatten().fold(1.0_f64, |m, v| m.max(v.abs()));
                for (a, b) in x.iter().flatten().zip(y.iter().flatten()) {
                    assert!(
                        (a - b).abs() <= 1e-12 * scale,
                        "{file}: {} differs: {a} (Lagrangian) vs {b} (recursive)",
                        p.name
                    );
                }
            }
        }
    }
}

/// Every number of a JSON number, vector or matrix, row-major.
fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        other => vec![other.as_f64().expect("a number")],
    }
}

/// Pinocchio's M, nle, G, C·q̇, RNEA, ABA and the ABA derivatives (as `linearize`'s blocks and as
/// `aba_derivatives`) at the fixtures' states,
/// against every form armgen derives for the model.
fn check_against_pinocchio(file: &str, fixture: &str) {
    let text = std::fs::read_to_string(
        workspace_root()
            .join("tests/fixtures/pinocchio")
            .join(fixture),
    )
    .expect("fixture");
    let fx: Value = serde_json::from_str(&text).expect("fixture JSON");
    let model = load(file);
    let n = model.dof();
    let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    let want: Vec<&str> = fx["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, want, "{file}: joint order");
    let mut forms = vec![analyze_with(
        model.clone(),
        FormChoice::Only(Form::Recursive),
    )];
    let lag = analyze_with(model, FormChoice::Only(Form::Lagrangian));
    if lag.derivation.dynamics.form == Form::Lagrangian {
        forms.push(lag);
    }
    for a in &forms {
        let form = a.derivation.dynamics.form.name();
        for (s, st) in fx["states"].as_array().unwrap().iter().enumerate() {
            let (q, qd, qdd, tau) = (
                numbers(&st["q"]),
                numbers(&st["qd"]),
                numbers(&st["qdd"]),
                numbers(&st["tau"]),
            );
            let inputs = Inputs {
                q: &q,
                qd: &qd,
                qdd: &qdd,
                tau: &tau,
                ..Default::default()
            };
            // A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]], B = [[0], [M⁻¹]]: the lower blocks.
            let lin = run(a, "linearize", &inputs);
            let lower_a = |col0: usize| -> Vec<f64> {
                (0..n * n)
                    .map(|e| lin[0][(n + e / n) * 2 * n + col0 + e % n])
                    .collect()
            };
            let ours = |name: &str| run(a, name, &inputs)[0].clone();
            // Pinocchio's computeABADerivatives (ddq_dq, ddq_dv, Minv) as one function.
            let derivatives = run(a, "aba_derivatives", &inputs);
            for (what, got, key) in [
                ("M", ours("mass_matrix"), "M"),
                ("nle", ours("nonlinear_effects"), "nle"),
                ("G", ours("gravity"), "G"),
                ("C·q̇", ours("coriolis"), "coriolis"),
                ("RNEA", ours("inverse_dynamics"), "rnea"),
                ("ABA", ours("forward_dynamics"), "aba"),
                ("tool position", ours("forward_kinematics"), "fk_tool"),
                (
                    "tool Jacobian",
                    ours("end_effector_jacobian"),
                    "jacobian_tool",
                ),
                ("∂q̈/∂q", lower_a(0), "daba_dq"),
                ("∂q̈/∂q̇", lower_a(n), "daba_dqd"),
                ("∂q̈/∂τ", lin[1][n * n..].to_vec(), "daba_dtau"),
                ("aba_derivatives ∂q̈/∂q", derivatives[0].clone(), "daba_dq"),
                ("aba_derivatives ∂q̈/∂q̇", derivatives[1].clone(), "daba_dqd"),
                ("aba_derivatives M⁻¹", derivatives[2].clone(), "daba_dtau"),
            ] {
                let at = format!("{file} {form} state {s} {what}");
                close(&at, &got, &numbers(&st[key]), 1e-10);
            }
        }
    }
}

#[test]
fn ur5_matches_pinocchio_in_both_forms() {
    check_against_pinocchio("ur5.urdf", "ur5.json");
}

#[test]
fn panda_matches_pinocchio() {
    check_against_pinocchio("panda.urdf", "panda.json");
}

/// A cart of mass M on a rail along x (prismatic) carrying a pendulum of mass m at distance
/// l, turning about z, gravity −y. With θ measured from the +x axis (the bob at
/// (x + l cos θ, l sin θ)), Lagrange gives by hand:
/// M(q) = [[M + m, −m l sin θ], [−m l sin θ, m l²]], C q̇ = [−m l cos θ θ̇², 0],
/// G = [0, m g l cos θ].
#[test]
fn cart_pole_with_a_prismatic_joint_matches_its_closed_form() {
    let (cart, bob, l, g) = (1.5, 0.4, 0.7, 9.81);
    let text = format!(
        r#"(
        name: "cart_pole",
        gravity: (0.0, -{g}, 0.0),
        links: [(name: "rail"), (name: "cart", mass: {cart}), (name: "pole", mass: {bob}, com: ({l}, 0.0, 0.0))],
        joints: [
            (name: "slide", kind: Prismatic, parent: "rail", child: "cart", axis: (1.0, 0.0, 0.0)),
            (name: "swing", parent: "cart", child: "pole", axis: (0.0, 0.0, 1.0)),
        ],
        end_effector: (link: "pole", point: ({l}, 0.0, 0.0)),
    )"#
    );
    let model = Model::parse(&text, "cart_pole.ron").unwrap_or_else(|e| panic!("{e}"));
    for form in [Form::Lagrangian, Form::Recursive] {
        let a = analyze_with(model.clone(), FormChoice::Only(form));
        assert_eq!(a.derivation.dynamics.form, form);
        for [q, qd, qdd, _] in states(2, 5) {
            let inputs = Inputs {
                q: &q,
                qd: &qd,
                qdd: &qdd,
                ..Default::default()
            };
            let (s, c) = q[1].sin_cos();
            let m = [cart + bob, -bob * l * s, -bob * l * s, bob * l * l];
            let cq = [-bob * l * c * qd[1] * qd[1], 0.0];
            let gv = [0.0, bob * g * l * c];
            let name = form.name();
            close(
                &format!("{name} M"),
                &run(&a, "mass_matrix", &inputs)[0],
                &m,
                1e-13,
            );
            close(
                &format!("{name} C·q̇"),
                &run(&a, "coriolis", &inputs)[0],
                &cq,
                1e-13,
            );
            close(
                &format!("{name} G"),
                &run(&a, "gravity", &inputs)[0],
                &gv,
                1e-13,
            );
            let tau: Vec<f64> = (0..2)
                .map(|i| m[2 * i] * qdd[0] + m[2 * i + 1] * qdd[1] + cq[i] + gv[i])
                .collect();
            close(
                &format!("{name} ID"),
                &run(&a, "inverse_dynamics", &inputs)[0],
                &tau,
                1e-13,
            );
        }
    }
}

/// ∂q̈/∂x and ∂q̈/∂τ of `linearize` against central differences of `forward_dynamics`.
fn linearize_matches_central_differences(file: &str) {
    let model = load(file);
    let n = model.dof();
    let a = analyze_with(model, FormChoice::Auto);
    let fd = |q: &[f64], qd: &[f64], tau: &[f64]| -> Vec<f64> {
        run(
            &a,
            "forward_dynamics",
            &Inputs {
                q,
                qd,
                tau,
                ..Default::default()
            },
        )[0]
        .clone()
    };
    for [q, qd, _, tau] in states(n, 2) {
        let lin = run(
            &a,
            "linearize",
            &Inputs {
                q: &q,
                qd: &qd,
                tau: &tau,
                ..Default::default()
            },
        );
        let h = 1e-6;
        for k in 0..3 * n {
            let shifted = |d: f64| {
                let (mut q2, mut qd2, mut tau2) = (q.clone(), qd.clone(), tau.clone());
                match k / n {
                    0 => q2[k % n] += d,
                    1 => qd2[k % n] += d,
                    _ => tau2[k % n] += d,
                }
                fd(&q2, &qd2, &tau2)
            };
            let (plus, minus) = (shifted(h), shifted(-h));
            let numeric: Vec<f64> = plus
                .iter()
                .zip(&minus)
                .map(|(p, m)| (p - m) / (2.0 * h))
                .collect();
            let symbolic: Vec<f64> = (0..n)
                .map(|i| {
                    if k < 2 * n {
                        lin[0][(n + i) * 2 * n + k]
                    } else {
                        lin[1][(n + i) * n + k - 2 * n]
                    }
                })
                .collect();
            let scale = numeric.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            for (s, d) in symbolic.iter().zip(&numeric) {
                assert!(
                    (s - d).abs() <= 1e-6 * scale,
                    "{file}: column {k}: symbolic {s} vs central difference {d}"
                );
            }
        }
    }
}

#[test]
fn ur5_linearization_matches_central_differences() {
    linearize_matches_central_differences("ur5.urdf");
}

#[test]
fn panda_linearization_matches_central_differences() {
    linearize_matches_central_differences("panda.urdf");
}

/// The per-function choice keeps the cheaper form and records both counts.
#[test]
fn each_function_takes_the_cheaper_form() {
    let a = analyze_with(load("ur5.urdf"), FormChoice::Auto);
    assert!(!a.functions.choices.is_empty());
    for c in &a.functions.choices {
        assert_eq!(c.candidates.len(), 2, "{}: both forms lowered", c.function);
        let best = c
            .candidates
            .iter()
            .min_by_key(|(_, o)| o.cost())
            .expect("two candidates");
        assert_eq!(
            c.candidates
                .iter()
                .find(|(f, _)| *f == c.chosen)
                .unwrap()
                .1
                .cost(),
            best.1.cost(),
            "{}",
            c.function
        );
        assert_eq!(
            a.functions.get(&c.function).unwrap().op_counts(),
            c.candidates.iter().find(|(f, _)| *f == c.chosen).unwrap().1
        );
    }
    // A 7-joint arm with general axes stops the Lagrangian form at its budget.
    let panda = analyze_with(load("panda.urdf"), FormChoice::Auto);
    assert!(panda.derivation.stopped.is_some());
    assert!(panda
        .functions
        .choices
        .iter()
        .all(|c| c.chosen == Form::Recursive));
}

/// A model file can force the recursive form (`derivation: Recursive`).
#[test]
fn a_model_file_forces_the_recursive_form() {
    let text = std::fs::read_to_string(workspace_root().join("models/planar2.ron")).unwrap();
    let forced = text.replacen("gravity:", "derivation: Recursive,\n    gravity:", 1);
    let model = Model::parse(&forced, "planar2.ron").unwrap_or_else(|e| panic!("{e}"));
    let a = arm_codegen::analyze(model);
    assert_eq!(a.derivation.dynamics.form, Form::Recursive);
    assert!(a.derivation.alternative.is_none());
    assert!(a
        .functions
        .choices
        .iter()
        .all(|c| c.chosen == Form::Recursive));
}

/// Expressions of an analysis' pool at (q, q̇, τ).
fn eval_at(a: &Analysis, exprs: &[ExprId], q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
    a.derivation.pool.eval_many(exprs, &|sym: Symbol| {
        let i = sym.index as usize;
        match sym.kind {
            SignalKind::Q => q[i],
            SignalKind::Qd => qd[i],
            SignalKind::Tau => tau[i],
            _ => 0.0,
        }
    })
}

/// The articulated-body forward dynamics against Pinocchio's ABA (the variant that the
/// function set emits for long chains, where it is cheaper than the LDLᵀ of M).
#[test]
fn articulated_body_forward_dynamics_matches_pinocchio() {
    for (file, fixture) in [("ur5.urdf", "ur5.json"), ("panda.urdf", "panda.json")] {
        let text = std::fs::read_to_string(
            workspace_root()
                .join("tests/fixtures/pinocchio")
                .join(fixture),
        )
        .unwrap();
        let fx: Value = serde_json::from_str(&text).unwrap();
        let a = analyze_with(load(file), FormChoice::Only(Form::Recursive));
        let (qdd, pivots) = a
            .derivation
            .dynamics
            .articulated
            .clone()
            .expect("recursive form");
        for (s, st) in fx["states"].as_array().unwrap().iter().enumerate() {
            let (q, qd, tau) = (numbers(&st["q"]), numbers(&st["qd"]), numbers(&st["tau"]));
            let got = eval_at(&a, &qdd, &q, &qd, &tau);
            let d = eval_at(&a, &pivots, &q, &qd, &tau);
            assert!(
                d.iter().all(|&x| x > 0.0),
                "{file} state {s}: articulated inertias {d:?}"
            );
            close(
                &format!("{file} state {s} ABA"),
                &got,
                &numbers(&st["aba"]),
                1e-10,
            );
        }
    }
}

/// The articulated-body forward dynamics equals M⁻¹(τ − h) from the composite-rigid-body M
/// and the Newton–Euler h (independent algorithms) on a 10-joint spatial chain with
/// friction and on a cart-pole (a prismatic joint).
#[test]
fn articulated_bodies_equal_the_mass_matrix_solve_on_a_long_chain_and_a_cart_pole() {
    let n = 10;
    let mut links = String::from("(name: \"base\"),");
    let mut joints = String::new();
    for k in 1..=n {
        links += &format!("(name: \"l{k}\", mass: 1.0, com: (0.1, 0.01, 0.02), inertia: (ixx: 0.004, iyy: 0.005, izz: 0.006, ixy: 0.0001, ixz: -0.0002, iyz: 0.0003)),");
        let parent = if k == 1 {
            "base".to_string()
        } else {
            format!("l{}", k - 1)
        };
        let axis = ["(0.0, 0.0, 1.0)", "(0.0, 1.0, 0.0)", "(1.0, 0.0, 0.0)"][(k - 1) % 3];
        joints += &format!("(name: \"j{k}\", parent: \"{parent}\", child: \"l{k}\", origin: (xyz: (0.2, 0.0, 0.05), rpy: (0.3, 0.0, 0.0)), axis: {axis}, friction: 0.05),");
    }
    let text = format!("(name: \"chain\", gravity: (0.0, 0.0, -9.81), links: [{links}], joints: [{joints}], end_effector: (link: \"l{n}\"))");
    let long = Model::parse(&text, "chain.ron").unwrap_or_else(|e| panic!("{e}"));
    // A prismatic joint too: the cart-pole of `cart_pole_with_a_prismatic_joint_…`.
    let cart_pole = Model::parse(
        r#"(name: "cart_pole", gravity: (0.0, -9.81, 0.0),
            links: [(name: "rail"), (name: "cart", mass: 1.5), (name: "pole", mass: 0.4, com: (0.7, 0.0, 0.0))],
            joints: [(name: "slide", kind: Prismatic, parent: "rail", child: "cart", axis: (1.0, 0.0, 0.0), friction: 0.2),
                     (name: "swing", parent: "cart", child: "pole", axis: (0.0, 0.0, 1.0))],
            end_effector: (link: "pole"))"#,
        "cart_pole.ron",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    for model in [long, cart_pole] {
        let n = model.dof();
        let a = analyze_with(model, FormChoice::Only(Form::Recursive));
        let (qdd, _) = a
            .derivation
            .dynamics
            .articulated
            .clone()
            .expect("recursive form");
        for [q, qd, _, tau] in states(n, 3) {
            let inputs = Inputs {
                q: &q,
                qd: &qd,
                tau: &tau,
                ..Default::default()
            };
            let got = eval_at(&a, &qdd, &q, &qd, &tau);
            let m = nalgebra::DMatrix::from_row_slice(n, n, &run(&a, "mass_matrix", &inputs)[0]);
            let h = nalgebra::DVector::from_vec(run(&a, "nonlinear_effects", &inputs)[0].clone());
            let rhs = nalgebra::DVector::from_vec(tau.clone()) - h;
            let want = m.cholesky().expect("M positive definite").solve(&rhs);
            close(
                &format!("{}: ABA vs M⁻¹(τ − h)", a.model.name),
                &got,
                want.as_slice(),
                1e-11,
            );
        }
    }
}
