//! `armgen tune`: diagonal Q and R searched to meet a spec (judged by the nonlinear step and
//! waypoint experiments), the result table and trade-off, and optionally a copy of the model
//! with the new weight set and the trade-off plot.

use std::path::{Path, PathBuf};
use std::time::Instant;

use arm_codegen::analyze;
use arm_codegen::control::tune::{self, Measured, Plan, Tuned};
use arm_codegen::model::{Model, NamedWeights};
use serde::Serialize;

use crate::common::{
    distinct_outputs, json_line, load, note, output_error, weight_set, Failure, Outcome,
};

/// Search diagonal Q and R that meet a spec, judged by the nonlinear step and waypoint
/// experiments (see README, Tuning).
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf); it needs a controller section.
    model: PathBuf,
    /// The spec (RON): rise/settling time, overshoot, peak torque bounds, waypoint error.
    #[arg(long)]
    spec: PathBuf,
    /// Start from this weight set instead of Bryson's rule.
    #[arg(long)]
    from: Option<String>,
    /// Name of the new weight set (default `tuned`).
    #[arg(long, default_value = "tuned")]
    name: String,
    /// Write a copy of the model (a RON file) with the new weight set added, comments kept.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the trade-off plot (rise time against peak torque as R is scaled) as SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Tunes, prints the result (JSON or text) and writes the plot and the model's copy; a spec
/// that cannot be met is bad input, with the result table in the message.
pub fn exec(args: Args) -> Outcome {
    let outputs: Vec<(&str, &Path)> = [("plot", &args.plot), ("out", &args.out)]
        .into_iter()
        .filter_map(|(flag, p)| Some((flag, p.as_deref()?)))
        .collect();
    distinct_outputs(&outputs)?;
    let model = load(&args.model)?;
    let plan = load_plan(&args.spec, &model)?;
    let start = start_weights(&model, &args)?;
    let a = analyze(model);
    let started = Instant::now();
    let mut progress = |line: &str| note(&format!("tune: {line}\n"));
    let result = tune::tune(&a, &plan, start.as_ref(), &args.name, &mut progress)
        .map_err(|e| Failure::input(format!("error: --from: {e}")))?;
    note(&format!(
        "tune: {} evaluations ({} simulated, {} runs) in {:.1} s\n",
        result.evaluations,
        result.simulated,
        result.runs,
        started.elapsed().as_secs_f64()
    ));
    let started = Instant::now();
    let rows = tune::tradeoff(&a, &plan, &result.best.weights);
    note(&format!(
        "tune: the trade-off ({} step tests) in {:.1} s\n",
        rows.len(),
        started.elapsed().as_secs_f64()
    ));
    if let Some(plot) = &args.plot {
        let svg = arm_codegen::report::plots::tradeoff_plot(&rows, &args.name)
            .map_err(|e| Failure::internal(format!("error: the trade-off plot: {e}")))?;
        arm_codegen::write_if_changed(plot, &svg).map_err(|e| output_error(plot, &e))?;
        note(&format!("wrote {}\n", plot.display()));
    }
    let text = result_text(&result, &args) + &tradeoff_text(&rows, &args.name);
    if !result.best.met() {
        return Err(not_met(&result, &args.spec, &text));
    }
    if let Some(out) = &args.out {
        write_copy(&result.best.weights, &args, out)?;
    }
    if args.json {
        json_line(&result_json(&result, &args.name))
    } else {
        Ok(text)
    }
}

/// The spec file, read and checked against the model.
fn load_plan(spec_path: &Path, model: &Model) -> Result<Plan, Failure> {
    let spec_text = std::fs::read_to_string(spec_path).map_err(|e| {
        Failure::input(format!(
            "error: {}: cannot read the spec: {e}",
            spec_path.display()
        ))
    })?;
    tune::load_spec(&spec_text, &spec_path.display().to_string(), model)
        .map_err(|e| Failure::input(e.to_string()))
}

/// The `--from` weight set (None: Bryson's rule); a `--name` the model already has is
/// refused when a copy is to be written.
fn start_weights(model: &Model, args: &Args) -> Result<Option<NamedWeights>, Failure> {
    let ctl = model
        .controller
        .as_ref()
        .expect("the plan checked the controller");
    let start = match &args.from {
        None => None,
        Some(n) => Some(weight_set(model, Some(n), ctl.default_weights)?.clone()),
    };
    if ctl.weights.iter().any(|w| w.name == args.name) && args.out.is_some() {
        return Err(Failure::input(format!(
            "error: --name: the model already has a weight set `{}`; choose another name",
            args.name
        )));
    }
    Ok(start)
}

/// The diagonal of a square matrix.
fn diagonal(m: &[Vec<f64>]) -> Vec<f64> {
    (0..m.len()).map(|i| m[i][i]).collect()
}

/// The weights found and each item of the spec, at the start and tuned.
fn result_text(result: &Tuned, args: &Args) -> String {
    let best = &result.best;
    let diag = |m: &[Vec<f64>]| {
        diagonal(m)
            .iter()
            .map(|v| format!("{v:.4e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut text = format!(
        "weight set `{}` ({} evaluations; start: {}):\n  Q = diag({})\n  R = diag({})\n",
        args.name,
        result.evaluations,
        args.from
            .as_ref()
            .map_or("Bryson's rule".to_string(), |f| format!("`{f}`")),
        diag(&best.weights.q),
        diag(&best.weights.r),
    );
    text += &format!(
        "{:<34} {:>10} {:>10} {:>10}  result\n",
        "item", "limit", "start", "tuned"
    );
    for (m, s) in best.measured.iter().zip(&result.start.measured) {
        text += &format!(
            "{:<34} {:>10.4} {:>10} {:>10}  {}\n",
            m.item.label,
            m.item.limit,
            tune::value_text(s.value),
            tune::value_text(m.value),
            if m.met() { "met" } else { "NOT MET" }
        );
    }
    text
}

/// The trade-off table of the set `name` as R is scaled.
fn tradeoff_text(rows: &[tune::TradeoffRow], name: &str) -> String {
    format!(
        "\ntrade-off of `{name}`: R scaled by ρ (each joint steps in its own run)\n{}",
        tune::tradeoff_table(rows)
    )
}

/// `--json`. Keys in alphabetical order (as the output always had them).
#[derive(Serialize)]
struct ResultJson<'a> {
    evaluations: usize,
    items: Vec<ItemJson<'a>>,
    met: bool,
    name: &'a str,
    q_diagonal: Vec<f64>,
    r_diagonal: Vec<f64>,
}

/// One item of the spec; `measured` is left out when the run never reached it.
#[derive(Serialize)]
struct ItemJson<'a> {
    item: &'a str,
    limit: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    measured: Option<f64>,
    met: bool,
}

fn result_json<'a>(result: &'a Tuned, name: &'a str) -> ResultJson<'a> {
    let best = &result.best;
    ResultJson {
        evaluations: result.evaluations,
        items: best
            .measured
            .iter()
            .map(|m| ItemJson {
                item: &m.item.label,
                limit: m.item.limit,
                measured: m.value,
                met: m.met(),
            })
            .collect(),
        met: best.met(),
        name,
        q_diagonal: diagonal(&best.weights.q),
        r_diagonal: diagonal(&best.weights.r),
    }
}

/// The failure of a spec that diagonal weights cannot meet: the items missed, those they
/// conflict with, and the result table.
fn not_met(result: &Tuned, spec_path: &Path, text: &str) -> Failure {
    let (missed, tight) = tune::conflict(&result.best);
    let list = |v: &[&Measured]| {
        v.iter()
            .map(|m| {
                format!(
                    "{} = {} (≤ {})",
                    m.item.label,
                    tune::value_text(m.value),
                    m.item.limit
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let mut message = format!(
        "error: {}: the spec cannot be met by diagonal weights (best trade-off found after {} evaluations): not met: {}",
        spec_path.display(),
        result.evaluations,
        list(&missed)
    );
    if !tight.is_empty() {
        message += &format!(
            "; they conflict with the items held at their bound: {}",
            list(&tight)
        );
    }
    message += &format!("\n{text}");
    Failure::input(message)
}

/// `--out`: the model file's text with the new weight set added (comments kept), checked to
/// load with the set before it is written.
fn write_copy(weights: &NamedWeights, args: &Args, out: &Path) -> Result<(), Failure> {
    let model_path = &args.model;
    let original = std::fs::read_to_string(model_path).map_err(|e| {
        Failure::input(format!("error: {}: cannot read: {e}", model_path.display()))
    })?;
    let comment = format!(
        "Tuned by `armgen tune --spec {}` (armgen's own, not the paper's): every item of the spec met",
        args.spec.display()
    );
    let with = tune::add_weight_set(&original, weights, &comment)
        .map_err(|e| Failure::input(format!("error: {}: {e}", model_path.display())))?;
    // The copy must load, with the new set.
    let check = Model::parse(&with, &out.display().to_string())
        .map_err(|e| Failure::internal(format!("error: the tuned copy does not load: {e}")))?;
    if !check
        .controller
        .is_some_and(|c| c.weights.iter().any(|w| w.name == args.name))
    {
        return Err(Failure::internal(
            "error: the tuned copy lost its weight set".to_string(),
        ));
    }
    arm_codegen::write_if_changed(out, &with).map_err(|e| output_error(out, &e))?;
    note(&format!(
        "wrote {} with weight set `{}`\n",
        out.display(),
        args.name
    ));
    Ok(())
}
