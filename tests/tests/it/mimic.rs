//! Mimic joints: a coupled coordinate q_m = k q_J + b is not a degree of freedom. Checked
//! against a closed form (a planar pair coupled by hand), physics identities on the
//! coupled model, `--mimic lock` against the joint written fixed, and the URDF/RON round trip.

use arm_codegen::model::urdf::{self, ImportOptions, MimicMode};
use arm_codegen::model::{Model, ModelError};
use arm_tests::{along, random_vec, rng, scale_of, Arm};
use nalgebra::DVector;
use serde_json::Value;

/// Two links in the vertical x–y plane (gravity −y): joint `a` at the base, joint `b` at the
/// end of link 1 follows `a` as q_b = k q_a + b.
fn coupled_pair(derivation: &str, k: f64, b: f64) -> String {
    format!(
        r#"(name: "pair", gravity: (0.0, -9.81, 0.0), derivation: {derivation},
           links: [(name: "base"), (name: "one", mass: 1.3, com: (0.4, 0.0, 0.0)),
                   (name: "two", mass: 0.7, com: (0.25, 0.0, 0.0))],
           joints: [(name: "a", parent: "base", child: "one", axis: (0.0, 0.0, 1.0)),
                    (name: "b", parent: "one", child: "two", origin: (xyz: (0.4, 0.0, 0.0)),
                     axis: (0.0, 0.0, 1.0), mimic: (joint: "a", multiplier: {k:?}, offset: {b:?}))],
           end_effector: (link: "two", point: (0.25, 0.0, 0.0)))"#
    )
}

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-12 * want.abs().max(1.0),
        "{what}: derived {got}, closed form {want}"
    );
}

/// With point masses m1 at l1 and m2 at l2 beyond the joint at l1 (here l1 = 0.4 both for
/// the centre of mass and the second joint), q2 = k q + b:
/// M = m1 l1² + m2 (l1² + (1+k)² l2² + 2 (1+k) l1 l2 cos(kq + b)),
/// C q̇ = ½ M'(q) q̇² = −m2 (1+k) k l1 l2 sin(kq + b) q̇²,
/// G = g (m1 l1 cos q + m2 (l1 cos q + (1+k) l2 cos((1+k) q + b))).
#[test]
fn a_coupled_planar_pair_matches_its_closed_form() {
    let (m1, m2, l1, l2, g) = (1.3, 0.7, 0.4, 0.25, 9.81);
    for derivation in ["Lagrangian", "Recursive", "Auto"] {
        for (k, b) in [(1.0, 0.0), (-0.5, 0.3), (2.0, -1.1)] {
            let model = Model::parse(&coupled_pair(derivation, k, b), "pair.ron")
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!((model.dof(), model.mimics.len()), (1, 1));
            let arm = Arm::from_model(model);
            let mut r = rng(22);
            for _ in 0..20 {
                let v = random_vec(&mut r, 3, 2.0);
                let (q, qd, qdd) = (v[0], v[1], v[2]);
                let c2 = (k * q + b).cos();
                let mass = m1 * l1 * l1
                    + m2 * (l1 * l1 + (1.0 + k).powi(2) * l2 * l2)
                    + 2.0 * m2 * (1.0 + k) * l1 * l2 * c2;
                let cqd = -m2 * (1.0 + k) * k * l1 * l2 * (k * q + b).sin() * qd * qd;
                let grav = g
                    * (m1 * l1 * q.cos()
                        + m2 * (l1 * q.cos() + (1.0 + k) * l2 * ((1.0 + k) * q + b).cos()));
                let at = format!("{derivation} k={k} b={b} q={q}");
                close(&format!("M {at}"), arm.mass_matrix(&[q])[(0, 0)], mass);
                close(&format!("Cq̇ {at}"), arm.coriolis(&[q], &[qd])[0], cqd);
                close(&format!("G {at}"), arm.gravity(&[q])[0], grav);
                let tau = mass * qdd + cqd + grav;
                close(
                    &format!("ID {at}"),
                    arm.inverse_dynamics(&[q], &[qd], &[qdd])[0],
                    tau,
                );
                let fd = arm.forward_dynamics(&[q], &[qd], &[tau]).unwrap()[0];
                close(&format!("FD {at}"), fd, qdd);
                let tip = arm.forward_kinematics(&[q]);
                close("x", tip[0], l1 * q.cos() + l2 * ((1.0 + k) * q + b).cos());
                close("y", tip[1], l1 * q.sin() + l2 * ((1.0 + k) * q + b).sin());
            }
        }
    }
}

/// A gripper on a turning wrist: a prismatic finger, a second finger mirroring it (its axis
/// flipped, multiplier 1, the Franka hand's idiom) and a revolute flap following the first
/// finger with multiplier 12.5 and offset 0.2 (a revolute mimic of a prismatic joint).
const GRIPPER: &str = include_str!("../../fixtures/pinocchio/mimic_gripper.urdf");

fn import(text: &str, mimic: MimicMode) -> Result<Model, ModelError> {
    let options = ImportOptions {
        mimic,
        ..ImportOptions::default()
    };
    urdf::import(text, "gripper.urdf", &options)?.into_model()
}

#[test]
fn mimic_models_satisfy_the_identities() {
    let model = import(GRIPPER, MimicMode::Couple).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.dof(), 2);
    for form in [
        arm_codegen::model::Derivation::Lagrangian,
        arm_codegen::model::Derivation::Recursive,
    ] {
        let mut m = model.clone();
        m.derivation = form;
        let arm = Arm::from_model(m);
        let mut r = rng(23);
        for _ in 0..20 {
            let q = random_vec(&mut r, 2, 0.5);
            let qd = random_vec(&mut r, 2, 1.0);
            let qdd = random_vec(&mut r, 2, 2.0);
            let mass = arm.mass_matrix(&q);
            assert!((&mass - mass.transpose()).amax() <= 1e-15 * mass.amax());
            assert!(
                mass.clone().cholesky().is_some(),
                "{form:?}: M not PD at {q:?}"
            );
            // Ṁ − 2C skew-symmetric, Ṁ by a central difference along the motion.
            let h = 1e-5;
            let mdot = (arm.mass_matrix(&along(&q, &qd, h)) - arm.mass_matrix(&along(&q, &qd, -h)))
                / (2.0 * h);
            let s = &mdot - 2.0 * arm.coriolis_matrix(&q, &qd);
            let scale = scale_of(&mdot, 0.0) + scale_of(&mass, 0.0);
            assert!((&s + s.transpose()).amax() < 1e-8 * scale, "{form:?}");
            // The Euler–Lagrange residual of the interpreted Lagrangian (no friction here).
            let el = crate::identities::euler_lagrange(&arm, &q, &qd, &qdd);
            let tau = arm.inverse_dynamics(&q, &qd, &qdd);
            assert!(
                (&el - &tau).amax() < 1e-6 * tau.amax().max(0.1),
                "{form:?}: EL {el} vs τ {tau}"
            );
            let back = arm.forward_dynamics(&q, &qd, tau.as_slice()).unwrap();
            assert!((back - DVector::from_vec(qdd.clone())).amax() < 1e-9);
        }
    }
}

#[test]
fn the_two_forms_agree_on_a_mimic_model() {
    let model = import(GRIPPER, MimicMode::Couple).unwrap();
    let arms = [
        arm_codegen::model::Derivation::Lagrangian,
        arm_codegen::model::Derivation::Recursive,
    ]
    .map(|form| {
        let mut m = model.clone();
        m.derivation = form;
        Arm::from_model(m)
    });
    let mut r = rng(24);
    for _ in 0..10 {
        let q = random_vec(&mut r, 2, 1.0);
        let qd = random_vec(&mut r, 2, 1.0);
        let qdd = random_vec(&mut r, 2, 1.0);
        let [l, c] = &arms;
        let d = (l.inverse_dynamics(&q, &qd, &qdd) - c.inverse_dynamics(&q, &qd, &qdd)).amax();
        assert!(d < 1e-12, "{d:e}");
        let d = (l.end_effector_jacobian(&q) - c.end_effector_jacobian(&q)).amax();
        assert!(d < 1e-12, "{d:e}");
    }
}

/// `--mimic lock` is the model with the joints fixed at their offset, written by hand:
/// `finger_joint2` fixed where it is (offset 0) and `flap_joint` turned by 0.2 about x.
#[test]
fn locking_a_mimic_joint_is_fixing_it_at_its_offset() {
    let locked = import(GRIPPER, MimicMode::Lock).unwrap_or_else(|e| panic!("{e}"));
    let fixed_text = GRIPPER
        .replace(
            r#"<joint name="finger_joint2" type="prismatic">"#,
            r#"<joint name="finger_joint2" type="fixed">"#,
        )
        .replace(
            r#"<joint name="flap_joint" type="revolute"><parent link="palm"/><child link="flap"/><origin xyz="0.02 0 0.03"/>"#,
            r#"<joint name="flap_joint" type="fixed"><parent link="palm"/><child link="flap"/><origin xyz="0.02 0 0.03" rpy="0.2 0 0"/>"#,
        );
    let fixed = import(&fixed_text, MimicMode::Couple).unwrap_or_else(|e| panic!("{e}"));
    assert!(locked.mimics.is_empty());
    assert_eq!(locked.dof(), 2);
    let (a, b) = (Arm::from_model(locked), Arm::from_model(fixed));
    let mut r = rng(25);
    for _ in 0..10 {
        let q = random_vec(&mut r, 2, 1.0);
        let qd = random_vec(&mut r, 2, 1.0);
        let qdd = random_vec(&mut r, 2, 1.0);
        let d = (a.inverse_dynamics(&q, &qd, &qdd) - b.inverse_dynamics(&q, &qd, &qdd)).amax();
        assert!(d < 1e-13, "{d:e}");
        let d = (a.mass_matrix(&q) - b.mass_matrix(&q)).amax();
        assert!(d < 1e-15, "{d:e}");
    }
}

/// Importing writes the coupling into the RON file, which reads back as the same model.
#[test]
fn an_imported_mimic_model_round_trips_through_ron() {
    let imported = urdf::import(GRIPPER, "gripper.urdf", &ImportOptions::default()).unwrap();
    let ron = imported.to_ron();
    assert!(
        ron.contains(r#"mimic: (joint: "finger_joint1", multiplier: 12.5, offset: 0.2)"#),
        "{ron}"
    );
    assert!(ron.contains("coupled coordinates"), "{ron}");
    let direct = Arm::from_model(imported.into_model().unwrap());
    let reread =
        Arm::from_model(Model::parse(&ron, "gripper.ron").unwrap_or_else(|e| panic!("{e}")));
    let q = [0.3, 0.01];
    assert_eq!(direct.mass_matrix(&q), reread.mass_matrix(&q));
    assert_eq!(direct.gravity(&q), reread.gravity(&q));
}

fn urdf_problems(text: &str) -> Vec<String> {
    match import(text, MimicMode::Couple) {
        Err(ModelError::Urdf { problems, .. }) => problems
            .into_iter()
            .map(|p| format!("{}:{}: {}", p.line, p.column, p.message))
            .collect(),
        other => panic!("expected located problems, got {other:?}"),
    }
}

/// A leader that itself mimics, and a `<mimic>` without `joint`, are refused at the element
/// (a leader that is no joint of the file is a warning: `urdf_warnings`, and the test above).
#[test]
fn a_chained_or_missing_leader_attribute_is_reported_at_the_mimic_element() {
    let line = GRIPPER
        .lines()
        .position(|l| l.contains("finger_joint2"))
        .unwrap()
        + 1;
    let column = GRIPPER
        .lines()
        .nth(line - 1)
        .unwrap()
        .find("<mimic")
        .unwrap()
        + 1;
    let chained = GRIPPER.replace(
        r#"<mimic joint="finger_joint1" multiplier="12.5" offset="0.2"/>"#,
        r#"<mimic joint="finger_joint2" multiplier="12.5" offset="0.2"/>"#,
    );
    let problems = urdf_problems(&chained);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(
        problems[0].ends_with("joint `flap_joint` mimics `finger_joint2`, which itself mimics `finger_joint1`: chained mimic joints are not supported; couple `flap_joint` to `finger_joint1` directly (multipliers multiply, offsets add up)"),
        "{problems:?}"
    );
    let no_joint = GRIPPER.replace(r#"<mimic joint="finger_joint1"/>"#, "<mimic/>");
    let problems = urdf_problems(&no_joint);
    assert_eq!(
        problems,
        [format!(
            "{line}:{column}: joint `finger_joint2`: `<mimic>` has no `joint` attribute; add it"
        )]
    );
}

#[test]
fn a_mimic_problem_in_ron_names_its_field() {
    let text = coupled_pair("Auto", 1.0, 0.0).replace(r#"joint: "a""#, r#"joint: "c""#);
    match Model::parse(&text, "pair.ron") {
        Err(ModelError::Invalid { problems, .. }) => {
            let fields: Vec<&str> = problems.iter().map(|p| p.field.as_str()).collect();
            assert_eq!(fields, ["joints[1].mimic.joint"], "{problems:?}");
        }
        other => panic!("expected a validation problem, got {other:?}"),
    }
}

/// Pinocchio's mimic model (`buildModelFromUrdf(path, mimic=True)`, made by
/// tools/oracle/mimic_fixture.py): M, nle, G, RNEA and the forward dynamics at seeded states,
/// against both forms.
#[test]
fn the_gripper_matches_pinocchios_mimic_model() {
    let text = include_str!("../../fixtures/pinocchio/mimic_gripper.json");
    let fx: Value = serde_json::from_str(text).expect("fixture JSON");
    let model = import(GRIPPER, MimicMode::Couple).unwrap();
    let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["wrist", "finger_joint1"]);
    assert_eq!(fx["joint_names"], serde_json::json!(names));
    let numbers = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|x| match x {
                Value::Array(row) => row.iter().map(|y| y.as_f64().unwrap()).collect(),
                other => vec![other.as_f64().unwrap()],
            })
            .collect()
    };
    for form in [
        arm_codegen::model::Derivation::Lagrangian,
        arm_codegen::model::Derivation::Recursive,
    ] {
        let mut m = model.clone();
        m.derivation = form;
        let arm = Arm::from_model(m);
        for st in fx["states"].as_array().unwrap() {
            let [q, qd, qdd, tau] = ["q", "qd", "qdd", "tau"].map(|k| numbers(&st[k]));
            let at = format!("{form:?} at q = {q:?}");
            let check = |what: &str, got: &[f64], want: &[f64]| {
                arm_tests::assert_close(&format!("{what} {at}"), got, want, 1e-12);
            };
            check(
                "M",
                arm.mass_matrix(&q).transpose().as_slice(),
                &numbers(&st["M"]),
            );
            check("G", arm.gravity(&q).as_slice(), &numbers(&st["G"]));
            let nle = arm.coriolis(&q, &qd) + arm.gravity(&q);
            check("nle", nle.as_slice(), &numbers(&st["nle"]));
            check(
                "rnea",
                arm.inverse_dynamics(&q, &qd, &qdd).as_slice(),
                &numbers(&st["rnea"]),
            );
            let fd = arm.forward_dynamics(&q, &qd, &tau).unwrap();
            check("fd", fd.as_slice(), &numbers(&st["fd"]));
        }
    }
}

/// The emitted Rust of the gripper (with Coulomb friction on the leading finger, so `tanh`)
/// compiles (rustc, warnings denied) and prints what the interpreter computes, for the
/// functions with a mimic joint's trigonometry in them.
#[test]
fn the_emitted_rust_of_a_mimic_model_compiles_and_equals_the_interpreter() {
    use arm_codegen::emit::rust::{self, RustOptions};
    use arm_codegen::program::Inputs;
    let text = GRIPPER.replace(
        r#"<limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>"#,
        r#"<limit lower="0" upper="0.04" effort="20" velocity="0.2"/><dynamics friction="0.4"/></joint>"#,
    );
    let model = import(&text, MimicMode::Couple).unwrap();
    assert_eq!(model.joints[1].coulomb, 0.4);
    let analysis = arm_codegen::analyze(model);
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("mimic_rust");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("gripper.rs"),
        rust::emit(&analysis, &RustOptions::default()).unwrap(),
    )
    .unwrap();
    let (q, qd, qdd, tau) = ([0.4, 0.013], [-0.7, 0.2], [1.1, -0.5], [0.3, 2.0]);
    let main = format!(
        "#![deny(warnings)]\n#[allow(dead_code)]\nmod gripper {{ include!(\"gripper.rs\"); }}\nfn main() {{\n    let (q, qd, qdd, tau) = ({q:?}, {qd:?}, {qdd:?}, {tau:?});\n    println!(\"{{:?}}\", gripper::mass_matrix(&q).concat());\n    println!(\"{{:?}}\", gripper::inverse_dynamics(&q, &qd, &qdd));\n    println!(\"{{:?}}\", gripper::forward_dynamics(&q, &qd, &tau).unwrap());\n    println!(\"{{:?}}\", gripper::forward_kinematics(&q));\n}}\n"
    );
    std::fs::write(dir.join("main.rs"), main).unwrap();
    let exe = dir.join("driver");
    let built = std::process::Command::new("rustc")
        .args(["--edition", "2021", "-O", "-o"])
        .arg(&exe)
        .arg(dir.join("main.rs"))
        .output()
        .expect("run rustc");
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    let out = std::process::Command::new(&exe).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let printed: Vec<Vec<f64>> = text
        .lines()
        .map(|l| {
            l.trim_matches(|c| c == '[' || c == ']')
                .split(", ")
                .map(|x| x.parse().unwrap())
                .collect()
        })
        .collect();
    let inputs = Inputs {
        q: &q,
        qd: &qd,
        qdd: &qdd,
        tau: &tau,
        ..Default::default()
    };
    for (k, name) in [
        "mass_matrix",
        "inverse_dynamics",
        "forward_dynamics",
        "forward_kinematics",
    ]
    .iter()
    .enumerate()
    {
        let want = analysis.functions.get(name).unwrap().run(&inputs).unwrap();
        assert_eq!(
            printed[k],
            want.concat(),
            "{name}: emitted Rust vs interpreter"
        );
    }
}

/// A `<mimic>` that names no joint of the file couples nothing: in either mode the joint is an
/// independent degree of freedom, the model the file without the `<mimic>` element gives.
#[test]
fn a_mimic_of_no_joint_leaves_the_joint_independent() {
    let path =
        arm_tests::workspace_root().join("tests/fixtures/urdf/warnings/mimic_of_no_joint.urdf");
    let text = std::fs::read_to_string(path).unwrap();
    let plain: String = text
        .lines()
        .filter(|l| !l.contains("<mimic"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(plain, text);
    let want = Arm::from_model(import(&plain, MimicMode::Couple).unwrap());
    assert_eq!(want.dof(), 2);
    for mode in [MimicMode::Couple, MimicMode::Lock] {
        let model = import(&text, mode).unwrap();
        assert_eq!(model.warnings.len(), 1, "{mode:?}: {:?}", model.warnings);
        let got = Arm::from_model(model);
        assert_eq!(got.dof(), 2, "{mode:?}");
        let mut r = rng(25);
        for _ in 0..5 {
            let (q, qd, qdd) = (
                random_vec(&mut r, 2, 1.0),
                random_vec(&mut r, 2, 1.0),
                random_vec(&mut r, 2, 1.0),
            );
            let d =
                (got.inverse_dynamics(&q, &qd, &qdd) - want.inverse_dynamics(&q, &qd, &qdd)).amax();
            assert!(d < 1e-14, "{mode:?}: {d:e}");
        }
    }
}
