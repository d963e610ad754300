//! The report's verdict: one line per claim of the source, decided by the numbers the other
//! sections computed; and the one computation only the verdict needs, the printed equations
//! (`report::printed`) against the derived ones.

use super::compute::Report;
use super::format::{cm, vector};
use super::{source_label, ReportSettings, CLAIM_BAND};
use crate::control::design::Law;
use crate::model::ControllerSpec;
use crate::program::Inputs;
use crate::report::printed;
use crate::Analysis;

/// One line of the verdict.
pub struct VerdictLine {
    /// The claim, in words.
    pub claim: String,
    /// "holds", "fails" or "cannot be tested".
    pub verdict: &'static str,
    /// The deciding numbers, and the section that shows them.
    pub numbers: String,
}

fn line(claim: &str, verdict: &'static str, numbers: String) -> VerdictLine {
    VerdictLine {
        claim: claim.to_string(),
        verdict,
        numbers,
    }
}

/// The printed equations' largest relative differences from the derived ones, at the seeded
/// states of [`printed::states`].
pub struct ErrataCheck {
    /// M as printed.
    pub mass: f64,
    /// G as printed.
    pub gravity: f64,
    /// C·q̇ as printed, per row.
    pub coriolis: [f64; 3],
    /// C·q̇ with erratum E4, per row.
    pub coriolis_corrected: [f64; 3],
    /// The Lagrangian as printed.
    pub lagrangian: f64,
    /// The Lagrangian with errata E1 and E2.
    pub lagrangian_corrected: f64,
}

/// The printed equations against the derived ones, when the model is an arm they describe.
pub fn errata_check(a: &Analysis) -> Option<ErrataCheck> {
    let pp = printed::Params::of(&a.model)?;
    let run = |name: &str, q: &[f64], qd: &[f64]| -> Vec<f64> {
        a.functions
            .get(name)
            .and_then(|p| {
                p.run(&Inputs {
                    q,
                    qd,
                    ..Default::default()
                })
                .ok()
            })
            .map(|mut o| o.remove(0))
            .unwrap_or_default()
    };
    // Largest |printed − derived| over the states, relative to the largest |derived|.
    type Printed<'p> = &'p dyn Fn(&[f64], &[f64]) -> Vec<f64>;
    let compare = |printed: Printed<'_>, name: &str| -> f64 {
        let (mut diff, mut scale) = (0.0_f64, f64::MIN_POSITIVE);
        for (t, v) in printed::states() {
            let d = run(name, &t, &v);
            for (x, y) in printed(&t, &v).iter().zip(&d) {
                diff = diff.max((x - y).abs());
                scale = scale.max(y.abs());
            }
        }
        diff / scale
    };
    // Per row of C·q̇, relative to the largest entry of the derived vector.
    let c_rows = |corrected: bool| -> [f64; 3] {
        let mut out = [0.0; 3];
        for (row, o) in out.iter_mut().enumerate() {
            let (mut diff, mut scale) = (0.0_f64, f64::MIN_POSITIVE);
            for (t, v) in printed::states() {
                let d = run("coriolis", &t, &v);
                diff = diff.max((pp.coriolis(&t, &v, corrected)[row] - d[row]).abs());
                scale = scale.max(d.iter().fold(0.0_f64, |m, x| m.max(x.abs())));
            }
            *o = diff / scale;
        }
        out
    };
    let l = |corrected: bool| {
        compare(
            &move |t, v| vec![pp.lagrangian(t, v, corrected)],
            "lagrangian",
        )
    };
    Some(ErrataCheck {
        mass: compare(&|t, _| pp.mass_matrix(t), "mass_matrix"),
        gravity: compare(&|t, _| pp.gravity(t), "gravity"),
        coriolis: c_rows(false),
        coriolis_corrected: c_rows(true),
        lagrangian: l(false),
        lagrangian_corrected: l(true),
    })
}

/// The verdict lines, in the report's order: the operating point, Table 2, the errata, the
/// waypoints, the printed gain, the tuning, erratum E3.
pub fn verdict(ctl: &ControllerSpec, settings: &ReportSettings, r: &Report) -> Vec<VerdictLine> {
    let mut lines = vec![equilibrium(r)];
    if let Some(c) = &r.claims {
        let n = c.counts;
        lines.push(line(
            "Table 2: more Q → faster rise and more torque, more R → slower and less",
            if n.fails == 0 && n.untestable == 0 { "holds" } else { "fails" },
            format!("{} of {} per-joint claims hold, {} fail, {} within ±{} %, {} untestable (section 7)", n.holds, c.total, n.fails, n.within, CLAIM_BAND * 100.0, n.untestable),
        ));
        if c.max_overshoot < 0.1 {
            lines.push(line(
                "Table 2: overshoot rises with Q and falls with R",
                "cannot be tested",
                format!(
                    "no step run of any weight set overshoots (largest {:.3} %)",
                    c.max_overshoot
                ),
            ));
        }
    }
    if let Some(e) = &r.errata_check {
        lines.extend(errata_lines(e));
    }
    lines.push(waypoint_line(ctl, settings, r));
    if let (Some(p), Some((wn, wd))) = (&r.printed_gain, r.waypoints.printed) {
        let law = Law::from(ctl.form);
        let (stable, radius) = p.model_law(ctl);
        let text = |w: Option<f64>| w.map_or_else(|| "none (the run fails)".to_string(), cm);
        lines.push(line(
            "the printed gain holds the arm and meets 1 cm at the waypoints",
            if stable && radius < 1.0 && wn.is_some_and(|w| w <= 0.01) && wd.is_some_and(|w| w <= 0.01) {
                "holds"
            } else {
                "fails"
            },
            format!(
                "closed loop under {}: {} (continuous), spectral radius {:.4} at T = {} s; waypoint error {} nominal, {} disturbed (sections 5 and 8)",
                law.label(),
                if stable { "stable" } else { "unstable" },
                radius,
                ctl.sample_period,
                text(wn),
                text(wd)
            ),
        ));
    }
    if let Some(t) = &r.tuning {
        let met = |m: &[crate::control::tune::Measured]| m.iter().filter(|m| m.met()).count();
        let best = &t.tuned.best;
        lines.push(line(
            "Q and R can only be tuned by trial and error",
            if best.met() { "fails" } else { "holds" },
            format!("`armgen tune` met {} of {} items of `{}` in {} evaluations, where `{}` meets {} (section 9)", met(&best.measured), best.measured.len(), t.path, t.tuned.evaluations, ctl.weights[ctl.default_weights].name, met(&t.initial.measured)),
        ));
    }
    if r.errata.is_some() {
        lines.push(line("eq. 14 writes ∂L/∂θ̇ for ∂L/∂θ (erratum E3)", "fails", "a typesetting error with no number to compute: the derivation above uses ∂L/∂θ (section 3)".into()));
    }
    lines
}

/// Whether x* is an equilibrium with the paper's u* = 0.
fn equilibrium(r: &Report) -> VerdictLine {
    let op = &r.operating_point;
    line(
        "x* = (0, 0, 90°) is an equilibrium with the paper's u* = 0",
        if op.accel_zero_input.iter().all(|v| v.abs() < 1e-9) {
            "holds"
        } else {
            "fails"
        },
        format!(
            "q̈(x*, 0) = {} rad/s²; with u* = G(q*) the drift is {:.1e} (section 4)",
            vector(&op.accel_zero_input),
            op.feedforward.drift
        ),
    )
}

/// The printed M, G, C·q̇ and Lagrangian against the derived ones.
fn errata_lines(e: &ErrataCheck) -> [VerdictLine; 3] {
    let tol = 1e-12;
    let verdict_of = |x: f64| if x <= tol { "holds" } else { "fails" };
    let (c, cc) = (e.coriolis, e.coriolis_corrected);
    [
        line(
            "M(θ) and G(θ) as printed (section 2.5)",
            verdict_of(e.mass.max(e.gravity)),
            format!("largest relative difference from the derived ones at 8 seeded states: M {:.1e}, G {:.1e}", e.mass, e.gravity),
        ),
        line(
            "C(θ, θ̇)·θ̇ as printed (section 2.5)",
            verdict_of(c.iter().fold(0.0, |a: f64, &b| a.max(b))),
            format!("relative difference from the derived C·q̇ per row: {:.1e}, {:.1e}, {:.1e}; with erratum E4 (sin(2θ2 + θ3) in c11): {:.1e}, {:.1e}, {:.1e} (section 3)", c[0], c[1], c[2], cc[0], cc[1], cc[2]),
        ),
        line(
            "the Lagrangian of eq. 12 as printed",
            verdict_of(e.lagrangian),
            format!("relative difference from the derived L: {:.1e}; with errata E1 and E2: {:.1e} (section 3)", e.lagrangian, e.lagrangian_corrected),
        ),
    ]
}

/// Table 4: every axis within 1 cm, nominal and disturbed.
fn waypoint_line(ctl: &ControllerSpec, settings: &ReportSettings, r: &Report) -> VerdictLine {
    let (payload, bits, limit) = settings.disturbance;
    let (worst_nominal, worst_disturbed) = r.waypoints.worst;
    let w = &ctl.weights[ctl.waypoint_weights];
    line(
        "every axis within 1 cm at the waypoints (Table 4)",
        if worst_nominal <= 0.01 && worst_disturbed <= 0.01 { "holds" } else { "fails" },
        format!(
            "largest error {} nominal, {} disturbed ({} g payload, {}-bit encoders, ±{} N·m), weights `{}` ({}) (section 8)",
            cm(worst_nominal),
            cm(worst_disturbed),
            payload * 1000.0,
            bits,
            limit,
            w.name,
            source_label(w)
        ),
    )
}
