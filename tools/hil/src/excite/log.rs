//! The excitation log, LOG.csv: `#` comment lines stating how it was made, then a header row
//! and one row per tick, SI units:
//!
//! - `t`: the tick's start (s), tick k at k · sample period (the firmware samples a few
//!   microseconds after it, when its interrupt has run);
//! - `q1`…`qn`: the angles the firmware read (rad or m, at the encoders' resolution), as the
//!   firmware reports them;
//! - `tau1`…`taun`: the torques it commanded (N·m or N), before the plant's torque noise and
//!   limits;
//! - with the true angles asked for, `q_true1`…`q_truen`: the plant's angles at the tick's
//!   start, unquantised; and `t_tau`: when the row's torques came out (s). They act from
//!   then until the next row's come out (zero-order hold), so the torque acting at a row's
//!   `t` is the previous row's: the firmware's computing time (a few ms) is a real delay.
//!
//! Numbers are printed in the shortest form that reads back to the same float (f32 for what
//! the firmware reported, f64 for the plant).

use std::fmt::Write as _;

use super::ExciteRun;

/// The comment lines of the log.
fn comments(run: &ExciteRun) -> String {
    let o = &run.options;
    let f = &o.trajectory;
    let mut c = String::new();
    let _ =
        writeln!(
        c,
        "# armgen-hil excite: {} on the ATmega328P at 16 MHz in simavr, the plant {} on the host",
        run.model,
        run.plant
            .as_ref()
            .map_or("= the model".to_string(), |p| format!("from {}", p.display()))
    );
    let _ = writeln!(
        c,
        "# trajectory: Fourier series, period {} s, {} harmonics; law: tau = ID(q, qd_ref, qdd_ref + Kp (q_ref - q) + Kd (qd_ref - qd)), Kp = {} 1/s^2, Kd = {} 1/s, qd by differencing",
        f.period,
        f.a.first().map_or(0, Vec::len),
        run.gains.0,
        run.gains.1
    );
    let sensors = o
        .encoder_bits
        .map_or("exact angles".to_string(), |b| format!("{b}-bit encoders"));
    let noise = o.torque_noise.map_or("none".to_string(), |(s, seed)| {
        format!("Gaussian sigma {s} N·m per joint and tick (seed {seed})")
    });
    let limits = run.torque_limits.as_ref().map_or("none".to_string(), |l| {
        l.iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    });
    let _ = writeln!(
        c,
        "# sample period {} s, {} ticks; {sensors}; torque noise {noise}; torque limits {limits} ({} clamped)",
        run.period,
        run.samples.len(),
        run.hil.clamped
    );
    let _ = writeln!(
        c,
        "# columns: t tick start (s); q measured by the firmware (rad or m); tau commanded (N·m or N), before noise and limits; q_true the plant's angles at the tick start; t_tau when the row's torques came out (s)"
    );
    let (d0, d1) = run
        .samples
        .iter()
        .map(|s| s.t_tau - s.t)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        });
    let _ = writeln!(
        c,
        "# timing: a row's tau is put out {:.2}..{:.2} ms after its t and held until the next row's: the torque acting at t is the previous row's",
        d0 * 1e3,
        d1 * 1e3
    );
    c
}

/// LOG.csv of `run`; `with_true`: the plant's angles in extra columns `q_true1`….
pub fn log_csv(run: &ExciteRun, with_true: bool) -> String {
    let n = run.samples.first().map_or(0, |s| s.q.len());
    let mut out = comments(run);
    let mut header = vec!["t".to_string()];
    header.extend((1..=n).map(|j| format!("q{j}")));
    header.extend((1..=n).map(|j| format!("tau{j}")));
    if with_true {
        header.extend((1..=n).map(|j| format!("q_true{j}")));
        header.push("t_tau".into());
    }
    let _ = writeln!(out, "{}", header.join(","));
    for s in &run.samples {
        // The tick's start, rounded to the nanosecond (k · period in binary is not exact).
        let mut row = vec![format!("{}", (s.t * 1e9).round() / 1e9)];
        row.extend(s.q.iter().chain(&s.tau).map(|v| v.to_string()));
        if with_true {
            row.extend(s.q_true.iter().map(|v| v.to_string()));
            row.push(format!("{}", (s.t_tau * 1e9).round() / 1e9));
        }
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}
