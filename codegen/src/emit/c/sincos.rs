//! The header's `sincos` kernel: how a statement reads the sines and cosines it computes
//! ([`read`]; which ones: [`crate::emit::Precision::trig_kernel`], the program's choice),
//! and the kernel's C text ([`Printer::sincos_kernel`]), whose arithmetic is
//! [`crate::program::trig`]'s, operation for operation.

use std::fmt::Write as _;

use super::Printer;
use crate::program::trig::TrigKernel;
use crate::program::{signal_name, Op, Program};

/// `sin_q[j]` or `cos_q[j]` when `op` is a sine or cosine `kernel` computes.
pub(super) fn read(kernel: &TrigKernel, p: &Program, op: &Op) -> Option<String> {
    let (f, j) = kernel.entry(p, op)?;
    Some(format!("{}_{}[{j}]", f.name(), signal_name(kernel.signal)))
}

impl Printer {
    /// The `sincos` kernel, for functions that take their sines and cosines from it
    /// ([`crate::emit::Precision::trig_kernel`]): a branch-free loop over the angles, in place of one libm call per
    /// angle. clang vectorises it for any x86-64 target, gcc 12 only with AVX-512 (for the
    /// double → 64-bit integer conversion of the quadrant); scalar, six angles took 45 ns
    /// against libm's 61–69 (README, Generated code). libm's `sin` and `cos` where the kernel's arithmetic
    /// does not hold: |x| > 1e5, inf and NaN, `-ffast-math` (which would fold the rounding
    /// constant away), excess precision (x87) and a `double` that is not binary64 (the AVR).
    ///
    /// One function over one C text, the kernel's source, which reads best whole.
    pub(super) fn sincos_kernel(&self, out: &mut String) {
        let name = self.name("sincos");
        let signature =
            format!("static inline void {name}(const double *x, int n, double *s, double *c)");
        let _ = write!(
            out,
            "/**
 * s[i] = sin(x[i]) and c[i] = cos(x[i]) for i < n, for the functions below; each result
 * depends on x[i] alone. For |x| <= 1e5, x = k pi/2 + r with pi/2 in four parts (the
 * products k times a part are exact) and fdlibm's minimax polynomials for sin and cos on
 * [-pi/4, pi/4] (Sun Microsystems, 1993): within 2 ulp of glibc's sin and cos (checked
 * over 3.2 M arguments by arm-codegen's test suite), and bit for bit the arithmetic of
 * the emitted Rust and of armgen's interpreter when built without contraction of a*b+c
 * (-ffp-contract=off, or a target without FMA). Otherwise libm: for |x| > 1e5, inf and
 * NaN, where this arithmetic does not hold (-ffast-math, double evaluated in long double,
 * a double that is not IEEE binary64), and with ARMGEN_LIBM_TRIG defined.
 */
#if defined(ARMGEN_LIBM_TRIG) || defined(__FAST_MATH__) || FLT_EVAL_METHOD == 2 || FLT_EVAL_METHOD < 0 || DBL_MANT_DIG != 53
{signature} {{
    int i;
    for (i = 0; i < n; ++i) {{
        s[i] = sin(x[i]);
        c[i] = cos(x[i]);
    }}
}}
#else
{signature} {{
    int i;
    long long large = 0; /* long long like the lanes' quadrants: the loop vectorises whole */
    for (i = 0; i < n; ++i) {{
        const long long small = fabs(x[i]) <= 1e5;
        const double a = small ? x[i] : 0.0;
        const double k = (a * 0.636619772367581382433 + 6755399441055744.0) - 6755399441055744.0;
        const long long quadrant = (long long)k;
        const double r = (((a - k * 1.57079632673412561417) - k * 6.07710050630396597660e-11)
                          - k * 2.02226624871116645580e-21) - k * 8.47842766036889956997e-32;
        const double z = r * r;
        /* copysign: sin(-0) is -0 (r + r z p would round -0 + +0 to +0) */
        const double sine = copysign(r + r * z * (-1.66666666666666324348e-01
            + z * (8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04
            + z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08
            + z * 1.58969099521155010221e-10))))), r);
        const double h = 0.5 * z;
        const double w = 1.0 - h;
        const double cosine = w + (((1.0 - w) - h) + z * z * (4.16666666666666019037e-02
            + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
            + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09
            + z * -1.13596475577881948265e-11))))));
        const double sa = (quadrant & 1) ? cosine : sine;
        const double ca = (quadrant & 1) ? sine : cosine;
        s[i] = (quadrant & 2) ? -sa : sa;
        c[i] = ((quadrant + 1) & 2) ? -ca : ca;
        large |= !small;
    }}
    if (large) {{
        for (i = 0; i < n; ++i) {{
            if (!(fabs(x[i]) <= 1e5)) {{
                s[i] = sin(x[i]);
                c[i] = cos(x[i]);
            }}
        }}
    }}
}}
#endif

"
        );
    }
}
