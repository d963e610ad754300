//! `armgen stats`: operation counts per function, the derivation forms compared, and how
//! long derivation took (the one command that reads the clock; its times are not part of
//! any generated output).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use arm_codegen::emit::counts_in_order;
use arm_codegen::mechanics::Form;
use arm_codegen::program::{FormChoiceRecord, OpCounts, DIV_COST, TRIG_COST};
use arm_codegen::{analyze, Analysis};
use serde::Serialize;

use crate::common::{json_line, Outcome};
use crate::flags::FormArg;

/// Operation counts per function, and how long derivation took.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    form: FormArg,
}

/// How long the two steps took.
struct Timing {
    /// The derivation alone.
    derived: Duration,
    /// `analyze`: derivation again, lowering, and the baked-in controller's design.
    analyzed: Duration,
}

/// Times the derivation and the whole analysis, then prints the counts.
pub fn exec(args: Args) -> Outcome {
    let m = args.form.load(&args.model)?;
    let start = Instant::now();
    let derivation = arm_codegen::mechanics::derive_with(&m, m.derivation.into());
    let derived = start.elapsed();
    drop(derivation);
    let start = Instant::now();
    let mut analysis = analyze(m);
    let timing = Timing {
        derived,
        analyzed: start.elapsed(),
    };
    // The identification functions are listed too (emitted on request only).
    let base = analysis.add_identification();
    if args.json {
        let mut json = stats_json(&analysis, &timing);
        json.base_parameters = base.kept.len();
        json_line(&json)
    } else {
        Ok(stats_text(&analysis, &timing)
            + &format!(
                "\n{} base parameters (of {} standard ones; `armgen derive` lists them); regressor and base_regressor are emitted with `armgen emit --identification`\n",
                base.kept.len(),
                base.standard_names.len()
            ))
    }
}

/// `--json`. Keys in alphabetical order, as the output always had them.
#[derive(Serialize)]
struct StatsJson<'a> {
    analyze_seconds: f64,
    base_parameters: usize,
    derive_seconds: f64,
    expression_nodes: usize,
    forms: BTreeMap<&'a str, FormsJson<'a>>,
    functions: BTreeMap<&'a str, CountsJson>,
    lagrangian_monomials: usize,
    /// Only when the Lagrangian expansion stopped (no `null` in the output).
    #[serde(skip_serializing_if = "Option::is_none")]
    lagrangian_stopped: Option<&'a str>,
    model: &'a str,
}

/// One function's operation counts.
#[derive(Serialize)]
struct CountsJson {
    adds: usize,
    divs: usize,
    muls: usize,
    negs: usize,
    other_calls: usize,
    sqrt: usize,
    total: usize,
    trig: usize,
}

impl From<&OpCounts> for CountsJson {
    fn from(c: &OpCounts) -> Self {
        CountsJson {
            adds: c.adds,
            divs: c.divs,
            muls: c.muls,
            negs: c.negs,
            other_calls: c.other_calls,
            sqrt: c.sqrts,
            total: c.total(),
            trig: c.trig,
        }
    }
}

/// One function's derivation forms: each form's total, the one emitted, the variants.
#[derive(Serialize)]
struct FormsJson<'a> {
    chosen: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    lagrangian: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    recursive: Option<usize>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    variants: Vec<VariantJson<'a>>,
}

/// One way a form computes a function.
#[derive(Serialize)]
struct VariantJson<'a> {
    form: &'a str,
    total: usize,
    variant: &'a str,
}

impl<'a> From<&'a FormChoiceRecord> for FormsJson<'a> {
    fn from(c: &'a FormChoiceRecord) -> Self {
        let mut forms = FormsJson {
            chosen: c.chosen.name(),
            lagrangian: None,
            recursive: None,
            variants: c
                .variants
                .iter()
                .map(|(form, label, counts)| VariantJson {
                    form: form.name(),
                    total: counts.total(),
                    variant: label,
                })
                .collect(),
        };
        for (form, counts) in &c.candidates {
            let slot = match form {
                Form::Lagrangian => &mut forms.lagrangian,
                Form::Recursive => &mut forms.recursive,
            };
            *slot = Some(counts.total());
        }
        forms
    }
}

fn stats_json<'a>(a: &'a Analysis, timing: &Timing) -> StatsJson<'a> {
    let derivation = &a.derivation;
    StatsJson {
        analyze_seconds: timing.analyzed.as_secs_f64(),
        base_parameters: 0,
        derive_seconds: timing.derived.as_secs_f64(),
        expression_nodes: derivation.pool.len(),
        forms: a
            .functions
            .choices
            .iter()
            .map(|c| (c.function.as_str(), FormsJson::from(c)))
            .collect(),
        functions: a
            .functions
            .programs
            .iter()
            .map(|p| (p.name.as_str(), CountsJson::from(&p.op_counts())))
            .collect(),
        lagrangian_monomials: derivation.normalizer.produced(),
        lagrangian_stopped: derivation.stopped.as_deref(),
        model: &a.model.name,
    }
}

/// The plain text: timings, the counts table, the forms compared, the variants.
fn stats_text(a: &Analysis, timing: &Timing) -> String {
    let mut out = format!(
        "{}: derived in {:.2} ms; derived, lowered and controller designed in {:.2} ms; {} expression nodes\n",
        a.model.name,
        timing.derived.as_secs_f64() * 1e3,
        timing.analyzed.as_secs_f64() * 1e3,
        a.derivation.pool.len()
    );
    let row = |cells: [&str; 9]| {
        let [name, c @ ..] = cells;
        format!(
            "{name:<22}{:>6}{:>6}{:>6}{:>6}{:>6}{:>6}{:>7}{:>7}\n",
            c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
        )
    };
    out += &row([
        "function", "adds", "muls", "divs", "negs", "trig", "sqrt", "calls", "total",
    ]);
    for p in &a.functions.programs {
        let n = counts_in_order(&p.op_counts()).map(|k| k.to_string());
        out += &row([
            &p.name, &n[0], &n[1], &n[2], &n[3], &n[4], &n[5], &n[6], &n[7],
        ]);
    }
    out + &forms_text(a)
}

/// The forms compared per function, and the variants within a form.
fn forms_text(a: &Analysis) -> String {
    let mut out = format!(
        "\nderivation forms (total ops; the emitted one has the lower cost, sin/cos and calls weighing {TRIG_COST}, div and sqrt {DIV_COST}):\n",
    );
    if let Some(why) = &a.derivation.stopped {
        out += &format!("note: {why}\n");
    }
    out += &format!(
        "{:<22}{:>12}{:>12}  emitted\n",
        "function", "lagrangian", "recursive"
    );
    let choices = &a.functions.choices;
    for c in choices {
        let count = |form| {
            c.candidates
                .iter()
                .find(|(f, _)| *f == form)
                .map_or("-".to_string(), |(_, o)| o.total().to_string())
        };
        out += &format!(
            "{:<22}{:>12}{:>12}  {}\n",
            c.function,
            count(Form::Lagrangian),
            count(Form::Recursive),
            c.chosen.name()
        );
    }
    if choices.iter().any(|c| !c.variants.is_empty()) {
        out += "\nvariants within a form (the cheapest is the form's count above):\n";
        for c in choices {
            for (form, label, counts) in &c.variants {
                out += &format!(
                    "{:<22}{:>12}  {:<10}  {label}\n",
                    c.function,
                    counts.total(),
                    form.name()
                );
            }
        }
    }
    out
}
