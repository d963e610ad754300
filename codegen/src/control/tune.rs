//! Structured Q/R tuning to stated specifications (`armgen tune`): the paper's "trial and
//! error" replaced by a search whose judge is the nonlinear step and waypoint experiments.
//!
//! A [`Spec`] (a RON file, validated like a model) states per joint and overall: rise time,
//! settling time, overshoot and peak torque bounds (the peak torque defaulting to the joints'
//! effort limits, and held at them), and a waypoint error bound under a disturbance scenario. The search works on
//! diagonal Q = diag(q_pos, q_vel) and R = diag(r) in log space, from Bryson's rule (or a given
//! weight set): a compass (pattern) search — each of the 3N log-weights in turn is moved by ±δ
//! and the move kept when the spec's total violation drops; δ halves after a sweep without
//! progress. Why this method: the judge is a simulation whose metrics are piecewise constant in
//! the weights (a rise time moves by whole RK4 steps), so gradients are useless and a
//! derivative-free method is needed; with 3N ≤ 21 parameters and a cap on the evaluations a
//! compass search is small, deterministic (fixed order, no randomness: the same spec gives the
//! same weights) and provably reaches a point where no coordinate move of the final size helps
//! (Kolda, Lewis, Torczon 2003). No optimiser crate is needed for forty lines.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Deserialize;

use super::design::Law;
use super::experiments::{step_run, step_test, waypoint_test};
use super::simulate::{step_metrics, with_mass_error, with_payload, SimConfig, StepMetrics};
use crate::model::{ControllerForm, Model, ModelError, NamedWeights, Problem};
use crate::program::Lowered;

/// A tuning specification (the file `armgen tune --spec` reads).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// The control law (default: the model's controller form).
    pub law: Option<ControllerForm>,
    /// Control period (s) of the experiments (default: the model's sample period).
    pub sample_period: Option<f64>,
    /// Bounds for every joint (each optional).
    pub all_joints: JointSpec,
    /// Bounds per joint, overriding `all_joints` item by item (empty, or one per joint).
    pub joints: Vec<JointSpec>,
    /// Largest error of the tool on any axis at the waypoints (m), in the disturbance scenario.
    pub waypoint_error: Option<f64>,
    /// The disturbance scenario of the waypoint test.
    pub disturbance: Disturbance,
    /// Length of each step run (s); default 5.
    pub step_duration: Option<f64>,
    /// Most experiment evaluations the search may make; default 400.
    pub max_evaluations: Option<usize>,
}

/// Step-response bounds of one joint (each optional).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct JointSpec {
    /// 10–90 % rise time ≤ (s).
    pub rise_time: Option<f64>,
    /// 2 % settling time ≤ (s).
    pub settling_time: Option<f64>,
    /// Overshoot ≤ (% of the step).
    pub overshoot: Option<f64>,
    /// Peak |τ| of the stepping joint ≤ (N·m); default: the joint's effort limit, if any (a
    /// bound above the effort limit is held at it).
    pub peak_torque: Option<f64>,
}

/// The disturbance scenario of the waypoint test.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Disturbance {
    /// Unmodelled payload at the tool (kg).
    pub payload: f64,
    /// Encoder resolution (bits per revolution); none: exact.
    pub encoder_bits: Option<u32>,
    /// Torque limit (N·m, every joint, held at each joint's effort limit where that is lower);
    /// none: the effort limits (unlimited for a joint without one).
    pub torque_limit: Option<f64>,
    /// Plant masses and inertias scaled by 1 + this (e.g. 0.1: 10 % heavier than modelled).
    pub mass_error: f64,
}

/// One bound of the spec: what, on which joint, ≤ what.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// E.g. "rise time θ2 (s)".
    pub label: String,
    /// The bound.
    pub limit: f64,
    /// What it measures.
    kind: Kind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Rise(usize),
    Settling(usize),
    Overshoot(usize),
    PeakTorque(usize),
    WaypointError,
}

/// A measured item.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// The item.
    pub item: Item,
    /// Its value (`None`: never reached in the run, e.g. a step that does not rise).
    pub value: Option<f64>,
}

impl Measured {
    /// Within the bound.
    pub fn met(&self) -> bool {
        self.value.is_some_and(|v| v <= self.item.limit)
    }

    /// The relative violation, 0 when met; a missing value counts as a large one.
    fn violation(&self) -> f64 {
        violation_of(self.item.limit, self.value)
    }
}

/// The relative violation of `value` against the bound `limit`: 0 when within it, at most
/// 10 (also for a value never reached).
fn violation_of(limit: f64, value: Option<f64>) -> f64 {
    match value {
        None => 10.0,
        Some(v) => {
            let scale = limit.abs().max(1e-9);
            ((v - limit) / scale).clamp(0.0, 10.0)
        }
    }
}

/// A validated spec: its items, the law and the experiment settings.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Every bound, in order: per joint (rise, settling, overshoot, peak torque), then the
    /// waypoint error.
    pub items: Vec<Item>,
    law: Law,
    period: f64,
    duration: f64,
    disturbance: Disturbance,
    max_evaluations: usize,
}

impl Plan {
    /// The step test's settings: the plan's control period, RK4 steps of a tenth of it (at
    /// most 1 ms), the plan's duration, exact sensors and no limits.
    fn step_config(&self) -> SimConfig {
        SimConfig::step_test((self.period, (self.period / 10.0).min(1e-3), self.duration))
    }
}

/// Reads and validates a spec for `model`: RON syntax errors with line:column, semantic ones
/// with the field path (the same messages as model files).
pub fn load_spec(text: &str, source: &str, model: &Model) -> Result<Plan, ModelError> {
    let spec: Spec = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(text.strip_prefix('\u{feff}').unwrap_or(text))
        .map_err(|e| ModelError::syntax(source, text, e))?;
    plan(&spec, model).map_err(|problems| ModelError::Invalid {
        path: source.to_string(),
        problems,
    })
}

/// Reads a spec against a model: every problem collected (the joints' bounds, the waypoint
/// bound, the disturbance, the run's settings), or the plan of what to meet.
fn plan(spec: &Spec, model: &Model) -> Result<Plan, Vec<Problem>> {
    let mut problems = Vec::new();
    let Some(ctl) = &model.controller else {
        problems.push(Problem {
            field: "controller".into(),
            message: "the model has no controller section to tune".into(),
        });
        return Err(problems);
    };
    let mut report = |field: String, message: String| problems.push(Problem { field, message });
    let mut items = joint_items(spec, model, &mut report);
    items.extend(waypoint_item(spec, model, &mut report));
    disturbance_rules(&spec.disturbance, &mut report);
    let (period, duration, max_evaluations) = run_settings(spec, ctl.sample_period, &mut report);
    if items.is_empty() {
        report(
            "all_joints".into(),
            "the spec states nothing to meet: give at least one bound (and the joints have no effort limits to bound the torque by default)".into(),
        );
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    Ok(Plan {
        items,
        law: Law::from(spec.law.unwrap_or(ctl.form)),
        period,
        duration,
        disturbance: spec.disturbance.clone(),
        max_evaluations,
    })
}

/// A spec's bound absent or a positive finite number.
fn positive(v: Option<f64>) -> bool {
    v.is_none_or(|v| v.is_finite() && v > 0.0)
}

/// The per-joint bounds (rise and settling time, overshoot, peak torque: a joint's own entry,
/// else `all_joints`, the peak torque defaulting to the effort limit).
fn joint_items(spec: &Spec, model: &Model, report: &mut impl FnMut(String, String)) -> Vec<Item> {
    let n = model.dof();
    if !spec.joints.is_empty() && spec.joints.len() != n {
        report(
            "joints".into(),
            format!(
                "give one entry per joint ({n}) or none, got {}",
                spec.joints.len()
            ),
        );
    }
    let mut items = Vec::new();
    for j in 0..n {
        let own = spec.joints.get(j);
        let pick = |f: fn(&JointSpec) -> Option<f64>| own.and_then(f).or(f(&spec.all_joints));
        let at = |what: &str| {
            if own.is_some() {
                format!("joints[{j}].{what}")
            } else {
                format!("all_joints.{what}")
            }
        };
        // A joint cannot be asked for more than its actuator gives: a stated bound above the
        // effort limit is held at the limit (one `all_joints` bound for a 7-joint arm whose
        // wrist has less torque than its shoulder).
        let effort = model.joints[j].limits.2;
        let peak = match pick(|s| s.peak_torque) {
            Some(p) if p > effort => Some(effort),
            Some(p) => Some(p),
            None => effort.is_finite().then_some(effort),
        };
        for (what, value, kind, unit) in [
            ("rise_time", pick(|s| s.rise_time), Kind::Rise(j), "s"),
            (
                "settling_time",
                pick(|s| s.settling_time),
                Kind::Settling(j),
                "s",
            ),
            ("overshoot", pick(|s| s.overshoot), Kind::Overshoot(j), "%"),
            ("peak_torque", peak, Kind::PeakTorque(j), "N·m"),
        ] {
            if !(positive(value) || what == "overshoot" && value == Some(0.0)) {
                report(
                    at(what),
                    format!(
                        "must be a positive number, got {:?}",
                        value.unwrap_or(f64::NAN)
                    ),
                );
            }
            if let Some(limit) = value {
                items.push(Item {
                    label: format!("{} θ{} ({unit})", what.replace('_', " "), j + 1),
                    limit,
                    kind,
                });
            }
        }
    }
    items
}

/// The waypoint-error bound, if the spec gives one.
fn waypoint_item(
    spec: &Spec,
    model: &Model,
    report: &mut impl FnMut(String, String),
) -> Option<Item> {
    let e = spec.waypoint_error?;
    if !(e.is_finite() && e > 0.0) {
        report(
            "waypoint_error".into(),
            format!("must be a positive distance (m), got {e:?}"),
        );
    }
    if model.waypoints.len() < 2 || model.ik.is_none() {
        report(
            "waypoint_error".into(),
            "the model needs inverse kinematics and at least two waypoints for the waypoint test"
                .into(),
        );
    }
    Some(Item {
        label: "waypoint error, largest axis (m)".into(),
        limit: e,
        kind: Kind::WaypointError,
    })
}

/// The disturbance case's rules (payload, mass error, torque limit, encoder bits).
fn disturbance_rules(d: &Disturbance, report: &mut impl FnMut(String, String)) {
    if !(d.payload.is_finite() && (0.0..=crate::model::MAX_MAGNITUDE).contains(&d.payload)) {
        report(
            "disturbance.payload".into(),
            format!("must be a mass ≥ 0 (kg), got {:?}", d.payload),
        );
    }
    if !(d.mass_error.is_finite() && d.mass_error > -1.0 && d.mass_error <= 10.0) {
        report(
            "disturbance.mass_error".into(),
            format!("must be a fraction in (−1, 10], got {:?}", d.mass_error),
        );
    }
    if !positive(d.torque_limit) {
        report(
            "disturbance.torque_limit".into(),
            format!("must be a positive torque (N·m), got {:?}", d.torque_limit),
        );
    }
    if d.encoder_bits.is_some_and(|b| !(2..=32).contains(&b)) {
        report(
            "disturbance.encoder_bits".into(),
            format!("must be 2 to 32 bits, got {:?}", d.encoder_bits),
        );
    }
}

/// The run's settings: the control period, the step test's duration and the evaluation budget.
fn run_settings(
    spec: &Spec,
    model_period: f64,
    report: &mut impl FnMut(String, String),
) -> (f64, f64, usize) {
    let period = spec.sample_period.unwrap_or(model_period);
    if !(period.is_finite() && period > 0.0 && period <= crate::model::MAX_SAMPLE_PERIOD) {
        report(
            "sample_period".into(),
            format!("must be a positive number of seconds, got {period:?}"),
        );
    }
    let duration = spec.step_duration.unwrap_or(5.0);
    if !(duration.is_finite() && duration > 0.0 && duration <= 60.0) {
        report(
            "step_duration".into(),
            format!("must be in (0, 60] s, got {duration:?}"),
        );
    }
    let max_evaluations = spec.max_evaluations.unwrap_or(400);
    if !(1..=10_000).contains(&max_evaluations) {
        report(
            "max_evaluations".into(),
            format!("must be 1 to 10000, got {max_evaluations}"),
        );
    }
    (period, duration, max_evaluations)
}

/// Diagonal weights in log10: (q_pos, q_vel, r) per joint.
#[derive(Clone, Debug, PartialEq)]
struct LogWeights(Vec<f64>);

impl LogWeights {
    fn weights(&self, n: usize, name: &str) -> NamedWeights {
        let v = |k: usize| 10f64.powf(self.0[k]);
        let diag = |values: Vec<f64>| -> Vec<Vec<f64>> {
            let m = values.len();
            (0..m)
                .map(|i| {
                    (0..m)
                        .map(|j| if i == j { values[i] } else { 0.0 })
                        .collect()
                })
                .collect()
        };
        NamedWeights {
            name: name.into(),
            q: diag((0..2 * n).map(v).collect()),
            r: diag((2 * n..3 * n).map(v).collect()),
            source: "armgen tune".into(),
        }
    }
}

/// The outcome of [`evaluate`] or [`tune`].
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The weight set.
    pub weights: NamedWeights,
    /// Every item with its measured value.
    pub measured: Vec<Measured>,
    /// The sum of the relative violations (0: every item met).
    pub violation: f64,
}

impl Evaluation {
    /// Every item met.
    pub fn met(&self) -> bool {
        self.measured.iter().all(Measured::met)
    }
}

/// Measures every item of the plan for a weight set: the step test (each joint with an item
/// in its own run, the others at q*) at the plan's period, and the waypoint test in the
/// disturbance scenario. A weight set with no stabilising design measures nothing (every item
/// counts as missed).
pub fn evaluate(a: &Lowered, plan: &Plan, weights: &NamedWeights) -> Evaluation {
    let order: Vec<usize> = (0..a.model.dof()).collect();
    evaluate_within(a, plan, weights, &order, f64::INFINITY).0
}

/// The joint whose step measures the item (`None`: the waypoint test).
fn joint_of(kind: Kind) -> Option<usize> {
    match kind {
        Kind::Rise(j) | Kind::Settling(j) | Kind::Overshoot(j) | Kind::PeakTorque(j) => Some(j),
        Kind::WaypointError => None,
    }
}

/// [`evaluate`] with the joints' runs in `order` and the waypoint test last, stopped as soon
/// as the violation measured so far reaches `bound` (a candidate that cannot beat the best
/// point needs no more runs): the evaluation, whether every item was measured (items not
/// run count as missed), and the step runs made (the waypoint test counts as one).
fn evaluate_within(
    a: &Lowered,
    plan: &Plan,
    weights: &NamedWeights,
    order: &[usize],
    bound: f64,
) -> (Evaluation, bool, usize) {
    let mut runs = 0;
    let mut values: Vec<Option<f64>> = vec![None; plan.items.len()];
    let so_far = |values: &[Option<f64>], done: &dyn Fn(&Item) -> bool| -> f64 {
        plan.items
            .iter()
            .zip(values)
            .filter(|(i, _)| done(i))
            .map(|(i, v)| violation_of(i.limit, *v))
            .sum()
    };
    let mut done_joints: Vec<usize> = Vec::new();
    let mut complete = true;
    let ctl = a
        .model
        .controller
        .as_ref()
        .expect("the plan checked the controller");
    let (q, r) = super::design::weights(weights);
    let design = super::design::design(a, plan.law, &ctl.operating_q, &q, &r, Some(plan.period));
    let wanted = |j: usize| plan.items.iter().any(|i| joint_of(i.kind) == Some(j));
    let joints: Vec<usize> = order.iter().copied().filter(|&j| wanted(j)).collect();
    for chunk in joints.chunks(PARALLEL_RUNS) {
        let measured = so_far(&values, &|i| {
            joint_of(i.kind).is_some_and(|k| done_joints.contains(&k))
        });
        if measured >= bound {
            complete = false;
            break;
        }
        done_joints.extend(chunk);
        runs += chunk.len();
        // Each joint's run on its own: one that fails (the design, or the simulation
        // leaving the arm's domain) leaves only that joint's items unmeasured.
        let Ok(d) = &design else { continue };
        for (&j, m) in chunk.iter().zip(step_runs(a, plan, d.gain(), chunk)) {
            let Some(m) = m else { continue };
            for (k, item) in plan.items.iter().enumerate() {
                let v = match item.kind {
                    Kind::Rise(i) if i == j => m.rise_time,
                    Kind::Settling(i) if i == j => m.settling_time,
                    Kind::Overshoot(i) if i == j => Some(m.overshoot),
                    Kind::PeakTorque(i) if i == j => Some(m.peak_torque),
                    _ => continue,
                };
                values[k] = v.filter(|v| v.is_finite());
            }
        }
    }
    if let Some(k) = plan
        .items
        .iter()
        .position(|i| i.kind == Kind::WaypointError)
    {
        if complete && so_far(&values, &|i| joint_of(i.kind).is_some()) < bound {
            values[k] = waypoint_error(a, plan, weights);
            runs += 1;
        } else {
            complete = false;
        }
    }
    let measured: Vec<Measured> = plan
        .items
        .iter()
        .zip(values)
        .map(|(item, value)| Measured {
            item: item.clone(),
            value,
        })
        .collect();
    let violation = measured.iter().map(Measured::violation).sum();
    let evaluation = Evaluation {
        weights: weights.clone(),
        measured,
        violation,
    };
    (evaluation, complete, runs)
}

/// Step runs made at once, each on its own thread (the runs are independent; the results do
/// not depend on the threads).
const PARALLEL_RUNS: usize = 2;

/// The step metrics of each joint of `joints` in its own run under `gain` (`None`: the run
/// failed), the runs on parallel threads.
fn step_runs(
    a: &Lowered,
    plan: &Plan,
    gain: &nalgebra::DMatrix<f64>,
    joints: &[usize],
) -> Vec<Option<StepMetrics>> {
    let cfg = plan.step_config();
    let one = |j: usize| {
        step_run(a, plan.law, gain, &cfg, j)
            .ok()
            .map(|(run, start, target)| step_metrics(&run, j, start[j], target[j]))
    };
    std::thread::scope(|s| {
        let handles: Vec<_> = joints.iter().map(|&j| s.spawn(move || one(j))).collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a step run's thread"))
            .collect()
    })
}

/// The waypoint test's largest error (m) in the plan's disturbance scenario: the plant with
/// the payload and the mass error, the encoders, and the torque limit (each joint's effort
/// limit where that is lower, or where the scenario gives none).
fn waypoint_error(a: &Lowered, plan: &Plan, weights: &NamedWeights) -> Option<f64> {
    let d = &plan.disturbance;
    let plant_model = with_mass_error(&with_payload(&a.model, d.payload), 1.0 + d.mass_error);
    let plant = Lowered::new(plant_model);
    let mut cfg = plan.step_config();
    cfg.encoder_bits = d.encoder_bits;
    let limits: Vec<f64> = a
        .model
        .joints
        .iter()
        .map(|j| d.torque_limit.unwrap_or(f64::INFINITY).min(j.limits.2))
        .collect();
    cfg.torque_limits = limits.iter().any(|l| l.is_finite()).then_some(limits);
    waypoint_test(a, &plant, weights, plan.law, &cfg, 1.5, 1.5)
        .ok()
        .map(|e| e.worst_error())
        .filter(|v| v.is_finite())
}

/// Bryson's rule: Q = diag(1/x_max²), R = diag(1/u_max²), with x_max the step (π/2) for the
/// positions and the step over the rise-time bound (or 1 s) for the velocities, and u_max the
/// peak-torque bound (or the effort limit, or 1 N·m).
fn bryson(a: &Lowered, plan: &Plan) -> LogWeights {
    let n = a.model.dof();
    let bound = |j: usize, f: fn(Kind) -> Option<usize>| {
        plan.items
            .iter()
            .find(|i| f(i.kind) == Some(j))
            .map(|i| i.limit)
    };
    let step = std::f64::consts::FRAC_PI_2;
    let mut v = vec![0.0; 3 * n];
    for j in 0..n {
        let rise = bound(j, |k| if let Kind::Rise(j) = k { Some(j) } else { None }).unwrap_or(1.0);
        let torque = bound(j, |k| {
            if let Kind::PeakTorque(j) = k {
                Some(j)
            } else {
                None
            }
        })
        .unwrap_or(1.0);
        v[j] = -2.0 * step.log10();
        v[n + j] = -2.0 * (step / rise).log10();
        v[2 * n + j] = -2.0 * torque.log10();
    }
    LogWeights(v)
}

fn log_weights(w: &NamedWeights) -> Result<LogWeights, String> {
    let n = w.r.len();
    let mut v = Vec::with_capacity(3 * n);
    for i in 0..2 * n {
        v.push(w.q[i][i]);
    }
    for i in 0..n {
        v.push(w.r[i][i]);
    }
    if v.iter().any(|&x| !(x > 0.0)) {
        return Err(format!(
            "weight set `{}` has a zero diagonal entry; the search works on positive diagonal weights",
            w.name
        ));
    }
    Ok(LogWeights(v.into_iter().map(f64::log10).collect()))
}

/// The result of a search.
#[derive(Clone, Debug)]
pub struct Tuned {
    /// The best weight set found, under the requested name.
    pub best: Evaluation,
    /// The starting point's evaluation.
    pub start: Evaluation,
    /// Experiment evaluations made (candidates, the count the cap limits).
    pub evaluations: usize,
    /// Of which simulated (the others were points already measured).
    pub simulated: usize,
    /// Runs simulated: each joint's step run, and each waypoint test.
    pub runs: usize,
}

/// Searches diagonal Q and R for the plan (see the module documentation), from `from` or from
/// Bryson's rule. `progress` gets a line per sweep. Deterministic.
///
/// No run is wasted: a point already measured is not simulated again (the poll comes back
/// to points it left), a candidate's runs start with the joints the best point violates
/// most and stop as soon as its violation so far reaches the best point's (it cannot be
/// kept), and joints without an item in the spec are not run at all. None of this changes
/// the path of the search (every candidate is still counted against the cap, and one
/// stopped early would have been refused): only its time.
pub fn tune(
    a: &Lowered,
    plan: &Plan,
    from: Option<&NamedWeights>,
    name: &str,
    progress: &mut dyn FnMut(&str),
) -> Result<Tuned, String> {
    let n = a.model.dof();
    let mut x = match from {
        Some(w) => log_weights(w)?,
        None => bryson(a, plan),
    };
    let mut search = Search {
        a,
        plan,
        name,
        evaluations: 0,
        simulated: 0,
        runs: 0,
        seen: BTreeMap::new(),
    };
    let start = search.measure(&x, &(0..n).collect::<Vec<_>>(), f64::INFINITY);
    let mut best = start.clone();
    // Steps in decades of a weight; stop below 1/64 decade (1.04×) or at the cap.
    let mut delta = 1.0;
    let mut sweep = 0;
    while !best.met() && delta >= 1.0 / 64.0 && search.evaluations < plan.max_evaluations {
        sweep += 1;
        let mut improved = false;
        let order = joints_by_violation(&best, n);
        for dir in directions(n) {
            for sign in [1.0, -1.0] {
                if search.evaluations >= plan.max_evaluations || best.met() {
                    break;
                }
                let mut y = x.clone();
                for &k in &dir {
                    y.0[k] = (y.0[k] + sign * delta).clamp(-6.0, 9.0);
                }
                if y == x {
                    continue;
                }
                let e = search.measure(&y, &order, best.violation - 1e-12);
                if e.violation < best.violation - 1e-12 {
                    best = e;
                    x = y;
                    improved = true;
                    break;
                }
            }
        }
        progress(&format!(
            "sweep {sweep}: step {delta} decade, {} evaluations ({} simulated, {} runs), violation {:.4}, {} of {} items met",
            search.evaluations,
            search.simulated,
            search.runs,
            best.violation,
            best.measured.iter().filter(|m| m.met()).count(),
            best.measured.len()
        ));
        if !improved {
            delta /= 2.0;
        }
    }
    Ok(Tuned {
        best,
        start,
        evaluations: search.evaluations,
        simulated: search.simulated,
        runs: search.runs,
    })
}

/// The joints, those whose items the evaluation violates most first (ties: joint order).
fn joints_by_violation(e: &Evaluation, n: usize) -> Vec<usize> {
    let of = |j: usize| -> f64 {
        e.measured
            .iter()
            .filter(|m| joint_of(m.item.kind) == Some(j))
            .map(Measured::violation)
            .sum()
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| of(b).total_cmp(&of(a)));
    order
}

/// The poll's directions over the 3n log-weights (q_pos of every joint, then q_vel, then
/// r): each log-weight alone, then per joint its position and velocity weights together
/// (stiffer and more damped at once), then every R together (all gains).
fn directions(n: usize) -> Vec<Vec<usize>> {
    let mut dirs: Vec<Vec<usize>> = (0..3 * n).map(|k| vec![k]).collect();
    dirs.extend((0..n).map(|j| vec![j, n + j]));
    dirs.push((2 * n..3 * n).collect());
    dirs
}

/// The search's evaluations: counted, and remembered by point (a point measured in full is
/// not measured again; one whose runs stopped at a bound is measured again only for a
/// looser bound).
struct Search<'a> {
    a: &'a Lowered,
    plan: &'a Plan,
    name: &'a str,
    /// Candidates measured (the cap's count).
    evaluations: usize,
    /// Of which simulated (not found among the points already measured).
    simulated: usize,
    /// Runs simulated.
    runs: usize,
    /// Per point (its log-weights in millionths of a decade): the evaluation, and the bound
    /// its runs stopped at (infinite: complete).
    seen: BTreeMap<Vec<i64>, (Evaluation, f64)>,
}

impl Search<'_> {
    fn measure(&mut self, x: &LogWeights, order: &[usize], bound: f64) -> Evaluation {
        self.evaluations += 1;
        let key: Vec<i64> = x.0.iter().map(|v| (v * 1e6).round() as i64).collect();
        if let Some((e, stopped_at)) = self.seen.get(&key) {
            if *stopped_at >= bound {
                return e.clone();
            }
        }
        self.simulated += 1;
        let n = self.a.model.dof();
        let (e, complete, runs) =
            evaluate_within(self.a, self.plan, &x.weights(n, self.name), order, bound);
        self.runs += runs;
        let stopped_at = if complete { f64::INFINITY } else { bound };
        self.seen.insert(key, (e.clone(), stopped_at));
        e
    }
}

/// The items a failed search could not meet, and those it holds at their bound: they
/// conflict with the missed ones (tightening one loosens the other).
pub fn conflict(e: &Evaluation) -> (Vec<&Measured>, Vec<&Measured>) {
    let missed: Vec<&Measured> = e.measured.iter().filter(|m| !m.met()).collect();
    let tight: Vec<&Measured> = e
        .measured
        .iter()
        .filter(|m| m.met() && m.value.is_some_and(|v| v >= 0.9 * m.item.limit))
        .collect();
    (missed, tight)
}

/// A measured value for tables: 4 significant decimals or "never".
pub fn value_text(v: Option<f64>) -> String {
    match v {
        None => "never".into(),
        Some(v) => format!("{v:.4}"),
    }
}

/// `text` with the weight set's entry (a comment line, then the set as diagonals) inserted
/// before the list's closing bracket at `close`.
fn insert_entry(text: &str, close: usize, w: &NamedWeights, comment: &str) -> String {
    let indent = "            ";
    let row = |m: &Vec<Vec<f64>>| {
        (0..m.len())
            .map(|k| format!("{:?}", m[k][k]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let before = text[..close].trim_end();
    let comma = if before.ends_with(',') || before.ends_with('[') {
        ""
    } else {
        ","
    };
    let entry = format!(
        "{comma}\n{indent}// {comment}\n{indent}(name: \"{}\", q: Diagonal([{}]), r: Diagonal([{}])),\n        ",
        w.name,
        row(&w.q),
        row(&w.r)
    );
    format!("{before}{entry}{}", &text[close..])
}

/// The model file's text with the weight set added to its controller's `weights` list, just
/// before the list's closing bracket, with a comment line; every other byte (comments
/// included) is kept. Errors if the list is not found or the name is taken.
pub fn add_weight_set(text: &str, w: &NamedWeights, comment: &str) -> Result<String, String> {
    let bytes = text.as_bytes();
    // Find `weights:` inside the controller section, skipping comments and strings.
    let mut i = 0;
    let mut depth = 0usize;
    let mut controller_depth: Option<usize> = None;
    let mut open: Option<usize> = None;
    let mut list_depth = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < bytes.len() && !(bytes[i] == b'*' && bytes[i + 1] == b'/') {
                    i += 1;
                }
                i += 2;
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
            }
            b'(' | b'[' => {
                depth += 1;
                if open.is_some() && bytes[i] == b'[' {
                    list_depth += 1;
                }
                if let (Some(cd), None) = (controller_depth, open) {
                    if bytes[i] == b'['
                        && depth == cd + 2
                        && text[..i].trim_end().ends_with("weights:")
                    {
                        open = Some(i);
                        list_depth = 1;
                    }
                }
            }
            b')' | b']' => {
                if open.is_some() && bytes[i] == b']' {
                    list_depth -= 1;
                    if list_depth == 0 {
                        return Ok(insert_entry(text, i, w, comment));
                    }
                }
                depth = depth.saturating_sub(1);
            }
            _ => {
                if controller_depth.is_none() && text[i..].starts_with("controller:") {
                    controller_depth = Some(depth);
                }
            }
        }
        i += 1;
    }
    Err(
        "the model file has no `controller: (… weights: [ … ] …)` list to add the weight set to"
            .into(),
    )
}

/// One row of [`tradeoff`]: ρ, and per joint (rise time (s), peak |τ| (N·m), ∫τ² dt).
pub type TradeoffRow = (f64, Vec<(Option<f64>, f64, f64)>);

/// The trade-off of a weight set as R is scaled by ρ over a decade each way: per ρ, per joint,
/// (rise time, peak torque, ∫τ² dt) of the step test.
pub fn tradeoff(a: &Lowered, plan: &Plan, w: &NamedWeights) -> Vec<TradeoffRow> {
    let cfg = plan.step_config();
    (-4..=4)
        .filter_map(|k| {
            let rho = 10f64.powf(f64::from(k) / 4.0);
            let mut scaled = w.clone();
            for row in &mut scaled.r {
                for v in row.iter_mut() {
                    *v *= rho;
                }
            }
            step_test(a, &scaled, plan.law, &cfg).ok().map(|e| {
                (
                    rho,
                    e.metrics
                        .iter()
                        .map(|m| (m.rise_time, m.peak_torque, m.effort))
                        .collect(),
                )
            })
        })
        .collect()
}

/// The trade-off as a Markdown table.
pub fn tradeoff_table(rows: &[TradeoffRow]) -> String {
    let n = rows.first().map_or(0, |r| r.1.len());
    let mut out = String::from("| ρ (R × ρ) |");
    for j in 0..n {
        let _ = write!(
            out,
            " θ{0} rise (s) | θ{0} peak τ (N·m) | θ{0} ∫τ² dt (N²·m²·s) |",
            j + 1
        );
    }
    out += "\n|---:|";
    for _ in 0..n {
        out += "---:|---:|---:|";
    }
    out += "\n";
    for (rho, joints) in rows {
        let _ = write!(out, "| {rho:.3} |");
        for (rise, peak, effort) in joints {
            let _ = write!(out, " {} | {peak:.4} | {effort:.4} |", value_text(*rise));
        }
        out += "\n";
    }
    out
}
