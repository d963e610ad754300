//! The report as data: one struct per section, each filled by one function from the analysis
//! and the settings (the experiments run here, nothing is formatted). [`Report::compute`]
//! fills them in the report's order; `render` writes them.

use nalgebra::{Complex, DMatrix};

use super::runs::{self, StepResults};
use super::verdict::{self, ErrataCheck, VerdictLine};
use super::{source_label, ReportSettings, CLAIM_BAND};
use crate::control::design::{self, Design, DesignModel, Law};
use crate::control::experiments::{self, StepExperiment, WaypointExperiment};
use crate::control::lqr;
use crate::control::simulate::{step_metrics, SimConfig, StepMetrics};
use crate::control::tune::{self, Evaluation, TradeoffRow, Tuned};
use crate::emit::latex;
use crate::model::ControllerSpec;
use crate::program::{Inputs, OpCounts};
use crate::Analysis;

/// Every section of the report, computed.
pub struct Report {
    /// Section 2.
    pub equations: Equations,
    /// Section 2: every emitted function and its operation counts.
    pub functions: Vec<(String, OpCounts)>,
    /// Whether this is the paper's arm: the model came with the paper's errata (for the
    /// built-in model, and for a model file with MODEL.errata.md beside it). Only then does
    /// the report give the paper's verdict, errata and wording.
    pub paper: bool,
    /// Section 3: the paper's errata text, when the model has one.
    pub errata: Option<String>,
    /// Sections 4 to 9, or why they were not computed (no controller section, no
    /// stabilising design).
    pub control: Result<Control, String>,
    /// The last section: the firmware-in-the-loop text, or why it was not run.
    pub firmware: Result<String, String>,
    /// The printed equations against the derived ones, when the model has errata and is an
    /// arm they describe.
    pub errata_check: Option<ErrataCheck>,
    /// The verdict, one line per claim (shown first); empty unless [`Report::paper`].
    pub verdict: Vec<VerdictLine>,
}

/// The sections that need the controller section (4 to 9).
pub struct Control {
    /// Section 4.
    pub operating_point: OperatingPoint,
    /// Section 5: the designs of every weight set.
    pub gains: Vec<WeightDesigns>,
    /// Section 5: the gain printed in the source, when the model gives it.
    pub printed_gain: Option<PrintedGain>,
    /// Section 6 (with the tuned set's step test, when there is one), or why the step test
    /// failed.
    pub steps: Result<StepSection, String>,
    /// Section 7, when the model has the sets Table 2 compares.
    pub claims: Option<Claims>,
    /// Section 8, or why it was not run (no waypoints, no IK solution, a failed run).
    pub waypoints: Result<Waypoints, String>,
    /// Section 9, or why it was not run (no spec, a failed search).
    pub tuning: Result<Tuning, String>,
}

/// Section 2: the derived equations in LaTeX, or the derivation's structure when they are
/// too large to print.
pub enum Equations {
    /// The structure text (`report::structure_text`).
    Structure(String),
    /// T, V, the upper triangle of M (row, column, 0-based), C·q̇ and G.
    Formulas {
        /// Kinetic energy.
        kinetic: String,
        /// Potential energy.
        potential: String,
        /// M_ij for j ≥ i.
        mass: Vec<(usize, usize, String)>,
        /// (C q̇)_i.
        coriolis: Vec<String>,
        /// G_i.
        gravity: Vec<String>,
    },
}

/// Section 4: the operating point, its design models and the paper's u* = 0 there.
pub struct OperatingPoint {
    /// q*.
    pub q: Vec<f64>,
    /// The feedforward law's design model (its u* = G(q*)).
    pub feedforward: DesignModel,
    /// The gravity-compensated law's.
    pub gravity_compensated: DesignModel,
    /// q̈(x*, 0): the acceleration with the paper's u* = 0.
    pub accel_zero_input: Vec<f64>,
}

/// Section 5: one weight set's designs under the feedforward and gravity-compensated laws.
pub struct WeightDesigns {
    /// The set's name.
    pub name: String,
    /// Diagonal of Q.
    pub q_diagonal: Vec<f64>,
    /// Diagonal of R.
    pub r_diagonal: Vec<f64>,
    /// Where the set comes from ([`source_label`]).
    pub source: String,
    /// Per law, the continuous and discrete designs, or why the design failed.
    pub designs: Vec<(Law, Result<Design, String>)>,
}

/// Section 5: the gain printed in the source, fitted and closed around each law.
pub struct PrintedGain {
    /// The gain (n × 2n).
    pub k: DMatrix<f64>,
    /// M11(q*), kg·m².
    pub m11: f64,
    /// The Q11/R11 and Q44/R11 its first row fits.
    pub fit: (f64, f64),
    /// The smallest and largest Q11/R11 of the model's sets.
    pub set_ratios: (f64, f64),
    /// Whether a set is within 5 % of the fitted Q11/R11.
    pub fit_inside: bool,
    /// The closed loop under each law whose design model exists.
    pub closed_loops: Vec<ClosedLoop>,
}

/// A closed loop A − BK of the printed gain under one law.
pub struct ClosedLoop {
    /// The law.
    pub law: Law,
    /// Eigenvalues of A − BK (1/s).
    pub eigenvalues: Vec<Complex<f64>>,
    /// Continuous-time stable.
    pub stable: bool,
    /// Spectral radius of the discretised loop at the controller's period.
    pub radius: f64,
}

impl PrintedGain {
    /// (stable, spectral radius) under the model's law, (false, NaN) when that loop is missing.
    pub fn model_law(&self, ctl: &ControllerSpec) -> (bool, f64) {
        self.closed_loops
            .iter()
            .find(|c| c.law == Law::from(ctl.form))
            .map_or((false, f64::NAN), |c| (c.stable, c.radius))
    }
}

/// Section 6: the step tests, the conditioning where each step starts, and the printed gain's
/// runs.
pub struct StepSection {
    /// The step test's controller period, RK4 step and duration (s).
    pub config: (f64, f64, f64),
    /// Every set's step test (the tuned one last) and the comparison of the laws.
    pub results: StepResults,
    /// The condition number of M where joint j's step starts (none when M cannot be
    /// evaluated there).
    pub conditioning: Vec<Option<f64>>,
    /// The printed gain's step metrics per joint (under the model's law), or why the run
    /// failed.
    pub printed: Option<Vec<Result<StepMetrics, String>>>,
}

/// Section 7: Table 2's claims against the `initial` set.
pub struct Claims {
    /// One row per claim set and joint.
    pub rows: Vec<ClaimRow>,
    /// How many per-joint claims hold, fail, fall within the band or cannot be tested.
    pub counts: ClaimCounts,
    /// How many per-joint claims there are.
    pub total: usize,
    /// Per changed set, its diagonal divided by `initial`'s, when the model has `initial`.
    pub scalings: Option<Vec<Scaling>>,
    /// The largest overshoot of any step run of `initial` and the claim sets (%).
    pub max_overshoot: f64,
}

/// One claim set against `initial` on one joint.
pub struct ClaimRow {
    /// The claim ("Q increased", …).
    pub label: &'static str,
    /// The joint (0-based).
    pub joint: usize,
    /// Rise time: initial, changed.
    pub rise: (Option<f64>, Option<f64>),
    /// Whether the rise changed as claimed.
    pub rise_verdict: &'static str,
    /// Peak torque: initial, changed.
    pub torque: (f64, f64),
    /// Whether the torque changed as claimed.
    pub torque_verdict: &'static str,
}

/// Counts of the per-joint claims.
#[derive(Clone, Copy, Debug, Default)]
pub struct ClaimCounts {
    /// Hold.
    pub holds: usize,
    /// Fail.
    pub fails: usize,
    /// Change by less than the band.
    pub within: usize,
    /// Cannot be tested (no rise).
    pub untestable: usize,
}

/// A changed set's diagonal entries relative to `initial`'s.
pub struct Scaling {
    /// The set's name.
    pub name: String,
    /// Q position entries, changed / initial.
    pub q_position: Vec<f64>,
    /// Q velocity entries.
    pub q_velocity: Vec<f64>,
    /// R entries.
    pub r: Vec<f64>,
}

/// Section 8: the waypoint test nominal and disturbed, and the printed gain's.
pub struct Waypoints {
    /// Move and hold times per waypoint (s).
    pub timing: (f64, f64),
    /// The disturbed case: payload (kg), encoder bits, torque limit (N·m).
    pub disturbance: (f64, u32, f64),
    /// Plant = model, exact sensors.
    pub nominal: WaypointExperiment,
    /// Payload, quantised encoders, torque limits.
    pub disturbed: WaypointExperiment,
    /// The largest error on any axis (m), nominal and disturbed.
    pub worst: (f64, f64),
    /// The printed gain's largest errors (m), nominal and disturbed, or why the run fails.
    pub printed: Option<PrintedWaypoints>,
}

/// The printed gain's waypoint runs: the largest error (m) of each, or why it fails.
pub type PrintedWaypoints = (Result<f64, String>, Result<f64, String>);

/// Section 9: a weight set tuned to a spec, beside the default set, and its trade-off.
pub struct Tuning {
    /// The spec's path as shown.
    pub path: String,
    /// The search's result.
    pub tuned: Tuned,
    /// The default set judged by the spec.
    pub initial: Evaluation,
    /// The tuned set's trade-off as R is scaled.
    pub tradeoff: Vec<TradeoffRow>,
}

/// Table 2's claims against one weight change: (label, set name, "faster/more torque" expected).
const CLAIMS: [(&str, &str, bool); 4] = [
    ("Q increased", "q_up", true),
    ("Q decreased", "q_down", false),
    ("R increased", "r_up", false),
    ("R decreased", "r_down", true),
];

impl Report {
    /// Runs every experiment of the report and fills its sections; a section whose input is
    /// missing holds why instead. Fails only when the model cannot be evaluated at all.
    pub fn compute(
        a: &Analysis,
        errata: Option<&str>,
        settings: &ReportSettings,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Report, String> {
        progress("equations");
        let equations = equations(a);
        let functions = a
            .functions
            .programs
            .iter()
            .map(|p| (p.name.clone(), p.op_counts()))
            .collect();
        let control = match &a.model.controller {
            None => Err(NO_CONTROLLER.to_string()),
            Some(ctl) => Control::compute(a, ctl, settings, progress),
        };
        let paper = errata.is_some();
        let errata_check = errata.and_then(|_| verdict::errata_check(a));
        let mut report = Report {
            equations,
            functions,
            paper,
            errata: errata.map(str::to_string),
            control,
            firmware: settings.firmware.clone(),
            errata_check,
            verdict: Vec::new(),
        };
        if paper {
            report.verdict = verdict::verdict(a.model.controller.as_ref(), settings, &report);
        }
        Ok(report)
    }
}

/// Why sections 4 to 9 are missing from a model without a controller section, and what
/// enables them.
pub const NO_CONTROLLER: &str = "the model has no controller section (`armgen import ROBOT.urdf --out ROBOT.ron` writes one; README, Controller section, lists its fields)";

impl Control {
    /// Sections 4 to 9 for a model with a controller section.
    fn compute(
        a: &Analysis,
        ctl: &ControllerSpec,
        settings: &ReportSettings,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Control, String> {
        progress("linearisation");
        let operating_point = operating_point(a, ctl)?;
        progress("LQR gains");
        let gains = ctl
            .weights
            .iter()
            .map(|w| weight_designs(a, ctl, w))
            .collect::<Result<Vec<_>, _>>()?;
        let printed_gain = ctl
            .reference_gain
            .as_ref()
            .map(|k| printed_gain(a, ctl, &operating_point, k));
        let results = runs::run_steps(a, settings, progress)
            .map_err(|e| format!("the step test failed: {e}"));
        let (tuning, tuned_step) = match &settings.spec {
            None => (Err(NO_SPEC.to_string()), None),
            Some(spec) => match tuning(a, ctl, settings, spec, progress) {
                Ok((tuning, step)) => (Ok(tuning), Some(step)),
                Err(e) => (Err(e), None),
            },
        };
        let steps = results.map(|mut results| {
            results.by_weights.extend(tuned_step);
            step_section(a, ctl, settings, results, printed_gain.as_ref())
        });
        let claims = steps.as_ref().ok().and_then(|s| claims(ctl, &s.results));
        let waypoints = if a.model.waypoints.len() < 2 {
            Err(format!("the model lists {} waypoints; the test needs at least two (a `waypoints` list of named positions in m that the arm can reach)", a.model.waypoints.len()))
        } else {
            waypoints(a, ctl, settings, printed_gain.as_ref(), progress)
        };
        Ok(Control {
            operating_point,
            gains,
            printed_gain,
            steps,
            claims,
            waypoints,
            tuning,
        })
    }
}

/// Why section 9 is missing without a spec, and what enables it.
pub const NO_SPEC: &str = "no tuning spec was given (`armgen report MODEL --spec SPEC.ron` tunes a weight set to it; models/specs/ has examples)";

/// Section 2.
fn equations(a: &Analysis) -> Equations {
    if !crate::report::formulas_printable(a) {
        return Equations::Structure(crate::report::structure_text(a));
    }
    let pool = &a.derivation.pool;
    let d = &a.derivation.dynamics;
    let n = a.model.dof();
    let tex = |e| latex::expression(pool, e);
    Equations::Formulas {
        kinetic: tex(d.kinetic_energy),
        potential: tex(d.potential_energy),
        mass: (0..n)
            .flat_map(|i| (i..n).map(move |j| (i, j)))
            .map(|(i, j)| (i, j, tex(d.mass_matrix[i][j])))
            .collect(),
        coriolis: d.coriolis.iter().take(n).map(|&e| tex(e)).collect(),
        gravity: d.gravity.iter().take(n).map(|&e| tex(e)).collect(),
    }
}

/// Section 4.
fn operating_point(a: &Analysis, ctl: &ControllerSpec) -> Result<OperatingPoint, String> {
    let q_star = &ctl.operating_q;
    let n = a.model.dof();
    let model =
        |law| design::design_model(a, law, q_star).map_err(|e| format!("operating point: {e}"));
    let feedforward = model(Law::Feedforward)?;
    let gravity_compensated = model(Law::GravityCompensation)?;
    let zero = vec![0.0; n];
    let accel_zero_input = a
        .functions
        .get("forward_dynamics")
        .expect("every model has forward dynamics")
        .run(&Inputs {
            q: q_star,
            qd: &zero,
            tau: &zero,
            ..Default::default()
        })
        .map_err(|e| e.to_string())?
        .remove(0);
    Ok(OperatingPoint {
        q: q_star.clone(),
        feedforward,
        gravity_compensated,
        accel_zero_input,
    })
}

/// Section 5, one weight set.
fn weight_designs(
    a: &Analysis,
    ctl: &ControllerSpec,
    w: &crate::model::NamedWeights,
) -> Result<WeightDesigns, String> {
    let n = a.model.dof();
    let (q, r) = design::weights(w);
    let designs = [Law::Feedforward, Law::GravityCompensation]
        .into_iter()
        .map(|law| {
            let d = design::design(a, law, &ctl.operating_q, &q, &r, Some(ctl.sample_period))
                .map_err(|e| e.to_string());
            (law, d)
        })
        .collect();
    Ok(WeightDesigns {
        name: w.name.clone(),
        q_diagonal: (0..2 * n).map(|i| q[(i, i)]).collect(),
        r_diagonal: (0..n).map(|i| r[(i, i)]).collect(),
        source: source_label(w),
        designs,
    })
}

/// Section 5, the printed gain: the fit of its first row and its closed loops.
fn printed_gain(
    a: &Analysis,
    ctl: &ControllerSpec,
    op: &OperatingPoint,
    k: &[Vec<f64>],
) -> PrintedGain {
    let n = a.model.dof();
    let kp = DMatrix::from_fn(n, 2 * n, |i, j| k[i][j]);
    let m11 = op.feedforward.b[(n, 0)].recip();
    let (k1, k4) = (kp[(0, 0)], kp[(0, n)]);
    let ratios: Vec<f64> = ctl.weights.iter().map(|w| w.q[0][0] / w.r[0][0]).collect();
    let set_ratios = ratios
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let fit = k1 * k1;
    let fit_inside = ratios.iter().any(|&r| (r - fit).abs() <= 0.05 * fit);
    let closed_loops = [
        Law::Feedforward,
        Law::GravityCompensation,
        Law::PaperZeroInput,
    ]
    .into_iter()
    .filter_map(|law| {
        let dm = design::design_model(a, law, &op.q).ok()?;
        let eigenvalues = lqr::eigenvalues(&(&dm.a - &dm.b * &kp)).unwrap_or_default();
        let (ad, bd) = lqr::discretize(&dm.a, &dm.b, ctl.sample_period);
        let radius = lqr::eigenvalues(&(&ad - &bd * &kp))
            .unwrap_or_default()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        let stable = !eigenvalues.is_empty() && eigenvalues.iter().all(|l| l.re < 0.0);
        Some(ClosedLoop {
            law,
            eigenvalues,
            stable,
            radius,
        })
    })
    .collect();
    PrintedGain {
        m11,
        fit: (fit, k4 * k4 - 2.0 * m11 * k1),
        set_ratios,
        fit_inside,
        closed_loops,
        k: kp,
    }
}

/// Section 9: tunes a set to the spec; also returns its step test, drawn with the model's
/// sets in section 6.
fn tuning(
    a: &Analysis,
    ctl: &ControllerSpec,
    settings: &ReportSettings,
    (path, text): &(String, String),
    progress: &mut dyn FnMut(&str),
) -> Result<(Tuning, StepExperiment), String> {
    progress("tuning to the spec");
    let plan = tune::load_spec(text, path, &a.model).map_err(|e| e.to_string())?;
    let tuned = tune::tune(a, &plan, None, "tuned", &mut |_| {})?;
    let initial = tune::evaluate(a, &plan, &ctl.weights[ctl.default_weights]);
    let step = experiments::step_test(
        a,
        &tuned.best.weights,
        Law::from(ctl.form),
        &SimConfig::step_test(settings.step),
    )?;
    let tradeoff = tune::tradeoff(a, &plan, &tuned.best.weights);
    let tuning = Tuning {
        path: path.clone(),
        tuned,
        initial,
        tradeoff,
    };
    Ok((tuning, step))
}

/// Section 6: the conditioning of M where each step starts, and the printed gain's runs.
fn step_section(
    a: &Analysis,
    ctl: &ControllerSpec,
    settings: &ReportSettings,
    results: StepResults,
    printed: Option<&PrintedGain>,
) -> StepSection {
    let n = a.model.dof();
    // Where each step starts, as the step test ran it.
    let start = |j: usize| match results.by_weights.first() {
        Some(e) => e.starts[j].clone(),
        None => ctl.operating_q.clone(),
    };
    let conditioning = (0..n)
        .map(|j| {
            let q0 = start(j);
            let m = a
                .functions
                .get("mass_matrix")
                .expect("every model has a mass matrix")
                .run(&Inputs {
                    q: &q0,
                    ..Default::default()
                })
                .map(|o| DMatrix::from_row_slice(n, n, &o[0]))
                .ok();
            m.map(|m| m.symmetric_eigenvalues())
                .map(|e| e.max() / e.min().max(f64::MIN_POSITIVE))
        })
        .collect();
    let printed = printed.map(|p| {
        let law = Law::from(ctl.form);
        let cfg = SimConfig::step_test(settings.step);
        (0..n)
            .map(|j| {
                experiments::step_run(a, law, &p.k, &cfg, j)
                    .map(|(run, start, target)| step_metrics(&run, j, start[j], target[j]))
            })
            .collect()
    });
    StepSection {
        config: settings.step,
        results,
        conditioning,
        printed,
    }
}

/// Judges one claimed change: `should_rise`, whether the value should grow; a change within
/// [`CLAIM_BAND`] of the initial value is "within band".
fn judge(initial: Option<f64>, changed: Option<f64>, should_rise: bool) -> &'static str {
    match (initial, changed) {
        (Some(a), Some(b)) => {
            if (b - a).abs() <= CLAIM_BAND * a.abs() {
                "within band"
            } else if (b > a) == should_rise {
                "holds"
            } else {
                "fails"
            }
        }
        _ => "cannot be tested (no rise)",
    }
}

/// Section 7, when the step tests include `initial` and at least one claim set.
fn claims(ctl: &ControllerSpec, steps: &StepResults) -> Option<Claims> {
    let by_name = |name: &str| steps.by_weights.iter().find(|e| e.weights == name);
    let base = by_name("initial")?;
    let sets: Vec<(&str, &StepExperiment, bool)> = CLAIMS
        .iter()
        .filter_map(|&(label, set, more)| by_name(set).map(|e| (label, e, more)))
        .collect();
    if sets.is_empty() {
        return None;
    }
    let n = base.metrics.len();
    let mut rows = Vec::new();
    let mut counts = ClaimCounts::default();
    for &(label, e, more) in &sets {
        for j in 0..n {
            // `more`: the change should speed the rise and raise the torque.
            let rise = (base.metrics[j].rise_time, e.metrics[j].rise_time);
            let torque = (base.metrics[j].peak_torque, e.metrics[j].peak_torque);
            let rise_verdict = judge(rise.0, rise.1, !more);
            let torque_verdict = judge(Some(torque.0), Some(torque.1), more);
            for v in [rise_verdict, torque_verdict] {
                match v {
                    "holds" => counts.holds += 1,
                    "fails" => counts.fails += 1,
                    "within band" => counts.within += 1,
                    _ => counts.untestable += 1,
                }
            }
            rows.push(ClaimRow {
                label,
                joint: j,
                rise,
                rise_verdict,
                torque,
                torque_verdict,
            });
        }
    }
    // How each changed set differs from `initial`, computed from the weights.
    let weights = |name: &str| ctl.weights.iter().find(|w| w.name == name);
    let scalings = weights("initial").map(|w0| {
        sets.iter()
            .filter_map(|&(_, e, _)| weights(&e.weights))
            .map(|w| {
                let ratio = |a: &[Vec<f64>], b: &[Vec<f64>], range: std::ops::Range<usize>| {
                    range.map(|i| b[i][i] / a[i][i]).collect()
                };
                Scaling {
                    name: w.name.clone(),
                    q_position: ratio(&w0.q, &w.q, 0..n),
                    q_velocity: ratio(&w0.q, &w.q, n..2 * n),
                    r: ratio(&w0.r, &w.r, 0..n),
                }
            })
            .collect()
    });
    // The paper's sets only (not a tuned one).
    let max_overshoot = std::iter::once(base)
        .chain(sets.iter().map(|c| c.1))
        .flat_map(|e| e.metrics.iter().map(|m| m.overshoot))
        .fold(0.0_f64, f64::max);
    Some(Claims {
        total: sets.len() * n * 2,
        rows,
        counts,
        scalings,
        max_overshoot,
    })
}

/// The largest error on any axis of a waypoint run (m).
fn worst_error(e: &WaypointExperiment) -> f64 {
    e.rows.iter().fold(0.0, |worst: f64, r| {
        worst.max(r.error().iter().copied().fold(0.0, f64::max))
    })
}

/// Section 8: the model's waypoint runs, and the printed gain's in the same scenarios.
fn waypoints(
    a: &Analysis,
    ctl: &ControllerSpec,
    settings: &ReportSettings,
    printed: Option<&PrintedGain>,
    progress: &mut dyn FnMut(&str),
) -> Result<Waypoints, String> {
    let (nominal, disturbed) = runs::run_waypoints(a, settings, progress)?;
    let worst = (worst_error(&nominal), worst_error(&disturbed));
    let printed = printed.map(|p| {
        let law = Law::from(ctl.form);
        let (move_time, hold_time) = settings.waypoint_timing;
        let (nominal_cfg, disturbed_cfg, plant) = runs::waypoint_configs(a, ctl, settings);
        let run = |plant: &Analysis, cfg: &SimConfig| {
            experiments::waypoint_test_with_gain(a, plant, &p.k, law, cfg, move_time, hold_time)
                .map(|e| e.worst_error())
        };
        (run(a, &nominal_cfg), run(&plant, &disturbed_cfg))
    });
    Ok(Waypoints {
        timing: settings.waypoint_timing,
        disturbance: settings.disturbance,
        nominal,
        disturbed,
        worst,
        printed,
    })
}
