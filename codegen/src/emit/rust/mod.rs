//! The Rust back end: `quote!` tokens → `syn::File` → prettyplease.
//!
//! The output is a list of items (constants, an error type, one function per program) meant to
//! be `include!`d into a module or expanded by `arm_model!`. It has no dependencies: math
//! goes through `f64::sin` and friends, or `libm::sin` with [`RustOptions::libm`] for
//! `#![no_std]` crates; in double precision the sines and cosines of a function's joint
//! angles come from a private `sincos` kernel where the program says so
//! ([`crate::program::Program::trig_kernel`]; [`sincos`]).
//!
//! User text reaches the output in string literals (`MODEL`, `JOINT_NAMES`,
//! `GAIN_TABLE_NAMES`: escaped by `quote`), in doc comments and in the `@generated` line (both
//! through [`super::comment_text`], so a line break cannot end a comment early).

//!
//! Files of one concern: [`function`] (one generated function), [`control`] (the
//! controller's constants and cached reference), [`sincos`] (the trigonometry kernel); this
//! module holds the printer's literals
//! and operands and assembles the items.

mod control;
mod function;
mod sincos;

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::{comment_text, generated_from, EmitError, Operand, Precision, RangeCheck, Schedule};
use crate::expr::Func;
use crate::model::Model;
use crate::program::{FailureKind, Temp};
use crate::text::number::{number, Target};
use crate::Analysis;

/// Options of the Rust back end.
#[derive(Clone, Copy, Debug, Default)]
pub struct RustOptions {
    /// `f64` (default) or `f32`.
    pub precision: Precision,
    /// Call `libm` instead of the `std` float methods (for `#![no_std]`; the user's crate then
    /// depends on `libm`).
    pub libm: bool,
}

/// The Rust printer of one model: the real type, literals, operands and calls.
struct Printer {
    options: RustOptions,
    range: RangeCheck,
}

impl Printer {
    fn real(&self) -> TokenStream {
        match self.options.precision {
            Precision::F32 => quote!(f32),
            Precision::F64 => quote!(f64),
        }
    }

    /// A literal of the real type; a value the type cannot represent (which has no
    /// literal) is recorded in `range` and printed as 0.
    fn literal(&self, v: f64) -> TokenStream {
        let v = self.range.check(v);
        let float = self.options.precision == Precision::F32;
        let lit: Literal = number(v.abs(), Target::Rust { float })
            .parse()
            .expect("a finite number prints as a Rust float literal");
        if v < 0.0 {
            quote!(-#lit)
        } else {
            quote!(#lit)
        }
    }

    /// The literals of the array constant `name`, whose values a range error names.
    fn constant_literals(
        &self,
        name: &str,
        values: impl IntoIterator<Item = f64>,
    ) -> Vec<TokenStream> {
        self.range.at(format!("constant `{name}`"));
        values.into_iter().map(|v| self.literal(v)).collect()
    }

    fn operand(&self, s: &Schedule<'_>, t: Temp) -> TokenStream {
        match s.operand(t) {
            Operand::Temp(k) => {
                let id = format_ident!("t{}", k);
                quote!(#id)
            }
            Operand::Input(v, i) => {
                let v = format_ident!("{}", v);
                let i = Literal::usize_unsuffixed(i);
                quote!(#v[#i])
            }
            Operand::Const(c) => {
                let lit = self.literal(c);
                if c < 0.0 {
                    quote!((#lit))
                } else {
                    lit
                }
            }
        }
    }

    fn call(&self, func: Func, args: &[TokenStream]) -> TokenStream {
        if self.options.libm {
            let suffix = if self.options.precision == Precision::F32 {
                "f"
            } else {
                ""
            };
            let name = format_ident!("{}{}", func.name(), suffix);
            quote!(libm::#name(#(#args),*))
        } else {
            let name = format_ident!("{}", func.name());
            let recv = &args[0];
            let rest = &args[1..];
            quote!(#recv.#name(#(#rest),*))
        }
    }

    fn matrix(&self, m: &nalgebra::DMatrix<f64>) -> TokenStream {
        let rows: Vec<TokenStream> = (0..m.nrows())
            .map(|i| {
                let r: Vec<TokenStream> = (0..m.ncols()).map(|j| self.literal(m[(i, j)])).collect();
                quote!([#(#r),*])
            })
            .collect();
        quote!([#(#rows),*])
    }
}

/// The items of the generated module, as tokens (what `arm_model!` expands to, inside a
/// module). Fails when a constant is not finite in the chosen precision.
pub fn items(analysis: &Analysis, options: &RustOptions) -> Result<TokenStream, EmitError> {
    let (tokens, error) = render(analysis, options);
    error.map_or(Ok(tokens), Err)
}

/// The items and the first constant they could not print (then the tokens have 0 in its
/// place): for [`items`], and for the function table, which reads only signatures and docs.
pub(crate) fn render(
    analysis: &Analysis,
    options: &RustOptions,
) -> (TokenStream, Option<EmitError>) {
    let model = &analysis.model;
    let printer = Printer {
        options: *options,
        range: RangeCheck::new(&model.name, options.precision),
    };
    let n = model.dof();
    let constants = printer.model_constants(model);
    let functions: Vec<TokenStream> = analysis
        .functions
        .programs
        .iter()
        .map(|p| printer.function(p, n))
        .collect();
    let has_ik = analysis
        .functions
        .programs
        .iter()
        .any(|p| p.fallible && p.failure == FailureKind::Unreachable);
    let errors = error_types(has_ik);
    let kernel = analysis
        .functions
        .programs
        .iter()
        .any(|p| options.precision.trig_kernel(p).is_some())
        .then(|| printer.sincos_kernel());
    let control = match &analysis.control {
        Some(Ok(c)) => printer.control_items(c, n),
        _ => TokenStream::new(),
    };
    let tokens = quote! {
        #constants

        #errors

        #control

        #kernel

        #(#functions)*
    };
    (tokens, printer.range.into_error())
}

impl Printer {
    /// `MODEL`, `DOF`, `JOINT_NAMES`, `GRAVITY`, `FRICTION` and `ARMATURE`.
    fn model_constants(&self, model: &Model) -> TokenStream {
        let real = self.real();
        let dof = Literal::usize_unsuffixed(model.dof());
        let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
        let gravity = self.constant_literals("GRAVITY", model.gravity);
        let friction = self.constant_literals("FRICTION", model.joints.iter().map(|j| j.friction));
        let armature = self.constant_literals("ARMATURE", model.joints.iter().map(|j| j.armature));
        let model_name = &model.name;
        quote! {
            /// The model's name.
            pub const MODEL: &str = #model_name;
            /// Degrees of freedom N: the length of q, q̇, q̈ and τ.
            pub const DOF: usize = #dof;
            /// Joint names, in the order of q.
            pub const JOINT_NAMES: [&str; #dof] = [#(#names),*];
            /// Gravity in the base frame (m/s²).
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const GRAVITY: [#real; 3] = [#(#gravity),*];
            /// Viscous friction per joint (N·m·s/rad or N·s/m).
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const FRICTION: [#real; #dof] = [#(#friction),*];
            /// Armature (rotor inertia) per joint (kg·m² or kg).
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const ARMATURE: [#real; #dof] = [#(#armature),*];
        }
    }
}

/// The error types: `SingularMassMatrix`, and `Unreachable` for a model with inverse
/// kinematics.
fn error_types(has_ik: bool) -> TokenStream {
    let unreachable = has_ik.then(|| {
        quote! {
            /// Inverse kinematics has no solution: the target is outside the workspace.
            #[derive(Clone, Copy, Debug, PartialEq, Eq)]
            pub struct Unreachable {
                /// 1: beyond the reach of the arm; 2: closer to the shoulder than it can fold.
                pub code: usize,
            }

            impl Unreachable {
                /// The status code the C header returns for this failure.
                pub fn code(&self) -> usize {
                    self.code
                }
            }
        }
    });
    quote! {
        /// The mass matrix is singular (a pivot of its LDLᵀ factorisation is not positive) at
        /// the given state, so accelerations are undefined there.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct SingularMassMatrix {
            /// The failing pivot, counted from 1 (joint order).
            pub pivot: usize,
        }

        impl SingularMassMatrix {
            /// The status code the C header returns for this failure.
            pub fn code(&self) -> usize {
                self.pivot
            }
        }

        #unreachable
    }
}

/// The whole generated file: the `@generated` line, then the items, formatted by
/// prettyplease. Deterministic: the same model text gives the same bytes. Fails when a
/// constant is not finite in the chosen precision.
pub fn emit(analysis: &Analysis, options: &RustOptions) -> Result<String, EmitError> {
    let tokens = items(analysis, options)?;
    let file: syn::File = syn::parse2(tokens).expect("the Rust emitter produces valid items");
    Ok(format!(
        "// @generated by arm-codegen from {}. Do not edit.\n{}",
        comment_text(&generated_from(&analysis.model.source)),
        prettyplease::unparse(&file)
    ))
}
