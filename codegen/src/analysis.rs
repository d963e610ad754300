//! The pipeline driver: a validated model through derivation and lowering
//! ([`Lowered`](crate::program::Lowered)), then the controller it declares: its constants
//! designed by `control`, its control-law function specs built by `control` and lowered by
//! `program`. Everything above (emitters, the build API, the report, the CLI) reads an
//! [`Analysis`].

use std::ops::{Deref, DerefMut};

use crate::control::emitted::{self, ControlConstants};
use crate::mechanics::FormChoice;
use crate::model::Model;
use crate::program::{self, Lowered};

/// A model with its derivation, its lowered functions and, when the model has a controller
/// section, the controller baked into the generated code.
///
/// It dereferences to its [`Lowered`] part (`analysis.model`, `analysis.functions`), which is
/// what `control` designs and simulates with; the control-law programs are appended to
/// `functions` after the standard ones.
pub struct Analysis {
    /// The model, its derivation and its functions (the control laws included).
    pub lowered: Lowered,
    /// The controller baked into the generated code, for models with a controller section;
    /// `Err` when no stabilising design exists (then no control functions are emitted).
    pub control: Option<Result<ControlConstants, String>>,
}

impl Deref for Analysis {
    type Target = Lowered;
    fn deref(&self) -> &Lowered {
        &self.lowered
    }
}

impl DerefMut for Analysis {
    fn deref_mut(&mut self) -> &mut Lowered {
        &mut self.lowered
    }
}

/// Derives and lowers a validated model, and designs its controller. Infallible: every
/// input problem was caught by validation (a controller without a stabilising design is an
/// `Err` in [`Analysis::control`], reported by whoever emits it).
pub fn analyze(model: Model) -> Analysis {
    let form = model.derivation.into();
    analyze_with(model, form)
}

/// [`analyze`] with the derivation forms chosen explicitly (see [`FormChoice`]).
pub fn analyze_with(model: Model, form: FormChoice) -> Analysis {
    let mut lowered = Lowered::with_form(model, form);
    let control = emitted::design_constants(&lowered);
    if let Some(Ok(constants)) = &control {
        let n = lowered.model.dof();
        let specs = emitted::function_specs(&mut lowered.derivation, n, constants);
        let programs = program::lower_functions(&mut lowered.derivation, &specs);
        lowered.functions.programs.extend(programs);
    }
    Analysis { lowered, control }
}
