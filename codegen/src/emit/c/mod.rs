//! The C back end: one header-only C99 file per model.
//!
//! Style (cbindgen-like): an include guard `<MODEL>_ARMGEN_H`, `extern "C"` under
//! `__cplusplus`, `static inline` functions prefixed with the model name, arrays in and out
//! (row-major), no allocation, no recursion, no VLAs. Every file-scope name is
//! `<model>_<entry>` or `<MODEL>_<ENTRY>` with the entry from [`crate::names::C_NAMES`], so the
//! headers of any two valid models can be included in one translation unit. User text (the
//! description, joint, weight and waypoint names, the source path) reaches only comments,
//! through [`super::c_comment_text`]. The real type is `float` (literals with
//! `f`, `sinf`/`cosf`) or `double`, chosen at generation. Functions that can fail (a singular
//! mass matrix, a target out of reach) return `int`: 0 on success, otherwise a status code
//! (the failing pivot of M, counted from 1, or the reason an IK target is unreachable), and
//! then leave their outputs untouched.
//!
//! Files of one concern: [`function`] (one generated function), [`control`] (the
//! controller's tables and cached reference), [`sincos`] (the trigonometry kernel); this
//! module assembles the header.

mod control;
mod function;
mod sincos;
#[cfg(test)]
mod tests;

use std::fmt::Write as _;

use super::{c_comment_text, generated_from, EmitError, Operand, Precision, RangeCheck, Schedule};
use crate::expr::Func;
use crate::model::Model;
use crate::program::trig::TrigKernel;
use crate::program::ABA_DERIVATIVES;
use crate::program::{Program, Temp};
use crate::text::number::{number, Target};
use crate::Analysis;

/// Options of the C back end.
#[derive(Clone, Copy, Debug, Default)]
pub struct COptions {
    /// `double` (default) or `float`.
    pub precision: Precision,
}

/// The C printer of one model: names, the real type, literals and operands.
struct Printer {
    options: COptions,
    /// The model name: the prefix of functions and types.
    prefix: String,
    /// The model name upper-cased: the prefix of macros.
    upper: String,
    range: RangeCheck,
}

impl Printer {
    fn new(model: &str, options: COptions) -> Self {
        Printer {
            options,
            prefix: model.to_string(),
            upper: model.to_ascii_uppercase(),
            range: RangeCheck::new(model, options.precision),
        }
    }

    /// The file-scope name of an entry of [`crate::names::C_NAMES`]: `<model>_<entry>` for a function or
    /// type, `<MODEL>_<ENTRY>` for a macro. (Every name a header declares goes through here;
    /// `tests::every_file_scope_name_is_an_entry_of_c_names` checks the entries.)
    fn name(&self, entry: &str) -> String {
        if entry.starts_with(|c: char| c.is_ascii_uppercase()) {
            format!("{}_{entry}", self.upper)
        } else {
            format!("{}_{entry}", self.prefix)
        }
    }

    fn real(&self) -> &'static str {
        match self.options.precision {
            Precision::F32 => "float",
            Precision::F64 => "double",
        }
    }

    /// A literal of the real type; a value the type cannot represent is recorded in
    /// `range` (and printed as 0, a text `emit` then discards).
    fn literal(&self, v: f64) -> String {
        let float = self.options.precision == Precision::F32;
        number(self.range.check(v), Target::C { float })
    }

    fn operand(&self, s: &Schedule<'_>, t: Temp) -> String {
        match s.operand(t) {
            Operand::Temp(k) => format!("t{k}"),
            Operand::Input(v, i) => format!("{v}[{i}]"),
            Operand::Const(c) => self.literal(c),
        }
    }

    fn call(&self, func: Func) -> String {
        let suffix = if self.options.precision == Precision::F32 {
            "f"
        } else {
            ""
        };
        format!("{}{}", func.name(), suffix)
    }
}

/// The C signature of one function of a model, for wrappers and documentation.
pub fn signature(analysis: &Analysis, program: &Program, options: &COptions) -> String {
    Printer::new(&analysis.model.name, *options).signature(program, analysis.model.dof())
}

/// The whole header. Deterministic: the same model text gives the same bytes. Fails when a
/// constant is not finite in the chosen precision.
pub fn emit(analysis: &Analysis, options: &COptions) -> Result<String, EmitError> {
    emit_functions(analysis, options, None)
}

/// A header with only the named functions (and the control constants, and `set_reference`
/// when both `control_feedforward` and `control_tick` are among them) — for a microcontroller
/// whose flash holds what the firmware uses. `None` means every function. Names must exist
/// (`Program::name`); the CLI checks them. Fails when a constant of the header is not finite
/// in the chosen precision.
pub fn emit_functions(
    analysis: &Analysis,
    options: &COptions,
    functions: Option<&[String]>,
) -> Result<String, EmitError> {
    let (text, error) = render(analysis, options, functions);
    error.map_or(Ok(text), Err)
}

/// The header and the first constant it could not print (then the text has 0 in its place):
/// for [`emit_functions`], and for the function table, which reads only signatures and docs.
pub(crate) fn render(
    analysis: &Analysis,
    options: &COptions,
    functions: Option<&[String]>,
) -> (String, Option<EmitError>) {
    let wanted = |name: &str| functions.is_none_or(|f| f.iter().any(|x| x == name));
    let model = &analysis.model;
    let printer = Printer::new(&model.name, *options);
    let n = model.dof();
    let guard = printer.name("ARMGEN_H");
    let control = match &analysis.control {
        Some(Ok(c)) => Some(c),
        _ => None,
    };
    let programs: Vec<(&Program, Option<TrigKernel>)> = analysis
        .functions
        .programs
        .iter()
        // aba_derivatives calls linearize.
        .filter(|p| wanted(&p.name) || (p.name == "linearize" && wanted(ABA_DERIVATIVES)))
        .map(|p| (p, options.precision.trig_kernel(p)))
        .collect();
    let uses_kernel = programs.iter().any(|(_, k)| k.is_some());
    let mut out = String::new();
    printer.preamble(model, &mut out);
    let _ = writeln!(out, "#ifndef {guard}\n#define {guard}\n");
    printer.includes(uses_kernel, control.is_some(), &mut out);
    let _ = writeln!(out);
    let _ = writeln!(out, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n");
    let _ = writeln!(
        out,
        "/** Degrees of freedom. */\n#define {} {n}\n",
        printer.name("DOF")
    );
    if let Some(c) = control {
        printer.control_constants(c, n, &mut out);
    }
    if uses_kernel {
        printer.sincos_kernel(&mut out);
    }
    for (p, kernel) in programs {
        printer.function(p, kernel, n, &mut out);
    }
    if let Some(c) = control {
        if c.law == crate::control::design::Law::Feedforward
            && wanted("control_feedforward")
            && wanted("control_tick")
        {
            printer.reference(n, &mut out);
        }
    }
    let _ = writeln!(out, "#ifdef __cplusplus\n}} /* extern \"C\" */\n#endif\n");
    let _ = writeln!(out, "#endif /* {guard} */");
    (out, printer.range.into_error())
}

impl Printer {
    /// The `@generated` line and the comment that says what the header holds.
    fn preamble(&self, model: &Model, out: &mut String) {
        let _ = writeln!(
            out,
            "/* @generated by arm-codegen from {}. Do not edit. */",
            c_comment_text(&generated_from(&model.source))
        );
        let _ = writeln!(out, "/*");
        let _ = writeln!(
            out,
            " * {}: {}",
            c_comment_text(&model.name),
            if model.description.is_empty() {
                "robot-arm dynamics".to_string()
            } else {
                c_comment_text(&model.description)
            }
        );
        let _ = writeln!(
            out,
            " * Real type: {}. Arrays are row-major; q, qd, qdd and tau have {} entries (joints: {}).",
            self.real(),
            model.dof(),
            c_comment_text(
                &model
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        );
        let _ = writeln!(
            out,
            " * SI units: m, kg, s, rad, N·m. Header-only C99; no allocation, no recursion, no VLAs."
        );
        let _ = writeln!(out, " */");
    }

    /// The headers the code needs, and with a controller the table macros (in flash on the
    /// AVR).
    fn includes(&self, uses_kernel: bool, has_control: bool, out: &mut String) {
        let _ = writeln!(out, "#include <math.h>");
        if uses_kernel {
            let _ = writeln!(out, "#include <float.h>");
        }
        if has_control {
            let _ = writeln!(
                out,
                "#include <string.h>

/* Tables: in flash on the AVR (PROGMEM, copied out with memcpy_P), plain constants elsewhere. */
#if defined(__AVR__)
#include <avr/pgmspace.h>
#define {table} PROGMEM
#define {copy} memcpy_P
#else
#define {table}
#define {copy} memcpy
#endif",
                table = self.name("TABLE"),
                copy = self.name("COPY_TABLE"),
            );
        }
    }
}
