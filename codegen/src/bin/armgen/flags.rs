//! The enum flags that several subcommands share (`--form`, `--law`), as clap `ValueEnum`s
//! (clap refuses any other value with exit status 2 and lists the possible ones), and their
//! mapping onto the library's types.

use std::path::Path;

use arm_codegen::control::design::Law;
use arm_codegen::model::{Derivation, Model};
use clap::ValueEnum;

use crate::common::{load, Failure};

/// `--form`: which derivation to emit, overriding the model's `derivation`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FormFlag {
    // The cheaper form per function.
    Auto,
    // The expanded Lagrangian form.
    Lagrangian,
    // Recursive Newton–Euler and composite rigid bodies.
    Recursive,
}

impl From<FormFlag> for Derivation {
    fn from(form: FormFlag) -> Self {
        match form {
            FormFlag::Auto => Derivation::Auto,
            FormFlag::Lagrangian => Derivation::Lagrangian,
            FormFlag::Recursive => Derivation::Recursive,
        }
    }
}

/// The `--form` flag of the commands that derive (flattened into their arguments).
#[derive(clap::Args)]
pub struct FormArg {
    /// Derivation: auto (the cheaper form per function; default), lagrangian or
    /// recursive. Overrides the model's `derivation`.
    #[arg(long, value_enum, hide_possible_values = true)]
    form: Option<FormFlag>,
}

impl FormArg {
    /// Loads a model and applies `--form`.
    pub fn load(&self, path: &Path) -> Result<Model, Failure> {
        let mut m = load(path)?;
        if let Some(f) = self.form {
            m.derivation = f.into();
        }
        Ok(m)
    }
}

/// `--law`: the control law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LawFlag {
    // u = G(q_ref) − K(x − x_ref).
    Feedforward,
    // u = G(q) − K(x − x_ref).
    GravityCompensation,
    // u = −K(x − x_ref), designed at u = 0 as the paper does (comparison only).
    Paper,
}

/// The law `--law` names, or the model's controller form when it is absent (feedforward for
/// a model without a controller section).
pub fn law(flag: Option<LawFlag>, model: &Model) -> Law {
    match flag {
        None => model
            .controller
            .as_ref()
            .map_or(Law::Feedforward, |c| Law::from(c.form)),
        Some(LawFlag::Feedforward) => Law::Feedforward,
        Some(LawFlag::GravityCompensation) => Law::GravityCompensation,
        Some(LawFlag::Paper) => Law::PaperZeroInput,
    }
}
