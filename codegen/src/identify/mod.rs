//! Identification of a model's inertial and friction parameters from logged motion.
//!
//! The dynamics are linear in the standard parameters π (per moving link: mass, first moments
//! m·c and the inertia about the link frame's origin, in the link frame — 10 — plus the joint's
//! viscous and Coulomb friction and armature — 3): τ = Y(q, q̇, q̈) π. Only the base parameters
//! β = K π (linear combinations of π, see [`Parameters`]) are identifiable: τ = Y_b(q, q̇, q̈) β.
//!
//! This module reads the model only through a [`BaseRegressor`] and a [`Parameters`] table, so
//! its numerics (excitation design, the least-squares fits) are independent of how Y_b is built.

pub mod excite;
pub mod experiment;
pub mod model;
pub mod rewrite;

pub use excite::{design_excitation, write_trajectory_csv, Design, ExciteError, ExciteOptions};

/// The standard parameters per joint and their names, in order (the regressor's: the moving
/// link's mass, first moments m·c, inertia about the link frame's origin in Pinocchio's
/// order, then viscous friction, Coulomb friction and armature).
pub use crate::mechanics::regressor::{PARAMETER_SUFFIXES as STANDARD_SUFFIXES, PER_JOINT};

/// The base regressor of a model as a function of the state.
pub trait BaseRegressor {
    /// Degrees of freedom n.
    fn dof(&self) -> usize;
    /// The number r of base parameters.
    fn base_count(&self) -> usize;
    /// Y_b(q, q̇, q̈) into `out`, row-major n × r (row = joint, column = base parameter).
    fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]);

    /// [`BaseRegressor::eval`] at consecutive states: `q`, `qd`, `qdd` hold `m` states of n
    /// entries each, `out` their m regressors one after another (an implementation may
    /// evaluate several at once; this one goes one by one).
    fn eval_block(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let (n, r) = (self.dof(), self.base_count());
        for (k, y) in out.chunks_mut(n * r).enumerate() {
            let at = k * n..(k + 1) * n;
            self.eval(&q[at.clone()], &qd[at.clone()], &qdd[at], y);
        }
    }
}

/// The parameters of a model: standard and base, and how one gives the other.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    /// Degrees of freedom n; there are `PER_JOINT` standard parameters per joint, joint by
    /// joint (per joint of the full tree for a model with mimic joints, whose mimic joints
    /// carry parameters too).
    pub dof: usize,
    /// Each standard parameter's name, e.g. `"link2.mx"` or `"elbow.fv"`.
    pub standard_names: Vec<String>,
    /// The model's own values of the standard parameters (the prior of a fit).
    pub prior: Vec<f64>,
    /// Each base parameter as a combination of standard ones: β_k = Σ coefficient · π_index.
    /// The first entry of each row is the standard parameter the base parameter is named
    /// after (coefficient 1).
    pub base: Vec<Vec<(usize, f64)>>,
}

impl Parameters {
    /// The number r of base parameters.
    pub fn base_count(&self) -> usize {
        self.base.len()
    }

    /// β = K π for standard parameters `pi`.
    pub fn base_values(&self, pi: &[f64]) -> Vec<f64> {
        crate::program::regressor::combination_values(&self.base, pi)
    }

    /// The name of base parameter `k`: its leading standard parameter's name with an `R`
    /// suffix when other parameters are grouped into it (Khalil's notation, e.g. `link2.izzR`).
    pub fn base_name(&self, k: usize) -> String {
        crate::program::regressor::combination_name(&self.base[k], &self.standard_names)
    }
}

/// One joint's limits as an excitation trajectory must respect them (SI units; `None`: no
/// such limit).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointLimits {
    /// Lower and upper position (rad or m).
    pub position: Option<(f64, f64)>,
    /// |q̇| bound.
    pub velocity: Option<f64>,
    /// |q̈| bound.
    pub acceleration: Option<f64>,
    /// |τ| bound (N·m or N), checked with the model's own parameters: τ = Y_b β.
    pub effort: Option<f64>,
}

/// A periodic excitation trajectory, a finite Fourier series per joint (Swevers et al.):
///
/// q_j(t) = q0_j + Σ_{k=1..K} ( a_jk / (k ω) · sin(k ω t) − b_jk / (k ω) · cos(k ω t) ),
/// ω = 2π / period, so q̇_j = Σ a_jk cos(k ω t) + b_jk sin(k ω t).
#[derive(Clone, Debug, PartialEq)]
pub struct Fourier {
    /// The period T (s); ω = 2π / T.
    pub period: f64,
    /// The offsets q0, one per joint.
    pub q0: Vec<f64>,
    /// `a[j][k]`: joint j's cosine coefficient of q̇ at harmonic k + 1 (rad/s or m/s).
    pub a: Vec<Vec<f64>>,
    /// `b[j][k]`: joint j's sine coefficient of q̇ at harmonic k + 1.
    pub b: Vec<Vec<f64>>,
}

pub mod consistent;
pub mod filter;
pub mod fit;
pub mod log;
#[cfg(test)]
mod test_arms;

pub use consistent::{
    consistent_fit, is_physically_consistent, pseudo_inertia, pseudo_inertia_is_psd, Consistent,
    ConsistentOptions,
};
pub use filter::{samples, Derivatives, FilterNote, Samples};
pub use fit::{fit, Fit, FitError, NormalEquations};
pub use log::{Log, LogError};
