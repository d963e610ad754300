//! `arm_model!("models/x.ron")`: the generated dynamics of a model, as a module.
//!
//! A thin shim over arm-codegen, in the style of cxx and askama: parse the literal, read the
//! file, call [`arm_codegen::model::Model::parse`] and [`arm_codegen::analyze`], and expand to
//! the text that [`arm_codegen::emit::rust::emit`] produces with the default options. The
//! macro and a `build.rs` that uses `arm_codegen::Build` therefore give the same items by
//! construction (arm-generated's `macro_matches_build` test checks it at runtime too). It never
//! derives, simplifies or formats anything itself.
//!
//! ```
//! // In a crate with `models/pendulum.ron` beside its Cargo.toml (here, this crate's test model):
//! arm_macros::arm_model!("tests/ui/models/pendulum.ron");
//!
//! let m = pendulum::mass_matrix(&[0.3]);
//! assert!((m[0][0] - 0.5 * 0.4 * 0.4).abs() < 1e-15); // M = m l²
//! ```
//!
//! expands to `pub mod pendulum { <items> const _: &[u8] = include_bytes!("<abs path>"); }`,
//! where the items are the constants (`MODEL`, `DOF`, ...), `SingularMassMatrix` and one
//! function per program (`mass_matrix`, ..., `end_effector_jacobian`).
//!
//! The module is named after the model's `name` field.
//!
//! # Paths
//!
//! A relative path is resolved against `CARGO_MANIFEST_DIR`, the directory of the
//! `Cargo.toml` of the crate that invokes the macro (a proc macro cannot learn the invoking
//! source file on Rust 1.80, and the working directory of rustc is the workspace root, not the
//! crate). An absolute path is used as it is. Messages show the path as written.
//!
//! When the environment variable `ARM_MODEL_MANIFEST_DIR` is set, it replaces
//! `CARGO_MANIFEST_DIR`. It exists for this crate's trybuild tests: trybuild compiles each
//! case in a generated crate under `target/tests/trybuild/`, whose `CARGO_MANIFEST_DIR` holds
//! none of the test models, so `tests/ui.rs` points the macro back at `arm-macros/` (the
//! remedy trybuild's author recommends, dtolnay/trybuild#202). Nothing else should set it.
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
//! Alongside the errors the macro emits a stub module, named after the file stem, with the
//! constants and the functions every model has, so that code using the module reports no
//! secondary errors while the model is broken: the same constants (with `DOF = 0`) and
//! functions of the same names and arities, generic in their parameters, returning `f64` for
//! scalars and indexable placeholders for vectors and matrices (the `stub` module's
//! documentation has the details and the reasons).

use std::path::{Path, PathBuf};

use arm_codegen::emit::rust::{self, RustOptions};
use arm_codegen::model::{Model, ModelError};
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote};
use syn::LitStr;

/// Replaces `CARGO_MANIFEST_DIR` for relative paths when set; see the crate documentation.
const MANIFEST_DIR_OVERRIDE: &str = "ARM_MODEL_MANIFEST_DIR";

/// `arm_model!("models/x.ron")`: expands to `pub mod <model name> { ... }` holding the
/// generated dynamics of the model. See the crate documentation.
#[proc_macro]
pub fn arm_model(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    let lit: LitStr = match syn::parse2(input.into()) {
        Ok(lit) => lit,
        Err(e) => {
            let message = format!("{e}: `arm_model!` takes the path of a model file, e.g. `arm_model!(\"models/arm.ron\")`");
            return syn::Error::new(e.span(), message).to_compile_error().into();
        }
    };
    match expand(&lit) {
        Ok(tokens) => tokens,
        Err(error) => {
            let mut tokens = error.to_compile_error();
            tokens.extend(stub::module(&lit));
            tokens
        }
    }
    .into()
}

/// The module for the model the literal names, or the errors to report at the literal.
fn expand(lit: &LitStr) -> syn::Result<TokenStream> {
    let written = lit.value();
    let (path, base) = resolve(lit, &written)?;
    let text = std::fs::read_to_string(&path).map_err(|e| {
        let tried = match base {
            Some(base) => format!("\nlooked for `{}`: a relative path starts at {base}", path.display()),
            None => String::new(),
        };
        syn::Error::new(lit.span(), format!("{written}: cannot read the model file: {e}{tried}"))
    })?;
    let model = Model::parse(&text, &written).map_err(|e| model_error(lit, &e))?;
    let name = model.name.clone();
    let analysis = arm_codegen::analyze(model);
    let code = rust::emit(&analysis, &RustOptions::default());
    // The emitter's text, not its tokens: what build.rs writes is exactly what is compiled here.
    let items: TokenStream = code.parse().map_err(|e| {
        syn::Error::new(lit.span(), format!("{written}: internal error: arm-codegen emitted Rust that does not parse ({e}); please report it"))
    })?;
    let module = syn::parse_str::<syn::Ident>(&name)
        .map(|_| format_ident!("{}", name))
        .map_err(|_| syn::Error::new(lit.span(), format!("{written}: the model name `{name}` is not a Rust identifier; rename the model")))?;
    let tracked = path.to_str().map(|p| LitStr::new(p, lit.span())).ok_or_else(|| {
        syn::Error::new(lit.span(), format!("{written}: the resolved path `{}` is not valid UTF-8, so it cannot be tracked for rebuilds; move the model", path.display()))
    })?;
    let doc = format!(" The `{name}` model, generated by arm-codegen from `{written}` (`arm_model!`).");
    Ok(quote! {
        #[doc = #doc]
        pub mod #module {
            #items
            // Puts the model in rustc's dep-info so Cargo rebuilds when it changes.
            const _: &[u8] = include_bytes!(#tracked);
        }
    })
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
    if let Some(dir) = std::env::var_os(MANIFEST_DIR_OVERRIDE) {
        return Ok((PathBuf::from(dir).join(path), Some("ARM_MODEL_MANIFEST_DIR (set in the environment, replacing CARGO_MANIFEST_DIR)")));
    }
    let dir = std::env::var_os("CARGO_MANIFEST_DIR").ok_or_else(|| {
        syn::Error::new(
            lit.span(),
            format!("{written}: CARGO_MANIFEST_DIR is not set, so a relative path has no base (is this built by Cargo?); give an absolute path"),
        )
    })?;
    Ok((PathBuf::from(dir).join(path), Some("the directory of the invoking crate's Cargo.toml (CARGO_MANIFEST_DIR)")))
}

/// The compile errors of a model that does not load, all spanned at the literal.
fn model_error(lit: &LitStr, error: &ModelError) -> syn::Error {
    let at = |message: String| syn::Error::new(lit.span(), message);
    match error {
        // One error per problem, as rustc reports several type errors.
        ModelError::Invalid { path, problems } if !problems.is_empty() => {
            let mut errors = problems.iter().map(|p| at(format!("{path}: {}: {}", p.field, p.message)));
            let mut first = errors.next().expect("at least one problem");
            errors.for_each(|e| first.combine(e));
            first
        }
        // The rendered diagnostic has `path:line:column`, the line and a caret; rustc adds
        // its own `error: `.
        other => {
            let rendered = other.to_string();
            at(rendered.strip_prefix("error: ").unwrap_or(&rendered).to_string())
        }
    }
}

pub(crate) mod stub {
    //! The module emitted next to the errors of a model that does not load, so that code
    //! using the module compiles apart from those errors.
    //!
    //! Its shape follows the function set of a real model (a built-in pendulum, analysed when
    //! an error is reported, so the list can never fall behind arm-codegen): the same
    //! constants with `DOF = 0`, `SingularMassMatrix`, and every function with the same name
    //! and number of parameters. The parameters are generic, because their lengths depend on
    //! the unknown DOF. Scalars return `f64`, vectors `Vector` and matrices `Matrix`,
    //! placeholders that can be indexed and iterated but never exist (each body is
    //! `unreachable!()`, and the program never runs); tuples and `Result`s are kept. So
    //! `let m = x::mass_matrix(&q); m[0][1] * 2.0`, `x::forward_dynamics(..)?` and
    //! `let (a, b) = x::linearize(..).unwrap()` type-check. A `!` return type does not
    //! serve: `let m = f(); m[0]` then fails with "type annotations needed" and every use
    //! warns about unreachable code. What still fails is an annotation with an array type
    //! (`let m: [[f64; 3]; 3] = ...`), which needs the real DOF.

    use super::*;
    use arm_codegen::program::{signal_name, Shape};

    /// A minimal model whose function set gives the names, arities and shapes (all of which
    /// do not depend on the model).
    const SHAPE_MODEL: &str = r#"(
        name: "shape",
        gravity: (0.0, -9.81, 0.0),
        links: [(name: "base"), (name: "bob", mass: 1.0, com: (1.0, 0.0, 0.0))],
        joints: [(name: "pivot", parent: "base", child: "bob", axis: (0.0, 0.0, 1.0))],
        end_effector: (link: "bob", point: (1.0, 0.0, 0.0)),
    )"#;

    /// The stub module for the model the literal names, as `pub mod <file stem>`.
    pub(crate) fn module(lit: &LitStr) -> TokenStream {
        let written = lit.value();
        let name = identifier(Path::new(&written).file_stem().map(|s| s.to_string_lossy()).as_deref().unwrap_or(""));
        let module = syn::Ident::new(&name, Span::call_site());
        let doc = format!(" Placeholder for the model in `{written}`, which did not load (see the error above).");
        let functions = functions();
        quote! {
            #[doc = #doc]
            #[allow(dead_code, clippy::all)]
            pub mod #module {
                /// The model's name (placeholder).
                pub const MODEL: &str = #name;
                /// Degrees of freedom (placeholder: the model did not load).
                pub const DOF: usize = 0;
                /// Joint names (placeholder).
                pub const JOINT_NAMES: [&str; 0] = [];
                /// Gravity (placeholder).
                pub const GRAVITY: [f64; 3] = [0.0; 3];
                /// Viscous friction per joint (placeholder).
                pub const FRICTION: [f64; 0] = [];
                /// Armature per joint (placeholder).
                pub const ARMATURE: [f64; 0] = [];

                /// The mass matrix is singular at the given state.
                #[derive(Clone, Copy, Debug, PartialEq, Eq)]
                pub struct SingularMassMatrix {
                    /// The failing pivot, counted from 1.
                    pub pivot: usize,
                }

                /// Placeholder of a vector output.
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct Vector(());

                /// Placeholder of a matrix output (rows of [`Vector`]s).
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct Matrix(());

                impl ::core::ops::Index<usize> for Vector {
                    type Output = f64;
                    fn index(&self, _: usize) -> &f64 { unreachable!() }
                }
                impl ::core::ops::IndexMut<usize> for Vector {
                    fn index_mut(&mut self, _: usize) -> &mut f64 { unreachable!() }
                }
                impl ::core::ops::Index<usize> for Matrix {
                    type Output = Vector;
                    fn index(&self, _: usize) -> &Vector { unreachable!() }
                }
                impl ::core::ops::IndexMut<usize> for Matrix {
                    fn index_mut(&mut self, _: usize) -> &mut Vector { unreachable!() }
                }
                impl Vector {
                    /// Placeholder of `[f64]::iter`.
                    pub fn iter(&self) -> ::core::slice::Iter<'_, f64> { unreachable!() }
                    /// Placeholder of `[f64]::len`.
                    pub fn len(&self) -> usize { unreachable!() }
                }
                impl Matrix {
                    /// Placeholder of `[[f64; N]]::iter`.
                    pub fn iter(&self) -> ::core::slice::Iter<'_, Vector> { unreachable!() }
                    /// Placeholder of `[[f64; N]]::len`.
                    pub fn len(&self) -> usize { unreachable!() }
                }
                impl ::core::iter::IntoIterator for Vector {
                    type Item = f64;
                    type IntoIter = ::core::iter::Empty<f64>;
                    fn into_iter(self) -> Self::IntoIter { unreachable!() }
                }
                impl<'a> ::core::iter::IntoIterator for &'a Vector {
                    type Item = &'a f64;
                    type IntoIter = ::core::slice::Iter<'a, f64>;
                    fn into_iter(self) -> Self::IntoIter { unreachable!() }
                }
                impl ::core::iter::IntoIterator for Matrix {
                    type Item = Vector;
                    type IntoIter = ::core::iter::Empty<Vector>;
                    fn into_iter(self) -> Self::IntoIter { unreachable!() }
                }
                impl<'a> ::core::iter::IntoIterator for &'a Matrix {
                    type Item = &'a Vector;
                    type IntoIter = ::core::slice::Iter<'a, Vector>;
                    fn into_iter(self) -> Self::IntoIter { unreachable!() }
                }

                #(#functions)*
            }
        }
    }

    /// One stub per function of the standard set; none if the shape model fails to load
    /// (a bug that `tests::the_shape_model_loads` catches), since the macro must not panic.
    fn functions() -> Vec<TokenStream> {
        let Ok(model) = Model::parse(SHAPE_MODEL, "arm-macros/shape.ron") else {
            return Vec::new();
        };
        let analysis = arm_codegen::analyze(model);
        analysis
            .functions
            .programs
            .iter()
            .map(|p| {
                let name = format_ident!("{}", p.name);
                let types: Vec<syn::Ident> = (0..p.inputs.len()).map(|i| format_ident!("A{}", i)).collect();
                let params: Vec<syn::Ident> = p.inputs.iter().map(|k| format_ident!("_{}", signal_name(*k))).collect();
                let outputs: Vec<TokenStream> = p
                    .outputs
                    .iter()
                    .map(|o| match o.shape {
                        Shape::Scalar => quote!(f64),
                        Shape::Vector => quote!(Vector),
                        Shape::Matrix => quote!(Matrix),
                    })
                    .collect();
                let ty = if outputs.len() == 1 { outputs[0].clone() } else { quote!((#(#outputs),*)) };
                let ty = if p.fallible { quote!(Result<#ty, SingularMassMatrix>) } else { ty };
                let doc = format!(" Placeholder of `{}` (the model did not load).", p.name);
                quote! {
                    #[doc = #doc]
                    pub fn #name<#(#types),*>(#(#params: #types),*) -> #ty {
                        unreachable!("the model did not load")
                    }
                }
            })
            .collect()
    }

    /// `stem` as a Rust identifier: other characters become `_`, a leading digit or a keyword
    /// gets a `_` before it; empty becomes `model`.
    fn identifier(stem: &str) -> String {
        let mut name: String = stem.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
        if name.is_empty() {
            name.push_str("model");
        }
        if name.starts_with(|c: char| c.is_ascii_digit()) || syn::parse_str::<syn::Ident>(&name).is_err() {
            name.insert(0, '_');
        }
        name
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn the_shape_model_loads_and_gives_every_function() {
            let names: Vec<String> = functions()
                .iter()
                .map(|f| syn::parse2::<syn::ItemFn>(f.clone()).expect("a function").sig.ident.to_string())
                .collect();
            for expected in ["mass_matrix", "coriolis", "gravity", "forward_dynamics", "linearize", "end_effector_jacobian"] {
                assert!(names.iter().any(|n| n == expected), "{expected} missing from {names:?}");
            }
        }

        #[test]
        fn file_stems_become_identifiers() {
            assert_eq!(identifier("sofyan3dof"), "sofyan3dof");
            assert_eq!(identifier("my-arm.v2"), "my_arm_v2");
            assert_eq!(identifier("3dof"), "_3dof");
            assert_eq!(identifier("type"), "_type");
            assert_eq!(identifier("_"), "__");
            assert_eq!(identifier(""), "model");
        }
    }
}
