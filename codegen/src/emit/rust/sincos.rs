//! The `sincos` kernel in the emitted Rust (double precision): the arithmetic of
//! [`crate::program::trig`], operation for operation, so that the emitted functions give the
//! interpreter's bits, and the C header's (`emit/c/sincos.rs`) where it is built without
//! contraction.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::Printer;
use crate::expr::Func;
use crate::program::trig::{TrigKernel, COS, KERNEL_RANGE, PIO2, ROUNDING, SIN, TWO_OVER_PI};
use crate::program::{signal_name, Op, Program};

impl Printer {
    /// `fn sincos`, for the functions that take their sines and cosines from it.
    pub(super) fn sincos_kernel(&self) -> TokenStream {
        let l = |v: f64| self.literal(v);
        let (range, two_over_pi, rounding) = (l(KERNEL_RANGE), l(TWO_OVER_PI), l(ROUNDING));
        let [p0, p1, p2, p3] = PIO2.map(l);
        let [s0, s1, s2, s3, s4, s5] = SIN.map(l);
        let [c0, c1, c2, c3, c4, c5] = COS.map(l);
        let (abs, sin, cos) = if self.options.libm {
            (
                quote!(libm::fabs(x[i])),
                quote!(libm::sin(x[i])),
                quote!(libm::cos(x[i])),
            )
        } else {
            (quote!(x[i].abs()), quote!(x[i].sin()), quote!(x[i].cos()))
        };
        quote! {
            /// `(sin x[i], cos x[i])` for every i, for the functions below: for |x| ≤ 1e5 a
            /// reduction by π/2 in four parts and fdlibm's minimax polynomials on [−π/4, π/4]
            /// (within 2 ulp of the C library's `sin` and `cos`), otherwise and for inf and
            /// NaN those. The same arithmetic as armgen's interpreter and the C header's
            /// kernel, so the three give the same bits; branch-free (the quadrant from the
            /// low bits of a·2/π + 1.5·2⁵², its swap and signs as bit masks), so the loop
            /// vectorises.
            #[allow(
                clippy::excessive_precision,
                clippy::unreadable_literal,
                clippy::approx_constant,
                clippy::needless_range_loop
            )]
            #[inline(always)]
            fn sincos<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
                const SIGN: u64 = 1 << 63;
                let mut s = [0.0; N];
                let mut c = [0.0; N];
                let mut large = false;
                for i in 0..N {
                    let small = #abs <= #range;
                    let a = if small { x[i] } else { 0.0 };
                    let y = a * #two_over_pi + #rounding;
                    let k = y - #rounding;
                    let quadrant = y.to_bits();
                    let r = (((a - k * #p0) - k * #p1) - k * #p2) - k * #p3;
                    let z = r * r;
                    let p = #s0 + z * (#s1 + z * (#s2 + z * (#s3 + z * (#s4 + z * #s5))));
                    let sine = ((r + r * z * p).to_bits() & !SIGN) | (r.to_bits() & SIGN);
                    let h = 0.5 * z;
                    let w = 1.0 - h;
                    let q = #c0 + z * (#c1 + z * (#c2 + z * (#c3 + z * (#c4 + z * #c5))));
                    let cosine = (w + (((1.0 - w) - h) + z * z * q)).to_bits();
                    let odd = 0u64.wrapping_sub(quadrant & 1);
                    let sa = (cosine & odd) | (sine & !odd);
                    let ca = (sine & odd) | (cosine & !odd);
                    s[i] = f64::from_bits(sa ^ ((quadrant & 2) << 62));
                    c[i] = f64::from_bits(ca ^ ((quadrant.wrapping_add(1) & 2) << 62));
                    large |= !small;
                }
                if large {
                    for i in 0..N {
                        if !(#abs <= #range) {
                            s[i] = #sin;
                            c[i] = #cos;
                        }
                    }
                }
                (s, c)
            }
        }
    }

    /// `let (sin_q, cos_q) = sincos(…);` at the top of a function that uses the kernel.
    pub(super) fn sincos_call(&self, k: &TrigKernel, p: &Program) -> TokenStream {
        let v = format_ident!("{}", signal_name(k.signal));
        // `_` for the half no statement reads (an unused binding would warn).
        let used = |f: Func| {
            p.ops
                .iter()
                .any(|op| k.entry(p, op).is_some_and(|(g, _)| g == f))
        };
        let bind = |f: Func| {
            let id = format_ident!("{}_{}", f.name(), v);
            if used(f) {
                quote!(#id)
            } else {
                quote!(_)
            }
        };
        let (sin, cos) = (bind(Func::Sin), bind(Func::Cos));
        let whole = k.lo == 0 && k.len == k.signal.len(p.dof);
        let arg = if whole {
            quote!(#v)
        } else {
            let entries = (k.lo..k.lo + k.len).map(Literal::usize_unsuffixed);
            quote!(&[#(#v[#entries]),*])
        };
        quote!(let (#sin, #cos) = sincos(#arg);)
    }

    /// `sin_q[j]` or `cos_q[j]` when `op` is a sine or cosine the kernel computes.
    pub(super) fn kernel_read(&self, k: &TrigKernel, p: &Program, op: &Op) -> Option<TokenStream> {
        let (f, j) = k.entry(p, op)?;
        let array = format_ident!("{}_{}", f.name(), signal_name(k.signal));
        let j = Literal::usize_unsuffixed(j);
        Some(quote!(#array[#j]))
    }
}
