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
//! Alongside the errors the macro emits a stub module, named after the file stem, so that
//! code using the module reports no secondary errors while the model is broken: the real
//! module of a built-in model with every body replaced by `unreachable!()`, `DOF = 0`,
//! parameters made generic and arrays replaced by indexable placeholders (the `stub`
//! module's documentation has the details and the reasons).

use std::path::{Path, PathBuf};

use arm_codegen::emit::rust::{self, RustOptions};
use arm_codegen::model::{Model, ModelError};
use arm_codegen::Precision;
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote};
use syn::LitStr;

/// Replaces `CARGO_MANIFEST_DIR` for relative paths when set; see the crate documentation.
const MANIFEST_DIR_OVERRIDE: &str = "ARM_MODEL_MANIFEST_DIR";

/// `arm_model!("models/x.ron")` or `arm_model!("models/x.ron", precision = f32, libm = true)`:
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
}

const USAGE: &str = "`arm_model!` takes the path of a model file and optional settings, e.g. `arm_model!(\"models/arm.ron\")` or `arm_model!(\"models/arm.ron\", precision = f32, libm = true)`";

impl syn::parse::Parse for Args {
    fn parse(input: syn::parse::ParseStream<'_>) -> syn::Result<Self> {
        let path: LitStr = input
            .parse()
            .map_err(|e| syn::Error::new(e.span(), format!("{e}: {USAGE}")))?;
        let mut options = RustOptions::default();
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
            match name.as_str() {
                "precision" => {
                    let value: syn::Ident = input.parse()?;
                    options.precision = match value.to_string().as_str() {
                        "f32" => Precision::F32,
                        "f64" => Precision::F64,
                        other => {
                            return Err(syn::Error::new(
                                value.span(),
                                format!("`precision = {other}`: write `precision = f32` or `precision = f64`"),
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
            seen.push(name);
        }
        Ok(Args { path, options })
    }
}

/// The macro's expansion: the module, or the errors plus a stub module.
fn expand_input(input: TokenStream) -> TokenStream {
    let args: Args = match syn::parse2(input) {
        Ok(args) => args,
        Err(e) => return e.to_compile_error(),
    };
    match expand(&args.path, &args.options) {
        Ok(tokens) => tokens,
        Err(error) => {
            let mut tokens = error.to_compile_error();
            tokens.extend(stub::module(&args.path));
            tokens
        }
    }
}

/// The module for the model the literal names, or the errors to report at the literal.
fn expand(lit: &LitStr, options: &RustOptions) -> syn::Result<TokenStream> {
    let written = lit.value();
    let (path, base) = resolve(lit, &written)?;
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
    let model = Model::parse(&text, &written).map_err(|e| model_error(lit, &e))?;
    let name = model.name.clone();
    let analysis = arm_codegen::analyze(model);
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
        return Ok((
            PathBuf::from(dir).join(path),
            Some("ARM_MODEL_MANIFEST_DIR (set in the environment, replacing CARGO_MANIFEST_DIR)"),
        ));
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
        let combined = problems
            .iter()
            .map(|p| at(format!("{path}: {}: {}", p.field, p.message)))
            .reduce(|mut all, e| {
                all.combine(e);
                all
            });
        if let Some(errors) = combined {
            return errors;
        }
    }
    // A URDF file's problems each rendered on their own, with line, column and caret.
    if let ModelError::Urdf { path, problems } = error {
        let combined = problems
            .iter()
            .map(|p| {
                let one = ModelError::Urdf {
                    path: path.clone(),
                    problems: vec![p.clone()],
                }
                .to_string();
                at(one.strip_prefix("error: ").unwrap_or(&one).to_string())
            })
            .reduce(|mut all, e| {
                all.combine(e);
                all
            });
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

pub(crate) mod stub {
    //! The module emitted next to the errors of a model that does not load, so that code
    //! using the module compiles apart from those errors.
    //!
    //! It is the real module of a built-in model, with every body replaced, so it can never
    //! fall behind the emitter. The model is a 3-DOF arm with a controller and inverse
    //! kinematics, so that every optional item exists (a stub item the user's model would not
    //! have costs nothing). The rewriting:
    //!
    //! - functions and inherent methods keep their names, receivers and number of
    //!   parameters; the parameters become generic, because their lengths depend on the
    //!   unknown DOF; the body is `unreachable!()` (the program never runs: it did not
    //!   compile);
    //! - in return types, constants and struct fields, `[T; n]` becomes `Vector<T>` and
    //!   `[[T; m]; n]` `Matrix<T>`: placeholders that can be indexed and iterated; scalars,
    //!   tuples, `Result`s and the error types stay as they are;
    //! - `DOF` becomes 0 and `MODEL` the file stem; trait impls keep their signatures.
    //!
    //! So `let m = x::mass_matrix(&q); m[0][1] * 2.0`, `x::forward_dynamics(..)?`,
    //! `let (a, b) = x::linearize(..).unwrap()` and `for row in &m` type-check. A `!` return
    //! type does not serve: `let m = f(); m[0]` then fails with "type annotations needed",
    //! `f().unwrap()` with "no method named `unwrap` found for type `!`", and every use warns
    //! about unreachable code. What still fails is an annotation with an array type
    //! (`let m: [[f64; 3]; 3] = ...`), which needs the real DOF.

    use super::*;
    use arm_codegen::Analysis;
    use syn::{parse_quote, FnArg, ImplItem, Item, Pat, ReturnType, Type};

    /// The model whose items the stub copies (all optional sections present): a point-mass
    /// yaw–pitch–pitch arm.
    const SHAPE_MODEL: &str = r#"(
        name: "shape",
        gravity: (0.0, 0.0, -9.81),
        links: [
            (name: "base"),
            (name: "column", mass: 0.1, com: (0.0, 0.0, 0.05)),
            (name: "upper_arm", mass: 0.1, com: (0.1, 0.0, 0.0)),
            (name: "forearm", mass: 0.1, com: (0.1, 0.0, 0.0)),
        ],
        joints: [
            (name: "yaw", parent: "base", child: "column", axis: (0.0, 0.0, 1.0)),
            (name: "shoulder", parent: "column", child: "upper_arm", origin: (xyz: (0.0, 0.0, 0.1)), axis: (0.0, -1.0, 0.0)),
            (name: "elbow", parent: "upper_arm", child: "forearm", origin: (xyz: (0.2, 0.0, 0.0)), axis: (0.0, -1.0, 0.0)),
        ],
        end_effector: (link: "forearm", point: (0.2, 0.0, 0.0)),
        controller: (
            operating_point: (q: [0.0, 0.5, 0.5]),
            default_weights: "w",
            weights: [(name: "w", q: Diagonal([1.0, 1.0, 1.0, 1.0, 1.0, 1.0]), r: Diagonal([1.0, 1.0, 1.0]))],
        ),
        ik: (kind: YawPitchPitch, branch: Positive),
    )"#;

    /// The shape model's analysis; `None` only if arm-codegen rejects it (a bug that
    /// `tests::the_stub_has_every_item_of_a_real_module` catches: the macro must not panic).
    fn shape() -> Option<Analysis> {
        Model::parse(SHAPE_MODEL, "arm-macros/shape.ron")
            .ok()
            .map(arm_codegen::analyze)
    }

    /// The stub module for the model the literal names, as `pub mod <file stem>`.
    pub(crate) fn module(lit: &LitStr) -> TokenStream {
        let written = lit.value();
        let name = identifier(
            Path::new(&written)
                .file_stem()
                .map(|s| s.to_string_lossy())
                .as_deref()
                .unwrap_or(""),
        );
        let module = syn::Ident::new(&name, Span::call_site());
        let doc = format!(
            " Placeholder for the model in `{written}`, which did not load (see the error above)."
        );
        let items = shape().map(|a| items(&name, &a)).unwrap_or_default();
        quote! {
            #[doc = #doc]
            #[allow(dead_code, clippy::all)]
            pub mod #module {
                #items
            }
        }
    }

    /// The stub's items: the real module of `analysis`, rewritten (see the module docs).
    fn items(name: &str, analysis: &Analysis) -> TokenStream {
        let Some(file) = rust::items(analysis, &RustOptions::default())
            .ok()
            .and_then(|tokens| syn::parse2::<syn::File>(tokens).ok())
        else {
            return TokenStream::new();
        };
        let items = file.items.into_iter().map(|item| stub_item(item, name));
        quote! {
            #(#items)*

            /// Placeholder of an array output (the model did not load, so its length is unknown).
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Vector<T = f64>(::core::marker::PhantomData<T>);

            /// Placeholder of a matrix output (rows of [`Vector`]s).
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Matrix<T = f64>(::core::marker::PhantomData<T>);

            impl<T> ::core::ops::Index<usize> for Vector<T> {
                type Output = T;
                fn index(&self, _: usize) -> &T { unreachable!() }
            }
            impl<T> ::core::ops::IndexMut<usize> for Vector<T> {
                fn index_mut(&mut self, _: usize) -> &mut T { unreachable!() }
            }
            impl<T> ::core::ops::Index<usize> for Matrix<T> {
                type Output = Vector<T>;
                fn index(&self, _: usize) -> &Vector<T> { unreachable!() }
            }
            impl<T> ::core::ops::IndexMut<usize> for Matrix<T> {
                fn index_mut(&mut self, _: usize) -> &mut Vector<T> { unreachable!() }
            }
            impl<T> Vector<T> {
                /// Placeholder of `<[T]>::iter`.
                pub fn iter(&self) -> ::core::slice::Iter<'_, T> { unreachable!() }
                /// Placeholder of `<[T]>::len`.
                pub fn len(&self) -> usize { unreachable!() }
            }
            impl<T> Matrix<T> {
                /// Placeholder of `<[[T; N]]>::iter`.
                pub fn iter(&self) -> ::core::slice::Iter<'_, Vector<T>> { unreachable!() }
                /// Placeholder of `<[[T; N]]>::len`.
                pub fn len(&self) -> usize { unreachable!() }
            }
            impl<T> ::core::iter::IntoIterator for Vector<T> {
                type Item = T;
                type IntoIter = ::core::iter::Empty<T>;
                fn into_iter(self) -> Self::IntoIter { unreachable!() }
            }
            impl<'a, T> ::core::iter::IntoIterator for &'a Vector<T> {
                type Item = &'a T;
                type IntoIter = ::core::slice::Iter<'a, T>;
                fn into_iter(self) -> Self::IntoIter { unreachable!() }
            }
            impl<T> ::core::iter::IntoIterator for Matrix<T> {
                type Item = Vector<T>;
                type IntoIter = ::core::iter::Empty<Vector<T>>;
                fn into_iter(self) -> Self::IntoIter { unreachable!() }
            }
            impl<'a, T> ::core::iter::IntoIterator for &'a Matrix<T> {
                type Item = &'a Vector<T>;
                type IntoIter = ::core::slice::Iter<'a, Vector<T>>;
                fn into_iter(self) -> Self::IntoIter { unreachable!() }
            }
        }
    }

    /// One item of the real module, rewritten for the stub.
    fn stub_item(item: Item, model: &str) -> TokenStream {
        match item {
            Item::Fn(f) => stub_fn(f.vis, f.sig),
            Item::Const(mut c) => {
                match c.ident.to_string().as_str() {
                    "DOF" => *c.expr = parse_quote!(0),
                    "MODEL" => *c.expr = parse_quote!(#model),
                    _ => {
                        if let Some(value) = placeholder_value(&c.ty) {
                            *c.ty = placeholder_type(*c.ty);
                            *c.expr = value;
                        }
                    }
                }
                quote!(#c)
            }
            Item::Struct(mut s) => {
                for field in s.fields.iter_mut() {
                    field.ty = placeholder_type(std::mem::replace(
                        &mut field.ty,
                        Type::Verbatim(TokenStream::new()),
                    ));
                }
                quote!(#s)
            }
            Item::Impl(mut i) => {
                if i.trait_.is_some() {
                    // The trait fixes the signatures.
                    for item in i.items.iter_mut() {
                        if let ImplItem::Fn(f) = item {
                            f.block = parse_quote!({ unreachable!("the model did not load") });
                        }
                    }
                    return quote!(#i);
                }
                let items = std::mem::take(&mut i.items)
                    .into_iter()
                    .map(|item| match item {
                        ImplItem::Fn(f) => stub_fn(f.vis, f.sig),
                        other => quote!(#other),
                    });
                let (generics, self_ty, attrs) = (&i.generics, &i.self_ty, &i.attrs);
                let where_clause = &generics.where_clause;
                quote!(#(#attrs)* impl #generics #self_ty #where_clause { #(#items)* })
            }
            other => quote!(#other),
        }
    }

    /// A function or method with generic parameters, a placeholder return type and an
    /// unreachable body.
    fn stub_fn(vis: syn::Visibility, sig: syn::Signature) -> TokenStream {
        let mut generics: Vec<TokenStream> =
            sig.generics.params.iter().map(|p| quote!(#p)).collect();
        let mut params = Vec::new();
        for (i, input) in sig.inputs.into_iter().enumerate() {
            match input {
                FnArg::Receiver(r) => params.push(quote!(#r)),
                FnArg::Typed(t) => {
                    let ty = format_ident!("A{}", i);
                    let name = match *t.pat {
                        Pat::Ident(p) => format_ident!("_{}", p.ident),
                        _ => format_ident!("_arg{}", i),
                    };
                    params.push(quote!(#name: #ty));
                    generics.push(quote!(#ty));
                }
            }
        }
        let output = match sig.output {
            ReturnType::Default => TokenStream::new(),
            ReturnType::Type(_, ty) => {
                let ty = placeholder_type(*ty);
                quote!(-> #ty)
            }
        };
        let name = sig.ident;
        let doc = format!(" Placeholder of `{name}` (the model did not load).");
        quote! {
            #[doc = #doc]
            #vis fn #name<#(#generics),*>(#(#params),*) #output {
                unreachable!("the model did not load")
            }
        }
    }

    /// `ty` with `[[T; m]; n]` replaced by `Matrix<T>` and `[T; n]` by `Vector<T>`, inside
    /// tuples, references and generic arguments too.
    fn placeholder_type(ty: Type) -> Type {
        let take = |t: &mut Type| std::mem::replace(t, Type::Verbatim(TokenStream::new()));
        match ty {
            Type::Array(a) => match *a.elem {
                Type::Array(inner) => {
                    let elem = placeholder_type(*inner.elem);
                    parse_quote!(Matrix<#elem>)
                }
                elem => {
                    let elem = placeholder_type(elem);
                    parse_quote!(Vector<#elem>)
                }
            },
            Type::Tuple(mut t) => {
                t.elems
                    .iter_mut()
                    .for_each(|e| *e = placeholder_type(take(e)));
                Type::Tuple(t)
            }
            Type::Reference(mut r) => {
                *r.elem = placeholder_type(take(&mut r.elem));
                Type::Reference(r)
            }
            Type::Paren(mut p) => {
                *p.elem = placeholder_type(take(&mut p.elem));
                Type::Paren(p)
            }
            Type::Path(mut p) => {
                for segment in p.path.segments.iter_mut() {
                    if let syn::PathArguments::AngleBracketed(args) = &mut segment.arguments {
                        for arg in args.args.iter_mut() {
                            if let syn::GenericArgument::Type(t) = arg {
                                *t = placeholder_type(take(t));
                            }
                        }
                    }
                }
                Type::Path(p)
            }
            other => other,
        }
    }

    /// A value of `placeholder_type(ty)` for arrays and tuples of arrays; `None` for other
    /// types (whose constants stay as they are).
    fn placeholder_value(ty: &Type) -> Option<syn::Expr> {
        match ty {
            Type::Array(a) if matches!(*a.elem, Type::Array(_)) => {
                Some(parse_quote!(Matrix(::core::marker::PhantomData)))
            }
            Type::Array(_) => Some(parse_quote!(Vector(::core::marker::PhantomData))),
            Type::Tuple(t) => {
                let values = t
                    .elems
                    .iter()
                    .map(placeholder_value)
                    .collect::<Option<Vec<_>>>()?;
                Some(parse_quote!((#(#values,)*)))
            }
            _ => None,
        }
    }

    /// `stem` as a Rust identifier: other characters become `_`, a leading digit or a keyword
    /// gets a `_` before it; empty becomes `model`.
    fn identifier(stem: &str) -> String {
        let mut name: String = stem
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if name.is_empty() {
            name.push_str("model");
        }
        if name.starts_with(|c: char| c.is_ascii_digit())
            || syn::parse_str::<syn::Ident>(&name).is_err()
        {
            name.insert(0, '_');
        }
        name
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        /// The names of the items of a module's tokens, in order.
        fn names(tokens: TokenStream) -> Vec<String> {
            let file: syn::File = syn::parse2(tokens).expect("items");
            file.items
                .iter()
                .filter_map(|item| match item {
                    Item::Const(c) => Some(c.ident.to_string()),
                    Item::Struct(s) => Some(s.ident.to_string()),
                    Item::Enum(e) => Some(e.ident.to_string()),
                    Item::Fn(f) => Some(f.sig.ident.to_string()),
                    _ => None,
                })
                .collect()
        }

        #[test]
        fn the_stub_has_every_item_of_a_real_module() {
            let analysis = shape().expect("the shape model loads");
            for expected in ["forward_dynamics", "inverse_kinematics", "control_step"] {
                assert!(
                    analysis
                        .functions
                        .programs
                        .iter()
                        .any(|p| p.name == expected),
                    "the shape model lacks `{expected}`"
                );
            }
            let real = names(rust::items(&analysis, &RustOptions::default()).unwrap());
            let stub = names(items("x", &analysis));
            let missing: Vec<&String> = real.iter().filter(|n| !stub.contains(n)).collect();
            assert!(missing.is_empty(), "the stub lacks {missing:?}");
            let mut unique = stub.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(
                unique.len(),
                stub.len(),
                "a real item is called like a placeholder: {stub:?}"
            );
        }

        #[test]
        fn arrays_become_placeholders_everywhere() {
            let ty = |t: Type| quote::ToTokens::into_token_stream(placeholder_type(t)).to_string();
            assert_eq!(ty(parse_quote!([[f64; 3]; 2])), "Matrix < f64 >");
            assert_eq!(
                ty(parse_quote!(Result<([f64; 3], f64), E>)),
                "Result < (Vector < f64 > , f64) , E >"
            );
            assert_eq!(ty(parse_quote!([&str; 3])), "Vector < & str >");
            assert!(placeholder_value(&parse_quote!(f64)).is_none());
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

/// The macro's messages, through its expansion function (cheap: no compiler run). How rustc
/// shows one of them at the literal is pinned by the trybuild case in `tests/ui/`.
#[cfg(test)]
mod tests {
    use super::*;

    /// The messages of a failed expansion of `arm_model!(<input>)`, and the expansion.
    fn messages(input: TokenStream) -> (Vec<String>, String) {
        let expansion = expand_input(input.clone()).to_string();
        let messages = match syn::parse2::<Args>(input) {
            Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
            Ok(args) => match expand(&args.path, &args.options) {
                Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
                Ok(_) => Vec::new(),
            },
        };
        (messages, expansion)
    }

    #[test]
    fn a_missing_file_names_the_path_written_and_tried() {
        let (m, expansion) = messages(quote!("tests/ui/models/no_such_model.ron"));
        assert_eq!(m.len(), 1, "{m:?}");
        assert!(
            m[0].starts_with("tests/ui/models/no_such_model.ron: cannot read the model file: "),
            "{m:?}"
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
        assert_eq!(m.len(), 1);
        assert!(
            m[0].starts_with("expected string literal: `arm_model!` takes the path"),
            "{m:?}"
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
        assert_eq!(m.len(), 2, "{m:?}");
        assert!(
            m[0].starts_with("tests/ui/models/two_problems.ron: links[1].mass: "),
            "{m:?}"
        );
        assert!(
            m[1].starts_with("tests/ui/models/two_problems.ron: joints[0].axis: "),
            "{m:?}"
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
        assert!(m[2].contains("mimic joints are not supported"), "{m:?}");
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
