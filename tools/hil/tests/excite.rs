//! The excitation experiment: the firmware on the simulated ATmega328P evaluates the Fourier
//! series as the host does (to float precision), commands the computed-torque law it states,
//! tracks the trajectory on the paper's arm (nominal, and a true arm with ±20 % link masses,
//! a 50 g payload and torque noise), and the log has the identification's columns, one row
//! per tick, with the angles at the encoders' resolution. Bad input exits 2.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use arm_codegen::analyze;
use arm_codegen::control::simulate::with_payload;
use arm_codegen::identify::Fourier;
use arm_codegen::program::Inputs;
use armgen_hil::excite::{self, reference, ExciteOptions, ExciteRun};
use armgen_hil::experiment;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn model() -> PathBuf {
    root().join("models/sofyan3dof.ron")
}

/// A 3-harmonic trajectory of period 2 s for the paper's arm, starting at rest: for each
/// joint Σ_k a_jk = 0 (q̇(0) = 0) and Σ_k k b_jk = 0 (q̈(0) = 0), so the arm, released at
/// rest at q(0), has nothing to catch up with.
fn trajectory() -> Fourier {
    Fourier {
        period: 2.0,
        q0: vec![0.0, 0.4, 1.2],
        a: vec![
            vec![0.6, -0.4, -0.2],
            vec![-0.3, 0.5, -0.2],
            vec![0.5, -0.2, -0.3],
        ],
        b: vec![
            vec![0.2, 0.2, -0.2],
            vec![0.4, -0.2, 0.0],
            vec![-0.3, 0.0, 0.1],
        ],
    }
}

/// The same trajectory as the comment lines of `armgen excite`'s CSV (what armgen-hil reads).
fn trajectory_csv(f: &Fourier) -> String {
    let join = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let mut s = format!(
        "# an excitation trajectory\n# period = {}\n# harmonics = {}\n# joints = {}\n# q0 = {}\n",
        f.period,
        f.a[0].len(),
        f.q0.len(),
        join(&f.q0)
    );
    for j in 0..f.q0.len() {
        s += &format!("# a{} = {}\n", j + 1, join(&f.a[j]));
        s += &format!("# b{} = {}\n", j + 1, join(&f.b[j]));
    }
    s + "t,q1,q2,q3\n"
}

fn options(duration: f64) -> ExciteOptions {
    ExciteOptions {
        trajectory: trajectory(),
        plant: None,
        duration: Some(duration),
        encoder_bits: Some(12),
        torque_noise: None,
        keep: None,
    }
}

/// The nominal run (2 s, the plant is the model), made once for the tests that read it.
fn nominal_run() -> &'static ExciteRun {
    static RUN: OnceLock<ExciteRun> = OnceLock::new();
    RUN.get_or_init(|| excite::run(&model(), &options(2.0)).unwrap())
}

/// Each quantity's scale: the sum of its terms' magnitudes (|q0| + Σ |a|+|b| / (kω) for q,
/// Σ |a|+|b| for q̇, Σ kω (|a|+|b|) for q̈), per joint.
fn scales(f: &Fourier, j: usize) -> [f64; 3] {
    let w = std::f64::consts::TAU / f.period;
    let mut s = [f.q0[j].abs(), 0.0, 0.0];
    for (k, (a, b)) in f.a[j].iter().zip(&f.b[j]).enumerate() {
        let (kw, m) = ((k + 1) as f64 * w, a.abs() + b.abs());
        s[0] += m / kw;
        s[1] += m;
        s[2] += m * kw;
    }
    s
}

/// The firmware's q_ref, q̇_ref, q̈_ref at every tick equal the series in double precision
/// (at t = k · 10 ms) to 10⁻⁶ of each quantity's scale: float's unit roundoff 6·10⁻⁸ over
/// the ~2K+1 rounded operations per quantity, sinf/cosf's error, the angle's conversion to
/// float (≤ 2⁻²⁴ π rad) and the phase step's rounding (≤ 0.5 of 2³² counts per tick, 1.5·10⁻⁷
/// rad after 200 ticks) together stay well below it.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn the_firmware_evaluates_the_series_as_the_host_does() {
    let run = nominal_run();
    println!("{}", run.text());
    let f = trajectory();
    assert_eq!(run.samples.len(), 200);
    let mut worst = [0.0f64; 3];
    for (k, s) in run.samples.iter().enumerate() {
        assert!((s.t - k as f64 * 0.01).abs() < 1e-12);
        let host = reference(&f, s.t);
        for j in 0..3 {
            let firmware = [s.q_ref[j], s.qd_ref[j], s.qdd_ref[j]];
            for (i, scale) in scales(&f, j).iter().enumerate() {
                let e = (f64::from(firmware[i]) - host[i][j]).abs() / scale;
                worst[i] = worst[i].max(e);
                assert!(e < 1e-6, "tick {k} joint {j} derivative {i}: {e}");
            }
        }
    }
    println!("worst relative error of q_ref, qd_ref, qdd_ref: {worst:?}");
}

/// The torque the firmware commands is the law it states, evaluated on the host in double
/// precision from what the firmware measured: τ = ID(q, q̇_ref, q̈_ref + Kp (q_ref − q) +
/// Kd (q̇_ref − q̇)), q̇ the difference of successive measured angles over the period, to
/// 10⁻⁵ N·m (the float law's rounding: the torques are below 1 N·m, float's unit roundoff
/// 6·10⁻⁸).
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn the_commanded_torque_is_the_computed_torque_law() {
    let run = nominal_run();
    let (a, _) = experiment::load(&model(), None).unwrap();
    let id = a.functions.get("inverse_dynamics").unwrap();
    let (kp, kd) = run.gains;
    let mut previous: Vec<f64> = run.samples[0].q.iter().map(|&v| f64::from(v)).collect();
    let mut worst = 0.0f64;
    for s in &run.samples {
        let q: Vec<f64> = s.q.iter().map(|&v| f64::from(v)).collect();
        let f = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<f64>>();
        let (q_ref, qd_ref, qdd_ref) = (f(&s.q_ref), f(&s.qd_ref), f(&s.qdd_ref));
        let v: Vec<f64> = (0..3)
            .map(|i| {
                let qd = (q[i] - previous[i]) / run.period;
                qdd_ref[i] + kp * (q_ref[i] - q[i]) + kd * (qd_ref[i] - qd)
            })
            .collect();
        let mut tau = vec![0.0; 3];
        let inputs = Inputs {
            q: &q,
            qd: &qd_ref,
            qdd: &v,
            ..Default::default()
        };
        id.run_first(&inputs, &mut Vec::new(), &mut tau).unwrap();
        for i in 0..3 {
            let e = (f64::from(s.tau[i]) - tau[i]).abs();
            worst = worst.max(e);
            assert!(
                e < 1e-5,
                "t = {}: joint {i}: {} vs {}",
                s.t,
                s.tau[i],
                tau[i]
            );
        }
        previous = q;
    }
    println!("worst torque difference: {worst:e} N·m");
}

/// Tracking on the paper's arm. Nominal (the plant is the model): the computed-torque loop
/// is exact but for the 12-bit encoders (LSB 1.53 mrad, a velocity step of 0.15 rad/s in the
/// differenced velocity) and the torques' one-tick-partial delay: within 5 mrad (about 3
/// LSB). The true arm of the issue (link masses +20 %, −20 %, +20 %, a 50 g payload at the
/// tool, torque noise σ = 0.02 N·m): the model error against the loop's stiffness M·Kp
/// leaves an error the size of ΔG/(M Kp) — at the elbow ΔG ≈ (0.05 kg · 0.2 m + 0.056 kg ·
/// 0.107 m) · 9.81 m/s² ≈ 0.16 N·m against M₃₃ Kp ≈ 0.0032 kg·m² · 400 s⁻² ≈ 1.3 N·m/rad,
/// 0.12 rad: within 0.25 rad, five times the nominal error at least; no deadline miss in
/// either run.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn tracking_stays_bounded_on_the_paper_arm() {
    let run = nominal_run();
    let nominal = run.max_tracking_error();
    println!("{}", run.text());
    assert!(nominal.iter().all(|&e| e < 5e-3), "{nominal:?}");
    assert_eq!(run.hil.deadline_misses, 0);

    let (a, _) = experiment::load(&model(), None).unwrap();
    let mut truth = with_payload(&a.model, 0.05);
    for (link, scale) in truth.links.iter_mut().skip(1).zip([1.2, 0.8, 1.2]) {
        link.mass *= scale;
    }
    let plant = analyze(truth);
    let mut opts = options(2.0);
    opts.torque_noise = Some((0.02, 7));
    let disturbed = excite::run_on(&model(), &a, Some(&plant), &opts).unwrap();
    println!("{}", disturbed.text());
    let e = disturbed.max_tracking_error();
    assert!(e.iter().all(|&e| e < 0.25), "{e:?}");
    // The disturbance shows: the error is larger than the nominal run's.
    assert!(
        e.iter().zip(&nominal).any(|(d, n)| d > &(5.0 * n)),
        "{e:?} vs {nominal:?}"
    );
    assert_eq!(disturbed.hil.deadline_misses, 0);
    assert!(disturbed.failed.is_empty(), "{:?}", disturbed.failed);
}

/// The CLI writes the log: comment lines, the header `t,q1,q2,q3,tau1,tau2,tau3` (and the
/// true angles and the torques' time with --log-true), one row per tick of the run (1 s at 10 ms: 100), t at the
/// ticks, every measured angle a whole number of 12-bit encoder steps (2π/4096).
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn the_log_has_the_identification_columns_and_a_row_per_tick() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("traj.csv");
    std::fs::write(&traj, trajectory_csv(&trajectory())).unwrap();
    for (with_true, extra) in [(false, ""), (true, ",q_true1,q_true2,q_true3,t_tau")] {
        let log = dir.path().join("log.csv");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_armgen-hil"));
        cmd.arg(model())
            .args(["--experiment", "excite", "--duration", "1", "--trajectory"])
            .arg(&traj)
            .arg("--log")
            .arg(&log);
        if with_true {
            cmd.arg("--log-true");
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{out:?}");
        let stdout = String::from_utf8_lossy(&out.stdout);
        println!("{stdout}");
        assert!(stdout.contains("cycles per tick: "), "{stdout}");
        let text = std::fs::read_to_string(&log).unwrap();
        let mut lines = text.lines().skip_while(|l| l.starts_with('#'));
        assert_eq!(
            lines.next(),
            Some(format!("t,q1,q2,q3,tau1,tau2,tau3{extra}").as_str())
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 100);
        let lsb = std::f64::consts::TAU / 4096.0;
        for (k, r) in rows.iter().enumerate() {
            assert_eq!(r.len(), if with_true { 11 } else { 7 });
            assert!((r[0] - k as f64 * 0.01).abs() < 1e-9, "{r:?}");
            for q in &r[1..4] {
                // A float of a whole number of steps: within float rounding of one.
                let steps = q / lsb;
                assert!((steps - steps.round()).abs() < 1e-4, "{q} is {steps} steps");
            }
            if with_true {
                // The true angle within an encoder step of the measured one (the plant moves
                // a few µrad between the tick start and the firmware's sample).
                for j in 0..3 {
                    assert!((r[1 + j] - r[7 + j]).abs() <= 0.5 * lsb + 1e-4, "{r:?}");
                }
                // The torques come out within the tick, after the computation (> 1 000
                // cycles: 62.5 µs).
                assert!(r[10] > r[0] + 62.5e-6 && r[10] < r[0] + 0.01, "{r:?}");
            }
        }
    }
}

/// Bad input exits 2 with one clear message, before any firmware is built.
#[test]
fn bad_excitation_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("traj.csv");
    let log = dir.path().join("log.csv");
    let good = trajectory_csv(&trajectory());
    let hil = |text: &str, args: &[&str]| {
        std::fs::write(&traj, text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_armgen-hil"))
            .arg(model())
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let t = traj.to_str().unwrap();
    let l = log.to_str().unwrap();
    let excite = ["--experiment", "excite", "--trajectory", t, "--log", l];
    let bad = good.replace("# a2 = -0.3", "# a2 = x");
    let (code, err) = hil(&bad, &excite);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("traj.csv: line 8: `a2`: `x` is not a finite number"),
        "{err}"
    );
    // A trajectory for two joints on the three-joint arm.
    let two = "# period = 2\n# harmonics = 1\n# joints = 2\n# q0 = 0,0\n# a1 = 1\n# b1 = 0\n# a2 = 1\n# b2 = 0\n";
    let (code, err) = hil(two, &excite);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("has 2 joints"), "{err}");
    let (code, err) = hil(&good, &excite[..4]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("needs --trajectory TRAJ.csv and --log LOG.csv"),
        "{err}"
    );
    let (code, err) = hil(&good, &["--experiment", "waypoints", "--log", l]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--log is an option of --experiment excite"),
        "{err}"
    );
    let mut short = excite.to_vec();
    short.extend(["--duration", "0.001"]);
    let (code, err) = hil(&good, &short);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--duration"), "{err}");
    assert!(!log.exists());
}

/// The excitation firmware goes through the same budget check as the other experiments: the
/// Panda at 1 kHz (tests/fixtures/panda_1khz.ron; 16 000 cycles a tick) is refused with
/// exit 2 and the figures, before the run.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn an_excitation_over_the_tick_budget_is_refused() {
    let panda = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/panda_1khz.ron");
    let mut opts = options(1.0);
    opts.trajectory = Fourier {
        period: 5.0,
        q0: vec![0.1; 7],
        a: vec![vec![0.1, -0.1]; 7],
        b: vec![vec![0.05, -0.025]; 7],
    };
    let e = excite::run(&panda, &opts).unwrap_err();
    assert_eq!((e.status, e.over_budget), (2, true), "{}", e.message);
    assert!(
        e.message.contains("a tick has 16000 cycles"),
        "{}",
        e.message
    );
}
