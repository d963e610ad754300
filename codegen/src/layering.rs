//! The architecture test: the pipeline runs one way, as ARCHITECTURE.md draws it. Every
//! `crate::…` path in the library's non-test code is read from the source files, and a
//! module that names a module of its own layer or a higher one fails the test.

use std::path::Path;

/// The layers, lowest first. A module may name modules of lower layers only; the leaves name
/// none. `build` (the build-script API) and `report` sit side by side above the emitters.
const LAYERS: &[&[&str]] = &[
    &["names", "text", "io"],
    &["expr"],
    &["model"],
    &["mechanics"],
    &["program"],
    &["control"],
    &["identify"],
    &["analysis"],
    &["emit"],
    &["build", "report"],
];

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// `text` without its `#[cfg(test)]` items (a test may use anything) and comments.
fn non_test_code(text: &str) -> String {
    let mut out = String::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("#[cfg(test)]") {
            let indent = &line[..line.len() - trimmed.len()];
            // Skip the item: the one line of `mod x;`, or to the line `}` at its indentation.
            let first = lines.next().unwrap_or_default();
            if !first.trim_end().ends_with(';') {
                let end = format!("{indent}}}");
                lines.by_ref().find(|next| *next == end);
            }
            continue;
        }
        let code = match trimmed.find("//") {
            Some(at) => &trimmed[..at],
            None => trimmed,
        };
        out.push_str(code);
        out.push('\n');
    }
    out
}

/// What the crate root re-exports, and from which module (`pub use analysis::{analyze, …};`
/// in lib.rs gives `(analyze, analysis)`): `use crate::analyze` names `analysis`.
fn root_items(lib: &str) -> Vec<(String, String)> {
    let mut items = Vec::new();
    for line in lib.lines() {
        let Some(path) = line.trim().strip_prefix("pub use ") else {
            continue;
        };
        let module = first_segment(path);
        let rest = path[module.len()..].trim_start_matches("::");
        let names = rest
            .trim_start_matches('{')
            .trim_end_matches(';')
            .trim_end_matches('}');
        for name in names.split(',') {
            let last = name.rsplit("::").next().unwrap_or_default();
            items.push((first_segment(last), module.clone()));
        }
    }
    items
}

/// The top-level modules a source text names through `crate::` paths (a re-exported item
/// counts as its module).
fn named_modules(code: &str, root: &[(String, String)]) -> Vec<String> {
    let mut names = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        let rest = &code[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a, b::c, d}`: the first segment of each top-level entry.
            let mut depth = 0;
            let mut entry = String::new();
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        names.push(first_segment(&entry));
                        entry.clear();
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 {
                    entry.push(c);
                }
            }
            names.push(first_segment(&entry));
        } else {
            names.push(first_segment(rest));
        }
    }
    names.retain(|n| !n.is_empty());
    names
        .into_iter()
        .map(|n| {
            root.iter()
                .find(|(item, _)| *item == n)
                .map_or(n.clone(), |(_, m)| m.clone())
        })
        .collect()
}

fn first_segment(path: &str) -> String {
    path.trim()
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// Every `(file, module, named module)` that breaks the layering, for the sources under `src`.
fn violations(src: &Path) -> Vec<String> {
    let root = root_items(&std::fs::read_to_string(src.join("lib.rs")).unwrap_or_default());
    let mut found = Vec::new();
    let mut files = Vec::new();
    collect_rs(src, &mut files);
    files.sort();
    for file in files {
        let rel = file.strip_prefix(src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = top.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "bin" || module == "layering" || rel.ends_with("tests.rs") {
            continue;
        }
        let own =
            layer(&module).unwrap_or_else(|| panic!("module `{module}` has no layer in LAYERS"));
        let code = non_test_code(&std::fs::read_to_string(&file).unwrap());
        for named in named_modules(&code, &root) {
            if named == module {
                continue;
            }
            match layer(&named) {
                Some(l) if l < own => {}
                _ => found.push(format!(
                    "{}: `{module}` names `crate::{named}`",
                    rel.display()
                )),
            }
        }
    }
    found.sort();
    found.dedup();
    found
}

fn collect_rs(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect_rs(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_module_names_a_module_of_its_own_layer_or_a_higher_one() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let found = violations(&src);
    assert!(
        found.is_empty(),
        "the pipeline runs one way (ARCHITECTURE.md):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_crate_root_only_declares_modules_and_re_exports() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs");
    let code = non_test_code(&std::fs::read_to_string(src).unwrap());
    for line in code.lines().filter(|l| !l.trim().is_empty()) {
        let item = line
            .trim_start_matches("pub ")
            .trim_start_matches("pub(crate) ");
        let allowed = item.starts_with("mod ")
            || item.starts_with("use ")
            || line.starts_with('#')
            || line.starts_with("//!");
        assert!(
            allowed,
            "lib.rs holds `{line}`: code belongs in a module of its own"
        );
    }
}

#[test]
fn an_upward_import_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir_all(src.join("model")).unwrap();
    std::fs::write(
        src.join("model/urdf.rs"),
        "use crate::{expr::Id, emit::C};\nfn f() { crate::names::x(); }\n",
    )
    .unwrap();
    std::fs::write(src.join("program.rs"), "use crate::analyze;\n#[cfg(test)]\nmod tests {\n    use super::*;\n    use crate::report::X;\n}\nfn g() { crate::control::f() }\n").unwrap();
    std::fs::write(src.join("names.rs"), "// crate::model in a comment\n").unwrap();
    std::fs::write(
        src.join("lib.rs"),
        "pub use analysis::{analyze, Analysis};\n",
    )
    .unwrap();
    assert_eq!(
        violations(src),
        [
            "model/urdf.rs: `model` names `crate::emit`",
            "program.rs: `program` names `crate::analysis`",
            "program.rs: `program` names `crate::control`",
        ]
    );
}
