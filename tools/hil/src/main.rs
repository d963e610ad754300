//! `armgen-hil`: firmware in the loop (see the crate documentation and README, Firmware in
//! the loop).
//!
//! Exit status: 0 when the run meets every check, 3 when the firmware fails one (a waypoint
//! beyond 1 cm, a step that does not settle, a deadline miss, a path more than 1 mm from the
//! host simulation) or crashes or stalls, 2 for bad input or a missing tool, 1 for an
//! internal error.

use std::io::Write as _;
use std::path::PathBuf;

use armgen_hil::excite;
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
    /// step, waypoints or excite (follow the excitation trajectory of --trajectory and write
    /// the identification log to --log).
    #[arg(long, default_value = "waypoints")]
    experiment: String,
    /// excite: the excitation trajectory (TRAJ.csv of `armgen excite`; its comment lines give
    /// the coefficients).
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// excite: write the log (t, q1..qn as the firmware measured them, tau1..taun as it
    /// commanded them) to this CSV file.
    #[arg(long)]
    log: Option<PathBuf>,
    /// excite: add the plant's true angles to the log (columns q_true1..q_truen) and when
    /// each row's torques came out (t_tau, s).
    #[arg(long)]
    log_true: bool,
    /// excite: the true arm, a model file with the same joints (default: the model).
    #[arg(long)]
    plant: Option<PathBuf>,
    /// excite: encoder bits per revolution of the angles the firmware reads (0: exact).
    #[arg(long, default_value_t = 12)]
    encoder_bits: u32,
    /// excite: Gaussian noise of this σ (N·m) on every applied torque.
    #[arg(long)]
    torque_noise: Option<f64>,
    /// excite: the torque noise's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Weight set of the step test (default: the model's default set).
    #[arg(long)]
    weights: Option<String>,
    /// 50 g unmodelled payload, 12-bit encoders, torques limited at the joints' effort
    /// limits (±1.5 N·m for a joint without one).
    #[arg(long)]
    disturbed: bool,
    /// Length of each step run (s; default 10), or of the excitation run (default: one
    /// period of the trajectory).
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
    if cli.experiment == "excite" {
        return excite(cli);
    }
    if let Some(flag) = excite_only(cli) {
        return Err(Error::input(format!(
            "error: {flag} is an option of --experiment excite"
        )));
    }
    let kind = match cli.experiment.as_str() {
        "step" => Kind::Step,
        "waypoints" => Kind::Waypoints,
        other => {
            return Err(Error::input(format!(
                "error: --experiment: expected step, waypoints or excite, got `{other}`"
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

/// The first option given that only the excitation run takes.
fn excite_only(cli: &Cli) -> Option<&'static str> {
    [
        (cli.trajectory.is_some(), "--trajectory"),
        (cli.log.is_some(), "--log"),
        (cli.log_true, "--log-true"),
        (cli.plant.is_some(), "--plant"),
        (cli.torque_noise.is_some(), "--torque-noise"),
    ]
    .into_iter()
    .find_map(|(given, flag)| given.then_some(flag))
}

/// `--experiment excite`: the firmware follows the trajectory; the log is written.
fn excite(cli: &Cli) -> Result<i32, Error> {
    let others = [
        (cli.weights.is_some(), "--weights"),
        (
            cli.disturbed,
            "--disturbed (give the true arm with --plant, --torque-noise)",
        ),
        (cli.trace.is_some(), "--trace"),
        (cli.sketch.is_some(), "--sketch"),
        (cli.report, "--report"),
    ];
    if let Some((_, flag)) = others.iter().find(|(given, _)| *given) {
        return Err(Error::input(format!(
            "error: {flag} is not an option of --experiment excite"
        )));
    }
    let (Some(traj), Some(log)) = (&cli.trajectory, &cli.log) else {
        return Err(Error::input(
            "error: --experiment excite needs --trajectory TRAJ.csv and --log LOG.csv",
        ));
    };
    if log.is_dir() {
        return Err(Error::input(format!(
            "error: --log {}: is a folder; give a file name",
            log.display()
        )));
    }
    if let Some(s) = cli.torque_noise {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Error::input(format!(
                "error: --torque-noise: expected a σ ≥ 0 (N·m), got {s}"
            )));
        }
    }
    if cli.encoder_bits > 30 {
        return Err(Error::input(format!(
            "error: --encoder-bits: expected 0 (exact) to 30, got {}",
            cli.encoder_bits
        )));
    }
    let opts = excite::ExciteOptions {
        trajectory: excite::read_fourier(traj)?,
        plant: cli.plant.clone(),
        duration: cli.duration,
        encoder_bits: (cli.encoder_bits > 0).then_some(cli.encoder_bits),
        torque_noise: cli.torque_noise.map(|s| (s, cli.seed)),
        keep: cli.keep.clone(),
    };
    let run = excite::run(&cli.model, &opts)?;
    let csv = excite::log_csv(&run, cli.log_true);
    arm_codegen::write_all_or_nothing(&[(log.as_path(), csv.as_str())])
        .map_err(|(p, e)| Error::input(format!("error: --log {}: {e}", p.display())))?;
    let text = if cli.json {
        format!("{}\n", run.json())
    } else {
        run.text()
    };
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            return Err(Error::input(format!("error: writing to stdout: {e}")));
        }
    }
    Ok(if run.failed.is_empty() { 0 } else { 3 })
}
