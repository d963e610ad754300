//! Numbers in generated and printed text: the one formatter, with each target's rules.
//!
//! A leaf module (it imports nothing from the crate), so that model (RON), expr (plain text)
//! and emit (C, Rust, LaTeX) print numbers through the same function. Exact targets print
//! the shortest text that reads back to the same value in the target's type; only LaTeX,
//! which is for reading, rounds.

/// Where a number is printed, and so by which rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Target {
    /// Text for people and listings (`armgen derive`, program listings): Rust's shortest
    /// round-trip form without an exponent, `.0` on an integer (`2.0`, `-0.5`, `inf`, `NaN`).
    Plain,
    /// LaTeX for the report: six significant digits without trailing zeros, and
    /// `m \times 10^{e}` outside [1e-3, 1e5).
    Latex,
    /// A C literal of `double`, or of `float` with an `f` suffix: the type's shortest
    /// round-trip form (an exponent where shorter, `.0` on an integer), a negative value in
    /// parentheses so that it can follow any operator.
    C {
        /// The literal is a `float` (the value is rounded to f32 first).
        float: bool,
    },
    /// An unsuffixed Rust float literal of f64 or, with `float`, of f32: the shortest
    /// round-trip form without an exponent, `.0` on an integer (what
    /// `proc_macro2::Literal::f64_unsuffixed` prints).
    Rust {
        /// The literal is an `f32` (the value is rounded to f32 first).
        float: bool,
    },
    /// RON: Rust's `{:?}`, the shortest round-trip form, which `ron` reads back exactly.
    Ron,
}

/// `v` as `target` prints it.
pub(crate) fn number(v: f64, target: Target) -> String {
    match target {
        Target::Plain => with_point(format!("{v}"), &['.', 'e', 'i', 'N']),
        Target::Latex => latex(v),
        Target::C { float } => {
            let s = if float {
                format!("{:?}", v as f32)
            } else {
                format!("{v:?}")
            };
            let s = with_point(s, &['.', 'e']);
            let s = if float { format!("{s}f") } else { s };
            if v < 0.0 {
                format!("({s})")
            } else {
                s
            }
        }
        Target::Rust { float } => {
            let s = if float {
                format!("{}", v as f32)
            } else {
                format!("{v}")
            };
            with_point(s, &['.'])
        }
        Target::Ron => format!("{v:?}"),
    }
}

/// `s` with `.0` appended unless it has one of `marks` (a point, an exponent, `inf`, `NaN`).
fn with_point(s: String, marks: &[char]) -> String {
    if s.contains(marks) {
        s
    } else {
        format!("{s}.0")
    }
}

/// Six significant digits without trailing zeros; a power of ten outside [1e-3, 1e5).
fn latex(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let exp = v.abs().log10().floor() as i32;
    if (-3..5).contains(&exp) {
        let decimals = (5 - exp).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let mantissa = v / 10f64.powi(exp);
        let m = format!("{mantissa:.5}");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m} \\times 10^{{{exp}}}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOUBLE_C: Target = Target::C { float: false };
    const FLOAT_C: Target = Target::C { float: true };
    const DOUBLE_RUST: Target = Target::Rust { float: false };
    const FLOAT_RUST: Target = Target::Rust { float: true };

    /// Values with every shape of text: integers, fractions, tiny and huge, signed zeros.
    const VALUES: [f64; 12] = [
        0.0,
        -0.0,
        1.0,
        -2.0,
        0.1,
        -9.81,
        1.0 / 3.0,
        std::f64::consts::PI,
        1e-7,
        -2.5e-12,
        1e300,
        123456789.125,
    ];

    #[test]
    fn exact_targets_read_back_to_the_same_value() {
        for v in VALUES {
            for target in [Target::Plain, DOUBLE_RUST, Target::Ron] {
                let back: f64 = number(v, target).parse().unwrap();
                assert_eq!(back.to_bits(), v.to_bits(), "{target:?} {v:?}");
            }
            let c = number(v, DOUBLE_C);
            let back: f64 = c
                .trim_start_matches('(')
                .trim_end_matches(')')
                .parse()
                .unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "C {c}");
            let f = v as f32;
            if !f.is_finite() {
                continue; // the emitters refuse it (`EmitError::Unrepresentable`)
            }
            let c = number(v, FLOAT_C);
            let back: f32 = c
                .trim_start_matches('(')
                .trim_end_matches(')')
                .trim_end_matches('f')
                .parse()
                .unwrap();
            assert_eq!(back.to_bits(), f.to_bits(), "float C {c}");
            let back: f32 = number(v, FLOAT_RUST).parse().unwrap();
            assert_eq!(back.to_bits(), f.to_bits(), "f32 Rust {v:?}");
        }
    }

    #[test]
    fn plain_text_marks_a_float() {
        assert_eq!(number(2.0, Target::Plain), "2.0");
        assert_eq!(number(-0.5, Target::Plain), "-0.5");
        assert_eq!(number(-0.0, Target::Plain), "-0.0");
        assert_eq!(number(1e-7, Target::Plain), "0.0000001");
        assert_eq!(number(f64::INFINITY, Target::Plain), "inf");
        assert_eq!(number(f64::NAN, Target::Plain), "NaN");
    }

    #[test]
    fn c_literals_have_the_types_suffix_and_parenthesised_negatives() {
        assert_eq!(number(2.0, DOUBLE_C), "2.0");
        assert_eq!(number(2.0, FLOAT_C), "2.0f");
        assert_eq!(number(-9.81, DOUBLE_C), "(-9.81)");
        assert_eq!(number(-9.81, FLOAT_C), "(-9.81f)");
        assert_eq!(number(0.1, FLOAT_C), "0.1f");
        assert_eq!(number(1e-7, DOUBLE_C), "1e-7");
        assert_eq!(number(1e300, DOUBLE_C), "1e300");
        assert_eq!(number(3.0e38, FLOAT_C), "3e38f");
        // -0.0 is not below zero: no parentheses, and its sign is kept.
        assert_eq!(number(-0.0, DOUBLE_C), "-0.0");
        // A value that rounds to a negative zero in float keeps the parentheses.
        assert_eq!(number(-1e-50, FLOAT_C), "(-0.0f)");
    }

    #[test]
    fn rust_literals_have_no_exponent() {
        assert_eq!(number(2.0, DOUBLE_RUST), "2.0");
        assert_eq!(number(1e-7, DOUBLE_RUST), "0.0000001");
        assert_eq!(number(1e21, DOUBLE_RUST), "1000000000000000000000.0");
        assert_eq!(number(0.1, FLOAT_RUST), "0.1");
        assert_eq!(number(-0.0, DOUBLE_RUST), "-0.0");
        for v in VALUES.map(f64::abs) {
            let text = number(v, DOUBLE_RUST);
            assert_eq!(text, proc_macro2::Literal::f64_unsuffixed(v).to_string());
            if !(v as f32).is_finite() {
                continue;
            }
            let text = number(v, FLOAT_RUST);
            assert_eq!(
                text,
                proc_macro2::Literal::f32_unsuffixed(v as f32).to_string()
            );
        }
    }

    #[test]
    fn ron_is_the_debug_form() {
        assert_eq!(number(2.0, Target::Ron), "2.0");
        assert_eq!(number(-0.0, Target::Ron), "-0.0");
        assert_eq!(number(1e-7, Target::Ron), "1e-7");
        assert_eq!(number(0.3, Target::Ron), "0.3");
    }

    #[test]
    fn latex_rounds_to_six_digits() {
        assert_eq!(number(0.0, Target::Latex), "0");
        assert_eq!(number(-0.0, Target::Latex), "0");
        assert_eq!(number(9.81, Target::Latex), "9.81");
        assert_eq!(number(1.0 / 3.0, Target::Latex), "0.333333");
        assert_eq!(number(-2.0, Target::Latex), "-2");
        assert_eq!(number(12345.6789, Target::Latex), "12345.7");
        assert_eq!(number(123456.789, Target::Latex), "1.23457 \\times 10^{5}");
        assert_eq!(number(1234.56789, Target::Latex), "1234.57");
        assert_eq!(number(2.5e-7, Target::Latex), "2.5 \\times 10^{-7}");
    }
}
