//! A validated model with its derivation and its lowered standard functions: the input of
//! every stage after `program` (control designs with it, simulations run it, emitters and
//! the report print it).

use super::{build_functions, FunctionSet};
use crate::mechanics::{self, Derivation, FormChoice};
use crate::model::Model;

/// A model, its symbolic derivation and the straight-line programs of the standard function
/// set (dynamics, kinematics, linearisation; no controller).
///
/// Invariant: `functions` were lowered from `derivation`, which was derived from `model`.
pub struct Lowered {
    /// The validated model.
    pub model: Model,
    /// The symbolic derivation (owns the expression pool).
    pub derivation: Derivation,
    /// The lowered functions.
    pub functions: FunctionSet,
}

impl Lowered {
    /// Derives and lowers a validated model with the derivation forms its file asks for.
    /// Infallible: every input problem was caught by validation.
    pub fn new(model: Model) -> Lowered {
        let form = model.derivation.into();
        Lowered::with_form(model, form)
    }

    /// [`Lowered::new`] with the derivation forms chosen explicitly.
    pub fn with_form(model: Model, form: FormChoice) -> Lowered {
        let mut derivation = mechanics::derive_with(&model, form);
        let functions = build_functions(&model, &mut derivation);
        Lowered {
            model,
            derivation,
            functions,
        }
    }
}
