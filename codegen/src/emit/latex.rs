//! LaTeX rendering of derived expressions, for reports: θᵢ for joint angles, θ̇ᵢ for
//! velocities, coefficients to six significant digits (the report is for reading; the
//! emitted code keeps full precision). The LaTeX [`Notation`] of expr's one infix printer.

use std::fmt::Write as _;

use crate::expr::{
    ExprId, ExprPool, Func, Node, Notation, Precedence, Printer, SignalKind, Symbol,
};
use crate::text::number::{number, Target};

/// LaTeX math: `\theta_{1}`, `\sin^{2}(\theta_{1})`, `\frac{a}{b}`, `\left( … \right)`.
struct Latex;

/// The LaTeX of an expression (math mode, no delimiters).
pub fn expression(pool: &ExprPool, e: ExprId) -> String {
    Printer::new(pool, Latex).print(e)
}

impl Notation for Latex {
    fn number(&self, v: f64) -> String {
        number(v, Target::Latex)
    }

    fn symbol(&self, s: Symbol) -> String {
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

    fn function(&self, f: Func) -> &'static str {
        match f {
            Func::Sin => "\\sin",
            Func::Cos => "\\cos",
            Func::Sqrt => "\\sqrt",
            Func::Atan2 => "\\operatorname{atan2}",
            Func::Acos => "\\arccos",
            Func::Tanh => "\\tanh",
        }
    }

    fn group(&self) -> (&'static str, &'static str) {
        ("\\left(", "\\right)")
    }

    /// `\sqrt{x}`, else `\arccos\left(x\right)`.
    fn arguments(&self, f: Func) -> (&'static str, &'static str) {
        if f == Func::Sqrt {
            ("{", "}")
        } else {
            self.group()
        }
    }

    fn coefficient(&self) -> &'static str {
        "\\,"
    }

    /// `a \, b` or `\frac{a \, b}{c^{2}}`; a power of a sine or cosine as `\cos^{2}(θ)`
    /// rather than `(\cos θ)^2`. A product never needs grouping in LaTeX.
    fn product(
        &self,
        printer: &Printer<'_, Self>,
        out: &mut String,
        factors: &[(ExprId, i32)],
        _: Precedence,
    ) {
        let join = |factors: &mut dyn Iterator<Item = (ExprId, i32)>| {
            let mut text = String::new();
            for (k, (b, e)) in factors.enumerate() {
                if k > 0 {
                    text.push_str(" \\, ");
                }
                self.power(printer, &mut text, b, e);
            }
            text
        };
        let numerator = join(&mut factors.iter().filter(|f| f.1 > 0).copied());
        let mut negative = factors.iter().filter(|f| f.1 < 0).map(|&(b, e)| (b, -e));
        if factors.iter().all(|f| f.1 > 0) {
            out.push_str(&numerator);
        } else {
            let denominator = join(&mut negative);
            let numerator = if numerator.is_empty() {
                "1".to_string()
            } else {
                numerator
            };
            let _ = write!(out, "\\frac{{{numerator}}}{{{denominator}}}");
        }
    }
}

impl Latex {
    /// `base^{exp}`, with a sine's or cosine's exponent on its name.
    fn power(&self, printer: &Printer<'_, Self>, out: &mut String, base: ExprId, exp: i32) {
        let trig = match printer.pool().node(base) {
            Node::Sin(a) => Some((Func::Sin, *a)),
            Node::Cos(a) => Some((Func::Cos, *a)),
            _ => None,
        };
        match trig {
            Some((f, a)) if exp != 1 => {
                let _ = write!(out, "{}^{{{exp}}}({})", self.function(f), printer.angle(a));
            }
            _ => {
                printer.write(out, base, Precedence::Base);
                if exp != 1 {
                    let _ = write!(out, "^{{{exp}}}");
                }
            }
        }
    }
}
