//! Evaluating a [`Fourier`] trajectory: q, q̇, q̈ at a time (analytic), sampling at a rate,
//! and its extrema over one period on a stated grid.

use crate::identify::Fourier;

/// The number of grid points per period of the highest harmonic used by
/// [`Fourier::extrema`]: the grid has `GRID_PER_HARMONIC · K` points per period.
///
/// q, q̇ and q̈ are trigonometric polynomials of degree K, so by Bernstein's inequality the
/// true maximum exceeds the grid's by at most a factor 1 / (1 − (π/64)²/2) ≈ 1.0012, far
/// inside the excitation's 5 % margin.
pub const GRID_PER_HARMONIC: usize = 64;

/// One sampled state of a trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryPoint {
    /// Time (s) from the start of the period.
    pub t: f64,
    /// Positions, one per joint.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
}

/// A trajectory's extrema over one period, per joint, on the grid of [`Fourier::extrema`].
#[derive(Clone, Debug, PartialEq)]
pub struct Extrema {
    /// The lowest and highest position reached.
    pub position: Vec<(f64, f64)>,
    /// max |q̇|.
    pub velocity: Vec<f64>,
    /// max |q̈|.
    pub acceleration: Vec<f64>,
}

impl Fourier {
    /// Degrees of freedom n (the number of joints).
    pub fn dof(&self) -> usize {
        self.q0.len()
    }

    /// The number of harmonics K.
    pub fn harmonics(&self) -> usize {
        self.a.first().map_or(0, Vec::len)
    }

    /// The fundamental angular frequency ω = 2π / period (rad/s).
    pub fn omega(&self) -> f64 {
        std::f64::consts::TAU / self.period
    }

    /// q, q̇ and q̈ at time `t` (s), written into the three slices (length n each).
    ///
    /// sin(kωt) and cos(kωt) come from one `sin_cos` of ωt by the angle-addition recurrence
    /// (an error growing like k · 1e-16, far below any limit or noise).
    pub fn state_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let w = self.omega();
        q.copy_from_slice(&self.q0);
        qd.fill(0.0);
        qdd.fill(0.0);
        let (s1, c1) = (w * t).sin_cos();
        let (mut s, mut c) = (s1, c1);
        for k in 0..self.harmonics() {
            let kw = (k + 1) as f64 * w;
            for j in 0..self.dof() {
                let (a, b) = (self.a[j][k], self.b[j][k]);
                q[j] += (a * s - b * c) / kw;
                qd[j] += a * c + b * s;
                qdd[j] += kw * (b * c - a * s);
            }
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
    }

    /// The state at time `t` (s).
    pub fn state(&self, t: f64) -> TrajectoryPoint {
        let n = self.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.state_into(t, &mut q, &mut qd, &mut qdd);
        TrajectoryPoint { t, q, qd, qdd }
    }

    /// One period sampled at `rate` (Hz): t_i = i / rate for every i with t_i < period
    /// (the point at t = period is the first of the next period and is left out).
    pub fn sample(&self, rate: f64) -> Vec<TrajectoryPoint> {
        assert!(
            rate > 0.0 && rate.is_finite(),
            "sample rate {rate} must be positive"
        );
        let count = (self.period * rate * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        (0..count).map(|i| self.state(i as f64 / rate)).collect()
    }

    /// `count` equally spaced samples over one period: t_i = i · period / count.
    pub fn sample_uniform(&self, count: usize) -> Vec<TrajectoryPoint> {
        (0..count)
            .map(|i| self.state(i as f64 * self.period / count as f64))
            .collect()
    }

    /// The number of points [`Fourier::extrema`] uses: `GRID_PER_HARMONIC · max(K, 1)`.
    pub fn extrema_grid(&self) -> usize {
        GRID_PER_HARMONIC * self.harmonics().max(1)
    }

    /// The position range, max |q̇| and max |q̈| of each joint over one period, on the grid
    /// of [`Fourier::extrema_grid`] equally spaced points (see [`GRID_PER_HARMONIC`] for how
    /// close the grid's extrema are to the true ones).
    pub fn extrema(&self) -> Extrema {
        let n = self.dof();
        let mut out = Extrema {
            position: vec![(f64::INFINITY, f64::NEG_INFINITY); n],
            velocity: vec![0.0; n],
            acceleration: vec![0.0; n],
        };
        for p in self.sample_uniform(self.extrema_grid()) {
            for j in 0..n {
                let (lo, hi) = &mut out.position[j];
                (*lo, *hi) = (lo.min(p.q[j]), hi.max(p.q[j]));
                out.velocity[j] = out.velocity[j].max(p.qd[j].abs());
                out.acceleration[j] = out.acceleration[j].max(p.qdd[j].abs());
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-joint trajectory with every coefficient distinct and non-zero.
    pub(crate) fn example() -> Fourier {
        Fourier {
            period: 4.0,
            q0: vec![0.3, -0.2],
            a: vec![vec![0.4, -0.1, 0.05], vec![-0.2, 0.3, 0.1]],
            b: vec![vec![0.2, 0.15, -0.07], vec![0.1, -0.25, 0.02]],
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        let f = example();
        let h = 1e-5;
        for &t in &[0.0, 0.37, 1.9, 3.3] {
            let (m, p, c) = (f.state(t - h), f.state(t + h), f.state(t));
            for j in 0..2 {
                let dq = (p.q[j] - m.q[j]) / (2.0 * h);
                let dqd = (p.qd[j] - m.qd[j]) / (2.0 * h);
                assert!(
                    (dq - c.qd[j]).abs() < 1e-8,
                    "q̇ {j} at {t}: {dq} vs {}",
                    c.qd[j]
                );
                assert!(
                    (dqd - c.qdd[j]).abs() < 1e-8,
                    "q̈ {j} at {t}: {dqd} vs {}",
                    c.qdd[j]
                );
            }
        }
    }

    #[test]
    fn periodic_with_mean_q0() {
        let f = example();
        let (s0, s1) = (f.state(0.7), f.state(0.7 + f.period));
        for j in 0..2 {
            assert!((s0.q[j] - s1.q[j]).abs() < 1e-12);
            assert!((s0.qd[j] - s1.qd[j]).abs() < 1e-12);
            assert!((s0.qdd[j] - s1.qdd[j]).abs() < 1e-12);
        }
        // The mean over a period of a finite Fourier series is its constant term.
        let samples = f.sample_uniform(64);
        for j in 0..2 {
            let mean = samples.iter().map(|p| p.q[j]).sum::<f64>() / 64.0;
            assert!((mean - f.q0[j]).abs() < 1e-12, "mean {mean}");
        }
    }

    #[test]
    fn sampling_covers_one_period_at_the_rate() {
        let f = example();
        let s = f.sample(100.0);
        assert_eq!(s.len(), 400);
        assert_eq!(s[1].t, 0.01);
        assert!(s.last().unwrap().t < f.period);
    }

    #[test]
    fn extrema_bound_a_fine_sampling() {
        let f = example();
        let e = f.extrema();
        for p in f.sample(997.0) {
            for j in 0..2 {
                let (lo, hi) = e.position[j];
                let width = hi - lo;
                assert!(p.q[j] >= lo - 2e-3 * width && p.q[j] <= hi + 2e-3 * width);
                assert!(p.qd[j].abs() <= e.velocity[j] * 1.002);
                assert!(p.qdd[j].abs() <= e.acceleration[j] * 1.002);
            }
        }
    }
}
