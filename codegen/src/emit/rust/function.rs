//! One generated function in Rust: its doc (what it computes, its outputs, its operation
//! counts), its parameters (fixed-size array references), its body (one `let` per scheduled
//! op, each guard right after the temporary it tests) and its return value (a scalar, an
//! array, a matrix or a tuple of them; a `Result` when it can fail).

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::Printer;
use crate::emit::{comment_text, describe_counts, Schedule};
use crate::program::trig::TrigKernel;
use crate::program::{
    signal_name, FailureKind, Guard, Op, Program, Shape, Side, Temp, ABA_DERIVATIVES,
};

impl Printer {
    /// One function of the generated module.
    pub(super) fn function(&self, p: &Program, n: usize) -> TokenStream {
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
                let v = format_ident!("{}", signal_name(*k));
                let len = Literal::usize_unsuffixed(k.len(n));
                quote!(#v: &[#real; #len])
            })
            .collect();
        let unused = p.inputs.iter().any(|k| !s.reads(signal_name(*k)));
        let allow_unused = unused.then(|| quote!(#[allow(unused_variables)]));
        let kernel = self.options.precision.trig_kernel(p);
        let call = kernel.map(|k| self.sincos_call(&k, p));
        let body = if p.name == ABA_DERIVATIVES {
            vec![aba_derivatives_body(n)]
        } else {
            self.body(p, &s, kernel.as_ref())
        };
        let (ty, value) = self.returns(p, &s);
        let (call, value) = if p.name == ABA_DERIVATIVES {
            (None, quote!(Ok((dqdd_dq, dqdd_dqd, minv))))
        } else {
            (call, value)
        };
        let body: Vec<TokenStream> = call.into_iter().chain(body).collect();
        let output_doc = (p.outputs.len() > 1).then(|| {
            let names: Vec<&str> = p.outputs.iter().map(|o| o.name.as_str()).collect();
            let d = format!(" Returns ({}).", names.join(", "));
            quote!(#[doc = ""] #[doc = #d])
        });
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

    /// One `let` per scheduled op, each guard after the temporary it tests.
    fn body(&self, p: &Program, s: &Schedule<'_>, kernel: Option<&TrigKernel>) -> Vec<TokenStream> {
        let mut body = Vec::new();
        let mut guards = p.guards.iter().peekable();
        for (i, k, op) in s.statements() {
            let t = format_ident!("t{}", k);
            let value = kernel
                .and_then(|kernel| self.kernel_read(kernel, p, op))
                .unwrap_or_else(|| self.value(s, op));
            body.push(quote!(let #t = #value;));
            while let Some(g) = guards.next_if(|g| g.value.0 as usize == i) {
                body.push(self.guard(p, g, &t));
            }
        }
        body
    }

    /// The value of a statement.
    fn value(&self, s: &Schedule<'_>, op: &Op) -> TokenStream {
        let o = |x: &Temp| self.operand(s, *x);
        let binary = |a: &Temp, b: &Temp| (o(a), o(b));
        match op {
            Op::Add(a, b) => {
                let (a, b) = binary(a, b);
                quote!(#a + #b)
            }
            Op::Sub(a, b) => {
                let (a, b) = binary(a, b);
                quote!(#a - #b)
            }
            Op::Mul(a, b) => {
                let (a, b) = binary(a, b);
                quote!(#a * #b)
            }
            Op::Div(a, b) => {
                let (a, b) = binary(a, b);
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
        }
    }

    /// `if !(t > threshold) { return Err(..) }` for a guard on the temporary `t`.
    fn guard(&self, p: &Program, g: &Guard, t: &proc_macro2::Ident) -> TokenStream {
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
        quote! {
            if !(#test) {
                #check
            }
        }
    }

    /// The return type and value: each output as a scalar, an array or an array of rows; a
    /// tuple of several; `Result<_, error>` and `Ok(_)` for a function that can fail.
    fn returns(&self, p: &Program, s: &Schedule<'_>) -> (TokenStream, TokenStream) {
        let real = self.real();
        let (types, values): (Vec<TokenStream>, Vec<TokenStream>) = p
            .outputs
            .iter()
            .map(|out| {
                let cells: Vec<TokenStream> =
                    out.values.iter().map(|t| self.operand(s, *t)).collect();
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
        if p.fallible {
            let error = format_ident!("{}", p.failure.type_name());
            (quote!(Result<#ty, #error>), quote!(Ok(#value)))
        } else {
            (ty, value)
        }
    }
}

/// `aba_derivatives`: `linearize`, then the blocks of A and B that are not constant (the
/// program is linearize's ops, so the numbers are the same).
fn aba_derivatives_body(n: usize) -> TokenStream {
    let n = Literal::usize_unsuffixed(n);
    quote! {
        let (a, b) = linearize(q, qd, tau)?;
        let dqdd_dq = core::array::from_fn(|i| core::array::from_fn(|j| a[#n + i][j]));
        let dqdd_dqd = core::array::from_fn(|i| core::array::from_fn(|j| a[#n + i][#n + j]));
        let minv = core::array::from_fn(|i| core::array::from_fn(|j| b[#n + i][j]));
    }
}
