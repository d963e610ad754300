//! `arm_model!("models/x.ron")`: the generated dynamics of a model, as a module (a path ending
//! in `.urdf` is imported from URDF, as everywhere a model path is accepted).
//!
//! A thin shim over arm-codegen, in the style of cxx and askama: parse the literal, read the
//! file, call [`arm_codegen::model::Model::parse`] and [`arm_codegen::analyze`], and expand to
//! the text that [`arm_codegen::emit::rust::emit`] produces. The macro and a `build.rs` that
//! uses `arm_codegen::Build` with the same settings therefore give the same items by
//! construction (arm-generated's `macro_matches_build` test checks it at runtime too). It never
//! derives, simplifies or formats anything itself.
//!
//! ```
//! // `../models/pendulum.ron` from this crate's Cargo.toml: the workspace's pendulum.
//! arm_macros::arm_model!("../models/pendulum.ron");
//!
//! fn main() {
//!     let (q, qd) = ([0.3], [1.5]);
//!     // T = ½ q̇ᵀ M q̇ and G = ∂V/∂q, whatever the pendulum's mass and length.
//!     let m = pendulum::mass_matrix(&q);
//!     let t = pendulum::kinetic_energy(&q, &qd);
//!     assert!((t - 0.5 * qd[0] * m[0][0] * qd[0]).abs() < 1e-12 * t.abs());
//!     let h = 1e-6;
//!     let dv = (pendulum::potential_energy(&[q[0] + h]) - pendulum::potential_energy(&[q[0] - h])) / (2.0 * h);
//!     assert!((pendulum::gravity(&q)[0] - dv).abs() < 1e-6);
//! }
//! ```
//!
//! expands to `pub mod pendulum { <items> const _: &[u8] = include_bytes!("<abs path>"); }`,
//! where the items are the constants (`MODEL`, `DOF`, ...), `SingularMassMatrix` and one
//! function per program (`mass_matrix`, ..., `end_effector_jacobian`).
//!
//! The module is named after the model's `name` field.
//!
//! # Settings
//!
//! After the path, `precision = f32` (default `f64`) and `libm = true` (default `false`)
//! choose what `Build::precision` and `Build::libm` choose in a build script:
//! `arm_model!("models/arm.ron", precision = f32, libm = true)` gives `f32` code that calls
//! `libm` instead of `std`'s float methods, for a `#![no_std]` crate that depends on `libm`.
//! A C header needs the CLI or `Build::c_header`: a macro expands to Rust only.
//!
//! # Paths
//!
//! A relative path is resolved against `CARGO_MANIFEST_DIR`, the directory of the
//! `Cargo.toml` of the crate that invokes the macro (a proc macro cannot learn the invoking
//! source file on Rust 1.80, and the working directory of rustc is the workspace root, not the
//! crate). An absolute path is used as it is. Messages show the path as written.
//!
//! # Rebuilds
//!
//! The expansion contains `const _: &[u8] = include_bytes!("<absolute path>");`, which puts
//! the model file in rustc's dep-info, so Cargo recompiles the invoking crate when the file
//! changes. That is the stable way: `proc_macro::tracked_path` would say the same without the
//! constant but is unstable. (The bytes are not kept in the binary: the constant is unused.)
//!
//! # Errors
//!
//! The macro never panics. Every failure becomes `compile_error!` at the string literal,
//! quoting the model's location: `path:line:column`, the offending line and a caret for RON
//! syntax errors; the tried paths and the operating system's reason for a file that cannot be
//! read; one error per problem, with its field path, for a model that breaks a rule.
//!
//! Alongside the errors the macro emits a stub module, named after the file stem, so that
//! code using the module reports no secondary errors while the model is broken: the real
//! module of a built-in model with every body replaced by `unreachable!()`, `DOF = 0`,
//! parameters made generic and arrays replaced by indexable placeholders (the `stub`
//! module's documentation has the details and the reasons).

use std::path::{Path, PathBuf};

use arm_codegen::emit::rust::{self, RustOptions};
use arm_codegen::model::{Model, ModelError};
use arm_codegen::Precision;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use syn::LitStr;

mod stub;

/// `arm_model!("models/x.ron")` or `arm_model!("models/x.ron", precision = f32, libm = true)`
/// (`identification = true` adds the regressor and the base regressor):
/// expands to `pub mod <model name> { ... }` holding the generated dynamics of the model. See
/// the crate documentation.
#[proc_macro]
pub fn arm_model(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    expand_input(input.into()).into()
}

/// The macro's arguments: the model path and the emitter's options.
struct Args {
    path: LitStr,
    options: RustOptions,
    /// `identification = true`: the regressor functions too.
    identification: bool,
}

const USAGE: &str = "`arm_model!` takes the path of a model file and optional settings, e.g. `arm_model!(\"models/arm.ron\")` or `arm_model!(\"models/arm.ron\", precision = f32, libm = true, identification = true)`";

impl syn::parse::Parse for Args {
    fn parse(input: syn::parse::ParseStream<'_>) -> syn::Result<Self> {
        let path: LitStr = input
            .parse()
            .map_err(|e| syn::Error::new(e.span(), format!("{e}: {USAGE}")))?;
        let mut options = RustOptions::default();
        let mut identification = false;
        let mut seen: Vec<String> = Vec::new();
        while !input.is_empty() {
            input.parse::<syn::Token![,]>()?;
            if input.is_empty() {
                break; // a trailing comma
            }
            let key: syn::Ident = input.parse()?;
            input.parse::<syn::Token![=]>()?;
            let name = key.to_string();
            if seen.contains(&name) {
                return Err(syn::Error::new(
                    key.span(),
                    format!("`{name}` is given twice"),
                ));
            }
            if name == "identification" {
                identification = input.parse::<syn::LitBool>()?.value;
            } else {
                setting(input, &key, &mut options)?;
            }
            seen.push(name);
        }
        Ok(Args {
            path,
            options,
            identification,
        })
    }
}

/// Reads the value of the setting `key` (after its `=`) into `options`.
fn setting(
    input: syn::parse::ParseStream<'_>,
    key: &syn::Ident,
    options: &mut RustOptions,
) -> syn::Result<()> {
    match key.to_string().as_str() {
        "precision" => {
            let value: syn::Ident = input.parse()?;
            options.precision = match value.to_string().as_str() {
                "f32" => Precision::F32,
                "f64" => Precision::F64,
                other => {
                    return Err(syn::Error::new(
                        value.span(),
                        format!(
                            "`precision = {other}`: write `precision = f32` or `precision = f64`"
                        ),
                    ))
                }
            };
        }
        "libm" => options.libm = input.parse::<syn::LitBool>()?.value,
        other => {
            return Err(syn::Error::new(
                key.span(),
                format!("unknown setting `{other}`: {USAGE}"),
            ))
        }
    }
    Ok(())
}

/// The stub module alone, named after the file stem of the path literal: what `arm_model!`
/// emits beside the errors of a model that does not load. For arm-generated's test that code
/// written against a model's module type-checks against the stub; not part of the API.
#[doc(hidden)]
#[proc_macro]
pub fn __stub_module(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    match syn::parse2::<LitStr>(input.into()) {
        Ok(path) => stub::module(&path).into(),
        Err(e) => e.to_compile_error().into(),
    }
}

/// The macro's expansion: the module, or the errors plus a stub module.
fn expand_input(input: TokenStream) -> TokenStream {
    let args: Args = match syn::parse2(input) {
        Ok(args) => args,
        Err(e) => return e.to_compile_error(),
    };
    match expand(&args.path, &args.options, args.identification) {
        Ok(tokens) => tokens,
        Err(error) => {
            let mut tokens = error.to_compile_error();
            tokens.extend(stub::module(&args.path));
            tokens
        }
    }
}

/// The module for the model the literal names, or the errors to report at the literal.
fn expand(lit: &LitStr, options: &RustOptions, identification: bool) -> syn::Result<TokenStream> {
    let written = lit.value();
    let (path, text) = read(lit, &written)?;
    let model = Model::parse(&text, &written).map_err(|e| model_error(lit, &e))?;
    let name = model.name.clone();
    let mut analysis = arm_codegen::analyze(model);
    if identification {
        analysis.add_identification();
    }
    // A constant the precision cannot represent: an error at the literal, naming it.
    let code = rust::emit(&analysis, options)
        .map_err(|e| syn::Error::new(lit.span(), format!("{written}: {e}")))?;
    // The emitter's text, not its tokens: what build.rs writes is exactly what is compiled here.
    let items: TokenStream = code.parse().map_err(|e| {
        syn::Error::new(lit.span(), format!("{written}: internal error: arm-codegen emitted Rust that does not parse ({e}); please report it"))
    })?;
    let module = syn::parse_str::<syn::Ident>(&name)
        .map(|_| format_ident!("{}", name))
        .map_err(|_| {
            syn::Error::new(
                lit.span(),
                format!(
                    "{written}: the model name `{name}` is not a Rust identifier; rename the model"
                ),
            )
        })?;
    let tracked = path.to_str().map(|p| LitStr::new(p, lit.span())).ok_or_else(|| {
        syn::Error::new(lit.span(), format!("{written}: the resolved path `{}` is not valid UTF-8, so it cannot be tracked for rebuilds; move the model", path.display()))
    })?;
    let doc =
        format!(" The `{name}` model, generated by arm-codegen from `{written}` (`arm_model!`).");
    Ok(quote! {
        #[doc = #doc]
        pub mod #module {
            #items
            // Puts the model in rustc's dep-info so Cargo rebuilds when it changes.
            const _: &[u8] = include_bytes!(#tracked);
        }
    })
}

/// The resolved path of the model file the literal names, and its text; an error naming the
/// path written and the path tried when it cannot be read.
fn read(lit: &LitStr, written: &str) -> syn::Result<(PathBuf, String)> {
    let (path, base) = resolve(lit, written)?;
    let text = std::fs::read_to_string(&path).map_err(|e| {
        let tried = match base {
            Some(base) => format!(
                "\nlooked for `{}`: a relative path starts at {base}",
                path.display()
            ),
            None => String::new(),
        };
        syn::Error::new(
            lit.span(),
            format!("{written}: cannot read the model file: {e}{tried}"),
        )
    })?;
    Ok((path, text))
}

/// The file the literal names: absolute as written, else under the manifest directory; with
/// the base it was resolved against, for messages.
fn resolve(lit: &LitStr, written: &str) -> syn::Result<(PathBuf, Option<&'static str>)> {
    if written.is_empty() {
        return Err(syn::Error::new(lit.span(), "the model path is empty; write the path of a `.ron` file, e.g. `arm_model!(\"models/arm.ron\")`"));
    }
    let path = Path::new(written);
    if path.is_absolute() {
        return Ok((path.to_path_buf(), None));
    }
    let dir = std::env::var_os("CARGO_MANIFEST_DIR").ok_or_else(|| {
        syn::Error::new(
            lit.span(),
            format!("{written}: CARGO_MANIFEST_DIR is not set, so a relative path has no base (is this built by Cargo?); give an absolute path"),
        )
    })?;
    Ok((
        PathBuf::from(dir).join(path),
        Some("the directory of the invoking crate's Cargo.toml (CARGO_MANIFEST_DIR)"),
    ))
}

/// The compile errors of a model that does not load, all spanned at the literal.
fn model_error(lit: &LitStr, error: &ModelError) -> syn::Error {
    let at = |message: String| syn::Error::new(lit.span(), message);
    // One error per problem, as rustc reports several type errors.
    if let ModelError::Invalid { path, problems } = error {
        let combined = combine(
            problems
                .iter()
                .map(|p| at(format!("{path}: {}: {}", p.field, p.message))),
        );
        if let Some(errors) = combined {
            return errors;
        }
    }
    // A URDF file's problems each rendered on their own, with line, column and caret.
    if let ModelError::Urdf { path, problems } = error {
        let combined = combine(problems.iter().map(|p| {
            let one = ModelError::Urdf {
                path: path.clone(),
                problems: vec![p.clone()],
            }
            .to_string();
            at(one.strip_prefix("error: ").unwrap_or(&one).to_string())
        }));
        if let Some(errors) = combined {
            return errors;
        }
    }
    // The rendered diagnostic has `path:line:column`, the line and a caret; rustc adds its
    // own `error: `.
    let rendered = error.to_string();
    at(rendered
        .strip_prefix("error: ")
        .unwrap_or(&rendered)
        .to_string())
}

/// The errors as one (rustc shows each), `None` for none.
fn combine(errors: impl Iterator<Item = syn::Error>) -> Option<syn::Error> {
    errors.reduce(|mut all, e| {
        all.combine(e);
        all
    })
}

/// The macro's messages, through its expansion function (cheap: no compiler run). That code
/// using a broken model's module type-checks against the stub emitted beside the errors is
/// tested by compiling such code in arm-generated (`generated/tests/it/stub.rs`).
#[cfg(test)]
mod tests {
    use super::*;

    /// The messages of a failed expansion of `arm_model!(<input>)`, and the expansion.
    fn messages(input: TokenStream) -> (Vec<String>, String) {
        let expansion = expand_input(input.clone()).to_string();
        let messages = match syn::parse2::<Args>(input) {
            Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
            Ok(args) => match expand(&args.path, &args.options, args.identification) {
                Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
                Ok(_) => Vec::new(),
            },
        };
        (messages, expansion)
    }

    /// That there are as many messages as `prefixes`, each starting with its own.
    fn assert_messages_start(messages: &[String], prefixes: &[&str]) {
        assert_eq!(messages.len(), prefixes.len(), "{messages:?}");
        for (message, prefix) in messages.iter().zip(prefixes) {
            assert!(message.starts_with(prefix), "{messages:?}");
        }
    }

    #[test]
    fn a_missing_file_names_the_path_written_and_tried() {
        let (m, expansion) = messages(quote!("tests/ui/models/no_such_model.ron"));
        assert_messages_start(
            &m,
            &["tests/ui/models/no_such_model.ron: cannot read the model file: "],
        );
        let tried = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ui/models/no_such_model.ron");
        assert!(
            m[0].contains(&format!("looked for `{}`", tried.display())),
            "{m:?}"
        );
        // The stub module stops secondary errors in code that uses the module.
        assert!(expansion.contains("compile_error"), "{expansion}");
        assert!(expansion.contains("pub mod no_such_model"), "{expansion}");
    }

    #[test]
    fn the_argument_must_be_a_string_literal() {
        let (m, expansion) = messages(quote!(models / arm));
        assert_messages_start(
            &m,
            &["expected string literal: `arm_model!` takes the path"],
        );
        assert!(
            !expansion.contains("pub mod"),
            "no stub without a name: {expansion}"
        );
    }

    #[test]
    fn a_syntax_error_quotes_file_line_and_column() {
        let (m, _) = messages(quote!("tests/ui/models/missing_comma.ron"));
        assert_eq!(m.len(), 1, "{m:?}");
        // Line 8, column 19 of the file: just after `mass: 0.5`.
        let text = std::fs::read_to_string("tests/ui/models/missing_comma.ron").unwrap();
        let line = text.lines().nth(7).unwrap();
        assert_eq!(
            line.trim_end().len(),
            18,
            "the fixture's line 8 is `{line}`"
        );
        assert!(
            m[0].starts_with("tests/ui/models/missing_comma.ron:8:19: expected `,`"),
            "{m:?}"
        );
        assert!(
            m[0].contains(line.trim()),
            "the offending line is quoted: {m:?}"
        );
    }

    #[test]
    fn every_validation_problem_is_its_own_error_with_its_field_path() {
        let (m, expansion) = messages(quote!("tests/ui/models/two_problems.ron"));
        assert_messages_start(
            &m,
            &[
                "tests/ui/models/two_problems.ron: links[1].mass: ",
                "tests/ui/models/two_problems.ron: joints[0].axis: ",
            ],
        );
        assert!(expansion.contains("pub mod two_problems"), "{expansion}");
    }

    #[test]
    fn a_urdf_file_expands_and_its_problems_are_located() {
        let (m, expansion) = messages(quote!("tests/ui/models/pendulum.urdf"));
        assert!(m.is_empty(), "{m:?}");
        assert!(expansion.contains("pub mod urdf_pendulum"), "{expansion}");
        assert!(expansion.contains("include_bytes"), "{expansion}");
        let (m, _) = messages(quote!("../models/invalid/urdf/several_problems.urdf"));
        assert_eq!(m.len(), 3, "one error per problem: {m:?}");
        assert!(
            m[0].starts_with("../models/invalid/urdf/several_problems.urdf:6:26: link `upper_arm`"),
            "{m:?}"
        );
        assert!(m[2].contains("`<mimic>` has no `joint` attribute"), "{m:?}");
    }

    #[test]
    fn a_constant_beyond_the_precision_is_an_error_at_the_literal() {
        let path = "tests/ui/models/beyond_f32.ron";
        let (m, expansion) = messages(quote!(#path, precision = f32));
        assert_eq!(m.len(), 1, "{m:?}");
        assert!(
            m[0].starts_with("tests/ui/models/beyond_f32.ron: model `beyond_f32`: function `forward_dynamics` has the constant 6.2")
                && m[0].ends_with("which float (f32) cannot represent; emit in double precision or rescale the model"),
            "{m:?}"
        );
        assert!(expansion.contains("compile_error"), "{expansion}");
        assert!(
            expansion.contains("pub mod beyond_f32"),
            "the stub: {expansion}"
        );
        // In double it expands.
        let (m, _) = messages(quote!(#path));
        assert!(m.is_empty(), "{m:?}");
    }

    #[test]
    fn settings_choose_the_emitters_options() {
        let path = "../models/pendulum.ron";
        let text = std::fs::read_to_string(path).unwrap();
        let analysis = arm_codegen::analyze(Model::parse(&text, path).unwrap());
        for (input, options) in [
            (quote!(#path), RustOptions::default()),
            (
                quote!(#path, precision = f32, libm = true,),
                RustOptions {
                    precision: Precision::F32,
                    libm: true,
                },
            ),
            (
                quote!(#path, libm = false, precision = f64),
                RustOptions::default(),
            ),
        ] {
            let expansion = expand_input(input).to_string();
            let items: TokenStream = rust::emit(&analysis, &options).unwrap().parse().unwrap();
            assert!(
                expansion.contains(&items.to_string()),
                "the expansion holds the emitter's text for {options:?}"
            );
        }
        let error = |input: TokenStream| messages(input).0.join("\n");
        assert!(error(quote!(#path, precision = f16)).contains("write `precision = f32`"));
        assert!(error(quote!(#path, real = f32)).starts_with("unknown setting `real`"));
        assert!(error(quote!(#path, libm = true, libm = true)).contains("given twice"));
        assert!(error(quote!(#path, libm = 1)).contains("expected boolean literal"));
    }
}
