//! Firmware in the loop: the Arduino sketch, built for the ATmega328P and run in simavr
//! against the simulated arm, meets the paper's waypoint requirement (1 cm per axis) nominal
//! and disturbed with no deadline miss, follows the host simulation of the same experiment
//! to within 1 mm; a broken firmware is caught; the cycles per tick agree with the AVR
//! benchmark's per-call counts; the build uses the Makefile's flags.

use std::path::{Path, PathBuf};
use std::process::Command;

use armgen_hil::experiment::{self, Kind, Options, HOST_TOLERANCE, WAYPOINT_TOLERANCE};
use armgen_hil::firmware;
use armgen_hil::sim::F_CPU;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn model() -> PathBuf {
    root().join("models/sofyan3dof.ron")
}

/// The paper arm's report-section runs (waypoints nominal and disturbed, the step test),
/// made once: the waypoint test and the section's test read the same runs.
fn paper_section_runs() -> &'static experiment::SectionRuns {
    static RUNS: std::sync::OnceLock<experiment::SectionRuns> = std::sync::OnceLock::new();
    RUNS.get_or_init(|| experiment::section_runs(&model(), None).unwrap())
}

fn options(kind: Kind, disturbed: bool) -> Options {
    Options {
        kind,
        weights: None,
        disturbed,
        sketch: None,
        keep: None,
        step_duration: None,
    }
}

/// A fresh temporary folder, removed when the test drops it.
fn scratch(label: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("armgen-hil-test-{label}-"))
        .tempdir()
        .unwrap()
}

/// A copy of the example sketch folder with `edit` applied to its control loop, in a
/// temporary folder (returned, to be kept alive while the sketch is used).
fn broken_sketch(label: &str, edit: impl Fn(&str) -> String) -> (tempfile::TempDir, PathBuf) {
    let scratch = scratch(label);
    let dir = scratch.path().join("sofyan3dof");
    std::fs::create_dir_all(&dir).unwrap();
    let src = root().join("generated/c/sofyan3dof");
    for f in ["sofyan3dof.ino", "sofyan3dof.h"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let looped = std::fs::read_to_string(src.join("armgen_loop.h")).unwrap();
    let edited = edit(&looped);
    assert_ne!(edited, looped, "the edit must change the loop");
    std::fs::write(dir.join("armgen_loop.h"), edited).unwrap();
    (scratch, dir)
}

#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn waypoints_with_the_firmware_in_the_loop_meet_one_centimetre() {
    let experiment::SectionRuns::Ran {
        waypoints: Ok((nominal, disturbed_run)),
        ..
    } = paper_section_runs()
    else {
        panic!("the paper arm's waypoint runs did not run");
    };
    for (disturbed, o) in [(false, nominal), (true, disturbed_run)] {
        println!("{}", o.text());
        assert_eq!(o.rows.len(), 7);
        for (f, _) in &o.rows {
            for (axis, e) in f.error().iter().enumerate() {
                assert!(
                    *e <= WAYPOINT_TOLERANCE,
                    "disturbed {disturbed}: waypoint {} axis {axis}: {e} m",
                    f.name
                );
            }
        }
        assert_eq!(o.deadline_misses(), 0, "disturbed {disturbed}");
        assert_eq!(o.runs[0].firmware.firmware_overruns, 0);
        // Every tick ran: 1950 periods of 10 ms, each with its torques out in time.
        let run = &o.runs[0].firmware;
        assert_eq!(run.trajectory.t.len(), 1951);
        assert_eq!(run.tick_cycles.len(), 1950);
        assert!(
            o.gap() <= HOST_TOLERANCE,
            "disturbed {disturbed}: the firmware's path is {} mm from the host's",
            o.gap() * 1e3
        );
        // A tick is a real share of the period, and well inside it.
        let c = o.cycles_per_tick();
        assert!(c.min > 1000 && (c.max as f64) < 0.5 * 0.01 * F_CPU, "{c:?}");
        assert!(o.failed.is_empty(), "{:?}", o.failed);
        assert!(o.flash_bytes < 32256 && o.ram_bytes < 2048);
    }
}

/// A sign flipped in the feedback (u = G + K e) drives the arm away: the runner reports the
/// divergence from the host run and the missed waypoints, and exits 3.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn a_flipped_gain_sign_is_caught() {
    let (_scratch, sketch) = broken_sketch("flipped", |s| {
        s.replace("u[i] = g_ref[i] - feedback;", "u[i] = g_ref[i] + feedback;")
    });
    let mut opts = options(Kind::Waypoints, false);
    opts.sketch = Some(sketch.clone());
    match experiment::run(&model(), &opts) {
        Ok((o, _)) => {
            println!("{}", o.text());
            assert!(o.gap() > 0.01, "gap {}", o.gap());
            assert!(o.failed.iter().any(|f| f.contains("departs from the host")));
            assert!(o.failed.iter().any(|f| f.contains("missed by")));
        }
        // Or the arm was driven where the model cannot go on (a singular M): also caught.
        Err(e) => assert_eq!(e.status, 3, "{}", e.message),
    }
    let out = Command::new(env!("CARGO_BIN_EXE_armgen-hil"))
        .arg(model())
        .args(["--experiment", "waypoints", "--sketch"])
        .arg(&sketch)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{out:?}");
}

/// A tick that takes longer than the period (a 12 ms busy wait in the loop) misses its
/// deadlines: the runner counts them, the firmware's own overrun counter agrees, exit 3.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn an_overrunning_tick_is_caught() {
    let (_scratch, sketch) = broken_sketch("overrun", |s| {
        s.replace(
            "  armgen_control(x, u);\n",
            "  armgen_control(x, u);\n  _delay_ms(12);\n",
        )
        .replace(
            "#include <stdint.h>\n",
            "#include <stdint.h>\n#include <util/delay.h>\n",
        )
    });
    let mut opts = options(Kind::Step, false);
    opts.sketch = Some(sketch.clone());
    let (o, _) = experiment::run(&model(), &opts).unwrap();
    println!("{}", o.text());
    let run = &o.runs[0].firmware;
    assert!(
        run.deadline_misses > 10,
        "{} deadline misses",
        run.deadline_misses
    );
    assert!(run.firmware_overruns > 0);
    assert!(o.failed.iter().any(|f| f.contains("deadline misses")));
    // The delay shows in the cycles per tick: more than the period.
    assert!(o.cycles_per_tick().min as f64 > 0.01 * F_CPU);
}

fn avr_cycles_row(text: &str, label: &str) -> (u64, u64) {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}` row:\n{text}"));
    let counts = line[line.find(label).unwrap() + label.len()..]
        .split_whitespace()
        .next()
        .unwrap();
    let (a, b) = counts.split_once("..").unwrap_or((counts, counts));
    (a.parse().unwrap(), b.parse().unwrap())
}

/// The step program's control computation is the header's control tick (measured per call
/// by the AVR benchmark, bench/avr/sofyan3dof_cycles.c through tools/avr-cycles) plus the
/// velocity differencing of the loop; the tick adds the mailbox I/O and the wake-up, which
/// are reported separately. Step of joint 1 under the model's default weights: the firmware
/// and the host run agree (same rise and settling times, within 1 mm).
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn tick_cycles_agree_with_the_avr_benchmark() {
    let (o, a) = experiment::run(&model(), &options(Kind::Step, false)).unwrap();
    println!("{}", o.text());
    let (joint, f, h) = &o.steps[0];
    assert_eq!(*joint, 0);
    assert_eq!(f.rise_time, h.rise_time);
    assert_eq!(f.settling_time, h.settling_time);
    assert!(o.runs[0].gap <= HOST_TOLERANCE, "gap {}", o.runs[0].gap);

    let scratch = scratch("bench");
    let dir = scratch.path();
    let header = arm_codegen::emit::c::emit(
        &a,
        &arm_codegen::emit::c::COptions {
            precision: arm_codegen::emit::Precision::F32,
        },
    )
    .unwrap();
    std::fs::write(dir.join("sofyan3dof.h"), header).unwrap();
    let out = Command::new("bash")
        .arg(root().join("tools/avr-cycles/avr-cycles"))
        .args(["-O", "Os"])
        .arg(root().join("bench/avr/sofyan3dof_cycles.c"))
        .arg("--")
        .arg(format!("-I{}", dir.display()))
        .env("AVR_CYCLES_CACHE", dir.join("cache"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (bench_min, bench_max) = avr_cycles_row(&text, "control tick after set_reference");
    let control = o.runs[0].firmware.control_cycles.clone();
    let spread = experiment::Spread::of(&control);
    println!(
        "benchmark control tick {bench_min}..{bench_max}; in the loop: control {spread:?}, tick {:?}",
        o.cycles_per_tick()
    );
    // Float operations take a data-dependent number of cycles (the benchmark's ten inputs
    // span 3 409..3 556), so the medians are compared: the loop's computation is the control
    // tick plus the differencing of three velocities (three float subtractions and
    // multiplications and the copies, under 1 500 cycles).
    assert!(
        spread.median >= bench_min && spread.median <= bench_max + 1500,
        "{spread:?} vs {bench_min}..{bench_max}"
    );
    // The I/O and wake-up around it, tick by tick of the same run: a few hundred cycles.
    for r in &o.runs {
        assert_eq!(
            r.firmware.tick_cycles.len(),
            r.firmware.control_cycles.len()
        );
    }
    let io = o.io_cycles();
    assert!(
        io.min > 0 && io.max < 1000,
        "I/O and scheduling {io:?} cycles"
    );
}

/// The runner compiles the sketch with tools/arduino-build/Makefile's flags.
#[test]
fn makefile_flags_agree() {
    let make = std::fs::read_to_string(root().join("tools/arduino-build/Makefile")).unwrap();
    let var = |name: &str| -> Vec<String> {
        let line = make
            .lines()
            .find(|l| l.starts_with(name) && l[name.len()..].trim_start().starts_with(":="))
            .unwrap_or_else(|| panic!("no {name} in the Makefile"));
        let mut words: Vec<String> = line
            .split_once(":=")
            .unwrap()
            .1
            .split_whitespace()
            .map(String::from)
            .collect();
        // Continuation lines.
        if words.last().is_some_and(|w| w == "\\") {
            words.pop();
            let rest = make.lines().skip_while(|l| *l != line).nth(1).unwrap();
            words.extend(rest.split_whitespace().map(String::from));
        }
        words
    };
    let own = |f: &[&str]| f.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut target = var("TARGET");
    target[0] = target[0].replace("$(MCU)", "atmega328p");
    assert_eq!(target, own(firmware::TARGET));
    assert_eq!(var("C_FLAGS"), own(firmware::C_FLAGS));
    let mut cxx = var("CXX_FLAGS");
    let fix = var("CXX_FIX");
    let at = cxx
        .iter()
        .position(|w| w == "$(CXX_FIX)")
        .expect("CXX_FIX in CXX_FLAGS");
    cxx.splice(at..=at, fix);
    assert_eq!(cxx, own(firmware::CXX_FLAGS));
    let mut ld = var("LD_FLAGS");
    for w in &mut ld {
        if w == "-mmcu=$(MCU)" {
            *w = "-mmcu=atmega328p".into();
        }
    }
    assert_eq!(ld, own(firmware::LD_FLAGS));
}

/// Bad input: one clear message and exit 2.
#[test]
fn bad_input_exits_2() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_armgen-hil"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let m = model();
    let m = m.to_str().unwrap();
    let (code, err) = run(&[m, "--experiment", "jump"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("expected step, waypoints or excite"), "{err}");
    let (code, err) = run(&[m, "--experiment", "waypoints", "--weights", "initial"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--weights is for the step test"), "{err}");
    let (code, err) = run(&[m, "--experiment", "step", "--weights", "nope"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("weight set `nope` is not defined"), "{err}");
    let (code, err) = run(&["/nonexistent/arm.ron"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("/nonexistent/arm.ron"), "{err}");
    let pendulum = root().join("models/pendulum.ron");
    let (code, err) = run(&[pendulum.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
}

/// `--json` gives one object with the figures; `--trace` writes one row per tick.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn json_and_trace() {
    let scratch = scratch("json");
    let dir = scratch.path();
    let trace = dir.join("run.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_armgen-hil"))
        .arg(model())
        .args(["--experiment", "waypoints", "--json", "--trace"])
        .arg(&trace)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "cycles_per_tick",
        "deadline_misses",
        "flash_bytes",
        "ram_bytes",
        "rows",
        "cpu_load",
        "host_gap",
        "speed",
    ] {
        assert!(v.get(key).is_some(), "no `{key}` in {v}");
    }
    for k in ["min", "median", "max"] {
        assert!(v["cycles_per_tick"][k].as_u64().unwrap() > 0);
    }
    assert_eq!(v["deadline_misses"], 0);
    let csv = std::fs::read_to_string(&trace).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 1951);
    assert!(lines[0].starts_with("run,t,q1,q2,q3,qd1"));
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
}

/// The report's section (`armgen-hil MODEL --report`, which `armgen report` embeds): both
/// waypoint runs and the step test, firmware beside host, the CPU load. (Determinism is
/// checked on the two-joint arm below: the same runner, a fifth of the simulated time.)
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn report_section() {
    let md = experiment::render_section(paper_section_runs());
    println!("{md}");
    assert_eq!(md.matches("| 5 place |").count(), 1);
    assert!(md.contains("| θ1 |"));
    assert!(md.contains("| waypoints, nominal |") && md.contains("| waypoints, disturbed |"));
    assert!(md.contains(
        "meets every waypoint within 1 cm, nominal and disturbed, with no deadline miss"
    ));
    assert!(!md.contains("NaN") && !md.contains("-0.000"));
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// A two-joint arm that is not the paper's (no IK, no waypoints; fixtures/planar2_lqr.ron)
/// runs in the loop: each joint's step, firmware beside the host simulation, with no
/// deadline miss; the firmware holds the target the host's step test sets.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn a_two_joint_arm_runs_in_the_loop() {
    let mut opts = options(Kind::Step, false);
    opts.step_duration = Some(2.0);
    let (o, a) = experiment::run(&fixture("planar2_lqr.ron"), &opts).unwrap();
    println!("{}", o.text());
    assert_eq!(a.model.dof(), 2);
    assert_eq!(o.steps.len(), 2);
    assert_eq!(o.deadline_misses(), 0);
    assert!(o.failed.is_empty(), "{:?}", o.failed);
    assert!(o.gap() <= HOST_TOLERANCE, "gap {} m", o.gap());
    for ((j, f, h), pair) in o.steps.iter().zip(&o.runs) {
        assert_eq!(f.rise_time, h.rise_time, "joint {j}");
        // The firmware's run ends where the host's does (the target it was given).
        let (fq, hq) = (
            pair.firmware.trajectory.q.last().unwrap()[*j],
            pair.host.q.last().unwrap()[*j],
        );
        assert!((fq - hq).abs() < 1e-3, "joint {j}: {fq} vs {hq}");
    }
    // 2 s at 100 Hz per joint.
    assert_eq!(o.runs[0].firmware.tick_cycles.len(), 200);
}

/// The same arm at 5 kHz (fixtures/planar2_fast.ron): its tick does not fit the 0.2 ms
/// period's 3 200 cycles. The runner says so before the experiment, with the budget, the
/// measured cycles (those of the same controller measured at 100 Hz, where it fits) and a
/// period that fits, and exits 2.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn a_controller_over_the_tick_budget_is_refused_with_the_figures() {
    let out = Command::new(env!("CARGO_BIN_EXE_armgen-hil"))
        .arg(fixture("planar2_fast.ron"))
        .args(["--experiment", "step"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(out.stdout.is_empty());
    assert!(
        err.contains("planar2_fast.ron")
            && err.contains("does not fit the ATmega328P's tick budget")
            && err.contains("a tick has 3200 cycles at 16 MHz"),
        "{err}"
    );
    let number_after = |key: &str| -> f64 {
        let at = err
            .find(key)
            .unwrap_or_else(|| panic!("no `{key}` in {err}"))
            + key.len();
        err[at..]
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let cycles = number_after("the firmware's tick takes ");
    let period = number_after("set controller.sample_period to at least ");
    assert!(cycles > 3200.0, "{err}");
    assert!(period * F_CPU >= cycles && period < 0.01, "{err}");
    // The same controller at 100 Hz, where it fits: its ticks take what the refusal says.
    let mut opts = options(Kind::Step, false);
    opts.step_duration = Some(0.5);
    let (o, _) = experiment::run(&fixture("planar2_lqr.ron"), &opts).unwrap();
    let c = o.cycles_per_tick();
    assert!(
        cycles >= c.median as f64 && cycles <= 1.1 * c.max as f64,
        "{cycles} against {c:?} at 100 Hz"
    );
}

/// The report's section for a model without a waypoint test: the step test and the CPU
/// table, and why there is no waypoint run; the same text on a second run (deterministic).
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn report_section_of_a_model_without_waypoints() {
    let md = experiment::report_section(&fixture("planar2_lqr.ron"), None).unwrap();
    println!("{md}");
    assert!(md.contains("No waypoint test with the firmware in the loop:"));
    assert!(md.contains("| θ1 |") && md.contains("| θ2 |") && !md.contains("| θ3 |"));
    assert!(md.contains("| step |") && !md.contains("| waypoints, nominal |"));
    assert!(md.contains("settles every joint's step"), "{md}");
    let again = experiment::report_section(&fixture("planar2_lqr.ron"), None).unwrap();
    assert_eq!(md, again, "deterministic");
    let md = experiment::report_section(&fixture("planar2_fast.ron"), None).unwrap();
    assert!(
        md.starts_with("Not run: ") && md.contains("tick budget"),
        "{md}"
    );
}

/// The Panda (7 joints) at 1 kHz (fixtures/panda_1khz.ron, naming models/panda.urdf): its
/// tick does not fit 1 ms; refused with the figures, exit 2.
#[test]
#[cfg_attr(
    not(all(has_simavr, has_avr_toolchain)),
    ignore = "needs libsimavr-dev, libelf-dev, pkg-config, gcc-avr, avr-libc, binutils-avr and arduino-core-avr"
)]
fn the_panda_at_1_khz_is_refused_with_the_figures() {
    let out = Command::new(env!("CARGO_BIN_EXE_armgen-hil"))
        .arg(fixture("panda_1khz.ron"))
        .args(["--experiment", "step"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("does not fit the ATmega328P's tick budget")
            && err.contains("a tick has 16000 cycles at 16 MHz")
            && err.contains("set controller.sample_period to at least"),
        "{err}"
    );
}
