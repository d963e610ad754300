//! Straight-line programs: the lowered form every emitter prints and the interpreter runs.
//!
//! A [`Program`] is one function: inputs (signal vectors such as q and q̇), a list of
//! single-assignment [`Op`]s over numbered temporaries, named outputs (row-major arrays of
//! temporaries) and guards (temporaries that must lie strictly above or below a threshold,
//! such as the pivots of the mass-matrix factorisation or the elbow cosine of the inverse
//! kinematics). Lowering ([`lower()`]) walks the expression DAG in id order
//! and value-numbers the ops, so every shared subexpression is computed once (CSE across all
//! outputs of the function). Emitters never simplify: they print the program they are given,
//! so the numbers the interpreter ([`Program::run`]) gives are the numbers emitted code gives.

pub mod batch;
mod factor;
mod functions;
pub mod halton;
mod ldlt;
mod lower;
mod lowered;
pub mod optimize;
pub mod regressor;
mod schedule;
mod specs;
pub mod trig;
pub use schedule::schedule;

use std::fmt::Write as _;

use crate::expr::{Func, Real, SignalKind, Symbol};

pub use crate::model::SINGULAR_PIVOT_RATIO;
pub use functions::{build_functions, lower_functions, FormChoiceRecord, FunctionSet};
pub use lower::{
    aba_derivatives, factor_and_lower, lower, refine, FunctionSpec, GuardSpec, OutputSpec,
    ABA_DERIVATIVES, TRIG_COST,
};
pub use lowered::Lowered;
pub use specs::{IK_BEYOND_REACH, IK_TOO_CLOSE};

/// A temporary of a program, numbered in schedule order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Temp(pub u32);

/// One operation; operands are earlier temporaries.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// Read an input element.
    Input(Symbol),
    /// A number.
    Const(Real),
    /// `a + b`.
    Add(Temp, Temp),
    /// `a − b`.
    Sub(Temp, Temp),
    /// `a · b`.
    Mul(Temp, Temp),
    /// `a / b`.
    Div(Temp, Temp),
    /// `−a`.
    Neg(Temp),
    /// A library call.
    Call(Func, Vec<Temp>),
}

impl Op {
    /// Calls `f` with each operand, in order.
    pub fn for_each_operand(&self, mut f: impl FnMut(Temp)) {
        match self {
            Op::Input(_) | Op::Const(_) => {}
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => {
                f(*a);
                f(*b);
            }
            Op::Neg(a) => f(*a),
            Op::Call(_, args) => args.iter().copied().for_each(f),
        }
    }

    /// The same op with each operand `t` replaced by `f(t)`.
    pub fn map_operands(&self, mut f: impl FnMut(Temp) -> Temp) -> Op {
        match self {
            Op::Input(_) | Op::Const(_) => self.clone(),
            Op::Add(a, b) => Op::Add(f(*a), f(*b)),
            Op::Sub(a, b) => Op::Sub(f(*a), f(*b)),
            Op::Mul(a, b) => Op::Mul(f(*a), f(*b)),
            Op::Div(a, b) => Op::Div(f(*a), f(*b)),
            Op::Neg(a) => Op::Neg(f(*a)),
            Op::Call(func, args) => Op::Call(*func, args.iter().map(|a| f(*a)).collect()),
        }
    }
}

/// How an output is typed in emitted code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A number (`f64`).
    Scalar,
    /// A vector (`[f64; rows]`).
    Vector,
    /// A matrix (`[[f64; cols]; rows]`).
    Matrix,
}

/// A named output: `rows × cols` temporaries, row-major (a vector has `cols == 1`).
#[derive(Clone, Debug)]
pub struct Output {
    /// Name, e.g. `mass_matrix`.
    pub name: String,
    /// Scalar, vector or matrix.
    pub shape: Shape,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The temporaries, row-major.
    pub values: Vec<Temp>,
}

/// Which side of its threshold a guarded value must lie on (strictly).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// `value > threshold`.
    Above,
    /// `value < threshold`.
    Below,
}

impl Side {
    /// Whether `value` lies on this side of `threshold`; false for NaN.
    pub fn holds(self, value: f64, threshold: f64) -> bool {
        match self {
            Side::Above => value > threshold,
            Side::Below => value < threshold,
        }
    }

    /// The comparison operator, as C and Rust spell it.
    pub fn operator(self) -> &'static str {
        match self {
            Side::Above => ">",
            Side::Below => "<",
        }
    }
}

/// A condition for the result to be meaningful: `value > threshold` or `value < threshold`.
/// A program's guards are sorted by temporary; each is checked right after its temporary is
/// computed. Comparing a value the function needs anyway (rather than, say, `1 − D`) costs one
/// comparison and no arithmetic.
#[derive(Clone, Debug)]
pub struct Guard {
    /// The guarded temporary.
    pub value: Temp,
    /// Which side of the threshold is admissible.
    pub side: Side,
    /// The bound the value must lie strictly beyond.
    pub threshold: f64,
    /// The status code reported when the guard fails (≥ 1): the pivot of M, counted from
    /// 1, or the reason code of an unreachable target.
    pub code: usize,
    /// What failing means, for messages.
    pub meaning: String,
}

/// A straight-line function. See the module documentation.
#[derive(Clone, Debug)]
pub struct Program {
    /// Function name (without model prefix), e.g. `mass_matrix`.
    pub name: String,
    /// What it computes, its units and layout (becomes the doc comment).
    pub doc: String,
    /// The input vectors it reads, in signature order.
    pub inputs: Vec<SignalKind>,
    /// The model's joint count: input `k` has [`SignalKind::len`]`(dof)` entries.
    pub dof: usize,
    /// The schedule.
    pub ops: Vec<Op>,
    /// Named outputs.
    pub outputs: Vec<Output>,
    /// Guards, checked before the outputs are used.
    pub guards: Vec<Guard>,
    /// True when the function can fail for some model (it solves with M, or inverts the
    /// kinematics): emitted code returns a `Result` / status code even when this model's
    /// guards are all constant.
    pub fallible: bool,
    /// What a failure means, for fallible functions.
    pub failure: FailureKind,
    /// The sines and cosines taken from the `sincos` kernel ([`trig`]), chosen from the ops
    /// whenever they are set (lowering and every pass).
    trig: Option<trig::TrigKernel>,
}

/// The kinds of failure a fallible function reports; the code is the failed guard's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureKind {
    /// A pivot of M's factorisation is not positive (code = the pivot, from 1).
    SingularMassMatrix,
    /// The target is out of reach (code 1: too far, 2: too close to the shoulder).
    Unreachable,
}

impl FailureKind {
    /// The name of the Rust error type.
    pub fn type_name(self) -> &'static str {
        match self {
            FailureKind::SingularMassMatrix => "SingularMassMatrix",
            FailureKind::Unreachable => "Unreachable",
        }
    }
}

/// What a division or square root costs in [`OpCounts::cost`], in additions: 4 (the
/// ratio of latencies on current x86 cores and of avr-libc's float routines, roughly).
pub const DIV_COST: usize = 4;

/// Operation counts of a program (constants and input reads are free).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Divisions.
    pub divs: usize,
    /// Negations.
    pub negs: usize,
    /// sin and cos calls.
    pub trig: usize,
    /// Square roots.
    pub sqrts: usize,
    /// Other library calls (atan2, acos).
    pub other_calls: usize,
}

impl OpCounts {
    /// Every counted operation.
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.divs + self.negs + self.trig + self.sqrts + self.other_calls
    }

    /// The cost model that chooses between derivations: additions, multiplications and
    /// negations cost 1, a division or square root [`DIV_COST`], a library call
    /// [`lower::TRIG_COST`] (a sin or cos is a polynomial of a dozen multiplications on
    /// hardware without a trig unit, e.g. the ATmega328P).
    pub fn cost(&self) -> usize {
        self.adds
            + self.muls
            + self.negs
            + DIV_COST * (self.divs + self.sqrts)
            + lower::TRIG_COST * (self.trig + self.other_calls)
    }
}

/// A guard failed: the inputs are outside the function's domain.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardFailure {
    /// The guard's status code (the emitted C function returns it): the failing pivot of M,
    /// from 1, or [`IK_BEYOND_REACH`] /
    /// `IK_TOO_CLOSE` for inverse kinematics.
    pub code: usize,
    /// The guard's meaning.
    pub meaning: String,
    /// The value found.
    pub value: f64,
    /// Which side of the threshold it had to lie on.
    pub side: Side,
    /// The threshold.
    pub threshold: f64,
}

/// Why [`Program::run`] gave no outputs.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// An input vector the function reads has the wrong length.
    Input {
        /// The input, as in the emitted signature (`q`, `qd`, …).
        signal: &'static str,
        /// The length the function needs.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A guard failed: the inputs are outside the function's domain.
    Guard(GuardFailure),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Input {
                signal,
                expected,
                got,
            } => write!(
                f,
                "input `{signal}` has {got} values, the function needs {expected}"
            ),
            RunError::Guard(g) => f.write_str(&g.meaning),
        }
    }
}

impl std::error::Error for RunError {}

/// Values for a program's inputs: every vector the function reads must have its length
/// ([`SignalKind::len`]); the others may be left empty.
#[derive(Clone, Debug, Default)]
pub struct Inputs<'a> {
    /// Joint positions.
    pub q: &'a [f64],
    /// Joint velocities.
    pub qd: &'a [f64],
    /// Joint accelerations.
    pub qdd: &'a [f64],
    /// Joint efforts.
    pub tau: &'a [f64],
    /// A Cartesian point.
    pub point: &'a [f64],
    /// The measured state [q; q̇].
    pub x: &'a [f64],
    /// The reference state.
    pub x_ref: &'a [f64],
    /// The cached feedforward G(q_ref).
    pub g_ref: &'a [f64],
}

impl Inputs<'_> {
    fn vector(&self, kind: SignalKind) -> &[f64] {
        match kind {
            SignalKind::Q => self.q,
            SignalKind::Qd => self.qd,
            SignalKind::Qdd => self.qdd,
            SignalKind::Tau => self.tau,
            SignalKind::Point => self.point,
            SignalKind::State => self.x,
            SignalKind::Reference => self.x_ref,
            SignalKind::Feedforward => self.g_ref,
        }
    }

    /// An input element; the lengths were checked before the program runs.
    fn get(&self, s: Symbol) -> f64 {
        self.vector(s.kind)[s.index as usize]
    }
}

impl Program {
    /// Puts `ops` in place of the program's ops, where old temporary `t` is now `new[t]`:
    /// the outputs and guards follow (for the passes that drop or reorder ops).
    pub(super) fn renumber(&mut self, ops: Vec<Op>, new: &[Temp]) {
        self.ops = ops;
        for o in &mut self.outputs {
            o.values.iter_mut().for_each(|v| *v = new[v.0 as usize]);
        }
        for g in &mut self.guards {
            g.value = new[g.value.0 as usize];
        }
        self.choose_trig_kernel();
    }

    /// Chooses the sines and cosines the kernel computes, for the current ops.
    pub(super) fn choose_trig_kernel(&mut self) {
        self.trig = trig::choose(&self.ops, &self.op_counts());
    }

    /// The sines and cosines taken from the `sincos` kernel ([`trig`]) in double precision:
    /// by the interpreters, the emitted Rust and the emitted C alike.
    pub fn trig_kernel(&self) -> Option<trig::TrigKernel> {
        self.trig
    }

    /// Whether op `op` is a sine or cosine the kernel computes.
    #[inline]
    pub(super) fn kernel_func(&self, op: &Op) -> Option<Func> {
        let k = self.trig.as_ref()?;
        k.entry(self, op).map(|(f, _)| f)
    }

    /// Runs the program: every output, in order, or the first failed guard.
    pub fn run(&self, inputs: &Inputs<'_>) -> Result<Vec<Vec<f64>>, RunError> {
        let mut t = Vec::with_capacity(self.ops.len());
        self.run_with(inputs, &mut t)?;
        Ok(self
            .outputs
            .iter()
            .map(|o| o.values.iter().map(|x| t[x.0 as usize]).collect())
            .collect())
    }

    /// Runs the program into a reusable buffer of temporaries (no allocation once it has
    /// grown) and returns the first output; for inner loops such as simulation.
    pub fn run_first(
        &self,
        inputs: &Inputs<'_>,
        scratch: &mut Vec<f64>,
        out: &mut [f64],
    ) -> Result<(), RunError> {
        self.run_with(inputs, scratch)?;
        for (o, x) in out.iter_mut().zip(&self.outputs[0].values) {
            *o = scratch[x.0 as usize];
        }
        Ok(())
    }

    fn run_with(&self, inputs: &Inputs<'_>, t: &mut Vec<f64>) -> Result<(), RunError> {
        for &kind in &self.inputs {
            let (expected, got) = (kind.len(self.dof), inputs.vector(kind).len());
            if got != expected {
                return Err(RunError::Input {
                    signal: signal_name(kind),
                    expected,
                    got,
                });
            }
        }
        t.clear();
        t.resize(self.ops.len(), 0.0);
        // The guards are sorted by the temporary they check; `next` is the next one's.
        let mut guards = self.guards.iter().peekable();
        let mut next = guards.peek().map_or(usize::MAX, |g| g.value.0 as usize);
        for (i, op) in self.ops.iter().enumerate() {
            let v = match op {
                Op::Input(s) => inputs.get(*s),
                Op::Const(c) => c.get(),
                Op::Add(a, b) => t[a.0 as usize] + t[b.0 as usize],
                Op::Sub(a, b) => t[a.0 as usize] - t[b.0 as usize],
                Op::Mul(a, b) => t[a.0 as usize] * t[b.0 as usize],
                Op::Div(a, b) => t[a.0 as usize] / t[b.0 as usize],
                Op::Neg(a) => -t[a.0 as usize],
                Op::Call(f, args) => match self.kernel_func(op) {
                    Some(Func::Sin) => trig::sin_cos(t[args[0].0 as usize]).0,
                    Some(_) => trig::sin_cos(t[args[0].0 as usize]).1,
                    None => f.apply(|k| t[args[k].0 as usize]),
                },
            };
            t[i] = v;
            // A guard is checked as soon as its value exists, before anything divides by it;
            // written so that NaN fails too.
            while i == next {
                let g = guards.next().expect("`next` names a guard");
                if !g.side.holds(v, g.threshold) {
                    return Err(RunError::Guard(GuardFailure {
                        code: g.code,
                        meaning: g.meaning.clone(),
                        value: v,
                        side: g.side,
                        threshold: g.threshold,
                    }));
                }
                next = guards.peek().map_or(usize::MAX, |g| g.value.0 as usize);
            }
        }
        Ok(())
    }

    /// Counts the operations of the schedule.
    pub fn op_counts(&self) -> OpCounts {
        let mut c = OpCounts::default();
        for op in &self.ops {
            match op {
                Op::Input(_) | Op::Const(_) => {}
                Op::Add(..) | Op::Sub(..) => c.adds += 1,
                Op::Mul(..) => c.muls += 1,
                Op::Div(..) => c.divs += 1,
                Op::Neg(_) => c.negs += 1,
                Op::Call(Func::Sin | Func::Cos, _) => c.trig += 1,
                Op::Call(Func::Sqrt, _) => c.sqrts += 1,
                Op::Call(..) => c.other_calls += 1,
            }
        }
        c
    }

    /// The output with a name.
    pub fn output(&self, name: &str) -> Option<&Output> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// A plain-text listing, one op per line (stable: used by determinism checks).
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let inputs: Vec<&str> = self.inputs.iter().map(|k| signal_name(*k)).collect();
        let _ = writeln!(out, "fn {}({})", self.name, inputs.join(", "));
        for (i, op) in self.ops.iter().enumerate() {
            let _ = write!(out, "  t{i} = ");
            let _ = match op {
                Op::Input(s) => writeln!(out, "{}[{}]", signal_name(s.kind), s.index),
                Op::Const(c) => writeln!(out, "{}", crate::expr::number_text(c.get())),
                Op::Add(a, b) => writeln!(out, "t{} + t{}", a.0, b.0),
                Op::Sub(a, b) => writeln!(out, "t{} - t{}", a.0, b.0),
                Op::Mul(a, b) => writeln!(out, "t{} * t{}", a.0, b.0),
                Op::Div(a, b) => writeln!(out, "t{} / t{}", a.0, b.0),
                Op::Neg(a) => writeln!(out, "-t{}", a.0),
                Op::Call(f, args) => {
                    let a: Vec<String> = args.iter().map(|t| format!("t{}", t.0)).collect();
                    writeln!(out, "{}({})", f.name(), a.join(", "))
                }
            };
        }
        for g in &self.guards {
            let _ = writeln!(
                out,
                "  require t{} {} {:e}  // {}",
                g.value.0,
                g.side.operator(),
                g.threshold,
                g.meaning
            );
        }
        for o in &self.outputs {
            let v: Vec<String> = o.values.iter().map(|t| format!("t{}", t.0)).collect();
            let _ = writeln!(
                out,
                "  {}[{}x{}] = [{}]",
                o.name,
                o.rows,
                o.cols,
                v.join(", ")
            );
        }
        out
    }
}

/// The conventional name of a signal vector in signatures.
pub fn signal_name(kind: SignalKind) -> &'static str {
    match kind {
        SignalKind::Q => "q",
        SignalKind::Qd => "qd",
        SignalKind::Qdd => "qdd",
        SignalKind::Tau => "tau",
        SignalKind::Point => "p",
        SignalKind::State => "x",
        SignalKind::Reference => "x_ref",
        SignalKind::Feedforward => "g_ref",
    }
}
