//! Operating points, design models and LQR gains for the two consistent controller forms.
//!
//! The plant is ẋ = f(x, u), x = [q; q̇], u = τ. At q* with q̇* = 0 the holding input is
//! u* = G(q*) (plus nothing for friction at rest), and f(x*, u*) = 0 exactly. Two controller
//! forms are consistent, each with its own design model (DESIGN.md):
//!
//! - **feedforward**: u = G(q_ref) − K(x − x_ref); K is designed on the linearisation of f
//!   at (x*, u*), whose A contains the gravity gradient −M⁻¹∂G/∂q;
//! - **gravity compensation**: u = G(q) − K(x − x_ref); the loop sees the compensated plant
//!   ẋ = [q̇; M⁻¹(v − C q̇ − friction)], whose A has no gravity term.
//!
//! The paper's variant, u = −K(x − x_ref) with K from the u* = 0 "linearisation", is kept as
//! a labelled comparison only: at x* it is not an equilibrium (f(x*, 0) ≠ 0).

use nalgebra::DMatrix;

use super::lqr::{self, LqrError, LqrSolution};
use crate::model::{ControllerForm, NamedWeights};
use crate::program::Inputs;
use crate::program::Lowered;

/// Which control law a design is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// u = G(q_ref) − K(x − x_ref).
    Feedforward,
    /// u = G(q) − K(x − x_ref).
    GravityCompensation,
    /// u = −K(x − x_ref), K from the linearisation at u = 0 (the paper's; comparison only).
    PaperZeroInput,
}

impl From<ControllerForm> for Law {
    fn from(f: ControllerForm) -> Self {
        match f {
            ControllerForm::Feedforward => Law::Feedforward,
            ControllerForm::GravityCompensation => Law::GravityCompensation,
        }
    }
}

impl Law {
    /// A short label for tables.
    pub fn label(self) -> &'static str {
        match self {
            Law::Feedforward => "feedforward G(q_ref)",
            Law::GravityCompensation => "gravity compensation G(q)",
            Law::PaperZeroInput => "paper: u* = 0, no gravity term",
        }
    }
}

/// A linearised design model at an operating point.
#[derive(Clone, Debug)]
pub struct DesignModel {
    /// q* (q̇* = 0).
    pub q: Vec<f64>,
    /// The input the law applies at x* when x = x_ref: G(q*) for the consistent forms, 0 for
    /// the paper's.
    pub u_star: Vec<f64>,
    /// ∂f/∂x of the loop's plant, 2N × 2N.
    pub a: DMatrix<f64>,
    /// ∂f/∂u, 2N × N.
    pub b: DMatrix<f64>,
    /// ‖f(x*, u*)‖∞: zero (to rounding) for an equilibrium.
    pub drift: f64,
}

/// Runs a function of the analysis; the state is regular by contract of the callers
/// (operating points are checked by [`design_model`]).
fn run(analysis: &Lowered, name: &str, inputs: &Inputs<'_>) -> Result<Vec<Vec<f64>>, String> {
    analysis
        .functions
        .get(name)
        .ok_or_else(|| format!("the model has no function `{name}`"))?
        .run(inputs)
        .map_err(|e| e.to_string())
}

/// G(q).
pub fn gravity(analysis: &Lowered, q: &[f64]) -> Vec<f64> {
    run(
        analysis,
        "gravity",
        &Inputs {
            q,
            ..Default::default()
        },
    )
    .expect("gravity has no guards")
    .remove(0)
}

/// The end-effector position FK(q) (m).
pub fn tool_position(analysis: &Lowered, q: &[f64]) -> [f64; 3] {
    let p = run(
        analysis,
        "forward_kinematics",
        &Inputs {
            q,
            ..Default::default()
        },
    )
    .expect("forward kinematics has no guards")
    .remove(0);
    [p[0], p[1], p[2]]
}

/// The linearisation (A, B) of ẋ = f(x, u) at any state and input, from the emitted
/// `linearize` program.
pub fn linearize(
    analysis: &Lowered,
    q: &[f64],
    qd: &[f64],
    u: &[f64],
) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
    let n = analysis.model.dof();
    let out = run(
        analysis,
        "linearize",
        &Inputs {
            q,
            qd,
            tau: u,
            ..Default::default()
        },
    )?;
    Ok((
        DMatrix::from_row_slice(2 * n, 2 * n, &out[0]),
        DMatrix::from_row_slice(2 * n, n, &out[1]),
    ))
}

/// The design model of a control law at q* (q̇* = 0).
pub fn design_model(analysis: &Lowered, law: Law, q: &[f64]) -> Result<DesignModel, String> {
    let n = analysis.model.dof();
    let zero = vec![0.0; n];
    let g = gravity(analysis, q);
    // Every law is designed on the Jacobian at u = G(q*). For the paper's law that is its
    // printed A = [0 I; −M⁻¹∂G/∂q −M⁻¹∂(Cq̇)/∂q̇] (the ∂M⁻¹/∂q·(u − G) term dropped); only
    // its input at x* differs: 0 instead of the holding torque.
    let (mut a, b) = linearize(analysis, q, &zero, &g)?;
    let u_star = if law == Law::PaperZeroInput {
        zero.clone()
    } else {
        g
    };
    if law == Law::GravityCompensation {
        // u = G(q) + v: ∂f/∂q gains +M⁻¹ ∂G/∂q, cancelling the gravity gradient.
        let gj = run(
            analysis,
            "gravity_jacobian",
            &Inputs {
                q,
                ..Default::default()
            },
        )?
        .remove(0);
        let gj = DMatrix::from_row_slice(n, n, &gj);
        let correction = b.view((n, 0), (n, n)) * gj;
        let mut lower = a.view_mut((n, 0), (n, n));
        lower += correction;
    }
    let accel = run(
        analysis,
        "forward_dynamics",
        &Inputs {
            q,
            qd: &zero,
            tau: &u_star,
            ..Default::default()
        },
    )?
    .remove(0);
    let drift = accel.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    Ok(DesignModel {
        q: q.to_vec(),
        u_star,
        a,
        b,
        drift,
    })
}

/// Q and R of a named weight set as matrices.
pub fn weights(w: &NamedWeights) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = w.r.len();
    let q = DMatrix::from_fn(2 * n, 2 * n, |i, j| w.q[i][j]);
    let r = DMatrix::from_fn(n, n, |i, j| w.r[i][j]);
    (q, r)
}

/// A designed controller.
#[derive(Clone, Debug)]
pub struct Design {
    /// The law.
    pub law: Law,
    /// Its design model.
    pub model: DesignModel,
    /// The continuous-time solution.
    pub continuous: LqrSolution,
    /// The discrete-time solution at the sample period (zero-order hold), if one was asked.
    pub discrete: Option<LqrSolution>,
    /// The sample period used for `discrete` (s).
    pub period: f64,
}

impl Design {
    /// The gain the controller applies: the discrete one when there is one.
    pub fn gain(&self) -> &DMatrix<f64> {
        self.discrete.as_ref().map_or(&self.continuous.k, |d| &d.k)
    }
}

/// Designs the LQR of a law at q* for weights (Q, R); with a period, also the discrete-time
/// regulator on the exact ZOH discretisation.
pub fn design(
    analysis: &Lowered,
    law: Law,
    q_star: &[f64],
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    period: Option<f64>,
) -> Result<Design, DesignError> {
    let model = design_model(analysis, law, q_star).map_err(DesignError::Singular)?;
    let continuous = lqr::care(&model.a, &model.b, q, r).map_err(DesignError::Lqr)?;
    let discrete = match period {
        Some(t) => {
            let (ad, bd) = lqr::discretize(&model.a, &model.b, t);
            Some(lqr::dare(&ad, &bd, q, r).map_err(DesignError::Lqr)?)
        }
        None => None,
    };
    Ok(Design {
        law,
        model,
        continuous,
        discrete,
        period: period.unwrap_or(0.0),
    })
}

/// Why a design failed.
#[derive(Clone, Debug, thiserror::Error)]
pub enum DesignError {
    /// The operating point has a singular mass matrix.
    #[error("the operating point is singular: {0}")]
    Singular(String),
    /// The Riccati equation has no stabilising solution.
    #[error(transparent)]
    Lqr(LqrError),
}
