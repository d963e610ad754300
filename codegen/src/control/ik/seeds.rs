//! The starting points of the search, in a fixed order: the caller's own, the controller's
//! operating point, the middle of every joint range, q = 0 (clamped into the limits), then
//! points of a Halton sequence spread over the joint box. Deterministic: no random numbers.

use std::fmt;

use crate::model::{JointKind, Model};
use crate::program::halton::{primes, radical_inverse};

/// Where a search started.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seed {
    /// The closed form (no search).
    ClosedForm,
    /// The caller's seed number k (from 1), clamped into the limits.
    Given(usize),
    /// The controller's operating point q*, clamped into the limits.
    OperatingPoint,
    /// The middle of each joint's range (0 for a joint without limits).
    MidRange,
    /// q = 0, clamped into the limits.
    Zero,
    /// Point k (from 1) of the Halton sequence over the joint box.
    QuasiRandom(usize),
}

impl fmt::Display for Seed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Seed::ClosedForm => write!(f, "closed form"),
            Seed::Given(k) => write!(f, "given seed {k}"),
            Seed::OperatingPoint => write!(f, "operating point"),
            Seed::MidRange => write!(f, "mid-range"),
            Seed::Zero => write!(f, "zero"),
            Seed::QuasiRandom(k) => write!(f, "quasi-random {k}"),
        }
    }
}

/// Which seeds to try, in order, until one converges.
#[derive(Clone, Debug, PartialEq)]
pub struct Seeds {
    /// The caller's seeds first (e.g. the previous waypoint's solution), each with one value
    /// per joint.
    pub given: Vec<Vec<f64>>,
    /// Whether to try the controller's operating point (when the model has a controller).
    pub operating_point: bool,
    /// How many Halton points after the fixed seeds.
    pub quasi_random: usize,
}

impl Default for Seeds {
    /// No given seeds, the operating point, mid-range, zero and [`QUASI_RANDOM`] Halton points.
    fn default() -> Self {
        Seeds {
            given: Vec::new(),
            operating_point: true,
            quasi_random: QUASI_RANDOM,
        }
    }
}

/// The default number of Halton seeds.
pub const QUASI_RANDOM: usize = 32;

/// The range a joint without a limit on one side is sampled in: a full turn for a revolute
/// joint (rad), 2 m for a prismatic one.
fn span(kind: JointKind) -> f64 {
    match kind {
        JointKind::Revolute => std::f64::consts::TAU,
        JointKind::Prismatic => 2.0,
    }
}

/// The box the Halton points fill: the limits, or [`span`] around what is given.
fn sample_box(model: &Model) -> Vec<(f64, f64)> {
    model
        .joints
        .iter()
        .map(|j| {
            let (lo, hi, _) = j.limits;
            let s = span(j.kind);
            match (lo.is_finite(), hi.is_finite()) {
                (true, true) => (lo, hi),
                (true, false) => (lo, lo + s),
                (false, true) => (hi - s, hi),
                (false, false) => (-s / 2.0, s / 2.0),
            }
        })
        .collect()
}

/// `q` clamped into the joint limits.
pub(super) fn clamp(model: &Model, q: &[f64]) -> Vec<f64> {
    q.iter()
        .zip(&model.joints)
        .map(|(v, j)| v.clamp(j.limits.0, j.limits.1))
        .collect()
}

/// Every seed in order, each within the limits, repeats left out.
pub(super) fn seeds(model: &Model, seeds: &Seeds) -> Vec<(Seed, Vec<f64>)> {
    let n = model.dof();
    let mut out: Vec<(Seed, Vec<f64>)> = Vec::new();
    let mut push = |seed: Seed, q: Vec<f64>| {
        let q = clamp(model, &q);
        if !out.iter().any(|(_, p)| *p == q) {
            out.push((seed, q));
        }
    };
    for (k, q) in seeds.given.iter().enumerate() {
        assert_eq!(q.len(), n, "a seed has one value per joint");
        push(Seed::Given(k + 1), q.clone());
    }
    if let Some(c) = model.controller.as_ref().filter(|_| seeds.operating_point) {
        push(Seed::OperatingPoint, c.operating_q.clone());
    }
    let boxed = sample_box(model);
    let mid = model
        .joints
        .iter()
        .map(|j| {
            let (lo, hi, _) = j.limits;
            if lo.is_finite() && hi.is_finite() {
                (lo + hi) / 2.0
            } else {
                0.0
            }
        })
        .collect();
    push(Seed::MidRange, mid);
    push(Seed::Zero, vec![0.0; n]);
    let bases = primes(n);
    for k in 1..=seeds.quasi_random {
        let q = boxed
            .iter()
            .zip(&bases)
            .map(|(&(lo, hi), &b)| lo + (hi - lo) * radical_inverse(k, b))
            .collect();
        push(Seed::QuasiRandom(k), q);
    }
    out
}
