//! The experiments with the firmware in the loop, beside the host simulation of the same
//! experiment (`armgen simulate`'s double-precision controller, measuring as the sketch does:
//! velocities by differencing the measured angles): the waypoint test and the step test run
//! here; [`outcome`] holds what they found and writes it (text, JSON, CSV), [`table`] the
//! result tables, [`report`] the report's section.

mod outcome;
mod report;
mod table;

pub use outcome::{Outcome, Pair, Spread};
pub use report::{render_section, report_section, section_runs, SectionRuns};
pub use table::{Column, Format, Row, Table, TextLayout};

use std::cell::Cell;
use std::path::{Path, PathBuf};

use arm_codegen::control::design::{self, Law};
use arm_codegen::control::experiments;
use arm_codegen::control::simulate::{step_metrics, with_payload, SimConfig, Trajectory};
use arm_codegen::model::{ControllerForm, ControllerSpec, Model};
use arm_codegen::{analyze, Analysis};

use crate::firmware::{self, Firmware, Program};
use crate::sim::{self, HilRun, LoopConfig};
use crate::{budget, Error};

/// The waypoint test's move and hold times (s), as `armgen simulate` and the report use them.
pub const WAYPOINT_TIMING: (f64, f64) = (1.5, 1.5);
/// The disturbed case: payload (kg), encoder bits per revolution, torque limit (N·m) of a
/// joint without an effort limit (one with an effort limit is limited there).
pub const DISTURBANCE: (f64, u32, f64) = (0.05, 12, 1.5);
/// Length of each joint's step run (s), unless the options give another.
pub const STEP_DURATION: f64 = 10.0;
/// The plant's largest RK4 step (s).
pub const PLANT_STEP: f64 = 1e-3;
/// The waypoint requirement: every axis within 1 cm.
pub const WAYPOINT_TOLERANCE: f64 = 0.01;
/// The firmware's run may differ from the host's by at most 1 mm of tool position.
pub const HOST_TOLERANCE: f64 = 1e-3;

/// Which experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Section 3.1: each joint steps in its own run (from and to where the host's step
    /// test takes it), the others held at q*.
    Step,
    /// Section 3.2: the pick-and-place waypoints.
    Waypoints,
}

/// The runner's options.
#[derive(Clone, Debug)]
pub struct Options {
    /// The experiment.
    pub kind: Kind,
    /// A weight set of the model (step test; the waypoint test uses the model's own).
    pub weights: Option<String>,
    /// 50 g payload, 12-bit encoders, ±1.5 N·m.
    pub disturbed: bool,
    /// A sketch folder of the user's, instead of the example sketch.
    pub sketch: Option<PathBuf>,
    /// Keep the build in this folder (else a temporary one, removed).
    pub keep: Option<PathBuf>,
    /// Length of each step run (s); default [`STEP_DURATION`].
    pub step_duration: Option<f64>,
}

fn gap(analysis: &Analysis, a: &Trajectory, b: &Trajectory) -> f64 {
    a.q.iter()
        .zip(&b.q)
        .map(|(qa, qb)| {
            let (pa, pb) = (
                design::tool_position(analysis, qa),
                design::tool_position(analysis, qb),
            );
            (0..3).map(|i| (pa[i] - pb[i]).powi(2)).sum::<f64>().sqrt()
        })
        .fold(0.0, f64::max)
}

/// A work folder for one build: `keep/<label>`, left in place, or a fresh temporary folder,
/// removed when this is dropped.
pub(crate) enum WorkDir {
    Kept(PathBuf),
    Temporary(tempfile::TempDir),
}

impl WorkDir {
    pub(crate) fn new(keep: Option<&Path>, label: &str) -> Result<WorkDir, Error> {
        match keep {
            Some(k) => Ok(WorkDir::Kept(k.join(label))),
            None => tempfile::Builder::new()
                .prefix(&format!("armgen-hil-{label}-"))
                .tempdir()
                .map(WorkDir::Temporary)
                .map_err(|e| Error::input(format!("armgen-hil: a temporary folder: {e}"))),
        }
    }

    pub(crate) fn path(&self) -> &Path {
        match self {
            WorkDir::Kept(p) => p,
            WorkDir::Temporary(t) => t.path(),
        }
    }
}

/// What every run of one experiment shares: the model file, the controller's model and
/// section, the plant, the settings.
struct Setup<'a> {
    path: &'a Path,
    analysis: &'a Analysis,
    controller: &'a ControllerSpec,
    plant: &'a Analysis,
    opts: &'a Options,
    /// The host simulation's settings (the sketch's period, differenced velocities, the
    /// disturbance's sensors and limits).
    host: SimConfig,
    /// Whether the first firmware was checked against the chip's budget.
    fit_checked: Cell<bool>,
}

impl Setup<'_> {
    /// An input error about the model file.
    fn input(&self, e: String) -> Error {
        Error::input(format!("error: {}: {e}", self.path.display()))
    }

    /// The loop's settings for a run of `duration` s, with the host's sensors and limits.
    fn loop_config(&self, duration: f64) -> LoopConfig {
        LoopConfig {
            period: self.host.period,
            step: PLANT_STEP,
            ticks: (duration / self.host.period).round() as usize,
            encoder_bits: self.host.encoder_bits,
            torque_limits: self.host.torque_limits.clone(),
        }
    }

    /// Builds the firmware for `program` and runs it in the loop from `q0`; the first build
    /// is checked against the chip first (flash and RAM, and for the example sketch the
    /// cycles per tick: [`Setup::check_tick`]).
    fn build_and_run(
        &self,
        program: Program,
        q0: &[f64],
        duration: f64,
        label: &str,
    ) -> Result<(HilRun, Firmware), Error> {
        let work = WorkDir::new(self.opts.keep.as_deref(), label)?;
        let fw = firmware::build(
            self.analysis,
            program,
            self.opts.sketch.as_deref(),
            work.path(),
        )?;
        if !self.fit_checked.replace(true) {
            budget::check_memory(self.path, fw.flash_bytes, fw.ram_bytes)?;
            // A sketch of the user's keeps its own time (its overruns are the experiment's
            // finding); the example sketch's tick is the model's controller.
            if self.opts.sketch.is_none() {
                self.check_tick(&fw, q0)?;
            }
        }
        let run = sim::run_in_loop(&fw, self.plant, q0, &self.loop_config(duration))?;
        Ok((run, fw))
    }

    /// A run of a few ticks whose cycles per tick must fit the period: a controller too big
    /// for the ATmega328P at the model's rate is an input error with the figures, before
    /// the experiment's long runs.
    fn check_tick(&self, fw: &Firmware, q0: &[f64]) -> Result<(), Error> {
        let mut config = self.loop_config(0.0);
        config.ticks = budget::CALIBRATION_TICKS;
        let run = sim::run_in_loop(fw, self.plant, q0, &config)?;
        let control = run.control_cycles.iter().copied().max().unwrap_or(0);
        budget::check_tick(
            self.path,
            self.host.period,
            budget::measured_tick(&run),
            control,
        )
    }
}

/// Loads and checks the model for the runner.
pub fn load(path: &Path, weights: Option<&str>) -> Result<(Analysis, String), Error> {
    let mut model = Model::load(path).map_err(|e| Error::input(e.to_string()))?;
    let ctl = model.controller.as_mut().ok_or_else(|| {
        Error::input(format!(
            "error: {}: the model has no controller section (the firmware runs its LQR controller)",
            path.display()
        ))
    })?;
    if ctl.form != ControllerForm::Feedforward {
        return Err(Error::input(format!(
            "error: {}: controller.form is {:?}; the sketch's loop (armgen_loop.h) runs the Feedforward law u = G(q_ref) − K (x − x_ref) only",
            path.display(),
            ctl.form
        )));
    }
    if !(1e-4..=4.0).contains(&ctl.sample_period) {
        return Err(Error::input(format!(
            "error: {}: controller.sample_period is {} s; the sketch's Timer1 keeps periods from 0.1 ms to 4 s",
            path.display(),
            ctl.sample_period
        )));
    }
    if let Some(w) = weights {
        // The header's gain K is that of the default set: make it the chosen one.
        ctl.default_weights = ctl
            .weight_index(w)
            .map_err(|e| Error::input(format!("error: --weights: {e}")))?;
    }
    let name = ctl.weights[ctl.default_weights].name.clone();
    Ok((analyze(model), name))
}

/// Runs the experiment of `opts` on the model at `path`.
pub fn run(path: &Path, opts: &Options) -> Result<(Outcome, Analysis), Error> {
    let (a, weights) = load(path, opts.weights.as_deref())?;
    let ctl = a.model.controller.clone().expect("checked");
    let (payload, bits, limit) = DISTURBANCE;
    let disturbed_plant = opts
        .disturbed
        .then(|| analyze(with_payload(&a.model, payload)));
    let mut host = SimConfig::new(0.0);
    host.period = ctl.sample_period;
    host.step = PLANT_STEP;
    host.differenced_velocity = true;
    if opts.disturbed {
        host.encoder_bits = Some(bits);
        // Each joint's effort limit; ±`limit` (the paper's section 8) where a joint has none.
        host.torque_limits = Some(a.model.effort_limits_or(limit));
    }
    let setup = Setup {
        path,
        analysis: &a,
        controller: &ctl,
        plant: disturbed_plant.as_ref().unwrap_or(&a),
        opts,
        host,
        fit_checked: Cell::new(false),
    };
    let mut outcome = Outcome {
        model: a.model.name.clone(),
        kind: opts.kind,
        disturbed: opts.disturbed,
        weights,
        runs: Vec::new(),
        rows: Vec::new(),
        steps: Vec::new(),
        flash_bytes: 0,
        ram_bytes: 0,
        period: ctl.sample_period,
        torque_limits: setup.host.torque_limits.clone().unwrap_or_default(),
        failed: Vec::new(),
    };
    match opts.kind {
        Kind::Waypoints => waypoints(&setup, &mut outcome)?,
        Kind::Step => steps(&setup, &mut outcome)?,
    }
    if outcome.deadline_misses() > 0 {
        outcome.failed.push(format!(
            "{} deadline misses (ticks whose torques were not out before the next tick)",
            outcome.deadline_misses()
        ));
    }
    if outcome.gap() > HOST_TOLERANCE {
        outcome.failed.push(format!(
            "the tool's path departs from the host simulation by {:.2} mm (allowed: 1 mm)",
            outcome.gap() * 1e3
        ));
    }
    Ok((outcome, a))
}

/// The waypoint test: one run through every waypoint, firmware and host.
fn waypoints(s: &Setup<'_>, outcome: &mut Outcome) -> Result<(), Error> {
    let ctl = s.controller;
    if s.opts.weights.is_some() {
        return Err(Error::input(
            "error: the waypoint experiment uses the model's waypoint weights (its gain table); --weights is for the step test",
        ));
    }
    let a = s.analysis;
    let (move_time, hold_time) = WAYPOINT_TIMING;
    let w = &ctl.weights[ctl.waypoint_weights];
    let law = Law::from(ctl.form);
    let host = experiments::waypoint_test(a, s.plant, w, law, &s.host, move_time, hold_time)
        .map_err(|e| s.input(format!("waypoint experiment: {e}")))?;
    let targets = &host.joint_targets;
    let duration = hold_time + (targets.len() - 1) as f64 * (move_time + hold_time);
    let program = Program::Waypoints {
        move_time,
        hold_time,
    };
    let (run, fw) = s.build_and_run(program, &targets[0], duration, "waypoints")?;
    if let Some(d) = &run.diverged {
        outcome.failed.push(d.clone());
    }
    let (rows, _) = experiments::waypoint_rows(a, &run.trajectory, WAYPOINT_TIMING);
    outcome.flash_bytes = fw.flash_bytes;
    outcome.ram_bytes = fw.ram_bytes;
    outcome.rows = rows.into_iter().zip(host.rows.iter().cloned()).collect();
    outcome.runs.push(Pair {
        gap: gap(a, &run.trajectory, &host.trajectory),
        firmware: run,
        host: host.trajectory,
    });
    for (f, _) in &outcome.rows {
        let worst = f.error().iter().fold(0.0f64, |m, e| m.max(e.abs()));
        if worst > WAYPOINT_TOLERANCE {
            outcome.failed.push(format!(
                "waypoint {} missed by {:.2} cm (requirement: 1 cm per axis)",
                f.name,
                worst * 100.0
            ));
        }
    }
    Ok(())
}

/// The step test: each joint in its own run, firmware and host. A run that fails (the arm
/// driven into a configuration the model cannot integrate) is a finding about the
/// experiment, not an input error: it is reported and the other joints still run.
fn steps(s: &Setup<'_>, outcome: &mut Outcome) -> Result<(), Error> {
    let ctl = s.controller;
    let a = s.analysis;
    let law = Law::from(ctl.form);
    let (q, r) = design::weights(&ctl.weights[ctl.default_weights]);
    let d = design::design(a, law, &ctl.operating_q, &q, &r, Some(ctl.sample_period))
        .map_err(|e| s.input(format!("step experiment: {e}")))?;
    let duration = s.opts.step_duration.unwrap_or(STEP_DURATION);
    let mut cfg = s.host.clone();
    cfg.duration = duration;
    for j in 0..a.model.dof() {
        let (host, start, target) =
            match experiments::step_run_on(a, s.plant, law, d.gain(), &cfg, j) {
                Ok(h) => h,
                Err(e) => {
                    outcome
                        .failed
                        .push(format!("joint {}: the host simulation fails ({e})", j + 1));
                    continue;
                }
            };
        let label = format!("step{}", j + 1);
        let program = Program::Step {
            joint: j,
            target: target[j],
        };
        let (run, fw) = match s.build_and_run(program, &start, duration, &label) {
            Ok(r) => r,
            Err(e) if e.status == 3 => {
                outcome.failed.push(format!(
                    "joint {}: {}",
                    j + 1,
                    e.message.trim_start_matches("armgen-hil: ")
                ));
                continue;
            }
            Err(e) => return Err(e),
        };
        outcome.flash_bytes = outcome.flash_bytes.max(fw.flash_bytes);
        outcome.ram_bytes = outcome.ram_bytes.max(fw.ram_bytes);
        if let Some(d) = &run.diverged {
            outcome.failed.push(format!("joint {}: {d}", j + 1));
        }
        let fm = step_metrics(&run.trajectory, j, start[j], target[j]);
        let hm = step_metrics(&host, j, start[j], target[j]);
        if fm.settling_time.is_none() {
            outcome.failed.push(format!(
                "joint {} does not settle within {duration} s",
                j + 1
            ));
        }
        outcome.steps.push((j, fm, hm));
        outcome.runs.push(Pair {
            gap: gap(a, &run.trajectory, &host),
            firmware: run,
            host,
        });
    }
    Ok(())
}
