//! Cycle budgets of the paper's arm on the ATmega328P (issue 5), from simulation: runs the
//! benchmark `bench/avr/sofyan3dof_cycles.c` with the project's `tools/avr-cycles` (avr-gcc
//! -Os, simavr) against the float header and fails when a function's largest cycle count over
//! the sweep exceeds its budget. Cycle counts in simulation are deterministic, so this is a
//! regression test, not a timing test. The counter itself is calibrated against the
//! ATmega328P datasheet's instruction timings first (`counter_matches_the_datasheet`).
//!
//! The budgets are the `"name <= N"` labels of the benchmark (one place for the numbers; the
//! tool itself also fails the run on them); this test checks that every budget the issue
//! names is there and met, and prints the table (`--nocapture`).
//!
//! Without the tools (avr-gcc, avr-libc, simavr's headers and library, libelf, pkg-config)
//! the tests are ignored, with the reason, in cargo's summary (tests/build.rs sets `has_avr`
//! and `has_simavr`); with `ARMGEN_REQUIRE_AVR=1` (set by .ci/run, which installs them) a
//! missing tool fails the build instead. Nothing here installs anything.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The budgets the issue names, by benchmark label.
const BUDGETED: &[&str] = &[
    "gravity",
    "mass_coriolis_gravity",
    "control_step",
    "control tick after set_reference",
    "inverse_kinematics",
];

/// Runs `tools/avr-cycles/avr-cycles` on a test program; (success, stdout + stderr).
fn avr_cycles(test: &Path, cflags: &[String]) -> (bool, String) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let cache = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("avr-cycles-cache");
    let output = Command::new("bash")
        .arg(root.join("tools/avr-cycles/avr-cycles"))
        .args(["-O", "Os"])
        .arg(test)
        .arg("--")
        .args(cflags)
        .env("AVR_CYCLES_CACHE", &cache)
        .output()
        .expect("run avr-cycles");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    (output.status.success(), text)
}

/// The budgets in the benchmark's labels: `CYC_MEASURE("name <= N", ...)`.
fn budgets(source: &str) -> BTreeMap<String, u64> {
    let mut out = BTreeMap::new();
    for piece in source.split("CYC_MEASURE(\"").skip(1) {
        let label = &piece[..piece.find('"').expect("a closed label")];
        if let Some((name, n)) = label.split_once(" <= ") {
            out.insert(
                name.trim().to_string(),
                n.trim().parse().expect("a budget in cycles"),
            );
        }
    }
    out
}

/// One measured row of the tool's output: label → (min, max).
fn rows(output: &str) -> BTreeMap<String, (u64, u64)> {
    let mut out = BTreeMap::new();
    for line in output.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(at) = words.iter().position(|w| *w == "cycles") else {
            continue;
        };
        if at < 2 || words[0] == "total" {
            continue;
        }
        let count = words[at - 1];
        let (min, max) = count.split_once("..").unwrap_or((count, count));
        let (Ok(min), Ok(max)) = (min.parse(), max.parse()) else {
            continue;
        };
        out.insert(words[..at - 1].join(" "), (min, max));
    }
    out
}

/// The counter against the ATmega328P datasheet ("Instruction Set Summary"): the cycles of
/// known instruction sequences, the exit status and the printed values
/// (`tools/avr-cycles/tests/calibrate.c`, which returns 3 on purpose).
#[test]
#[cfg_attr(
    not(all(has_avr, has_simavr)),
    ignore = "needs gcc-avr, avr-libc, binutils-avr, libsimavr-dev, libelf-dev and pkg-config (see README, Run the tests)"
)]
fn counter_matches_the_datasheet() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let (ok, text) = avr_cycles(&root.join("tools/avr-cycles/tests/calibrate.c"), &[]);
    assert!(
        !ok,
        "the calibration program returns 3, which must fail the run:\n{text}"
    );
    assert!(text.contains("\nexit 3\n"), "no exit status:\n{text}");
    let measured = rows(&text);
    // nop 1; rjmp 2; lds 2 + sts 2; call 4 + ret 4 (22-bit PC on the ATmega328P: 2 bytes
    // pushed); mul 2 + clr 1.
    for (label, cycles) in [
        ("empty", 0),
        ("nop", 1),
        ("10 nop", 10),
        ("rjmp", 2),
        ("lds sts", 4),
        ("call ret", 8),
        ("mul clr", 3),
    ] {
        assert_eq!(
            measured.get(label),
            Some(&(cycles, cycles)),
            "`{label}` should take {cycles} cycles:\n{text}"
        );
    }
    let printed = printed(&text);
    assert_eq!(printed["in"], vec![1.5f32, -2.25, 1e-3], "{text}");
}

#[test]
#[cfg_attr(
    not(all(has_avr, has_simavr)),
    ignore = "needs gcc-avr, avr-libc, binutils-avr, libsimavr-dev, libelf-dev and pkg-config (see README, Run the tests)"
)]
fn cycle_budgets_on_the_atmega328p() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let bench = root.join("bench/avr/sofyan3dof_cycles.c");
    let source = std::fs::read_to_string(&bench).expect("read the benchmark");
    let budgets = budgets(&source);
    for name in BUDGETED {
        assert!(
            budgets.contains_key(*name),
            "{}: no budget label for `{name}` (write it as \"{name} <= N\")",
            bench.display()
        );
    }
    let headers = Path::new(env!("OUT_DIR")).join("float");
    let (ok, text) = avr_cycles(&bench, &[format!("-I{}", headers.display())]);
    println!("{text}");
    let measured = rows(&text);
    for (name, budget) in &budgets {
        let (min, max) = measured
            .get(name)
            .unwrap_or_else(|| panic!("avr-cycles printed no row for `{name}`:\n{text}"));
        assert!(
            max <= budget,
            "`{name}` takes {min}..{max} cycles on the ATmega328P (-Os), over its budget of {budget}:\n{text}"
        );
        println!("{name}: {min}..{max} cycles, budget {budget}: met");
    }
    assert!(
        ok,
        "avr-cycles failed (build error, crash, a failed status or a budget):\n{text}"
    );
    // What the AVR read from its flash tables (PROGMEM, memcpy_P) is the Rust constants,
    // rounded to float.
    let mut printed = printed(&text);
    let table: Vec<f32> = (0..arm_generated::sofyan3dof::GAIN_TABLE.len())
        .flat_map(|i| {
            printed
                .remove(&format!("gain_table{i}"))
                .unwrap_or_default()
        })
        .collect();
    printed.insert("gain_table".to_string(), table);
    let expected = arm_tests::sofyan3dof_control_tables();
    for (name, values) in expected {
        let got = printed
            .get(name)
            .unwrap_or_else(|| panic!("the benchmark printed no `{name}`:\n{text}"));
        assert_eq!(got.len(), values.len(), "`{name}`: entries");
        for (k, (g, v)) in got.iter().zip(&values).enumerate() {
            assert_eq!(
                *g, *v as f32,
                "`{name}`[{k}] read on the AVR is {g}, the Rust constant {v} rounds to {}",
                *v as f32
            );
        }
    }
}

/// The arrays the benchmark printed (`  name[i] = value`, "%.9g": exact for float), in order.
fn printed(output: &str) -> BTreeMap<String, Vec<f32>> {
    let mut out: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    for line in output.lines() {
        let Some((left, value)) = line.trim().split_once(" = ") else {
            continue;
        };
        let Some((name, index)) = left.strip_suffix(']').and_then(|l| l.split_once('[')) else {
            continue;
        };
        let (Ok(index), Ok(value)) = (index.parse::<usize>(), value.trim().parse::<f32>()) else {
            continue;
        };
        let entry = out.entry(name.to_string()).or_default();
        assert_eq!(entry.len(), index, "`{name}` printed out of order");
        entry.push(value);
    }
    out
}

#[test]
fn parses_the_tools_rows() {
    let text = "== -Os ==\n  flash   9794 B of 32256 (Uno, 512 B bootloader)   static RAM   420 B of 2048\n  gravity                                          4072..4256 cycles  266.0 us  n=10  mean=4131.2  budget 4500: met\n  control tick after set_reference                 3409..3556 cycles  222.2 us  n=10  mean=3489.1\n  lqr_step                                         11963 cycles  747.7 us  n=1  mean=11963.0\n  total 1095495 cycles simulated\nexit 0\n";
    let r = rows(text);
    assert_eq!(r.len(), 3, "{r:?}");
    assert_eq!(r["gravity"], (4072, 4256));
    assert_eq!(r["control tick after set_reference"], (3409, 3556));
    assert_eq!(r["lqr_step"], (11963, 11963));
    let b = budgets("CYC_MEASURE(\"gravity <= 4500\", f()); CYC_MEASURE(\"other\", g());");
    assert_eq!(b.len(), 1);
    assert_eq!(b["gravity"], 4500);
}
