//! `armgen identify`: the base parameters fitted to a logged motion (weighted least squares,
//! with each estimate's σ), a physically consistent set of standard parameters closest to the
//! model's, the residual torques on the log and on a held-out one, and `--out` a model file
//! with the identified values for the next `report`, `lqr`, `eval` or header.

use std::path::{Path, PathBuf};

use arm_codegen::identify::model::{values, Setup};
use arm_codegen::identify::rewrite::rewrite;
use arm_codegen::identify::{
    consistent_fit, fit, is_physically_consistent, samples, Consistent, ConsistentOptions,
    Derivatives, Fit, Log,
};
use arm_codegen::model::Model;
use serde::Serialize;

use crate::common::{json_line, load, note, output_error, Failure, Outcome};

/// Fit the model's parameters to a log.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// The log: CSV with a header row naming `t`, `q1`…`qn` (or the joints' names),
    /// optionally `qd…` and `qdd…`, and `tau1`…`taun`; SI units.
    #[arg(long)]
    data: PathBuf,
    /// A held-out log: the residual torques of the fit on it.
    #[arg(long)]
    validate: Option<PathBuf>,
    /// Write a model file with the physically consistent parameters (a RON model; for a
    /// URDF, the RON that `armgen import` would write).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Low-pass cutoff (Hz) of the zero-phase filter before differentiating q (default: the
    /// sample rate / 50).
    #[arg(long)]
    cutoff: Option<f64>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// One base parameter in `--json`.
#[derive(Serialize)]
struct BaseJson {
    name: String,
    expression: String,
    value: f64,
    sigma: f64,
    prior: f64,
    consistent: f64,
}

/// `--json`.
#[derive(Serialize)]
struct IdentifyJson {
    base_parameters: Vec<BaseJson>,
    consistent_fit_rms: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    consistent_validation_rms: Option<Vec<f64>>,
    filter: Option<String>,
    fit_rms: Vec<f64>,
    physically_consistent: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    validation_rms: Option<Vec<f64>>,
}

fn input(e: impl std::fmt::Display) -> Failure {
    let text = e.to_string();
    Failure::input(if text.starts_with("error:") {
        text
    } else {
        format!("error: {text}")
    })
}

/// Fits, prints, and writes `--out`.
pub fn exec(args: Args) -> Outcome {
    let model = load(&args.model)?;
    let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let derivatives = Derivatives {
        cutoff: args.cutoff,
    };
    let log = Log::read(&args.data, &names).map_err(input)?;
    // The held-out log is read before anything is fitted: a bad one fails fast.
    let held = match &args.validate {
        Some(p) => Some(Log::read(p, &names).map_err(input)?),
        None => None,
    };
    let (data, filter) = samples(&log, derivatives).map_err(input)?;
    let setup = Setup::new(model);
    let fitted = fit(&setup.regressor, &setup.parameters, &data).map_err(input)?;
    let consistent = consistent_fit(&fitted, &setup.parameters, &ConsistentOptions::default());
    let held = match &held {
        Some(h) => Some(samples(h, derivatives).map_err(input)?.0),
        None => None,
    };
    let validation = held.as_ref().map(|h| fitted.validate(&setup.regressor, h));
    let consistent_validation = held
        .as_ref()
        .map(|h| arm_codegen::identify::fit::residual_rms(&setup.regressor, &consistent.beta, h));
    if let Some(out) = &args.out {
        write_model(
            &args.model,
            &setup,
            (&consistent, &fitted.sigma),
            out,
            &args.data,
        )?;
    }
    let report = Report {
        setup: &setup,
        fitted: &fitted,
        consistent: &consistent,
        validation,
        consistent_validation,
        filter: filter.map(|f| f.to_string()),
    };
    if args.json {
        json_line(&report.json())
    } else {
        Ok(report.text())
    }
}

/// Everything `identify` prints.
struct Report<'a> {
    setup: &'a Setup,
    fitted: &'a Fit,
    consistent: &'a Consistent,
    validation: Option<Vec<f64>>,
    consistent_validation: Option<Vec<f64>>,
    filter: Option<String>,
}

impl Report<'_> {
    fn json(&self) -> IdentifyJson {
        let p = &self.setup.parameters;
        let prior = p.base_values(&p.prior);
        IdentifyJson {
            base_parameters: (0..p.base_count())
                .map(|k| BaseJson {
                    name: p.base_name(k),
                    expression: self.setup.base.expression(k),
                    value: self.fitted.beta[k],
                    sigma: self.fitted.sigma[k],
                    prior: prior[k],
                    consistent: self.consistent.beta[k],
                })
                .collect(),
            consistent_fit_rms: self.consistent.fit_rms.clone(),
            consistent_validation_rms: self.consistent_validation.clone(),
            filter: self.filter.clone(),
            fit_rms: self.fitted.fit_rms.clone(),
            physically_consistent: is_physically_consistent(&self.consistent.pi),
            validation_rms: self.validation.clone(),
        }
    }

    fn text(&self) -> String {
        let p = &self.setup.parameters;
        let prior = p.base_values(&p.prior);
        let mut out = String::new();
        if let Some(f) = &self.filter {
            out += &format!("{f}\n");
        }
        out += &format!(
            "{} base parameters (weighted least squares; σ from the residuals), cond {:.3e}:\n",
            p.base_count(),
            self.fitted.condition
        );
        out += &format!(
            "{:<18}{:>14}{:>12}{:>14}{:>14}  expression\n",
            "parameter", "estimate", "σ", "model", "consistent"
        );
        for k in 0..p.base_count() {
            out += &format!(
                "{:<18}{:>14.6e}{:>12.2e}{:>14.6e}{:>14.6e}  {}\n",
                p.base_name(k),
                self.fitted.beta[k],
                self.fitted.sigma[k],
                prior[k],
                self.consistent.beta[k],
                self.setup.base.expression(k)
            );
        }
        let rms = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.4e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        out += &format!("fit RMS per joint (N·m): {}\n", rms(&self.fitted.fit_rms));
        out += &format!(
            "physically consistent fit: RMS {} ({}, {} iterations)\n",
            rms(&self.consistent.fit_rms),
            if is_physically_consistent(&self.consistent.pi) {
                "every pseudo-inertia positive semi-definite"
            } else {
                "NOT consistent"
            },
            self.consistent.iterations
        );
        if let (Some(v), Some(c)) = (&self.validation, &self.consistent_validation) {
            out += &format!(
                "held-out RMS per joint (N·m): {}; consistent fit {}\n",
                rms(v),
                rms(c)
            );
        }
        out
    }
}

/// The model file's text with the consistent parameters written in, checked to load back.
fn write_model(
    source: &Path,
    setup: &Setup,
    (consistent, sigma): (&Consistent, &[f64]),
    out: &Path,
    data: &Path,
) -> Result<(), Failure> {
    let text = if source.extension().is_some_and(|x| x == "urdf") {
        let text = std::fs::read_to_string(source).map_err(input)?;
        let options = arm_codegen::model::urdf::ImportOptions::default();
        arm_codegen::model::urdf::import(&text, &source.display().to_string(), &options)
            .map_err(input)?
            .to_ron()
    } else {
        std::fs::read_to_string(source).map_err(input)?
    };
    let file = data
        .file_name()
        .map_or(String::new(), |f| f.to_string_lossy().into_owned());
    let note_text =
        format!("identified from {file} by armgen identify (physically consistent fit)");
    let (mut links, mut joints) = values(&setup.lowered.model, &consistent.pi, "identified");
    // The σ of each standard parameter that is a base parameter by itself (a grouped one has
    // no σ of its own: only its group's combination is identifiable).
    use arm_codegen::identify::{PER_JOINT, STANDARD_SUFFIXES};
    // σ per standard parameter that is a base parameter by itself (ascending, as the kept
    // columns are).
    let own: Vec<(usize, f64)> = (setup.base.combinations.iter().zip(sigma))
        .filter(|(c, _)| c.len() == 1)
        .map(|(c, &s)| (c[0].0, s))
        .collect();
    // "; σ mx 3.9e-5, …" for joint j's parameters in `range` (of the PER_JOINT).
    let sigma_of = |j: usize, range: std::ops::Range<usize>| {
        let parts: Vec<String> = own
            .iter()
            .filter(|&&(i, _)| i / PER_JOINT == j && range.contains(&(i % PER_JOINT)))
            .map(|&(i, s)| format!("{} {s:.2e}", STANDARD_SUFFIXES[i % PER_JOINT]))
            .collect();
        if parts.is_empty() {
            String::new()
        } else {
            format!("; σ {}", parts.join(", "))
        }
    };
    for (j, (l, jt)) in links.iter_mut().zip(&mut joints).enumerate() {
        l.note += &sigma_of(j, 0..10);
        jt.note += &sigma_of(j, 10..PER_JOINT);
    }
    let written = rewrite(&text, &links, &joints).map_err(|e| {
        Failure::internal(format!(
            "error: {}: cannot write the identified values: {e}",
            source.display()
        ))
    })?;
    let written = format!("// Parameters {note_text}; σ: the standard deviation of a value that is a base parameter by itself.\n{written}");
    let shown = out.display().to_string();
    if let Err(e) = Model::parse(&written, &shown) {
        return Err(Failure::internal(format!(
            "error: the identified model does not load back (a bug in armgen): {e}"
        )));
    }
    arm_codegen::write_all_or_nothing(&[(out, written.as_str())])
        .map_err(|(p, e)| output_error(&p, &e))?;
    note(&format!("wrote {shown}\n"));
    Ok(())
}
