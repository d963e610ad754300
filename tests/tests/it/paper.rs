//! The paper's arm (Sofyan et al. 2025, section 2.5): the derived M and G equal the printed
//! ones; the printed C·q̇ is right in rows 2 and 3 and wrong in row 1 (erratum E4 in
//! README.md), which independent checks — the Euler–Lagrange residual from finite differences
//! of L, and the power identity q̇ᵀCq̇ = ½q̇ᵀṀq̇ — expose; the printed Lagrangian (eq. 12) has
//! two more errata (E1, E2).
//!
//! The parameters below are typed from Table 1, independently of models/sofyan3dof.ron, so
//! these tests also check that the model file encodes the paper's arm.

use arm_tests::{along, central, random_vec, rng, Arm};
use nalgebra::{DMatrix, DVector};

const L1: f64 = 0.133;
const L2: f64 = 0.150;
const L3: f64 = 0.200;
const M1: f64 = 0.1495;
const M2: f64 = 0.0520;
const M3: f64 = 0.2820;
const P: f64 = 0.0750 / L2; // p·l2 = 0.0750 m
const Q: f64 = 0.1066 / L3; // q·l3 = 0.1066 m
const G: f64 = 9.81;

struct Trig {
    s2: f64,
    c2: f64,
    s3: f64,
    c3: f64,
    s23: f64,
    c23: f64,
}

fn trig(t: &[f64]) -> Trig {
    Trig {
        s2: t[1].sin(),
        c2: t[1].cos(),
        s3: t[2].sin(),
        c3: t[2].cos(),
        s23: (t[1] + t[2]).sin(),
        c23: (t[1] + t[2]).cos(),
    }
}

/// Section 2.5, M(θ) as printed.
fn paper_mass_matrix(t: &[f64]) -> DMatrix<f64> {
    let k = trig(t);
    let a = L2 * L2 * (M3 + M2 * P * P);
    let m11 = M3 * Q * Q * L3 * L3 * k.c23 * k.c23
        + 2.0 * M3 * Q * L2 * L3 * k.c23 * k.c2
        + a * k.c2 * k.c2;
    let m22 = M3 * Q * Q * L3 * L3 + 2.0 * M3 * Q * L2 * L3 * k.c3 + a;
    let m23 = M3 * Q * Q * L3 * L3 + M3 * Q * L2 * L3 * k.c3;
    let m33 = M3 * Q * Q * L3 * L3;
    DMatrix::from_row_slice(3, 3, &[m11, 0.0, 0.0, 0.0, m22, m23, 0.0, m23, m33])
}

/// Section 2.5, G(θ) as printed.
fn paper_gravity(t: &[f64]) -> DVector<f64> {
    let k = trig(t);
    DVector::from_vec(vec![
        0.0,
        (M3 + M2 * P) * G * L2 * k.c2 + M3 * Q * G * L3 * k.c23,
        M3 * Q * G * L3 * k.c23,
    ])
}

/// Section 2.5, C(θ, θ̇) (a vector: the paper's C is C·q̇) as printed; `corrected` applies E4.
fn paper_coriolis(t: &[f64], v: &[f64], corrected: bool) -> DVector<f64> {
    let k = trig(t);
    let a = L2 * L2 * (M3 + M2 * P * P);
    let b = M3 * Q * Q * L3 * L3;
    let e = M3 * Q * L2 * L3;
    // The printed factor of θ̇1θ̇2 has −2 m3 q l2 l3 sin(θ2 + θ3); the derivative of M11 gives
    // −2 m3 q l2 l3 sin(2θ2 + θ3).
    let term = if corrected {
        (2.0 * t[1] + t[2]).sin()
    } else {
        k.s23
    };
    let c11 = (-2.0 * b * k.c23 * k.s23 - 2.0 * e * term - 2.0 * a * k.c2 * k.s2) * v[0] * v[1]
        + (-2.0 * b * k.c23 * k.s23 - 2.0 * e * k.s23 * k.c2) * v[0] * v[2];
    let c21 = -e * k.s3 * v[2] * v[2] - 2.0 * e * k.s3 * v[1] * v[2]
        + (b * k.c23 * k.s23 + e * (2.0 * t[1] + t[2]).sin() + a * k.c2 * k.s2) * v[0] * v[0];
    let c31 = (b * k.c23 * k.s23 + e * k.s23 * k.c2) * v[0] * v[0] + e * k.s3 * v[1] * v[1];
    DVector::from_vec(vec![c11, c21, c31])
}

/// Eq. 12, the Lagrangian; `corrected` applies E1 (θ̇3² for the printed second θ̇2²) and E2
/// (the sign of the (m2p + m3)·g·l2·sin θ2 potential term).
fn paper_lagrangian(t: &[f64], v: &[f64], corrected: bool) -> f64 {
    let k = trig(t);
    let half_a = L2 * L2 / 2.0 * (M3 + M2 * P * P);
    let last_rate = if corrected { v[2] } else { v[1] };
    let sign = if corrected { -1.0 } else { 1.0 };
    (0.5 * M3 * Q * Q * L3 * L3 * k.c23 * k.c23
        + M3 * Q * L2 * L3 * k.c23 * k.c2
        + half_a * k.c2 * k.c2)
        * v[0]
        * v[0]
        + (0.5 * M3 * Q * Q * L3 * L3 + M3 * Q * L2 * L3 * k.c3 + half_a) * v[1] * v[1]
        + 0.5 * M3 * Q * Q * L3 * L3 * last_rate * last_rate
        + (M3 * Q * Q * L3 * L3 + M3 * Q * L2 * L3 * k.c3) * v[1] * v[2]
        - (M1 / 2.0 + M2 + M3) * G * L1
        + sign * (M2 * P + M3) * G * L2 * k.s2
        - M3 * Q * G * L3 * k.s23
}

fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-12)
}

fn states(seed: u64, count: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut r = rng(seed);
    (0..count)
        .map(|_| (random_vec(&mut r, 3, 3.1), random_vec(&mut r, 3, 2.0)))
        .collect()
}

#[test]
fn derived_mass_matrix_and_gravity_equal_the_printed_ones() {
    let arm = Arm::new("sofyan3dof");
    for (t, _) in states(30, 100) {
        let m = arm.mass_matrix(&t);
        let pm = paper_mass_matrix(&t);
        assert!(
            (&m - &pm).amax() <= 1e-15,
            "M at {t:?}: derived {m} printed {pm}"
        );
        let g = arm.gravity(&t);
        let pg = paper_gravity(&t);
        assert!(
            (&g - &pg).amax() <= 1e-14,
            "G at {t:?}: derived {g} printed {pg}"
        );
    }
}

#[test]
fn printed_coriolis_rows_two_and_three_are_right_row_one_is_not() {
    let arm = Arm::new("sofyan3dof");
    let mut wrong = 0;
    for (t, v) in states(31, 100) {
        let c = arm.coriolis(&t, &v);
        let printed = paper_coriolis(&t, &v, false);
        let corrected = paper_coriolis(&t, &v, true);
        let scale = c.amax().max(1e-9);
        assert!((c[1] - printed[1]).abs() <= 1e-12 * scale, "c21 at {t:?}");
        assert!((c[2] - printed[2]).abs() <= 1e-12 * scale, "c31 at {t:?}");
        assert!(
            rel(&corrected, &c) <= 1e-12,
            "corrected c11 at {t:?}: {corrected} vs {c}"
        );
        if (c[0] - printed[0]).abs() > 1e-3 * scale {
            wrong += 1;
        }
    }
    assert!(
        wrong >= 90,
        "the printed c11 differs at only {wrong} of 100 states"
    );
}

/// q̇ᵀ C(q, q̇) q̇ = ½ q̇ᵀ Ṁ q̇ for any correct Coriolis vector (Ṁ − 2C is skew), with Ṁ from a
/// central difference of the printed M along q̇: an independent check of the paper's vector.
#[test]
fn printed_c11_violates_the_power_identity() {
    let mut violations = 0;
    for (t, v) in states(32, 100) {
        let h = 1e-5;
        let mdot = (paper_mass_matrix(&along(&t, &v, h)) - paper_mass_matrix(&along(&t, &v, -h)))
            / (2.0 * h);
        let vv = DVector::from_column_slice(&v);
        let half_power = 0.5 * vv.dot(&(&mdot * &vv));
        let scale = mdot.amax() * vv.norm_squared() + 1e-9;
        let corrected = vv.dot(&paper_coriolis(&t, &v, true));
        assert!(
            (corrected - half_power).abs() < 1e-8 * scale,
            "corrected C fails at {t:?}"
        );
        let printed = vv.dot(&paper_coriolis(&t, &v, false));
        if (printed - half_power).abs() > 1e-3 * scale {
            violations += 1;
        }
    }
    assert!(
        violations >= 90,
        "printed c11 violated the identity at only {violations} of 100 states"
    );
}

/// Euler–Lagrange from finite differences of the *corrected* printed Lagrangian: equals the
/// derived M q̈ + C q̇ + G, and the printed C·q̇ misses it in row 1.
#[test]
fn euler_lagrange_of_the_lagrangian_confirms_the_erratum() {
    let arm = Arm::new("sofyan3dof");
    let mut r = rng(33);
    let mut row_one_misses = 0;
    for (t, v) in states(34, 30) {
        let a = random_vec(&mut r, 3, 3.0);
        let momentum = |t: &[f64], v: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|k| central(|w| paper_lagrangian(t, w, true), v, k, 1e-3))
                .collect()
        };
        let h = 1e-4;
        let path = |s: f64| {
            let ts: Vec<f64> = (0..3)
                .map(|i| t[i] + s * v[i] + 0.5 * s * s * a[i])
                .collect();
            let vs: Vec<f64> = (0..3).map(|i| v[i] + s * a[i]).collect();
            momentum(&ts, &vs)
        };
        let (pp, pm) = (path(h), path(-h));
        let el = DVector::from_fn(3, |k, _| {
            (pp[k] - pm[k]) / (2.0 * h) - central(|x| paper_lagrangian(x, &v, true), &t, k, 1e-5)
        });
        let derived = arm.inverse_dynamics(&t, &v, &a);
        assert!(
            (&el - &derived).amax() < 1e-6 * derived.amax().max(0.1),
            "EL {el} vs derived {derived}"
        );
        let acc = DVector::from_column_slice(&a);
        let printed =
            paper_mass_matrix(&t) * &acc + paper_coriolis(&t, &v, false) + paper_gravity(&t);
        assert!((el[1] - printed[1]).abs() < 1e-6 * derived.amax().max(0.1));
        assert!((el[2] - printed[2]).abs() < 1e-6 * derived.amax().max(0.1));
        if (el[0] - printed[0]).abs() > 1e-4 * derived.amax().max(0.1) {
            row_one_misses += 1;
        }
    }
    assert!(
        row_one_misses >= 25,
        "printed row 1 missed Euler–Lagrange at only {row_one_misses} of 30 states"
    );
}

#[test]
fn printed_lagrangian_has_two_errata() {
    let arm = Arm::new("sofyan3dof");
    for (t, v) in states(35, 50) {
        let derived = arm.lagrangian(&t, &v);
        let corrected = paper_lagrangian(&t, &v, true);
        assert!(
            (derived - corrected).abs() < 1e-13,
            "corrected eq. 12 {corrected} vs derived {derived}"
        );
        let printed = paper_lagrangian(&t, &v, false);
        assert!(
            (derived - printed).abs() > 1e-6,
            "printed eq. 12 should differ at {t:?}"
        );
    }
}

/// Section 2.6 linearises at x* with u* = 0, but G(θ*) ≠ 0 there, so f(x*, 0) ≠ 0: the arm
/// is not at rest and the "standard form" ẋ = Ax + Bu does not follow (erratum E5).
#[test]
fn zero_input_is_not_an_equilibrium_at_the_papers_operating_point() {
    let arm = Arm::new("sofyan3dof");
    let x_star = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
    let g = arm.gravity(&x_star);
    // At θ* the upper arm is horizontal and the forearm vertical: G2 = (m2 p + m3) g l2.
    assert!((g[1] - (M2 * P + M3) * G * L2).abs() < 1e-12);
    assert!(g[2].abs() < 1e-15);
    let qdd = arm.forward_dynamics(&x_star, &[0.0; 3], &[0.0; 3]).unwrap();
    assert!(qdd.amax() > 1.0, "q̈ at x*, u = 0: {qdd}");
    // The holding input u* = G(θ*) is an equilibrium.
    let held = arm
        .forward_dynamics(&x_star, &[0.0; 3], g.as_slice())
        .unwrap();
    assert!(held.amax() < 1e-12, "{held}");
}
