//! Physics identities that any correct rigid-body model satisfies, checked on every model:
//! M symmetric positive definite, Ṁ − 2C skew-symmetric, the Euler–Lagrange equations, and
//! conservation of energy without input or friction.

use arm_tests::{along, central, model_names, random_vec, rng, scale_of, Arm};
use nalgebra::DVector;

/// M is symmetric positive definite. `mass_matrix` fills M_ij and M_ji from one expression, so
/// its symmetry is checked on M as the recursive form's inverse dynamics (Newton–Euler, which
/// knows nothing of symmetry) computes it, column by column: M e_j = τ(q, 0, e_j) − τ(q, 0, 0);
/// and that M must equal the model's own `mass_matrix`.
#[test]
fn mass_matrix_is_symmetric_positive_definite_away_from_singularities() {
    for name in model_names() {
        let arm = Arm::new(&name);
        let n = arm.dof();
        let mut recursive = arm.analysis.model.clone();
        recursive.derivation = arm_codegen::model::Derivation::Recursive;
        let newton_euler = Arm::from_model(recursive);
        let zero = vec![0.0; n];
        let mut r = rng(10);
        for _ in 0..200 {
            let q = random_vec(&mut r, n, 3.1);
            let m = arm.mass_matrix(&q);
            let bias = newton_euler.inverse_dynamics(&q, &zero, &zero);
            let columns = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                let mut e = zero.clone();
                e[j] = 1.0;
                newton_euler.inverse_dynamics(&q, &zero, &e)[i] - bias[i]
            });
            let scale = scale_of(&m, 1e-12);
            assert!(
                (&columns - columns.transpose()).amax() <= 1e-12 * scale,
                "{name}: M from Newton–Euler not symmetric at {q:?}:\n{columns}"
            );
            assert!(
                (&columns - &m).amax() <= 1e-12 * scale,
                "{name}: mass_matrix differs from the Newton–Euler columns at {q:?}:\n{m}\n{columns}"
            );
            // The paper's point-mass arm is singular where the horizontal reach of both masses
            // vanishes (tested below); random states stay away from that set almost surely.
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(
                eig.min() > 0.0,
                "{name}: M not positive definite at {q:?}: eigenvalues {eig}"
            );
            assert!(m.cholesky().is_some());
        }
    }
}

#[test]
fn paper_arm_mass_matrix_is_singular_pointing_straight_up() {
    let arm = Arm::new("sofyan3dof");
    let up = [0.4, std::f64::consts::FRAC_PI_2, 0.0];
    let m = arm.mass_matrix(&up);
    // M11 is the yaw inertia Σ m r², r the horizontal reach: zero when the arm is vertical.
    assert!(m[(0, 0)].abs() < 1e-18, "M11 = {}", m[(0, 0)]);
    assert!(m.clone().symmetric_eigen().eigenvalues.min() < 1e-18);
    let err = arm.forward_dynamics(&up, &[0.0; 3], &[0.0; 3]).unwrap_err();
    assert!(err.contains("singular"), "{err}");
    // Armature on the yaw joint removes the singularity.
    let mut model = arm.analysis.model.clone();
    model.joints[0].armature = 1e-4;
    let with_armature = Arm::from_model(model);
    assert!(with_armature
        .forward_dynamics(&up, &[0.0; 3], &[0.0; 3])
        .is_ok());
    assert!((with_armature.mass_matrix(&up)[(0, 0)] - 1e-4).abs() < 1e-18);
}

#[test]
fn mdot_minus_two_c_is_skew_symmetric() {
    for name in model_names() {
        let arm = Arm::new(&name);
        let n = arm.dof();
        let mut r = rng(11);
        for _ in 0..50 {
            let q = random_vec(&mut r, n, 3.0);
            let qd = random_vec(&mut r, n, 2.0);
            // Ṁ along the motion, by a central difference in time: dM/dt = Σ ∂M/∂q_k q̇_k.
            let h = 1e-5;
            let mdot = (arm.mass_matrix(&along(&q, &qd, h)) - arm.mass_matrix(&along(&q, &qd, -h)))
                / (2.0 * h);
            let c = arm.coriolis_matrix(&q, &qd);
            let s = &mdot - 2.0 * &c;
            let asym = (&s + s.transpose()).amax();
            // Central difference: truncation ~h²·|M'''|·|q̇|³ and rounding ~eps·|M|/h, both
            // ≈ 1e-11 of the larger of |M| and |Ṁ|.
            let scale = scale_of(&mdot, 0.0) + scale_of(&arm.mass_matrix(&q), 0.0);
            assert!(
                asym < 1e-8 * scale,
                "{name}: Ṁ − 2C + (Ṁ − 2C)ᵀ = {asym:e} (scale {scale:e}) at {q:?}"
            );
            // And the vector form agrees with the matrix: C(q, q̇) q̇.
            let cv = arm.coriolis(&q, &qd);
            let cm = c * DVector::from_column_slice(&qd);
            assert!((cv - cm).amax() < 1e-12 * scale.max(1.0));
        }
    }
}

/// d/dt ∂L/∂q̇ − ∂L/∂q, by finite differences of the interpreted Lagrangian only.
pub(crate) fn euler_lagrange(arm: &Arm, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
    let n = arm.dof();
    // ∂L/∂q̇ at (q, q̇): L is quadratic in q̇, so the central difference is exact up to rounding.
    let momentum = |q: &[f64], qd: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|k| central(|v| arm.lagrangian(q, v), qd, k, 1e-3))
            .collect()
    };
    // Along the path q(t) = q + t q̇ + ½t² q̈, q̇(t) = q̇ + t q̈, differentiate at t = 0.
    let h = 1e-4;
    let at = |t: f64| {
        let qt: Vec<f64> = (0..n)
            .map(|i| q[i] + t * qd[i] + 0.5 * t * t * qdd[i])
            .collect();
        let vt: Vec<f64> = (0..n).map(|i| qd[i] + t * qdd[i]).collect();
        momentum(&qt, &vt)
    };
    let (plus, minus) = (at(h), at(-h));
    DVector::from_fn(n, |k, _| {
        (plus[k] - minus[k]) / (2.0 * h) - central(|x| arm.lagrangian(x, qd), q, k, 1e-5)
    })
}

#[test]
fn euler_lagrange_residual_vanishes() {
    for name in model_names() {
        let arm = Arm::new(&name);
        let n = arm.dof();
        let mut r = rng(12);
        for _ in 0..25 {
            let q = random_vec(&mut r, n, 3.0);
            let qd = random_vec(&mut r, n, 2.0);
            let qdd = random_vec(&mut r, n, 5.0);
            let el = euler_lagrange(&arm, &q, &qd, &qdd);
            let friction: Vec<f64> = arm
                .analysis
                .model
                .joints
                .iter()
                .zip(&qd)
                .map(|(j, v)| j.friction * v)
                .collect();
            let tau = arm.inverse_dynamics(&q, &qd, &qdd) - DVector::from_vec(friction);
            let err = (&el - &tau).amax();
            // Nested differences: truncation ~h²·d³p/dt³ ≈ 1e-8, rounding ≈ eps·L/h² ≈ 1e-10.
            assert!(
                err < 1e-6 * tau.amax().max(0.1),
                "{name}: EL {el} vs M qdd + C qd + G {tau}"
            );
        }
    }
}

/// One RK4 step of the unforced, frictionless dynamics.
pub(crate) fn rk4(arm: &Arm, q: &[f64], qd: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
    let n = arm.dof();
    let tau = vec![0.0; n];
    let f = |q: &[f64], v: &[f64]| -> (Vec<f64>, Vec<f64>) {
        let a = arm.forward_dynamics(q, v, &tau).expect("regular state");
        (v.to_vec(), a.as_slice().to_vec())
    };
    let add = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(d).map(|(a, b)| a + s * b).collect()
    };
    let (k1q, k1v) = f(q, qd);
    let (k2q, k2v) = f(&add(q, &k1q, h / 2.0), &add(qd, &k1v, h / 2.0));
    let (k3q, k3v) = f(&add(q, &k2q, h / 2.0), &add(qd, &k2v, h / 2.0));
    let (k4q, k4v) = f(&add(q, &k3q, h), &add(qd, &k3v, h));
    let step = |x: &[f64], a: &[f64], b: &[f64], c: &[f64], d: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| x[i] + h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]))
            .collect()
    };
    (
        step(q, &k1q, &k2q, &k3q, &k4q),
        step(qd, &k1v, &k2v, &k3v, &k4v),
    )
}

#[test]
fn energy_is_conserved_without_input_or_friction() {
    for name in model_names() {
        let mut model = arm_tests::load_model(&name);
        for j in &mut model.joints {
            j.friction = 0.0;
            // A little armature keeps the paper's arm away from its singular M (M11 = 0 when
            // vertical), which a free swing can pass close to.
            j.armature = j.armature.max(1e-4);
        }
        let arm = Arm::from_model(model);
        let n = arm.dof();
        let mut r = rng(13);
        let (mut q, mut qd) = (random_vec(&mut r, n, 1.0), random_vec(&mut r, n, 1.0));
        let energy = |q: &[f64], qd: &[f64]| arm.kinetic_energy(q, qd) + arm.potential_energy(q);
        let e0 = energy(&q, &qd);
        let (h, steps) = (1e-3, 2000);
        let mut t_max: f64 = 0.0;
        let mut drift: f64 = 0.0;
        for _ in 0..steps {
            (q, qd) = rk4(&arm, &q, &qd, h);
            t_max = t_max.max(arm.kinetic_energy(&q, &qd));
            drift = drift.max((energy(&q, &qd) - e0).abs());
        }
        // RK4's global error is O(h⁴): with h = 1 ms and the arms' fastest motions at tens of
        // rad/s, (ωh)⁴ ≈ 1e-7 per unit time; over 2 s the drift must stay below 1e-6 of the
        // largest kinetic energy reached (the energy that sloshes between T and V).
        assert!(
            drift <= 1e-6 * t_max,
            "{name}: energy drift {drift:e} vs max kinetic energy {t_max:e}"
        );
        assert!(t_max > 0.0);
        eprintln!(
            "{name}: energy drift {drift:e}, max T {t_max:e}, ratio {:e}",
            drift / t_max
        );
    }
}
