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

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use super::{
    c_comment_text, describe_counts, generated_from, EmitError, Operand, Precision, RangeCheck,
    Schedule,
};
use crate::expr::Func;
use crate::program::{signal_name, Op, Program, Temp};
use crate::text::number::{number, Target};
use crate::Analysis;

/// Options of the C back end.
#[derive(Clone, Copy, Debug, Default)]
pub struct COptions {
    /// `double` (default) or `float`.
    pub precision: Precision,
}

/// The sines and cosines a function takes from the header's `sincos` kernel: those of the
/// entries `lo .. lo + len` of one input vector (in double precision only).
#[derive(Clone, Copy, Debug, PartialEq)]
struct TrigKernel {
    signal: &'static str,
    lo: usize,
    len: usize,
}

/// The kernel is used when sin and cos are at least this share (in percent) of a function's
/// cost under [`crate::program::OpCounts::cost`]. Measured on the Panda (`bench/peers/run_urdf.sh`,
/// 2026-12-16): `linearize`, where they are 2 %, ran 10 % slower with the kernel (gcc
/// addressed its 3 KB stack frame with longer instructions), the UR5's `linearize` (4 %)
/// 8 % faster, and M, C·q̇, ID and FD (10–30 %) 20–35 % faster.
const TRIG_KERNEL_SHARE: usize = 3;

/// `(sin or cos, vector, entry)` when `op` is the sine or cosine of an input entry.
fn trig_of_input(p: &Program, op: &Op) -> Option<(Func, &'static str, usize)> {
    let Op::Call(f @ (Func::Sin | Func::Cos), args) = op else {
        return None;
    };
    let [a] = args[..] else { return None };
    match &p.ops[a.0 as usize] {
        Op::Input(x) => Some((*f, signal_name(x.kind), x.index as usize)),
        _ => None,
    }
}

/// Which input vector's sines and cosines a function takes from the kernel, if any: double
/// precision, at least two distinct entries of one vector (the one with most; the first by
/// name on a tie), and trigonometry at least [`TRIG_KERNEL_SHARE`] percent of the cost.
fn trig_kernel(p: &Program, precision: Precision) -> Option<TrigKernel> {
    let counts = p.op_counts();
    if precision != Precision::F64
        || 100 * crate::program::TRIG_COST * counts.trig < TRIG_KERNEL_SHARE * counts.cost()
    {
        return None;
    }
    let mut entries: BTreeMap<&'static str, BTreeSet<usize>> = BTreeMap::new();
    for (_, v, i) in p.ops.iter().filter_map(|op| trig_of_input(p, op)) {
        entries.entry(v).or_default().insert(i);
    }
    // The most entries; on a tie the first by name (max_by_key keeps the last maximum).
    let (signal, set) = entries.into_iter().rev().max_by_key(|(_, set)| set.len())?;
    let (lo, hi) = (*set.first()?, *set.last()?);
    (set.len() >= 2).then_some(TrigKernel {
        signal,
        lo,
        len: hi - lo + 1,
    })
}

impl TrigKernel {
    /// `sin_q[j]` or `cos_q[j]` when `op` is a sine or cosine this kernel computes.
    fn read(&self, p: &Program, op: &Op) -> Option<String> {
        let (f, v, i) = trig_of_input(p, op)?;
        (v == self.signal).then(|| format!("{}_{v}[{}]", f.name(), i - self.lo))
    }
}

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

    /// The `sincos` kernel, for functions that take their sines and cosines from it
    /// ([`trig_kernel`]): a branch-free loop over the angles, in place of one libm call per
    /// angle. clang vectorises it for any x86-64 target, gcc 12 only with AVX-512 (for the
    /// double → 64-bit integer conversion of the quadrant); scalar, six angles took 45 ns
    /// against libm's 61–69 (README, Generated code). libm's `sin` and `cos` where the kernel's arithmetic
    /// does not hold: |x| > 1e5, inf and NaN, `-ffast-math` (which would fold the rounding
    /// constant away), excess precision (x87) and a `double` that is not binary64 (the AVR).
    fn sincos_kernel(&self, out: &mut String) {
        let name = self.name("sincos");
        let signature =
            format!("static inline void {name}(const double *x, int n, double *s, double *c)");
        let _ = write!(
            out,
            "/**
 * s[i] = sin(x[i]) and c[i] = cos(x[i]) for i < n, for the functions below; each result
 * depends on x[i] alone. For |x| <= 1e5, x = k pi/2 + r with pi/2 in four parts (the
 * products k times a part are exact) and fdlibm's minimax polynomials for sin and cos on
 * [-pi/4, pi/4] (Sun Microsystems, 1993): within 2 ulp of glibc (tests/tests/c_trig.rs).
 * Otherwise libm: for |x| > 1e5, inf and NaN, where this arithmetic does not hold
 * (-ffast-math, double evaluated in long double, a double that is not IEEE binary64), and
 * with ARMGEN_LIBM_TRIG defined (then the results equal the emitted Rust's to the bit).
 */
#if defined(ARMGEN_LIBM_TRIG) || defined(__FAST_MATH__) || FLT_EVAL_METHOD == 2 || FLT_EVAL_METHOD < 0 || DBL_MANT_DIG != 53
{signature} {{
    int i;
    for (i = 0; i < n; ++i) {{
        s[i] = sin(x[i]);
        c[i] = cos(x[i]);
    }}
}}
#else
{signature} {{
    int i;
    long long large = 0; /* long long like the lanes' quadrants: the loop vectorises whole */
    for (i = 0; i < n; ++i) {{
        const long long small = fabs(x[i]) <= 1e5;
        const double a = small ? x[i] : 0.0;
        const double k = (a * 0.636619772367581382433 + 6755399441055744.0) - 6755399441055744.0;
        const long long quadrant = (long long)k;
        const double r = (((a - k * 1.57079632673412561417) - k * 6.07710050630396597660e-11)
                          - k * 2.02226624871116645580e-21) - k * 8.47842766036889956997e-32;
        const double z = r * r;
        /* copysign: sin(-0) is -0 (r + r z p would round -0 + +0 to +0) */
        const double sine = copysign(r + r * z * (-1.66666666666666324348e-01
            + z * (8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04
            + z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08
            + z * 1.58969099521155010221e-10))))), r);
        const double h = 0.5 * z;
        const double w = 1.0 - h;
        const double cosine = w + (((1.0 - w) - h) + z * z * (4.16666666666666019037e-02
            + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
            + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09
            + z * -1.13596475577881948265e-11))))));
        const double sa = (quadrant & 1) ? cosine : sine;
        const double ca = (quadrant & 1) ? sine : cosine;
        s[i] = (quadrant & 2) ? -sa : sa;
        c[i] = ((quadrant + 1) & 2) ? -ca : ca;
        large |= !small;
    }}
    if (large) {{
        for (i = 0; i < n; ++i) {{
            if (!(fabs(x[i]) <= 1e5)) {{
                s[i] = sin(x[i]);
                c[i] = cos(x[i]);
            }}
        }}
    }}
}}
#endif

"
        );
    }

    fn control_constants(
        &self,
        c: &crate::control::emitted::ControlConstants,
        n: usize,
        out: &mut String,
    ) {
        // Tables live in function-local statics behind inline accessors that copy them out:
        // a header-only library then has no unused file-scope objects, each table is stored
        // once, and on the AVR the tables stay in flash (`{UPPER}_TABLE` is PROGMEM there,
        // copied with memcpy_P) instead of taking the Uno's 2 KB of RAM.
        let real = self.real();
        let (table_attribute, copy_table) = (self.name("TABLE"), self.name("COPY_TABLE"));
        let flat = |v: &mut dyn Iterator<Item = f64>| {
            v.map(|x| self.literal(x)).collect::<Vec<_>>().join(", ")
        };
        // `{model}_{name}([int i, ]real dest[len])`: copies `len` entries into `dest`, entry i
        // of the table when `indexed`.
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
            let _ = writeln!(out, "/** {} */", c_comment_text(doc));
            let _ = writeln!(
                out,
                "static inline void {}({index}{real} {dest}[{len}]) {{",
                self.name(name)
            );
            self.range.at(format!("function `{name}`"));
            let _ = writeln!(
                out,
                "    static const {real} table[{}] {table_attribute} = {{{}}};",
                values.len(),
                flat(&mut values.into_iter())
            );
            let _ = writeln!(
                out,
                "    {copy_table}({dest}, {source}, sizeof({real}) * {len});\n}}\n"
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
        let period = self.name("SAMPLE_PERIOD");
        self.range.at(format!("macro `{period}`"));
        let _ = writeln!(
            out,
            "/** Control period (s) the gains are designed for. */\n#define {period} {}\n",
            self.literal(c.period)
        );
        let size = self.name("GAIN_TABLE_SIZE");
        if !c.table.is_empty() {
            let e = c.table.len();
            let names = c
                .table
                .iter()
                .map(|t| t.0.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            let _ = writeln!(
                out,
                "/** Entries of the gain table: the waypoints {}. */\n#define {size} {e}\n",
                c_comment_text(&names)
            );
            table(
                out,
                &format!(
                    "Copies the joint targets (rad) of gain-table entry i (0 ≤ i < {size}) into q."
                ),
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
        format!("{ret} {}({})", self.name(&p.name), params.join(", "))
    }

    /// One function; its sines and cosines from the header's kernel where `kernel` says.
    fn function(&self, p: &Program, kernel: Option<TrigKernel>, n: usize, out: &mut String) {
        let s = Schedule::new(p);
        let real = self.real();
        self.range.at(format!("function `{}`", p.name));
        let _ = writeln!(out, "/**");
        for line in crate::text::wrap(&c_comment_text(&p.doc), 92) {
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
        if let Some(TrigKernel { signal: v, lo, len }) = kernel {
            let from = if lo == 0 {
                v.to_string()
            } else {
                format!("{v} + {lo}")
            };
            let _ = writeln!(out, "    {real} sin_{v}[{len}], cos_{v}[{len}];");
            let _ = writeln!(
                out,
                "    {}({from}, {len}, sin_{v}, cos_{v});",
                self.name("sincos")
            );
        }
        let mut guards = p.guards.iter().peekable();
        for (i, k, op) in s.statements() {
            let o = |x: &Temp| self.operand(&s, *x);
            let from_kernel = kernel.and_then(|k| k.read(p, op));
            let value = from_kernel.unwrap_or_else(|| match op {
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
            });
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
    let mut out = String::new();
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
        printer.real(),
        n,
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
    let _ = writeln!(out, "#ifndef {guard}\n#define {guard}\n");
    let _ = writeln!(out, "#include <math.h>");
    let programs: Vec<(&Program, Option<TrigKernel>)> = analysis
        .functions
        .programs
        .iter()
        .filter(|p| wanted(&p.name))
        .map(|p| (p, trig_kernel(p, options.precision)))
        .collect();
    let uses_kernel = programs.iter().any(|(_, k)| k.is_some());
    if uses_kernel {
        let _ = writeln!(out, "#include <float.h>");
    }
    if matches!(&analysis.control, Some(Ok(_))) {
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
            table = printer.name("TABLE"),
            copy = printer.name("COPY_TABLE"),
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(out, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n");
    let _ = writeln!(
        out,
        "/** Degrees of freedom. */\n#define {} {n}\n",
        printer.name("DOF")
    );
    if let Some(Ok(c)) = &analysis.control {
        printer.control_constants(c, n, &mut out);
    }
    if uses_kernel {
        printer.sincos_kernel(&mut out);
    }
    for (p, kernel) in programs {
        printer.function(p, kernel, n, &mut out);
    }
    if let Some(Ok(c)) = &analysis.control {
        if c.law == crate::control::design::Law::Feedforward
            && wanted("control_feedforward")
            && wanted("control_tick")
        {
            let real = printer.real();
            let reference = printer.name("reference");
            let (set, control) = (
                printer.name("set_reference"),
                printer.name("control_reference"),
            );
            let (feedforward, tick) = (
                printer.name("control_feedforward"),
                printer.name("control_tick"),
            );
            let _ = writeln!(
                out,
                "/** A reference x_ref = [q_ref; q̇_ref] with its feedforward G(q_ref) cached. */"
            );
            let _ = writeln!(
                out,
                "typedef struct {{
    {real} x_ref[{}];
    {real} g_ref[{n}];
}} {reference};
",
                2 * n
            );
            let _ = writeln!(out, "/** Sets a reference and caches G(q_ref): the only trigonometry of the controller. */");
            let _ = writeln!(
                out,
                "static inline void {set}({reference} *r, const {real} x_ref[{}]) {{",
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
                "    {feedforward}(x_ref, r->g_ref);
}}
"
            );
            let _ = writeln!(out, "/** One control tick for the measured x = [q; q̇]: u = G(q_ref) − K (x − x_ref), no trigonometry. */");
            let _ = writeln!(out, "static inline void {control}(const {reference} *r, const {real} x[{}], {real} u[{n}]) {{", 2 * n);
            let _ = writeln!(
                out,
                "    {tick}(x, r->x_ref, r->g_ref, u);
}}
"
            );
        }
    }
    let _ = writeln!(out, "#ifdef __cplusplus\n}} /* extern \"C\" */\n#endif\n");
    let _ = writeln!(out, "#endif /* {guard} */");
    (out, printer.range.into_error())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::rust::{self, RustOptions};
    use crate::model::Model;
    use crate::names::C_NAMES;

    const SOFYAN: &str = include_str!("../../../models/sofyan3dof.ron");
    const PENDULUM: &str = include_str!("../../../models/pendulum.ron");

    fn analysis(text: &str) -> Analysis {
        crate::analyze(Model::parse(text, "models/x.ron").unwrap_or_else(|e| panic!("{e}")))
    }

    fn options(precision: Precision) -> COptions {
        COptions { precision }
    }

    /// The names a header declares at file scope, from its lines; panics on a line at file
    /// scope this does not understand, so that no declaration goes unchecked.
    fn declared(header: &str) -> Vec<String> {
        let ident = |s: &str| -> String {
            s.chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect()
        };
        let mut names = Vec::new();
        let mut in_comment = false;
        let mut in_struct = false;
        for line in header.lines() {
            if in_comment {
                in_comment = !line.contains("*/");
                continue;
            }
            if line.starts_with("/*") {
                in_comment = !line.contains("*/");
                continue;
            }
            if line.is_empty() || line.starts_with(' ') || line == "}" {
                continue;
            }
            if in_struct {
                if let Some(rest) = line.strip_prefix("} ") {
                    names.push(ident(rest));
                    in_struct = false;
                    continue;
                }
            }
            if let Some(rest) = line
                .strip_prefix("#define ")
                .or_else(|| line.strip_prefix("#ifndef "))
            {
                names.push(ident(rest));
            } else if let Some(sig) = line.strip_prefix("static inline ") {
                let before = sig.split('(').next().unwrap_or("");
                names.push(before.split_whitespace().last().unwrap_or("").to_string());
            } else if line == "typedef struct {" {
                in_struct = true;
            } else {
                let known = [
                    "#include <",
                    "#if defined(__AVR__)",
                    "#if defined(ARMGEN_LIBM_TRIG)",
                    "#else",
                    "#endif",
                    "#ifdef __cplusplus",
                    "extern \"C\" {",
                    "} /* extern \"C\" */",
                ];
                assert!(
                    known.iter().any(|k| line.starts_with(k)),
                    "a file-scope line the test does not know: {line:?}"
                );
            }
        }
        names
    }

    #[test]
    fn every_file_scope_name_is_an_entry_of_c_names() {
        let gravity_compensated = SOFYAN.replace("form: Feedforward", "form: GravityCompensation");
        for text in [SOFYAN, gravity_compensated.as_str(), PENDULUM] {
            let a = analysis(text);
            let model = &a.model.name;
            for precision in [Precision::F32, Precision::F64] {
                let header = emit(&a, &options(precision)).unwrap();
                let names = declared(&header);
                assert!(names.len() > 10, "{names:?}");
                for name in names {
                    let entry = name
                        .strip_prefix(&format!("{model}_"))
                        .or_else(|| name.strip_prefix(&format!("{}_", model.to_uppercase())))
                        .unwrap_or_else(|| panic!("`{name}` does not start with the model name"));
                    assert!(
                        C_NAMES.contains(&entry),
                        "`{name}`: `{entry}` is not in names::C_NAMES"
                    );
                }
            }
        }
    }

    /// Replaces the first constant of a function with `value`.
    fn set_constant(a: &mut Analysis, function: &str, value: f64) {
        let p = a
            .functions
            .programs
            .iter_mut()
            .find(|p| p.name == function)
            .unwrap();
        let op = p
            .ops
            .iter_mut()
            .find(|op| matches!(op, Op::Const(_)))
            .expect("a constant");
        *op = Op::Const(crate::expr::Real::new(value));
    }

    #[test]
    fn a_constant_beyond_the_precision_is_an_error_not_inf() {
        let mut a = analysis(PENDULUM);
        set_constant(&mut a, "gravity", 1e300);
        let message = "model `pendulum`: function `gravity` has the constant 1e300, which float (f32) cannot represent; emit in double precision or rescale the model";
        let error = emit(&a, &options(Precision::F32)).unwrap_err();
        assert_eq!(error.to_string(), message);
        let rust_f32 = RustOptions {
            precision: Precision::F32,
            libm: false,
        };
        assert_eq!(rust::emit(&a, &rust_f32).unwrap_err().to_string(), message);
        assert!(rust::items(&a, &rust_f32).is_err());
        // A selection without the function has no such constant.
        let others = vec!["mass_matrix".to_string()];
        assert!(emit_functions(&a, &options(Precision::F32), Some(&others)).is_ok());
        // Double holds it.
        let header = emit(&a, &options(Precision::F64)).unwrap();
        assert!(header.contains("1e300") && !header.contains("inf"));
        assert!(rust::emit(&a, &RustOptions::default()).is_ok());
        set_constant(&mut a, "gravity", f64::INFINITY);
        assert!(emit(&a, &options(Precision::F64))
            .unwrap_err()
            .to_string()
            .contains("has the constant inf, which double (f64) cannot represent"));
        // The function table still lists every function.
        assert!(crate::emit::function_table(&a).contains("`gravity`"));
    }

    #[test]
    fn the_control_constants_are_checked_too() {
        let mut a = analysis(SOFYAN);
        if let Some(Ok(c)) = &mut a.control {
            c.period = 1e39;
        }
        let error = emit(&a, &options(Precision::F32)).unwrap_err().to_string();
        assert!(
            error.contains("macro `SOFYAN3DOF_SAMPLE_PERIOD` has the constant 1e39"),
            "{error}"
        );
        let rust_f32 = RustOptions {
            precision: Precision::F32,
            libm: true,
        };
        let error = rust::emit(&a, &rust_f32).unwrap_err().to_string();
        assert!(
            error.contains("constant `SAMPLE_PERIOD` has the constant 1e39"),
            "{error}"
        );
    }

    /// A model whose every user string tries to break out of its comment.
    fn hostile() -> Analysis {
        let text = SOFYAN
            .replace("\"initial\"", "\"initial */ #error weights\\n\"")
            .replace("\"waypoints\"", "\"way\\npoints */\"")
            .replace("\"2 pick\"", "\"2 */ pick\\n#error\"")
            .replace("\"shoulder\"", "\"shoulder */\\n#error joint\"");
        let mut model = Model::parse(&text, "models/x.ron").unwrap_or_else(|e| panic!("{e}"));
        model.source = "models/a */\n#error path\r\n.ron".to_string();
        model.description = "ends */\n#error description\r\n/* \u{202e}??/".to_string();
        crate::analyze(model)
    }

    #[test]
    fn user_text_stays_inside_its_comments() {
        let a = hostile();
        for precision in [Precision::F32, Precision::F64] {
            let header = emit(&a, &options(precision)).unwrap();
            assert!(!header.contains('\r') && !header.contains('\u{202e}'));
            for line in header.lines() {
                assert!(!line.trim_start().starts_with("#error"), "{line}");
            }
            // Comment delimiters alternate, opening first: none ends a comment early.
            let mut open = false;
            for (at, _) in header.match_indices(['/', '*']) {
                match header.get(at..at + 2) {
                    Some("/*") => {
                        assert!(!open, "`/*` in a comment at {}", &header[at..]);
                        open = true;
                    }
                    Some("*/") if open => open = false,
                    Some("*/") => panic!("`*/` outside a comment at {}", &header[at..]),
                    _ => {}
                }
            }
            assert!(!open);
            // declared() understands every line: nothing leaked to file scope.
            assert!(declared(&header).len() > 20);
        }
        for libm in [false, true] {
            let options = RustOptions {
                precision: Precision::F32,
                libm,
            };
            let text = rust::emit(&a, &options).unwrap();
            assert!(text.starts_with(
                "// @generated by arm-codegen from models/a */\\n#error path\\r\\n.ron. Do not edit.\n"
            ));
            assert!(!text.contains('\r') && !text.contains('\u{202e}'));
            let file = syn::parse_file(&text).expect("the emitted Rust parses");
            assert!(text.lines().all(|l| !l.trim_start().starts_with("#error")));
            // The names are string constants, escaped, so they survive exactly.
            let names = file
                .items
                .iter()
                .find_map(|item| match item {
                    syn::Item::Const(c) if c.ident == "GAIN_TABLE_NAMES" => {
                        Some(quote::quote!(#c).to_string())
                    }
                    _ => None,
                })
                .unwrap();
            assert!(names.contains(r#""2 */ pick\n#error""#), "{names}");
        }
    }
}
