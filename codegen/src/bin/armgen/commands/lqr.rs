//! `armgen lqr`: an LQR design at an operating point (continuous, or discrete on the ZOH
//! model): A, B, K, P, u*, the closed-loop eigenvalues and the Riccati residual.

use std::path::PathBuf;

use arm_codegen::analyze;
use arm_codegen::control::design;
use nalgebra::DMatrix;
use serde::Serialize;

use crate::common::{controller, json_line, load, vector, weight_set, Failure, Outcome};
use crate::flags::{law, LawFlag};

/// LQR design at an operating point: A, B, K, P, u*, closed-loop eigenvalues, residual.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Weight set (default: the model's default).
    #[arg(long)]
    weights: Option<String>,
    /// Operating point q* (default: the model's).
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set)]
    at: Option<Vec<String>>,
    /// Discrete-time design (DARE) at the model's sample period, on the ZOH model.
    #[arg(long)]
    discrete: bool,
    /// Control law: feedforward, gravity-compensation or paper (u* = 0; comparison only).
    #[arg(long, value_enum, hide_possible_values = true)]
    law: Option<LawFlag>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// `--json`. Keys in alphabetical order (as the output always had them); matrices row by row.
#[derive(Serialize)]
struct Json<'a> {
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    b: Vec<Vec<f64>>,
    #[serde(rename = "K")]
    k: Vec<Vec<f64>>,
    #[serde(rename = "P")]
    p: Vec<Vec<f64>>,
    at: &'a [f64],
    /// (re, im) of each.
    closed_loop_eigenvalues: Vec<[f64; 2]>,
    discrete: bool,
    law: &'a str,
    /// The closed-loop modes, slowest first, conjugate pairs once (added after the
    /// eigenvalues; every earlier key is unchanged).
    modes: Vec<JsonMode>,
    residual: f64,
    /// Only for a discrete design.
    #[serde(skip_serializing_if = "Option::is_none")]
    sample_period: Option<f64>,
    stabilising: bool,
    u_star: &'a [f64],
    weights: &'a str,
}

/// One closed-loop mode in `--json`.
#[derive(Serialize)]
struct JsonMode {
    /// ζ = −Re(s)/|s|.
    damping_ratio: f64,
    /// ω_n = |s| (rad/s).
    natural_frequency: f64,
    /// A conjugate pair (s and its conjugate), listed by the one with Im ≥ 0.
    pair: bool,
    /// (re, im) of s (1/s): the eigenvalue, or ln(z)/T for a discrete design.
    s: [f64; 2],
    /// (re, im) of z, for a discrete design.
    #[serde(skip_serializing_if = "Option::is_none")]
    z: Option<[f64; 2]>,
}

/// A matrix as its rows.
fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// The design, as JSON or as text (q*, u*, K's blocks and the closed-loop modes, with units).
pub fn exec(args: Args) -> Outcome {
    let a = analyze(load(&args.model)?);
    let law = law(args.law, &a.model);
    let ctl = controller(&a.model, None)?;
    let w = weight_set(&a.model, args.weights.as_deref(), ctl.default_weights)?;
    let q_star = match &args.at {
        Some(t) => vector("at", t, a.model.dof())?,
        None => ctl.operating_q.clone(),
    };
    let (q, r) = design::weights(w);
    let period = args.discrete.then_some(ctl.sample_period);
    let d = design::design(&a, law, &q_star, &q, &r, period)
        .map_err(|e| Failure::input(format!("error: LQR at q = {q_star:?}: {e}")))?;
    let s = d.discrete.as_ref().unwrap_or(&d.continuous);
    if !args.json {
        let shown = super::lqr_text::Shown {
            law: law.label(),
            weights: &w.name,
            q_star: &q_star,
            u_star: &d.model.u_star,
            period,
        };
        return Ok(super::lqr_text::render(&a.model, &shown, s));
    }
    let (am, bm) = match period {
        Some(t) => arm_codegen::control::lqr::discretize(&d.model.a, &d.model.b, t),
        None => (d.model.a.clone(), d.model.b.clone()),
    };
    json_line(&Json {
        a: rows(&am),
        b: rows(&bm),
        k: rows(&s.k),
        p: rows(&s.p),
        at: &q_star,
        closed_loop_eigenvalues: s
            .closed_loop_eigenvalues
            .iter()
            .map(|l| [l.re, l.im])
            .collect(),
        discrete: args.discrete,
        law: law.label(),
        modes: arm_codegen::control::modes::modes(&s.closed_loop_eigenvalues, period)
            .iter()
            .map(|m| JsonMode {
                damping_ratio: m.damping,
                natural_frequency: m.natural_frequency,
                pair: m.pair,
                s: [m.s.re, m.s.im],
                z: m.z.map(|z| [z.re, z.im]),
            })
            .collect(),
        residual: s.residual,
        sample_period: period,
        stabilising: s.stabilising,
        u_star: &d.model.u_star,
        weights: &w.name,
    })
}
