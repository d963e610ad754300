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
    residual: f64,
    /// Only for a discrete design.
    #[serde(skip_serializing_if = "Option::is_none")]
    sample_period: Option<f64>,
    stabilising: bool,
    u_star: &'a [f64],
    weights: &'a str,
}

/// A matrix as its rows.
fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// The design, as JSON or as text (K and whether it stabilises).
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
        return Ok(format!(
            "{} — weights `{}` at q* = {:?}{}\nK ={}residual {:.2e}, stabilising: {}\n",
            law.label(),
            w.name,
            q_star,
            period.map_or(String::new(), |t| format!(", discrete at T = {t} s")),
            s.k,
            s.residual,
            s.stabilising
        ));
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
        residual: s.residual,
        sample_period: period,
        stabilising: s.stabilising,
        u_star: &d.model.u_star,
        weights: &w.name,
    })
}
