//! `armgen report` on any arm (issue 23, item 5): every model of models/ and a model with a
//! controller section but no waypoints. Every section is there, numbered as for the paper's
//! arm; a section whose input is missing says so in one line and names what enables it; the
//! paper's verdict and errata appear only for the paper's arm (a model with MODEL.errata.md).

use std::path::{Path, PathBuf};
use std::process::Command;

use arm_codegen::analyze;
use arm_codegen::model::Model;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// The headings every report has, in order.
const HEADINGS: [&str; 10] = [
    "## 1. Model",
    "## 2. Derived equations",
    "## 3. Errata",
    "## 4. Operating point and linearisation",
    "## 5. LQR gains",
    "## 6. Step test",
    "## 7. Table 2's claims",
    "## 8. Waypoint test",
    "## 9. A weight set tuned to a spec",
    "## 10. Firmware in the loop",
];

/// Runs `armgen report MODEL` into a scratch directory (no firmware runner, so that the test
/// does not depend on armgen-hil) and returns the files written, sorted by name.
fn report(model: &Path) -> Vec<(String, String)> {
    let scratch = tempfile::tempdir().unwrap();
    let out = scratch.path().join("report");
    let o = Command::new(env!("CARGO_BIN_EXE_armgen"))
        .arg("report")
        .arg(model)
        .args(["--out", out.to_str().unwrap(), "--quiet"])
        .env("ARMGEN_HIL", scratch.path().join("no-such-runner"))
        .current_dir(WORKSPACE)
        .output()
        .expect("armgen runs");
    assert!(
        o.status.success(),
        "armgen report {}: {}",
        model.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let mut files: Vec<(String, String)> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| {
            let path = e.unwrap().path();
            let name = path.file_name().unwrap().to_str().unwrap().to_string();
            (name, std::fs::read_to_string(&path).unwrap())
        })
        .collect();
    files.sort();
    files
}

/// The text of section `heading` up to the next `## `.
fn section<'a>(md: &'a str, heading: &str) -> &'a str {
    let at = md.find(heading).unwrap_or_else(|| panic!("no `{heading}`"));
    // From the end of the heading's line.
    let rest = &md[at..];
    let rest = &rest[rest.find('\n').unwrap_or(rest.len())..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

/// Every heading in order; the op-count table lists every function with the library's
/// counts; no verdict or errata for an arm that is not the paper's.
fn assert_generic(md: &str, model: &Model, path: &Path) {
    let mut from = 0;
    for h in HEADINGS {
        let at = md[from..]
            .find(h)
            .unwrap_or_else(|| panic!("{}: no `{h}` after byte {from}", path.display()));
        from += at + h.len();
    }
    assert!(!md.contains("## Verdict"), "{}: a verdict", path.display());
    assert!(section(md, "## 3. Errata").contains("None checked"));
    let a = analyze(model.clone());
    for p in &a.functions.programs {
        let c = p.op_counts();
        let row = format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            p.name,
            c.adds,
            c.muls,
            c.divs,
            c.negs,
            c.trig,
            c.sqrts,
            c.other_calls,
            c.total()
        );
        assert!(md.contains(&row), "{}: no row `{row}`", path.display());
    }
}

/// A section left out says so in one line, beginning "Not computed:", "Not run:" or "Not
/// checked:".
fn assert_one_line_skip(md: &str, heading: &str) {
    let body = section(md, heading).trim();
    assert!(
        ["Not computed: ", "Not run: ", "Not checked: "]
            .iter()
            .any(|p| body.starts_with(p))
            && !body.contains('\n'),
        "{heading}: {body:?}"
    );
}

#[test]
fn every_model_without_a_controller_gets_a_report_that_says_what_is_missing() {
    for name in ["pendulum.ron", "planar2.ron", "panda.urdf", "ur5.urdf"] {
        let path = PathBuf::from(WORKSPACE).join("models").join(name);
        let model = Model::load(&path).unwrap();
        assert!(model.controller.is_none(), "{name} has grown a controller");
        let files = report(&path);
        assert_eq!(
            files.len(),
            1,
            "{name}: report.md alone, no plots without runs"
        );
        let md = &files[0].1;
        assert_generic(md, &model, &path);
        for h in &HEADINGS[3..] {
            assert_one_line_skip(md, h);
        }
        // What enables the controller sections is named.
        assert!(
            section(md, HEADINGS[3]).contains("armgen import ROBOT.urdf --out ROBOT.ron"),
            "{name}"
        );
    }
}

#[test]
fn a_model_with_a_controller_and_no_waypoints_gets_its_lqr_and_step_sections() {
    let text =
        std::fs::read_to_string(PathBuf::from(WORKSPACE).join("models/planar2.ron")).unwrap();
    let controller = "    controller: (operating_point: (q: [0.0, 0.0]), form: Feedforward, sample_period: 0.01, default_weights: \"w\",\n        weights: [(name: \"w\", q: Diagonal([1000.0, 1000.0, 10.0, 10.0]), r: Diagonal([1.0, 1.0]))]),\n)\n";
    let text = text.trim_end().trim_end_matches(')').to_string() + controller;
    let scratch = tempfile::tempdir().unwrap();
    let path = scratch.path().join("planar2_ctl.ron");
    std::fs::write(&path, text).unwrap();
    let model = Model::load(&path).unwrap();
    let files = report(&path);
    let md = &files[0].1;
    assert_eq!(files[0].0, "report.md");
    assert_generic(md, &model, &path);
    // The LQR and the step test ran: a gain per law, a step row per joint, a plot per joint.
    assert!(section(md, HEADINGS[4]).contains("feedforward G(q_ref): continuous K"));
    for j in 1..=2 {
        assert!(
            md.contains(&format!("| w | θ{j} |")),
            "step row of joint {j}"
        );
        let plot = format!("step_joint{j}.svg");
        assert!(files.iter().any(|(n, _)| *n == plot), "{plot}");
    }
    // Without Table 2's weight sets, waypoints or a spec, those sections say so.
    assert_one_line_skip(md, HEADINGS[6]);
    assert!(section(md, HEADINGS[6]).contains("`initial`"));
    assert_one_line_skip(md, HEADINGS[7]);
    assert!(section(md, HEADINGS[7]).contains("at least two"));
    assert_one_line_skip(md, HEADINGS[8]);
    assert!(section(md, HEADINGS[8]).contains("--spec"));
}
