//! The paper's experiments, reproduced on the nonlinear model: the joint step test of
//! section 3.1 for each weight set, and the pick-and-place waypoint test of section 3.2
//! (Tables 3 and 4), nominal and disturbed.

use nalgebra::{DMatrix, DVector};

use super::design::{self, Law};
use super::ik;
use super::simulate::{
    simulate, simulate_many_with_progress, step_metrics, Control, Measurement, SimConfig,
    StepMetrics, Trajectory,
};
use crate::model::{JointKind, Model, NamedWeights};
use crate::program::Lowered;

/// A reference trajectory: (q_ref, q̇_ref) at a time.
pub type ReferenceFn<'a> = Box<dyn Fn(f64) -> (Vec<f64>, Vec<f64>) + 'a>;

/// An LQR law with a (possibly time-varying) reference and a gain schedule.
pub struct LqrControl<'a> {
    /// The controller's model (for G): the nominal model, whatever the plant is.
    pub model: &'a Lowered,
    /// The law.
    pub law: Law,
    /// Gain schedule: (operating point q, gain designed there). Each tick applies the gain
    /// of the operating point nearest to q_ref (joint-space distance): near a waypoint its
    /// own gain, never one designed for a configuration with a very different M.
    pub schedule: Vec<(Vec<f64>, DMatrix<f64>)>,
    /// Reference (q_ref, q̇_ref) at a time.
    pub reference: ReferenceFn<'a>,
    /// The last reference position and G there, reused while the reference holds still (a
    /// step's target): `None` to start (see [`LqrControl::new`]).
    pub feedforward: Option<(Vec<f64>, Vec<f64>)>,
}

impl<'a> LqrControl<'a> {
    /// The law with its schedule and reference, nothing cached yet.
    pub fn new(
        model: &'a Lowered,
        law: Law,
        schedule: Vec<(Vec<f64>, DMatrix<f64>)>,
        reference: ReferenceFn<'a>,
    ) -> Self {
        LqrControl {
            model,
            law,
            schedule,
            reference,
            feedforward: None,
        }
    }

    /// G(q_ref), from the cache when q_ref has not moved.
    fn gravity_at_reference(&mut self, qr: &[f64]) -> Vec<f64> {
        if let Some((q, g)) = &self.feedforward {
            if q.as_slice() == qr {
                return g.clone();
            }
        }
        let g = design::gravity(self.model, qr);
        self.feedforward = Some((qr.to_vec(), g.clone()));
        g
    }
}

impl Control for LqrControl<'_> {
    fn control(&mut self, m: &Measurement<'_>) -> (Vec<f64>, Vec<f64>) {
        let n = m.q.len();
        let (qr, qdr) = (self.reference)(m.t);
        let distance = |q: &[f64]| {
            q.iter()
                .zip(&qr)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        };
        let k = &self
            .schedule
            .iter()
            .min_by(|a, b| distance(&a.0).total_cmp(&distance(&b.0)))
            .expect("a gain")
            .1;
        let e = DVector::from_iterator(
            2 * n,
            (0..n)
                .map(|i| m.q[i] - qr[i])
                .chain((0..n).map(|i| m.qd[i] - qdr[i])),
        );
        let feedback = k * e;
        let ff = match self.law {
            Law::Feedforward => self.gravity_at_reference(&qr),
            Law::GravityCompensation => design::gravity(self.model, m.q),
            Law::PaperZeroInput => vec![0.0; n],
        };
        ((0..n).map(|i| ff[i] - feedback[i]).collect(), qr)
    }
}

/// The result of the step test for one weight set and law.
#[derive(Clone, Debug)]
pub struct StepExperiment {
    /// Weight set name.
    pub weights: String,
    /// The law.
    pub law: Law,
    /// The gain applied (discrete-time, at the model's sample period).
    pub gain: DMatrix<f64>,
    /// Per joint j: the metrics of joint j in its own step run.
    pub metrics: Vec<StepMetrics>,
    /// Per joint j: the run in which joint j steps.
    pub runs: Vec<Trajectory>,
    /// Per joint j: start and target of its run.
    pub starts: Vec<Vec<f64>>,
    /// Targets.
    pub targets: Vec<Vec<f64>>,
}

/// The step of joint `j`: (start, target), the other joints at the operating point q*.
///
/// The rule, for any arm:
/// - a revolute joint without position limits steps from 0 to 90° (section 3.1 of the paper);
/// - a joint with both limits steps from q*_j by min(90°, 0.4 × its range) towards the side
///   with more room, so the target stays at least a tenth of the range inside the limits
///   (0.1 m stands for 90° on a prismatic joint);
/// - a joint with one limit, or a prismatic joint without limits, steps from q*_j by 90°
///   (0.1 m) away from the limit it has (upwards when it has none).
///
/// A start outside the limits (q* outside them) is moved to the nearest limit first.
pub fn step_endpoints(model: &Model, operating_q: &[f64], j: usize) -> (Vec<f64>, Vec<f64>) {
    let joint = &model.joints[j];
    let (lo, hi, _) = joint.limits;
    let full = match joint.kind {
        JointKind::Revolute => std::f64::consts::FRAC_PI_2,
        JointKind::Prismatic => 0.1,
    };
    let mut start = operating_q.to_vec();
    let mut target = operating_q.to_vec();
    if joint.kind == JointKind::Revolute && lo == f64::NEG_INFINITY && hi == f64::INFINITY {
        start[j] = 0.0;
        target[j] = full;
        return (start, target);
    }
    let from = operating_q[j].clamp(lo, hi);
    let amount = if lo.is_finite() && hi.is_finite() {
        full.min(0.4 * (hi - lo))
    } else {
        full
    };
    let up = hi - from >= from - lo;
    start[j] = from;
    target[j] = if up { from + amount } else { from - amount };
    (start, target)
}

/// Section 3.1's step test: each joint in turn steps by [`step_endpoints`] from rest, the
/// other joints held at the operating point q*, with the gain designed at q*. (Stepping all
/// joints at once drives the point-mass arm of the paper through configurations where
/// M11 → 0 — forearm vertical above the shoulder — where no controller without armature is
/// defined.) The runs are simulated together ([`simulate_many`]).
pub fn step_test(
    analysis: &Lowered,
    weights: &NamedWeights,
    law: Law,
    config: &SimConfig,
) -> Result<StepExperiment, String> {
    step_test_with_progress(analysis, weights, law, config, &mut |_| {})
}

/// [`step_test`], calling `progress` with the share of the simulation done (0 to 1).
pub fn step_test_with_progress(
    analysis: &Lowered,
    weights: &NamedWeights,
    law: Law,
    config: &SimConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<StepExperiment, String> {
    let n = analysis.model.dof();
    let ctl = analysis.model.controller_section()?;
    let (q, r) = design::weights(weights);
    let d = design::design(analysis, law, &ctl.operating_q, &q, &r, Some(config.period))
        .map_err(|e| e.to_string())?;
    let runs = step_runs(analysis, analysis, law, d.gain(), config, progress);
    let (mut metrics, mut trajectories, mut starts, mut targets) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (j, (run, start, target)) in runs.into_iter().enumerate().take(n) {
        let run = run.map_err(|e| format!("step of joint {}: {e}", j + 1))?;
        metrics.push(step_metrics(&run, j, start[j], target[j]));
        trajectories.push(run);
        starts.push(start);
        targets.push(target);
    }
    Ok(StepExperiment {
        weights: weights.name.clone(),
        law,
        gain: d.gain().clone(),
        metrics,
        runs: trajectories,
        starts,
        targets,
    })
}

/// Every joint's step run under one gain, simulated together: (run, start, target) per joint.
#[allow(clippy::type_complexity)]
fn step_runs(
    analysis: &Lowered,
    plant: &Lowered,
    law: Law,
    gain: &DMatrix<f64>,
    config: &SimConfig,
    progress: &mut dyn FnMut(f64),
) -> Vec<(Result<Trajectory, String>, Vec<f64>, Vec<f64>)> {
    let n = analysis.model.dof();
    let ctl = match analysis.model.controller_section() {
        Ok(c) => c,
        Err(e) => return vec![(Err(e), Vec::new(), Vec::new())],
    };
    let ends: Vec<_> = (0..n)
        .map(|j| step_endpoints(&analysis.model, &ctl.operating_q, j))
        .collect();
    let mut controls: Vec<LqrControl<'_>> = ends
        .iter()
        .map(|(_, target)| step_control(analysis, law, &ctl.operating_q, gain, target))
        .collect();
    let mut laws: Vec<&mut dyn Control> =
        controls.iter_mut().map(|c| c as &mut dyn Control).collect();
    let starts: Vec<_> = ends
        .iter()
        .map(|(s, _)| (s.clone(), vec![0.0; n]))
        .collect();
    let runs = simulate_many_with_progress(plant, &mut laws, &starts, config, progress);
    runs.into_iter()
        .zip(ends)
        .map(|(run, (start, target))| (run, start, target))
        .collect()
}

/// The law of a step run: the gain designed at q*, a reference held at `target`.
fn step_control<'a>(
    analysis: &'a Lowered,
    law: Law,
    operating_q: &[f64],
    gain: &DMatrix<f64>,
    target: &[f64],
) -> LqrControl<'a> {
    let n = target.len();
    let tgt = target.to_vec();
    LqrControl::new(
        analysis,
        law,
        vec![(operating_q.to_vec(), gain.clone())],
        Box::new(move |_| (tgt.clone(), vec![0.0; n])),
    )
}

/// The step run of joint `j` ([`step_endpoints`], the others at q*) under a designed gain:
/// (trajectory, start, target).
pub fn step_run(
    analysis: &Lowered,
    law: Law,
    gain: &DMatrix<f64>,
    config: &SimConfig,
    j: usize,
) -> Result<(super::simulate::Trajectory, Vec<f64>, Vec<f64>), String> {
    step_run_on(analysis, analysis, law, gain, config, j)
}

/// [`step_run`] with a plant that differs from the controller's model (e.g. a payload).
pub fn step_run_on(
    analysis: &Lowered,
    plant: &Lowered,
    law: Law,
    gain: &DMatrix<f64>,
    config: &SimConfig,
    j: usize,
) -> Result<(super::simulate::Trajectory, Vec<f64>, Vec<f64>), String> {
    let n = analysis.model.dof();
    let ctl = analysis.model.controller_section()?;
    let (start, target) = step_endpoints(&analysis.model, &ctl.operating_q, j);
    let mut control = step_control(analysis, law, &ctl.operating_q, gain, &target);
    let run = simulate(plant, &mut control, &start, &vec![0.0; n], config)
        .map_err(|e| format!("step of joint {}: {e}", j + 1))?;
    Ok((run, start, target))
}

/// One row of the Table 4 analogue.
#[derive(Clone, Debug)]
pub struct WaypointRow {
    /// Waypoint label.
    pub name: String,
    /// Reference position (m).
    pub reference: [f64; 3],
    /// Reached position at the end of the hold (m).
    pub reached: [f64; 3],
}

impl WaypointRow {
    /// |reached − reference| per axis (m).
    pub fn error(&self) -> [f64; 3] {
        [0, 1, 2].map(|i| (self.reached[i] - self.reference[i]).abs())
    }
}

impl WaypointExperiment {
    /// The largest error on any axis at any waypoint (m).
    pub fn worst_error(&self) -> f64 {
        self.rows
            .iter()
            .flat_map(WaypointRow::error)
            .fold(0.0_f64, f64::max)
    }
}

/// The waypoint run.
#[derive(Clone, Debug)]
pub struct WaypointExperiment {
    /// Per waypoint.
    pub rows: Vec<WaypointRow>,
    /// The run.
    pub trajectory: Trajectory,
    /// Joint targets from inverse kinematics.
    pub joint_targets: Vec<Vec<f64>>,
    /// Times at which each waypoint's hold ends (where the rows are measured).
    pub measure_times: Vec<f64>,
}

/// Quintic (minimum-jerk) interpolation from a to b over [0, T]: position and velocity.
fn quintic(a: &[f64], b: &[f64], t: f64, duration: f64) -> (Vec<f64>, Vec<f64>) {
    let s = (t / duration).clamp(0.0, 1.0);
    let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let dp = if (0.0..=1.0).contains(&(t / duration)) {
        30.0 * s * s * (1.0 - s) * (1.0 - s) / duration
    } else {
        0.0
    };
    (
        a.iter().zip(b).map(|(x, y)| x + (y - x) * p).collect(),
        a.iter().zip(b).map(|(x, y)| (y - x) * dp).collect(),
    )
}

/// Joint targets for the model's waypoints by inverse kinematics. With the model's closed
/// form, that (every waypoint, as always). Otherwise each waypoint by [`ik::numeric`] from the
/// previous waypoint's solution (the first from the operating point q*, or q = 0 without a
/// controller), so consecutive targets stay close in joint space and the gain scheduled at
/// one suits the next; where that fails or leaves a joint limit, [`ik::solve`] decides.
pub fn waypoint_joints(analysis: &Lowered) -> Result<Vec<Vec<f64>>, String> {
    let closed_form = analysis
        .functions
        .programs
        .iter()
        .any(|p| p.name == "inverse_kinematics");
    let mut seed = match &analysis.model.controller {
        Some(c) => c.operating_q.clone(),
        None => vec![0.0; analysis.model.dof()],
    };
    let mut out: Vec<Vec<f64>> = Vec::new();
    for w in &analysis.model.waypoints {
        let chained = if closed_form {
            None
        } else {
            ik::numeric(analysis, w.xyz, &seed)
                .ok()
                .filter(|q| within_limits(&analysis.model, q))
        };
        let q = match chained {
            Some(q) => q,
            None => ik::solve(analysis, w.xyz)
                .map_err(|e| format!("waypoint `{}` at {:?}: {e}", w.name, w.xyz))?,
        };
        seed.clone_from(&q);
        out.push(q);
    }
    Ok(out)
}

/// Whether every joint of `q` lies within its position limits.
fn within_limits(model: &Model, q: &[f64]) -> bool {
    model
        .joints
        .iter()
        .zip(q)
        .all(|(j, &v)| (j.limits.0..=j.limits.1).contains(&v))
}

/// [`waypoint_joints`], refused below two waypoints: the experiment starts on the first and
/// moves to each next one.
fn experiment_targets(analysis: &Lowered) -> Result<Vec<Vec<f64>>, String> {
    let n = analysis.model.waypoints.len();
    if n < 2 {
        return Err(format!(
            "the waypoint experiment needs at least two waypoints (it starts on the first and moves to each next one); the model lists {n}"
        ));
    }
    waypoint_joints(analysis)
}

/// The pick-and-place run: start at rest on waypoint 1; move to each next waypoint along a
/// minimum-jerk joint trajectory in `move_time` s, hold for `hold_time` s, and measure the
/// end-effector position at the end of the hold. Gains are designed at every waypoint and
/// scheduled by the nearest one to the reference (see [`LqrControl::schedule`]). `plant` may
/// differ from `analysis` (payload, errors).
pub fn waypoint_test(
    analysis: &Lowered,
    plant: &Lowered,
    weights: &NamedWeights,
    law: Law,
    config: &SimConfig,
    move_time: f64,
    hold_time: f64,
) -> Result<WaypointExperiment, String> {
    let (q, r) = design::weights(weights);
    let design_at = |i: usize, qt: &[f64]| {
        design::design(analysis, law, qt, &q, &r, Some(config.period))
            .map(|d| d.gain().clone())
            .map_err(|e| format!("waypoint {}: {e}", i + 1))
    };
    run_scheduled(
        analysis,
        plant,
        design_at,
        law,
        config,
        (move_time, hold_time),
    )
}

/// [`waypoint_test`] with one fixed gain at every waypoint (e.g. a gain printed in a paper,
/// whose weights are not known).
pub fn waypoint_test_with_gain(
    analysis: &Lowered,
    plant: &Lowered,
    gain: &DMatrix<f64>,
    law: Law,
    config: &SimConfig,
    move_time: f64,
    hold_time: f64,
) -> Result<WaypointExperiment, String> {
    let fixed = |_: usize, _: &[f64]| Ok(gain.clone());
    run_scheduled(analysis, plant, fixed, law, config, (move_time, hold_time))
}

/// The waypoint run under LQR control with a gain per operating point (the nearest applied):
/// the model's waypoint targets (at least two), each with the gain `gain_at` gives it (from
/// the waypoint's index and joint target); its first error ends the run before it starts.
fn run_scheduled(
    analysis: &Lowered,
    plant: &Lowered,
    mut gain_at: impl FnMut(usize, &[f64]) -> Result<DMatrix<f64>, String>,
    law: Law,
    config: &SimConfig,
    (move_time, hold_time): (f64, f64),
) -> Result<WaypointExperiment, String> {
    let targets = experiment_targets(analysis)?;
    let schedule = targets
        .iter()
        .enumerate()
        .map(|(i, qt)| Ok((qt.clone(), gain_at(i, qt)?)))
        .collect::<Result<Vec<_>, String>>()?;
    let mut control = LqrControl::new(
        analysis,
        law,
        schedule,
        waypoint_reference(&targets, move_time, hold_time),
    );
    run_waypoints_to(
        analysis,
        plant,
        &mut control,
        config,
        targets,
        (move_time, hold_time),
    )
}

/// The waypoint run's reference: at rest on waypoint 1 for `hold_time`, then a minimum-jerk
/// move of `move_time` to each next waypoint followed by a hold.
pub fn waypoint_reference(
    targets: &[Vec<f64>],
    move_time: f64,
    hold_time: f64,
) -> ReferenceFn<'static> {
    let tg = targets.to_vec();
    let segment = move_time + hold_time;
    Box::new(move |t: f64| -> (Vec<f64>, Vec<f64>) {
        if t < hold_time {
            return (tg[0].clone(), vec![0.0; tg[0].len()]);
        }
        let k = (((t - hold_time) / segment).floor() as usize + 1).min(tg.len() - 1);
        let t0 = hold_time + (k - 1) as f64 * segment;
        quintic(&tg[k - 1], &tg[k], t - t0, move_time)
    })
}

/// Runs the waypoint experiment with any controller (e.g. the emitted float C one), which
/// must track [`waypoint_reference`] with the same timing, and measures the rows.
pub fn run_waypoints_with(
    analysis: &Lowered,
    plant: &Lowered,
    control: &mut dyn super::simulate::Control,
    config: &SimConfig,
    move_time: f64,
    hold_time: f64,
) -> Result<WaypointExperiment, String> {
    let targets = experiment_targets(analysis)?;
    run_waypoints_to(
        analysis,
        plant,
        control,
        config,
        targets,
        (move_time, hold_time),
    )
}

/// The waypoint rows of a run that tracked [`waypoint_reference`]: the tool position at the
/// end of each waypoint's hold (the last sample at or before it), and those sample times.
pub fn waypoint_rows(
    analysis: &Lowered,
    trajectory: &Trajectory,
    (move_time, hold_time): (f64, f64),
) -> (Vec<WaypointRow>, Vec<f64>) {
    let segment = move_time + hold_time;
    let mut rows = Vec::new();
    let mut measure_times = Vec::new();
    for (i, w) in analysis.model.waypoints.iter().enumerate() {
        let t_end = hold_time + i as f64 * segment;
        let k = trajectory
            .t
            .iter()
            .rposition(|&t| t <= t_end + 1e-9)
            .unwrap_or(0);
        rows.push(WaypointRow {
            name: w.name.clone(),
            reference: w.xyz,
            reached: design::tool_position(analysis, &trajectory.q[k]),
        });
        measure_times.push(trajectory.t[k]);
    }
    (rows, measure_times)
}

/// [`run_waypoints_with`] for joint targets already solved.
fn run_waypoints_to(
    analysis: &Lowered,
    plant: &Lowered,
    control: &mut dyn super::simulate::Control,
    config: &SimConfig,
    targets: Vec<Vec<f64>>,
    (move_time, hold_time): (f64, f64),
) -> Result<WaypointExperiment, String> {
    let segment = move_time + hold_time;
    let mut cfg = config.clone();
    cfg.duration = hold_time + (targets.len() - 1) as f64 * segment;
    let trajectory = simulate(
        plant,
        control,
        &targets[0],
        &vec![0.0; targets[0].len()],
        &cfg,
    )?;
    let (rows, measure_times) = waypoint_rows(analysis, &trajectory, (move_time, hold_time));
    Ok(WaypointExperiment {
        rows,
        trajectory,
        joint_targets: targets,
        measure_times,
    })
}
