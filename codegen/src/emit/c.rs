//! The C back end: one header-only C99 file per model.
//!
//! Style (cbindgen-like): an include guard `ARM_<MODEL>_H`, `extern "C"` under
//! `__cplusplus`, `static inline` functions prefixed with the model name, arrays in and out
//! (row-major), no allocation, no recursion, no VLAs. The real type is `float` (literals with
//! `f`, `sinf`/`cosf`) or `double`, chosen at generation. Functions that can fail (a singular
//! mass matrix, a target out of reach) return `int`: 0 on success, otherwise a status code
//! (the failing pivot of M, counted from 1, or the reason an IK target is unreachable), and
//! then leave their outputs untouched.

use std::fmt::Write as _;

use super::{describe_counts, generated_from, Operand, Precision, Schedule};
use crate::expr::Func;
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
        let s = if s.contains(['.', 'e']) {
            s
        } else {
            format!("{s}.0")
        };
        let s = if self.options.precision == Precision::F32 {
            format!("{s}f")
        } else {
            s
        };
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
        let suffix = if self.options.precision == Precision::F32 {
            "f"
        } else {
            ""
        };
        format!("{}{}", func.name(), suffix)
    }

    fn control_constants(
        &self,
        c: &crate::control::emitted::ControlConstants,
        n: usize,
        upper: &str,
        out: &mut String,
    ) {
        // Tables live in function-local statics behind inline accessors that copy them out:
        // a header-only library then has no unused file-scope objects, each table is stored
        // once, and on the AVR the tables stay in flash (`{UPPER}_TABLE` is PROGMEM there,
        // copied with memcpy_P) instead of taking the Uno's 2 KB of RAM.
        let real = self.real();
        let m = &self.prefix;
        let flat = |v: &mut dyn Iterator<Item = f64>| {
            v.map(|x| self.literal(x)).collect::<Vec<_>>().join(", ")
        };
        // `{m}_{name}([int i, ]real dest[len])`: copies `len` entries into `dest`, entry i of
        // the table when `indexed`.
        let table = |out: &mut String,
                     doc: &str,
                     name: &str,
                     dest: &str,
                     len: usize,
                     indexed: bool,
                     values: Vec<f64>| {
            let (index, source) = if indexed {
                ("int i, ", format!("table + {len} * i"))
            } else {
                ("", "table".to_string())
            };
            let _ = writeln!(out, "/** {doc} */");
            let _ = writeln!(
                out,
                "static inline void {m}_{name}({index}{real} {dest}[{len}]) {{"
            );
            let _ = writeln!(
                out,
                "    static const {real} table[{}] {upper}_TABLE = {{{}}};",
                values.len(),
                flat(&mut values.into_iter())
            );
            let _ = writeln!(
                out,
                "    {upper}_COPY_TABLE({dest}, {source}, sizeof({real}) * {len});\n}}\n"
            );
        };
        let rows = 2 * n;
        let row_major = |k: &nalgebra::DMatrix<f64>| -> Vec<f64> {
            (0..n)
                .flat_map(|i| (0..rows).map(move |j| k[(i, j)]))
                .collect()
        };
        table(
            out,
            &format!("Copies the LQR gain K, {n}×{rows} row-major (N·m per rad, per rad/s), into k: discrete-time, weights `{}`, T = {} s, at q* ({}).", c.weights, c.period, c.law.label()),
            "gain",
            "k",
            n * rows,
            false,
            row_major(&c.gain),
        );
        table(
            out,
            "Copies the operating point q* (rad) of the design into q; q̇* = 0.",
            "q_star",
            "q",
            n,
            false,
            c.q_star.to_vec(),
        );
        table(
            out,
            "Copies the holding input u* = G(q*) (N·m) into u.",
            "u_star",
            "u",
            n,
            false,
            c.u_star.to_vec(),
        );
        let _ = writeln!(out, "/** Control period (s) the gains are designed for. */\n#define {upper}_SAMPLE_PERIOD {}\n", self.literal(c.period));
        if !c.table.is_empty() {
            let e = c.table.len();
            let names = c
                .table
                .iter()
                .map(|t| t.0.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            let _ = writeln!(out, "/** Entries of the gain table: the waypoints {names}. */\n#define {upper}_GAIN_TABLE_SIZE {e}\n");
            table(
                out,
                &format!("Copies the joint targets (rad) of gain-table entry i (0 ≤ i < {upper}_GAIN_TABLE_SIZE) into q."),
                "gain_table_q",
                "q",
                n,
                true,
                c.table.iter().flat_map(|t| t.1.iter().copied()).collect(),
            );
            table(
                out,
                &format!(
                    "Copies the gain (row-major {n}×{rows}) designed at gain-table entry i (weights `{}`) into k.",
                    c.table_weights
                ),
                "gain_table",
                "k",
                n * rows,
                true,
                c.table.iter().flat_map(|t| row_major(&t.2)).collect(),
            );
        }
    }

    /// The C signature (without `static inline`), e.g.
    /// `void arm_mass_matrix(const double q[3], double out[9])`.
    fn signature(&self, p: &Program, n: usize) -> String {
        let real = self.real();
        let mut params: Vec<String> = p
            .inputs
            .iter()
            .map(|k| format!("const {real} {}[{}]", signal_name(*k), k.len(n)))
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
        for line in crate::text::wrap(&p.doc, 92) {
            let _ = writeln!(out, " * {line}");
        }
        if p.outputs.len() == 1 {
            let o = &p.outputs[0];
            let _ = writeln!(out, " * Output `out`: {}×{}, row-major.", o.rows, o.cols);
        } else {
            for o in &p.outputs {
                let _ = writeln!(
                    out,
                    " * Output `{}`: {}×{}, row-major.",
                    o.name, o.rows, o.cols
                );
            }
        }
        if p.fallible {
            let failure = match p.failure {
                crate::program::FailureKind::SingularMassMatrix => {
                    "the failing pivot of M (from 1)"
                }
                crate::program::FailureKind::Unreachable => {
                    "1 when the target is beyond the reach, 2 when it is too close"
                }
            };
            let _ = writeln!(
                out,
                " * Returns 0 on success; otherwise {failure}, outputs untouched."
            );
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
                let _ = writeln!(
                    out,
                    "    if (!(t{k} {} {})) return {};",
                    g.side.operator(),
                    self.literal(g.threshold),
                    g.code
                );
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

/// The C signature of one function of a model, for wrappers and documentation.
pub fn signature(analysis: &Analysis, program: &Program, options: &COptions) -> String {
    let printer = Printer {
        options: *options,
        prefix: analysis.model.name.clone(),
    };
    printer.signature(program, analysis.model.dof())
}

/// The whole header. Deterministic: the same model text gives the same bytes.
pub fn emit(analysis: &Analysis, options: &COptions) -> String {
    emit_functions(analysis, options, None)
}

/// A header with only the named functions (and the control constants, and `set_reference`
/// when both `control_feedforward` and `control_tick` are among them) — for a microcontroller
/// whose flash holds what the firmware uses. `None` means every function. Names must exist
/// (`Program::name`); the CLI checks them.
pub fn emit_functions(
    analysis: &Analysis,
    options: &COptions,
    functions: Option<&[String]>,
) -> String {
    let wanted = |name: &str| functions.is_none_or(|f| f.iter().any(|x| x == name));
    let model = &analysis.model;
    let printer = Printer {
        options: *options,
        prefix: model.name.clone(),
    };
    let n = model.dof();
    let upper = model.name.to_uppercase();
    let guard = format!("ARM_{upper}_H");
    let mut out = String::new();
    let _ = writeln!(
        out,
        "/* @generated by arm-codegen from {}. Do not edit. */",
        generated_from(&model.source)
    );
    let _ = writeln!(out, "/*");
    let _ = writeln!(
        out,
        " * {}: {}",
        model.name,
        if model.description.is_empty() {
            "robot-arm dynamics"
        } else {
            &model.description
        }
    );
    let _ = writeln!(
        out,
        " * Real type: {}. Arrays are row-major; q, qd, qdd and tau have {} entries (joints: {}).",
        printer.real(),
        n,
        model
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        out,
        " * SI units: m, kg, s, rad, N·m. Header-only C99; no allocation, no recursion, no VLAs."
    );
    let _ = writeln!(out, " */");
    let _ = writeln!(out, "#ifndef {guard}\n#define {guard}\n");
    let _ = writeln!(out, "#include <math.h>");
    if matches!(&analysis.control, Some(Ok(_))) {
        let _ = writeln!(
            out,
            "#include <string.h>

/* Tables: in flash on the AVR (PROGMEM, copied out with memcpy_P), plain constants elsewhere. */
#if defined(__AVR__)
#include <avr/pgmspace.h>
#define {upper}_TABLE PROGMEM
#define {upper}_COPY_TABLE memcpy_P
#else
#define {upper}_TABLE
#define {upper}_COPY_TABLE memcpy
#endif"
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(out, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n");
    let _ = writeln!(out, "/** Degrees of freedom. */\n#define {upper}_DOF {n}\n");
    if let Some(Ok(c)) = &analysis.control {
        printer.control_constants(c, n, &upper, &mut out);
    }
    for p in analysis
        .functions
        .programs
        .iter()
        .filter(|p| wanted(&p.name))
    {
        printer.function(p, n, &mut out);
    }
    if let Some(Ok(c)) = &analysis.control {
        if c.law == crate::control::design::Law::Feedforward
            && wanted("control_feedforward")
            && wanted("control_tick")
        {
            let real = printer.real();
            let m = &model.name;
            let _ = writeln!(
                out,
                "/** A reference x_ref = [q_ref; q̇_ref] with its feedforward G(q_ref) cached. */"
            );
            let _ = writeln!(
                out,
                "typedef struct {{
    {real} x_ref[{}];
    {real} g_ref[{n}];
}} {m}_reference;
",
                2 * n
            );
            let _ = writeln!(out, "/** Sets a reference and caches G(q_ref): the only trigonometry of the controller. */");
            let _ = writeln!(
                out,
                "static inline void {m}_set_reference({m}_reference *r, const {real} x_ref[{}]) {{",
                2 * n
            );
            let _ = writeln!(
                out,
                "    int i;
    for (i = 0; i < {}; ++i) r->x_ref[i] = x_ref[i];",
                2 * n
            );
            let _ = writeln!(
                out,
                "    {m}_control_feedforward(x_ref, r->g_ref);
}}
"
            );
            let _ = writeln!(out, "/** One control tick for the measured x = [q; q̇]: u = G(q_ref) − K (x − x_ref), no trigonometry. */");
            let _ = writeln!(out, "static inline void {m}_control_reference(const {m}_reference *r, const {real} x[{}], {real} u[{n}]) {{", 2 * n);
            let _ = writeln!(
                out,
                "    {m}_control_tick(x, r->x_ref, r->g_ref, u);
}}
"
            );
        }
    }
    let _ = writeln!(out, "#ifdef __cplusplus\n}} /* extern \"C\" */\n#endif\n");
    let _ = writeln!(out, "#endif /* {guard} */");
    out
}
