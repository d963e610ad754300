//! Cycle budgets of the paper's arm on the ATmega328P (issue 5), from simulation: runs the
//! benchmark `bench/avr/sofyan3dof_cycles.c` with `../shared/tools/avr-cycles` (avr-gcc -Os,
//! simavr) against the float header and fails when a function's largest cycle count over the
//! sweep exceeds its budget. Cycle counts in simulation are deterministic, so this is a
//! regression test, not a timing test.
//!
//! The budgets are the `"name <= N"` labels of the benchmark (one place for the numbers; the
//! tool itself also fails the run on them); this test checks that every budget the issue
//! names is there and met, and prints the table (`--nocapture`).
//!
//! Without the tools (avr-gcc, avr-libc, simavr's headers and library, libelf, pkg-config)
//! the test prints why it skips and passes; with `ARMGEN_REQUIRE_AVR=1` (set by .ci/run,
//! which installs them) it fails instead. It never installs anything itself.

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

/// What is missing to run avr-cycles (the script `tool` and what it needs), if anything.
fn missing_tools(tool: &Path) -> Option<String> {
    let runs = |cmd: &str, arg: &str| {
        Command::new(cmd)
            .arg(arg)
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !tool.exists() {
        return Some(format!("{} is missing", tool.display()));
    }
    let mut missing = Vec::new();
    if !runs("avr-gcc", "--version") {
        missing.push("gcc-avr");
    }
    for (file, package) in [
        ("/usr/lib/avr/include/avr/io.h", "avr-libc"),
        ("/usr/include/simavr/sim_avr.h", "libsimavr-dev"),
        ("/usr/include/libelf.h", "libelf-dev"),
    ] {
        if !Path::new(file).exists() {
            missing.push(package);
        }
    }
    if !runs("pkg-config", "--version") {
        missing.push("pkg-config");
    }
    if !runs("perl", "-v") {
        missing.push("perl");
    }
    (!missing.is_empty()).then(|| format!("missing {}", missing.join(", ")))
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

#[test]
fn cycle_budgets_on_the_atmega328p() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let tool = root.join("../shared/tools/avr-cycles/avr-cycles.sh");
    if let Some(why) = missing_tools(&tool) {
        arm_tests::skip_unless_required(
            "ARMGEN_REQUIRE_AVR",
            &format!("avr-cycles cannot run: {why} (install gcc-avr avr-libc binutils-avr libsimavr-dev libelf-dev pkg-config)"),
        );
        return;
    }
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
    let cache = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("avr-cycles-cache");
    let output = Command::new("bash")
        .arg(&tool)
        .args(["-O", "Os"])
        .arg(&bench)
        .arg("--")
        .arg(format!("-I{}", headers.display()))
        .env("AVR_CYCLES_CACHE", &cache)
        .output()
        .expect("run avr-cycles");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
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
        output.status.success(),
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
    let text = "== -Os ==\n  flash   9794 B of 32256 (Uno, 512 B bootloader)   static RAM   420 B of 2048\n  gravity                      4072..4256    cycles     266.0 us  stack  35 B  n=10  mean=4131.2\n  control tick after set_reference 3409..3556    cycles     222.2 us  stack   6 B  n=10  mean=3489.1\n  lqr_step                     11963         cycles     747.7 us  stack  37 B  n=1\n  total 1095495 cycles simulated, peak stack 163 B (SP min 0x085c)\n";
    let r = rows(text);
    assert_eq!(r.len(), 3, "{r:?}");
    assert_eq!(r["gravity"], (4072, 4256));
    assert_eq!(r["control tick after set_reference"], (3409, 3556));
    assert_eq!(r["lqr_step"], (11963, 11963));
    let b = budgets("CYC_MEASURE(\"gravity <= 4500\", f()); CYC_MEASURE(\"other\", g());");
    assert_eq!(b.len(), 1);
    assert_eq!(b["gravity"], 4500);
}
