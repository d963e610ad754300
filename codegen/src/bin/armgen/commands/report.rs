//! `armgen report`: the report of any model (derivation, LQR, experiments, tuning, firmware
//! in the loop) computed by the library and written into a directory as report.md and SVG
//! plots; the paper's verdict and errata for the paper's arm, recognised by its errata file
//! (MODEL.errata.md beside the model, or the built-in paper's arm).

use std::path::{Path, PathBuf};
use std::time::Instant;

use arm_codegen::analyze;
use arm_codegen::model::Model;
use arm_codegen::report::paper::{self, ReportSettings};

use crate::common::{errata_path, load, note, output_error, Failure, Outcome};
use crate::hil;

/// The paper's arm, built in so that `armgen report` works from any directory.
const PAPER_MODEL: &str = include_str!("../../../../../models/sofyan3dof.ron");
const PAPER_ERRATA: &str = include_str!("../../../../../models/sofyan3dof.errata.md");
const PAPER_SPEC: &str = include_str!("../../../../../models/specs/sofyan3dof_waypoints.ron");
/// Where the built-in files come from, as the report names them.
const PAPER_MODEL_PATH: &str = "models/sofyan3dof.ron";
const PAPER_SPEC_PATH: &str = "models/specs/sofyan3dof_waypoints.ron";

/// The main job: derivation, LQR, experiments and plots into DIR/report.md and SVGs, for any
/// model (sections whose input is missing say so).
#[derive(clap::Args)]
pub struct Args {
    /// The model file (default: the paper's arm, built in).
    model: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
    /// Tune a weight set to this spec and show it beside the model's (default for the
    /// built-in paper's arm: models/specs/sofyan3dof_waypoints.ron).
    #[arg(long)]
    spec: Option<PathBuf>,
}

/// Computes the report, writes its files (all or none) and lists their paths on stdout.
pub fn exec(args: Args) -> Outcome {
    let start = Instant::now();
    let out = &args.out;
    if out.exists() && !out.is_dir() {
        return Err(Failure::input(format!(
            "error: --out {}: is a file; the report is a directory of files",
            out.display()
        )));
    }
    let (m, errata) = model_and_errata(args.model.as_deref())?;
    let defaults = ReportSettings::for_model(&m, errata.is_some());
    let bar = progress_bar(args.quiet);
    bar.set_message("deriving");
    let a = analyze(m);
    let mut progress = |step: &str| bar.set_message(step.to_string());
    let spec = spec_text(args.spec.as_deref(), args.model.is_none())?;
    progress("firmware in the loop");
    let settings = ReportSettings {
        spec,
        firmware: hil::report_section(args.model.as_deref(), PAPER_MODEL),
        ..defaults
    };
    let files = paper::report(&a, errata.as_deref(), &settings, &mut progress)
        .map_err(|e| Failure::input(format!("error: {}: report: {e}", a.model.source)))?;
    bar.finish_and_clear();
    std::fs::create_dir_all(out).map_err(|e| output_error(out, &e))?;
    let paths: Vec<PathBuf> = files.iter().map(|(name, _)| out.join(name)).collect();
    let set: Vec<(&Path, &str)> = paths
        .iter()
        .zip(&files)
        .map(|(p, (_, text))| (p.as_path(), text.as_str()))
        .collect();
    arm_codegen::write_all_or_nothing(&set).map_err(|(p, e)| output_error(&p, &e))?;
    if !args.quiet {
        note(&format!(
            "report written in {:.1} s\n",
            start.elapsed().as_secs_f64()
        ));
    }
    Ok(paths.iter().map(|p| format!("{}\n", p.display())).collect())
}

/// The model and its errata (MODEL.errata.md beside it, if any), or the built-in paper's arm
/// with its errata.
fn model_and_errata(path: Option<&Path>) -> Result<(Model, Option<String>), Failure> {
    Ok(match path {
        Some(path) => {
            let m = load(path)?;
            (m, std::fs::read_to_string(errata_path(path)).ok())
        }
        None => (
            Model::parse(PAPER_MODEL, PAPER_MODEL_PATH)
                .map_err(|e| Failure::internal(e.to_string()))?,
            Some(PAPER_ERRATA.to_string()),
        ),
    })
}

/// The tuning spec (its name and text): `--spec`, or for the built-in paper's arm its
/// built-in spec; none for another model without `--spec`.
fn spec_text(spec: Option<&Path>, builtin: bool) -> Result<Option<(String, String)>, Failure> {
    match spec {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                Failure::input(format!("error: --spec {}: cannot read: {e}", p.display()))
            })?;
            Ok(Some((p.display().to_string(), text)))
        }
        None if builtin => Ok(Some((PAPER_SPEC_PATH.to_string(), PAPER_SPEC.to_string()))),
        None => Ok(None),
    }
}

/// A spinner with the elapsed time and the current step on stderr (hidden with `--quiet`).
fn progress_bar(quiet: bool) -> indicatif::ProgressBar {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new_spinner()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .expect("a valid template"),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}
