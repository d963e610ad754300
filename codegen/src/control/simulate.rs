//! Closed-loop simulation of the full nonlinear model (not its linearisation).
//!
//! The plant integrates ẋ = [q̇; q̈(q, q̇, u)] with classical RK4 at a fine step; the
//! controller runs at its own sample period and its output is held between samples (zero-
//! order hold). Options model what a real arm adds: torque limits, encoder quantisation (with
//! velocities then estimated by differencing the quantised positions), and a plant that
//! differs from the controller's model (an unmodelled payload, parameter errors).

use crate::expr::SignalKind;
use crate::model::Model;
use crate::program::batch::{Batch, Row, LANES};
use crate::program::Inputs;
use crate::program::Lowered;

/// Simulation settings. The plant integrates with classical RK4 at `step` (rounded so that a
/// whole number of steps fills each controller period: it never steps across a tick, where
/// the held input changes).
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// RK4 step (s).
    pub step: f64,
    /// Controller sample period (s); a multiple of `step` is expected (rounded to one).
    pub period: f64,
    /// Length of the run (s).
    pub duration: f64,
    /// |u_i| ≤ limit_i, when given (N·m).
    pub torque_limits: Option<Vec<f64>>,
    /// Encoder resolution in bits per revolution, when positions are quantised.
    pub encoder_bits: Option<u32>,
    /// Velocities estimated by differencing the measured positions, as a sketch does (always
    /// so when the positions are quantised); exact velocities otherwise.
    pub differenced_velocity: bool,
}

impl SimConfig {
    /// 1 ms RK4 steps, 10 ms control, exact sensors, no limits.
    pub fn new(duration: f64) -> Self {
        SimConfig {
            step: 1e-3,
            period: 1e-2,
            duration,
            torque_limits: None,
            encoder_bits: None,
            differenced_velocity: false,
        }
    }

    /// The step test's settings, `(period, step, duration)`: controller period (s), RK4 step
    /// (s) and length of the run (s), in the order the report states them, with exact
    /// sensors and no limits.
    pub fn step_test((period, step, duration): (f64, f64, f64)) -> Self {
        SimConfig {
            step,
            period,
            duration,
            torque_limits: None,
            encoder_bits: None,
            differenced_velocity: false,
        }
    }
}

/// A recorded run, sampled at every controller tick.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Joint positions at the samples.
    pub q: Vec<Vec<f64>>,
    /// Joint velocities at the samples.
    pub qd: Vec<Vec<f64>>,
    /// The input applied from each sample to the next (after limits).
    pub u: Vec<Vec<f64>>,
    /// The reference at each sample.
    pub q_ref: Vec<Vec<f64>>,
    /// Effort saturation and position-limit crossings.
    pub notes: RunNotes,
}

impl Trajectory {
    /// An empty record with room for `samples` samples.
    pub fn with_capacity(samples: usize) -> Self {
        Trajectory {
            t: Vec::with_capacity(samples),
            q: Vec::with_capacity(samples),
            qd: Vec::with_capacity(samples),
            u: Vec::with_capacity(samples),
            q_ref: Vec::with_capacity(samples),
            notes: RunNotes::default(),
        }
    }
}

/// What the controller sees at a tick.
pub struct Measurement<'a> {
    /// Time (s).
    pub t: f64,
    /// Measured (possibly quantised) positions.
    pub q: &'a [f64],
    /// Measured (possibly estimated) velocities.
    pub qd: &'a [f64],
}

/// A control law: measurement → (input, the reference it tracked, for the record).
pub trait Control {
    /// The input to hold until the next tick, and the position reference used.
    fn control(&mut self, m: &Measurement<'_>) -> (Vec<f64>, Vec<f64>);
}

/// An encoder reading of `q` (rad) at `bits` bits per revolution (at most 30).
pub fn quantise(q: f64, bits: u32) -> f64 {
    let lsb = std::f64::consts::TAU / f64::from(1u32 << bits.min(30));
    (q / lsb).round() * lsb
}

/// The arm's state (q, q̇) under a held input, advanced by classical RK4.
pub struct Plant<'a> {
    fd: &'a crate::program::Program,
    scratch: Vec<f64>,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
}

impl<'a> Plant<'a> {
    /// The plant of `analysis` (its forward dynamics) at rest or moving at (q0, q̇0).
    pub fn new(analysis: &'a Lowered, q0: &[f64], qd0: &[f64]) -> Self {
        let fd = analysis
            .functions
            .get("forward_dynamics")
            .expect("every model has forward dynamics");
        Plant {
            fd,
            scratch: Vec::with_capacity(fd.ops.len()),
            q: q0.to_vec(),
            qd: qd0.to_vec(),
        }
    }

    fn accel(&mut self, q: &[f64], qd: &[f64], u: &[f64]) -> Result<Vec<f64>, String> {
        let mut out = vec![0.0; q.len()];
        self.fd
            .run_first(
                &Inputs {
                    q,
                    qd,
                    tau: u,
                    ..Default::default()
                },
                &mut self.scratch,
                &mut out,
            )
            .map_err(|e| e.to_string())?;
        Ok(out)
    }

    /// Advances the state by `duration` (s) under the input `u` held constant, in `substeps`
    /// equal RK4 steps. Fails if the plant reaches a singular mass matrix.
    pub fn advance(&mut self, u: &[f64], duration: f64, substeps: usize) -> Result<(), String> {
        let n = self.q.len();
        let h = duration / substeps as f64;
        let add = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(d).map(|(a, b)| a + s * b).collect()
        };
        for _ in 0..substeps {
            let (q, qd) = (self.q.clone(), self.qd.clone());
            let k1v = self.accel(&q, &qd, u)?;
            let k1q = qd.clone();
            let (q2, v2) = (add(&q, &k1q, h / 2.0), add(&qd, &k1v, h / 2.0));
            let k2v = self.accel(&q2, &v2, u)?;
            let (q3, v3) = (add(&q, &v2, h / 2.0), add(&qd, &k2v, h / 2.0));
            let k3v = self.accel(&q3, &v3, u)?;
            let (q4, v4) = (add(&q, &v3, h), add(&qd, &k3v, h));
            let k4v = self.accel(&q4, &v4, u)?;
            for i in 0..n {
                self.q[i] += h / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                self.qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        Ok(())
    }
}

/// Runs the closed loop from (q0, q̇0). Fails if the plant reaches a singular mass matrix.
///
/// The effort limits are `config.torque_limits`, or the model's (`limits.effort`, the plant's
/// actuators) when the config gives none: the demanded input is clamped to ±limit and the
/// trajectory's [`RunNotes`] say when and by how much. Position limits are recorded, not
/// enforced: the plant has no hard stop, and the notes give the first sample beyond a limit.
pub fn simulate(
    plant: &Lowered,
    control: &mut dyn Control,
    q0: &[f64],
    qd0: &[f64],
    config: &SimConfig,
) -> Result<Trajectory, String> {
    let start = (q0.to_vec(), qd0.to_vec());
    simulate_many(plant, &mut [control], &[start], config)
        .pop()
        .expect("one run")
}

/// Several closed-loop runs of one plant under one config, each with its own control law and
/// start (q0, q̇0), evaluated together ([`LANES`] at a time through [`Batch`]); each result is
/// what [`simulate`] gives for that run alone, to the bit.
pub fn simulate_many(
    plant: &Lowered,
    controls: &mut [&mut dyn Control],
    starts: &[(Vec<f64>, Vec<f64>)],
    config: &SimConfig,
) -> Vec<Result<Trajectory, String>> {
    simulate_many_with_progress(plant, controls, starts, config, &mut |_| {})
}

/// [`simulate_many`], calling `progress` with the share of the work done (0 to 1) every
/// hundredth of a group's run.
pub fn simulate_many_with_progress(
    plant: &Lowered,
    controls: &mut [&mut dyn Control],
    starts: &[(Vec<f64>, Vec<f64>)],
    config: &SimConfig,
    progress: &mut dyn FnMut(f64),
) -> Vec<Result<Trajectory, String>> {
    assert_eq!(controls.len(), starts.len(), "one start per control law");
    let fd = Batch::new(
        plant
            .functions
            .get("forward_dynamics")
            .expect("every model has forward dynamics"),
    );
    let limits = effort_limits(plant, config);
    let mut out = Vec::with_capacity(starts.len());
    let groups = starts.len().div_ceil(LANES).max(1);
    for (k, (controls, starts)) in controls
        .chunks_mut(LANES)
        .zip(starts.chunks(LANES))
        .enumerate()
    {
        let mut group = Group::new(&fd, starts, plant, config, limits.clone());
        let mut done = |share: f64| progress((k as f64 + share) / groups as f64);
        out.extend(group.run(controls, &mut done));
    }
    out
}

/// The effort limits a run applies: the config's, else the model's finite ones.
fn effort_limits(plant: &Lowered, config: &SimConfig) -> Option<Vec<f64>> {
    if config.torque_limits.is_some() {
        return config.torque_limits.clone();
    }
    let efforts: Vec<f64> = plant.model.joints.iter().map(|j| j.limits.2).collect();
    efforts.iter().any(|e| e.is_finite()).then_some(efforts)
}

/// Up to [`LANES`] runs advanced in lockstep.
struct Group<'a> {
    plant: BatchPlant<'a>,
    config: &'a SimConfig,
    limits: Option<Vec<f64>>,
    positions: Vec<(f64, f64)>,
    runs: Vec<Run>,
}

/// One run's record and sensor memory.
struct Run {
    out: Trajectory,
    previous_measured: Option<Vec<f64>>,
    error: Option<String>,
}

impl<'a> Group<'a> {
    fn new(
        fd: &'a Batch,
        starts: &[(Vec<f64>, Vec<f64>)],
        model: &Lowered,
        config: &'a SimConfig,
        limits: Option<Vec<f64>>,
    ) -> Self {
        let ticks = (config.duration / config.period).round() as usize;
        let runs = starts
            .iter()
            .map(|_| Run {
                out: Trajectory::with_capacity(ticks + 1),
                previous_measured: None,
                error: None,
            })
            .collect();
        Group {
            plant: BatchPlant::new(fd, starts),
            config,
            limits,
            positions: model
                .model
                .joints
                .iter()
                .map(|j| (j.limits.0, j.limits.1))
                .collect(),
            runs,
        }
    }

    fn run(
        &mut self,
        controls: &mut [&mut dyn Control],
        progress: &mut dyn FnMut(f64),
    ) -> Vec<Result<Trajectory, String>> {
        let config = self.config;
        let substeps = ((config.period / config.step).round() as usize).max(1);
        let ticks = (config.duration / config.period).round() as usize;
        let every = (ticks / 100).max(1);
        for tick in 0..=ticks {
            if tick % every == 0 {
                progress(tick as f64 / ticks.max(1) as f64);
            }
            let t = tick as f64 * config.period;
            for (r, control) in controls.iter_mut().enumerate() {
                if self.runs[r].error.is_none() {
                    self.tick(r, &mut **control, t);
                }
            }
            if tick == ticks {
                break;
            }
            for (r, e) in self.plant.advance(config.period, substeps) {
                let run = &mut self.runs[r];
                if run.error.is_none() {
                    run.error = Some(format!("at t = {t:.3} s: {e}"));
                }
            }
        }
        self.runs
            .drain(..)
            .map(|r| match r.error {
                Some(e) => Err(e),
                None => Ok(r.out),
            })
            .collect()
    }

    /// Run `r` at time `t`: measure, control, limit, record, and hold the input.
    fn tick(&mut self, r: usize, control: &mut dyn Control, t: f64) {
        let config = self.config;
        let (q, qd) = self.plant.state(r);
        let run = &mut self.runs[r];
        let measured = measure(config, &q, &qd, &mut run.previous_measured);
        let (qm, qdm) = match &measured {
            Some((qm, qdm)) => (qm.as_slice(), qdm.as_slice()),
            None => (q.as_slice(), qd.as_slice()),
        };
        let (mut u, q_ref) = control.control(&Measurement { t, q: qm, qd: qdm });
        if let Some(limits) = &self.limits {
            run.out.notes.saturate(t, config.period, &mut u, limits);
        }
        run.out.notes.check_positions(t, &q, &self.positions);
        self.plant.set_input(r, &u);
        run.out.t.push(t);
        run.out.q.push(q);
        run.out.qd.push(qd);
        run.out.u.push(u);
        run.out.q_ref.push(q_ref);
    }
}

/// What the controller sees of (q, q̇) when it is not the state itself (`None`): quantised
/// positions, or velocities differenced from the measured positions.
fn measure(
    config: &SimConfig,
    q: &[f64],
    qd: &[f64],
    previous_measured: &mut Option<Vec<f64>>,
) -> Option<(Vec<f64>, Vec<f64>)> {
    if config.encoder_bits.is_none() && !config.differenced_velocity {
        return None;
    }
    let qm: Vec<f64> = match config.encoder_bits {
        Some(bits) => q.iter().map(|&v| quantise(v, bits)).collect(),
        None => q.to_vec(),
    };
    let qdm = match previous_measured {
        Some(prev) => qm
            .iter()
            .zip(prev.iter())
            .map(|(a, b)| (a - b) / config.period)
            .collect(),
        None => vec![0.0; qd.len()],
    };
    *previous_measured = Some(qm.clone());
    Some((qm, qdm))
}

/// The states of up to [`LANES`] runs, a row per joint (lane = run), advanced by RK4 with the
/// same arithmetic as [`Plant::advance`].
struct BatchPlant<'a> {
    fd: &'a Batch,
    scratch: Vec<Row>,
    runs: usize,
    q: Vec<Row>,
    qd: Vec<Row>,
    u: Vec<Row>,
    /// RK4's stage buffers, kept between ticks.
    stages: Vec<Row>,
}

impl<'a> BatchPlant<'a> {
    fn new(fd: &'a Batch, starts: &[(Vec<f64>, Vec<f64>)]) -> Self {
        let n = starts[0].0.len();
        // Lanes without a run repeat the first one, so that they compute nothing undefined.
        let lane = |l: usize| &starts[l.min(starts.len() - 1)];
        let q = (0..n)
            .map(|i| std::array::from_fn(|l| lane(l).0[i]))
            .collect();
        let qd = (0..n)
            .map(|i| std::array::from_fn(|l| lane(l).1[i]))
            .collect();
        BatchPlant {
            fd,
            scratch: fd.scratch(),
            runs: starts.len(),
            q,
            qd,
            u: vec![[0.0; LANES]; n],
            stages: Vec::new(),
        }
    }

    fn state(&self, r: usize) -> (Vec<f64>, Vec<f64>) {
        (
            self.q.iter().map(|row| row[r]).collect(),
            self.qd.iter().map(|row| row[r]).collect(),
        )
    }

    fn set_input(&mut self, r: usize, u: &[f64]) {
        for (row, &v) in self.u.iter_mut().zip(u) {
            row[r] = v;
        }
    }

    /// q̈ at (q, q̇) of every lane under the held inputs, into `out`; the runs whose mass
    /// matrix is singular there, with the reason.
    fn accel(&mut self, q: &[Row], qd: &[Row], out: &mut [Row], failed: &mut Vec<(usize, String)>) {
        let u = &self.u;
        let errors = self.fd.run_first(
            |s| {
                let i = s.index as usize;
                match s.kind {
                    SignalKind::Q => q[i],
                    SignalKind::Qd => qd[i],
                    SignalKind::Tau => u[i],
                    _ => [0.0; LANES],
                }
            },
            &mut self.scratch,
            out,
        );
        for (r, e) in errors.into_iter().enumerate().take(self.runs) {
            if let Some(e) = e {
                if !failed.iter().any(|(k, _)| *k == r) {
                    failed.push((r, e.to_string()));
                }
            }
        }
    }

    /// Advances every lane by `duration` in `substeps` RK4 steps; the runs that failed.
    fn advance(&mut self, duration: f64, substeps: usize) -> Vec<(usize, String)> {
        let n = self.q.len();
        let h = duration / substeps as f64;
        let add = |out: &mut [Row], x: &[Row], d: &[Row], s: f64| {
            for ((o, a), b) in out.iter_mut().zip(x).zip(d) {
                *o = std::array::from_fn(|l| a[l] + s * b[l]);
            }
        };
        let mut failed = Vec::new();
        let mut k = std::mem::take(&mut self.stages);
        k.resize(10 * n, [0.0; LANES]);
        let (k1v, rest) = k.split_at_mut(n);
        let (k2v, rest) = rest.split_at_mut(n);
        let (k3v, rest) = rest.split_at_mut(n);
        let (k4v, rest) = rest.split_at_mut(n);
        let (q2, rest) = rest.split_at_mut(n);
        let (v2, rest) = rest.split_at_mut(n);
        let (q3, rest) = rest.split_at_mut(n);
        let (v3, rest) = rest.split_at_mut(n);
        let (q4, v4) = rest.split_at_mut(n);
        for _ in 0..substeps {
            let (q, qd) = (std::mem::take(&mut self.q), std::mem::take(&mut self.qd));
            self.accel(&q, &qd, k1v, &mut failed);
            add(q2, &q, &qd, h / 2.0);
            add(v2, &qd, k1v, h / 2.0);
            self.accel(q2, v2, k2v, &mut failed);
            add(q3, &q, v2, h / 2.0);
            add(v3, &qd, k2v, h / 2.0);
            self.accel(q3, v3, k3v, &mut failed);
            add(q4, &q, v3, h);
            add(v4, &qd, k3v, h);
            self.accel(q4, v4, k4v, &mut failed);
            let k1q = &qd;
            let (mut q, mut qd) = (q, qd.clone());
            for i in 0..n {
                for l in 0..LANES {
                    q[i][l] += h / 6.0 * (k1q[i][l] + 2.0 * v2[i][l] + 2.0 * v3[i][l] + v4[i][l]);
                    qd[i][l] +=
                        h / 6.0 * (k1v[i][l] + 2.0 * k2v[i][l] + 2.0 * k3v[i][l] + k4v[i][l]);
                }
            }
            self.q = q;
            self.qd = qd;
        }
        self.stages = k;
        failed
    }
}

/// Where a run's demanded input exceeded an effort limit (and was clamped to it).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Saturation {
    /// The joint, counted from 0.
    pub joint: usize,
    /// The effort limit (N·m or N).
    pub limit: f64,
    /// The first tick at which the demand exceeded it (s).
    pub first: f64,
    /// How long the input was held at the limit: saturated ticks × period (s).
    pub duration: f64,
    /// The largest demanded |u| (N·m or N), beyond the limit.
    pub peak_demand: f64,
}

/// The first sample of a run at which a joint was beyond a position limit.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LimitCrossing {
    /// The joint, counted from 0.
    pub joint: usize,
    /// The sample time (s).
    pub time: f64,
    /// The joint's position then (rad or m).
    pub position: f64,
    /// The limit it passed (rad or m).
    pub limit: f64,
}

/// What a run met of the model's limits: effort saturation per joint (only joints that
/// saturated, in joint order) and the first position-limit crossing.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RunNotes {
    /// Joints whose demanded input exceeded the effort limit.
    pub saturation: Vec<Saturation>,
    /// The first sample at which any joint was beyond a position limit (lowest joint first at
    /// that sample); `None` if none was (left out of JSON).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_limit: Option<LimitCrossing>,
}

impl RunNotes {
    /// One line per finding of the run named `run` (effort saturation, then the first
    /// position-limit crossing), in the joints' units; empty when the run met no limit.
    pub fn lines(&self, model: &Model, run: &str) -> Vec<String> {
        let units = |j: usize| model.joints[j].kind.units();
        let mut out = Vec::new();
        let saturated: Vec<String> = self
            .saturation
            .iter()
            .map(|s| {
                let (_, u) = units(s.joint);
                format!(
                    "q{} at ±{} {u} for {:.4} s from t = {:.4} s (demand up to {:.2} {u})",
                    s.joint + 1,
                    s.limit,
                    s.duration,
                    s.first,
                    s.peak_demand
                )
            })
            .collect();
        if !saturated.is_empty() {
            out.push(format!("saturation in {run}: {}", saturated.join("; ")));
        }
        if let Some(c) = &self.position_limit {
            let (q, _) = units(c.joint);
            let side = if c.position < c.limit {
                "lower"
            } else {
                "upper"
            };
            out.push(format!(
                "position limit in {run}: q{} at {:.4} {q} at t = {:.3} s, beyond its {side} limit {} {q} (recorded; the plant has no hard stop)",
                c.joint + 1, c.position, c.time, c.limit
            ));
        }
        out
    }

    /// Clamps the demand `u` to ±`limits` at time `t`, recording what was clamped.
    fn saturate(&mut self, t: f64, period: f64, u: &mut [f64], limits: &[f64]) {
        for (j, (ui, &l)) in u.iter_mut().zip(limits).enumerate() {
            if ui.abs() <= l {
                continue;
            }
            let demand = ui.abs();
            *ui = ui.clamp(-l, l);
            match self.saturation.iter_mut().find(|s| s.joint == j) {
                Some(s) => {
                    s.duration += period;
                    s.peak_demand = s.peak_demand.max(demand);
                }
                None => {
                    self.saturation.push(Saturation {
                        joint: j,
                        limit: l,
                        first: t,
                        duration: period,
                        peak_demand: demand,
                    });
                    self.saturation.sort_by_key(|s| s.joint);
                }
            }
        }
    }

    /// Records the first sample beyond a position limit.
    fn check_positions(&mut self, t: f64, q: &[f64], limits: &[(f64, f64)]) {
        if self.position_limit.is_some() {
            return;
        }
        self.position_limit = q
            .iter()
            .zip(limits)
            .enumerate()
            .find_map(|(j, (&v, &(lo, hi)))| {
                let limit = if v < lo {
                    lo
                } else if v > hi {
                    hi
                } else {
                    return None;
                };
                Some(LimitCrossing {
                    joint: j,
                    time: t,
                    position: v,
                    limit,
                })
            });
    }
}

/// The model with a point payload of `mass` kg at the end effector, merged into the
/// end-effector link (mass, centre of mass and inertia about the new centre).
pub fn with_payload(model: &Model, mass: f64) -> Model {
    let mut m = model.clone();
    let (link, point) = m.end_effector;
    let l = &mut m.links[link];
    let total = l.mass + mass;
    if total == 0.0 {
        return m;
    }
    let com: [f64; 3] = [0, 1, 2].map(|i| (l.mass * l.com[i] + mass * point[i]) / total);
    let shift = |inertia: &mut [[f64; 3]; 3], mass: f64, d: [f64; 3]| {
        let d2 = d.iter().map(|v| v * v).sum::<f64>();
        for i in 0..3 {
            for j in 0..3 {
                inertia[i][j] += mass * (if i == j { d2 } else { 0.0 } - d[i] * d[j]);
            }
        }
    };
    let mut inertia = l.inertia;
    shift(&mut inertia, l.mass, [0, 1, 2].map(|i| l.com[i] - com[i]));
    shift(&mut inertia, mass, [0, 1, 2].map(|i| point[i] - com[i]));
    l.mass = total;
    l.com = com;
    l.inertia = inertia;
    m
}

/// The model with every link's mass and inertia scaled by `factor` (a parameter error of the
/// plant against the controller's model, e.g. 1.1 for 10 % heavier links).
pub fn with_mass_error(model: &Model, factor: f64) -> Model {
    let mut m = model.clone();
    for l in &mut m.links {
        l.mass *= factor;
        l.inertia = l.inertia.map(|row| row.map(|v| v * factor));
    }
    m
}

/// The model with each joint's moving link's mass and inertia scaled by `scale[j]` and
/// `armature[j]` added to joint j's armature: a plant that differs from the model link by
/// link (e.g. an arm whose links were weighed wrong and whose rotors were left out).
pub fn with_link_errors(model: &Model, scale: &[f64], armature: &[f64]) -> Model {
    let mut m = model.clone();
    for (j, (&k, &a)) in scale.iter().zip(armature).enumerate() {
        let link = &mut m.links[m.joints[j].child];
        link.mass *= k;
        link.inertia = link.inertia.map(|row| row.map(|v| v * k));
        m.joints[j].armature += a;
    }
    m
}

/// Step-response metrics of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// 10 %–90 % rise time (s); `None` when the response never gets to 90 % in the run.
    pub rise_time: Option<f64>,
    /// Time after which the error stays within 2 % of the step (s); `None` if it is still
    /// outside at the end of the run.
    pub settling_time: Option<f64>,
    /// Peak overshoot beyond the target, in % of the step.
    pub overshoot: f64,
    /// |target − final value| (rad).
    pub steady_state_error: f64,
    /// max |u| (N·m).
    pub peak_torque: f64,
    /// ∫ u² dt (N²·m²·s).
    pub effort: f64,
}

/// As JSON (`armgen simulate --json`, `armgen-hil --json`): `rises` and `settles` say whether
/// the times exist, and a time that does not is left out (no `null`); the overshoot is
/// `overshoot_percent`.
impl serde::Serialize for StepMetrics {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct as _;
        let mut st = s.serialize_struct("StepMetrics", 8)?;
        st.serialize_field("rises", &self.rise_time.is_some())?;
        st.serialize_field("settles", &self.settling_time.is_some())?;
        for (key, time) in [
            ("rise_time", self.rise_time),
            ("settling_time", self.settling_time),
        ] {
            match time {
                Some(t) => st.serialize_field(key, &t)?,
                None => st.skip_field(key)?,
            }
        }
        st.serialize_field("overshoot_percent", &self.overshoot)?;
        st.serialize_field("steady_state_error", &self.steady_state_error)?;
        st.serialize_field("peak_torque", &self.peak_torque)?;
        st.serialize_field("effort", &self.effort)?;
        st.end()
    }
}

/// Metrics of joint `j` for a step from `start` to `target`.
pub fn step_metrics(tr: &Trajectory, j: usize, start: f64, target: f64) -> StepMetrics {
    let size = target - start;
    let frac = |v: f64| (v - start) / size;
    let cross = |level: f64| {
        tr.t.iter()
            .zip(&tr.q)
            .find(|(_, q)| frac(q[j]) >= level)
            .map(|(t, _)| *t)
    };
    let rise_time = match (cross(0.1), cross(0.9)) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let band = 0.02 * size.abs();
    let last_out = tr.q.iter().rposition(|q| (q[j] - target).abs() > band);
    let settling_time = match last_out {
        None => Some(0.0),
        Some(k) if k + 1 < tr.t.len() => Some(tr.t[k + 1]),
        Some(_) => None,
    };
    let peak =
        tr.q.iter()
            .map(|q| frac(q[j]))
            .fold(f64::NEG_INFINITY, f64::max);
    let overshoot = ((peak - 1.0) * 100.0).max(0.0);
    let steady_state_error = (target - tr.q.last().map_or(start, |q| q[j])).abs();
    let peak_torque = tr.u.iter().map(|u| u[j].abs()).fold(0.0, f64::max);
    let dt = if tr.t.len() > 1 {
        tr.t[1] - tr.t[0]
    } else {
        0.0
    };
    let effort =
        tr.u.iter()
            .take(tr.u.len().saturating_sub(1))
            .map(|u| u[j] * u[j] * dt)
            .sum();
    StepMetrics {
        rise_time,
        settling_time,
        overshoot,
        steady_state_error,
        peak_torque,
        effort,
    }
}
