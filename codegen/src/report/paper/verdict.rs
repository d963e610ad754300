//! The report's verdict: one line per claim of the source, decided by the numbers the other
//! sections computed; and the one computation only the verdict needs, the printed equations
//! (`report::printed`) against the derived ones.

use super::compute::{Control, PrintedGain, PrintedWaypoints, Report, Tuning, Waypoints};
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
/// waypoints (armgen's weights, then the printed gain), the tuning, erratum E3. Lines whose
/// section was not computed (no controller section) are left out.
pub fn verdict(
    ctl: Option<&ControllerSpec>,
    settings: &ReportSettings,
    r: &Report,
) -> Vec<VerdictLine> {
    let mut lines = Vec::new();
    let control = match (ctl, &r.control) {
        (Some(ctl), Ok(c)) => Some((ctl, c)),
        _ => None,
    };
    if let Some((_, c)) = control {
        lines.push(equilibrium(c));
        lines.extend(claim_lines(c));
    }
    if let Some(e) = &r.errata_check {
        lines.extend(errata_lines(e));
    }
    if let Some((ctl, c)) = control {
        if let Ok(w) = &c.waypoints {
            lines.push(waypoint_line(ctl, settings, w));
            if let (Some(p), Some(printed)) = (&c.printed_gain, &w.printed) {
                lines.push(printed_gain_line(ctl, p, printed));
            }
        }
        if let Ok(t) = &c.tuning {
            lines.push(tuning_line(ctl, t));
        }
    }
    if r.errata.is_some() {
        lines.push(line(
            "eq. 14 as printed: d/dt(∂L/∂θ̇) − ∂L/∂θ̇ = τ, the second term a derivative by θ̇",
            "fails",
            "a typo (erratum E3): the Euler–Lagrange equation's second term is ∂L/∂θ, which the derivation above uses; nothing to compute (section 3)".into(),
        ));
    }
    lines
}

/// Table 2's claims, from section 7.
fn claim_lines(c: &Control) -> Vec<VerdictLine> {
    let Some(c) = &c.claims else {
        return Vec::new();
    };
    let n = c.counts;
    let mut lines = vec![line(
        "Table 2: more Q → faster rise and more torque, more R → slower and less",
        if n.fails == 0 && n.untestable == 0 { "holds" } else { "fails" },
        format!("{} of {} per-joint claims hold, {} fail, {} within ±{} %, {} untestable, on the rise times (s) and peak torques (N·m) of section 7", n.holds, c.total, n.fails, n.within, CLAIM_BAND * 100.0, n.untestable),
    )];
    if c.max_overshoot < 0.1 {
        lines.push(line(
            "Table 2: overshoot rises with Q and falls with R",
            "cannot be tested",
            format!(
                "no step run of any weight set overshoots (largest {:.3} % of the step)",
                c.max_overshoot
            ),
        ));
    }
    lines
}

/// The printed gain at the waypoints: stable, and within 1 cm.
fn printed_gain_line(
    ctl: &ControllerSpec,
    p: &PrintedGain,
    (wn, wd): &PrintedWaypoints,
) -> VerdictLine {
    let law = Law::from(ctl.form);
    let (stable, radius) = p.model_law(ctl);
    let meets = |w: &Result<f64, String>| w.as_ref().is_ok_and(|w| *w <= 0.01);
    line(
        "Table 4 with the paper's printed gain K (section 3.2): it holds the arm and every axis is within 1 cm at the waypoints (section 2.3)",
        if stable && radius < 1.0 && meets(wn) && meets(wd) { "holds" } else { "fails" },
        format!(
            "closed loop under {}: {} (continuous), spectral radius {:.4} (dimensionless) at T = {} s; largest waypoint error: nominal {}; disturbed {} (sections 5 and 8)",
            law.label(),
            if stable { "stable" } else { "unstable" },
            radius,
            ctl.sample_period,
            printed_error_text(wn, radius >= 1.0),
            printed_error_text(wd, radius >= 1.0)
        ),
    )
}

/// A printed-gain waypoint run's largest error, or why there is none: a run stops when the
/// state leaves where the model is defined, which an unstable loop (`diverges`) reaches.
pub(super) fn printed_error_text(w: &Result<f64, String>, diverges: bool) -> String {
    match w {
        Ok(w) => cm(*w),
        Err(why) if diverges => format!("none, the run stops: the discrete loop is unstable, so the arm diverges until the simulation cannot continue ({why})"),
        Err(why) => format!("none, the run stops ({why})"),
    }
}

/// What the paper says of tuning, against `armgen tune`.
fn tuning_line(ctl: &ControllerSpec, t: &Tuning) -> VerdictLine {
    let met = |m: &[crate::control::tune::Measured]| m.iter().filter(|m| m.met()).count();
    let best = &t.tuned.best;
    line(
        "tuning Q and R lacks a structured method: the paper tuned them by trial and error (sections 4 and 5)",
        if best.met() { "fails" } else { "cannot be tested" },
        format!("a structured search, `armgen tune`, met {} of {} items of `{}` in {} evaluations, where `{}` meets {} (section 9)", met(&best.measured), best.measured.len(), t.path, t.tuned.evaluations, ctl.weights[ctl.default_weights].name, met(&t.initial.measured)),
    )
}

/// Whether x* is an equilibrium with the paper's u* = 0.
fn equilibrium(c: &Control) -> VerdictLine {
    let op = &c.operating_point;
    line(
        "x* = (0, 0, 90°) is an equilibrium with the paper's u* = 0",
        if op.accel_zero_input.iter().all(|v| v.abs() < 1e-9) {
            "holds"
        } else {
            "fails"
        },
        format!(
            "q̈(x*, 0) = {} rad/s²; with u* = G(q*) the largest |q̈| is {:.1e} rad/s² (section 4)",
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
            format!("largest relative difference (dimensionless) from the derived ones at 8 seeded states: M {:.1e}, G {:.1e}", e.mass, e.gravity),
        ),
        line(
            "C(θ, θ̇)·θ̇ as printed (section 2.5)",
            verdict_of(c.iter().fold(0.0, |a: f64, &b| a.max(b))),
            format!("relative difference (dimensionless) from the derived C·q̇ per row: {:.1e}, {:.1e}, {:.1e}; with erratum E4 (sin(2θ2 + θ3) in c11): {:.1e}, {:.1e}, {:.1e} (section 3)", c[0], c[1], c[2], cc[0], cc[1], cc[2]),
        ),
        line(
            "the Lagrangian of eq. 12 as printed",
            verdict_of(e.lagrangian),
            format!("relative difference (dimensionless) from the derived L: {:.1e}; with errata E1 and E2: {:.1e} (section 3)", e.lagrangian, e.lagrangian_corrected),
        ),
    ]
}

/// Table 4: every axis within 1 cm, nominal and disturbed, with the model's waypoint weights.
fn waypoint_line(ctl: &ControllerSpec, settings: &ReportSettings, w: &Waypoints) -> VerdictLine {
    let (payload, bits, limit) = settings.disturbance;
    let (worst_nominal, worst_disturbed) = w.worst;
    let set = &ctl.weights[ctl.waypoint_weights];
    let ours = source_label(set).contains("armgen's own");
    let claim = format!(
        "Table 4: every axis within 1 cm at the waypoints (the requirement of section 2.3), with {} weights `{}`, not the paper's printed gain",
        if ours { "armgen's own" } else { "the model's" },
        set.name
    );
    line(
        &claim,
        if worst_nominal <= 0.01 && worst_disturbed <= 0.01 { "holds" } else { "fails" },
        format!(
            "largest error {} nominal, {} disturbed ({} g payload, {}-bit encoders, ±{} N·m), weights `{}` ({}) (section 8)",
            cm(worst_nominal),
            cm(worst_disturbed),
            payload * 1000.0,
            bits,
            limit,
            set.name,
            source_label(set)
        ),
    )
}
