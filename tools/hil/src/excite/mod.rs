//! The excitation experiment: the firmware follows a Fourier-series excitation trajectory
//! (its coefficients baked in, [`crate::firmware::excite`]) with a computed-torque law, in
//! simavr against the plant (the model, or a "true" model that differs from it), with
//! encoders, torque noise and torque limits as stated; the host logs per tick what the
//! firmware measured and commanded, as the identification's log (`t,q1..qn,tau1..taun`).

mod log;
mod summary;
pub mod trajectory;

pub use log::log_csv;
pub use trajectory::{read_fourier, reference};

use std::path::{Path, PathBuf};

use arm_codegen::identify::Fourier;
use arm_codegen::model::Model;
use arm_codegen::{analyze, Analysis};

use crate::experiment::{self, WorkDir, PLANT_STEP};
use crate::firmware::excite::{self as fw, ExciteFirmware};
use crate::sim::{self, Extras, HilRun, LoopConfig};
use crate::{budget, Error};

/// The excitation run's options.
#[derive(Clone, Debug)]
pub struct ExciteOptions {
    /// The trajectory to follow.
    pub trajectory: Fourier,
    /// The plant, when it differs from the model (a model file with the same joints).
    pub plant: Option<PathBuf>,
    /// Length of the run (s); default one period of the trajectory.
    pub duration: Option<f64>,
    /// Encoder resolution (bits per revolution) of the angles the firmware reads; `None`:
    /// exact angles (as floats).
    pub encoder_bits: Option<u32>,
    /// Gaussian torque noise σ (N·m or N) on the applied torques, and its seed.
    pub torque_noise: Option<(f64, u64)>,
    /// Keep the firmware build in this folder.
    pub keep: Option<PathBuf>,
}

/// One tick of the log.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The tick's start (s): tick k at k · sample period.
    pub t: f64,
    /// The angles the firmware read (encoder resolution).
    pub q: Vec<f32>,
    /// The torques it commanded (before noise and limits).
    pub tau: Vec<f32>,
    /// Its reference: q_ref, q̇_ref, q̈_ref.
    pub q_ref: Vec<f32>,
    /// q̇_ref.
    pub qd_ref: Vec<f32>,
    /// q̈_ref.
    pub qdd_ref: Vec<f32>,
    /// The plant's angles at the tick's start.
    pub q_true: Vec<f64>,
    /// When the tick's torques came out (s; they act from then until the next tick's):
    /// t plus the tick's computing time.
    pub t_tau: f64,
}

/// What an excitation run found.
#[derive(Clone, Debug)]
pub struct ExciteRun {
    /// The model's name and file.
    pub model: String,
    /// The plant's file, when it is not the model.
    pub plant: Option<PathBuf>,
    /// The options it ran with.
    pub options: ExciteOptions,
    /// The sample period (s).
    pub period: f64,
    /// The gains Kp (1/s²), Kd (1/s).
    pub gains: (f64, f64),
    /// Per tick that put out torques.
    pub samples: Vec<Sample>,
    /// The run in the loop (cycles, deadline misses, the plant's trajectory).
    pub hil: HilRun,
    /// Flash and static RAM of the firmware (B).
    pub flash_bytes: u64,
    /// Static RAM (B).
    pub ram_bytes: u64,
    /// Torque limits applied (the model's effort limits; none: unlimited).
    pub torque_limits: Option<Vec<f64>>,
    /// What failed (deadline misses, a plant that could not go on): exit 3.
    pub failed: Vec<String>,
}

impl ExciteRun {
    /// The largest |q_true − q_ref| per joint over the run.
    pub fn max_tracking_error(&self) -> Vec<f64> {
        let n = self.samples.first().map_or(0, |s| s.q.len());
        (0..n)
            .map(|j| {
                self.samples
                    .iter()
                    .map(|s| (s.q_true[j] - f64::from(s.q_ref[j])).abs())
                    .fold(0.0, f64::max)
            })
            .collect()
    }
}

/// The plant: the model, or the model file at `plant` (same number of joints).
fn load_plant(model: &Analysis, plant: Option<&Path>) -> Result<Option<Analysis>, Error> {
    let Some(p) = plant else { return Ok(None) };
    let m = Model::load(p).map_err(|e| Error::input(format!("error: --plant: {e}")))?;
    if m.dof() != model.model.dof() {
        return Err(Error::input(format!(
            "error: --plant {}: {} joints, the model {} has {}",
            p.display(),
            m.dof(),
            model.model.name,
            model.model.dof()
        )));
    }
    Ok(Some(analyze(m)))
}

/// The trajectory's shape against the model's joints and the run's length.
fn check_options(path: &Path, n: usize, period: f64, opts: &ExciteOptions) -> Result<f64, Error> {
    let f = &opts.trajectory;
    let k = f.a.first().map_or(0, Vec::len);
    if f.q0.len() != n || f.a.len() != n || f.b.len() != n {
        return Err(Error::input(format!(
            "error: the excitation trajectory has {} joints, the model {} has {n}",
            f.q0.len(),
            path.display()
        )));
    }
    if k == 0 || f.a.iter().chain(&f.b).any(|c| c.len() != k) {
        return Err(Error::input(
            "error: the excitation trajectory needs the same number K ≥ 1 of coefficients a_jk and b_jk for every joint",
        ));
    }
    if !(f.period.is_finite() && f.period > 2.0 * period) {
        return Err(Error::input(format!(
            "error: the excitation trajectory's period {} s is not more than two sample periods ({period} s)",
            f.period
        )));
    }
    let duration = opts.duration.unwrap_or(f.period);
    if !(duration.is_finite() && duration >= period && duration <= 600.0) {
        return Err(Error::input(format!(
            "error: --duration: expected a length in [{period}, 600] s, got {duration}"
        )));
    }
    Ok(duration)
}

/// Runs the excitation experiment of `opts` on the model at `path` (the plant: the file of
/// `opts.plant`, else the model).
pub fn run(path: &Path, opts: &ExciteOptions) -> Result<ExciteRun, Error> {
    let (a, _) = experiment::load(path, None)?;
    let true_plant = load_plant(&a, opts.plant.as_deref())?;
    run_on(path, &a, true_plant.as_ref(), opts)
}

/// [`run`] with the model loaded (`experiment::load`) and the plant given (`None`: the
/// model; a plant must have the model's joints), e.g. a model changed in code.
pub fn run_on(
    path: &Path,
    a: &Analysis,
    plant: Option<&Analysis>,
    opts: &ExciteOptions,
) -> Result<ExciteRun, Error> {
    let n = a.model.dof();
    let period = a
        .model
        .controller
        .as_ref()
        .map(|c| c.sample_period)
        .ok_or_else(|| Error::input("error: the model has no controller section"))?;
    let duration = check_options(path, n, period, opts)?;
    if plant.is_some_and(|p| p.model.dof() != n) {
        return Err(Error::input(
            "error: the plant's joints are not the model's",
        ));
    }
    let plant = plant.unwrap_or(a);
    let work = WorkDir::new(opts.keep.as_deref(), "excite")?;
    let built = fw::build(a, &opts.trajectory, work.path())?;
    budget::check_memory(path, built.firmware.flash_bytes, built.firmware.ram_bytes)?;
    let limits = a.model.effort_limits_or(f64::INFINITY);
    let limits = limits.iter().any(|l| l.is_finite()).then_some(limits);
    let config = LoopConfig {
        period,
        step: PLANT_STEP,
        ticks: (duration / period).round() as usize,
        encoder_bits: opts.encoder_bits,
        torque_limits: limits.clone(),
    };
    let [q0, _, _] = reference(&opts.trajectory, 0.0);
    check_tick(path, &built, plant, &q0, &config)?;
    let extras = Extras {
        report: Some((built.report_address, 5 * n)),
        torque_noise: opts.torque_noise,
    };
    let hil = sim::run_in_loop_with(&built.firmware, plant, &q0, &config, &extras)?;
    let mut failed = Vec::new();
    if let Some(d) = &hil.diverged {
        failed.push(d.clone());
    }
    if hil.deadline_misses > 0 {
        failed.push(format!(
            "{} deadline misses (ticks whose torques were not out before the next tick)",
            hil.deadline_misses
        ));
    }
    Ok(ExciteRun {
        model: path.display().to_string(),
        plant: opts.plant.clone(),
        options: opts.clone(),
        period,
        gains: fw::tracking_gains(period),
        samples: samples(&hil, period, n),
        flash_bytes: built.firmware.flash_bytes,
        ram_bytes: built.firmware.ram_bytes,
        torque_limits: limits,
        hil,
        failed,
    })
}

/// The budget check of a short run from `q0`, as the other experiments check theirs.
fn check_tick(
    path: &Path,
    built: &ExciteFirmware,
    plant: &Analysis,
    q0: &[f64],
    config: &LoopConfig,
) -> Result<(), Error> {
    let mut short = config.clone();
    short.ticks = budget::CALIBRATION_TICKS;
    let run = sim::run_in_loop(&built.firmware, plant, q0, &short)?;
    let control = run.control_cycles.iter().copied().max().unwrap_or(0);
    budget::check_tick(path, config.period, budget::measured_tick(&run), control)
}

/// The log's samples from the run's reports (one per tick that put out torques).
fn samples(hil: &HilRun, period: f64, n: usize) -> Vec<Sample> {
    hil.reports
        .iter()
        .filter(|r| r.tick < hil.trajectory.q.len())
        .map(|r| {
            let v = &r.values;
            Sample {
                t: r.tick as f64 * period,
                q: v[..n].to_vec(),
                tau: v[n..2 * n].to_vec(),
                q_ref: v[2 * n..3 * n].to_vec(),
                qd_ref: v[3 * n..4 * n].to_vec(),
                qdd_ref: v[4 * n..5 * n].to_vec(),
                q_true: hil.trajectory.q[r.tick].clone(),
                t_tau: r.out,
            }
        })
        .collect()
}
