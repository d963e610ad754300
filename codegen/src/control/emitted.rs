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
use crate::expr::{ExprId, ExprPool, SignalKind, Symbol};
use crate::mechanics::Derivation;
use crate::program::Lowered;
use crate::program::{FunctionSpec, OutputSpec};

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
pub fn design_constants(a: &Lowered) -> Option<Result<ControlConstants, String>> {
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

/// The function specs of the control laws (`control_feedforward` and `control_tick` for the
/// feedforward form, then `control_step`), built in the derivation's pool from its gravity
/// vector and the designed gain; `program` lowers them.
pub fn function_specs(
    derivation: &mut Derivation,
    n: usize,
    c: &ControlConstants,
) -> Vec<FunctionSpec> {
    let gravity = derivation.dynamics.gravity.clone();
    let pool = &mut derivation.pool;
    let x = signals(pool, SignalKind::State, 2 * n);
    let xr = signals(pool, SignalKind::Reference, 2 * n);
    let law = Feedback {
        gain: &c.gain,
        x: &x,
        xr: &xr,
        gravity: &gravity,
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
    let step = match c.law {
        Law::Feedforward => {
            let g_ref = law.gravity_at(pool, &xr);
            specs.push(spec(
                n,
                "control_feedforward",
                "The feedforward term G(q_ref) (N·m) of the reference x_ref = [q_ref; q̇_ref]: compute once per reference and pass to `control_tick`.".into(),
                vec![SignalKind::Reference],
                g_ref.clone(),
            ));
            let cached = signals(pool, SignalKind::Feedforward, n);
            let tick = law.apply(pool, &cached);
            specs.push(spec(
                n,
                "control_tick",
                format!("One control tick with the feedforward cached: {doc_law}, g_ref = G(q_ref) from `control_feedforward`; no trigonometry. x = [q; q̇] measured, u in N·m. {gain_doc}"),
                vec![SignalKind::State, SignalKind::Reference, SignalKind::Feedforward],
                tick,
            ));
            law.apply(pool, &g_ref)
        }
        _ => {
            let g_now = law.gravity_at(pool, &x);
            law.apply(pool, &g_now)
        }
    };
    specs.push(spec(
        n,
        "control_step",
        format!(
            "The control law {doc_law} (N·m), x = [q; q̇] measured, x_ref the reference. {gain_doc}"
        ),
        vec![SignalKind::State, SignalKind::Reference],
        step,
    ));
    specs
}

/// The symbols `kind[0..len]`.
fn signals(pool: &mut ExprPool, kind: SignalKind, len: usize) -> Vec<ExprId> {
    (0..len)
        .map(|i| {
            pool.symbol(Symbol {
                kind,
                index: i as u16,
            })
        })
        .collect()
}

/// A vector-valued control-law spec without guards.
fn spec(
    n: usize,
    name: &str,
    doc: String,
    inputs: Vec<SignalKind>,
    out: Vec<ExprId>,
) -> FunctionSpec {
    FunctionSpec::infallible(name, doc, inputs, n, vec![OutputSpec::vector(name, out)])
}

/// The pieces of the law u = g − K(x − x_ref).
struct Feedback<'a> {
    gain: &'a DMatrix<f64>,
    x: &'a [ExprId],
    xr: &'a [ExprId],
    gravity: &'a [ExprId],
}

impl Feedback<'_> {
    /// `extra − K(x − x_ref)`, skipping zero gains.
    fn apply(&self, pool: &mut ExprPool, extra: &[ExprId]) -> Vec<ExprId> {
        (0..extra.len())
            .map(|i| {
                let mut terms = vec![(1.0, extra[i])];
                for j in 0..self.x.len() {
                    let k = self.gain[(i, j)];
                    if k != 0.0 {
                        let e = pool.sub(self.x[j], self.xr[j]);
                        terms.push((-k, e));
                    }
                }
                pool.linear_combination(terms, 0.0)
            })
            .collect()
    }

    /// G with q replaced by the first N entries of `vars`.
    fn gravity_at(&self, pool: &mut ExprPool, vars: &[ExprId]) -> Vec<ExprId> {
        let map: Vec<(Symbol, ExprId)> = (0..self.gravity.len())
            .map(|i| (Symbol::q(i), vars[i]))
            .collect();
        self.gravity
            .iter()
            .map(|&g| pool.substitute(g, &map))
            .collect()
    }
}
