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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every file-scope name of a model's header: `<name>_<entry>` / `<NAME>_<ENTRY>`.
    fn c_names_of(name: &str) -> impl Iterator<Item = String> + '_ {
        C_NAMES.iter().map(move |e| {
            if e.starts_with(|c: char| c.is_ascii_uppercase()) {
                format!("{}_{e}", name.to_ascii_uppercase())
            } else {
                format!("{name}_{e}")
            }
        })
    }

    #[test]
    fn the_models_names_and_plain_names_are_accepted() {
        for name in [
            "pendulum",
            "planar2",
            "sofyan3dof",
            "ur5",
            "panda",
            "arm",
            "arm_x",
            "x",
            "a1_b2",
            "high_gain",
            "pendulum_mass",
            "pendulum_mass_matrix",
            "armgen",
            "table",
        ] {
            assert_eq!(name_problem(name), None, "{name}");
        }
    }

    #[test]
    fn names_that_are_not_lower_case_snake_case_are_rejected_with_a_valid_suggestion() {
        for (name, suggestion) in [
            ("Arm", "arm"),
            ("ARM", "arm"),
            ("_arm", "arm"),
            ("arm_", "arm"),
            ("arm__x", "arm_x"),
            ("2link", "model_2link"),
            ("planar-2 arm", "planar_2_arm"),
            ("", "model"),
            ("ärm", "rm"),
            ("UR5e-Control", "ur5e_control_arm"),
        ] {
            let message = name_problem(name).unwrap_or_else(|| panic!("`{name}` accepted"));
            assert!(
                message.contains("must be lower-case snake case")
                    && message.contains(&format!("such as `{suggestion}`")),
                "{name}: {message}"
            );
            assert_eq!(name_problem(suggestion), None, "{suggestion}");
        }
        let message = name_problem("a\n*/b").unwrap();
        assert!(
            message.starts_with("model name `a\\n*/b` must"),
            "{message}"
        );
    }

    #[test]
    fn names_whose_c_names_could_meet_another_models_are_rejected() {
        let message = name_problem("pendulum_mass_coriolis").unwrap();
        assert_eq!(
            message,
            "model name `pendulum_mass_coriolis` ends in `_mass_coriolis`, so its C header would declare `pendulum_mass_coriolis_gravity`, which the header of a model `pendulum` declares too (its `mass_coriolis_gravity`), and the two could not be included together; rename it, e.g. `pendulum_mass_coriolis_arm`"
        );
        for (name, declared) in [
            ("x_control", "x_control_reference"),
            ("x_set", "x_set_reference"),
            ("arm_copy", "ARM_COPY_TABLE"),
        ] {
            let message = name_problem(name).unwrap_or_else(|| panic!("`{name}` accepted"));
            assert!(
                message.contains(&format!("would declare `{declared}`")),
                "{name}: {message}"
            );
            assert_eq!(name_problem(&model_name_like(name)), None, "{name}");
        }
        // The ending alone is a name like any other.
        assert_eq!(name_problem("control"), None);
    }

    #[test]
    fn the_entries_are_distinct_snake_case_of_one_case_each() {
        for (i, e) in C_NAMES.iter().enumerate() {
            let lower = e.to_ascii_lowercase();
            assert!(is_snake_case(&lower), "{e}");
            assert!(*e == lower || *e == e.to_ascii_uppercase(), "{e}");
            assert!(!C_NAMES[..i].contains(e), "{e} twice");
        }
    }

    /// Every pair of accepted names made of up to three words from the entries (and a few
    /// others) declares disjoint sets of C names: the rule is sufficient, exhaustively over
    /// the names most likely to collide.
    #[test]
    fn accepted_names_never_declare_the_same_c_name() {
        let mut words: Vec<String> = C_NAMES
            .iter()
            .flat_map(|e| e.split('_'))
            .map(str::to_ascii_lowercase)
            .chain(["x", "arm", "pendulum"].map(String::from))
            .collect();
        words.sort();
        words.dedup();
        let mut names: Vec<String> = words.clone();
        for a in &words {
            for b in &words {
                names.push(format!("{a}_{b}"));
                for c in &words {
                    names.push(format!("{a}_{b}_{c}"));
                }
            }
        }
        let mut owner: std::collections::HashMap<String, usize> = Default::default();
        let mut accepted = 0;
        for (i, name) in names.iter().enumerate() {
            if name_problem(name).is_some() {
                continue;
            }
            accepted += 1;
            for c_name in c_names_of(name) {
                if let Some(&j) = owner.get(&c_name) {
                    panic!("`{}` and `{name}` both declare `{c_name}`", names[j]);
                }
                owner.insert(c_name, i);
            }
        }
        assert!(accepted > names.len() / 2, "{accepted} of {}", names.len());
    }

    #[test]
    fn suggestions_are_accepted() {
        for name in [
            "pendulum_mass_coriolis",
            "a_set",
            "My Robot (v2)!",
            "__",
            "9",
            "x_control_copy",
        ] {
            let like = model_name_like(name);
            assert_eq!(name_problem(&like), None, "{name} -> {like}");
        }
    }

    #[test]
    fn comment_text_stays_on_its_line_and_in_its_comment() {
        assert_eq!(comment_text("a\nb\r\tc"), "a\\nb\\r\\tc");
        assert_eq!(comment_text("x\u{0}\u{202e}y"), "x\\u{0000}\\u{202e}y");
        assert_eq!(comment_text("θ · ∂"), "θ · ∂");
        assert_eq!(c_comment_text("*/ #error /* x"), "* / #error / * x");
        assert_eq!(c_comment_text("a*/*/b"), "a* / * /b");
        assert_eq!(c_comment_text("why??/"), "why?? /");
        assert_eq!(c_comment_text("ok?? fine"), "ok?? fine");
    }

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
