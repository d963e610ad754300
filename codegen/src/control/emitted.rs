//! The controller baked into the generated code: gains, operating point and the control-law
//! programs, designed at generation time.
//!
//! For the feedforward form, u = G(q_ref) − K(x − x_ref): `control_feedforward` computes
//! G(q_ref) once per reference (the trigonometry) and `control_tick` applies the law with it
//! cached (no trigonometry); `control_step` does both. For gravity compensation,
//! u = G(q) − K(x − x_ref), and `control_step` evaluates G at the measured q every tick.
//! The gain is the discrete-time LQR of the model's default weights at its sample period; a
//! gain table over the waypoints' operating points (designed with the waypoint weights) is
//! emitted as constants for gain scheduling.

use nalgebra::DMatrix;

use super::design::{self, Law};
use crate::expr::{ExprId, SignalKind, Symbol};
use crate::program::{factor_and_lower, FailureKind, FunctionSpec, OutputSpec};
use crate::Analysis;

/// Gains smaller than this fraction of the largest are rounding residue of exact zeros (the
/// decoupled yaw row of the paper's arm) and are not multiplied.
pub const GAIN_ZERO: f64 = 1e-12;

/// The designed controller constants.
#[derive(Clone, Debug)]
pub struct ControlConstants {
    /// The law.
    pub law: Law,
    /// Name of the weight set of `gain`.
    pub weights: String,
    /// Sample period (s).
    pub period: f64,
    /// q* (q̇* = 0).
    pub q_star: Vec<f64>,
    /// u* = G(q*).
    pub u_star: Vec<f64>,
    /// The gain, N × 2N (discrete-time LQR at `period`).
    pub gain: DMatrix<f64>,
    /// Waypoint gain table: (waypoint name, q of the waypoint, gain), designed with the
    /// waypoint weights.
    pub table: Vec<(String, Vec<f64>, DMatrix<f64>)>,
    /// Name of the weight set of the table.
    pub table_weights: String,
}

fn snap(k: &DMatrix<f64>) -> DMatrix<f64> {
    let scale = k.amax();
    k.map(|v| if v.abs() <= GAIN_ZERO * scale { 0.0 } else { v })
}

/// Designs the constants of a model's controller section (None without one).
pub fn design_constants(a: &Analysis) -> Option<Result<ControlConstants, String>> {
    let ctl = a.model.controller.as_ref()?;
    let law = Law::from(ctl.form);
    let run = || -> Result<ControlConstants, String> {
        let w = &ctl.weights[ctl.default_weights];
        let (q, r) = design::weights(w);
        let d = design::design(a, law, &ctl.operating_q, &q, &r, Some(ctl.sample_period)).map_err(
            |e| {
                format!(
                    "controller: weight set `{}` at the operating point: {e}",
                    w.name
                )
            },
        )?;
        let tw = &ctl.weights[ctl.waypoint_weights];
        let (tq, tr) = design::weights(tw);
        let mut table = Vec::new();
        if a.functions
            .programs
            .iter()
            .any(|p| p.name == "inverse_kinematics")
        {
            let targets = super::experiments::waypoint_joints(a)?;
            for (wp, qt) in a.model.waypoints.iter().zip(targets) {
                let dt = design::design(a, law, &qt, &tq, &tr, Some(ctl.sample_period)).map_err(
                    |e| format!("controller: gain table at waypoint `{}`: {e}", wp.name),
                )?;
                table.push((wp.name.clone(), qt, snap(dt.gain())));
            }
        }
        Ok(ControlConstants {
            law,
            weights: w.name.clone(),
            period: ctl.sample_period,
            q_star: ctl.operating_q.clone(),
            u_star: d.model.u_star.clone(),
            gain: snap(d.gain()),
            table,
            table_weights: tw.name.clone(),
        })
    };
    Some(run())
}

/// Appends the control programs to the analysis' function set.
pub fn append_programs(a: &mut Analysis, c: &ControlConstants) {
    let n = a.model.dof();
    let pool = &mut a.derivation.pool;
    let gravity = a.derivation.dynamics.gravity.clone();
    let x: Vec<ExprId> = (0..2 * n)
        .map(|i| {
            pool.symbol(Symbol {
                kind: SignalKind::State,
                index: i as u16,
            })
        })
        .collect();
    let xr: Vec<ExprId> = (0..2 * n)
        .map(|i| {
            pool.symbol(Symbol {
                kind: SignalKind::Reference,
                index: i as u16,
            })
        })
        .collect();
    // −K(x − x_ref), skipping zero gains.
    let feedback = |pool: &mut crate::expr::ExprPool, extra: &[ExprId]| -> Vec<ExprId> {
        (0..n)
            .map(|i| {
                let mut terms = vec![(1.0, extra[i])];
                for j in 0..2 * n {
                    let k = c.gain[(i, j)];
                    if k != 0.0 {
                        let e = pool.sub(x[j], xr[j]);
                        terms.push((-k, e));
                    }
                }
                pool.linear_combination(terms, 0.0)
            })
            .collect()
    };
    let at = |pool: &mut crate::expr::ExprPool, vars: &[ExprId]| -> Vec<ExprId> {
        let map: Vec<(Symbol, ExprId)> = (0..n).map(|i| (Symbol::q(i), vars[i])).collect();
        gravity.iter().map(|&g| pool.substitute(g, &map)).collect()
    };
    let doc_law = match c.law {
        Law::Feedforward => "u = G(q_ref) − K (x − x_ref)",
        _ => "u = G(q) − K (x − x_ref)",
    };
    let gain_doc = format!(
        "K is the discrete-time LQR gain of weights `{}` at T = {} s, designed at q* = {:?}.",
        c.weights, c.period, c.q_star
    );
    let mut specs = Vec::new();
    let spec = |name: &str, doc: String, inputs: Vec<SignalKind>, out: Vec<ExprId>| FunctionSpec {
        name: name.into(),
        doc,
        inputs,
        dof: n,
        outputs: vec![OutputSpec::vector(name, out)],
        guards: Vec::new(),
        fallible: false,
        failure: FailureKind::SingularMassMatrix,
        variant: String::new(),
    };
    let step = match c.law {
        Law::Feedforward => {
            let g_ref = at(pool, &xr);
            specs.push(spec(
                "control_feedforward",
                "The feedforward term G(q_ref) (N·m) of the reference x_ref = [q_ref; q̇_ref]: compute once per reference and pass to `control_tick`.".into(),
                vec![SignalKind::Reference],
                g_ref.clone(),
            ));
            let cached: Vec<ExprId> = (0..n)
                .map(|i| {
                    pool.symbol(Symbol {
                        kind: SignalKind::Feedforward,
                        index: i as u16,
                    })
                })
                .collect();
            let tick = feedback(pool, &cached);
            specs.push(spec(
                "control_tick",
                format!("One control tick with the feedforward cached: {doc_law}, g_ref = G(q_ref) from `control_feedforward`; no trigonometry. x = [q; q̇] measured, u in N·m. {gain_doc}"),
                vec![SignalKind::State, SignalKind::Reference, SignalKind::Feedforward],
                tick,
            ));
            feedback(pool, &g_ref)
        }
        _ => {
            let g_now = at(pool, &x);
            feedback(pool, &g_now)
        }
    };
    specs.push(spec(
        "control_step",
        format!(
            "The control law {doc_law} (N·m), x = [q; q̇] measured, x_ref the reference. {gain_doc}"
        ),
        vec![SignalKind::State, SignalKind::Reference],
        step,
    ));
    let mut factorizer = crate::program::optimize::Factorizer::new();
    for s in specs {
        let mut p = factor_and_lower(pool, &mut factorizer, s);
        crate::program::refine(&mut p);
        a.functions.programs.push(p);
    }
}
