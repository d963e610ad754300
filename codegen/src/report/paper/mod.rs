//! `armgen report`: the whole chain on one model — derivation, linearisation, LQR for every
//! weight set, the step and waypoint experiments — as `report.md` plus SVG plots. Any model
//! gets every section (one whose input is missing says why in one line); the paper's verdict,
//! errata and wording only the paper's arm, recognised by the errata passed in (the
//! built-in model's, or MODEL.errata.md beside a model file).
//!
//! Compute, then render: [`compute`] runs every experiment and fills one struct per section
//! (and the verdict, [`verdict`]); [`render`] writes each section's Markdown and plots from
//! those structs alone. [`runs`] holds the step and waypoint runs that the CLI and the tests
//! also call.
//!
//! The text has no timestamp and no machine-dependent numbers, so the same model gives the
//! same report.

pub mod compute;
mod format;
pub mod render;
pub mod runs;
pub mod verdict;

pub use runs::{run_steps, run_waypoints, StepResults};

use crate::Analysis;

/// The settings of the experiments, stated in the report.
#[derive(Clone, Debug)]
pub struct ReportSettings {
    /// Step test: controller period (s), RK4 step (s) and duration (s).
    pub step: (f64, f64, f64),
    /// Waypoint test: move and hold times per waypoint (s).
    pub waypoint_timing: (f64, f64),
    /// Disturbance case: payload (kg), encoder bits, torque limit (N·m) of a joint without
    /// an effort limit of its own.
    pub disturbance: (f64, u32, f64),
    /// A tuning spec (its path as shown, and its text): when given, the report tunes a weight
    /// set to it (`armgen tune`) and shows it beside the model's sets.
    pub spec: Option<(String, String)>,
    /// The firmware-in-the-loop section (markdown from `armgen-hil MODEL --report`), or why
    /// it was not run.
    pub firmware: Result<String, String>,
}

impl Default for ReportSettings {
    fn default() -> Self {
        ReportSettings {
            step: PAPER_STEP,
            waypoint_timing: (1.5, 1.5),
            disturbance: (0.05, 12, 1.5),
            spec: None,
            firmware: Err("not requested".into()),
        }
    }
}

/// The paper's step test: a controller every 0.1 ms with RK4 steps of 0.1 ms for 10 s, fine
/// enough that the discrete loop behaves as the paper's continuous one.
pub const PAPER_STEP: (f64, f64, f64) = (1e-4, 1e-4, 10.0);

/// The longest RK4 step of the step test on an arm that is not the paper's (s).
pub const PLANT_STEP: f64 = 1e-3;

impl ReportSettings {
    /// The settings for `model`: the paper's arm (`paper`: recognised by its errata) keeps the
    /// paper's step test ([`PAPER_STEP`]); any other arm runs it as its firmware would run the
    /// controller, every `sample_period` of its controller section, with RK4 steps of at most
    /// [`PLANT_STEP`] (a whole number of them per period), for the same 10 s.
    pub fn for_model(model: &crate::model::Model, paper: bool) -> Self {
        let mut settings = ReportSettings::default();
        if let (false, Some(c)) = (paper, model.controller.as_ref()) {
            let period = c.sample_period;
            let substeps = (period / PLANT_STEP).ceil().max(1.0);
            settings.step = (period, period / substeps, PAPER_STEP.2);
        }
        settings
    }
}

/// Where a weight set comes from: a short class read from the model file's comment above it,
/// and the comment itself.
pub fn source_label(w: &crate::model::NamedWeights) -> String {
    let c = w.source.to_lowercase();
    let class = if c.contains("armgen tune") {
        "tuned by `armgen tune`"
    } else if c.contains("ours") || c.contains("armgen") {
        "armgen's own, not the paper's"
    } else if c.contains("unreadable") || c.contains("damaged") || c.contains("reading") {
        "the paper's, as read from damaged text"
    } else if c.is_empty() {
        "not stated in the model file"
    } else {
        "the source the model file names"
    };
    if w.source.is_empty() {
        format!("source: {class}")
    } else {
        format!("source: {class} (model file: “{}”)", w.source)
    }
}

/// A change within this share of the value counts as no change (Table 2's claims).
pub const CLAIM_BAND: f64 = 0.01;

/// Writes the report. `errata` is the paper's errata text (Markdown), when the model has one.
/// Returns the files: `report.md` and the SVG plots.
pub fn report(
    a: &Analysis,
    errata: Option<&str>,
    settings: &ReportSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<(String, String)>, String> {
    let report = compute::Report::compute(a, errata, settings, progress)?;
    render::render(a, &report)
}
