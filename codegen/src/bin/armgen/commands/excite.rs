//! `armgen excite`: an excitation trajectory for identification — a periodic Fourier series
//! per joint inside the model's limits, chosen to make the stacked base regressor well
//! conditioned (Swevers et al.) — written as CSV for firmware or a simulator to follow.

use std::path::PathBuf;

use arm_codegen::identify::model::{joint_limits, Setup};
use arm_codegen::identify::{design_excitation, write_trajectory_csv, ExciteOptions};

use crate::common::{load, note, output_error, Failure, Outcome};

/// Design an excitation trajectory and write it as CSV.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Where to write the trajectory (CSV: `#` lines with the Fourier coefficients, then
    /// t, q, q̇, q̈ over one period).
    #[arg(long)]
    out: PathBuf,
    /// The period T (s).
    #[arg(long, default_value_t = 10.0)]
    period: f64,
    /// Harmonics K per joint.
    #[arg(long, default_value_t = 5)]
    harmonics: usize,
    /// Samples per period stacked into the regressor whose condition number is minimised.
    #[arg(long, default_value_t = 100)]
    samples: usize,
    /// Regressor evaluations the search may spend.
    #[arg(long, default_value_t = 100_000)]
    budget: usize,
    /// Seed of the random start.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Rows per second of the CSV (Hz).
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Take the condition number with the regressor's columns scaled to unit norm.
    #[arg(long)]
    equilibrate: bool,
}

/// Designs the trajectory, writes it, prints the condition number.
pub fn exec(args: Args) -> Outcome {
    let model = load(&args.model)?;
    if !(args.rate.is_finite() && args.rate > 0.0) {
        return Err(Failure::input(format!(
            "error: --rate must be a positive rate (Hz), got {}",
            args.rate
        )));
    }
    let setup = Setup::new(model);
    let options = ExciteOptions {
        period: args.period,
        harmonics: args.harmonics,
        samples: args.samples,
        budget: args.budget,
        seed: args.seed,
        equilibrate: args.equilibrate,
        ..ExciteOptions::default()
    };
    let beta = setup.parameters.base_values(&setup.parameters.prior);
    let limits = joint_limits(&setup.lowered.model);
    let design = design_excitation(&setup.regressor, &beta, &limits, &options)
        .map_err(|e| Failure::input(format!("error: {}: {e}", args.model.display())))?;
    let names: Vec<String> = setup
        .lowered
        .model
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    let csv = write_trajectory_csv(&design, args.rate, Some(&names));
    arm_codegen::write_all_or_nothing(&[(args.out.as_path(), csv.as_str())])
        .map_err(|(p, e)| output_error(&p, &e))?;
    note(&format!("wrote {}\n", args.out.display()));
    Ok(format!(
        "{}\n{} base parameters; limits: {}\n",
        design.summary(),
        setup.parameters.base_count(),
        limits_text(&setup.lowered.model)
    ))
}

/// The limits the design used, as the model states them.
fn limits_text(model: &arm_codegen::model::Model) -> String {
    let stated = model.has_limits();
    if stated {
        "the model's position, velocity and effort limits (defaults where it states none: ±π, 2 rad/s; 10 rad/s² for every joint)".into()
    } else {
        "none in the model: ±π, 2 rad/s, 10 rad/s² for every joint".into()
    }
}
