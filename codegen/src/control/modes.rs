//! The closed-loop modes of a design, as a controls engineer reads them: each eigenvalue in
//! the s-plane (a discrete loop's z mapped by s = ln(z)/T), its natural frequency ω_n = |s|
//! and damping ratio ζ = −Re(s)/|s|, conjugate pairs listed once.

use nalgebra::Complex;

/// One closed-loop mode (a real eigenvalue, or one of a conjugate pair: the one with Im ≥ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// The discrete eigenvalue z, for a discrete design.
    pub z: Option<Complex<f64>>,
    /// The continuous eigenvalue s (1/s): the eigenvalue itself, or ln(z)/T.
    pub s: Complex<f64>,
    /// Natural frequency |s| (rad/s).
    pub natural_frequency: f64,
    /// Damping ratio −Re(s)/|s|; 0 for s = 0, where it is not defined (never NaN).
    pub damping: f64,
    /// True for a conjugate pair (s and its conjugate).
    pub pair: bool,
}

/// The modes of closed-loop eigenvalues (of A − BK; of Ad − Bd K with `period` T), slowest
/// first, conjugate pairs merged (a pair is matched within 1e-9 of its magnitude).
pub fn modes(eigenvalues: &[Complex<f64>], period: Option<f64>) -> Vec<Mode> {
    let mut all: Vec<Mode> = eigenvalues
        .iter()
        .map(|&l| {
            let s = match period {
                Some(t) => l.ln() / t,
                None => l,
            };
            let w = s.norm();
            Mode {
                z: period.map(|_| l),
                s,
                natural_frequency: w,
                damping: if w > 0.0 { -s.re / w } else { 0.0 },
                pair: false,
            }
        })
        .collect();
    all.sort_by(|a, b| {
        a.natural_frequency
            .total_cmp(&b.natural_frequency)
            .then(b.s.im.total_cmp(&a.s.im))
    });
    let mut out: Vec<Mode> = Vec::new();
    let mut used = vec![false; all.len()];
    for i in 0..all.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let mut m = all[i];
        let tol = 1e-9 * m.natural_frequency.max(1.0);
        if m.s.im.abs() > tol {
            let partner = (i + 1..all.len()).find(|&j| {
                !used[j] && (all[j].s - m.s.conj()).norm() <= tol.max(1e-6 * m.natural_frequency)
            });
            if let Some(j) = partner {
                used[j] = true;
                m.pair = true;
                if m.s.im < 0.0 {
                    m = Mode {
                        pair: true,
                        ..all[j]
                    };
                }
            }
        }
        out.push(m);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A damped oscillator s = −ζω ± iω√(1−ζ²) gives back ω and ζ, from s and from
    /// z = e^{sT}.
    #[test]
    fn a_known_pair_gives_its_frequency_and_damping() {
        let (w, zeta, t) = (7.0_f64, 0.3_f64, 0.01);
        let s = Complex::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt());
        for period in [None, Some(t)] {
            let e = |s: Complex<f64>| match period {
                Some(t) => (s * t).exp(),
                None => s,
            };
            let m = modes(&[e(s.conj()), e(Complex::new(-2.0, 0.0)), e(s)], period);
            assert_eq!(m.len(), 2, "{m:?}");
            assert!((m[0].natural_frequency - 2.0).abs() < 1e-9 && !m[0].pair);
            assert!((m[0].damping - 1.0).abs() < 1e-12);
            assert!(m[1].pair && m[1].s.im > 0.0);
            assert!((m[1].natural_frequency - w).abs() < 1e-9, "{m:?}");
            assert!((m[1].damping - zeta).abs() < 1e-9, "{m:?}");
        }
    }
}
