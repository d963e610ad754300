//! Hand-derived base regressors for the fits' tests: a 1-DOF pendulum and a planar 2R arm,
//! with their base parameters as combinations of the standard ones, and trajectories to
//! sample them along, and their energies (for the excitation tests' power balance).
//! Independent of armgen's derivation: the equations are derived below.

use super::filter::Samples;
use super::{BaseRegressor, Fourier, Parameters, PER_JOINT, STANDARD_SUFFIXES};
use crate::mechanics::COULOMB_WIDTH;

/// Gravity (m/s²), along −y of the base.
pub const G: f64 = 9.81;

/// Standard-parameter index of `suffix` for joint `j`.
pub fn index(j: usize, suffix: &str) -> usize {
    j * PER_JOINT + STANDARD_SUFFIXES.iter().position(|s| *s == suffix).unwrap()
}

fn standard_names(dof: usize) -> Vec<String> {
    (0..dof)
        .flat_map(|j| {
            STANDARD_SUFFIXES
                .iter()
                .map(move |s| format!("link{}.{s}", j + 1))
        })
        .collect()
}

/// A pendulum turning about z, gravity along −y, its link frame at the pivot. The link's
/// centre of mass R(q) c is at height cx sin q + cy cos q, so V = g (mx sin q + my cos q) and
/// τ = (izz + ia) q̈ + g (mx cos q − my sin q) + fv q̇ + fc tanh(q̇/ε).
/// Base parameters: izzR = izz + ia, mx, my, fv, fc.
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
        out.copy_from_slice(&[qdd[0], G * c, -G * s, qd[0], (qd[0] / COULOMB_WIDTH).tanh()]);
    }
}

/// The pendulum's parameters with prior `prior` (13 values).
pub fn pendulum_parameters(prior: Vec<f64>) -> Parameters {
    let i = |s| index(0, s);
    Parameters {
        dof: 1,
        standard_names: standard_names(1),
        prior,
        base: vec![
            vec![(i("izz"), 1.0), (i("ia"), 1.0)],
            vec![(i("mx"), 1.0)],
            vec![(i("my"), 1.0)],
            vec![(i("fv"), 1.0)],
            vec![(i("fc"), 1.0)],
        ],
    }
}

/// Link 1's length: link 2's frame is at x = L1 in link 1's frame.
pub const L1: f64 = 0.4;

/// A planar 2R arm, both axes along z, gravity along −y, each link frame at its joint.
///
/// With h = L1 (mx2 cos q2 − my2 sin q2): M11 = izz1 + ia1 + m2 L1² + izz2 + 2h,
/// M12 = izz2 + h, M22 = izz2 + ia2; with h' = ∂h/∂q2 the Christoffel symbols give
/// τ1 ∋ h' (2 q̇1 q̇2 + q̇2²), τ2 ∋ −h' q̇1²; V = g (mx1 s1 + my1 c1 + m2 L1 s1 + mx2 s12 +
/// my2 c12). Base parameters (Khalil's grouping): ZZ1R = izz1 + ia1 + L1² m2,
/// MX1R = mx1 + L1 m2, MY1, ZZ2, MX2, MY2, IA2, FV1, FC1, FV2, FC2.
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
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (v1, v2, a1, a2) = (qd[0], qd[1], qdd[0], qdd[1]);
        let coriolis1 = 2.0 * v1 * v2 + v2 * v2;
        let sign = |v: f64| (v / COULOMB_WIDTH).tanh();
        let row1 = [
            a1,
            G * c1,
            -G * s1,
            a1 + a2,
            L1 * c2 * (2.0 * a1 + a2) - L1 * s2 * coriolis1 + G * c12,
            -L1 * s2 * (2.0 * a1 + a2) - L1 * c2 * coriolis1 - G * s12,
            0.0,
            v1,
            sign(v1),
            0.0,
            0.0,
        ];
        let row2 = [
            0.0,
            0.0,
            0.0,
            a1 + a2,
            L1 * c2 * a1 + L1 * s2 * v1 * v1 + G * c12,
            -L1 * s2 * a1 + L1 * c2 * v1 * v1 - G * s12,
            a2,
            0.0,
            0.0,
            v2,
            sign(v2),
        ];
        out[..11].copy_from_slice(&row1);
        out[11..].copy_from_slice(&row2);
    }
}

/// The 2R arm's parameters with prior `prior` (26 values).
pub fn planar_parameters(prior: Vec<f64>) -> Parameters {
    let (i, k) = (|s| index(0, s), |s| index(1, s));
    Parameters {
        dof: 2,
        standard_names: standard_names(2),
        prior,
        base: vec![
            vec![(i("izz"), 1.0), (i("ia"), 1.0), (k("m"), L1 * L1)],
            vec![(i("mx"), 1.0), (k("m"), L1)],
            vec![(i("my"), 1.0)],
            vec![(k("izz"), 1.0)],
            vec![(k("mx"), 1.0)],
            vec![(k("my"), 1.0)],
            vec![(k("ia"), 1.0)],
            vec![(i("fv"), 1.0)],
            vec![(i("fc"), 1.0)],
            vec![(k("fv"), 1.0)],
            vec![(k("fc"), 1.0)],
        ],
    }
}

/// One physically consistent link: mass `m`, centre of mass `c`, and a solid box of half
/// sides `half` about the centre of mass, as the 10 standard inertial parameters about the
/// link frame's origin (parallel axis theorem), followed by friction and armature.
pub fn link(m: f64, c: [f64; 3], half: [f64; 3], friction: [f64; 3]) -> Vec<f64> {
    let [x, y, z] = half.map(|h| h * h * m / 3.0);
    let [cx, cy, cz] = c;
    let centroidal = [y + z, 0.0, x + z, 0.0, 0.0, x + y];
    // I_o = I_c + m (|c|² 1 − c cᵀ), in the order xx, xy, yy, xz, yz, zz.
    let shift = [
        cy * cy + cz * cz,
        -cx * cy,
        cx * cx + cz * cz,
        -cx * cz,
        -cy * cz,
        cx * cx + cy * cy,
    ];
    let mut out = vec![m, m * cx, m * cy, m * cz];
    out.extend((0..6).map(|i| centroidal[i] + m * shift[i]));
    out.extend(friction);
    out
}

/// The pendulum's base parameter values the excitation tests use.
pub const PENDULUM_BETA: [f64; 5] = [0.02, 0.15, 0.01, 0.03, 0.05];

/// The pendulum's energy with base parameters `b` (friction left out).
pub fn pendulum_energy(b: &[f64], q: &[f64], qd: &[f64]) -> f64 {
    0.5 * b[0] * qd[0] * qd[0] + G * (b[1] * q[0].sin() + b[2] * q[0].cos())
}

/// The 2R arm's base parameter values the excitation tests use.
pub const PLANAR_BETA: [f64; 11] = [
    0.05, 0.2, 0.01, 0.02, 0.1, 0.005, 0.003, 0.05, 0.1, 0.04, 0.08,
];

/// The 2R arm's energy with base parameters `b` (friction left out).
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

/// A consistent 2R arm with friction and armature, as standard parameters.
pub fn planar_truth() -> Vec<f64> {
    let mut pi = link(1.3, [0.2, 0.05, 0.0], [0.2, 0.03, 0.03], [0.3, 0.2, 0.05]);
    pi.extend(link(
        0.8,
        [0.15, -0.04, 0.01],
        [0.15, 0.02, 0.02],
        [0.1, 0.15, 0.02],
    ));
    pi
}

/// A trajectory that excites every base parameter of the test arms: a few harmonics per
/// joint with a q̇ that changes sign (Coulomb friction).
pub fn exciting(dof: usize) -> Fourier {
    let a = [[0.9, -0.4, 0.3], [-0.7, 0.5, 0.6]];
    let b = [[0.5, 0.6, -0.2], [0.8, -0.3, 0.4]];
    Fourier {
        period: 5.0,
        q0: (0..dof).map(|j| 0.3 - 0.5 * j as f64).collect(),
        a: (0..dof).map(|j| a[j].to_vec()).collect(),
        b: (0..dof).map(|j| b[j].to_vec()).collect(),
    }
}

/// Samples of `trajectory` at `rate` for `seconds`, τ = Y_b β + noise(joint).
pub fn simulate(
    regressor: &dyn BaseRegressor,
    beta: &[f64],
    trajectory: &Fourier,
    (rate, seconds): (f64, f64),
    mut noise: impl FnMut(usize) -> f64,
) -> Samples {
    let (n, r) = (regressor.dof(), regressor.base_count());
    let count = (rate * seconds).round() as usize;
    let mut samples = Samples {
        file: "simulated".into(),
        dof: n,
        time: Vec::new(),
        q: Vec::new(),
        qd: Vec::new(),
        qdd: Vec::new(),
        tau: Vec::new(),
    };
    let mut y = vec![0.0; n * r];
    for k in 0..count {
        let t = k as f64 / rate;
        let p = trajectory.state(t);
        let (q, qd, qdd) = (p.q, p.qd, p.qdd);
        regressor.eval(&q, &qd, &qdd, &mut y);
        for j in 0..n {
            let tau: f64 = (0..r).map(|c| y[j * r + c] * beta[c]).sum();
            samples.tau.push(tau + noise(j));
        }
        samples.time.push(t);
        samples.q.extend(q);
        samples.qd.extend(qd);
        samples.qdd.extend(qdd);
    }
    samples
}

pub use super::experiment::gaussian;

#[cfg(test)]
mod tests {
    use super::*;

    /// The 2R regressor obeys the power balance: without friction, q̇ᵀ τ = dE/dt with
    /// E = T + V from the Lagrangian written out independently, checked by central
    /// differences in time along a trajectory, for arbitrary parameter values.
    #[test]
    fn the_planar_arm_conserves_energy() {
        let pi: Vec<f64> = [link(1.3, [0.2, 0.05, 0.0], [0.2, 0.03, 0.03], [0.0; 3])]
            .into_iter()
            .chain([link(
                0.8,
                [0.15, -0.04, 0.0],
                [0.15, 0.02, 0.02],
                [0.0, 0.0, 0.05],
            )])
            .flatten()
            .collect();
        let mut pi = pi;
        pi[index(0, "ia")] = 0.07;
        let beta = planar_parameters(pi.clone()).base_values(&pi);
        let energy = |q: &[f64], qd: &[f64]| {
            let (m2, mx2, my2) = (pi[index(1, "m")], pi[index(1, "mx")], pi[index(1, "my")]);
            let w2 = qd[0] + qd[1];
            let kinetic = 0.5 * (pi[index(0, "izz")] + pi[index(0, "ia")]) * qd[0] * qd[0]
                + 0.5 * m2 * L1 * L1 * qd[0] * qd[0]
                + L1 * qd[0] * w2 * (mx2 * q[1].cos() - my2 * q[1].sin())
                + 0.5 * pi[index(1, "izz")] * w2 * w2
                + 0.5 * pi[index(1, "ia")] * qd[1] * qd[1];
            let (s1, c1, s12, c12) = (
                q[0].sin(),
                q[0].cos(),
                (q[0] + q[1]).sin(),
                (q[0] + q[1]).cos(),
            );
            let potential = G
                * (pi[index(0, "mx")] * s1
                    + pi[index(0, "my")] * c1
                    + m2 * L1 * s1
                    + mx2 * s12
                    + my2 * c12);
            kinetic + potential
        };
        let trajectory = exciting(2);
        let mut y = vec![0.0; 22];
        for k in 0..20 {
            let (t, h) = (0.23 * k as f64, 1e-5);
            let p = trajectory.state(t);
            let (q, qd, qdd) = (p.q, p.qd, p.qdd);
            Planar2R.eval(&q, &qd, &qdd, &mut y);
            let power: f64 = (0..2)
                .map(|j| qd[j] * (0..11).map(|c| y[j * 11 + c] * beta[c]).sum::<f64>())
                .sum();
            let (a, b) = (trajectory.state(t + h), trajectory.state(t - h));
            let rate = (energy(&a.q, &a.qd) - energy(&b.q, &b.qd)) / (2.0 * h);
            assert!(
                (power - rate).abs() < 1e-6 * (1.0 + rate.abs()),
                "{power} vs {rate}"
            );
        }
    }
}
