//! The joint-torque regressor Y and the base regressor Y_b against independent truths: Y·π
//! is the inverse dynamics of both derivation forms on every model; Y_b·β = Y·π for random
//! π; the base parameters' count is the rank of the stacked regressor (by SVD, not by the
//! Gram–Schmidt pass that chose them); a perturbation along a dropped combination changes no
//! torque; the pendulum's and the planar 2R arm's base parameters are the textbook ones.

use arm_codegen::mechanics::regressor::{standard_parameters, PER_JOINT};
use arm_codegen::mechanics::{Form, FormChoice};
use arm_codegen::model::Model;
use arm_codegen::program::regressor::{BaseParameters, Identification};
use arm_codegen::program::{Inputs, Lowered};
use arm_tests::{assert_close as close, workspace_root};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};

const MODELS: [&str; 5] = [
    "sofyan3dof.ron",
    "pendulum.ron",
    "planar2.ron",
    "ur5.urdf",
    "panda.urdf",
];

fn load(file: &str) -> Model {
    Model::load(workspace_root().join("models").join(file)).unwrap_or_else(|e| panic!("{e}"))
}

/// The model with friction, Coulomb friction and armature on every joint, so that every
/// column of Y is exercised.
fn geared(mut model: Model) -> Model {
    for (i, j) in model.joints.iter_mut().enumerate() {
        j.armature += 0.01 * (i + 1) as f64;
        j.friction += 0.02;
        j.coulomb += 0.05;
    }
    model
}

/// Seeded states q, q̇, q̈ in ±π, ±2, ±2.
fn states(n: usize, count: usize, seed: u64) -> Vec<[Vec<f64>; 3]> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let mut v = |s: f64| (0..n).map(|_| rng.gen_range(-s..s)).collect::<Vec<_>>();
            [v(3.1), v(2.0), v(2.0)]
        })
        .collect()
}

fn inputs<'a>(s: &'a [Vec<f64>; 3]) -> Inputs<'a> {
    Inputs {
        q: &s[0],
        qd: &s[1],
        qdd: &s[2],
        ..Default::default()
    }
}

/// Y as rows.
fn y(id: &Identification, s: &[Vec<f64>; 3]) -> Vec<Vec<f64>> {
    let flat = id.regressor.run(&inputs(s)).unwrap().remove(0);
    let cols = flat.len() / s[0].len();
    flat.chunks(cols).map(<[f64]>::to_vec).collect()
}

fn times(m: &[Vec<f64>], v: &[f64]) -> Vec<f64> {
    m.iter()
        .map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum())
        .collect()
}

fn identification(model: Model, form: FormChoice) -> (Lowered, Identification) {
    let mut lowered = Lowered::with_form(model, form);
    let id = lowered.identification();
    (lowered, id)
}

#[test]
fn regressor_times_parameters_is_the_inverse_dynamics_in_both_forms() {
    for file in MODELS {
        let model = geared(load(file));
        let pi = standard_parameters(&model);
        let forms = if file == "panda.urdf" {
            vec![Form::Recursive]
        } else {
            vec![Form::Lagrangian, Form::Recursive]
        };
        for form in forms {
            let (lowered, id) = identification(model.clone(), FormChoice::Only(form));
            let rnea = lowered.functions.get("inverse_dynamics").unwrap();
            for s in states(model.dof(), 6, 11) {
                let want = rnea.run(&inputs(&s)).unwrap().remove(0);
                close(
                    &format!("{file} {form:?}: Y·π"),
                    &times(&y(&id, &s), &pi),
                    &want,
                    1e-12,
                );
            }
        }
    }
}

#[test]
fn a_mimic_models_regressor_carries_the_mimic_joints_parameters() {
    // The gripper of the mimic tests: two independent joints, two mimic joints whose links
    // and friction act through their leaders, so Y has 13 columns per joint of the full tree.
    let text = include_str!("../../fixtures/pinocchio/mimic_gripper.urdf");
    let options = arm_codegen::model::urdf::ImportOptions::default();
    let model = arm_codegen::model::urdf::import(text, "gripper.urdf", &options)
        .and_then(|i| i.into_model())
        .unwrap_or_else(|e| panic!("{e}"));
    let model = geared(model);
    let full = model.with_mimics_as_joints();
    assert!(full.dof() > model.dof());
    let pi = standard_parameters(&model);
    assert_eq!(pi.len(), PER_JOINT * full.dof());
    for form in [Form::Lagrangian, Form::Recursive] {
        let (lowered, id) = identification(model.clone(), FormChoice::Only(form));
        let rnea = lowered.functions.get("inverse_dynamics").unwrap();
        for s in states(model.dof(), 6, 15) {
            let want = rnea.run(&inputs(&s)).unwrap().remove(0);
            close(
                &format!("gripper {form:?}: Y·π"),
                &times(&y(&id, &s), &pi),
                &want,
                1e-12,
            );
        }
    }
}

#[test]
fn base_regressor_times_base_parameters_is_regressor_times_parameters() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    for file in MODELS {
        let model = load(file);
        let n = model.dof();
        let (_, id) = identification(model, FormChoice::Only(Form::Recursive));
        let pi: Vec<f64> = (0..PER_JOINT * n)
            .map(|_| rng.gen_range(-1.0..1.0))
            .collect();
        let beta = id.parameters.values(&pi);
        for s in states(n, 4, 12) {
            let yb = id.base_regressor.run(&inputs(&s)).unwrap().remove(0);
            let rows: Vec<Vec<f64>> = yb.chunks(beta.len()).map(<[f64]>::to_vec).collect();
            close(
                &format!("{file}: Y_b·β"),
                &times(&rows, &beta),
                &times(&y(&id, &s), &pi),
                1e-10,
            );
        }
    }
}

/// The numerical rank of Y stacked at 60 random states, by SVD.
fn rank(id: &Identification, n: usize) -> usize {
    let rows: Vec<Vec<f64>> = states(n, 60, 13).iter().flat_map(|s| y(id, s)).collect();
    let cols = rows[0].len();
    let w = DMatrix::from_fn(rows.len(), cols, |r, c| rows[r][c]);
    // Columns scaled to unit norm, so that the parameters' units do not set the rank.
    let w = DMatrix::from_fn(w.nrows(), cols, |r, c| {
        let norm = w.column(c).norm();
        if norm > 0.0 {
            w[(r, c)] / norm
        } else {
            0.0
        }
    });
    let sv = w.singular_values();
    let max = sv.max();
    sv.iter().filter(|&&s| s > 1e-9 * max).count()
}

#[test]
fn base_parameter_count_is_the_rank_of_the_stacked_regressor() {
    for file in MODELS {
        let model = load(file);
        let n = model.dof();
        let (_, id) = identification(model, FormChoice::Only(Form::Recursive));
        assert_eq!(id.parameters.kept.len(), rank(&id, n), "{file}");
    }
}

/// Every direction that leaves β unchanged: a grouped parameter against the base parameter
/// it was grouped into, and an unidentifiable parameter alone.
fn null_directions(p: &BaseParameters, columns: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for row in &p.combinations {
        for &(d, coefficient) in &row[1..] {
            let mut v = vec![0.0; columns];
            v[d] = 1.0;
            // β_k gains `coefficient` from π_d; take it back from π_k.
            v[row[0].0] -= coefficient;
            // π_d may be grouped into several base parameters.
            for other in &p.combinations {
                if other[0].0 != row[0].0 {
                    if let Some(&(_, c)) = other[1..].iter().find(|(i, _)| *i == d) {
                        v[other[0].0] -= c;
                    }
                }
            }
            out.push(v);
        }
    }
    for &u in &p.unidentifiable {
        let mut v = vec![0.0; columns];
        v[u] = 1.0;
        out.push(v);
    }
    out
}

#[test]
fn dropped_combinations_change_no_torque() {
    for file in MODELS {
        let model = load(file);
        let n = model.dof();
        let (_, id) = identification(model, FormChoice::Only(Form::Recursive));
        let directions = null_directions(&id.parameters, PER_JOINT * n);
        assert!(
            !directions.is_empty(),
            "{file}: every model here has unidentifiable parameters"
        );
        for s in states(n, 3, 14) {
            let y = y(&id, &s);
            let scale: f64 = y.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
            for v in &directions {
                let change = times(&y, v).iter().map(|t| t * t).sum::<f64>().sqrt();
                assert!(
                    change <= 1e-11 * scale,
                    "{file}: a dropped direction moves τ by {change:e}"
                );
            }
        }
    }
}

fn names(p: &BaseParameters) -> Vec<String> {
    (0..p.kept.len()).map(|k| p.name(k)).collect()
}

#[test]
fn the_pendulums_base_parameters_are_izz_with_armature_mx_my_and_friction() {
    let (_, id) = identification(load("pendulum.ron"), FormChoice::Only(Form::Recursive));
    // Rotation about z alone: only izz (with the rotor's armature, which multiplies the same
    // q̈) and the first moments in the plane act; gravity along −y sees mx and my.
    assert_eq!(
        names(&id.parameters),
        ["bob.mx", "bob.my", "bob.izzR", "bob.fv", "bob.fc"]
    );
    let izz = &id.parameters.combinations[2];
    assert_eq!(izz.len(), 2);
    assert_eq!(id.parameters.standard_names[izz[1].0], "bob.ia");
    assert!((izz[1].1 - 1.0).abs() < 1e-12);
}

#[test]
fn the_planar_arms_base_parameters_are_the_textbook_ones() {
    let (_, id) = identification(load("planar2.ron"), FormChoice::Only(Form::Recursive));
    let p = &id.parameters;
    assert_eq!(
        names(p),
        [
            "link1.mxR",
            "link1.my",
            "link1.izzR",
            "link1.fv",
            "link1.fc",
            "link2.mx",
            "link2.my",
            "link2.izz",
            "link2.fv",
            "link2.fc",
            "link2.ia"
        ]
    );
    // With l1 = 0.5: MX1R = MX1 + l1·M2, ZZ1R = ZZ1 + Ia1 + l1²·M2 (Khalil's grouping of
    // the second link's mass into the first link).
    let grouped = |k: usize| -> Vec<(String, f64)> {
        p.combinations[k][1..]
            .iter()
            .map(|&(i, c)| (p.standard_names[i].clone(), c))
            .collect()
    };
    let near = |got: &[(String, f64)], want: &[(&str, f64)]| {
        assert_eq!(got.len(), want.len(), "{got:?}");
        for ((g, c), (w, d)) in got.iter().zip(want) {
            assert_eq!(g, w);
            assert!((c - d).abs() < 1e-10, "{g}: {c} against {d}");
        }
    };
    near(&grouped(0), &[("link2.m", 0.5)]);
    near(&grouped(2), &[("link1.ia", 1.0), ("link2.m", 0.25)]);
}
