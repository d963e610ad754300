//! LaTeX rendering of derived expressions, for reports: θᵢ for joint angles, θ̇ᵢ for
//! velocities, coefficients to six significant digits (the report is for reading; the
//! emitted code keeps full precision).

use std::fmt::Write as _;

use crate::expr::{Angle, ExprId, ExprPool, Func, Node, SignalKind, Symbol};

fn symbol(s: Symbol) -> String {
    let i = s.index + 1;
    match s.kind {
        SignalKind::Q => format!("\\theta_{{{i}}}"),
        SignalKind::Qd => format!("\\dot\\theta_{{{i}}}"),
        SignalKind::Qdd => format!("\\ddot\\theta_{{{i}}}"),
        SignalKind::Tau => format!("\\tau_{{{i}}}"),
        SignalKind::Point => ["x", "y", "z"]
            .get(s.index as usize)
            .map_or(format!("p_{{{i}}}"), |n| n.to_string()),
        SignalKind::State => format!("x_{{{i}}}"),
        SignalKind::Reference => format!("x^{{ref}}_{{{i}}}"),
        SignalKind::Feedforward => format!("g^{{ref}}_{{{i}}}"),
    }
}

fn angle(a: Angle) -> String {
    a.joints()
        .map(|k| symbol(Symbol::q(k)))
        .collect::<Vec<_>>()
        .join(" + ")
}

/// A number with six significant digits, without trailing zeros, in LaTeX.
pub fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let exp = v.abs().log10().floor() as i32;
    if (-3..5).contains(&exp) {
        let decimals = (5 - exp).max(0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        s
    } else {
        let mantissa = v / 10f64.powi(exp);
        let m = format!("{mantissa:.5}");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m} \\times 10^{{{exp}}}")
    }
}

/// The LaTeX of an expression (math mode, no delimiters).
pub fn expression(pool: &ExprPool, e: ExprId) -> String {
    let mut out = String::new();
    write(pool, &mut out, e, 0);
    out
}

fn write(pool: &ExprPool, out: &mut String, e: ExprId, precedence: u8) {
    match pool.node(e) {
        Node::Const(v) => {
            let v = v.get();
            if v < 0.0 && precedence > 0 {
                let _ = write!(out, "\\left({}\\right)", number(v));
            } else {
                out.push_str(&number(v));
            }
        }
        Node::Symbol(s) => out.push_str(&symbol(*s)),
        Node::Sin(a) => {
            let _ = write!(out, "\\sin({})", angle(*a));
        }
        Node::Cos(a) => {
            let _ = write!(out, "\\cos({})", angle(*a));
        }
        Node::Share(x) => write(pool, out, *x, precedence),
        Node::Call(f, args) => {
            let name = match f {
                Func::Sin => "\\sin",
                Func::Cos => "\\cos",
                Func::Sqrt => "\\sqrt",
                Func::Atan2 => "\\operatorname{atan2}",
                Func::Acos => "\\arccos",
            };
            if *f == Func::Sqrt {
                out.push_str("\\sqrt{");
                write(pool, out, args[0], 0);
                out.push('}');
                return;
            }
            out.push_str(name);
            out.push_str("\\left(");
            for (k, &a) in args.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                write(pool, out, a, 0);
            }
            out.push_str("\\right)");
        }
        Node::Sum { terms, constant } => {
            if precedence > 0 {
                out.push_str("\\left(");
            }
            let mut first = true;
            for &(c, t) in terms.iter() {
                let c = c.get();
                if first {
                    if c < 0.0 {
                        out.push('-');
                    }
                } else {
                    out.push_str(if c < 0.0 { " - " } else { " + " });
                }
                first = false;
                if c.abs() != 1.0 {
                    out.push_str(&number(c.abs()));
                    out.push_str("\\,");
                }
                write(pool, out, t, 1);
            }
            let k = constant.get();
            if k != 0.0 {
                let _ = write!(
                    out,
                    " {} {}",
                    if k < 0.0 { "-" } else { "+" },
                    number(k.abs())
                );
            }
            if precedence > 0 {
                out.push_str("\\right)");
            }
        }
        Node::Product(factors) => {
            let num: Vec<(ExprId, i32)> = factors.iter().filter(|f| f.1 > 0).copied().collect();
            let den: Vec<(ExprId, i32)> = factors
                .iter()
                .filter(|f| f.1 < 0)
                .map(|&(b, e)| (b, -e))
                .collect();
            let power = |out: &mut String, b: ExprId, e: i32| {
                let base_is_trig = matches!(pool.node(b), Node::Sin(_) | Node::Cos(_));
                if e != 1 && base_is_trig {
                    // \cos^{2}(θ) rather than (\cos θ)^2
                    let (name, a) = match pool.node(b) {
                        Node::Sin(a) => ("\\sin", *a),
                        Node::Cos(a) => ("\\cos", *a),
                        _ => unreachable!(),
                    };
                    let _ = write!(out, "{name}^{{{e}}}({})", angle(a));
                } else {
                    write(pool, out, b, 2);
                    if e != 1 {
                        let _ = write!(out, "^{{{e}}}");
                    }
                }
            };
            let mut body = String::new();
            for (k, &(b, e)) in num.iter().enumerate() {
                if k > 0 {
                    body.push_str(" \\, ");
                }
                power(&mut body, b, e);
            }
            if den.is_empty() {
                out.push_str(&body);
            } else {
                let mut d = String::new();
                for (k, &(b, e)) in den.iter().enumerate() {
                    if k > 0 {
                        d.push_str(" \\, ");
                    }
                    power(&mut d, b, e);
                }
                let _ = write!(
                    out,
                    "\\frac{{{}}}{{{d}}}",
                    if body.is_empty() { "1".into() } else { body }
                );
            }
        }
    }
}
