//! Back ends: print a model's lowered programs as Rust ([`rust`]) or C ([`c`]), the
//! LaTeX notation of the report's equations ([`latex`]), and the table of generated
//! functions read back from both ([`function_table`]). Numbers go through the one
//! formatter, `crate::text::number`, with each language's rules.
//!
//! **Architecture invariant:** emitters never simplify or reorder; they print the
//! [`Program`]s they are given, one statement per scheduled op, so emitted code computes
//! exactly what the interpreter computes (up to the chosen precision). Constants and input
//! reads are printed inline; every other op is one numbered temporary, numbered in schedule
//! order.

pub mod c;
pub mod latex;
pub mod rust;
mod table;

pub use table::function_table;

use crate::program::{Op, OpCounts, Program, Temp};

/// Floating-point type of emitted code.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    /// `f32` / `float` (the Arduino Uno has no other).
    F32,
    /// `f64` / `double`.
    #[default]
    F64,
}

impl Precision {
    /// Parses `f32`, `f64`, `float` or `double`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "f32" | "float" => Some(Precision::F32),
            "f64" | "double" => Some(Precision::F64),
            _ => None,
        }
    }

    /// `f32` or `f64`.
    pub fn rust_name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }

    /// The sines and cosines `p` takes from the `sincos` kernel in this precision: the
    /// program's choice ([`crate::program::Program::trig_kernel`]) in double precision,
    /// none in `float` code (libm there), for every emitter.
    pub fn trig_kernel(
        self,
        p: &crate::program::Program,
    ) -> Option<crate::program::trig::TrigKernel> {
        p.trig_kernel().filter(|_| self == Precision::F64)
    }
}

/// Why a model's code cannot be emitted in the chosen precision.
#[derive(Clone, Debug, PartialEq)]
pub enum EmitError {
    /// A constant of the generated code is not finite in the chosen precision: beyond
    /// ±3.4e38 for `f32`, or a derived constant that overflowed `f64`. Printing it would give
    /// `inf` (C) or no literal at all (Rust), so nothing is emitted.
    Unrepresentable {
        /// The model's name.
        model: String,
        /// Where the constant is, e.g. "function `mass_matrix`" or "constant `GRAVITY`".
        item: String,
        /// The constant, in f64.
        value: f64,
        /// The precision that cannot represent it.
        precision: Precision,
    },
}

impl std::fmt::Display for EmitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmitError::Unrepresentable {
                model,
                item,
                value,
                precision,
            } => {
                let (real, fix) = match precision {
                    Precision::F32 => (
                        "float (f32)",
                        "emit in double precision or rescale the model",
                    ),
                    Precision::F64 => ("double (f64)", "rescale the model"),
                };
                write!(
                    f,
                    "model `{model}`: {item} has the constant {value:?}, which {real} cannot represent; {fix}"
                )
            }
        }
    }
}

impl std::error::Error for EmitError {}

/// True when `value` prints as a finite literal of `precision`.
pub(crate) fn representable(value: f64, precision: Precision) -> bool {
    match precision {
        Precision::F32 => (value as f32).is_finite(),
        Precision::F64 => value.is_finite(),
    }
}

/// The first constant an emitter could not print, and where the emitter is, for the error.
/// Printers record into it instead of failing mid-expression, so their code stays a plain
/// walk over the programs; `emit` then returns the first error (deterministically: printing
/// order is fixed).
#[derive(Default)]
pub(crate) struct RangeCheck {
    model: String,
    precision: Precision,
    item: std::cell::RefCell<String>,
    first: std::cell::RefCell<Option<EmitError>>,
}

impl RangeCheck {
    pub fn new(model: &str, precision: Precision) -> Self {
        RangeCheck {
            model: model.to_string(),
            precision,
            ..Default::default()
        }
    }

    /// Names the item whose constants are printed next, e.g. "function `gravity`".
    pub fn at(&self, item: impl Into<String>) {
        *self.item.borrow_mut() = item.into();
    }

    /// `value` when it is representable; otherwise records the error (the first one only)
    /// and gives 0, so that printing can go on to the end.
    pub fn check(&self, value: f64) -> f64 {
        if representable(value, self.precision) {
            return value;
        }
        let mut first = self.first.borrow_mut();
        if first.is_none() {
            *first = Some(EmitError::Unrepresentable {
                model: self.model.clone(),
                item: self.item.borrow().clone(),
                value,
                precision: self.precision,
            });
        }
        0.0
    }

    /// The first error recorded, if any.
    pub fn into_error(self) -> Option<EmitError> {
        self.first.into_inner()
    }
}

pub(crate) use crate::names::{c_comment_text, comment_text};

/// The first line of every generated file names the model by the path it was loaded from,
/// with leading `./` and `../` removed, so the same model gives the same text whether a
/// build script in a sub-crate (`../models/x.ron`) or the CLI (`models/x.ron`) loads it.
pub fn generated_from(source: &str) -> String {
    let unified = source.replace('\\', "/");
    let mut rest = unified.as_str();
    loop {
        if let Some(r) = rest.strip_prefix("./") {
            rest = r;
        } else if let Some(r) = rest.strip_prefix("../") {
            rest = r;
        } else {
            break;
        }
    }
    rest.to_string()
}

/// "5 adds, 10 multiplies, …" for doc comments.
pub fn describe_counts(c: &OpCounts) -> String {
    let [adds, muls, divs, negs, trig, sqrts, calls, total] = counts_in_order(c);
    format!(
        "Operation counts: {adds} add/sub, {muls} mul, {divs} div, {negs} neg, {trig} sin/cos, {sqrts} sqrt, {calls} other calls ({total} in all)."
    )
}

/// The counts in the order the doc comments and `armgen stats` list them: additions,
/// multiplications, divisions, negations, sin/cos, square roots, other calls, then the total.
pub fn counts_in_order(c: &OpCounts) -> [usize; 8] {
    [
        c.adds,
        c.muls,
        c.divs,
        c.negs,
        c.trig,
        c.sqrts,
        c.other_calls,
        c.total(),
    ]
}

/// How an operand is printed: a temporary, an input element or a constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Operand {
    /// `tK`, renumbered.
    Temp(usize),
    /// `vector[index]`.
    Input(&'static str, usize),
    /// A literal.
    Const(f64),
}

/// The statements of a program with inputs and constants inlined and temporaries renumbered
/// densely in schedule order.
pub(crate) struct Schedule<'p> {
    pub program: &'p Program,
    operand: Vec<Operand>,
}

impl<'p> Schedule<'p> {
    pub fn new(program: &'p Program) -> Self {
        let mut operand = Vec::with_capacity(program.ops.len());
        let mut next = 0;
        for op in &program.ops {
            operand.push(match op {
                Op::Input(s) => {
                    Operand::Input(crate::program::signal_name(s.kind), s.index as usize)
                }
                Op::Const(c) => Operand::Const(c.get()),
                _ => {
                    next += 1;
                    Operand::Temp(next - 1)
                }
            });
        }
        Schedule { program, operand }
    }

    pub fn operand(&self, t: Temp) -> Operand {
        self.operand[t.0 as usize]
    }

    /// The ops that become statements: (schedule index, renumbered temp, op).
    pub fn statements(&self) -> impl Iterator<Item = (usize, usize, &'p Op)> + '_ {
        self.program
            .ops
            .iter()
            .enumerate()
            .filter_map(move |(i, op)| match self.operand[i] {
                Operand::Temp(k) => Some((i, k, op)),
                _ => None,
            })
    }

    /// True when the program reads any element of the input vector.
    pub fn reads(&self, vector: &str) -> bool {
        self.operand
            .iter()
            .any(|o| matches!(o, Operand::Input(v, _) if *v == vector))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_names_the_model_the_function_and_the_value() {
        let check = RangeCheck::new("x", Precision::F32);
        check.at("function `mass_matrix`");
        assert_eq!(check.check(3.0e38), 3.0e38);
        assert_eq!(check.check(1e300), 0.0);
        check.at("function `gravity`");
        assert_eq!(check.check(f64::INFINITY), 0.0);
        assert_eq!(
            check.into_error().unwrap().to_string(),
            "model `x`: function `mass_matrix` has the constant 1e300, which float (f32) cannot represent; emit in double precision or rescale the model"
        );
        let check = RangeCheck::new("x", Precision::F64);
        assert_eq!(check.check(1e300), 1e300);
        check.at("constant `K`");
        check.check(f64::NEG_INFINITY);
        assert_eq!(
            check.into_error().unwrap().to_string(),
            "model `x`: constant `K` has the constant -inf, which double (f64) cannot represent; rescale the model"
        );
    }
}
