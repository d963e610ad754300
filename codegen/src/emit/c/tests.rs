//! The C back end's unit tests: every file-scope name is an entry of `C_NAMES`, constants
//! beyond the precision are errors, user text stays inside comments.

use super::*;
use crate::emit::rust::{self, RustOptions};
use crate::model::Model;
use crate::names::C_NAMES;
use crate::program::Op;

const SOFYAN: &str = include_str!("../../../../models/sofyan3dof.ron");
const PENDULUM: &str = include_str!("../../../../models/pendulum.ron");

fn analysis(text: &str) -> Analysis {
    crate::analyze(Model::parse(text, "models/x.ron").unwrap_or_else(|e| panic!("{e}")))
}

fn options(precision: Precision) -> COptions {
    COptions { precision }
}

/// The names a header declares at file scope, from its lines; panics on a line at file
/// scope this does not understand, so that no declaration goes unchecked.
fn declared(header: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut names = Vec::new();
    let mut in_comment = false;
    let mut in_struct = false;
    for line in header.lines() {
        if in_comment {
            in_comment = !line.contains("*/");
            continue;
        }
        if line.starts_with("/*") {
            in_comment = !line.contains("*/");
            continue;
        }
        if line.is_empty() || line.starts_with(' ') || line == "}" {
            continue;
        }
        if in_struct {
            if let Some(rest) = line.strip_prefix("} ") {
                names.push(ident(rest));
                in_struct = false;
                continue;
            }
        }
        if let Some(rest) = line
            .strip_prefix("#define ")
            .or_else(|| line.strip_prefix("#ifndef "))
        {
            names.push(ident(rest));
        } else if let Some(sig) = line.strip_prefix("static inline ") {
            let before = sig.split('(').next().unwrap_or("");
            names.push(before.split_whitespace().last().unwrap_or("").to_string());
        } else if line == "typedef struct {" {
            in_struct = true;
        } else {
            let known = [
                "#include <",
                "#if defined(__AVR__)",
                "#if defined(ARMGEN_LIBM_TRIG)",
                "#else",
                "#endif",
                "#ifdef __cplusplus",
                "extern \"C\" {",
                "} /* extern \"C\" */",
            ];
            assert!(
                known.iter().any(|k| line.starts_with(k)),
                "a file-scope line the test does not know: {line:?}"
            );
        }
    }
    names
}

#[test]
fn every_file_scope_name_is_an_entry_of_c_names() {
    let gravity_compensated = SOFYAN.replace("form: Feedforward", "form: GravityCompensation");
    for text in [SOFYAN, gravity_compensated.as_str(), PENDULUM] {
        let a = analysis(text);
        let model = &a.model.name;
        for precision in [Precision::F32, Precision::F64] {
            let header = emit(&a, &options(precision)).unwrap();
            let names = declared(&header);
            assert!(names.len() > 10, "{names:?}");
            for name in names {
                let entry = name
                    .strip_prefix(&format!("{model}_"))
                    .or_else(|| name.strip_prefix(&format!("{}_", model.to_uppercase())))
                    .unwrap_or_else(|| panic!("`{name}` does not start with the model name"));
                assert!(
                    C_NAMES.contains(&entry),
                    "`{name}`: `{entry}` is not in names::C_NAMES"
                );
            }
        }
    }
}

/// Replaces the first constant of a function with `value`.
fn set_constant(a: &mut Analysis, function: &str, value: f64) {
    let p = a
        .functions
        .programs
        .iter_mut()
        .find(|p| p.name == function)
        .unwrap();
    let op = p
        .ops
        .iter_mut()
        .find(|op| matches!(op, Op::Const(_)))
        .expect("a constant");
    *op = Op::Const(crate::expr::Real::new(value));
}

#[test]
fn a_constant_beyond_the_precision_is_an_error_not_inf() {
    let mut a = analysis(PENDULUM);
    set_constant(&mut a, "gravity", 1e300);
    let message = "model `pendulum`: function `gravity` has the constant 1e300, which float (f32) cannot represent; emit in double precision or rescale the model";
    let error = emit(&a, &options(Precision::F32)).unwrap_err();
    assert_eq!(error.to_string(), message);
    let rust_f32 = RustOptions {
        precision: Precision::F32,
        libm: false,
    };
    assert_eq!(rust::emit(&a, &rust_f32).unwrap_err().to_string(), message);
    assert!(rust::items(&a, &rust_f32).is_err());
    // A selection without the function has no such constant.
    let others = vec!["mass_matrix".to_string()];
    assert!(emit_functions(&a, &options(Precision::F32), Some(&others)).is_ok());
    // Double holds it.
    let header = emit(&a, &options(Precision::F64)).unwrap();
    assert!(header.contains("1e300") && !header.contains("inf"));
    assert!(rust::emit(&a, &RustOptions::default()).is_ok());
    set_constant(&mut a, "gravity", f64::INFINITY);
    assert!(emit(&a, &options(Precision::F64))
        .unwrap_err()
        .to_string()
        .contains("has the constant inf, which double (f64) cannot represent"));
    // The function table still lists every function.
    assert!(crate::emit::function_table(&a).contains("`gravity`"));
}

#[test]
fn the_control_constants_are_checked_too() {
    let mut a = analysis(SOFYAN);
    if let Some(Ok(c)) = &mut a.control {
        c.period = 1e39;
    }
    let error = emit(&a, &options(Precision::F32)).unwrap_err().to_string();
    assert!(
        error.contains("macro `SOFYAN3DOF_SAMPLE_PERIOD` has the constant 1e39"),
        "{error}"
    );
    let rust_f32 = RustOptions {
        precision: Precision::F32,
        libm: true,
    };
    let error = rust::emit(&a, &rust_f32).unwrap_err().to_string();
    assert!(
        error.contains("constant `SAMPLE_PERIOD` has the constant 1e39"),
        "{error}"
    );
}

/// A model whose every user string tries to break out of its comment.
fn hostile() -> Analysis {
    let text = SOFYAN
        .replace("\"initial\"", "\"initial */ #error weights\\n\"")
        .replace("\"waypoints\"", "\"way\\npoints */\"")
        .replace("\"2 pick\"", "\"2 */ pick\\n#error\"")
        .replace("\"shoulder\"", "\"shoulder */\\n#error joint\"");
    let mut model = Model::parse(&text, "models/x.ron").unwrap_or_else(|e| panic!("{e}"));
    model.source = "models/a */\n#error path\r\n.ron".to_string();
    model.description = "ends */\n#error description\r\n/* \u{202e}??/".to_string();
    crate::analyze(model)
}

#[test]
fn user_text_stays_inside_its_comments() {
    let a = hostile();
    for precision in [Precision::F32, Precision::F64] {
        let header = emit(&a, &options(precision)).unwrap();
        assert!(!header.contains('\r') && !header.contains('\u{202e}'));
        for line in header.lines() {
            assert!(!line.trim_start().starts_with("#error"), "{line}");
        }
        // Comment delimiters alternate, opening first: none ends a comment early.
        let mut open = false;
        for (at, _) in header.match_indices(['/', '*']) {
            match header.get(at..at + 2) {
                Some("/*") => {
                    assert!(!open, "`/*` in a comment at {}", &header[at..]);
                    open = true;
                }
                Some("*/") if open => open = false,
                Some("*/") => panic!("`*/` outside a comment at {}", &header[at..]),
                _ => {}
            }
        }
        assert!(!open);
        // declared() understands every line: nothing leaked to file scope.
        assert!(declared(&header).len() > 20);
    }
    for libm in [false, true] {
        let options = RustOptions {
            precision: Precision::F32,
            libm,
        };
        let text = rust::emit(&a, &options).unwrap();
        assert!(text.starts_with(
            "// @generated by arm-codegen from models/a */\\n#error path\\r\\n.ron. Do not edit.\n"
        ));
        assert!(!text.contains('\r') && !text.contains('\u{202e}'));
        let file = syn::parse_file(&text).expect("the emitted Rust parses");
        assert!(text.lines().all(|l| !l.trim_start().starts_with("#error")));
        // The names are string constants, escaped, so they survive exactly.
        let names = file
            .items
            .iter()
            .find_map(|item| match item {
                syn::Item::Const(c) if c.ident == "GAIN_TABLE_NAMES" => {
                    Some(quote::quote!(#c).to_string())
                }
                _ => None,
            })
            .unwrap();
        assert!(names.contains(r#""2 */ pick\n#error""#), "{names}");
    }
}

/// `aba_derivatives` calls `linearize`: a selection of it alone brings linearize along, and
/// the header declares both, linearize first.
#[test]
fn aba_derivatives_alone_brings_linearize() {
    let a = analysis(PENDULUM);
    let only = vec!["aba_derivatives".to_string()];
    let header = emit_functions(&a, &options(Precision::F64), Some(&only)).unwrap();
    let names = declared(&header);
    let at = |f: &str| names.iter().position(|n| n == f);
    assert!(
        at("pendulum_linearize") < at("pendulum_aba_derivatives"),
        "{names:?}"
    );
    assert!(at("pendulum_linearize").is_some() && at("pendulum_mass_matrix").is_none());
}
