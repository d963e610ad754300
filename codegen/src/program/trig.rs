//! The `sincos` kernel: which sines and cosines of a program it computes ([`TrigKernel`],
//! chosen with the program: [`super::Program::trig_kernel`]) and its arithmetic
//! ([`sin_cos`], [`sin_cos_lanes`]), which the interpreters run and the emitted Rust and C
//! print.
//!
//! For |x| ≤ 1e5: x = k·π/2 + r with π/2 in four parts (each product k · part is exact) and
//! fdlibm's minimax polynomials for sin and cos on [−π/4, π/4] (Sun Microsystems, 1993),
//! within 2 ulp of glibc's `sin` and `cos` (`tests/tests/it/c_trig.rs`). Otherwise, and for
//! inf and NaN, the C library's `sin` and `cos`. Every operation is one IEEE-rounded f64
//! operation in a fixed order (Rust never fuses a·b + c), so the interpreter, the emitted Rust
//! and the emitted C (built without contraction: `-ffp-contract=off`, or any x86-64 target
//! without FMA) give the same bits.

// The constants as the C header's kernel spells them (emit/c/sincos.rs), digit for digit.
#![allow(clippy::excessive_precision, clippy::approx_constant)]

use super::{Op, OpCounts, Program, TRIG_COST};
use crate::expr::{Func, SignalKind};

/// The kernel is used when sin and cos are at least this share (in percent) of a function's
/// cost under [`OpCounts::cost`]. Measured on the Panda's C (`bench/peers/run_urdf.sh`,
/// 2026-12-16): `linearize`, where they are 2 %, ran 10 % slower with the kernel (gcc
/// addressed its 3 KB stack frame with longer instructions), the UR5's `linearize` (4 %)
/// 8 % faster, and M, C·q̇, ID and FD (10–30 %) 20–35 % faster.
pub const TRIG_KERNEL_SHARE: usize = 3;

/// The largest |x| the kernel's reduction handles; beyond it (and for inf and NaN) libm.
pub const KERNEL_RANGE: f64 = 1e5;

/// The sines and cosines a function takes from the kernel: those of the entries
/// `lo .. lo + len` of one input vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrigKernel {
    /// The input vector, e.g. q.
    pub signal: SignalKind,
    /// Its first entry the kernel computes.
    pub lo: usize,
    /// How many entries, from `lo`.
    pub len: usize,
}

impl TrigKernel {
    /// `(sin or cos, entry − lo)` when `op` (of `p`) is a sine or cosine this kernel computes.
    pub fn entry(&self, p: &Program, op: &Op) -> Option<(Func, usize)> {
        let (f, kind, i) = trig_of_input(&p.ops, op)?;
        (kind == self.signal).then_some((f, i - self.lo))
    }
}

/// `(sin or cos, vector, entry)` when `op` is the sine or cosine of an input entry.
fn trig_of_input(ops: &[Op], op: &Op) -> Option<(Func, SignalKind, usize)> {
    let Op::Call(f @ (Func::Sin | Func::Cos), args) = op else {
        return None;
    };
    let [a] = args[..] else { return None };
    match &ops[a.0 as usize] {
        Op::Input(x) => Some((*f, x.kind, x.index as usize)),
        _ => None,
    }
}

/// Which input vector's sines and cosines a function with these ops and counts takes from
/// the kernel, if any: at least two distinct entries of one vector (the one with most; the
/// first by name on a tie), and trigonometry at least [`TRIG_KERNEL_SHARE`] percent of the
/// cost. (Double precision only: the emitters of `float` code use libm.)
pub(super) fn choose(ops: &[Op], counts: &OpCounts) -> Option<TrigKernel> {
    use std::collections::{BTreeMap, BTreeSet};
    if 100 * TRIG_COST * counts.trig < TRIG_KERNEL_SHARE * counts.cost() {
        return None;
    }
    let mut entries: BTreeMap<&'static str, (SignalKind, BTreeSet<usize>)> = BTreeMap::new();
    for (_, kind, i) in ops.iter().filter_map(|op| trig_of_input(ops, op)) {
        let e = entries
            .entry(super::signal_name(kind))
            .or_insert((kind, BTreeSet::new()));
        e.1.insert(i);
    }
    // The most entries; on a tie the first by name (max_by_key keeps the last maximum).
    let (_, (signal, set)) = entries
        .into_iter()
        .rev()
        .max_by_key(|(_, (_, set))| set.len())?;
    let (lo, hi) = (*set.first()?, *set.last()?);
    (set.len() >= 2).then_some(TrigKernel {
        signal,
        lo,
        len: hi - lo + 1,
    })
}

/// 2/π.
pub const TWO_OVER_PI: f64 = 0.636619772367581382433;
/// 1.5 · 2⁵²: adding and subtracting it rounds to the nearest integer.
pub const ROUNDING: f64 = 6755399441055744.0;
/// π/2 in four parts, each with enough trailing zeros that k times it is exact for |k| ≤ 2¹⁷.
pub const PIO2: [f64; 4] = [
    1.57079632673412561417,
    6.07710050630396597660e-11,
    2.02226624871116645580e-21,
    8.47842766036889956997e-32,
];
/// sin r ≈ r + r z (S₁ + z (S₂ + … )), z = r² (fdlibm's __kernel_sin).
pub const SIN: [f64; 6] = [
    -1.66666666666666324348e-01,
    8.33333333332248946124e-03,
    -1.98412698298579493134e-04,
    2.75573137070700676789e-06,
    -2.50507602534068634195e-08,
    1.58969099521155010221e-10,
];
/// cos r ≈ w + ((1 − w) − z/2 + z² (C₁ + z (C₂ + … ))), w = 1 − z/2 (fdlibm's __kernel_cos).
pub const COS: [f64; 6] = [
    4.16666666666666019037e-02,
    -1.38888888888741095749e-03,
    2.48015872894767294178e-05,
    -2.75573143513906633035e-07,
    2.08757232129817482790e-09,
    -1.13596475577881948265e-11,
];

/// The sign bit of an f64.
const SIGN: u64 = 1 << 63;

/// The kernel's arithmetic for |a| ≤ [`KERNEL_RANGE`] (0 for any other argument, which the
/// callers replace by libm's): (sin a, cos a). Branch-free, in integer and float operations
/// that vectorise: the quadrant is the low bits of `a·2/π + 1.5·2⁵²` (whose unit in the last
/// place is 1, so its mantissa holds k in two's complement), the quadrant's swap and signs are
/// bit masks, copysign is the sign bit. The values are those of the C header's ternaries.
#[inline(always)]
fn reduced(a: f64) -> (f64, f64) {
    let y = a * TWO_OVER_PI + ROUNDING;
    let k = y - ROUNDING;
    let quadrant = y.to_bits();
    let r = (((a - k * PIO2[0]) - k * PIO2[1]) - k * PIO2[2]) - k * PIO2[3];
    let z = r * r;
    let p = SIN[0] + z * (SIN[1] + z * (SIN[2] + z * (SIN[3] + z * (SIN[4] + z * SIN[5]))));
    // copysign: sin(−0) is −0 (r + r z p would round −0 + +0 to +0).
    let sine = ((r + r * z * p).to_bits() & !SIGN) | (r.to_bits() & SIGN);
    let h = 0.5 * z;
    let w = 1.0 - h;
    let c = COS[0] + z * (COS[1] + z * (COS[2] + z * (COS[3] + z * (COS[4] + z * COS[5]))));
    let cosine = (w + (((1.0 - w) - h) + z * z * c)).to_bits();
    // Odd quadrants swap sine and cosine; quadrants 2 and 3 negate the sine, 1 and 2 the cosine.
    let odd = 0u64.wrapping_sub(quadrant & 1);
    let sa = (cosine & odd) | (sine & !odd);
    let ca = (sine & odd) | (cosine & !odd);
    (
        f64::from_bits(sa ^ ((quadrant & 2) << 62)),
        f64::from_bits(ca ^ ((quadrant.wrapping_add(1) & 2) << 62)),
    )
}

/// (sin x, cos x) as the kernel computes them.
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= KERNEL_RANGE {
        reduced(x)
    } else {
        (x.sin(), x.cos())
    }
}

/// [`sin_cos`] of every lane: the same bits, in a loop the compiler can vectorise.
pub fn sin_cos_lanes<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let (mut s, mut c) = ([0.0; N], [0.0; N]);
    let mut large = false;
    for i in 0..N {
        let small = x[i].abs() <= KERNEL_RANGE;
        (s[i], c[i]) = reduced(if small { x[i] } else { 0.0 });
        large |= !small;
    }
    if large {
        for i in 0..N {
            if !(x[i].abs() <= KERNEL_RANGE) {
                (s[i], c[i]) = (x[i].sin(), x[i].cos());
            }
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against libm (the C kernel's own sweep is in tests/tests/it/c_trig.rs, where the C
    /// and this kernel are also compared bit for bit): within 2 ulp, signs of zero kept.
    #[test]
    fn within_two_ulp_of_libm_and_lanes_agree() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let mut x = -1e5;
        let mut worst = 0;
        let mut lane = [0.0; 8];
        let mut k = 0;
        while x <= 1e5 {
            let (s, c) = sin_cos(x);
            if s != 0.0 && x.sin() != 0.0 && s.signum() == x.sin().signum() {
                worst = worst.max(ulps(s, x.sin()));
            }
            assert!(
                (s - x.sin()).abs() <= 4.0 * f64::EPSILON
                    && (c - x.cos()).abs() <= 4.0 * f64::EPSILON,
                "{x}"
            );
            lane[k % 8] = x;
            k += 1;
            if k % 8 == 0 {
                let (ls, lc) = sin_cos_lanes(&lane);
                for i in 0..8 {
                    assert_eq!((ls[i].to_bits(), lc[i].to_bits()), {
                        let (s, c) = sin_cos(lane[i]);
                        (s.to_bits(), c.to_bits())
                    });
                }
            }
            x += 0.987654321;
        }
        assert!(worst <= 2, "{worst} ulp");
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        let (s, c) = sin_cos_lanes(&[f64::NAN, f64::INFINITY, 1e6, -1e300]);
        assert!(s[0].is_nan() && s[1].is_nan() && c[0].is_nan() && c[1].is_nan());
        assert_eq!(
            (s[2], c[2], s[3], c[3]),
            (
                1e6f64.sin(),
                1e6f64.cos(),
                (-1e300f64).sin(),
                (-1e300f64).cos()
            )
        );
    }
}
