//! The header's `sincos` kernel: which functions take their sines and cosines from it
//! ([`trig_kernel`]), how a statement reads them from its arrays ([`TrigKernel::read`]), and
//! the kernel's C text ([`Printer::sincos_kernel`]).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use super::Printer;
use crate::emit::Precision;
use crate::expr::Func;
use crate::program::{signal_name, Op, Program};

/// The sines and cosines a function takes from the header's `sincos` kernel: those of the
/// entries `lo .. lo + len` of one input vector (in double precision only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct TrigKernel {
    /// The input vector, e.g. `q`.
    pub signal: &'static str,
    /// Its first entry the kernel computes.
    pub lo: usize,
    /// How many entries, from `lo`.
    pub len: usize,
}

/// The kernel is used when sin and cos are at least this share (in percent) of a function's
/// cost under [`crate::program::OpCounts::cost`]. Measured on the Panda (`bench/peers/run_urdf.sh`,
/// 2026-12-16): `linearize`, where they are 2 %, ran 10 % slower with the kernel (gcc
/// addressed its 3 KB stack frame with longer instructions), the UR5's `linearize` (4 %)
/// 8 % faster, and M, C·q̇, ID and FD (10–30 %) 20–35 % faster.
const TRIG_KERNEL_SHARE: usize = 3;

/// `(sin or cos, vector, entry)` when `op` is the sine or cosine of an input entry.
fn trig_of_input(p: &Program, op: &Op) -> Option<(Func, &'static str, usize)> {
    let Op::Call(f @ (Func::Sin | Func::Cos), args) = op else {
        return None;
    };
    let [a] = args[..] else { return None };
    match &p.ops[a.0 as usize] {
        Op::Input(x) => Some((*f, signal_name(x.kind), x.index as usize)),
        _ => None,
    }
}

/// Which input vector's sines and cosines a function takes from the kernel, if any: double
/// precision, at least two distinct entries of one vector (the one with most; the first by
/// name on a tie), and trigonometry at least [`TRIG_KERNEL_SHARE`] percent of the cost.
pub(super) fn trig_kernel(p: &Program, precision: Precision) -> Option<TrigKernel> {
    let counts = p.op_counts();
    if precision != Precision::F64
        || 100 * crate::program::TRIG_COST * counts.trig < TRIG_KERNEL_SHARE * counts.cost()
    {
        return None;
    }
    let mut entries: BTreeMap<&'static str, BTreeSet<usize>> = BTreeMap::new();
    for (_, v, i) in p.ops.iter().filter_map(|op| trig_of_input(p, op)) {
        entries.entry(v).or_default().insert(i);
    }
    // The most entries; on a tie the first by name (max_by_key keeps the last maximum).
    let (signal, set) = entries.into_iter().rev().max_by_key(|(_, set)| set.len())?;
    let (lo, hi) = (*set.first()?, *set.last()?);
    (set.len() >= 2).then_some(TrigKernel {
        signal,
        lo,
        len: hi - lo + 1,
    })
}

impl TrigKernel {
    /// `sin_q[j]` or `cos_q[j]` when `op` is a sine or cosine this kernel computes.
    pub(super) fn read(&self, p: &Program, op: &Op) -> Option<String> {
        let (f, v, i) = trig_of_input(p, op)?;
        (v == self.signal).then(|| format!("{}_{v}[{}]", f.name(), i - self.lo))
    }
}

impl Printer {
    /// The `sincos` kernel, for functions that take their sines and cosines from it
    /// ([`trig_kernel`]): a branch-free loop over the angles, in place of one libm call per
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
 * over 3.2 M arguments by arm-codegen's test suite). Otherwise libm: for |x| > 1e5, inf
 * and NaN, where this arithmetic does not hold (-ffast-math, double evaluated in long
 * double, a double that is not IEEE binary64), and with ARMGEN_LIBM_TRIG defined (then the
 * results equal the emitted Rust's to the bit).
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
