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

use std::path::Path;

use arm_codegen::emit::rust::{self, RustOptions};
use arm_codegen::model::Model;
use arm_codegen::Analysis;
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote};
use syn::{parse_quote, FnArg, ImplItem, Item, LitStr, Pat, ReturnType, Type};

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
    let mut generics: Vec<TokenStream> = sig.generics.params.iter().map(|p| quote!(#p)).collect();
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
        for (stem, expected) in [
            ("sofyan3dof", "sofyan3dof"),
            ("my-arm.v2", "my_arm_v2"),
            ("3dof", "_3dof"),
            ("type", "_type"),
            ("_", "__"),
            ("", "model"),
        ] {
            assert_eq!(identifier(stem), expected, "stem `{stem}`");
        }
    }
}
