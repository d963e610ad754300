//! The limits an excitation trajectory is held inside: each joint's [`JointLimits`] with
//! stated defaults where a limit is missing, and the kinematic fit (amplitude scaling and the
//! offset's placement) that keeps position, velocity and acceleration inside them by
//! construction.

use super::ExciteError;
use crate::identify::{Fourier, JointLimits};

/// The limits used for a joint whose [`JointLimits`] leaves one out. Effort has no default:
/// a joint without an effort limit is not effort-limited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultLimits {
    /// Position range (rad or m); default ±π.
    pub position: (f64, f64),
    /// |q̇| bound; default 2 (rad/s or m/s).
    pub velocity: f64,
    /// |q̈| bound; default 10 (rad/s² or m/s²).
    pub acceleration: f64,
}

impl Default for DefaultLimits {
    fn default() -> Self {
        DefaultLimits {
            position: (-std::f64::consts::PI, std::f64::consts::PI),
            velocity: 2.0,
            acceleration: 10.0,
        }
    }
}

/// One joint's limits with every default filled in (before the margin is applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Lower and upper position.
    pub position: (f64, f64),
    /// |q̇| bound.
    pub velocity: f64,
    /// |q̈| bound.
    pub acceleration: f64,
    /// |τ| bound, if the joint has one.
    pub effort: Option<f64>,
}

impl Bounds {
    /// The position range shrunk by `margin` · width / 2 at each end.
    pub fn position_inside(&self, margin: f64) -> (f64, f64) {
        let (lo, hi) = self.position;
        let inset = margin * (hi - lo) / 2.0;
        (lo + inset, hi - inset)
    }
}

/// Every joint's [`Bounds`]: `limits` with `defaults` where a limit is `None`, each checked.
pub fn resolve(
    limits: &[JointLimits],
    defaults: &DefaultLimits,
) -> Result<Vec<Bounds>, ExciteError> {
    let mut out = Vec::with_capacity(limits.len());
    for (j, l) in limits.iter().enumerate() {
        let bounds = Bounds {
            position: l.position.unwrap_or(defaults.position),
            velocity: l.velocity.unwrap_or(defaults.velocity),
            acceleration: l.acceleration.unwrap_or(defaults.acceleration),
            effort: l.effort,
        };
        let (lo, hi) = bounds.position;
        let bad = |what: &'static str, value: String| ExciteError::BadLimit {
            joint: j + 1,
            what,
            value,
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(bad("position range", format!("[{lo}, {hi}]")));
        }
        for (what, v) in [
            ("velocity", bounds.velocity),
            ("acceleration", bounds.acceleration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(what, v.to_string()));
            }
        }
        if let Some(e) = bounds.effort.filter(|e| !(e.is_finite() && *e > 0.0)) {
            return Err(bad("effort", e.to_string()));
        }
        out.push(bounds);
    }
    Ok(out)
}

/// `raw` held inside `bounds` with `margin`: each joint's amplitudes (a, b) scaled by
/// s_j = min(cap, fill_j), where fill_j is the largest factor keeping the position excursion's
/// width, max |q̇| and max |q̈| (on [`Fourier::extrema`]'s grid) within (1 − margin) of the
/// limit (`cap` = 1: only scale down; `cap` = ∞: scale to fill the limits), then its offset q0
/// clamped into the interval that keeps the whole excursion inside
/// [`Bounds::position_inside`]. A joint with zero amplitude is left at rest.
pub fn fit_kinematic(raw: &Fourier, bounds: &[Bounds], margin: f64, cap: f64) -> Fourier {
    let mut centred = raw.clone();
    centred.q0.iter_mut().for_each(|q| *q = 0.0);
    let e = centred.extrema();
    let mut out = raw.clone();
    for (j, b) in bounds.iter().enumerate() {
        let (pmin, pmax) = e.position[j];
        let (lo, hi) = b.position_inside(margin);
        let keep = 1.0 - margin;
        let fill = [
            (hi - lo) / (pmax - pmin),
            keep * b.velocity / e.velocity[j],
            keep * b.acceleration / e.acceleration[j],
        ]
        .into_iter()
        .filter(|f| f.is_finite())
        .fold(cap, f64::min);
        let s = if e.velocity[j] > 0.0 { fill } else { 1.0 };
        out.a[j]
            .iter_mut()
            .chain(out.b[j].iter_mut())
            .for_each(|c| *c *= s);
        let (q0lo, q0hi) = (lo - s * pmin, hi - s * pmax);
        out.q0[j] = raw.q0[j].clamp(q0lo.min(q0hi), q0hi.max(q0lo));
    }
    out
}

/// How far `f` is outside the kinematic limits with `margin`, 0 when inside: the largest
/// relative excess over the position range, velocity and acceleration bounds on the grid of
/// [`Fourier::extrema`].
pub fn kinematic_excess(f: &Fourier, bounds: &[Bounds], margin: f64) -> f64 {
    let e = f.extrema();
    let mut worst: f64 = 0.0;
    for (j, b) in bounds.iter().enumerate() {
        let (lo, hi) = b.position_inside(margin);
        let (qmin, qmax) = e.position[j];
        let width = hi - lo;
        worst = worst
            .max((lo - qmin) / width)
            .max((qmax - hi) / width)
            .max(e.velocity[j] / ((1.0 - margin) * b.velocity) - 1.0)
            .max(e.acceleration[j] / ((1.0 - margin) * b.acceleration) - 1.0);
    }
    worst
}
