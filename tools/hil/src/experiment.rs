//! The experiments with the firmware in the loop, beside the host simulation of the same
//! experiment (`armgen simulate`'s double-precision controller, measuring as the sketch does:
//! velocities by differencing the measured angles), and the figures the runner reports.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use arm_codegen::control::design::{self, Law};
use arm_codegen::control::experiments::{self, WaypointRow};
use arm_codegen::control::simulate::{
    step_metrics, with_payload, SimConfig, StepMetrics, Trajectory,
};
use arm_codegen::model::{ControllerForm, Model};
use arm_codegen::{analyze, Analysis};
use serde_json::{json, Value};

use crate::firmware::{self, Firmware, Program};
use crate::sim::{self, HilRun, LoopConfig, F_CPU};
use crate::Error;

/// The waypoint test's move and hold times (s), as `armgen simulate` and the report use them.
pub const WAYPOINT_TIMING: (f64, f64) = (1.5, 1.5);
/// The disturbed case: payload (kg), encoder bits per revolution, torque limit (N·m).
pub const DISTURBANCE: (f64, u32, f64) = (0.05, 12, 1.5);
/// Length of each joint's step run (s).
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
    /// Section 3.1: each joint steps 0 → 90° in its own run.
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
}

/// min / median / max.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spread {
    /// Smallest.
    pub min: u64,
    /// Median (the lower middle of an even count).
    pub median: u64,
    /// Largest.
    pub max: u64,
}

impl Spread {
    /// Of a non-empty list (zeros for an empty one).
    pub fn of(values: &[u64]) -> Spread {
        let mut v = values.to_vec();
        v.sort_unstable();
        if v.is_empty() {
            return Spread::default();
        }
        Spread {
            min: v[0],
            median: v[(v.len() - 1) / 2],
            max: v[v.len() - 1],
        }
    }
    fn json(self) -> Value {
        json!({"min": self.min, "median": self.median, "max": self.max})
    }
}

/// One run: the firmware's and the host's.
#[derive(Clone, Debug)]
pub struct Pair {
    /// With the firmware in the loop.
    pub firmware: HilRun,
    /// The host simulation.
    pub host: Trajectory,
    /// Largest tool-position distance between the two over the run (m).
    pub gap: f64,
}

/// What the runner found.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Model name.
    pub model: String,
    /// The experiment.
    pub kind: Kind,
    /// Disturbed.
    pub disturbed: bool,
    /// Weight set used.
    pub weights: String,
    /// The runs (one for the waypoints, one per joint for the step test).
    pub runs: Vec<Pair>,
    /// Waypoint rows, firmware and host (waypoint test).
    pub rows: Vec<(WaypointRow, WaypointRow)>,
    /// Step metrics of the joints whose runs completed: (joint, firmware, host).
    pub steps: Vec<(usize, StepMetrics, StepMetrics)>,
    /// Flash and RAM of the firmware (B).
    pub flash_bytes: u64,
    /// Static RAM (B).
    pub ram_bytes: u64,
    /// Control period (s).
    pub period: f64,
    /// Checks not met, in words.
    pub failed: Vec<String>,
}

impl Outcome {
    fn all(&self, f: impl Fn(&HilRun) -> &Vec<u64>) -> Vec<u64> {
        self.runs
            .iter()
            .flat_map(|r| f(&r.firmware).clone())
            .collect()
    }
    /// Cycles per tick, from the tick's interrupt to its torques out.
    pub fn cycles_per_tick(&self) -> Spread {
        Spread::of(&self.all(|r| &r.tick_cycles))
    }
    /// Cycles of the control computation per tick.
    pub fn control_cycles(&self) -> Spread {
        Spread::of(&self.all(|r| &r.control_cycles))
    }
    /// Cycles around the control computation (sampling, torques out, wake-up), tick by tick:
    /// each tick's cycles less its control computation's.
    pub fn io_cycles(&self) -> Spread {
        let io: Vec<u64> = self
            .runs
            .iter()
            .flat_map(|r| {
                let f = &r.firmware;
                f.tick_cycles
                    .iter()
                    .zip(&f.control_cycles)
                    .map(|(&tick, &control)| tick.saturating_sub(control))
            })
            .collect();
        Spread::of(&io)
    }
    /// Deadline misses over all runs.
    pub fn deadline_misses(&self) -> usize {
        self.runs.iter().map(|r| r.firmware.deadline_misses).sum()
    }
    /// Largest firmware-to-host tool distance (m).
    pub fn gap(&self) -> f64 {
        self.runs.iter().map(|r| r.gap).fold(0.0, f64::max)
    }
    /// Simulated seconds per wall second.
    pub fn speed(&self) -> f64 {
        let sim: f64 = self.runs.iter().map(|r| r.firmware.simulated_seconds).sum();
        let wall: f64 = self.runs.iter().map(|r| r.firmware.wall_seconds).sum();
        sim / wall.max(1e-9)
    }
    /// Share of the period the median and the longest tick take.
    pub fn cpu_load(&self) -> (f64, f64) {
        let p = self.period * F_CPU;
        let s = self.cycles_per_tick();
        (s.median as f64 / p, s.max as f64 / p)
    }

    /// The JSON object (`--json`).
    pub fn json(&self) -> Value {
        let (median_load, max_load) = self.cpu_load();
        let mut v = json!({
            "model": self.model,
            "experiment": match self.kind { Kind::Step => "step", Kind::Waypoints => "waypoints" },
            "disturbed": self.disturbed,
            "weights": self.weights,
            "cycles_per_tick": self.cycles_per_tick().json(),
            "control_cycles": self.control_cycles().json(),
            "cpu_load": {"median": median_load, "max": max_load},
            "deadline_misses": self.deadline_misses(),
            "firmware_overruns": self.runs.iter().map(|r| u64::from(r.firmware.firmware_overruns)).sum::<u64>(),
            "flash_bytes": self.flash_bytes,
            "ram_bytes": self.ram_bytes,
            "host_gap": self.gap(),
            "simulated_seconds": self.runs.iter().map(|r| r.firmware.simulated_seconds).sum::<f64>(),
            "speed": self.speed(),
            "passed": self.failed.is_empty(),
            "failed": self.failed,
        });
        match self.kind {
            Kind::Waypoints => {
                v["rows"] = self
                    .rows
                    .iter()
                    .map(|(f, h)| {
                        json!({"waypoint": f.name, "reference": f.reference, "reached": f.reached,
                               "error": f.error(), "host_reached": h.reached, "host_error": h.error()})
                    })
                    .collect();
            }
            Kind::Step => {
                v["joints"] = self
                    .steps
                    .iter()
                    .map(|(j, f, h)| json!({"joint": j + 1, "firmware": f, "host": h}))
                    .collect();
            }
        }
        v
    }

    /// The text report.
    pub fn text(&self) -> String {
        let mut out = String::new();
        let how = if self.disturbed {
            "disturbed (50 g payload, 12-bit encoders, ±1.5 N·m)"
        } else {
            "nominal"
        };
        match self.kind {
            Kind::Waypoints => {
                let _ = writeln!(
                    out,
                    "waypoint test, {how}, firmware in the loop (host simulation in brackets)\nwaypoint      error x (cm)        error y (cm)        error z (cm)"
                );
                for (f, h) in &self.rows {
                    let (e, he) = (f.error(), h.error());
                    let _ = write!(out, "{:<12}", f.name);
                    for i in 0..3 {
                        let _ = write!(out, " {:>7.3} [{:>7.3}]   ", e[i] * 100.0, he[i] * 100.0);
                    }
                    out.push('\n');
                }
            }
            Kind::Step => {
                let _ = writeln!(
                    out,
                    "step test, weights `{}`, {how}, firmware in the loop (host simulation in brackets)\njoint  rise(s)          settle(s)        overshoot(%)   sse(rad)            peak(N·m)",
                    self.weights
                );
                let time =
                    |t: Option<f64>| t.map_or_else(|| "—".to_string(), |t| format!("{t:.3}"));
                for (j, f, h) in &self.steps {
                    let _ = writeln!(
                        out,
                        "θ{}  {:>7} [{:>7}] {:>7} [{:>7}] {:>5.1} [{:>5.1}] {:>8.5} [{:>8.5}] {:>6.3} [{:>6.3}]",
                        j + 1,
                        time(f.rise_time),
                        time(h.rise_time),
                        time(f.settling_time),
                        time(h.settling_time),
                        f.overshoot,
                        h.overshoot,
                        f.steady_state_error,
                        h.steady_state_error,
                        f.peak_torque,
                        h.peak_torque
                    );
                }
            }
        }
        let (c, k) = (self.cycles_per_tick(), self.control_cycles());
        let (median_load, max_load) = self.cpu_load();
        let _ = writeln!(
            out,
            "largest distance of the tool from the host run: {:.3} mm",
            self.gap() * 1e3
        );
        let _ = writeln!(
            out,
            "cycles_per_tick (interrupt to torques out): min {} median {} max {} of {} ({:.1} % median, {:.1} % max CPU load at {} Hz)",
            c.min,
            c.median,
            c.max,
            (self.period * F_CPU).round(),
            median_load * 100.0,
            max_load * 100.0,
            (1.0 / self.period).round()
        );
        let _ = writeln!(
            out,
            "control computation: min {} median {} max {} cycles; I/O and scheduling: {} cycles (median per tick)",
            k.min,
            k.median,
            k.max,
            self.io_cycles().median
        );
        let _ = writeln!(out, "deadline_misses: {}", self.deadline_misses());
        let _ = writeln!(
            out,
            "flash_bytes: {} of 32256, ram_bytes: {} of 2048 (static)",
            self.flash_bytes, self.ram_bytes
        );
        let sim: f64 = self.runs.iter().map(|r| r.firmware.simulated_seconds).sum();
        if sim > 0.0 {
            let _ = writeln!(
                out,
                "simulated {sim:.1} s at {:.1}× real time",
                self.speed()
            );
        }
        if self.failed.is_empty() {
            out.push_str("verdict: passed\n");
        } else {
            let _ = writeln!(out, "verdict: FAILED: {}", self.failed.join("; "));
        }
        out
    }

    /// The time series (`--trace`): one row per tick and run, firmware and host.
    pub fn trace_csv(&self, analysis: &Analysis) -> String {
        let n = analysis.model.dof();
        let mut out = String::from("run,t");
        for prefix in ["q", "qd", "u", "host_q", "host_u"] {
            for i in 1..=n {
                let _ = write!(out, ",{prefix}{i}");
            }
        }
        out.push_str(",x,y,z,host_x,host_y,host_z\n");
        for (r, pair) in self.runs.iter().enumerate() {
            let (f, h) = (&pair.firmware.trajectory, &pair.host);
            for k in 0..f.t.len().min(h.t.len()) {
                let _ = write!(out, "{},{}", r + 1, f.t[k]);
                for v in f.q[k]
                    .iter()
                    .chain(&f.qd[k])
                    .chain(&f.u[k])
                    .chain(&h.q[k])
                    .chain(&h.u[k])
                {
                    let _ = write!(out, ",{v}");
                }
                for v in design::tool_position(analysis, &f.q[k])
                    .iter()
                    .chain(&design::tool_position(analysis, &h.q[k]))
                {
                    let _ = write!(out, ",{v}");
                }
                out.push('\n');
            }
        }
        out
    }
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

/// A work folder for one build: `keep/<label>`, or a fresh temporary one.
fn work_dir(keep: Option<&Path>, label: &str) -> PathBuf {
    match keep {
        Some(k) => k.join(label),
        None => {
            use std::sync::atomic::{AtomicUsize, Ordering};
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            std::env::temp_dir().join(format!(
                "armgen-hil-{}-{}-{label}",
                std::process::id(),
                COUNTER.fetch_add(1, Ordering::Relaxed)
            ))
        }
    }
}

fn build_and_run(
    analysis: &Analysis,
    plant: &Analysis,
    program: Program,
    opts: &Options,
    q0: &[f64],
    config: &LoopConfig,
    label: &str,
) -> Result<(HilRun, Firmware), Error> {
    let work = work_dir(opts.keep.as_deref(), label);
    let result = firmware::build(analysis, program, opts.sketch.as_deref(), &work)
        .and_then(|fw| sim::run_in_loop(&fw, plant, q0, config).map(|run| (run, fw)));
    if opts.keep.is_none() {
        let _ = std::fs::remove_dir_all(&work);
    }
    result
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
    let law = Law::from(ctl.form);
    let n = a.model.dof();
    let period = ctl.sample_period;
    let (payload, bits, limit) = DISTURBANCE;
    let disturbed_plant = opts
        .disturbed
        .then(|| analyze(with_payload(&a.model, payload)));
    let plant = disturbed_plant.as_ref().unwrap_or(&a);
    let mut host_cfg = SimConfig::new(0.0);
    host_cfg.period = period;
    host_cfg.step = PLANT_STEP;
    host_cfg.differenced_velocity = true;
    if opts.disturbed {
        host_cfg.encoder_bits = Some(bits);
        host_cfg.torque_limits = Some(vec![limit; n]);
    }
    let loop_cfg = |duration: f64| LoopConfig {
        period,
        step: PLANT_STEP,
        ticks: (duration / period).round() as usize,
        encoder_bits: host_cfg.encoder_bits,
        torque_limits: host_cfg.torque_limits.clone(),
    };
    let input = |e: String| Error::input(format!("error: {}: {e}", path.display()));
    let mut outcome = Outcome {
        model: a.model.name.clone(),
        kind: opts.kind,
        disturbed: opts.disturbed,
        weights: weights.clone(),
        runs: Vec::new(),
        rows: Vec::new(),
        steps: Vec::new(),
        flash_bytes: 0,
        ram_bytes: 0,
        period,
        failed: Vec::new(),
    };
    match opts.kind {
        Kind::Waypoints => {
            if opts.weights.is_some() {
                return Err(Error::input(
                    "error: the waypoint experiment uses the model's waypoint weights (its gain table); --weights is for the step test",
                ));
            }
            let (move_time, hold_time) = WAYPOINT_TIMING;
            let w = &ctl.weights[ctl.waypoint_weights];
            let host =
                experiments::waypoint_test(&a, plant, w, law, &host_cfg, move_time, hold_time)
                    .map_err(|e| input(format!("waypoint experiment: {e}")))?;
            let targets = &host.joint_targets;
            let duration = hold_time + (targets.len() - 1) as f64 * (move_time + hold_time);
            let program = Program::Waypoints {
                move_time,
                hold_time,
            };
            let (run, fw) = build_and_run(
                &a,
                plant,
                program,
                opts,
                &targets[0],
                &loop_cfg(duration),
                "waypoints",
            )?;
            if let Some(d) = &run.diverged {
                outcome.failed.push(d.clone());
            }
            let (rows, _) = experiments::waypoint_rows(&a, &run.trajectory, WAYPOINT_TIMING);
            outcome.flash_bytes = fw.flash_bytes;
            outcome.ram_bytes = fw.ram_bytes;
            outcome.rows = rows.into_iter().zip(host.rows.iter().cloned()).collect();
            outcome.runs.push(Pair {
                gap: gap(&a, &run.trajectory, &host.trajectory),
                firmware: run,
                host: host.trajectory,
            });
            for (f, _) in &outcome.rows {
                if f.error().iter().fold(0.0f64, |m, e| m.max(e.abs())) > WAYPOINT_TOLERANCE {
                    outcome.failed.push(format!(
                        "waypoint {} missed by {:.2} cm (requirement: 1 cm per axis)",
                        f.name,
                        f.error().iter().fold(0.0f64, |m, e| m.max(e.abs())) * 100.0
                    ));
                }
            }
        }
        Kind::Step => {
            let (q, r) = design::weights(&ctl.weights[ctl.default_weights]);
            let d = design::design(&a, law, &ctl.operating_q, &q, &r, Some(period))
                .map_err(|e| input(format!("step experiment: {e}")))?;
            let mut cfg = host_cfg.clone();
            cfg.duration = STEP_DURATION;
            for j in 0..n {
                // A run that fails (the arm driven into a configuration the model cannot
                // integrate) is a finding about the experiment, not an input error: it is
                // reported and the other joints still run.
                let host = experiments::step_run_on(&a, plant, law, d.gain(), &cfg, j);
                let (host, start, target) = match host {
                    Ok(h) => h,
                    Err(e) => {
                        outcome
                            .failed
                            .push(format!("joint {}: the host simulation fails ({e})", j + 1));
                        continue;
                    }
                };
                let run = build_and_run(
                    &a,
                    plant,
                    Program::Step { joint: j },
                    opts,
                    &start,
                    &loop_cfg(STEP_DURATION),
                    &format!("step{}", j + 1),
                );
                let (run, fw) = match run {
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
                        "joint {} does not settle within {STEP_DURATION} s",
                        j + 1
                    ));
                }
                outcome.steps.push((j, fm, hm));
                outcome.runs.push(Pair {
                    gap: gap(&a, &run.trajectory, &host),
                    firmware: run,
                    host,
                });
            }
        }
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

/// The report's section (markdown, `armgen-hil MODEL --report`, which `armgen report`
/// embeds): the waypoint test nominal and disturbed and the step test, each with the firmware
/// in the loop beside the host simulation, and the CPU load per tick. Deterministic (no wall
/// times), like the rest of the report.
pub fn report_section(path: &Path, keep: Option<&Path>) -> Result<String, Error> {
    let opts = |kind, disturbed| Options {
        kind,
        weights: None,
        disturbed,
        sketch: None,
        keep: keep.map(|k| k.join(if disturbed { "disturbed" } else { "nominal" })),
    };
    let (nominal, _) = run(path, &opts(Kind::Waypoints, false))?;
    let (disturbed, _) = run(path, &opts(Kind::Waypoints, true))?;
    let (step, _) = run(path, &opts(Kind::Step, false))?;
    let mut md = String::new();
    let period_ms = nominal.period * 1e3;
    let _ = writeln!(
        md,
        "The example sketch (generated/c/sofyan3dof/, its loop in armgen_loop.h) with this model's float header, built for the ATmega328P at 16 MHz with the Uno's flags and run in simavr; the simulator's I/O replaces the board's (angles in, torques out, through a mailbox in RAM), and the arm is the double-precision model on the host, in lockstep on simulated AVR time. Torques apply from the cycle the firmware writes them. Host: the same experiment in `armgen simulate`'s double-precision controller, velocities by differencing as the sketch does. Firmware: {} B of flash, {} B of static RAM.\n",
        nominal.flash_bytes, nominal.ram_bytes
    );
    let _ = writeln!(md, "Waypoint errors (cm, largest axis), firmware [host]:\n\n| waypoint | nominal | disturbed |\n|---|---|---|");
    let worst = |r: &WaypointRow| r.error().iter().fold(0.0f64, |m, e| m.max(*e)) * 100.0;
    for ((f, h), (fd, hd)) in nominal.rows.iter().zip(&disturbed.rows) {
        let _ = writeln!(
            md,
            "| {} | {:.3} [{:.3}] | {:.3} [{:.3}] |",
            f.name,
            worst(f),
            worst(h),
            worst(fd),
            worst(hd)
        );
    }
    let _ = writeln!(
        md,
        "\nLargest distance of the tool from the host run: {:.3} mm nominal, {:.3} mm disturbed.\n",
        nominal.gap() * 1e3,
        disturbed.gap() * 1e3
    );
    let _ = writeln!(
        md,
        "Step test at the firmware's {period_ms} ms period, weights `{}`, firmware [host]:\n\n| joint | rise (s) | settling (s) | overshoot (%) | steady-state error (rad) |\n|---|---|---|---|---|",
        step.weights
    );
    let time = |t: Option<f64>| t.map_or_else(|| "—".to_string(), |t| format!("{t:.2}"));
    for (j, f, h) in &step.steps {
        let _ = writeln!(
            md,
            "| θ{} | {} [{}] | {} [{}] | {:.1} [{:.1}] | {:.4} [{:.4}] |",
            j + 1,
            time(f.rise_time),
            time(h.rise_time),
            time(f.settling_time),
            time(h.settling_time),
            f.overshoot,
            h.overshoot,
            f.steady_state_error,
            h.steady_state_error
        );
    }
    if !step.failed.is_empty() {
        let _ = writeln!(
            md,
            "\nNot met in the step test: {}.",
            step.failed.join("; ")
        );
    }
    let _ = writeln!(md, "\nCPU per tick (from the tick's interrupt to its torques out), share of the {period_ms} ms period:\n\n| run | median | max | control computation (median cycles) | I/O and scheduling (cycles) | deadline misses |\n|---|---|---|---|---|---|");
    for (label, o) in [
        ("waypoints, nominal", &nominal),
        ("waypoints, disturbed", &disturbed),
        ("step", &step),
    ] {
        let (median, max) = o.cpu_load();
        let (c, k) = (o.cycles_per_tick(), o.control_cycles());
        let _ = writeln!(
            md,
            "| {label} | {:.1} % ({} cycles) | {:.1} % ({} cycles) | {} | {} | {} |",
            median * 100.0,
            c.median,
            max * 100.0,
            c.max,
            k.median,
            o.io_cycles().median,
            o.deadline_misses()
        );
    }
    let waypoints_met = nominal.failed.is_empty() && disturbed.failed.is_empty();
    let _ = writeln!(
        md,
        "\n{} What this does not cover: sensor noise, motor and driver dynamics, and the time an ADC or encoder read takes (the mailbox answers at once).\n",
        if waypoints_met {
            format!("What this shows: the binary built from the sketch's source, with the AVR's float library and its {:.0} Hz schedule, holds the arm and meets every waypoint within 1 cm, nominal and disturbed, with no deadline miss.", 1.0 / nominal.period)
        } else {
            format!("The waypoint test with the firmware in the loop is not met: {}.", nominal.failed.iter().chain(&disturbed.failed).cloned().collect::<Vec<_>>().join("; "))
        }
    );
    Ok(md)
}
