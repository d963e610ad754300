//! A readable infix printer (plain text, for `armgen derive` and for test failures).

use std::fmt::Write;

use super::{Angle, ExprId, ExprPool, Node, SignalKind, Symbol};

/// How printers name free variables. Indices shown to people count from 1, as in the
/// robotics literature (θ1, θ2, θ3).
#[derive(Clone, Copy, Debug, Default)]
pub struct Names;

impl Names {
    /// The printed name of a symbol: `q1`, `qd1`, `qdd1`, `tau1`, `x`/`y`/`z`.
    pub fn symbol(self, s: Symbol) -> String {
        let i = s.index as usize + 1;
        match s.kind {
            SignalKind::Q => format!("q{i}"),
            SignalKind::Qd => format!("qd{i}"),
            SignalKind::Qdd => format!("qdd{i}"),
            SignalKind::Tau => format!("tau{i}"),
            SignalKind::Point => ["x", "y", "z"]
                .get(s.index as usize)
                .map_or(format!("p{i}"), |n| n.to_string()),
            SignalKind::State => format!("x{i}"),
            SignalKind::Reference => format!("x_ref{i}"),
            SignalKind::Feedforward => format!("g_ref{i}"),
        }
    }
}

/// Formats a number so that it reads back to the same f64 (Rust's shortest round-trip form).
pub(crate) fn number(v: f64) -> String {
    let s = format!("{v}");
    if s.contains(['.', 'e', 'i', 'N']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// `q2 + q3` for an angle sum.
pub(crate) fn angle_text(a: Angle) -> String {
    a.joints()
        .map(|k| Names.symbol(Symbol::q(k)))
        .collect::<Vec<_>>()
        .join(" + ")
}

impl ExprPool {
    /// How many nodes the printed formulas of `roots` would have in all (a DAG prints as a
    /// tree, so a recursive derivation's text can be exponentially larger than its pool);
    /// saturates at `usize::MAX`.
    pub fn printed_size(&self, roots: &[ExprId]) -> usize {
        let order = self.reachable(roots);
        let mut size = vec![0usize; self.len()];
        for id in order {
            let mut s = 1usize;
            self.for_each_child(id, |c| s = s.saturating_add(size[c.index()]));
            size[id.index()] = s;
        }
        roots
            .iter()
            .fold(0usize, |acc, r| acc.saturating_add(size[r.index()]))
    }

    /// Prints an expression in infix form, e.g. `0.5*qd1^2 + 9.81*sin(q1)`.
    pub fn to_text(&self, e: ExprId) -> String {
        let mut out = String::new();
        self.write(&mut out, e, 0);
        out
    }

    /// Precedence: 0 = sum level, 1 = product level, 2 = power base.
    fn write(&self, out: &mut String, e: ExprId, precedence: u8) {
        match self.node(e) {
            Node::Const(v) => {
                let v = v.get();
                if v < 0.0 && precedence > 0 {
                    let _ = write!(out, "({})", number(v));
                } else {
                    out.push_str(&number(v));
                }
            }
            Node::Symbol(s) => out.push_str(&Names.symbol(*s)),
            Node::Sin(a) => {
                let _ = write!(out, "sin({})", angle_text(*a));
            }
            Node::Cos(a) => {
                let _ = write!(out, "cos({})", angle_text(*a));
            }
            Node::Share(x) => self.write(out, *x, precedence),
            Node::Call(f, args) => {
                out.push_str(f.name());
                out.push('(');
                for (k, &a) in args.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    self.write(out, a, 0);
                }
                out.push(')');
            }
            Node::Sum { terms, constant } => {
                if precedence > 0 {
                    out.push('(');
                }
                let mut first = true;
                for &(c, t) in terms.iter() {
                    let c = c.get();
                    let (sign, magnitude) = if c < 0.0 { ("-", -c) } else { ("+", c) };
                    if first {
                        if sign == "-" {
                            out.push('-');
                        }
                    } else {
                        let _ = write!(out, " {sign} ");
                    }
                    first = false;
                    if magnitude != 1.0 {
                        out.push_str(&number(magnitude));
                        out.push('*');
                    }
                    self.write(out, t, 1);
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
                    out.push(')');
                }
            }
            Node::Product(factors) => {
                if precedence > 1 {
                    out.push('(');
                }
                let positive: Vec<_> = factors.iter().filter(|f| f.1 > 0).collect();
                let negative: Vec<_> = factors.iter().filter(|f| f.1 < 0).collect();
                if positive.is_empty() {
                    out.push('1');
                }
                for (k, &&(b, e)) in positive.iter().enumerate() {
                    if k > 0 {
                        out.push('*');
                    }
                    self.write_power(out, b, e);
                }
                for &&(b, e) in &negative {
                    out.push('/');
                    if negative.len() > 1 || e != -1 {
                        self.write_power(out, b, -e);
                    } else {
                        self.write(out, b, 2);
                    }
                }
                if precedence > 1 {
                    out.push(')');
                }
            }
        }
    }

    fn write_power(&self, out: &mut String, base: ExprId, exp: i32) {
        self.write(out, base, 2);
        if exp != 1 {
            let _ = write!(out, "^{exp}");
        }
    }
}
