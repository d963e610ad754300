//! Hand-derived base regressors for the tests: a 1-DOF pendulum and a planar 2R arm, each
//! with its total energy, so a test can check Y_b β against the energy balance
//! dE/dt = q̇ · (τ − friction) (independent of how the rows were derived).

use crate::identify::BaseRegressor;

const G: f64 = 9.81;
const EPS: f64 = 1e-3;

/// A pendulum about z with gravity along −y: β = [izz + ia, mx, my, fv, fc];
/// τ = β0 q̈ + g (mx cos q − my sin q) + fv q̇ + fc tanh(q̇/ε).
pub struct Pendulum;

impl BaseRegressor for Pendulum {
    fn dof(&self) -> usize {
        1
    }
    fn base_count(&self) -> usize {
        5
    }
    fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let (s, c) = q[0].sin_cos();
        out.copy_from_slice(&[qdd[0], G * c, -G * s, qd[0], (qd[0] / EPS).tanh()]);
    }
}

/// The pendulum's base parameter values used by the tests.
pub const PENDULUM_BETA: [f64; 5] = [0.02, 0.15, 0.01, 0.03, 0.05];

/// The pendulum's energy with friction-free base parameters `b`.
pub fn pendulum_energy(b: &[f64], q: &[f64], qd: &[f64]) -> f64 {
    0.5 * b[0] * qd[0] * qd[0] + G * (b[1] * q[0].sin() + b[2] * q[0].cos())
}

/// Link 1's length (m) of [`Planar2R`].
pub const L1: f64 = 0.3;

/// A planar arm, both axes along z, gravity along −y, link 2's frame at L1 along link 1's x.
/// β = [zz1R = izz1 + ia1 + m2 L1², mx1R = mx1 + m2 L1, my1, zz2, mx2, my2, ia2, fv1, fc1,
/// fv2, fc2].
pub struct Planar2R;

impl BaseRegressor for Planar2R {
    fn dof(&self) -> usize {
        2
    }
    fn base_count(&self) -> usize {
        11
    }
    fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (st, ct) = (q[0] + q[1]).sin_cos();
        let (v1, v2, a1, a2) = (qd[0], qd[1], qdd[0], qdd[1]);
        let (cor, acc) = (2.0 * v1 * v2 + v2 * v2, 2.0 * a1 + a2);
        let tanh = |v: f64| (v / EPS).tanh();
        out.copy_from_slice(&[
            a1,
            G * c1,
            -G * s1,
            a1 + a2,
            L1 * (c2 * acc - s2 * cor) + G * ct,
            -L1 * (s2 * acc + c2 * cor) - G * st,
            0.0,
            v1,
            tanh(v1),
            0.0,
            0.0,
            // Joint 2.
            0.0,
            0.0,
            0.0,
            a1 + a2,
            L1 * (c2 * a1 + s2 * v1 * v1) + G * ct,
            L1 * (c2 * v1 * v1 - s2 * a1) - G * st,
            a2,
            0.0,
            0.0,
            v2,
            tanh(v2),
        ]);
    }
}

/// The 2R arm's base parameter values used by the tests.
pub const PLANAR_BETA: [f64; 11] = [
    0.05, 0.2, 0.01, 0.02, 0.1, 0.005, 0.003, 0.05, 0.1, 0.04, 0.08,
];

/// The 2R arm's energy with friction-free base parameters `b`.
pub fn planar_energy(b: &[f64], q: &[f64], qd: &[f64]) -> f64 {
    let (v1, w) = (qd[0], qd[0] + qd[1]);
    let (s2, c2) = q[1].sin_cos();
    let th = q[0] + q[1];
    let kinetic = 0.5 * b[0] * v1 * v1
        + 0.5 * b[3] * w * w
        + L1 * v1 * w * (b[4] * c2 - b[5] * s2)
        + 0.5 * b[6] * qd[1] * qd[1];
    let potential = G * (b[1] * q[0].sin() + b[2] * q[0].cos() + b[4] * th.sin() + b[5] * th.cos());
    kinetic + potential
}
