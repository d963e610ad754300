//! The report's verdict (issue 12): first in the report, one line per claim with holds /
//! fails / cannot be tested and its numbers; the Table 2 counts recomputed here from the step
//! simulations with the stated band; every weight set labelled with its source; the tuned set
//! beside the paper's.

use arm_codegen::control::design::Law;
use arm_codegen::control::experiments::step_test;
use arm_codegen::control::simulate::SimConfig;
use arm_codegen::model::Model;
use arm_codegen::report::paper::{ReportSettings, CLAIM_BAND};

use crate::paper_report::paper_report;

const PAPER: &str = include_str!("../../../models/sofyan3dof.ron");

/// One test on purpose (a long one): each block checks one claim of the verdict of the
/// shared `armgen report` run (the built-in paper's arm, tuned to
/// models/specs/sofyan3dof_waypoints.ron).
#[test]
fn the_verdict_comes_first_and_its_table_2_counts_follow_from_the_simulations() {
    let a = arm_codegen::analyze(Model::parse(PAPER, "models/sofyan3dof.ron").unwrap());
    let run = paper_report();
    let md = run.markdown();
    let verdict = md.find("## Verdict").expect("a verdict section");
    assert!(
        verdict < md.find("## 1. Model").unwrap(),
        "the verdict is first"
    );
    let lines: Vec<&str> = md[verdict..md.find("## 1. Model").unwrap()]
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| claim"))
        .collect();
    assert!(lines.len() >= 5, "{lines:?}");
    for l in &lines {
        assert!(
            [
                "**holds**",
                "**fails**",
                "**cannot be tested**",
                "see section 3"
            ]
            .iter()
            .any(|v| l.contains(v)),
            "{l}"
        );
    }
    // Table 2, recomputed: per claim set and joint, rise and peak torque against `initial`,
    // a change within the band neither holding nor failing.
    // The step tests here, with the report's settings and the model's law.
    let ctl = a.model.controller.as_ref().unwrap();
    let config = SimConfig::step_test(ReportSettings::default().step);
    let by = |name: &str| {
        let w = ctl.weights.iter().find(|w| w.name == name).unwrap();
        step_test(&a, w, Law::from(ctl.form), &config).unwrap()
    };
    let base = by("initial");
    let (mut holds, mut fails, mut within) = (0, 0, 0);
    for (set, more) in [
        ("q_up", true),
        ("q_down", false),
        ("r_up", false),
        ("r_down", true),
    ] {
        let e = by(set);
        for j in 0..3 {
            let pairs = [
                (
                    base.metrics[j].rise_time.unwrap(),
                    e.metrics[j].rise_time.unwrap(),
                    !more,
                ),
                (base.metrics[j].peak_torque, e.metrics[j].peak_torque, more),
            ];
            for (a0, a1, should_rise) in pairs {
                if (a1 - a0).abs() <= CLAIM_BAND * a0.abs() {
                    within += 1;
                } else if (a1 > a0) == should_rise {
                    holds += 1;
                } else {
                    fails += 1;
                }
            }
        }
    }
    let expected = format!(
        "Of the 24 per-joint claims: {holds} hold, {fails} fail, {within} change by less than ±1 %, 0 cannot be tested."
    );
    assert!(
        md.contains(&expected),
        "the report does not say: {expected}"
    );
    assert!(md.contains(&format!(
        "{holds} of 24 per-joint claims hold, {fails} fail"
    )));
    // No overshoot in the paper's sets: the overshoot claims cannot be tested.
    assert!(
        md.contains("| Table 2: overshoot rises with Q and falls with R | **cannot be tested** |")
    );
    // Every weight set carries its source; the tuned one is there.
    for w in &a.model.controller.as_ref().unwrap().weights {
        let heading = format!("### Weights `{}`:", w.name);
        let at = md
            .find(&heading)
            .unwrap_or_else(|| panic!("no section for {}", w.name));
        // The paragraph right after the heading.
        let after: String = md[at..].chars().take(1200).collect();
        let para = after.split("\n\n").nth(1).unwrap_or("");
        assert!(
            para.starts_with("source: "),
            "{} has no source label: {para}",
            w.name
        );
    }
    assert!(
        md.contains("source: armgen's own, not the paper's (model file: “Ours, not the paper's")
    );
    assert!(md.contains(
        "source: the paper's, as read from damaged text (model file: “First entry unreadable"
    ));
    assert!(md.contains("## 9. A weight set tuned to a spec"));
    assert!(
        md.contains("| tuned | θ1 |"),
        "the tuned set's step rows beside the paper's"
    );
    assert!(run.files.iter().any(|(n, _)| n == "tradeoff_tuned.svg"));
    // The errata decided by numbers: the printed M and G agree with the derived ones, the
    // printed C·q̇ and eq. 12 do not, and agree once the errata are applied.
    let row = |claim: &str| {
        lines
            .iter()
            .find(|l| l.starts_with(&format!("| {claim} |")))
            .unwrap_or_else(|| panic!("no verdict row for {claim}"))
            .to_string()
    };
    assert!(row("M(θ) and G(θ) as printed (section 2.5)").contains("**holds**"));
    let c = row("C(θ, θ̇)·θ̇ as printed (section 2.5)");
    assert!(
        c.contains("**fails**") && c.contains("with erratum E4"),
        "{c}"
    );
    let l = row("the Lagrangian of eq. 12 as printed");
    assert!(
        l.contains("**fails**") && l.contains("with errata E1 and E2"),
        "{l}"
    );
    // After the errata, every difference is at rounding level.
    for text in [&c, &l] {
        let tail = &text[text.find("with err").unwrap()..];
        for v in tail
            .split([' ', ',', ':', '('])
            .filter(|w| w.contains('e') && w.parse::<f64>().is_ok())
        {
            assert!(v.parse::<f64>().unwrap() < 1e-12, "{text}");
        }
    }
    // No negative zeros in matrices.
    assert!(!md.contains("-0.00000"));

    // Issue 23, item 6: the verdict read by a controls engineer.
    // Table 4 holds with armgen's own weights, and says so; the printed gain has its own row,
    // which fails: its discrete loop is unstable (spectral radius above 1, from section 5).
    let table4 = lines
        .iter()
        .find(|l| l.starts_with("| Table 4: every axis within 1 cm"))
        .expect("a Table 4 row");
    assert!(
        table4.contains("with armgen's own weights `waypoints`, not the paper's printed gain"),
        "{table4}"
    );
    let printed = lines
        .iter()
        .find(|l| l.starts_with("| Table 4 with the paper's printed gain"))
        .expect("a row of its own for the printed gain");
    assert!(printed.contains("| **fails** |"), "{printed}");
    let radius: f64 = printed
        .split("spectral radius ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|v| v.parse().ok())
        .expect("the printed gain's spectral radius");
    assert!(radius > 1.0 && printed.contains("unstable"), "{printed}");
    // A failed run says why, not just that it failed.
    assert!(!md.contains("(the run fails)"));
    if printed.contains("the run stops") {
        assert!(
            printed.contains("the discrete loop is unstable, so the arm diverges"),
            "{printed}"
        );
    }
    // E3: the claim is the paper's equation as printed, the verdict that it is wrong (a typo).
    let e3 = lines
        .iter()
        .find(|l| l.contains("erratum E3"))
        .expect("an E3 row");
    assert!(
        e3.starts_with("| eq. 14 as printed: d/dt(∂L/∂θ̇) − ∂L/∂θ̇ = τ")
            && e3.contains("| **fails** | a typo"),
        "{e3}"
    );
    // The paper says it tuned Q and R by trial and error, not that they can only be.
    assert!(!md.contains("can only be tuned"));
    assert!(lines
        .iter()
        .any(|l| l.contains("the paper tuned them by trial and error")));
    // Every deciding number carries its unit: the drift is an acceleration.
    let eq = lines
        .iter()
        .find(|l| l.starts_with("| x* = (0, 0, 90°) is an equilibrium"))
        .unwrap();
    let drift = eq.split("the largest |q̈| is ").nth(1).expect("the drift");
    assert!(drift.split(' ').nth(1) == Some("rad/s²"), "{eq}");
    // Section 8's error columns are in cm.
    assert!(md.contains("| error x (cm) | error y (cm) | error z (cm) |"));
}
