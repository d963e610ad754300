//! `armgen simulate --experiment excitation`: the arm follows an excitation trajectory (from
//! `armgen excite`) in simulation, under computed torque on the model, while the plant is
//! the arm as it really is (a payload, link masses off by stated factors), with encoders and
//! actuation noise; the log is what `armgen identify` reads.

use std::path::{Path, PathBuf};

use arm_codegen::control::simulate::{with_link_errors, with_payload};
use arm_codegen::identify::experiment::{self, Conditions};
use arm_codegen::identify::Fourier;
use arm_codegen::model::Model;
use arm_codegen::program::Lowered;

use crate::common::{note, output_error, Failure, Outcome};

/// The excitation experiment's flags.
#[derive(clap::Args)]
pub struct ExcitationArgs {
    /// Excitation only: the trajectory to follow (a CSV of `armgen excite`).
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Excitation only: where to write the log (CSV: t, q1…, tau1…, then q_true1…).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Excitation only: length of the log (s; default one period of the trajectory).
    #[arg(long)]
    duration: Option<f64>,
    /// Excitation only: sample period of the log and the controller (s; default the
    /// controller section's `sample_period`, else 1 ms).
    #[arg(long)]
    period: Option<f64>,
    /// Excitation only: the true arm carries this point payload at the tool (kg).
    #[arg(long, default_value_t = 0.0)]
    payload: f64,
    /// Excitation only: the true arm's moving links have their mass and inertia scaled by
    /// these factors, one per joint, comma-separated (e.g. 1.2,0.8,1.2).
    #[arg(long, value_delimiter = ',', action = clap::ArgAction::Set)]
    mass_scale: Option<Vec<f64>>,
    /// Excitation only: the true arm's rotor inertia reflected to each joint (kg·m² or kg),
    /// comma-separated, added to the model's (a point-mass arm pointing straight up has a
    /// singular M without it).
    #[arg(long, value_delimiter = ',', action = clap::ArgAction::Set)]
    armature: Option<Vec<f64>>,
    /// Excitation only: encoder resolution (bits per revolution).
    #[arg(long)]
    encoder_bits: Option<u32>,
    /// Excitation only: σ of the actuation noise (N·m).
    #[arg(long, default_value_t = 0.0)]
    torque_noise: f64,
    /// Excitation only: seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// A bad flag, exit 2.
fn bad(message: String) -> Failure {
    Failure::input(format!("error: {message}"))
}

/// The true arm: `model` with its moving links scaled, armature added and the payload added
/// (every value checked first).
pub fn true_arm(
    model: &Model,
    payload: f64,
    scale: Option<&[f64]>,
    armature: Option<&[f64]>,
) -> Result<Model, Failure> {
    let n = model.dof();
    let per_joint = |flag: &str, v: Option<&[f64]>, default: f64| -> Result<Vec<f64>, Failure> {
        let v = v.map_or_else(|| vec![default; n], <[f64]>::to_vec);
        if v.len() != n {
            return Err(bad(format!("{flag} has {} values for {n} joints", v.len())));
        }
        match v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
            Some(j) => Err(bad(format!(
                "{flag}: value {} must be ≥ 0, got {}",
                j + 1,
                v[j]
            ))),
            None => Ok(v),
        }
    };
    let scale = per_joint("--mass-scale", scale, 1.0)?;
    let armature = per_joint("--armature", armature, 0.0)?;
    if !(payload.is_finite() && payload >= 0.0) {
        return Err(bad(format!(
            "--payload must be a mass ≥ 0 (kg), got {payload}"
        )));
    }
    Ok(with_payload(
        &with_link_errors(model, &scale, &armature),
        payload,
    ))
}

/// Reads the trajectory's coefficients from its comment lines.
fn read_trajectory(path: &Path, dof: usize) -> Result<Fourier, Failure> {
    let text =
        std::fs::read_to_string(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let f =
        Fourier::from_csv_comments(&text).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    if f.q0.len() != dof {
        return Err(bad(format!(
            "{}: a trajectory of {} joints for a model of {dof}",
            path.display(),
            f.q0.len()
        )));
    }
    Ok(f)
}

/// Runs the experiment and writes the log.
pub fn exec(model: Model, args: &ExcitationArgs) -> Outcome {
    let (Some(trajectory), Some(log)) = (&args.trajectory, &args.log) else {
        return Err(bad("the excitation experiment needs --trajectory TRAJ.csv (from `armgen excite`) and --log LOG.csv".into()));
    };
    let f = read_trajectory(trajectory, model.dof())?;
    let plant = true_arm(
        &model,
        args.payload,
        args.mass_scale.as_deref(),
        args.armature.as_deref(),
    )?;
    let default = model.controller.as_ref().map_or(1e-3, |c| c.sample_period);
    let period = args.period.unwrap_or(default);
    let duration = args.duration.unwrap_or(f.period);
    for (flag, v) in [("--period", period), ("--duration", duration)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!("{flag} must be a positive time (s), got {v}")));
        }
    }
    let conditions = Conditions {
        duration,
        period,
        encoder_bits: args.encoder_bits,
        torque_noise: args.torque_noise,
        seed: args.seed,
    };
    let (nominal, plant) = (Lowered::new(model), Lowered::new(plant));
    let run = experiment::run(&nominal, &plant, &f, &conditions).map_err(bad)?;
    let comment = format!(
        "armgen simulate --experiment excitation: {} s at {} s, payload {} kg, mass scale {:?}, armature {:?}, encoders {:?} bits, actuation noise σ {} N·m (seed {})",
        duration, period, args.payload, args.mass_scale, args.armature, args.encoder_bits, args.torque_noise, args.seed
    );
    let csv = experiment::to_csv(&run, &comment);
    arm_codegen::write_all_or_nothing(&[(log.as_path(), csv.as_str())])
        .map_err(|(p, e)| output_error(&p, &e))?;
    note(&format!("wrote {}\n", log.display()));
    let worst = run
        .q
        .iter()
        .zip(&run.t)
        .map(|(q, &t)| {
            let r = f.state(t).q;
            q.iter()
                .zip(&r)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let mut out = format!(
        "{} samples over {duration} s; largest tracking error {worst:.4} rad\n",
        run.t.len()
    );
    for line in run.notes.lines(&plant.model, "excitation") {
        out += &format!("{line}\n");
    }
    Ok(out)
}
