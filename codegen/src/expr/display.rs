//! The one infix printer of the [`Node`] tree, parametrised by a [`Notation`], and its plain
//! text notation (for `armgen derive` and for test failures).
//!
//! The printer owns the structure every notation shares: where a node needs grouping, how
//! the signs and coefficients of a sum are written, how a shared node prints as its value.
//! A notation spells the leaves (numbers, symbols, function names), its delimiters, and the
//! one form notations write differently, a product. The LaTeX notation lives with the
//! emitters (`emit::latex`), so this module knows nothing about output languages.

use std::fmt::Write;

use super::{Angle, ExprId, ExprPool, Func, Node, SignalKind, Symbol};
use crate::text::number::{number as format_number, Target};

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

/// A number in plain text, as program listings and [`ExprPool::to_text`] print it (the
/// shortest form that reads back to the same f64).
pub(crate) fn number(v: f64) -> String {
    format_number(v, Target::Plain)
}

/// Where a subexpression stands, which decides whether it needs grouping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Precedence {
    /// A whole expression, a call's argument, or a term's place in a sum.
    Sum,
    /// A factor of a product, or a term after its coefficient.
    Product,
    /// The base of a power.
    Base,
}

/// How an infix notation spells what the [`Printer`] walks.
pub(crate) trait Notation: Sized {
    /// A number: a coefficient or constant (then not negative) or a lone constant.
    fn number(&self, v: f64) -> String;
    /// A free variable.
    fn symbol(&self, s: Symbol) -> String;
    /// The name of a function, before its argument list.
    fn function(&self, f: Func) -> &'static str;
    /// The delimiters of a group (a sum inside a product, a negative factor).
    fn group(&self) -> (&'static str, &'static str);
    /// The delimiters of a call's arguments.
    fn arguments(&self, f: Func) -> (&'static str, &'static str);
    /// What stands between a sum's coefficient and its term.
    fn coefficient(&self) -> &'static str;
    /// A product of `factors` (base, non-zero exponent, as the pool stores them), printed
    /// where `precedence` says.
    fn product(
        &self,
        printer: &Printer<'_, Self>,
        out: &mut String,
        factors: &[(ExprId, i32)],
        precedence: Precedence,
    );
}

/// The infix printer of one pool in one notation.
pub(crate) struct Printer<'p, N> {
    pool: &'p ExprPool,
    notation: N,
}

impl<'p, N: Notation> Printer<'p, N> {
    pub fn new(pool: &'p ExprPool, notation: N) -> Self {
        Printer { pool, notation }
    }

    /// The pool whose expressions this prints.
    pub fn pool(&self) -> &'p ExprPool {
        self.pool
    }

    /// The text of an expression.
    pub fn print(&self, e: ExprId) -> String {
        let mut out = String::new();
        self.write(&mut out, e, Precedence::Sum);
        out
    }

    /// `q2 + q3` (in the notation's symbols) for an angle sum.
    pub fn angle(&self, a: Angle) -> String {
        a.joints()
            .map(|k| self.notation.symbol(Symbol::q(k)))
            .collect::<Vec<_>>()
            .join(" + ")
    }

    /// Appends `e`, grouped when `precedence` needs it.
    pub fn write(&self, out: &mut String, e: ExprId, precedence: Precedence) {
        let n = &self.notation;
        match self.pool.node(e) {
            Node::Const(v) => {
                let v = v.get();
                if v < 0.0 && precedence > Precedence::Sum {
                    let (open, close) = n.group();
                    let _ = write!(out, "{open}{}{close}", n.number(v));
                } else {
                    out.push_str(&n.number(v));
                }
            }
            Node::Symbol(s) => out.push_str(&n.symbol(*s)),
            Node::Sin(a) => {
                let _ = write!(out, "{}({})", n.function(Func::Sin), self.angle(*a));
            }
            Node::Cos(a) => {
                let _ = write!(out, "{}({})", n.function(Func::Cos), self.angle(*a));
            }
            Node::Share(x) => self.write(out, *x, precedence),
            Node::Call(f, args) => {
                let (open, close) = n.arguments(*f);
                out.push_str(n.function(*f));
                out.push_str(open);
                for (k, &a) in args.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    self.write(out, a, Precedence::Sum);
                }
                out.push_str(close);
            }
            Node::Sum { terms, constant } => self.sum(out, terms, constant.get(), precedence),
            Node::Product(factors) => n.product(self, out, factors, precedence),
        }
    }

    /// `a*x - y + 2`: the first term's sign in front, the others' between the terms, a
    /// coefficient printed unless it is ±1, the constant last.
    fn sum(
        &self,
        out: &mut String,
        terms: &[(super::Real, ExprId)],
        constant: f64,
        precedence: Precedence,
    ) {
        let n = &self.notation;
        let (open, close) = n.group();
        if precedence > Precedence::Sum {
            out.push_str(open);
        }
        for (k, &(c, t)) in terms.iter().enumerate() {
            let c = c.get();
            let (sign, magnitude) = if c < 0.0 { ("-", -c) } else { ("+", c) };
            if k > 0 {
                let _ = write!(out, " {sign} ");
            } else if c < 0.0 {
                out.push('-');
            }
            if magnitude != 1.0 {
                out.push_str(&n.number(magnitude));
                out.push_str(n.coefficient());
            }
            self.write(out, t, Precedence::Product);
        }
        if constant != 0.0 {
            let sign = if constant < 0.0 { "-" } else { "+" };
            let _ = write!(out, " {sign} {}", n.number(constant.abs()));
        }
        if precedence > Precedence::Sum {
            out.push_str(close);
        }
    }
}

/// Plain text: `0.5*qd1^2 - 9.81*sin(q1)`, `a/b/c^2`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PlainText;

impl Notation for PlainText {
    fn number(&self, v: f64) -> String {
        number(v)
    }

    fn symbol(&self, s: Symbol) -> String {
        Names.symbol(s)
    }

    fn function(&self, f: Func) -> &'static str {
        f.name()
    }

    fn group(&self) -> (&'static str, &'static str) {
        ("(", ")")
    }

    fn arguments(&self, _: Func) -> (&'static str, &'static str) {
        ("(", ")")
    }

    fn coefficient(&self) -> &'static str {
        "*"
    }

    /// The factors with positive exponents joined by `*` (`1` if none), then `/` and each
    /// factor with a negative exponent.
    fn product(
        &self,
        printer: &Printer<'_, Self>,
        out: &mut String,
        factors: &[(ExprId, i32)],
        precedence: Precedence,
    ) {
        let power = |out: &mut String, base: ExprId, exp: i32| {
            printer.write(out, base, Precedence::Base);
            if exp != 1 {
                let _ = write!(out, "^{exp}");
            }
        };
        if precedence > Precedence::Product {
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
            power(out, b, e);
        }
        for &&(b, e) in &negative {
            out.push('/');
            if negative.len() > 1 || e != -1 {
                power(out, b, -e);
            } else {
                printer.write(out, b, Precedence::Base);
            }
        }
        if precedence > Precedence::Product {
            out.push(')');
        }
    }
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
        Printer::new(self, PlainText).print(e)
    }
}
