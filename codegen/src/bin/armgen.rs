//! `armgen`: the command line of arm-codegen. See README.md for the contract.
//!
//! Exit status: 0 on success, 2 for bad input (model file, arguments, a state outside a
//! function's domain), 1 for an internal error.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use arm_codegen::control::design::{self, Law};
use arm_codegen::model::Model;
use arm_codegen::program::{Inputs, OpCounts};
use arm_codegen::{analyze, report, Analysis};
use clap::{Parser, Subcommand};
use serde_json::{json, Value};

#[derive(Parser)]
#[command(
    name = "armgen",
    version,
    about = "Verified robot-arm dynamics from a RON or URDF model"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Import a URDF file as a RON model: fixed joints merged, unsupported features refused.
    Import {
        /// The URDF file.
        urdf: PathBuf,
        /// Where to write the RON model.
        #[arg(long)]
        out: PathBuf,
        /// The link of the end effector (default: the deepest link; see README).
        #[arg(long)]
        tool: Option<String>,
    },
    /// Validate a model and print a summary.
    Check {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
    },
    /// Print the derived L, M, C·q̇ and G as readable formulas.
    Derive {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// Print the lowered straight-line programs instead.
        #[arg(long)]
        program: bool,
        /// Derivation: auto (the cheaper form per function; default), lagrangian or
        /// recursive. Overrides the model's `derivation`.
        #[arg(long)]
        form: Option<String>,
    },
    /// Operation counts per function, and how long derivation took.
    Stats {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Derivation: auto (the cheaper form per function; default), lagrangian or
        /// recursive. Overrides the model's `derivation`.
        #[arg(long)]
        form: Option<String>,
    },
    /// Write the generated Rust module and/or C header.
    Emit {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// Where to write the Rust items (for `include!`).
        #[arg(long)]
        rust: Option<PathBuf>,
        /// Where to write the C header.
        #[arg(long)]
        c: Option<PathBuf>,
        /// Derivation: auto (the cheaper form per function; default), lagrangian or
        /// recursive. Overrides the model's `derivation`.
        #[arg(long)]
        form: Option<String>,

        /// Floating-point type: f64 (default) or f32.
        #[arg(long, default_value = "f64")]
        real: String,
        /// Rust only: call `libm` instead of std float methods (for `#![no_std]`).
        #[arg(long)]
        libm: bool,
        /// C only: emit just these functions, comma-separated (e.g. for a microcontroller).
        #[arg(long)]
        functions: Option<String>,
        /// Print the table of the generated functions (Rust and C signatures, units) instead.
        #[arg(long, conflicts_with_all = ["rust", "c"])]
        list: bool,
    },
    /// LQR design at an operating point: A, B, K, P, u*, closed-loop eigenvalues, residual.
    Lqr {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// Weight set (default: the model's default).
        #[arg(long)]
        weights: Option<String>,
        /// Operating point q* (default: the model's).
        #[arg(long, allow_hyphen_values = true)]
        at: Option<String>,
        /// Discrete-time design (DARE) at the model's sample period, on the ZOH model.
        #[arg(long)]
        discrete: bool,
        /// Control law: feedforward, gravity-compensation or paper (u* = 0; comparison only).
        #[arg(long)]
        law: Option<String>,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Inverse kinematics of a tool position.
    Ik {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// Target x,y,z (m).
        #[arg(long, allow_hyphen_values = true)]
        xyz: String,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Search diagonal Q and R that meet a spec, judged by the nonlinear step and waypoint
    /// experiments (see README, Tuning).
    Tune {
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
    },
    /// Run one of the paper's experiments on the nonlinear model.
    Simulate {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// `step` (section 3.1) or `waypoints` (section 3.2).
        #[arg(long)]
        experiment: String,
        /// Weight set (default: the model's default for step, its waypoint set for waypoints).
        #[arg(long)]
        weights: Option<String>,
        /// Control law: feedforward, gravity-compensation or paper.
        #[arg(long)]
        law: Option<String>,
        /// Waypoints only: add the disturbance case (50 g payload, 12-bit encoders, ±1.5 N·m).
        #[arg(long)]
        disturbed: bool,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// The main job: derivation, LQR, experiments and plots into DIR/report.md and SVGs.
    Report {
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
    },
    /// End-effector position at a joint state.
    Fk {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// Joint positions, comma-separated (rad or m).
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate M, C·q̇, G, energies (and inverse/forward dynamics) at a state.
    Eval {
        /// The model file (RON, or URDF when it ends in .urdf).
        model: PathBuf,
        /// Joint positions, comma-separated.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Joint velocities (zero when absent).
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Joint accelerations: adds `inverse_dynamics`.
        #[arg(long, allow_hyphen_values = true)]
        qdd: Option<String>,
        /// Joint efforts: adds `forward_dynamics`.
        #[arg(long, allow_hyphen_values = true)]
        tau: Option<String>,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// An error for the user, with its exit status.
struct Failure {
    message: String,
    status: u8,
}

impl Failure {
    /// Bad input: the model, the arguments, an output path, a target out of reach (status 2).
    fn input(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            status: 2,
        }
    }

    /// An internal error, a bug in armgen (status 1).
    fn internal(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            status: 1,
        }
    }
}

fn main() -> ExitCode {
    use std::io::Write as _;
    // A panic is a bug: one line on stderr and status 1 (never Rust's 101), whatever stderr is.
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(
            std::io::stderr(),
            "internal error (a bug in armgen; please report it with the model): {info}"
        );
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Usage errors exit 2, --help and --version 0 (clap's codes); a closed or full
            // stream does not matter here.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let outcome = std::panic::catch_unwind(|| run(cli.command))
        .unwrap_or_else(|_| Err(Failure::internal(String::new())));
    match outcome {
        Ok(text) => {
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(text.as_bytes())
                .and_then(|()| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                // The reader went away (`armgen derive … | head`): nothing more to say.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    let _ = writeln!(std::io::stderr(), "error: writing to stdout: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Err(f) => {
            if !f.message.is_empty() {
                let _ = writeln!(std::io::stderr(), "{}", f.message);
            }
            ExitCode::from(f.status)
        }
    }
}

/// An output path that cannot be written: the user's to fix (status 2).
fn output_error(path: &Path, e: &std::io::Error) -> Failure {
    Failure::input(format!("error: {}: cannot write: {e}", path.display()))
}

/// Prints to stderr, ignoring a closed or full stream (progress and notes only).
fn note(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stderr().write_all(text.as_bytes());
}

/// Loads a model and applies `--form`.
fn load_with_form(path: &PathBuf, form: Option<&str>) -> Result<Model, Failure> {
    let mut m = load(path)?;
    if let Some(f) = form {
        m.derivation = match f {
            "auto" => arm_codegen::model::Derivation::Auto,
            "lagrangian" => arm_codegen::model::Derivation::Lagrangian,
            "recursive" => arm_codegen::model::Derivation::Recursive,
            other => {
                return Err(Failure::input(format!(
                    "error: --form: expected auto, lagrangian or recursive, got `{other}`"
                )))
            }
        };
    }
    Ok(m)
}

fn load(path: &PathBuf) -> Result<Model, Failure> {
    Model::load(path).map_err(|e| Failure::input(e.to_string()))
}

fn vector(flag: &str, text: &str, n: usize) -> Result<Vec<f64>, Failure> {
    let values: Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
    let values = values.map_err(|_| {
        Failure::input(format!(
            "error: --{flag}: expected {n} comma-separated numbers, got `{text}`"
        ))
    })?;
    if values.len() != n {
        return Err(Failure::input(format!(
            "error: --{flag}: expected {n} comma-separated numbers (one per joint), got {}",
            values.len()
        )));
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(Failure::input(format!(
            "error: --{flag}: every value must be finite, got {v}"
        )));
    }
    Ok(values)
}

fn rows(flat: &[f64], cols: usize) -> Value {
    Value::Array(flat.chunks(cols).map(|r| json!(r)).collect())
}

fn run(command: Command) -> Result<String, Failure> {
    match command {
        Command::Check { model } => {
            let m = load(&model)?;
            let mut out = format!("{}: ok — {} ({} DOF)\n", m.source, m.name, m.dof());
            for (i, j) in m.joints.iter().enumerate() {
                out += &format!(
                    "  q{} {:<12} {:?} {} -> {}\n",
                    i + 1,
                    j.name,
                    j.kind,
                    m.links[j.parent].name,
                    m.links[j.child].name
                );
            }
            let mass: f64 = m.links.iter().map(|l| l.mass).sum();
            out += &format!("  total mass {mass} kg, {} links\n", m.links.len());
            for note in m.snapped_rotations() {
                out += &format!("{note}\n");
            }
            if let Some(c) = &m.controller {
                let names: Vec<&str> = c.weights.iter().map(|w| w.name.as_str()).collect();
                out += &format!(
                    "  controller {:?}, weight sets: {}\n",
                    c.form,
                    names.join(", ")
                );
                if let Some(Err(why)) = analyze(m.clone()).control {
                    return Err(Failure::input(format!("error: {}: {why}", m.source)));
                }
            }
            Ok(out)
        }
        Command::Import { urdf, out, tool } => import(&urdf, &out, tool.as_deref()),
        Command::Derive {
            model,
            program,
            form,
        } => {
            let a = analyze(load_with_form(&model, form.as_deref())?);
            Ok(if program {
                a.functions.to_text()
            } else {
                report::derivation_text(&a)
            })
        }
        Command::Stats { model, json, form } => {
            let m = load_with_form(&model, form.as_deref())?;
            let start = Instant::now();
            let derivation = arm_codegen::mechanics::derive_with(&m, m.derivation.into());
            let derived = start.elapsed();
            drop(derivation);
            let start = Instant::now();
            let analysis = analyze(m.clone());
            // `analyze` derives again, lowers, and designs the baked-in controller.
            let lowered = start.elapsed();
            let functions = &analysis.functions;
            let derivation = &analysis.derivation;
            let counts: Vec<(String, OpCounts)> = functions
                .programs
                .iter()
                .map(|p| (p.name.clone(), p.op_counts()))
                .collect();
            if json {
                let mut f = serde_json::Map::new();
                for (name, c) in &counts {
                    f.insert(
                        name.clone(),
                        json!({"adds": c.adds, "muls": c.muls, "divs": c.divs, "negs": c.negs,
                               "trig": c.trig, "sqrt": c.sqrts, "other_calls": c.other_calls, "total": c.total()}),
                    );
                }
                let mut forms = serde_json::Map::new();
                for c in &functions.choices {
                    let mut o = serde_json::Map::new();
                    for (form, counts) in &c.candidates {
                        o.insert(form.name().into(), json!(counts.total()));
                    }
                    o.insert("chosen".into(), json!(c.chosen.name()));
                    if !c.variants.is_empty() {
                        let v: Vec<Value> = c
                            .variants
                            .iter()
                            .map(|(form, label, counts)| json!({"form": form.name(), "variant": label, "total": counts.total()}))
                            .collect();
                        o.insert("variants".into(), Value::Array(v));
                    }
                    forms.insert(c.function.clone(), Value::Object(o));
                }
                let mut v = json!({"model": m.name, "derive_seconds": derived.as_secs_f64(),
                               "analyze_seconds": lowered.as_secs_f64(), "expression_nodes": derivation.pool.len(),
                               "lagrangian_monomials": derivation.normalizer.produced(), "functions": f, "forms": forms});
                // Only when it stopped (no `null` in the output).
                if let Some(stopped) = &derivation.stopped {
                    v["lagrangian_stopped"] = json!(stopped);
                }
                return Ok(format!("{v}\n"));
            }
            let mut out = format!(
                "{}: derived in {:.2} ms; derived, lowered and controller designed in {:.2} ms; {} expression nodes\n",
                m.name,
                derived.as_secs_f64() * 1e3,
                lowered.as_secs_f64() * 1e3,
                derivation.pool.len()
            );
            out += &format!(
                "{:<22}{:>6}{:>6}{:>6}{:>6}{:>6}{:>6}{:>7}{:>7}\n",
                "function", "adds", "muls", "divs", "negs", "trig", "sqrt", "calls", "total"
            );
            for (name, c) in counts {
                out += &format!(
                    "{:<22}{:>6}{:>6}{:>6}{:>6}{:>6}{:>6}{:>7}{:>7}\n",
                    name,
                    c.adds,
                    c.muls,
                    c.divs,
                    c.negs,
                    c.trig,
                    c.sqrts,
                    c.other_calls,
                    c.total()
                );
            }
            out += &format!(
                "\nderivation forms (total ops; the emitted one has the lower cost, sin/cos and calls weighing {}, div and sqrt {}):\n",
                arm_codegen::program::TRIG_COST,
                arm_codegen::program::DIV_COST
            );
            if let Some(why) = &derivation.stopped {
                out += &format!("note: {why}\n");
            }
            out += &format!(
                "{:<22}{:>12}{:>12}  emitted\n",
                "function", "lagrangian", "recursive"
            );
            for c in &functions.choices {
                let count = |form| {
                    c.candidates
                        .iter()
                        .find(|(f, _)| *f == form)
                        .map_or("-".to_string(), |(_, o)| o.total().to_string())
                };
                out += &format!(
                    "{:<22}{:>12}{:>12}  {}\n",
                    c.function,
                    count(arm_codegen::mechanics::Form::Lagrangian),
                    count(arm_codegen::mechanics::Form::Recursive),
                    c.chosen.name()
                );
            }
            let with_variants: Vec<_> = functions
                .choices
                .iter()
                .filter(|c| !c.variants.is_empty())
                .collect();
            if !with_variants.is_empty() {
                out += "\nvariants within a form (the cheapest is the form's count above):\n";
                for c in with_variants {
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
            Ok(out)
        }
        Command::Emit {
            model,
            rust,
            c,
            real,
            libm,
            functions,
            list,
            form,
        } => {
            let precision = arm_codegen::emit::Precision::parse(&real).ok_or_else(|| {
                Failure::input(format!("error: --real: expected f32 or f64, got `{real}`"))
            })?;
            if list {
                let a = analyze(load_with_form(&model, form.as_deref())?);
                return Ok(arm_codegen::emit::function_table(&a));
            }
            if rust.is_none() && c.is_none() {
                return Err(Failure::input(
                    "error: nothing to emit: give --rust FILE and/or --c FILE, or --list",
                ));
            }
            let a = analyze(load_with_form(&model, form.as_deref())?);
            let mut written = String::new();
            if let Some(Err(why)) = &a.control {
                written += &format!(
                    "warning: {}: no controller emitted: {why}\n",
                    a.model.source
                );
            }
            let mut outputs: Vec<(PathBuf, String)> = Vec::new();
            if let Some(path) = rust {
                let text = arm_codegen::emit::rust::emit(
                    &a,
                    &arm_codegen::emit::rust::RustOptions { precision, libm },
                )
                .map_err(|e| Failure::input(format!("error: {}: {e}", a.model.source)))?;
                outputs.push((path, text));
            }
            if let Some(path) = c {
                let selection: Option<Vec<String>> =
                    functions.map(|f| f.split(',').map(|s| s.trim().to_string()).collect());
                if let Some(names) = &selection {
                    let known: Vec<&str> = a
                        .functions
                        .programs
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect();
                    if let Some(bad) = names.iter().find(|n| !known.contains(&n.as_str())) {
                        return Err(Failure::input(format!("error: --functions: `{bad}` is not a function of {} (functions are: {})", a.model.name, known.join(", "))));
                    }
                }
                let text = arm_codegen::emit::c::emit_functions(
                    &a,
                    &arm_codegen::emit::c::COptions { precision },
                    selection.as_deref(),
                )
                .map_err(|e| Failure::input(format!("error: {}: {e}", a.model.source)))?;
                outputs.push((path, text));
            }
            // Both files or neither: a bad second path leaves the first untouched.
            let files: Vec<(&Path, &str)> = outputs
                .iter()
                .map(|(p, t)| (p.as_path(), t.as_str()))
                .collect();
            arm_codegen::write_all_or_nothing(&files).map_err(|(p, e)| output_error(&p, &e))?;
            for (path, _) in &outputs {
                written += &format!("wrote {}\n", path.display());
            }
            note(&written);
            Ok(String::new())
        }
        Command::Lqr {
            model,
            weights,
            at,
            discrete,
            law,
            json,
        } => lqr(model, weights, at, discrete, law, json),
        Command::Ik { model, xyz, json } => {
            let a = analyze(load(&model)?);
            let p = vector("xyz", &xyz, 3)?;
            let q = arm_codegen::control::ik::solve(&a, [p[0], p[1], p[2]])
                .map_err(|e| Failure::input(format!("error: {}: --xyz: {e}", a.model.source)))?;
            Ok(if json {
                format!("{}\n", json!({"q": q}))
            } else {
                format!(
                    "{}\n",
                    q.iter().map(f64::to_string).collect::<Vec<_>>().join(" ")
                )
            })
        }
        Command::Simulate {
            model,
            experiment,
            weights,
            law,
            disturbed,
            json,
        } => simulate(model, &experiment, weights, law, disturbed, json),
        Command::Report {
            model,
            out,
            quiet,
            spec,
        } => report(model, out, quiet, spec),
        Command::Tune {
            model,
            spec,
            from,
            name,
            out,
            plot,
            json,
        } => tune(
            &model,
            &spec,
            from.as_deref(),
            &name,
            (out.as_deref(), plot.as_deref()),
            json,
        ),
        Command::Fk { model, q, json } => {
            let a = analyze(load(&model)?);
            let q = vector("q", &q, a.model.dof())?;
            let p = run_program(
                &a,
                "forward_kinematics",
                &Inputs {
                    q: &q,
                    ..Default::default()
                },
            )?;
            Ok(if json {
                format!("{}\n", json!({"position": p[0]}))
            } else {
                format!("{} {} {}\n", p[0][0], p[0][1], p[0][2])
            })
        }
        Command::Eval {
            model,
            q,
            qd,
            qdd,
            tau,
            json,
        } => {
            let a = analyze(load(&model)?);
            let n = a.model.dof();
            let q = vector("q", &q, n)?;
            let qd = match qd {
                Some(t) => vector("qd", &t, n)?,
                None => vec![0.0; n],
            };
            let qdd = qdd.map(|t| vector("qdd", &t, n)).transpose()?;
            let tau = tau.map(|t| vector("tau", &t, n)).transpose()?;
            let inputs = Inputs {
                q: &q,
                qd: &qd,
                qdd: qdd.as_deref().unwrap_or(&[]),
                tau: tau.as_deref().unwrap_or(&[]),
                ..Default::default()
            };
            let mut out = serde_json::Map::new();
            out.insert(
                "mass_matrix".into(),
                rows(&run_program(&a, "mass_matrix", &inputs)?[0], n),
            );
            out.insert(
                "coriolis".into(),
                json!(run_program(&a, "coriolis", &inputs)?[0]),
            );
            out.insert(
                "gravity".into(),
                json!(run_program(&a, "gravity", &inputs)?[0]),
            );
            out.insert(
                "kinetic_energy".into(),
                json!(run_program(&a, "kinetic_energy", &inputs)?[0][0]),
            );
            out.insert(
                "potential_energy".into(),
                json!(run_program(&a, "potential_energy", &inputs)?[0][0]),
            );
            if qdd.is_some() {
                out.insert(
                    "inverse_dynamics".into(),
                    json!(run_program(&a, "inverse_dynamics", &inputs)?[0]),
                );
            }
            if tau.is_some() {
                out.insert(
                    "forward_dynamics".into(),
                    json!(run_program(&a, "forward_dynamics", &inputs)?[0]),
                );
            }
            let v = Value::Object(out);
            Ok(if json {
                format!("{v}\n")
            } else {
                serde_json::to_string_pretty(&v)
                    .map(|s| s + "\n")
                    .map_err(|e| Failure {
                        message: e.to_string(),
                        status: 1,
                    })?
            })
        }
    }
}

/// `armgen import`: reads and validates the URDF file, writes the RON model (atomically, only
/// when it changed) and says on stderr what it wrote.
fn import(urdf: &Path, out: &Path, tool: Option<&str>) -> Result<String, Failure> {
    let shown = urdf.display().to_string();
    let text = std::fs::read_to_string(urdf).map_err(|e| {
        Failure::input(
            arm_codegen::model::ModelError::Io {
                path: shown.clone(),
                message: e.to_string(),
            }
            .to_string(),
        )
    })?;
    let imported = arm_codegen::model::urdf::import(&text, &shown, tool)
        .map_err(|e| Failure::input(e.to_string()))?;
    let ron = imported.to_ron();
    let model = imported
        .into_model()
        .map_err(|e| Failure::input(e.to_string()))?;
    arm_codegen::write_if_changed(out, &ron).map_err(|e| output_error(out, &e))?;
    note(&format!(
        "wrote {}: {} ({} DOF, {} links, end effector on `{}`)\n",
        out.display(),
        model.name,
        model.dof(),
        model.links.len(),
        model.links[model.end_effector.0].name
    ));
    for n in model.snapped_rotations() {
        note(&format!("{n}\n"));
    }
    Ok(String::new())
}

/// The paper's arm, built in so that `armgen report` works from any directory.
const PAPER_MODEL: &str = include_str!("../../../models/sofyan3dof.ron");
const PAPER_ERRATA: &str = include_str!("../../../models/sofyan3dof.errata.md");
const PAPER_SPEC: &str = include_str!("../../../models/specs/sofyan3dof_waypoints.ron");

fn parse_law(law: Option<String>, model: &Model) -> Result<Law, Failure> {
    match law.as_deref() {
        None => Ok(model
            .controller
            .as_ref()
            .map_or(Law::Feedforward, |c| Law::from(c.form))),
        Some("feedforward") => Ok(Law::Feedforward),
        Some("gravity-compensation") => Ok(Law::GravityCompensation),
        Some("paper") => Ok(Law::PaperZeroInput),
        Some(other) => Err(Failure::input(format!(
            "error: --law: expected feedforward, gravity-compensation or paper, got `{other}`"
        ))),
    }
}

fn tune(
    model_path: &Path,
    spec_path: &Path,
    from: Option<&str>,
    name: &str,
    (out, plot): (Option<&Path>, Option<&Path>),
    json: bool,
) -> Result<String, Failure> {
    use arm_codegen::control::tune;
    let model = load(&model_path.to_path_buf())?;
    let spec_text = std::fs::read_to_string(spec_path).map_err(|e| {
        Failure::input(format!(
            "error: {}: cannot read the spec: {e}",
            spec_path.display()
        ))
    })?;
    let plan = tune::load_spec(&spec_text, &spec_path.display().to_string(), &model)
        .map_err(|e| Failure::input(e.to_string()))?;
    let ctl = model
        .controller
        .as_ref()
        .expect("the plan checked the controller");
    let start = match from {
        None => None,
        Some(n) => Some(weight_set(&model, Some(n), ctl.default_weights)?.clone()),
    };
    if ctl.weights.iter().any(|w| w.name == name) && out.is_some() {
        return Err(Failure::input(format!(
            "error: --name: the model already has a weight set `{name}`; choose another name"
        )));
    }
    let a = analyze(model);
    let started = Instant::now();
    let mut progress = |line: &str| note(&format!("tune: {line}\n"));
    let result = tune::tune(&a, &plan, start.as_ref(), name, &mut progress)
        .map_err(|e| Failure::input(format!("error: --from: {e}")))?;
    let best = &result.best;
    let seconds = started.elapsed().as_secs_f64();
    note(&format!(
        "tune: {} evaluations in {seconds:.1} s\n",
        result.evaluations
    ));
    let mut text = format!(
        "weight set `{name}` ({} evaluations; start: {}):\n  Q = diag({})\n  R = diag({})\n",
        result.evaluations,
        from.map_or("Bryson's rule".to_string(), |f| format!("`{f}`")),
        (0..best.weights.q.len())
            .map(|i| format!("{:.4e}", best.weights.q[i][i]))
            .collect::<Vec<_>>()
            .join(", "),
        (0..best.weights.r.len())
            .map(|i| format!("{:.4e}", best.weights.r[i][i]))
            .collect::<Vec<_>>()
            .join(", "),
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
    let rows = tune::tradeoff(&a, &plan, &best.weights);
    if let Some(plot) = plot {
        let svg = arm_codegen::report::plots::tradeoff_plot(&rows, name)
            .map_err(|e| Failure::internal(format!("error: the trade-off plot: {e}")))?;
        arm_codegen::write_if_changed(plot, &svg).map_err(|e| output_error(plot, &e))?;
        note(&format!("wrote {}\n", plot.display()));
    }
    text += &format!(
        "\ntrade-off of `{name}`: R scaled by ρ (each joint steps in its own run)\n{}",
        tune::tradeoff_table(&rows)
    );
    let json_value = json!({
        "name": name,
        "met": best.met(),
        "evaluations": result.evaluations,
        "q_diagonal": (0..best.weights.q.len()).map(|i| best.weights.q[i][i]).collect::<Vec<_>>(),
        "r_diagonal": (0..best.weights.r.len()).map(|i| best.weights.r[i][i]).collect::<Vec<_>>(),
        "items": best.measured.iter().map(|m| {
            let mut o = json!({"item": m.item.label, "limit": m.item.limit, "met": m.met()});
            if let Some(v) = m.value {
                o["measured"] = json!(v);
            }
            o
        }).collect::<Vec<_>>(),
    });
    if !best.met() {
        let (missed, tight) = tune::conflict(best);
        let list = |v: &[&tune::Measured]| {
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
        return Err(Failure::input(message));
    }
    if let Some(out) = out {
        let original = std::fs::read_to_string(model_path).map_err(|e| {
            Failure::input(format!("error: {}: cannot read: {e}", model_path.display()))
        })?;
        let comment = format!(
            "Tuned by `armgen tune --spec {}` (armgen's own, not the paper's): every item of the spec met",
            spec_path.display()
        );
        let with = tune::add_weight_set(&original, &best.weights, &comment)
            .map_err(|e| Failure::input(format!("error: {}: {e}", model_path.display())))?;
        // The copy must load, with the new set.
        let check = Model::parse(&with, &out.display().to_string())
            .map_err(|e| Failure::internal(format!("error: the tuned copy does not load: {e}")))?;
        if !check
            .controller
            .is_some_and(|c| c.weights.iter().any(|w| w.name == name))
        {
            return Err(Failure::internal(
                "error: the tuned copy lost its weight set".to_string(),
            ));
        }
        arm_codegen::write_if_changed(out, &with).map_err(|e| output_error(out, &e))?;
        note(&format!(
            "wrote {} with weight set `{name}`\n",
            out.display()
        ));
    }
    Ok(if json {
        format!("{json_value}\n")
    } else {
        text
    })
}

fn weight_set<'m>(
    model: &'m Model,
    name: Option<&str>,
    default: usize,
) -> Result<&'m arm_codegen::model::NamedWeights, Failure> {
    let ctl = model.controller.as_ref().ok_or_else(|| {
        Failure::input(format!(
            "error: {}: the model has no controller section",
            model.source
        ))
    })?;
    match name {
        None => Ok(&ctl.weights[default]),
        Some(n) => ctl
            .weight_index(n)
            .map(|i| &ctl.weights[i])
            .map_err(|e| Failure::input(format!("error: --weights: {e}"))),
    }
}

fn matrix_json(m: &nalgebra::DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!((0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<_>>()))
            .collect(),
    )
}

fn lqr(
    model: PathBuf,
    weights: Option<String>,
    at: Option<String>,
    discrete: bool,
    law: Option<String>,
    json: bool,
) -> Result<String, Failure> {
    let a = analyze(load(&model)?);
    let law = parse_law(law, &a.model)?;
    let ctl = a.model.controller.clone().ok_or_else(|| {
        Failure::input(format!(
            "error: {}: the model has no controller section",
            a.model.source
        ))
    })?;
    let w = weight_set(&a.model, weights.as_deref(), ctl.default_weights)?;
    let q_star = match at {
        Some(t) => vector("at", &t, a.model.dof())?,
        None => ctl.operating_q.clone(),
    };
    let (q, r) = design::weights(w);
    let d = design::design(
        &a,
        law,
        &q_star,
        &q,
        &r,
        discrete.then_some(ctl.sample_period),
    )
    .map_err(|e| Failure::input(format!("error: LQR at q = {q_star:?}: {e}")))?;
    let (am, bm) = if discrete {
        arm_codegen::control::lqr::discretize(&d.model.a, &d.model.b, ctl.sample_period)
    } else {
        (d.model.a.clone(), d.model.b.clone())
    };
    let s = d.discrete.as_ref().unwrap_or(&d.continuous);
    let eig: Vec<[f64; 2]> = s
        .closed_loop_eigenvalues
        .iter()
        .map(|l| [l.re, l.im])
        .collect();
    let mut v = json!({
        "law": law.label(), "weights": w.name, "at": q_star, "discrete": discrete,
        "A": matrix_json(&am), "B": matrix_json(&bm), "K": matrix_json(&s.k), "P": matrix_json(&s.p),
        "u_star": d.model.u_star, "closed_loop_eigenvalues": eig, "residual": s.residual, "stabilising": s.stabilising,
    });
    if discrete {
        v["sample_period"] = json!(ctl.sample_period);
    }
    Ok(if json {
        format!("{v}\n")
    } else {
        format!(
            "{} — weights `{}` at q* = {:?}{}\nK ={}residual {:.2e}, stabilising: {}\n",
            law.label(),
            w.name,
            q_star,
            if discrete {
                format!(", discrete at T = {} s", ctl.sample_period)
            } else {
                String::new()
            },
            s.k,
            s.residual,
            s.stabilising
        )
    })
}

fn simulate(
    model: PathBuf,
    experiment: &str,
    weights: Option<String>,
    law: Option<String>,
    disturbed: bool,
    json: bool,
) -> Result<String, Failure> {
    use arm_codegen::report::paper::{run_waypoints, ReportSettings};
    let a = analyze(load(&model)?);
    let law = parse_law(law, &a.model)?;
    let settings = ReportSettings::default();
    let mut quiet = |_: &str| {};
    match experiment {
        "step" => {
            let ctl = a
                .model
                .controller
                .clone()
                .ok_or_else(|| {
                    Failure::input(format!(
                        "error: {}: the model has no controller section (the step experiment needs one)",
                        a.model.source
                    ))
                })?;
            let w = weight_set(&a.model, weights.as_deref(), ctl.default_weights)?;
            let (period, step, duration) = settings.step;
            let cfg = arm_codegen::control::simulate::SimConfig {
                step,
                period,
                duration,
                torque_limits: None,
                encoder_bits: None,
                differenced_velocity: false,
            };
            let e =
                arm_codegen::control::experiments::step_test(&a, w, law, &cfg).map_err(|e| {
                    Failure::input(format!(
                        "error: {}: step experiment, weights `{}`: {e}",
                        a.model.source, w.name
                    ))
                })?;
            // A response that never rises or settles within the run has no such time: the
            // key is left out and `rises` / `settles` say so (no `null`, no NaN).
            let rows: Vec<Value> = e
                .metrics
                .iter()
                .enumerate()
                .map(|(j, m)| {
                    let mut row = json!(m);
                    row["joint"] = json!(j + 1);
                    row
                })
                .collect();
            if json {
                return Ok(format!(
                    "{}\n",
                    json!({"experiment": "step", "weights": w.name, "law": law.label(), "joints": rows})
                ));
            }
            let mut out = format!("step test, weights `{}`, {}\njoint  rise(s)  settle(s)  overshoot(%)  sse(rad)  peak(N·m)  effort\n", w.name, law.label());
            let time = |t: Option<f64>| t.map_or_else(|| "—".to_string(), |t| format!("{t:.3}"));
            for (j, m) in e.metrics.iter().enumerate() {
                out += &format!(
                    "θ{}  {:>8} {:>10} {:>13.1} {:>9.4} {:>10.3} {:>7.4}\n",
                    j + 1,
                    time(m.rise_time),
                    time(m.settling_time),
                    m.overshoot,
                    m.steady_state_error,
                    m.peak_torque,
                    m.effort
                );
            }
            if e.metrics
                .iter()
                .any(|m| m.rise_time.is_none() || m.settling_time.is_none())
            {
                out += &format!("—: not within the {duration} s run (the response never reaches 90 % of the step, or is still outside 2 % of it at the end)\n");
            }
            Ok(out)
        }
        "waypoints" => {
            if weights.is_some() || law != parse_law(None, &a.model)? {
                return Err(Failure::input("error: the waypoint experiment uses the model's waypoint weights and controller form; edit the model to change them"));
            }
            let (nominal, dist) = run_waypoints(&a, &settings, &mut quiet).map_err(|e| {
                Failure::input(format!(
                    "error: {}: waypoint experiment: {e}",
                    a.model.source
                ))
            })?;
            let e = if disturbed { dist } else { nominal };
            let rows: Vec<Value> = e.rows.iter().map(|r| json!({"waypoint": r.name, "reference": r.reference, "reached": r.reached, "error": r.error()})).collect();
            if json {
                return Ok(format!(
                    "{}\n",
                    json!({"experiment": "waypoints", "disturbed": disturbed, "rows": rows})
                ));
            }
            let mut out = format!(
                "waypoint test{}\nwaypoint      error x (cm)  error y (cm)  error z (cm)\n",
                if disturbed {
                    ", disturbed (50 g payload, 12-bit encoders, ±1.5 N·m)"
                } else {
                    ", nominal"
                }
            );
            for r in &e.rows {
                let err = r.error();
                out += &format!(
                    "{:<12} {:>12.3} {:>13.3} {:>13.3}\n",
                    r.name,
                    err[0] * 100.0,
                    err[1] * 100.0,
                    err[2] * 100.0
                );
            }
            Ok(out)
        }
        other => Err(Failure::input(format!(
            "error: --experiment: expected step or waypoints, got `{other}`"
        ))),
    }
}

fn report(
    model: Option<PathBuf>,
    out: PathBuf,
    quiet: bool,
    spec: Option<PathBuf>,
) -> Result<String, Failure> {
    let start = Instant::now();
    if out.exists() && !out.is_dir() {
        return Err(Failure::input(format!(
            "error: --out {}: is a file; the report is a directory of files",
            out.display()
        )));
    }
    let (m, errata) = match &model {
        Some(path) => {
            let m = load(path)?;
            let errata_path = path.with_extension("errata.md");
            (m, std::fs::read_to_string(errata_path).ok())
        }
        None => (
            Model::parse(PAPER_MODEL, "models/sofyan3dof.ron").map_err(|e| Failure {
                message: e.to_string(),
                status: 1,
            })?,
            Some(PAPER_ERRATA.to_string()),
        ),
    };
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
    bar.set_message("deriving");
    let a = analyze(m);
    let mut progress = |step: &str| bar.set_message(step.to_string());
    // The tuning spec: --spec, or for the built-in paper's arm its built-in spec.
    let spec_text = match (&spec, &model) {
        (Some(p), _) => Some((
            p.display().to_string(),
            std::fs::read_to_string(p).map_err(|e| {
                Failure::input(format!("error: --spec {}: cannot read: {e}", p.display()))
            })?,
        )),
        (None, None) => Some((
            "models/specs/sofyan3dof_waypoints.ron".to_string(),
            PAPER_SPEC.to_string(),
        )),
        (None, Some(_)) => None,
    };
    progress("firmware in the loop");
    let settings = arm_codegen::report::paper::ReportSettings {
        spec: spec_text,
        firmware: firmware_section(model.as_deref()),
        ..Default::default()
    };
    let files = arm_codegen::report::paper::report(&a, errata.as_deref(), &settings, &mut progress)
        .map_err(|e| Failure::input(format!("error: {}: report: {e}", a.model.source)))?;
    bar.finish_and_clear();
    std::fs::create_dir_all(&out).map_err(|e| output_error(&out, &e))?;
    let paths: Vec<PathBuf> = files.iter().map(|(name, _)| out.join(name)).collect();
    let set: Vec<(&Path, &str)> = paths
        .iter()
        .zip(&files)
        .map(|(p, (_, text))| (p.as_path(), text.as_str()))
        .collect();
    arm_codegen::write_all_or_nothing(&set).map_err(|(p, e)| output_error(&p, &e))?;
    let mut listing = String::new();
    for path in &paths {
        listing += &format!("{}\n", path.display());
    }
    if !quiet {
        note(&format!(
            "report written in {:.1} s\n",
            start.elapsed().as_secs_f64()
        ));
    }
    Ok(listing)
}

/// The report's firmware-in-the-loop section: `armgen-hil MODEL --report`, the runner found
/// as $ARMGEN_HIL, beside this executable, or on PATH; Err says why there is none.
fn firmware_section(model: Option<&Path>) -> Result<String, String> {
    let name = format!("armgen-hil{}", std::env::consts::EXE_SUFFIX);
    let beside = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join(&name)));
    let on_path = std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join(&name))
            .find(|c| c.is_file())
    });
    let exe = std::env::var_os("ARMGEN_HIL")
        .map(PathBuf::from)
        .or(beside.filter(|b| b.is_file()))
        .or(on_path)
        .ok_or("`armgen-hil` was not found ($ARMGEN_HIL, beside armgen, or on PATH)")?;
    // The built-in paper's arm goes to the runner as a file.
    let scratch = std::env::temp_dir().join(format!("armgen-report-{}", std::process::id()));
    let path = match model {
        Some(p) => p.to_path_buf(),
        None => {
            std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
            let p = scratch.join("sofyan3dof.ron");
            std::fs::write(&p, PAPER_MODEL).map_err(|e| format!("{}: {e}", p.display()))?;
            p
        }
    };
    let out = std::process::Command::new(&exe)
        .arg(&path)
        .arg("--report")
        .output();
    let _ = std::fs::remove_dir_all(&scratch);
    let out = out.map_err(|e| format!("{} cannot be run ({e})", exe.display()))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        let err = String::from_utf8_lossy(&out.stderr);
        Err(format!(
            "{} failed: {}",
            exe.display(),
            err.lines().next().unwrap_or("no message")
        ))
    }
}

/// Runs one function of the model; a guard that fails, or a result that overflows (inputs
/// too large for the arithmetic, e.g. q̇ = 1e200), is an input error naming the inputs.
fn run_program(a: &Analysis, name: &str, inputs: &Inputs<'_>) -> Result<Vec<Vec<f64>>, Failure> {
    let program = a
        .functions
        .get(name)
        .ok_or_else(|| Failure::internal(format!("error: the model has no function `{name}`")))?;
    let out = program.run(inputs).map_err(|e| match e {
        arm_codegen::program::RunError::Guard(g) => Failure::input(format!(
            "error: {name} at q = {:?}: {} (value {:e}, needs {} {:e})",
            inputs.q,
            g.meaning,
            g.value,
            g.side.operator(),
            g.threshold
        )),
        // The flags are checked against the joint count first, so this is a bug.
        other => Failure::internal(format!("error: {name}: {other}")),
    })?;
    if out.iter().flatten().any(|v| !v.is_finite()) {
        let mut given = Vec::new();
        for (flag, v) in [
            ("q", inputs.q),
            ("qd", inputs.qd),
            ("qdd", inputs.qdd),
            ("tau", inputs.tau),
            ("xyz", inputs.point),
        ] {
            if !v.is_empty() {
                given.push(format!("--{flag} {:?}", v));
            }
        }
        return Err(Failure::input(format!(
            "error: {name}: the result overflows (is not finite) at {}; the inputs are too large for double-precision arithmetic",
            given.join(" ")
        )));
    }
    // A zero's sign depends on the order of the program's additions, not on the model:
    // printed as 0.0, never -0.0.
    Ok(out
        .into_iter()
        .map(|v| v.into_iter().map(|x| x + 0.0).collect())
        .collect())
}
