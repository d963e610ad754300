//! The `sincos` kernel of double-precision C headers against the C library's `sin` and `cos`
//! (glibc's, within 1 ulp of the exact values): the independent truth here.
//!
//! A driver includes planar2's header and runs `planar2_sincos` on 8-lane batches of
//! arguments: uniform in ±3.5, ±50 and ±1e5, tiny ones, the doubles next to k·π/2 for
//! k < 63 662 (where the reduction cancels most), subnormals, and the special values ±0, ±inf,
//! NaN and |x| > 1e5 (which go to libm). It prints the largest error in ulp of libm's result,
//! how many results differ from libm's at all, the special values' results, and how many
//! lanes changed when another lane of their batch went beyond 1e5 (none may).
//!
//! Compiled four ways: `-std=c99 -O0 -ffp-contract=off` (scalar, no FMA), `-std=c99 -O3`
//! (gcc 12 vectorises the loop only for targets with AVX-512, for its double → 64-bit integer
//! conversions: scalar here), clang `-std=c99 -O3` (vectorised for any x86-64 target; the test
//! checks clang's remark) and `-O3 -ffast-math` (the kernel must take libm's path there: fast
//! math would fold its rounding constant away).

use std::collections::BTreeMap;
use std::process::Command;

use arm_codegen::emit::c::{self, COptions};
use arm_codegen::emit::Precision;
use arm_tests::load_model;

const DRIVER: &str = r#"#include <stdio.h>
#include <stdint.h>
#include <string.h>
#include "planar2.h"

static uint64_t state = 0x9E3779B97F4A7C15ull;
static double uniform(void) { /* xorshift64, in [0, 1) */
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return (double)(state >> 11) / 9007199254740992.0;
}

/* |got - want| in units of the last place of want (the spacing above |want|). */
static double ulps(double got, double want) {
    double unit;
    if (isnan(want) || isnan(got)) return isnan(want) && isnan(got) ? 0.0 : 1e300;
    if (got == want) return 0.0;
    unit = nextafter(fabs(want), INFINITY) - fabs(want);
    return fabs(got - want) / unit;
}

/* The batch size, not a constant to the compiler: the kernel stays a loop (a constant 8
   lets a compiler unroll it and vectorise, or not, the unrolled copy instead). */
static volatile int lanes = 8;

static double worst = 0.0, worst_at = 0.0;
static long samples = 0, differing = 0;
static uint64_t digest = 14695981039346656037ull; /* FNV-1a over the results' bits */

static void fold(double v) {
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    digest = (digest ^ bits) * 1099511628211ull;
}

static void batch(const double x[8]) {
    double s[8], c[8];
    int i;
    planar2_sincos(x, lanes, s, c);
    for (i = 0; i < 8; ++i) {
        const double es = ulps(s[i], sin(x[i])), ec = ulps(c[i], cos(x[i]));
        const double e = es > ec ? es : ec;
        if (e > worst) {
            worst = e;
            worst_at = x[i];
        }
        differing += e > 0.0;
        samples += 1;
        fold(s[i]);
        fold(c[i]);
    }
}

int main(void) {
    long b;
    int i;
    double x[8], s[8], c[8];
    const double special[8] = {0.0, -0.0, INFINITY, -INFINITY, NAN, 100000.00000000001, -3e5, 1e300};
    for (b = 0; b < 400000; ++b) {
        const int kind = (int)(b % 6);
        for (i = 0; i < 8; ++i) {
            const double u = 2.0 * uniform() - 1.0;
            double v;
            if (kind == 0) v = 3.5 * u;
            else if (kind == 1) v = 50.0 * u;
            else if (kind == 2) v = 1e5 * u;
            else if (kind == 3) v = 1e-8 * u;
            else if (kind == 4) v = 1e-310 * u;
            else {
                const long k = (long)(63662.0 * uniform());
                v = nextafter((double)k * 1.5707963267948966, u > 0.0 ? INFINITY : -INFINITY);
            }
            x[i] = v;
        }
        batch(x);
    }
    printf("samples %ld\nworst_ulp %.3f\nworst_at %.17g\ndiffering %ld\ndigest %llu\n", samples,
           worst, worst_at, differing, (unsigned long long)digest);
    /* A lane beyond 1e5 goes to libm alone: the other lanes keep their results. */
    {
        long coupled = 0;
        double s2[8], c2[8];
        for (b = 0; b < 1000; ++b) {
            for (i = 0; i < 8; ++i) x[i] = 6.0 * uniform() - 3.0;
            planar2_sincos(x, 8, s, c);
            x[3] = 3e5;
            planar2_sincos(x, 8, s2, c2);
            for (i = 0; i < 8; ++i) {
                coupled += i != 3 && (s[i] != s2[i] || c[i] != c2[i]);
            }
        }
        printf("coupled %ld\n", coupled);
    }
    planar2_sincos(special, 8, s, c);
    for (i = 0; i < 8; ++i) {
        printf("special %d %a %a %a %a\n", i, s[i], c[i], sin(special[i]), cos(special[i]));
    }
    return 0;
}
"#;

/// Compiles the driver with `flags` and returns its `key value` lines and the special values'
/// lines (index → [sin, cos, libm sin, libm cos] as printed by `%a`).
fn run(
    cc: &str,
    flags: &[&str],
    tag: &str,
) -> (BTreeMap<String, String>, Vec<[String; 4]>, String) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("c_trig_{tag}"));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let analysis = arm_codegen::analyze(load_model("planar2"));
    let header = c::emit(
        &analysis,
        &COptions {
            precision: Precision::F64,
        },
    )
    .unwrap();
    assert!(
        header.contains("static inline void planar2_sincos("),
        "planar2's double header has the kernel"
    );
    std::fs::write(dir.join("planar2.h"), header).unwrap();
    std::fs::write(dir.join("driver.c"), DRIVER).unwrap();
    let exe = dir.join("driver");
    let out = Command::new(cc)
        .args(flags)
        .args(["-Wall", "-Wextra", "-Werror"])
        .arg("-I")
        .arg(&dir)
        .arg(dir.join("driver.c"))
        .arg("-o")
        .arg(&exe)
        .arg("-lm")
        .output()
        .expect("run the C compiler");
    let remarks = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{flags:?}: {remarks}");
    let out = Command::new(&exe).output().expect("run the driver");
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut keys = BTreeMap::new();
    let mut special = Vec::new();
    for line in text.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words[..] {
            ["special", _, s, c, ls, lc] => {
                special.push([s, c, ls, lc].map(str::to_string));
            }
            [key, value] => {
                keys.insert(key.to_string(), value.to_string());
            }
            _ => panic!("unexpected driver line {line:?}"),
        }
    }
    assert_eq!(keys["samples"], "3200000");
    (keys, special, remarks)
}

/// The accuracy, the kernel's own arithmetic, the special values and the lanes' independence.
fn check_kernel(keys: &BTreeMap<String, String>, special: &[[String; 4]], what: &str) {
    let worst = number(keys, "worst_ulp");
    assert!(
        worst <= 2.0,
        "{what}: {worst} ulp from libm at x = {}",
        keys["worst_at"]
    );
    // The kernel's own arithmetic ran (a kernel that fell back to libm everywhere would
    // pass the bound trivially): a polynomial that is not libm's differs somewhere.
    assert!(
        number(keys, "differing") > 1000.0,
        "{what}: the results are libm's: {keys:?}"
    );
    check_special(special, what);
    assert_eq!(
        keys["coupled"], "0",
        "{what}: a large lane changed the others"
    );
}

fn number(keys: &BTreeMap<String, String>, key: &str) -> f64 {
    keys[key].parse().unwrap()
}

/// The special values: ±0 keep their sign in sin and give cos 1; inf and NaN give NaN;
/// beyond 1e5 the results are libm's, bit for bit.
fn check_special(special: &[[String; 4]], flags: &str) {
    assert_eq!(special.len(), 8);
    assert_eq!(
        special[0][..2],
        ["0x0p+0", "0x1p+0"],
        "{flags}: sin, cos of +0"
    );
    assert_eq!(
        special[1][..2],
        ["-0x0p+0", "0x1p+0"],
        "{flags}: sin, cos of -0"
    );
    for (i, row) in special.iter().enumerate().skip(2) {
        if i <= 4 {
            for v in &row[..2] {
                assert!(
                    v.contains("nan"),
                    "{flags}: special value {i} gives {v}, not NaN"
                );
            }
        } else {
            assert_eq!(
                row[..2],
                row[2..],
                "{flags}: special value {i} is not libm's"
            );
        }
    }
}

/// The driver's arguments and FNV-1a digest of the results, with armgen's own kernel
/// (`arm_codegen::program::trig`, which the interpreter runs and the emitted Rust prints).
fn rust_digest() -> u64 {
    use arm_codegen::program::trig::sin_cos;
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / 9007199254740992.0
    };
    let mut digest: u64 = 14695981039346656037;
    let mut fold = |v: f64| digest = (digest ^ v.to_bits()).wrapping_mul(1099511628211);
    for b in 0..400_000u32 {
        for _ in 0..8 {
            let u = 2.0 * uniform() - 1.0;
            let v = match b % 6 {
                0 => 3.5 * u,
                1 => 50.0 * u,
                2 => 1e5 * u,
                3 => 1e-8 * u,
                4 => 1e-310 * u,
                _ => {
                    let k = (63662.0 * uniform()) as i64 as f64 * std::f64::consts::FRAC_PI_2;
                    // nextafter(k, ±inf)
                    let up = u > 0.0;
                    if k == 0.0 {
                        if up {
                            f64::from_bits(1)
                        } else {
                            -f64::from_bits(1)
                        }
                    } else if (k > 0.0) == up {
                        f64::from_bits(k.to_bits() + 1)
                    } else {
                        f64::from_bits(k.to_bits() - 1)
                    }
                }
            };
            let (s, c) = sin_cos(v);
            fold(s);
            fold(c);
        }
    }
    digest
}

/// Against libm, and the scalar builds against armgen's Rust kernel bit for bit: the same
/// arithmetic, operation for operation, over all 3.2 M arguments (the interpreter = emitted
/// C then holds for every function that takes its sines and cosines from the kernel).
#[test]
fn the_kernel_is_within_two_ulp_of_libm() {
    let rust = rust_digest().to_string();
    for (flags, tag) in [
        (&["-std=c99", "-O0", "-ffp-contract=off"][..], "scalar"),
        (&["-std=c99", "-O3"][..], "optimised"),
    ] {
        let (keys, special, _) = run(env!("ARMTEST_CC"), flags, tag);
        check_kernel(&keys, &special, tag);
        assert_eq!(
            keys["digest"], rust,
            "{tag}: the C kernel's bits are not the Rust's"
        );
    }
}

#[test]
#[cfg_attr(not(has_clang), ignore = "needs clang (see README, Run the tests)")]
fn the_vectorised_kernel_is_within_two_ulp_of_libm() {
    let (keys, special, remarks) = run(
        "clang",
        &["-std=c99", "-O3", "-Rpass=loop-vectorize"],
        "clang_vectorised",
    );
    assert!(
        remarks
            .lines()
            .any(|l| l.contains("planar2.h") && l.contains("vectorized loop")),
        "clang did not vectorise the kernel's loop:\n{remarks}"
    );
    check_kernel(&keys, &special, "clang -O3, vectorised");
}

#[test]
fn under_fast_math_the_kernel_is_libm() {
    let (keys, special, _) = run(env!("ARMTEST_CC"), &["-O3", "-ffast-math"], "fast_math");
    // Under -ffast-math, `(a·2/π + 1.5·2⁵²) − 1.5·2⁵²` may fold to a·2/π, and the reduction
    // would go wrong by up to π/4; libm's path (which gcc may vectorise with glibc's libmvec,
    // within 4 ulp) keeps every result close.
    let worst = number(&keys, "worst_ulp");
    assert!(worst <= 4.0, "-ffast-math: {worst} ulp from libm: {keys:?}");
    assert_eq!(special[0][..2], ["0x0p+0", "0x1p+0"]);
}
