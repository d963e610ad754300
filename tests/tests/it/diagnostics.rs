//! Every file in `models/invalid/` must fail to load, with the message snapshotted; every
//! `models/*.ron` must load. Paths are relative to the workspace root so that the snapshot text
//! is the same on every machine.

use std::path::{Path, PathBuf};
use std::sync::Once;

use arm_codegen::model::{Model, ModelError};

/// Files that fail in the parser, with the line and column the caret must point at: the place
/// the mistake was made, not where RON noticed it.
const SYNTAX: &[(&str, usize, usize)] = &[
    ("missing_field.ron", 10, 53),
    ("syntax_missing_comma.ron", 8, 19),
    ("syntax_unclosed_bracket.ron", 8, 5),
    ("unknown_field.ron", 7, 23),
    ("unknown_variant.ron", 10, 31),
    ("wrong_type.ron", 7, 29),
];

/// Makes the workspace root the current directory. Every test in this binary wants the same
/// directory, so running this from parallel tests is harmless.
fn at_workspace_root() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
            .expect("the workspace root exists");
    });
}

/// The `.ron` files of `dir` (relative to the workspace root), sorted.
fn ron_files(dir: &str) -> Vec<PathBuf> {
    at_workspace_root();
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {dir}: {e}"))
        .map(|entry| Path::new(dir).join(entry.expect("a directory entry").file_name()))
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

fn file_name(path: &Path) -> &str {
    path.file_name()
        .and_then(|n| n.to_str())
        .expect("a UTF-8 file name")
}

fn load_err(path: &Path) -> ModelError {
    match Model::load(path) {
        Ok(_) => panic!("{} loaded, but it is in models/invalid/", path.display()),
        Err(e) => e,
    }
}

#[test]
fn every_invalid_model_is_rejected_with_a_snapshotted_message() {
    let files = ron_files("models/invalid");
    assert!(
        files.len() >= 16,
        "models/invalid/ has only {} files",
        files.len()
    );
    let mut cases = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).expect("readable");
        let first = text.lines().next().unwrap_or("");
        assert!(
            first.starts_with("// Problem: "),
            "{}: the first line must say which problem the file contains",
            path.display()
        );
        let message = load_err(path).to_string();
        assert!(message.starts_with("error: "), "{message}");
        let name = file_name(path).trim_end_matches(".ron").to_string();
        cases.push((name, first.trim_start_matches("// ").to_string(), message));
    }
    arm_tests::assert_snapshots!(cases);
}

#[test]
fn syntax_errors_point_at_the_line_of_the_mistake() {
    for &(name, line, column) in SYNTAX {
        let path = Path::new("models/invalid").join(name);
        at_workspace_root();
        match load_err(&path) {
            e @ ModelError::Syntax { .. } => {
                assert_eq!(e.location(), Some((line, column)), "{name}:\n{e}");
                let ModelError::Syntax {
                    source_line,
                    path: shown,
                    ..
                } = &e
                else {
                    unreachable!()
                };
                let text = std::fs::read_to_string(&path).expect("readable");
                assert_eq!(
                    source_line,
                    text.lines().nth(line - 1).expect("the line exists")
                );
                assert_eq!(shown, &format!("models/invalid/{name}"));
            }
            other => panic!("{name}: expected a syntax error, got:\n{other}"),
        }
    }
}

#[test]
fn every_other_invalid_model_fails_validation_with_well_formed_problems() {
    for path in ron_files("models/invalid") {
        let name = file_name(&path);
        if SYNTAX.iter().any(|&(s, _, _)| s == name) {
            continue;
        }
        match load_err(&path) {
            ModelError::Invalid { problems, .. } => {
                assert!(!problems.is_empty(), "{name}");
                for p in &problems {
                    assert!(
                        !p.field.is_empty(),
                        "{name}: a problem without a field path: {p:?}"
                    );
                    let first = p.message.chars().next().expect("a message");
                    assert!(
                        !first.is_uppercase(),
                        "{name}: messages start lowercase: {p:?}"
                    );
                    assert!(
                        !p.message.ends_with('.'),
                        "{name}: messages have no final period: {p:?}"
                    );
                }
            }
            other => {
                panic!("{name}: expected validation problems (or add it to SYNTAX), got:\n{other}")
            }
        }
    }
}

#[test]
fn several_problems_are_reported_together() {
    at_workspace_root();
    match load_err(Path::new("models/invalid/several_problems.ron")) {
        ModelError::Invalid { problems, .. } => {
            assert!(
                problems.len() >= 4,
                "only {} problems: {problems:#?}",
                problems.len()
            );
        }
        other => panic!("expected validation problems, got:\n{other}"),
    }
}

#[test]
fn every_valid_model_loads() {
    let files = ron_files("models");
    assert!(!files.is_empty());
    for path in files {
        if let Err(e) = Model::load(&path) {
            panic!("{} must load:\n{e}", path.display());
        }
    }
}
