//! URDF sub-chains and locked joints (`--root`, `--tip`, `--lock`, and the RON model that
//! names a URDF file), on the hand-written tree `tests/fixtures/urdf/branched.urdf`:
//!
//! - a sub-chain against the same chain written alone (`left_arm.urdf`);
//! - every selection against the rows and columns of the whole tree's M, C·q̇ and G at the
//!   same state with the other joints still: holding a joint fixes its coordinate, so the
//!   reduced Lagrangian is the full one at q̇ = 0 in the held coordinates, and its equations
//!   are the full equations' rows of the kept joints (the root's frame is the world's here:
//!   the joints above the torso have no rotation in their origins);
//! - a locked joint against the file with that joint made fixed and its origin composed by
//!   hand, and a lock at 0 against a plain fixed joint (exactly);
//! - the selection's errors, and the RON form against the direct import.

use arm_codegen::model::urdf::{self, ImportOptions};
use arm_codegen::model::{Model, ModelError};
use arm_tests::{random_vec, rng, workspace_root, Arm};
use nalgebra::{DMatrix, DVector};

const FIXTURE: &str = "tests/fixtures/urdf/branched.urdf";

fn text(relative: &str) -> String {
    std::fs::read_to_string(workspace_root().join(relative)).unwrap()
}

fn options(root: Option<&str>, tip: Option<&str>, lock: &[(&str, f64)]) -> ImportOptions {
    ImportOptions {
        root: root.map(str::to_string),
        tip: tip.map(str::to_string),
        lock: lock.iter().map(|&(j, v)| (j.to_string(), v)).collect(),
        ..ImportOptions::default()
    }
}

fn import(text: &str, options: &ImportOptions) -> Model {
    urdf::import(text, "branched.urdf", options)
        .and_then(urdf::UrdfImport::into_model)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn joint_names(m: &Model) -> Vec<&str> {
    m.joints.iter().map(|j| j.name.as_str()).collect()
}

/// ‖got − want‖ ≤ rel · ‖want‖ (the functions compared here are not zero).
fn assert_relative(what: &str, got: &[f64], want: &[f64], rel: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
    let scale = norm(&mut want.iter().copied());
    let error = norm(&mut got.iter().zip(want).map(|(g, w)| g - w));
    assert!(
        scale > 0.0 && error <= rel * scale,
        "{what}: got {got:?}, want {want:?} (relative error {:e})",
        error / scale
    );
}

/// M, C·q̇ and G of two models with the same joints, at seeded states.
fn assert_same_dynamics(a: &Model, b: &Model) {
    assert_eq!(joint_names(a), joint_names(b));
    let n = a.dof();
    let (a, b) = (Arm::from_model(a.clone()), Arm::from_model(b.clone()));
    let mut r = rng(22);
    for _ in 0..4 {
        let q = random_vec(&mut r, n, 1.0);
        let qd = random_vec(&mut r, n, 1.0);
        let m = |arm: &Arm| arm.mass_matrix(&q).as_slice().to_vec();
        assert_relative("M", &m(&a), &m(&b), 1e-12);
        assert_relative(
            "C·q̇",
            a.coriolis(&q, &qd).as_slice(),
            b.coriolis(&q, &qd).as_slice(),
            1e-12,
        );
        assert_relative(
            "G",
            a.gravity(&q).as_slice(),
            b.gravity(&q).as_slice(),
            1e-12,
        );
    }
}

#[test]
fn a_sub_chain_equals_the_chain_written_alone() {
    let selected = import(&text(FIXTURE), &options(Some("torso"), Some("l_fore"), &[]));
    let alone = import(
        &text("tests/fixtures/urdf/left_arm.urdf"),
        &ImportOptions::with_tool(Some("l_fore")),
    );
    assert_eq!(joint_names(&selected), ["l_shoulder", "l_elbow"]);
    assert_same_dynamics(&selected, &alone);
    // The moving links are the same bodies (the hand and the finger merged into the forearm);
    // the base differs by the head and the right arm, fixed mass on it.
    assert_eq!(
        format!("{:?}", &selected.links[1..]),
        format!("{:?}", &alone.links[1..])
    );
    assert_eq!(
        format!("{:?}", selected.joints),
        format!("{:?}", alone.joints)
    );
    assert_eq!(selected.links[0].name, "torso");
    assert_eq!(selected.links[0].mass, 3.0 + 1.0 + 1.2);
    assert_eq!(alone.links[0].mass, 3.0);
    assert_eq!(selected.end_effector, alone.end_effector);
}

/// The kept joints' rows and columns of the whole tree's M, C·q̇ and G, with every other joint
/// at its held value and still.
fn assert_rows_of_the_whole_tree(selection: &ImportOptions, kept: &[&str]) {
    let text = text(FIXTURE);
    let whole = import(&text, &ImportOptions::default());
    let part = import(&text, selection);
    assert_eq!(joint_names(&part), kept, "{selection:?}");
    let index: Vec<usize> = kept
        .iter()
        .map(|k| whole.joints.iter().position(|j| j.name == *k).unwrap())
        .collect();
    let held: Vec<f64> = whole
        .joints
        .iter()
        .map(|j| {
            selection
                .lock
                .iter()
                .find(|(name, _)| *name == j.name)
                .map_or(0.0, |l| l.1)
        })
        .collect();
    let (whole, part) = (Arm::from_model(whole), Arm::from_model(part));
    let mut r = rng(5);
    for _ in 0..3 {
        let q = random_vec(&mut r, kept.len(), 1.0);
        let qd = random_vec(&mut r, kept.len(), 1.0);
        let (mut q_all, mut qd_all) = (held.clone(), vec![0.0; held.len()]);
        for (k, &i) in index.iter().enumerate() {
            q_all[i] = q[k];
            qd_all[i] = qd[k];
        }
        let rows = |v: DVector<f64>| index.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let m_all = whole.mass_matrix(&q_all);
        let m_rows = DMatrix::from_fn(kept.len(), kept.len(), |a, b| m_all[(index[a], index[b])]);
        let what = format!("{selection:?}");
        assert_relative(
            &format!("M {what}"),
            part.mass_matrix(&q).as_slice(),
            m_rows.as_slice(),
            1e-12,
        );
        assert_relative(
            &format!("C·q̇ {what}"),
            part.coriolis(&q, &qd).as_slice(),
            &rows(whole.coriolis(&q_all, &qd_all)),
            1e-12,
        );
        assert_relative(
            &format!("G {what}"),
            part.gravity(&q).as_slice(),
            &rows(whole.gravity(&q_all)),
            1e-12,
        );
    }
}

#[test]
fn every_selection_is_the_whole_tree_with_the_other_joints_held() {
    let shoulder_elbow = ["l_shoulder", "l_elbow"];
    // --root and --tip; a lock beyond the tip moves the fixed mass the forearm carries.
    assert_rows_of_the_whole_tree(
        &options(Some("torso"), Some("l_fore"), &[]),
        &shoulder_elbow,
    );
    assert_rows_of_the_whole_tree(
        &options(
            Some("torso"),
            Some("l_fore"),
            &[
                ("l_wrist", 0.8),
                ("l_finger_slide", 0.03),
                ("r_shoulder", -1.0),
            ],
        ),
        &shoulder_elbow,
    );
    // --tip alone: the root is the tree's.
    assert_rows_of_the_whole_tree(
        &options(None, Some("l_hand"), &[("l_elbow", -0.4)]),
        &["waist", "l_shoulder", "l_wrist"],
    );
    // --root alone: everything below it; the joints above the root turn gravity into its
    // frame (the shoulder's origin is rolled, and held at 0.6 here).
    assert_rows_of_the_whole_tree(
        &options(
            Some("l_upper"),
            None,
            &[("l_shoulder", 0.6), ("waist", -0.3)],
        ),
        &["l_elbow", "l_wrist", "l_finger_slide"],
    );
    assert_rows_of_the_whole_tree(
        &options(Some("torso"), None, &[]),
        &[
            "head_pan",
            "l_shoulder",
            "l_elbow",
            "l_wrist",
            "l_finger_slide",
            "r_shoulder",
        ],
    );
}

#[test]
fn a_locked_joint_is_the_fixed_joint_with_its_origin_composed_by_hand() {
    let text = text(FIXTURE);
    let locked = import(
        &text,
        &options(
            Some("torso"),
            None,
            &[("l_elbow", 0.7), ("l_finger_slide", 0.01)],
        ),
    );
    // Ry(0.2)·Ry(0.7) = Ry(0.9); the finger slides along y of a frame turned by Rz(π/2), which
    // is −x of the hand: (0.05, 0, 0) + 0.01·(−1, 0, 0) = (0.04, 0, 0).
    let by_hand = text
        .replace(
            r#"<joint name="l_elbow" type="revolute"><parent link="l_upper"/><child link="l_fore"/><origin xyz="0.25 0 0" rpy="0 0.2 0"/>"#,
            r#"<joint name="l_elbow" type="fixed"><parent link="l_upper"/><child link="l_fore"/><origin xyz="0.25 0 0" rpy="0 0.9 0"/>"#,
        )
        .replace(
            r#"<joint name="l_finger_slide" type="prismatic"><parent link="l_hand"/><child link="l_finger"/><origin xyz="0.05 0 0" "#,
            r#"<joint name="l_finger_slide" type="fixed"><parent link="l_hand"/><child link="l_finger"/><origin xyz="0.04 0 0" "#,
        );
    assert_eq!(by_hand.matches(r#"type="fixed""#).count(), 3);
    let fixed = import(&by_hand, &options(Some("torso"), None, &[]));
    assert_eq!(
        joint_names(&locked),
        ["head_pan", "l_shoulder", "l_wrist", "r_shoulder"]
    );
    assert_same_dynamics(&locked, &fixed);
}

#[test]
fn a_joint_locked_at_zero_is_a_fixed_joint() {
    let text = text(FIXTURE);
    let locked = import(&text, &options(None, None, &[("l_wrist", 0.0)]));
    let fixed = import(
        &text.replace(
            r#"<joint name="l_wrist" type="revolute">"#,
            r#"<joint name="l_wrist" type="fixed">"#,
        ),
        &ImportOptions::default(),
    );
    assert_eq!(format!("{:?}", locked.links), format!("{:?}", fixed.links));
    assert_eq!(
        format!("{:?}", locked.joints),
        format!("{:?}", fixed.joints)
    );
}

#[test]
fn the_notes_say_what_the_selection_dropped_merged_and_held() {
    let imported = urdf::import(
        &text(FIXTURE),
        "branched.urdf",
        &options(Some("torso"), Some("l_fore"), &[("l_wrist", 0.5)]),
    )
    .unwrap();
    let notes = imported.notes.join("\n");
    for expected in [
        "by `armgen import branched.urdf --root torso --tip l_fore --lock l_wrist=0.5`. Importing again rewrites this whole file",
        "Locked joints, merged like fixed joints with their origin moved by the joint's motion at the value: `l_wrist` (`l_hand` into `l_fore`) at 0.5 rad.",
        "Off the chain from `torso` to `l_fore`, joints held at 0 (`--lock` holds one elsewhere) and merged like fixed joints, their links fixed mass on the link they hang on; into `torso` (the fixed base: this mass does not change the dynamics): `head_pan`, `r_shoulder`; into `l_fore`: `l_finger_slide`.",
        "Dropped 2 links above or beside the root `torso` (the root is the fixed base: their joints and masses are not part of this model): `world`, `base`.",
    ] {
        assert!(notes.contains(expected), "{expected}\nnot in\n{notes}");
    }
    assert!(!notes.contains("rather than editing"), "{notes}");
}

/// The messages of an import that must fail on its options.
fn selection_errors(options: &ImportOptions) -> Vec<String> {
    match urdf::import(&text(FIXTURE), "branched.urdf", options) {
        Err(ModelError::Invalid { path, problems }) => {
            assert_eq!(path, "branched.urdf");
            problems
                .into_iter()
                .map(|p| format!("{}: {}", p.field, p.message))
                .collect()
        }
        Err(other) => panic!("expected option problems, got {other}"),
        Ok(_) => panic!("imported with {options:?}"),
    }
}

#[test]
fn every_bad_selection_is_reported_at_once_with_the_nearest_name() {
    assert_eq!(
        selection_errors(&options(
            Some("torsoo"),
            Some("l_forearm"),
            &[("l_elbw", 0.0)]
        )),
        [
            "root: `torsoo` is not a link of the robot; did you mean `torso`?",
            "tip: `l_forearm` is not a link of the robot (links are: world, base, torso, head, l_upper, l_fore, l_hand, l_finger, r_upper)",
            "lock: `l_elbw` is not a joint of the robot; did you mean `l_elbow`?",
        ]
    );
    assert_eq!(
        selection_errors(&options(Some("l_upper"), Some("r_upper"), &[])),
        ["tip: the tip link `r_upper` is not below the root link `l_upper` (its chain from the tree's root is world → base → torso → r_upper); name a tip below the root, or a root above the tip"]
    );
    assert_eq!(
        selection_errors(&options(Some("torso"), Some("torso"), &[])),
        ["tip: the tip link `torso` is the root link: the chain between them has no joint; name a link below the root"]
    );
    assert_eq!(
        selection_errors(&options(
            Some("l_upper"),
            None,
            &[
                ("l_elbow", 2.6),
                ("world_joint", 0.0),
                ("r_shoulder", 0.1),
                ("l_finger_slide", -0.01),
                ("l_wrist", 0.1),
                ("l_wrist", 0.2)
            ]
        )),
        [
            "lock: joint `l_elbow` cannot be locked at 2.6 rad: that is outside its limits [-2.5, 2.5] rad; lock it within them",
            "lock: joint `world_joint` is a fixed joint already; remove it from the locked joints",
            "lock: joint `r_shoulder` is neither above nor below the root link `l_upper`: it is dropped with its branch, so locking it changes nothing; remove it from the locked joints",
            "lock: joint `l_finger_slide` cannot be locked at -0.01 m: that is outside its limits [0, 0.04] m; lock it within them",
            "lock: joint `l_wrist` is locked twice; give one value",
        ]
    );
    let tool_above = ImportOptions {
        tool: Some("base".to_string()),
        ..options(Some("torso"), None, &[])
    };
    assert_eq!(
        selection_errors(&tool_above),
        ["tool: the tool link `base` is above the root link `torso`, so it is not part of the model; name a link below the root"]
    );
}

/// A scratch directory with the fixture and a RON model naming it.
fn scratch_with(ron: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let scratch = tempfile::tempdir().unwrap();
    let robots = scratch.path().join("robots");
    std::fs::create_dir(&robots).unwrap();
    std::fs::write(robots.join("branched.urdf"), text(FIXTURE)).unwrap();
    let model = scratch.path().join("left_arm.ron");
    std::fs::write(&model, ron).unwrap();
    (scratch, model)
}

const LEFT_ARM_RON: &str = r#"// The left arm of the branched tree, its wrist held at 0.5 rad.
(
    urdf: "robots/branched.urdf",
    name: "left_arm",
    root: "torso",
    tip: "l_fore",
    lock: {"l_wrist": 0.5},
    waypoints: [(name: "reach", xyz: (0.3, 0.2, 0.3))],
)
"#;

#[test]
fn a_ron_model_naming_a_urdf_is_the_direct_import() {
    let (scratch, model) = scratch_with(LEFT_ARM_RON);
    let loaded = Model::load(&model).unwrap_or_else(|e| panic!("{e}"));
    let direct = import(
        &text(FIXTURE),
        &options(Some("torso"), Some("l_fore"), &[("l_wrist", 0.5)]),
    );
    assert_eq!(loaded.name, "left_arm");
    assert_eq!(format!("{:?}", loaded.links), format!("{:?}", direct.links));
    assert_eq!(
        format!("{:?}", loaded.joints),
        format!("{:?}", direct.joints)
    );
    assert_eq!(loaded.end_effector, direct.end_effector);
    assert_eq!(loaded.waypoints.len(), 1);
    assert_eq!(
        urdf::referenced_urdf(LEFT_ARM_RON, &model.display().to_string()),
        Some(scratch.path().join("robots/branched.urdf"))
    );
    // The build API takes it like any model.
    let written = arm_codegen::Build::new()
        .model(&model)
        .out_dir(scratch.path())
        .quiet()
        .compile()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(written, [scratch.path().join("left_arm.rs")]);
}

#[test]
fn a_ron_model_naming_a_urdf_reports_problems_in_the_right_file() {
    let (_scratch, model) = scratch_with(&LEFT_ARM_RON.replace("\"l_fore\"", "\"l_for\""));
    let shown = model.display().to_string();
    let e = Model::load(&model).unwrap_err().to_string();
    assert_eq!(
        e,
        format!("error: {shown}: tip: `l_for` is not a link of the robot; did you mean `l_fore`?")
    );
    let (_scratch, model) = scratch_with(&LEFT_ARM_RON.replace("robots/", "elsewhere/"));
    let e = Model::load(&model).unwrap_err().to_string();
    assert!(
        e.contains("elsewhere/branched.urdf: cannot read the model file:")
            && e.contains(&format!(
                "(the URDF file `{}` names, relative to it)",
                model.display()
            )),
        "{e}"
    );
    let (_scratch, model) = scratch_with(&LEFT_ARM_RON.replace("lock:", "locks:"));
    let e = Model::load(&model).unwrap_err().to_string();
    assert!(e.contains("locks"), "{e}");
    // A problem of a section this file adds is this file's; one of the import is the URDF's,
    // at its element.
    let (_scratch, model) =
        scratch_with(&LEFT_ARM_RON.replace("(0.3, 0.2, 0.3)", "(inf, 0.2, 0.3)"));
    let e = Model::load(&model).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("error: {}: waypoints[0].xyz: ", model.display())),
        "{e}"
    );
    let (scratch, model) = scratch_with(LEFT_ARM_RON);
    let urdf = scratch.path().join("robots/branched.urdf");
    let bad = text(FIXTURE).replace(r#"lower="-2.5" upper="2.5""#, r#"lower="2.5" upper="-2.5""#);
    std::fs::write(&urdf, &bad).unwrap();
    let e = Model::load(&model).unwrap_err().to_string();
    let line = bad
        .lines()
        .position(|l| l.contains(r#"<joint name="l_elbow""#))
        .unwrap()
        + 1;
    assert!(
        e.starts_with(&format!("error: {}:{line}:", urdf.display())),
        "{e}"
    );
}

/// A mimic joint off the chain moves with its leader on it: the Panda with the tip on one
/// finger keeps the other finger coupled to it, so the selection is the whole arm and hand
/// (it used to hold the other finger at 0).
#[test]
fn a_mimic_joint_off_the_chain_stays_coupled_to_its_leader_on_it() {
    let text = text("tests/fixtures/urdf/panda_hand.urdf");
    let selected = import(
        &text,
        &options(Some("panda_link0"), Some("panda_leftfinger"), &[]),
    );
    let whole = import(&text, &ImportOptions::with_tool(Some("panda_leftfinger")));
    assert_eq!(selected.mimics.len(), 1, "the other finger is coupled");
    assert_same_dynamics(&selected, &whole);
}

/// `mimic: Lock` in a RON model that names a URDF is `armgen import --mimic lock`; the default
/// couples the mimic joint, as a direct import does.
#[test]
fn a_ron_model_naming_a_urdf_chooses_how_mimic_joints_are_modelled() {
    let hand = text("tests/fixtures/urdf/panda_hand.urdf");
    let scratch = tempfile::tempdir().unwrap();
    std::fs::write(scratch.path().join("panda_hand.urdf"), &hand).unwrap();
    let load = |mimic: &str| {
        let model = scratch.path().join("hand.ron");
        std::fs::write(&model, format!("(urdf: \"panda_hand.urdf\"{mimic})")).unwrap();
        Model::load(&model).unwrap_or_else(|e| panic!("{e}"))
    };
    let direct = |mode: urdf::MimicMode| {
        let options = ImportOptions {
            mimic: mode,
            ..ImportOptions::default()
        };
        import(&hand, &options)
    };
    for (field, mode, mimics) in [
        ("", urdf::MimicMode::Couple, 1),
        (", mimic: Couple", urdf::MimicMode::Couple, 1),
        (", mimic: Lock", urdf::MimicMode::Lock, 0),
    ] {
        let (loaded, want) = (load(field), direct(mode));
        assert_eq!(loaded.mimics.len(), mimics, "{field}");
        assert_eq!(joint_names(&loaded), joint_names(&want), "{field}");
        assert_same_dynamics(&loaded, &want);
    }
}
