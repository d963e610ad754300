//! One generated function in C: its signature, its doc comment (what it computes, its
//! outputs' layout, its status codes, its operation counts) and its body: one `const`
//! temporary per scheduled op, each guard right after the temporary it tests, then the
//! outputs.

use std::fmt::Write as _;

use super::sincos::read;
use super::Printer;
use crate::emit::{c_comment_text, describe_counts, Schedule};
use crate::program::trig::TrigKernel;
use crate::program::{signal_name, FailureKind, Op, Program, Temp, ABA_DERIVATIVES};

impl Printer {
    /// The C signature (without `static inline`), e.g.
    /// `void arm_mass_matrix(const double q[3], double out[9])`.
    pub(super) fn signature(&self, p: &Program, n: usize) -> String {
        let real = self.real();
        let mut params: Vec<String> = p
            .inputs
            .iter()
            .map(|k| format!("const {real} {}[{}]", signal_name(*k), k.len(n)))
            .collect();
        for o in &p.outputs {
            params.push(format!(
                "{real} {}[{}]",
                output_name(p, &o.name),
                o.rows * o.cols
            ));
        }
        let ret = if p.fallible { "int" } else { "void" };
        format!("{ret} {}({})", self.name(&p.name), params.join(", "))
    }

    /// One function; its sines and cosines from the header's kernel where `kernel` says.
    pub(super) fn function(
        &self,
        p: &Program,
        kernel: Option<TrigKernel>,
        n: usize,
        out: &mut String,
    ) {
        if p.name == ABA_DERIVATIVES {
            return self.aba_derivatives(p, n, out);
        }
        let s = Schedule::new(p);
        self.range.at(format!("function `{}`", p.name));
        doc_comment(p, out);
        let _ = writeln!(out, "static inline {} {{", self.signature(p, n));
        self.prologue(p, &s, kernel, out);
        self.statements(p, &s, kernel, out);
        for o in &p.outputs {
            let name = output_name(p, &o.name);
            for (idx, t) in o.values.iter().enumerate() {
                let _ = writeln!(out, "    {name}[{idx}] = {};", self.operand(&s, *t));
            }
        }
        if p.fallible {
            let _ = writeln!(out, "    return 0;");
        }
        let _ = writeln!(out, "}}\n");
    }

    /// `aba_derivatives`: `linearize` into local A and B, then their blocks that are not
    /// constant (the program is linearize's ops, so the numbers are the same).
    fn aba_derivatives(&self, p: &Program, n: usize, out: &mut String) {
        let real = self.real();
        doc_comment(p, out);
        let _ = writeln!(out, "static inline {} {{", self.signature(p, n));
        let _ = writeln!(
            out,
            "    {real} a[{}], b[{}];\n    int i, j;\n    const int status = {}(q, qd, tau, a, b);\n    if (status != 0) return status;",
            4 * n * n,
            2 * n * n,
            self.name("linearize")
        );
        let _ = writeln!(
            out,
            "    for (i = 0; i < {n}; ++i) {{\n        for (j = 0; j < {n}; ++j) {{\n            dqdd_dq[i * {n} + j] = a[({n} + i) * {} + j];\n            dqdd_dqd[i * {n} + j] = a[({n} + i) * {} + {n} + j];\n            minv[i * {n} + j] = b[({n} + i) * {n} + j];\n        }}\n    }}\n    return 0;\n}}\n",
            2 * n,
            2 * n
        );
    }

    /// `(void)v;` for each input the body does not read, and the call of the kernel.
    fn prologue(
        &self,
        p: &Program,
        s: &Schedule<'_>,
        kernel: Option<TrigKernel>,
        out: &mut String,
    ) {
        for k in &p.inputs {
            let v = signal_name(*k);
            if !s.reads(v) {
                let _ = writeln!(out, "    (void){v};");
            }
        }
        if let Some(TrigKernel { signal, lo, len }) = kernel {
            let v = signal_name(signal);
            let from = if lo == 0 {
                v.to_string()
            } else {
                format!("{v} + {lo}")
            };
            let _ = writeln!(out, "    {} sin_{v}[{len}], cos_{v}[{len}];", self.real());
            let _ = writeln!(
                out,
                "    {}({from}, {len}, sin_{v}, cos_{v});",
                self.name("sincos")
            );
        }
    }

    /// One `const` per scheduled op, each guard after the temporary it tests.
    fn statements(
        &self,
        p: &Program,
        s: &Schedule<'_>,
        kernel: Option<TrigKernel>,
        out: &mut String,
    ) {
        let real = self.real();
        let mut guards = p.guards.iter().peekable();
        for (i, k, op) in s.statements() {
            let o = |x: &Temp| self.operand(s, *x);
            let from_kernel = kernel.and_then(|k| read(&k, p, op));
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
    }
}

/// The parameter of an output: `out` when it is the only one, else its name.
fn output_name<'p>(p: &Program, name: &'p str) -> &'p str {
    if p.outputs.len() == 1 {
        "out"
    } else {
        name
    }
}

/// The function's doc comment: its documentation, each output's layout, its status codes
/// and its operation counts.
fn doc_comment(p: &Program, out: &mut String) {
    let _ = writeln!(out, "/**");
    for line in crate::text::wrap(&c_comment_text(&p.doc), 92) {
        let _ = writeln!(out, " * {line}");
    }
    for o in &p.outputs {
        let _ = writeln!(
            out,
            " * Output `{}`: {}×{}, row-major.",
            output_name(p, &o.name),
            o.rows,
            o.cols
        );
    }
    if p.fallible {
        let failure = match p.failure {
            FailureKind::SingularMassMatrix => "the failing pivot of M (from 1)",
            FailureKind::Unreachable => {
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
}
