//! Excitation trajectories (issue item 2): a periodic Fourier series per joint inside the
//! joint limits, its coefficients chosen to minimise the condition number of the stacked
//! base regressor (Swevers et al. 1997), and the CSV a firmware or a simulator follows.
//!
//! - `trajectory`: q, q̇, q̈ of a [`Fourier`] at a time, sampled at a rate, and its extrema.
//! - `limits`: [`JointLimits`] with stated defaults, and the kinematic fit.
//! - `design`: the search ([`design_excitation`]).
//! - `nelder_mead`: the deterministic optimiser it uses.
//! - `csv`: writing the sampled trajectory with its coefficients, and reading them back.
//!
//! It reads the model only through [`BaseRegressor`]; it never touches files (the caller
//! writes the text [`write_trajectory_csv`] returns).
//!
//! [`Fourier`]: crate::identify::Fourier
//! [`JointLimits`]: crate::identify::JointLimits
//! [`BaseRegressor`]: crate::identify::BaseRegressor

mod csv;
mod design;
mod limits;
mod nelder_mead;
#[cfg(test)]
mod tests;
mod trajectory;

pub use csv::write_trajectory_csv;
pub use design::{condition_number, design_excitation};
pub use limits::{Bounds, DefaultLimits};
pub use trajectory::{Extrema, TrajectoryPoint, GRID_PER_HARMONIC};

use crate::identify::Fourier;

/// The options of [`design_excitation`].
#[derive(Clone, Debug, PartialEq)]
pub struct ExciteOptions {
    /// The period T (s); default 10.
    pub period: f64,
    /// Harmonics K per joint; default 5.
    pub harmonics: usize,
    /// Samples N per period stacked into W_b (t_i = i T / N); default 100.
    pub samples: usize,
    /// Regressor evaluations the search may spend; default 100 000 (each candidate costs
    /// `samples`).
    pub budget: usize,
    /// Every limit holds with this relative margin: |q̇| ≤ (1 − m) v, |q̈| ≤ (1 − m) a,
    /// |τ| ≤ (1 − m) τ_max, q inside the range shrunk by m · width / 2 at each end; default
    /// 0.05.
    pub margin: f64,
    /// Limits for joints whose [`JointLimits`](crate::identify::JointLimits) leaves one out.
    pub defaults: DefaultLimits,
    /// Scale W_b's columns to unit norm before taking the condition number (default false:
    /// the raw stacked regressor, as Swevers et al.).
    pub equilibrate: bool,
    /// The seed of the random start; default 1.
    pub seed: u64,
    /// Start from this trajectory instead of a random one (its period is replaced by
    /// `period`; it is scaled down into the limits if needed).
    pub start: Option<Fourier>,
}

impl Default for ExciteOptions {
    fn default() -> Self {
        ExciteOptions {
            period: 10.0,
            harmonics: 5,
            samples: 100,
            budget: 100_000,
            margin: 0.05,
            defaults: DefaultLimits::default(),
            equilibrate: false,
            seed: 1,
            start: None,
        }
    }
}

/// The result of [`design_excitation`].
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// The designed trajectory, inside every limit with the margin.
    pub trajectory: Fourier,
    /// cond(W_b) of `trajectory` at the design samples (σ_max / σ_min; ∞ if rank-deficient).
    pub condition: f64,
    /// The starting trajectory (the random start, or the given one held inside the limits).
    pub start: Fourier,
    /// cond(W_b) of `start`. When the start is inside every limit, `condition` ≤ this (the
    /// start is returned if the search found nothing better); a start outside an effort limit
    /// may be better conditioned than any trajectory inside.
    pub start_condition: f64,
    /// The limits used, defaults filled in (before the margin).
    pub bounds: Vec<Bounds>,
    /// The margin the limits hold with.
    pub margin: f64,
    /// Samples per period in W_b.
    pub samples: usize,
    /// Whether W_b's columns were scaled to unit norm for the condition number.
    pub equilibrated: bool,
    /// The regressor evaluations the design made.
    pub evaluations: usize,
}

impl Design {
    /// What the command line prints: the condition numbers reached and started from, how they
    /// were taken, and the margin, e.g. `cond(W_b) = 2.154e2 (start 4.229e2; 100 samples per
    /// 10 s period, raw columns; limits with a 5 % margin)`.
    pub fn summary(&self) -> String {
        let columns = if self.equilibrated {
            "unit-norm columns"
        } else {
            "raw columns"
        };
        format!(
            "cond(W_b) = {:.3e} (start {:.3e}; {} samples per {} s period, {columns}; limits with a {} % margin)",
            self.condition,
            self.start_condition,
            self.samples,
            self.trajectory.period,
            self.margin * 100.0
        )
    }
}

/// Why no excitation trajectory could be designed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExciteError {
    /// A joint's limit is empty, negative or not finite.
    #[error("joint {joint}: {what} limit {value} is not usable (a position range needs lower < upper, the others a positive finite bound)")]
    BadLimit {
        /// The joint, from 1.
        joint: usize,
        /// Which limit.
        what: &'static str,
        /// Its value as given.
        value: String,
    },
    /// An option or input does not fit the regressor.
    #[error("excitation {name}: {value} is not usable")]
    BadOption {
        /// The option.
        name: &'static str,
        /// What was given.
        value: String,
    },
    /// Fewer stacked rows than base parameters: W_b cannot have full rank.
    #[error("{samples} samples × {dof} joints give fewer rows than the {base} base parameters: use at least {} samples", base.div_ceil(*dof))]
    TooFewSamples {
        /// Samples per period.
        samples: usize,
        /// Joints.
        dof: usize,
        /// Base parameters.
        base: usize,
    },
    /// The base regressor gave a value that is not finite on the starting trajectory.
    #[error("the base regressor is not finite at t = {t} s of the start (joint {joint}, base parameter {column}, q = {q:?})")]
    NonFinite {
        /// The time in the start's period.
        t: f64,
        /// The row (joint), from 1.
        joint: usize,
        /// The column (base parameter), from 1.
        column: usize,
        /// The position there.
        q: Vec<f64>,
    },
    /// A joint's effort limit is broken even when the trajectory barely moves.
    #[error("joint {joint}: the effort limit {limit} (less the {}% margin) is exceeded ({peak:.4}) even by a nearly static trajectory: raise the limit or move the position range", margin * 100.0)]
    EffortUnreachable {
        /// The joint, from 1.
        joint: usize,
        /// The peak |τ| of the nearly static trajectory.
        peak: f64,
        /// The limit.
        limit: f64,
        /// The margin.
        margin: f64,
    },
}
