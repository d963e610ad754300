//! What URDF import accepts with a warning or a note rather than refusing (issue 22): inertia
//! tensors no rigid body has but that leave the dynamics defined, moving links with geometry
//! and no `<inertial>`, files xacro wrote that use no xacro, and the idioms for "no such
//! limit". The fixtures are the small files of `tests/fixtures/urdf/`, their first line says
//! what each holds; the warnings are snapshotted, strict mode turns them into errors.

use arm_codegen::model::{urdf, Model, ModelError, Warning};
use arm_tests::workspace_root;

fn description(text: &str) -> String {
    let first = text.lines().next().unwrap_or("");
    assert!(
        first.starts_with("<!-- "),
        "the first line says what the file holds"
    );
    first
        .trim_start_matches("<!-- ")
        .trim_end_matches(" -->")
        .to_string()
}

#[test]
fn every_warned_urdf_loads_with_located_warnings_that_strict_mode_refuses() {
    let files = crate::urdf::urdf_files("tests/fixtures/urdf/warnings");
    assert!(files.len() >= 3, "only {} files", files.len());
    let mut cases = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let model = Model::load(path).unwrap_or_else(|e| panic!("{e}"));
        assert!(!model.warnings.is_empty(), "{}", path.display());
        let mut rendered = Vec::new();
        for w in &model.warnings {
            let Warning::Urdf {
                path: shown,
                problem,
            } = w
            else {
                panic!("a URDF warning is located in the file: {w:?}");
            };
            assert_eq!(shown, &path.display().to_string());
            assert!(problem.warning);
            let line = text.lines().nth(problem.line - 1).expect("the line exists");
            assert_eq!(problem.source_line, line);
            let prefix = format!(
                "warning: {}:{}:{}: ",
                path.display(),
                problem.line,
                problem.column
            );
            assert!(w.to_string().starts_with(&prefix), "{w}");
            rendered.push(w.to_string());
        }
        // Strict mode: the same problems, as errors, whether asked of the model or the import.
        let strict = model
            .clone()
            .deny_warnings()
            .expect_err("strict mode refuses");
        let ModelError::Urdf { problems, .. } = &strict else {
            panic!("located errors, got {strict}");
        };
        assert_eq!(problems.len(), model.warnings.len());
        assert!(problems
            .iter()
            .all(|p| !p.warning && p.message.ends_with("(a warning, refused in strict mode)")));
        assert!(strict.to_string().starts_with("error: "), "{strict}");
        let options = urdf::ImportOptions {
            strict: true,
            ..Default::default()
        };
        let imported = urdf::import(&text, &path.display().to_string(), &options)
            .and_then(urdf::UrdfImport::into_model);
        assert_eq!(
            imported.expect_err("strict import refuses").to_string(),
            strict.to_string()
        );
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        cases.push((name, description(&text), rendered.join("\n\n")));
    }
    arm_tests::assert_snapshots!(cases);
}

#[test]
fn a_massless_link_with_geometry_is_massless_and_the_hand_beyond_it_still_moves() {
    let m = Model::load(
        workspace_root().join("tests/fixtures/urdf/warnings/geometry_without_inertial.urdf"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // The hand (0.5 kg, 0.25 m out along x) merges into the massless forearm.
    let forearm = m.links.iter().find(|l| l.name == "forearm").unwrap();
    assert_eq!(forearm.mass, 0.5);
    assert_eq!(forearm.com, [0.25, 0.0, 0.0]);
}

#[test]
fn the_ron_import_writes_carries_the_warnings_as_comments_and_warns_by_field() {
    let path = "tests/fixtures/urdf/warnings/inertia_triangle.urdf";
    let text = std::fs::read_to_string(workspace_root().join(path)).unwrap();
    let imported = urdf::import(&text, path, &urdf::ImportOptions::default()).unwrap();
    let ron = imported.to_ron();
    let w = &imported.warnings[0];
    let comment = format!("// Warning: {path}:{}:{}: link `camera`", w.line, w.column);
    assert!(ron.contains(&comment), "{ron}");
    // The written model loads (the tensor is used as written), with the warning at its field.
    let m = Model::parse(&ron, "camera.ron").unwrap_or_else(|e| panic!("{e}\n{ron}"));
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    let Warning::Field { problem, .. } = &m.warnings[0] else {
        panic!("a RON warning is at a field: {:?}", m.warnings[0]);
    };
    assert_eq!(problem.field, "links[2].inertia");
    assert!(
        problem.message.contains("triangle inequality"),
        "{}",
        problem.message
    );
}

#[test]
fn a_file_xacro_wrote_that_uses_no_xacro_imports() {
    let m = Model::load(workspace_root().join("tests/fixtures/urdf/xacro_namespace_only.urdf"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.dof(), 1);
    assert!(m.warnings.is_empty());
}

#[test]
fn a_xacro_argument_in_a_name_is_still_refused_at_the_value() {
    let text = "<robot name=\"arm\">\n  <link name=\"$(arg prefix)base\"/>\n</robot>\n";
    let e = Model::parse(text, "x.urdf").expect_err("xacro is refused");
    assert_eq!(e.location(), Some((2, 15)), "{e}");
    assert!(e.to_string().contains("is a xacro expression"), "{e}");
}

#[test]
fn the_idioms_for_no_limit_give_no_limit_and_a_note() {
    let path = "tests/fixtures/urdf/limit_idioms.urdf";
    let text = std::fs::read_to_string(workspace_root().join(path)).unwrap();
    let imported = urdf::import(&text, path, &urdf::ImportOptions::default()).unwrap();
    let notes: Vec<&String> = imported
        .notes
        .iter()
        .filter(|n| n.starts_with("Limits:"))
        .collect();
    assert_eq!(
        notes,
        [
            "Limits: `lower` equal to `upper` on a revolute joint read as no position limits for `equal`.",
            "Limits: `effort=\"0\"` read as no effort limit for `zero`.",
            "Limits: `velocity=\"0\"` read as no velocity limit for `zero`.",
            "Limits: limits of magnitude 1e6 or more (armgen's bound for model constants) read as none for `huge`.",
        ]
    );
    assert!(imported.warnings.is_empty());
    let m = imported.into_model().unwrap_or_else(|e| panic!("{e}"));
    let inf = f64::INFINITY;
    let limits: Vec<((f64, f64, f64), f64)> = m
        .joints
        .iter()
        .map(|j| (j.limits, j.velocity_limit))
        .collect();
    assert_eq!(
        limits,
        [
            ((-inf, inf, 10.0), 2.0),
            ((-inf, inf, inf), inf),
            ((-inf, inf, 7.0), inf),
        ]
    );
}

#[test]
fn a_ron_file_with_an_inertia_no_body_has_loads_with_a_warning_at_its_field() {
    let path = "tests/fixtures/ron/inertia_triangle.ron";
    let m = Model::load(workspace_root().join(path)).unwrap_or_else(|e| panic!("{e}"));
    let [w] = m.warnings.as_slice() else {
        panic!("one warning: {:?}", m.warnings);
    };
    assert!(matches!(w, Warning::Field { problem, .. } if problem.field == "links[1].inertia"));
    let text = std::fs::read_to_string(workspace_root().join(path)).unwrap();
    let description = text
        .lines()
        .next()
        .unwrap()
        .trim_start_matches("// ")
        .to_string();
    let shown = w
        .to_string()
        .replace(&workspace_root().join(path).display().to_string(), path);
    arm_tests::assert_snapshots!([("ron_inertia_triangle".to_string(), description, shown)]);
    assert!(m.deny_warnings().is_err());
}

#[test]
fn build_refuses_a_model_with_warnings_only_when_strict() {
    let scratch = tempfile::tempdir().unwrap();
    let model = workspace_root().join("tests/fixtures/urdf/warnings/inertia_triangle.urdf");
    let build = || {
        arm_codegen::Build::new()
            .model(&model)
            .out_dir(scratch.path())
            .quiet()
    };
    let e = build()
        .strict(true)
        .compile()
        .expect_err("strict refuses the warning");
    assert!(
        matches!(&e, arm_codegen::BuildError::Model(ModelError::Urdf { problems, .. })
            if problems.len() == 1 && problems[0].message.contains("link `camera`")),
        "{e}"
    );
    assert_eq!(
        std::fs::read_dir(scratch.path()).unwrap().count(),
        0,
        "nothing is written"
    );
    let written = build().compile().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(written.len(), 1, "{written:?}");
}
