//! Real URDF files from example-robot-data, checked in under tests/fixtures/urdf/ (stripped of
//! geometry; licences in tests/fixtures/urdf/LICENSES.md), against Pinocchio's numbers for them
//! (tests/fixtures/urdf/<name>.json, written by tools/oracle/corpus_fixtures.py): a file written
//! by xacro, an arm with a mimic finger (coupled and locked), a two-armed robot's left arm as a
//! sub-chain with a locked joint and the same robot with its mimic fingers coupled, a quadruped
//! whose camera links (fixed to its base) break the triangle inequality and a hand whose moving
//! fingertips do. Each fixture names the import options it needs; the model is imported with
//! them, and M, the nonlinear effects (damping included), G, the inverse and the forward
//! dynamics must match at every state to 1e-9 relative: max |armgen − Pinocchio| / max(1, max
//! |Pinocchio|) per function and state.

use arm_codegen::analyze_with;
use arm_codegen::mechanics::{Form, FormChoice};
use arm_codegen::model::urdf::{self, ImportOptions, MimicMode};
use arm_codegen::model::Model;
use arm_codegen::program::Inputs;
use arm_tests::workspace_root;
use serde_json::Value;

const TOL: f64 = 1e-9;
const DIR: &str = "tests/fixtures/urdf";

/// Every fixture; `every_fixture_has_a_test` keeps this list and the directory in step.
const FIXTURES: [&str; 8] = [
    "xarm7",
    "ur10",
    "panda_hand_mimic",
    "panda_hand_mimic_lock",
    "baxter_left_arm",
    "baxter_mimic",
    "anymal_c",
    "allegro_hand",
];

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        other => vec![other.as_f64().expect("a number")],
    }
}

fn text(v: &Value) -> Option<String> {
    v.as_str().map(str::to_string)
}

/// The `import` object of a fixture as the options `urdf::import` takes.
fn options(v: &Value) -> ImportOptions {
    ImportOptions {
        tool: text(&v["tool"]),
        strict: v["strict"].as_bool().expect("strict"),
        mimic: match v["mimic"].as_str() {
            Some("couple") => MimicMode::Couple,
            Some("lock") => MimicMode::Lock,
            other => panic!("mimic mode {other:?}"),
        },
        root: text(&v["root"]),
        tip: text(&v["tip"]),
        lock: v["lock"]
            .as_array()
            .expect("lock")
            .iter()
            .map(|p| (text(&p[0]).expect("joint"), p[1].as_f64().expect("value")))
            .collect(),
    }
}

/// max |got − want| / max(1, max |want|).
fn relative_error(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "length");
    let scale = want.iter().fold(1.0_f64, |m, w| m.max(w.abs()));
    let diff = got
        .iter()
        .zip(want)
        .fold(0.0_f64, |m, (g, w)| m.max((g - w).abs()));
    if diff.is_nan() {
        f64::INFINITY
    } else {
        diff / scale
    }
}

/// The fixture `name`, and the model armgen imports from its URDF with its options (every
/// expected warning checked).
fn import(name: &str) -> (Value, Model) {
    let root = workspace_root();
    let fx: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join(DIR).join(format!("{name}.json"))).expect("fixture"),
    )
    .expect("fixture JSON");
    let file = fx["model"].as_str().expect("model").to_string();
    let source = std::fs::read_to_string(root.join(&file)).expect("fixture URDF");
    let opts = options(&fx["import"]);
    let imported = urdf::import(&source, &file, &opts)
        .unwrap_or_else(|e| panic!("{name}: {file} with {opts:?} does not import:\n{e}"));
    let warnings: Vec<String> = imported
        .warnings
        .iter()
        .map(|w| format!("{}:{}: {}", w.line, w.column, w.message))
        .collect();
    for link in fx["expect_warnings"].as_array().expect("expect_warnings") {
        let link = link.as_str().expect("link name");
        assert!(
            warnings.iter().any(|w| w.contains(link)),
            "{name}: no import warning names `{link}`; warnings: {warnings:#?}"
        );
    }
    let model = imported
        .into_model()
        .unwrap_or_else(|e| panic!("{name}: {file} is refused:\n{e}"));
    (fx, model)
}

/// For each of armgen's degrees of freedom, its index among the fixture's `joint_names`
/// (Pinocchio's order differs from the file's on trees).
fn permutation(name: &str, fx: &Value, model: &Model) -> Vec<usize> {
    let want: Vec<&str> = fx["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|v| v.as_str().expect("name"))
        .collect();
    let ours: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        model.dof(),
        want.len(),
        "{name}: degrees of freedom {ours:?} vs {want:?}"
    );
    ours.iter()
        .map(|j| {
            want.iter()
                .position(|w| w == j)
                .unwrap_or_else(|| panic!("{name}: joint `{j}` is not among {want:?}"))
        })
        .collect()
}

fn check(name: &str) {
    let (fx, model) = import(name);
    let perm = permutation(name, &fx, &model);
    let n = perm.len();
    // Without coupled joints the URDF damping is each joint's viscous friction and the URDF
    // friction its Coulomb friction, as written.
    if fx["coupled"].as_array().is_some_and(Vec::is_empty) {
        let (damping, coulomb) = (numbers(&fx["damping"]), numbers(&fx["coulomb"]));
        for (j, &p) in model.joints.iter().zip(&perm) {
            assert_eq!(j.friction, damping[p], "{name}: friction of `{}`", j.name);
            assert_eq!(
                j.coulomb, coulomb[p],
                "{name}: Coulomb friction of `{}`",
                j.name
            );
        }
    }
    let pick = |v: &Value| perm.iter().map(|&p| numbers(v)[p]).collect::<Vec<f64>>();
    let pick_matrix = |v: &Value| {
        let m = numbers(v);
        perm.iter()
            .flat_map(|&r| perm.iter().map(|&c| m[r * n + c]).collect::<Vec<_>>())
            .collect::<Vec<f64>>()
    };
    let a = analyze_with(model, FormChoice::Only(Form::Recursive));
    let mut worst = (0.0_f64, String::new());
    let mut derivatives = 0;
    for (s, st) in fx["states"].as_array().expect("states").iter().enumerate() {
        let (q, qd, qdd, tau) = (
            pick(&st["q"]),
            pick(&st["qd"]),
            pick(&st["qdd"]),
            pick(&st["tau"]),
        );
        let inputs = Inputs {
            q: &q,
            qd: &qd,
            qdd: &qdd,
            tau: &tau,
            ..Default::default()
        };
        for (function, key, want) in [
            ("mass_matrix", "M", pick_matrix(&st["M"])),
            ("nonlinear_effects", "h", pick(&st["h"])),
            ("gravity", "G", pick(&st["G"])),
            ("inverse_dynamics", "rnea", pick(&st["rnea"])),
            ("forward_dynamics", "aba", pick(&st["aba"])),
        ] {
            let got = a
                .functions
                .get(function)
                .unwrap_or_else(|| panic!("no function {function}"))
                .run(&inputs)
                .unwrap_or_else(|g| panic!("{name} state {s}: {function}: {g:?}"))
                .swap_remove(0);
            let e = relative_error(&got, &want);
            assert!(
                e <= TOL,
                "{name} state {s}: {function} vs Pinocchio's {key}: relative error {e:e}\n\
                 got  {got:?}\nwant {want:?}"
            );
            if e > worst.0 {
                worst = (e, format!("{function}, state {s}"));
            }
        }
        // Pinocchio's computeABADerivatives, where the fixture has it (every model without
        // coupled joints): ∂q̈/∂q, ∂q̈/∂q̇ (with the viscous friction) and M⁻¹.
        if st.get("daba_dq").is_some() {
            let got = a
                .functions
                .get("aba_derivatives")
                .expect("aba_derivatives")
                .run(&inputs)
                .unwrap_or_else(|g| panic!("{name} state {s}: aba_derivatives: {g:?}"));
            for (k, key) in ["daba_dq", "daba_dqd", "daba_dtau"].into_iter().enumerate() {
                let want = pick_matrix(&st[key]);
                let e = relative_error(&got[k], &want);
                assert!(
                    e <= TOL,
                    "{name} state {s}: aba_derivatives output {k} vs Pinocchio's {key}: \
                     relative error {e:e}"
                );
                if e > worst.0 {
                    worst = (e, format!("aba_derivatives {key}, state {s}"));
                }
            }
            derivatives += 1;
        }
    }
    eprintln!("{name}: worst relative error {:.1e} ({})", worst.0, worst.1);
    let coupled = fx["coupled"].as_array().is_some_and(|c| !c.is_empty());
    assert!(
        coupled || derivatives > 0,
        "{name}: the fixture has no ABA derivatives (run tools/oracle/corpus_fixtures.py)"
    );
}

/// Imports today: the comparison itself.
#[test]
fn xarm7_matches_pinocchio() {
    check("xarm7");
}

/// Declares `xmlns:xacro` (xacro wrote it) and uses no xacro.
#[test]
fn xacro_generated_ur10_matches_pinocchio() {
    check("ur10");
}

#[test]
fn panda_with_a_coupled_mimic_finger_matches_pinocchio() {
    check("panda_hand_mimic");
}

#[test]
fn panda_with_the_mimic_finger_locked_matches_pinocchio() {
    check("panda_hand_mimic_lock");
}

#[test]
fn baxter_left_arm_sub_chain_with_a_locked_elbow_matches_pinocchio() {
    check("baxter_left_arm");
}

/// Two mimic fingers with multiplier −1 in a 19-joint tree.
#[test]
fn baxter_with_coupled_mimic_fingers_matches_pinocchio() {
    check("baxter_mimic");
}

#[test]
fn anymal_with_non_physical_camera_inertias_warns_and_matches_pinocchio() {
    check("anymal_c");
}

/// Moving fingertip links that break the triangle inequality, used as written.
#[test]
fn allegro_hand_with_non_physical_fingertip_inertias_warns_and_matches_pinocchio() {
    check("allegro_hand");
}

#[test]
fn every_fixture_has_a_test() {
    let mut found: Vec<String> = std::fs::read_dir(workspace_root().join(DIR))
        .expect("fixture directory")
        .filter_map(|e| {
            let p = e.expect("entry").path();
            (p.extension()? == "json").then(|| p.file_stem()?.to_str().map(str::to_string))?
        })
        .collect();
    found.sort();
    let mut listed: Vec<String> = FIXTURES.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(found, listed);
}
