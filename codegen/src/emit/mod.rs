//! Back ends: print a model's lowered programs as Rust or C.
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
}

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
    format!(
        "Operation counts: {} add/sub, {} mul, {} div, {} neg, {} sin/cos, {} sqrt, {} other calls ({} in all).",
        c.adds,
        c.muls,
        c.divs,
        c.negs,
        c.trig,
        c.sqrts,
        c.other_calls,
        c.total()
    )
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
