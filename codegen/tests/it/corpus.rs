//! A generated corpus of bad, extreme and faulty input (issue 11), run through the whole
//! chain as a careless or hostile user would: load (parse + validate) → derive → emit (Rust
//! and C, f64 and f32) → compile every emitted file (one C translation unit per precision with
//! gcc, one Rust crate with rustc) → evaluate; and a deterministic share of the cases through
//! the `armgen` binary as well (check, emit, eval, lqr, simulate).
//!
//! The cases are mutations of the models in `models/` — every number replaced by an extreme
//! (0, −0, subnormal, huge, NaN, ±inf, negative), every string by an odd one (empty, `*/`,
//! newlines, duplicates of other names), lines deleted, duplicated or swapped, text truncated,
//! invalid UTF-8 inserted — and hand-written semantic extremes (joints that move no mass,
//! coincident axes, 0 or 1 waypoints, past the joint limit, huge axes). Seeded, so the corpus
//! is the same on every run.
//!
//! Asserted for every case: no panic; a rejected file gets one message naming the file and a
//! line:column (syntax) or a field path (validation); an accepted one derives, emits in both
//! languages and precisions (or refuses f32 with a message), and the emitted files compile;
//! the evaluated functions return finite numbers or a guard's reason. Through the binary: exit
//! status 0 or 2 (never 1, never 101), no NaN, inf or `null` on stdout, no temporary file
//! left beside an output, and `emit --rust A --c B` writes both or neither.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::Command;

use arm_codegen::emit::{c, rust, Precision};
use arm_codegen::model::Model;
use arm_codegen::program::Inputs;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const BASES: &[(&str, &str)] = &[
    ("pendulum", include_str!("../../../models/pendulum.ron")),
    ("planar2", include_str!("../../../models/planar2.ron")),
    ("sofyan3dof", include_str!("../../../models/sofyan3dof.ron")),
];

/// Numbers a careless or hostile user writes.
const NUMBERS: &[&str] = &[
    "0.0", "-0.0", "1e-320", "1e-300", "1e-12", "-1.0", "0.5", "1e6", "1e7", "1e308", "-1e308",
    "1e309", "NaN", "inf", "-inf", "3", "2.5e2",
];

/// Strings a careless or hostile user writes (RON-escaped).
const STRINGS: &[&str] = &[
    "",
    " ",
    "*/",
    "x */ #error boom /*",
    "two\\nlines",
    "tab\\there",
    "Arm",
    "base",
    "é",
    "1abc",
    "a-b",
    "name_with_a_very_long_tail_that_goes_on_and_on_and_on_and_on_and_on_and_on_and_on_and_on",
];

/// Spans of numeric literals and of string literals in RON text (comments included: a
/// mutation there is a valid case too).
/// Byte ranges of a text.
type Spans = Vec<(usize, usize)>;

fn literals(text: &str) -> (Spans, Spans) {
    let b = text.as_bytes();
    let (mut numbers, mut strings) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'"' {
            let start = i + 1;
            let mut j = start;
            while j < b.len() && b[j] != b'"' {
                if b[j] == b'\\' {
                    j += 1;
                }
                j += 1;
            }
            strings.push((start, j.min(b.len())));
            i = j + 1;
            continue;
        }
        let starts_number =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts_number && !after_word {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'E'))
                || (j < b.len() && matches!(b[j], b'+' | b'-') && matches!(b[j - 1], b'e' | b'E'))
            {
                j += 1;
            }
            numbers.push((i, j));
            i = j;
            continue;
        }
        i += 1;
    }
    (numbers, strings)
}

fn splice(text: &str, (a, b): (usize, usize), with: &str) -> Vec<u8> {
    let mut out = text.as_bytes()[..a].to_vec();
    out.extend_from_slice(with.as_bytes());
    out.extend_from_slice(&text.as_bytes()[b..]);
    out
}

/// One mutation of `text`, as bytes (some are not UTF-8), with a label for the summary.
fn mutate(rng: &mut StdRng, text: &str) -> (&'static str, Vec<u8>) {
    let (numbers, strings) = literals(text);
    let lines: Vec<&str> = text.lines().collect();
    match rng.gen_range(0..10) {
        0..=3 => {
            let span = numbers[rng.gen_range(0..numbers.len())];
            let with = NUMBERS[rng.gen_range(0..NUMBERS.len())];
            ("number", splice(text, span, with))
        }
        4 | 5 => {
            let span = strings[rng.gen_range(0..strings.len())];
            let with = STRINGS[rng.gen_range(0..STRINGS.len())];
            ("string", splice(text, span, with))
        }
        6 => {
            let k = rng.gen_range(0..lines.len());
            let mut l = lines.clone();
            match rng.gen_range(0..3) {
                0 => {
                    l.remove(k);
                }
                1 => l.insert(k, lines[k]),
                _ => l.swap(k, (k + 1) % lines.len()),
            }
            ("line", l.join("\n").into_bytes())
        }
        7 => {
            let at = rng.gen_range(0..text.len());
            let at = (0..=at)
                .rev()
                .find(|&k| text.is_char_boundary(k))
                .unwrap_or(0);
            ("truncated", text.as_bytes()[..at].to_vec())
        }
        8 => {
            let at = rng.gen_range(0..text.len());
            let at = (0..=at)
                .rev()
                .find(|&k| text.is_char_boundary(k))
                .unwrap_or(0);
            let junk: &[&[u8]] = &[b"\xff\xfe", b"(", b")", b",", b"\xef\xbb\xbf", b"\0", b"]"];
            let mut out = text.as_bytes()[..at].to_vec();
            out.extend_from_slice(junk[rng.gen_range(0..junk.len())]);
            out.extend_from_slice(&text.as_bytes()[at..]);
            ("bytes", out)
        }
        _ => {
            // Two number mutations at once.
            let s1 = numbers[rng.gen_range(0..numbers.len())];
            let once =
                String::from_utf8(splice(text, s1, NUMBERS[rng.gen_range(0..NUMBERS.len())]))
                    .expect("ASCII replacement");
            let (n2, _) = literals(&once);
            let s2 = n2[rng.gen_range(0..n2.len())];
            (
                "numbers",
                splice(&once, s2, NUMBERS[rng.gen_range(0..NUMBERS.len())]),
            )
        }
    }
}

/// A serial chain of `n` revolute joints (the joint limit's boundary cases).
fn chain(n: usize) -> String {
    let mut s = String::from("(name: \"chain\", description: \"chain\", gravity: (0.0, 0.0, -9.81), links: [(name: \"base\")");
    for k in 1..=n {
        s += &format!(", (name: \"l{k}\", mass: 1.0, com: (0.1, 0.0, 0.0))");
    }
    s += "], joints: [";
    for k in 1..=n {
        let parent = if k == 1 {
            "base".to_string()
        } else {
            format!("l{}", k - 1)
        };
        s += &format!("(name: \"j{k}\", parent: \"{parent}\", child: \"l{k}\", origin: (xyz: (0.2, 0.0, 0.0)), axis: (0.0, 0.0, 1.0)),");
    }
    s += &format!("], end_effector: (link: \"l{n}\", point: (0.2, 0.0, 0.0)))");
    s
}

/// Hand-written semantic extremes: (label, text).
fn extremes() -> Vec<(&'static str, String)> {
    let pendulum = BASES[0].1;
    let planar2 = BASES[1].1;
    let paper = BASES[2].1;
    let mut v: Vec<(&'static str, String)> = vec![
        ("massless", pendulum.replace("mass: 0.5", "mass: 0.0")),
        (
            "mass on axis",
            pendulum.replace("com: (0.4, 0.0, 0.0)", "com: (0.0, 0.0, 0.4)"),
        ),
        (
            "subnormal mass",
            pendulum.replace("mass: 0.5", "mass: 1e-320"),
        ),
        (
            "huge axis",
            pendulum.replace("axis: (0.0, 0.0, 1.0)", "axis: (0.0, 0.0, 1e200)"),
        ),
        (
            "tiny axis",
            pendulum.replace("axis: (0.0, 0.0, 1.0)", "axis: (0.0, 0.0, 1e-200)"),
        ),
        ("huge gravity", pendulum.replace("-9.81", "-1e308")),
        ("large gravity", pendulum.replace("-9.81", "-1e6")),
        (
            "armature only",
            pendulum
                .replace("mass: 0.5", "mass: 0.0")
                .replace("friction: 0.01", "friction: 0.01, armature: 0.1"),
        ),
        ("chain 49", chain(49)),
        ("chain 1", chain(1)),
        ("chain 12", chain(12)),
    ];
    // planar2 with a massless last link (its inertia kept: it still turns about the axis, so
    // that one is valid), then without inertia either, and with coincident axes (the elbow at
    // the shoulder's origin, the upper arm massless: both joints turn the same body).
    let massless_last = planar2.replacen("mass: 0.8,", "mass: 0.0,", 1);
    v.push(("massless last link", massless_last.clone()));
    let point_less = massless_last.replacen(
        "inertia: (ixx: 0.001, iyy: 0.011, izz: 0.0115, ixy: -0.0004, ixz: 0.0002, iyz: 0.0001)",
        "inertia: (ixx: 0.0, iyy: 0.0, izz: 0.0, ixy: 0.0, ixz: 0.0, iyz: 0.0)",
        1,
    );
    v.push(("last link moves nothing", point_less));
    let coincident = planar2
        .replacen("origin: (xyz: (0.5, 0.0, 0.0)), ", "", 1)
        .replacen("mass: 1.2,", "mass: 0.0,", 1)
        .replacen(
            "inertia: (ixx: 0.002, iyy: 0.021, izz: 0.022, ixy: 0.0005, ixz: -0.0003, iyz: 0.0002)",
            "inertia: (ixx: 0.0, iyy: 0.0, izz: 0.0, ixy: 0.0, ixz: 0.0, iyz: 0.0)",
            1,
        );
    v.push(("coincident axes", coincident));
    // The paper's arm with no waypoints, one, and many weight sets removed.
    if let (Some(start), Some(end)) = (paper.find("    waypoints: ["), paper.rfind("    ],")) {
        let none = format!(
            "{}    waypoints: [],\n{}",
            &paper[..start],
            &paper[end + 7..]
        );
        let one = format!(
            "{}    waypoints: [(name: \"only\", xyz: (0.2, 0.0, 0.2))],\n{}",
            &paper[..start],
            &paper[end + 7..]
        );
        v.push(("no waypoints", none));
        v.push(("one waypoint", one));
    }
    v
}

/// The part of a message after `error: PATH: `: a `line:column:` or a field path.
fn located(message: &str, path: &str) -> bool {
    let Some(rest) = message.find(path).map(|k| &message[k + path.len()..]) else {
        return false;
    };
    let rest = rest.trim_start_matches(':').trim_start();
    let head: String = rest.chars().take_while(|&c| c != ' ').collect();
    let line_col = head
        .trim_end_matches(':')
        .split(':')
        .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
        && head.matches(':').count() == 2;
    let field = head.ends_with(':')
        && head.len() > 1
        && head[..head.len() - 1]
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_[].".contains(c));
    let io = rest.starts_with("cannot read");
    line_col || field || io
}

#[derive(Default)]
struct Tally(BTreeMap<String, usize>);

impl Tally {
    fn add(&mut self, key: String) {
        *self.0.entry(key).or_insert(0) += 1;
    }
}

fn gcc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "gcc".into())
}

fn rustc() -> PathBuf {
    let beside = Path::new(env!("CARGO")).with_file_name("rustc");
    if beside.exists() {
        beside
    } else {
        "rustc".into()
    }
}

/// Evaluates the main functions at a generic state: finite outputs or a guard's reason.
fn evaluate(a: &arm_codegen::Analysis) -> Result<(), String> {
    let n = a.model.dof();
    let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.2 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.1 - 0.05 * i as f64).collect();
    let tau = vec![0.2; n];
    let inputs = Inputs {
        q: &q,
        qd: &qd,
        qdd: &qd,
        tau: &tau,
        ..Default::default()
    };
    for name in [
        "mass_matrix",
        "coriolis",
        "gravity",
        "inverse_dynamics",
        "forward_dynamics",
        "linearize",
        "forward_kinematics",
    ] {
        let p = a.functions.get(name).ok_or(format!("no function {name}"))?;
        match p.run(&inputs) {
            Ok(out) => {
                if let Some(v) = out.iter().flatten().find(|v| !v.is_finite()) {
                    return Err(format!("{name} gave {v}"));
                }
            }
            Err(arm_codegen::program::RunError::Guard(_)) => {}
            Err(e) => return Err(format!("{name}: {e}")),
        }
    }
    Ok(())
}

/// The corpus: the semantic extremes, then 330 seeded mutations of the base models.
fn corpus() -> Vec<(String, Vec<u8>)> {
    let mut rng = StdRng::seed_from_u64(11);
    let mut cases: Vec<(String, Vec<u8>)> = Vec::new();
    for (label, text) in extremes() {
        cases.push((format!("extreme: {label}"), text.into_bytes()));
    }
    for k in 0..330 {
        let (base, text) = BASES[k % BASES.len()];
        let (kind, bytes) = mutate(&mut rng, text);
        cases.push((format!("{kind} of {base}"), bytes));
    }
    cases
}

/// The emitted Rust with each float literal (a number with a point or an exponent) replaced
/// (one that parses as an f64, suffix aside) by one placeholder, the literals collected: two
/// cases of one shape differ only in their
/// constants, so rustc checks each shape once and every literal once (in one `const` array),
/// a third of the text for the same verdict. Integer literals (indices, lengths) stay.
fn rust_shape(text: &str, literals: &mut std::collections::BTreeSet<String>) -> String {
    let b = text.as_bytes();
    let (mut out, mut i) = (String::with_capacity(text.len()), 0);
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts {
            let next = text[i..].chars().next().expect("in the text");
            out.push(next);
            i += next.len_utf8();
            continue;
        }
        let mut j = i;
        while j < b.len()
            && (b[j].is_ascii_alphanumeric()
                || b[j] == b'.'
                || b[j] == b'_'
                || ((b[j] == b'-' || b[j] == b'+') && matches!(b[j - 1], b'e' | b'E')))
        {
            j += 1;
        }
        let token = &text[i..j];
        let bare = token.trim_end_matches("f64").trim_end_matches('_');
        if token.contains(['.', 'e', 'E']) && !token.contains("..") && bare.parse::<f64>().is_ok() {
            literals.insert(token.to_string());
            out.push_str("LITERAL");
        } else {
            out.push_str(token);
        }
        i = j;
    }
    out
}

/// Runs the binary; returns (status, stdout, stderr).
fn armgen(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_armgen"))
        .args(args)
        .output()
        .expect("armgen runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// NaN, inf or `null` as a word of the output.
fn non_finite_word(text: &str) -> Option<&str> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .find(|w| {
            matches!(
                w.trim_start_matches('-'),
                "NaN" | "nan" | "inf" | "Infinity" | "null"
            )
        })
}

/// One test on purpose (a long one): one pass over a share of the corpus through the
/// binary, each case's exit status, output and temporary files checked in the same loop.
#[test]
fn the_binary_exits_0_or_2_on_a_share_of_the_corpus_and_leaves_no_temporary_file() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let cases = corpus();
    let extremes = extremes().len();
    let mut failures = Vec::new();
    let mut runs = 0;
    for (k, (label, bytes)) in cases.iter().enumerate() {
        // Every extreme and every twelfth mutation (every ninth until the warm test run had to
        // fit in 45 s, issue 21).
        if k >= extremes && k % 12 != 0 {
            continue;
        }
        let case_dir = dir.join(format!("case{k}"));
        std::fs::create_dir_all(&case_dir).unwrap();
        let model = case_dir.join("model.ron");
        std::fs::write(&model, bytes).unwrap();
        let n = Model::load(&model).map(|m| m.dof()).unwrap_or(1);
        let q = vec!["0.3"; n].join(",");
        let has_controller = Model::load(&model).is_ok_and(|m| m.controller.is_some());
        let os = |s: &str| std::ffi::OsString::from(s);
        let mut commands: Vec<Vec<std::ffi::OsString>> = vec![
            vec![os("check"), model.clone().into()],
            vec![
                os("emit"),
                model.clone().into(),
                os("--rust"),
                case_dir.join("out.rs").into(),
                os("--c"),
                case_dir.join("out.h").into(),
            ],
            vec![
                os("emit"),
                model.clone().into(),
                os("--real"),
                os("f32"),
                os("--c"),
                case_dir.join("out32.h").into(),
            ],
            vec![
                os("eval"),
                model.clone().into(),
                os("--q"),
                os(&q),
                os("--qd"),
                os(&q),
                os("--tau"),
                os(&q),
                os("--json"),
            ],
            vec![os("stats"), model.clone().into(), os("--json")],
        ];
        if has_controller {
            commands.push(vec![os("lqr"), model.clone().into(), os("--json")]);
            commands.push(vec![
                os("simulate"),
                model.clone().into(),
                os("--experiment"),
                os("waypoints"),
                os("--json"),
            ]);
            if k % 4 == 0 {
                commands.push(vec![
                    os("simulate"),
                    model.clone().into(),
                    os("--experiment"),
                    os("step"),
                    os("--json"),
                ]);
            }
        }
        for args in &commands {
            runs += 1;
            let refs: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            let (status, out, err) = armgen(&refs);
            let what = format!(
                "case {k} ({label}): armgen {}",
                args.iter()
                    .map(|a| a.to_string_lossy())
                    .collect::<Vec<_>>()
                    .join(" ")
            );
            match status {
                Some(0) => {
                    if let Some(w) = non_finite_word(&out) {
                        failures.push(format!("{what}: `{w}` on stdout"));
                    }
                }
                Some(2) => {
                    if !err.starts_with("error:") || !out.is_empty() {
                        failures.push(format!(
                            "{what}: exit 2 with stdout {out:?}, stderr {err:?}"
                        ));
                    }
                }
                other => failures.push(format!("{what}: exit {other:?}: {err}")),
            }
        }
        let leftovers: Vec<String> = std::fs::read_dir(&case_dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect();
        if !leftovers.is_empty() {
            failures.push(format!("case {k} ({label}): left {leftovers:?}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {runs} runs failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(runs >= 150, "{runs} runs");
    eprintln!("corpus through the binary: {runs} runs");
}

#[test]
fn the_joint_limit_is_enforced_at_its_boundary() {
    assert!(Model::parse(&chain(arm_codegen::model::MAX_JOINTS), "chain.ron").is_ok());
    let e = Model::parse(&chain(arm_codegen::model::MAX_JOINTS + 1), "chain.ron")
        .expect_err("past the limit")
        .to_string();
    assert!(
        e.contains("joints: 49 joints is more than armgen's limit of 48"),
        "{e}"
    );
}

/// One test on purpose (a long one): the corpus is derived once and its accepted models'
/// code compiled in one batch (one compiler run for all), then each case is checked.
#[test]
fn the_corpus_never_panics_and_every_accepted_model_emits_code_that_compiles() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let cases = corpus();
    let mut tally = Tally::default();
    let mut failures = Vec::new();
    let (mut c64, mut c32, mut rs) = (String::new(), String::new(), String::new());
    let mut shapes = std::collections::BTreeSet::new();
    let mut literals = std::collections::BTreeSet::new();
    for (k, (label, bytes)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{k}.ron"));
        std::fs::write(&path, bytes).unwrap();
        let shown = path.display().to_string();
        let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<String, String> {
            let model = match Model::load(&path) {
                Err(e) => {
                    let message = e.to_string();
                    if message.lines().count() > 200 {
                        return Err(format!("message of {} lines", message.lines().count()));
                    }
                    if !located(&message, &shown) {
                        return Err(format!("unlocated message: {message}"));
                    }
                    return Ok(if e.location().is_some() {
                        "rejected: line:column"
                    } else {
                        "rejected: field path"
                    }
                    .into());
                }
                Ok(m) => m,
            };
            let mut model = model;
            // Unique names, so that every case's header shares one translation unit.
            model.name = format!("case{k}");
            let a = arm_codegen::analyze(model);
            evaluate(&a)?;
            let mut refused_f32 = false;
            for precision in [Precision::F64, Precision::F32] {
                let options = rust::RustOptions {
                    precision,
                    libm: false,
                };
                let r = catch_unwind(AssertUnwindSafe(|| rust::emit(&a, &options)))
                    .map_err(|_| "the Rust emitter panicked".to_string())?;
                let hc = c::emit(&a, &c::COptions { precision });
                let (text, hc) = match (r, hc) {
                    (Ok(r), Ok(h)) => (r, h),
                    (Err(e), _) | (_, Err(e)) => {
                        // Only f32 may be refused (a constant outside its range), with a
                        // message naming the model.
                        let message = e.to_string();
                        if precision != Precision::F32 || !message.contains(&format!("case{k}")) {
                            return Err(format!("{} refused: {message}", precision.rust_name()));
                        }
                        refused_f32 = true;
                        continue;
                    }
                };
                let h = format!("case{k}_{}.h", precision.rust_name());
                std::fs::write(dir.join(&h), hc).unwrap();
                match precision {
                    Precision::F64 => {
                        c64 += &format!("#include \"{h}\"\n");
                        // Type-checked once per shape; every float literal of every case
                        // is type-checked as an f64 constant below.
                        let shape =
                            rust_shape(&text.replace(&format!("case{k}"), "case"), &mut literals);
                        if shapes.insert(shape) {
                            let f = format!("case{k}.rs");
                            std::fs::write(dir.join(&f), text).unwrap();
                            rs += &format!("pub mod case{k} {{ include!(\"{f}\"); }}\n");
                        }
                    }
                    Precision::F32 => c32 += &format!("#include \"{h}\"\n"),
                }
            }
            Ok(if refused_f32 {
                "accepted (f32 refused)"
            } else {
                "accepted"
            }
            .into())
        }));
        match outcome {
            Ok(Ok(class)) => tally.add(format!(
                "{class} — {}",
                label.split(" of ").next().unwrap_or(label)
            )),
            Ok(Err(why)) => failures.push(format!("case {k} ({label}): {why}")),
            Err(_) => failures.push(format!("case {k} ({label}): panicked")),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    let accepted: usize = tally
        .0
        .iter()
        .filter(|(k, _)| k.starts_with("accepted"))
        .map(|(_, v)| v)
        .sum();
    assert!(cases.len() >= 300, "{} cases", cases.len());
    assert!(
        accepted >= 60,
        "only {accepted} accepted cases: the corpus does not exercise the pipeline"
    );

    // Every emitted C header in one translation unit per precision, every Rust file in one
    // crate (type-checked).
    for (name, tu) in [("all_f64.c", &c64), ("all_f32.c", &c32)] {
        std::fs::write(dir.join(name), tu).unwrap();
        let out = Command::new(gcc())
            .args([
                "-std=c99",
                "-fsyntax-only",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-I",
            ])
            .arg(dir)
            .arg(dir.join(name))
            .output()
            .expect("gcc runs (install gcc)");
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
                .chars()
                .take(4000)
                .collect::<String>()
        );
    }
    let literals: Vec<&str> = literals.iter().map(String::as_str).collect();
    std::fs::write(
        dir.join("lib.rs"),
        format!(
            "#![allow(dead_code, clippy::all)]\n{rs}pub const LITERALS: &[f64] = &[{}];\n",
            literals.join(", ")
        ),
    )
    .unwrap();
    let out = Command::new(rustc())
        .args([
            "--edition",
            "2021",
            "--crate-type",
            "lib",
            "--emit",
            "metadata",
            "--crate-name",
            "corpus",
            "-o",
        ])
        .arg(dir.join("libcorpus.rmeta"))
        .arg(dir.join("lib.rs"))
        .output()
        .expect("rustc runs");
    assert!(
        out.status.success(),
        "emitted Rust: {}",
        String::from_utf8_lossy(&out.stderr)
            .chars()
            .take(4000)
            .collect::<String>()
    );
    eprintln!("corpus: {} cases", cases.len());
    for (k, v) in &tally.0 {
        eprintln!("  {v:>4}  {k}");
    }
}
