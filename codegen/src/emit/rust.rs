//! The Rust back end: `quote!` tokens → `syn::File` → prettyplease.
//!
//! The output is a list of items (constants, an error type, one function per program) meant to
//! be `include!`d into a module or expanded by `arm_model!`. It has no dependencies: math
//! goes through `f64::sin` and friends, or `libm::sin` with [`RustOptions::libm`] for
//! `#![no_std]` crates.
//!
//! User text reaches the output in string literals (`MODEL`, `JOINT_NAMES`,
//! `GAIN_TABLE_NAMES`: escaped by `quote`), in doc comments and in the `@generated` line (both
//! through [`super::comment_text`], so a line break cannot end a comment early).

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::{
    comment_text, describe_counts, generated_from, EmitError, Operand, Precision, RangeCheck,
    Schedule,
};
use crate::expr::Func;
use crate::program::{FailureKind, Op, Program, Shape, Side, Temp};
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

    fn control_items(
        &self,
        c: &crate::control::emitted::ControlConstants,
        n: usize,
    ) -> TokenStream {
        let real = self.real();
        let (rows, cols) = (
            Literal::usize_unsuffixed(n),
            Literal::usize_unsuffixed(2 * n),
        );
        self.range.at("constant `K`");
        let k = self.matrix(&c.gain);
        self.range.at("constant `Q_STAR`");
        let q_star: Vec<TokenStream> = c.q_star.iter().map(|&v| self.literal(v)).collect();
        self.range.at("constant `U_STAR`");
        let u_star: Vec<TokenStream> = c.u_star.iter().map(|&v| self.literal(v)).collect();
        self.range.at("constant `SAMPLE_PERIOD`");
        let period = self.literal(c.period);
        let k_doc = comment_text(&format!(" LQR gain K (N×2N, N·m per rad and per rad/s): discrete-time, weights `{}`, T = {} s, at q* ({}).", c.weights, c.period, c.law.label()));
        let entries = Literal::usize_unsuffixed(c.table.len());
        self.range.at("constant `GAIN_TABLE_Q`");
        let table_q: Vec<TokenStream> = c
            .table
            .iter()
            .map(|(_, q, _)| {
                let v: Vec<TokenStream> = q.iter().map(|&x| self.literal(x)).collect();
                quote!([#(#v),*])
            })
            .collect();
        self.range.at("constant `GAIN_TABLE`");
        let table_k: Vec<TokenStream> = c.table.iter().map(|(_, _, k)| self.matrix(k)).collect();
        let table_names: Vec<&str> = c.table.iter().map(|(name, _, _)| name.as_str()).collect();
        let table_doc = comment_text(&format!(" Gain table for gain scheduling: the gain designed at each waypoint's joint target (weights `{}`), same order as `GAIN_TABLE_Q`.", c.table_weights));
        let table = (!c.table.is_empty()).then(|| quote! {
            /// Waypoint names of the gain table.
            pub const GAIN_TABLE_NAMES: [&str; #entries] = [#(#table_names),*];
            /// Joint targets (rad) of the gain table's operating points.
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const GAIN_TABLE_Q: [[#real; #rows]; #entries] = [#(#table_q),*];
            #[doc = #table_doc]
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const GAIN_TABLE: [[[#real; #cols]; #rows]; #entries] = [#(#table_k),*];
        });
        let reference = (c.law == crate::control::design::Law::Feedforward).then(|| {
            quote! {
                /// A reference with its feedforward G(q_ref) cached: make one per reference with
                /// [`set_reference`], then call [`Reference::control`] every tick (no trigonometry).
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct Reference {
                    /// x_ref = [q_ref; q̇_ref].
                    pub x_ref: [#real; #cols],
                    /// G(q_ref) (N·m).
                    pub g_ref: [#real; #rows],
                }

                /// Caches the feedforward of a reference (the only trigonometry of the controller).
                #[inline]
                pub fn set_reference(x_ref: &[#real; #cols]) -> Reference {
                    Reference { x_ref: *x_ref, g_ref: control_feedforward(x_ref) }
                }

                impl Reference {
                    /// One control tick: u = G(q_ref) − K (x − x_ref) (N·m) for the measured x.
                    #[inline]
                    pub fn control(&self, x: &[#real; #cols]) -> [#real; #rows] {
                        control_tick(x, &self.x_ref, &self.g_ref)
                    }
                }
            }
        });
        quote! {
            #[doc = #k_doc]
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const K: [[#real; #cols]; #rows] = #k;
            /// The operating point q* of the design (rad); q̇* = 0.
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const Q_STAR: [#real; #rows] = [#(#q_star),*];
            /// The holding input u* = G(q*) (N·m).
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const U_STAR: [#real; #rows] = [#(#u_star),*];
            /// The control period the gains are designed for (s).
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const SAMPLE_PERIOD: #real = #period;
            #table
            #reference
        }
    }

    fn function(&self, p: &Program, n: usize) -> TokenStream {
        let s = Schedule::new(p);
        let real = self.real();
        self.range.at(format!("function `{}`", p.name));
        let name = format_ident!("{}", p.name);
        let doc = comment_text(&format!(" {}", p.doc));
        let counts = format!(" {}", describe_counts(&p.op_counts()));
        let params: Vec<TokenStream> = p
            .inputs
            .iter()
            .map(|k| {
                let v = format_ident!("{}", crate::program::signal_name(*k));
                let len = Literal::usize_unsuffixed(k.len(n));
                quote!(#v: &[#real; #len])
            })
            .collect();
        let unused = p
            .inputs
            .iter()
            .any(|k| !s.reads(crate::program::signal_name(*k)));
        let allow_unused = unused.then(|| quote!(#[allow(unused_variables)]));
        let mut body = Vec::new();
        let mut guards = p.guards.iter().peekable();
        for (i, k, op) in s.statements() {
            let t = format_ident!("t{}", k);
            let o = |x: &Temp| self.operand(&s, *x);
            let value = match op {
                Op::Add(a, b) => {
                    let (a, b) = (o(a), o(b));
                    quote!(#a + #b)
                }
                Op::Sub(a, b) => {
                    let (a, b) = (o(a), o(b));
                    quote!(#a - #b)
                }
                Op::Mul(a, b) => {
                    let (a, b) = (o(a), o(b));
                    quote!(#a * #b)
                }
                Op::Div(a, b) => {
                    let (a, b) = (o(a), o(b));
                    quote!(#a / #b)
                }
                Op::Neg(a) => {
                    let a = o(a);
                    quote!(-#a)
                }
                Op::Call(f, args) => {
                    let args: Vec<TokenStream> = args.iter().map(o).collect();
                    self.call(*f, &args)
                }
                Op::Input(_) | Op::Const(_) => unreachable!("inlined"),
            };
            body.push(quote!(let #t = #value;));
            while let Some(g) = guards.next_if(|g| g.value.0 as usize == i) {
                let threshold = self.literal(g.threshold);
                let code = Literal::usize_unsuffixed(g.code);
                let check = if p.failure == FailureKind::Unreachable {
                    quote!(return Err(Unreachable { code: #code });)
                } else {
                    quote!(return Err(SingularMassMatrix { pivot: #code });)
                };
                let test = match g.side {
                    Side::Above => quote!(#t > #threshold),
                    Side::Below => quote!(#t < #threshold),
                };
                body.push(quote! {
                    if !(#test) {
                        #check
                    }
                });
            }
        }
        let (types, values): (Vec<TokenStream>, Vec<TokenStream>) = p
            .outputs
            .iter()
            .map(|out| {
                let cells: Vec<TokenStream> =
                    out.values.iter().map(|t| self.operand(&s, *t)).collect();
                let (rows, cols) = (
                    Literal::usize_unsuffixed(out.rows),
                    Literal::usize_unsuffixed(out.cols),
                );
                if out.shape == Shape::Scalar {
                    (real.clone(), cells[0].clone())
                } else if out.shape == Shape::Vector {
                    (quote!([#real; #rows]), quote!([#(#cells),*]))
                } else {
                    let row_values: Vec<TokenStream> =
                        cells.chunks(out.cols).map(|r| quote!([#(#r),*])).collect();
                    (quote!([[#real; #cols]; #rows]), quote!([#(#row_values),*]))
                }
            })
            .unzip();
        let (ty, value) = if types.len() == 1 {
            (types[0].clone(), values[0].clone())
        } else {
            (quote!((#(#types),*)), quote!((#(#values),*)))
        };
        let (ty, value) = if !p.fallible {
            (ty, value)
        } else {
            let error = format_ident!("{}", p.failure.type_name());
            (quote!(Result<#ty, #error>), quote!(Ok(#value)))
        };
        let output_doc = if p.outputs.len() > 1 {
            let names: Vec<&str> = p.outputs.iter().map(|o| o.name.as_str()).collect();
            Some(format!(" Returns ({}).", names.join(", ")))
        } else {
            None
        };
        let output_doc = output_doc.map(|d| quote!(#[doc = ""] #[doc = #d]));
        quote! {
            #[doc = #doc]
            #output_doc
            #[doc = ""]
            #[doc = #counts]
            #[inline]
            #[allow(
                clippy::neg_cmp_op_on_partial_ord,
                clippy::excessive_precision,
                clippy::unreadable_literal,
                clippy::too_many_lines,
                clippy::approx_constant,
                clippy::let_and_return,
                clippy::type_complexity
            )]
            #allow_unused
            pub fn #name(#(#params),*) -> #ty {
                #(#body)*
                #value
            }
        }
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
    let real = printer.real();
    let dof = Literal::usize_unsuffixed(n);
    let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    printer.range.at("constant `GRAVITY`");
    let gravity: Vec<TokenStream> = model.gravity.iter().map(|&g| printer.literal(g)).collect();
    printer.range.at("constant `FRICTION`");
    let friction: Vec<TokenStream> = model
        .joints
        .iter()
        .map(|j| printer.literal(j.friction))
        .collect();
    printer.range.at("constant `ARMATURE`");
    let armature: Vec<TokenStream> = model
        .joints
        .iter()
        .map(|j| printer.literal(j.armature))
        .collect();
    let model_name = &model.name;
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
    let control = match &analysis.control {
        Some(Ok(c)) => printer.control_items(c, n),
        _ => TokenStream::new(),
    };
    let tokens = quote! {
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

        #control

        #(#functions)*
    };
    (tokens, printer.range.into_error())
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
