//! `armgen-hil`: firmware in the loop (see the crate documentation and README, Firmware in
//! the loop).
//!
//! Exit status: 0 when the run meets every check, 3 when the firmware fails one (a waypoint
//! beyond 1 cm, a step that does not settle, a deadline miss, a path more than 1 mm from the
//! host simulation) or crashes or stalls, 2 for bad input or a missing tool, 1 for an
//! internal error.

use std::io::Write as _;
use std::path::PathBuf;

use armgen_hil::experiment::{self, Kind, Options};
use armgen_hil::Error;
use clap::Parser;

/// Builds armgen's Arduino sketch for the ATmega328P with the model's generated header, runs
/// it in simavr, and closes the loop on the simulated arm; prints the experiment's table
/// beside the host simulation, cycles per tick, deadline misses, flash and RAM.
#[derive(Parser, Debug)]
#[command(name = "armgen-hil", version)]
struct Cli {
    /// The model (.ron or .urdf) with a controller section.
    model: PathBuf,
    /// step or waypoints.
    #[arg(long, default_value = "waypoints")]
    experiment: String,
    /// Weight set of the step test (default: the model's default set).
    #[arg(long)]
    weights: Option<String>,
    /// 50 g unmodelled payload, 12-bit encoders, torques limited at the joints' effort
    /// limits (±1.5 N·m for a joint without one).
    #[arg(long)]
    disturbed: bool,
    /// Length of each step run (s; default 10).
    #[arg(long)]
    duration: Option<f64>,
    /// One JSON object instead of the text.
    #[arg(long)]
    json: bool,
    /// Write the time series (firmware and host, per tick) to this CSV file.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Your own sketch folder (DIR/DIR.ino and the headers it includes) instead of the
    /// example sketch; it must include armgen_loop.h and, under ARMGEN_HIL, armgen_hil_io.h.
    #[arg(long)]
    sketch: Option<PathBuf>,
    /// Keep the firmware builds (sources, ELF) in this folder.
    #[arg(long)]
    keep: Option<PathBuf>,
    /// Print the report's section instead (markdown: the waypoint test nominal and
    /// disturbed and the step test, firmware beside host, CPU load); `armgen report` runs this.
    #[arg(long, conflicts_with_all = ["json", "trace", "sketch", "weights", "disturbed", "duration"])]
    report: bool,
}

fn main() {
    let cli = Cli::parse();
    let status = match run(&cli) {
        Ok(status) => status,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "{}", e.message);
            e.status
        }
    };
    std::process::exit(status);
}

fn run(cli: &Cli) -> Result<i32, Error> {
    let kind = match cli.experiment.as_str() {
        "step" => Kind::Step,
        "waypoints" => Kind::Waypoints,
        other => {
            return Err(Error::input(format!(
                "error: --experiment: expected step or waypoints, got `{other}`"
            )))
        }
    };
    if let Some(d) = cli.duration {
        if !(d.is_finite() && d > 0.0 && d <= 600.0) {
            return Err(Error::input(format!(
                "error: --duration: expected a length in (0, 600] s, got {d}"
            )));
        }
        if kind != Kind::Step {
            return Err(Error::input(
                "error: --duration is the step test's run length; the waypoint test's timing is the waypoints'",
            ));
        }
    }
    if let Some(t) = &cli.trace {
        if t.is_dir() {
            return Err(Error::input(format!(
                "error: --trace {}: is a folder; give a file name",
                t.display()
            )));
        }
    }
    if cli.report {
        let md = experiment::report_section(&cli.model, cli.keep.as_deref())?;
        let mut out = std::io::stdout().lock();
        let _ = out.write_all(md.as_bytes()).and_then(|()| out.flush());
        return Ok(0);
    }
    let opts = Options {
        kind,
        weights: cli.weights.clone(),
        disturbed: cli.disturbed,
        sketch: cli.sketch.clone(),
        keep: cli.keep.clone(),
        step_duration: cli.duration,
    };
    let (outcome, analysis) = experiment::run(&cli.model, &opts)?;
    if let Some(t) = &cli.trace {
        let csv = outcome.trace_csv(&analysis);
        arm_codegen::write_all_or_nothing(&[(t.as_path(), csv.as_str())])
            .map_err(|(p, e)| Error::input(format!("error: --trace {}: {e}", p.display())))?;
    }
    let text = if cli.json {
        format!("{}\n", outcome.json())
    } else {
        outcome.text()
    };
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            return Err(Error::input(format!("error: writing to stdout: {e}")));
        }
    }
    Ok(if outcome.failed.is_empty() { 0 } else { 3 })
}
