//! One search from one seed: Levenberg–Marquardt on the tool's position (and orientation)
//! error, kept inside the joint limits by projection with an active set.
//!
//! Each iteration evaluates the Jacobian J at q (position rows from the emitted
//! `end_effector_jacobian`, orientation rows from [`super::chain`]) and the gradient g = Jᵀe
//! of ½|e|². A joint at a limit whose descent direction points out of the range is held
//! (the active set); the others take the step dq = (J_Fᵀ J_F + λI)⁻¹ J_Fᵀ e, and q + dq is
//! clamped into the limits (the projection). The step is kept when it lowers |e|, and λ
//! shrinks tenfold; otherwise λ grows tenfold and the step is tried again from the same J.
//! Every iterate is within the limits, so the result is too.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::chain;
use crate::program::{Inputs, Lowered, Program};

/// The position error below which a search has converged (m).
pub const POSITION_TOLERANCE: f64 = 1e-10;
/// The orientation error below which a search has converged (rad).
pub const ORIENTATION_TOLERANCE: f64 = 1e-10;
/// The most iterations (Jacobian evaluations) of one search.
pub const MAX_ITERATIONS: usize = 100;
/// λ at the start (m², the scale of JᵀJ for an arm about a metre long).
const LAMBDA_START: f64 = 1e-3;
/// The smallest λ (keeps J_FᵀJ_F + λI positive definite for a redundant arm).
const LAMBDA_MIN: f64 = 1e-12;
/// Above this λ the step is a vanishing gradient step: the search is stuck.
const LAMBDA_MAX: f64 = 1e8;
/// A search whose |e|² falls by less than this fraction for [`STALL_ITERATIONS`] accepted
/// steps in a row is at a local minimum that is not a solution.
const STALL_FRACTION: f64 = 1e-3;
/// See [`STALL_FRACTION`].
const STALL_ITERATIONS: usize = 10;

/// What one search is after, and the box it stays in.
pub(super) struct Problem<'a> {
    pub a: &'a Lowered,
    pub fk: &'a Program,
    pub jacobian: &'a Program,
    pub position: Vector3<f64>,
    pub rotation: Option<Matrix3<f64>>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// Where a search ended.
#[derive(Clone, Debug)]
pub(super) struct Found {
    pub q: Vec<f64>,
    pub position_error: f64,
    pub orientation_error: Option<f64>,
    pub iterations: usize,
    pub converged: bool,
}

impl Problem<'_> {
    /// The error e = [target − position; log(R_target Rᵀ)] at `q` (m, rad).
    pub fn error(&self, q: &[f64]) -> DVector<f64> {
        let p = run(self.fk, q);
        let dp = (0..3).map(|i| self.position[i] - p[i]);
        match &self.rotation {
            None => DVector::from_iterator(3, dp),
            Some(target) => {
                let (r, _) = chain::orientation(&self.a.model, q);
                let dr = chain::rotation_error(target, &r);
                DVector::from_iterator(6, dp.chain(dr.iter().copied()))
            }
        }
    }

    /// ∂(tool position, orientation)/∂q: 3×N, or 6×N with an orientation target.
    fn jacobian(&self, q: &[f64]) -> DMatrix<f64> {
        let n = q.len();
        let jp = DMatrix::from_row_slice(3, n, &run(self.jacobian, q));
        match self.rotation {
            None => jp,
            Some(_) => {
                let (_, jw) = chain::orientation(&self.a.model, q);
                let mut j = DMatrix::zeros(6, n);
                j.rows_mut(0, 3).copy_from(&jp);
                j.rows_mut(3, 3).copy_from(&jw);
                j
            }
        }
    }

    /// The position and orientation parts of `e`.
    pub fn split(&self, e: &DVector<f64>) -> (f64, Option<f64>) {
        let position = e.rows(0, 3).norm();
        let orientation = self.rotation.map(|_| e.rows(3, 3).norm());
        (position, orientation)
    }

    fn converged(&self, e: &DVector<f64>) -> bool {
        let (p, r) = self.split(e);
        p <= POSITION_TOLERANCE && r.is_none_or(|r| r <= ORIENTATION_TOLERANCE)
    }

    /// The joints free to move at `q`: not at a limit with the descent direction `g` out.
    fn free(&self, q: &[f64], g: &DVector<f64>) -> Vec<usize> {
        (0..q.len())
            .filter(|&i| {
                !((q[i] <= self.lower[i] && g[i] < 0.0) || (q[i] >= self.upper[i] && g[i] > 0.0))
            })
            .collect()
    }

    /// The damped step on the free joints, scattered back to all of them, or `None` when the
    /// system cannot be factored.
    fn step(
        &self,
        j: &DMatrix<f64>,
        e: &DVector<f64>,
        free: &[usize],
        lambda: f64,
    ) -> Option<Vec<f64>> {
        let jf = j.select_columns(free);
        let normal = jf.transpose() * &jf + DMatrix::identity(free.len(), free.len()) * lambda;
        let dq = normal.cholesky()?.solve(&(jf.transpose() * e));
        let mut full = vec![0.0; j.ncols()];
        for (k, &i) in free.iter().enumerate() {
            full[i] = dq[k];
        }
        Some(full)
    }

    /// Levenberg–Marquardt from `start` (within the limits).
    pub fn search(&self, start: Vec<f64>) -> Found {
        let mut q = start;
        let mut e = self.error(&q);
        let mut lambda = LAMBDA_START;
        let mut slow = 0;
        let mut iterations = 0;
        while !self.converged(&e) && iterations < MAX_ITERATIONS && slow < STALL_ITERATIONS {
            iterations += 1;
            let j = self.jacobian(&q);
            let g = j.transpose() * &e;
            let free = self.free(&q, &g);
            if free.is_empty() {
                break;
            }
            let cost = e.norm_squared();
            let mut accepted = false;
            while lambda <= LAMBDA_MAX {
                if let Some(dq) = self.step(&j, &e, &free, lambda) {
                    let trial: Vec<f64> = (0..q.len())
                        .map(|i| (q[i] + dq[i]).clamp(self.lower[i], self.upper[i]))
                        .collect();
                    let et = self.error(&trial);
                    if et.norm_squared() < cost {
                        slow = if et.norm_squared() > cost * (1.0 - STALL_FRACTION) {
                            slow + 1
                        } else {
                            0
                        };
                        (q, e, accepted) = (trial, et, true);
                        lambda = (lambda / 10.0).max(LAMBDA_MIN);
                        break;
                    }
                }
                lambda *= 10.0;
            }
            if !accepted {
                break;
            }
        }
        let (position_error, orientation_error) = self.split(&e);
        Found {
            converged: self.converged(&e),
            q,
            position_error,
            orientation_error,
            iterations,
        }
    }
}

/// The first output of an infallible program of q.
fn run(program: &Program, q: &[f64]) -> Vec<f64> {
    program
        .run(&Inputs {
            q,
            ..Default::default()
        })
        .expect("forward kinematics and its Jacobian have no guards")
        .remove(0)
}
