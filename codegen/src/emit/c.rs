//! The C back end: one header-only C99 file per model.
//!
//! Style (cbindgen-like): an include guard `ARM_<MODEL>_H`, `extern "C"` under
//! `__cplusplus`, `static inline` functions prefixed with the model name, arrays in and out
//! (row-major), no allocation, no recursion, no VLAs. The real type is `float` (literals with
//! `f`, `sinf`/`cosf`) or `double`, chosen at generation. Functions that can fail (a singular
//! mass matrix) return `int`: 0 on success, the failing pivot (counted from 1) otherwise, and
//! then leave their outputs untouched.

use std::fmt::Write as _;

use super::{describe_counts, generated_from, Operand, Precision, Schedule};
use crate::expr::{Func, SignalKind};
use crate::program::{signal_name, Op, Program, Temp};
use crate::Analysis;

/// Options of the C back end.
#[derive(Clone, Copy, Debug, Default)]
pub struct COptions {
    /// `double` (default) or `float`.
    pub precision: Precision,
}

struct Printer {
    options: COptions,
    prefix: String,
}

impl Printer {
    fn real(&self) -> &'static str {
        match self.options.precision {
            Precision::F32 => "float",
            Precision::F64 => "double",
        }
    }

    fn literal(&self, v: f64) -> String {
        let s = match self.options.precision {
            Precision::F32 => format!("{:?}", v as f32),
            Precision::F64 => format!("{v:?}"),
        };
        // `{:?}` prints the shortest round-trip form, with a `.` or an exponent.
        let s = if s.contains(['.', 'e']) { s } else { format!("{s}.0") };
        let s = if self.options.precision == Precision::F32 { format!("{s}f") } else { s };
        if v < 0.0 {
            format!("({s})")
        } else {
            s
        }
    }

    fn operand(&self, s: &Schedule<'_>, t: Temp) -> String {
        match s.operand(t) {
            Operand::Temp(k) => format!("t{k}"),
            Operand::Input(v, i) => format!("{v}[{i}]"),
            Operand::Const(c) => self.literal(c),
        }
    }

    fn call(&self, func: Func) -> String {
        let suffix = if self.options.precision == Precision::F32 { "f" } else { "" };
        format!("{}{}", func.name(), suffix)
    }

    /// The C signature (without `static inline`), e.g.
    /// `void arm_mass_matrix(const double q[3], double out[9])`.
    fn signature(&self, p: &Program, n: usize) -> String {
        let real = self.real();
        let mut params: Vec<String> = p
            .inputs
            .iter()
            .map(|k| format!("const {real} {}[{}]", signal_name(*k), if *k == SignalKind::Point { 3 } else { n }))
            .collect();
        let single = p.outputs.len() == 1;
        for o in &p.outputs {
            let name = if single { "out" } else { o.name.as_str() };
            params.push(format!("{real} {name}[{}]", o.rows * o.cols));
        }
        let ret = if p.fallible { "int" } else { "void" };
        format!("{ret} {}_{}({})", self.prefix, p.name, params.join(", "))
    }

    fn function(&self, p: &Program, n: usize, out: &mut String) {
        let s = Schedule::new(p);
        let real = self.real();
        let _ = writeln!(out, "/**");
        for line in wrap(&p.doc, 92) {
            let _ = writeln!(out, " * {line}");
        }
        if p.outputs.len() == 1 {
            let o = &p.outputs[0];
            let _ = writeln!(out, " * Output `out`: {}×{}, row-major.", o.rows, o.cols);
        } else {
            for o in &p.outputs {
                let _ = writeln!(out, " * Output `{}`: {}×{}, row-major.", o.name, o.rows, o.cols);
            }
        }
        if p.fallible {
            let _ = writeln!(out, " * Returns 0 on success; otherwise the failing pivot of M (from 1), outputs untouched.");
        }
        let _ = writeln!(out, " * {}", describe_counts(&p.op_counts()));
        let _ = writeln!(out, " */");
        let _ = writeln!(out, "static inline {} {{", self.signature(p, n));
        for k in &p.inputs {
            let v = signal_name(*k);
            if !s.reads(v) {
                let _ = writeln!(out, "    (void){v};");
            }
        }
        let mut guards = p.guards.iter().peekable();
        for (i, k, op) in s.statements() {
            let o = |x: &Temp| self.operand(&s, *x);
            let value = match op {
                Op::Add(a, b) => format!("{} + {}", o(a), o(b)),
                Op::Sub(a, b) => format!("{} - {}", o(a), o(b)),
                Op::Mul(a, b) => format!("{} * {}", o(a), o(b)),
                Op::Div(a, b) => format!("{} / {}", o(a), o(b)),
                Op::Neg(a) => format!("-{}", o(a)),
                Op::Call(f, args) => {
                    let a: Vec<String> = args.iter().map(o).collect();
                    format!("{}({})", self.call(*f), a.join(", "))
                }
                Op::Input(_) | Op::Const(_) => unreachable!("inlined"),
            };
            let _ = writeln!(out, "    const {real} t{k} = {value};");
            while let Some(g) = guards.next_if(|g| g.value.0 as usize == i) {
                let _ = writeln!(out, "    if (!(t{k} > {})) return {};", self.literal(g.threshold), g.pivot);
            }
        }
        let single = p.outputs.len() == 1;
        for o in &p.outputs {
            let name = if single { "out" } else { o.name.as_str() };
            for (idx, t) in o.values.iter().enumerate() {
                let _ = writeln!(out, "    {name}[{idx}] = {};", self.operand(&s, *t));
            }
        }
        if p.fallible {
            let _ = writeln!(out, "    return 0;");
        }
        let _ = writeln!(out, "}}\n");
    }
}

fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// The C signature of one function of a model, for wrappers and documentation.
pub fn signature(analysis: &Analysis, program: &Program, options: &COptions) -> String {
    let printer = Printer { options: *options, prefix: analysis.model.name.clone() };
    printer.signature(program, analysis.model.dof())
}

/// The whole header. Deterministic: the same model text gives the same bytes.
pub fn emit(analysis: &Analysis, options: &COptions) -> String {
    let model = &analysis.model;
    let printer = Printer { options: *options, prefix: model.name.clone() };
    let n = model.dof();
    let upper = model.name.to_uppercase();
    let guard = format!("ARM_{upper}_H");
    let mut out = String::new();
    let _ = writeln!(out, "/* @generated by arm-codegen from {}. Do not edit. */", generated_from(&model.source));
    let _ = writeln!(out, "/*");
    let _ = writeln!(out, " * {}: {}", model.name, if model.description.is_empty() { "robot-arm dynamics" } else { &model.description });
    let _ = writeln!(out, " * Real type: {}. Arrays are row-major; q, qd, qdd and tau have {} entries (joints: {}).", printer.real(), n, model.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", "));
    let _ = writeln!(out, " * SI units: m, kg, s, rad, N·m. Header-only C99; no allocation, no recursion, no VLAs.");
    let _ = writeln!(out, " */");
    let _ = writeln!(out, "#ifndef {guard}\n#define {guard}\n");
    let _ = writeln!(out, "#include <math.h>\n");
    let _ = writeln!(out, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n");
    let _ = writeln!(out, "/** Degrees of freedom. */\n#define {upper}_DOF {n}\n");
    for p in &analysis.functions.programs {
        printer.function(p, n, &mut out);
    }
    let _ = writeln!(out, "#ifdef __cplusplus\n}} /* extern \"C\" */\n#endif\n");
    let _ = writeln!(out, "#endif /* {guard} */");
    out
}
