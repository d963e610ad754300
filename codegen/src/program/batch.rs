//! A program run on [`LANES`] input sets at once: the interpreter's loop amortised over
//! several independent evaluations (the joint runs of a step test, say).
//!
//! [`Batch::new`] reorders the program's arithmetic into runs of one kind of op whose
//! operands are all computed (a list schedule that always takes the kind with the most ready
//! ops), so the loop dispatches once per run instead of once per op, and each op works on a
//! row of [`LANES`] values that the compiler vectorises. Constants are written into the
//! scratch once. Every op computes exactly what [`Program::run`] computes with the same
//! operands (only independent ops change order), so each lane's result equals the scalar
//! interpreter's to the bit; guards are checked after the run, in the program's order, so a
//! failing lane reports the guard the scalar interpreter would have stopped at.

use super::{GuardFailure, Op, Program, RunError};
use crate::expr::{Func, Symbol};

/// Input sets per batch.
pub const LANES: usize = 8;

/// One row of the scratch: a temporary's value in every lane.
pub type Row = [f64; LANES];

/// One op of a run: its destination row and operand rows (a one-operand op names its
/// operand twice).
type Step = (u32, [u32; 2]);

/// A run of ops of one kind.
type RunOfOps = (Kind, Vec<Step>);

/// The kind of a run of ops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    Call(Func),
}

/// A program prepared for batched runs. See the module documentation.
#[derive(Clone, Debug)]
pub struct Batch {
    len: usize,
    inputs: Vec<(u32, Symbol)>,
    consts: Vec<(u32, f64)>,
    /// The sines and cosines from the `sincos` kernel ([`super::trig`]), computed once per
    /// angle before the runs: (the angle's row, [the sine's row, the cosine's row]).
    kernel: Vec<(u32, [Option<u32>; 2])>,
    /// Runs of one kind: (destination, operands) per op.
    runs: Vec<RunOfOps>,
    first_output: Vec<u32>,
    /// The row of each of the program's guards, in its order.
    guards: Vec<u32>,
    program: Program,
}

/// The kind and operands of an arithmetic op; `None` for inputs and constants.
fn arithmetic(op: &Op) -> Option<(Kind, Vec<u32>)> {
    let (kind, args) = match op {
        Op::Input(_) | Op::Const(_) => return None,
        Op::Add(a, b) => (Kind::Add, vec![a.0, b.0]),
        Op::Sub(a, b) => (Kind::Sub, vec![a.0, b.0]),
        Op::Mul(a, b) => (Kind::Mul, vec![a.0, b.0]),
        Op::Div(a, b) => (Kind::Div, vec![a.0, b.0]),
        Op::Neg(a) => (Kind::Neg, vec![a.0]),
        Op::Call(f, args) => (Kind::Call(*f), args.iter().map(|t| t.0).collect()),
    };
    Some((kind, args))
}

impl Batch {
    /// The batched form of `program` (calls of at most two arguments, as every library
    /// function has).
    pub fn new(program: &Program) -> Self {
        let ops = &program.ops;
        let (mut inputs, mut consts) = (Vec::new(), Vec::new());
        let mut kernel: Vec<(u32, [Option<u32>; 2])> = Vec::new();
        let mut arith: Vec<Option<(Kind, Vec<u32>)>> = Vec::with_capacity(ops.len());
        for (i, op) in ops.iter().enumerate() {
            match op {
                Op::Input(s) => inputs.push((i as u32, *s)),
                Op::Const(c) => consts.push((i as u32, c.get())),
                _ => {}
            }
            // The kernel's sines and cosines are computed before the runs, not scheduled.
            if let (Some(f), Op::Call(_, args)) = (program.kernel_func(op), op) {
                let angle = args[0].0;
                let at = kernel
                    .iter()
                    .position(|(a, _)| *a == angle)
                    .unwrap_or_else(|| {
                        kernel.push((angle, [None; 2]));
                        kernel.len() - 1
                    });
                kernel[at].1[usize::from(f == Func::Cos)] = Some(i as u32);
                arith.push(None);
            } else {
                arith.push(arithmetic(op));
            }
        }
        let mut batch = Batch {
            len: ops.len(),
            inputs,
            consts,
            kernel,
            runs: list_schedule(&arith),
            first_output: program.outputs[0].values.iter().map(|t| t.0).collect(),
            guards: program.guards.iter().map(|g| g.value.0).collect(),
            program: program.clone(),
        };
        batch.compact();
        batch
    }

    /// Renumbers the temporaries into as few rows as the schedule needs: a row is reused
    /// once its value's last reader has run, so the scratch stays in the fastest cache.
    /// Inputs, constants, outputs and guarded values keep a row of their own.
    fn compact(&mut self) {
        let mut slot = vec![u32::MAX; self.len];
        let mut next = 0u32;
        let mut pinned = vec![false; self.len];
        let kernel_rows = self
            .kernel
            .iter()
            .flat_map(|(_, rows)| rows.iter().flatten());
        for &t in self
            .inputs
            .iter()
            .map(|(t, _)| t)
            .chain(self.consts.iter().map(|(t, _)| t))
            .chain(kernel_rows)
        {
            slot[t as usize] = next;
            next += 1;
            pinned[t as usize] = true;
        }
        for &t in self.first_output.iter().chain(&self.guards) {
            pinned[t as usize] = true;
        }
        let mut last_use = vec![usize::MAX; self.len];
        let order = self.runs.iter().flat_map(|(_, run)| run.iter());
        for (k, (_, args)) in order.enumerate() {
            for &a in args {
                last_use[a as usize] = k;
            }
        }
        let mut free: Vec<u32> = Vec::new();
        let mut k = 0;
        for (_, run) in &mut self.runs {
            for (d, args) in run.iter_mut() {
                for i in 0..2 {
                    let a = args[i] as usize;
                    let seen = i == 1 && args[0] == args[1];
                    if !pinned[a] && last_use[a] == k && !seen {
                        free.push(slot[a]);
                    }
                }
                *args = args.map(|a| slot[a as usize]);
                let dest = *d as usize;
                slot[dest] = match free.pop() {
                    Some(s) if !pinned[dest] => s,
                    other => {
                        free.extend(other);
                        next += 1;
                        next - 1
                    }
                };
                *d = slot[dest];
                k += 1;
            }
        }
        let renumber = |t: &mut u32| *t = slot[*t as usize];
        self.inputs.iter_mut().for_each(|(t, _)| renumber(t));
        self.consts.iter_mut().for_each(|(t, _)| renumber(t));
        for (angle, rows) in &mut self.kernel {
            renumber(angle);
            rows.iter_mut().flatten().for_each(renumber);
        }
        self.first_output.iter_mut().for_each(renumber);
        self.guards.iter_mut().for_each(renumber);
        self.len = next as usize;
    }

    /// The program it runs.
    pub fn program(&self) -> &Program {
        &self.program
    }

    /// A scratch for [`Batch::run_first`], constants in place.
    pub fn scratch(&self) -> Vec<Row> {
        let mut t = vec![[0.0; LANES]; self.len];
        for &(i, c) in &self.consts {
            t[i as usize] = [c; LANES];
        }
        t
    }

    /// Runs every lane, input element `s` of lane `l` being `input(s)[l]`, and writes the
    /// first output: element `k` of lane `l` is `out[k][l]`. Returns each lane's first failing
    /// guard (in the program's order), `None` where all hold.
    pub fn run_first(
        &self,
        input: impl Fn(Symbol) -> Row,
        scratch: &mut [Row],
        out: &mut [Row],
    ) -> [Option<RunError>; LANES] {
        for &(i, s) in &self.inputs {
            scratch[i as usize] = input(s);
        }
        for &(angle, [sin, cos]) in &self.kernel {
            let (s, c) = super::trig::sin_cos_lanes(&scratch[angle as usize]);
            if let Some(d) = sin {
                scratch[d as usize] = s;
            }
            if let Some(d) = cos {
                scratch[d as usize] = c;
            }
        }
        for (kind, run) in &self.runs {
            execute(*kind, run, scratch);
        }
        for (o, &t) in out.iter_mut().zip(&self.first_output) {
            *o = scratch[t as usize];
        }
        // Almost always every guard holds in every lane: checked row by row first.
        let all_hold = self
            .program
            .guards
            .iter()
            .zip(&self.guards)
            .all(|(g, &row)| {
                scratch[row as usize]
                    .iter()
                    .all(|&v| g.side.holds(v, g.threshold))
            });
        if all_hold {
            return std::array::from_fn(|_| None);
        }
        std::array::from_fn(|l| self.failed_guard(scratch, l))
    }

    /// The first guard lane `l` fails, as the scalar interpreter reports it.
    fn failed_guard(&self, scratch: &[Row], l: usize) -> Option<RunError> {
        let (g, &row) = self
            .program
            .guards
            .iter()
            .zip(&self.guards)
            .find(|(g, &row)| !g.side.holds(scratch[row as usize][l], g.threshold))?;
        Some(RunError::Guard(GuardFailure {
            code: g.code,
            meaning: g.meaning.clone(),
            value: scratch[row as usize][l],
            side: g.side,
            threshold: g.threshold,
        }))
    }
}

/// Runs one run of ops of one kind over all lanes.
fn execute(kind: Kind, run: &[Step], t: &mut [Row]) {
    let lanes = |f: &dyn Fn(usize) -> f64| -> Row { std::array::from_fn(f) };
    macro_rules! binary {
        ($op:tt) => {
            for &(d, [a, b]) in run {
                let (x, y) = (t[a as usize], t[b as usize]);
                t[d as usize] = std::array::from_fn(|l| x[l] $op y[l]);
            }
        };
    }
    match kind {
        Kind::Add => binary!(+),
        Kind::Sub => binary!(-),
        Kind::Mul => binary!(*),
        Kind::Div => binary!(/),
        Kind::Neg => {
            for &(d, [a, _]) in run {
                let x = t[a as usize];
                t[d as usize] = std::array::from_fn(|l| -x[l]);
            }
        }
        Kind::Call(f) => {
            for &(d, [a, b]) in run {
                let (x, y) = (t[a as usize], t[b as usize]);
                t[d as usize] = lanes(&|l| f.apply(|k| if k == 0 { x[l] } else { y[l] }));
            }
        }
    }
}

/// The list schedule: repeatedly every ready op of the kind with the most ready ops, as one
/// run (ties to the kind first seen, so the schedule is deterministic).
fn list_schedule(arith: &[Option<(Kind, Vec<u32>)>]) -> Vec<RunOfOps> {
    let n = arith.len();
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut pending = vec![0usize; n];
    for (i, a) in arith.iter().enumerate() {
        for &o in a.iter().flat_map(|(_, args)| args) {
            if arith[o as usize].is_some() {
                users[o as usize].push(i);
                pending[i] += 1;
            }
        }
    }
    let mut ready: Vec<(Kind, Vec<usize>)> = Vec::new();
    let make_ready = |ready: &mut Vec<(Kind, Vec<usize>)>, i: usize| {
        let kind = arith[i].as_ref().expect("arithmetic").0;
        match ready.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, list)) => list.push(i),
            None => ready.push((kind, vec![i])),
        }
    };
    for i in 0..n {
        if arith[i].is_some() && pending[i] == 0 {
            make_ready(&mut ready, i);
        }
    }
    let mut runs = Vec::new();
    while let Some(best) = (0..ready.len())
        .filter(|&k| !ready[k].1.is_empty())
        .max_by_key(|&k| (ready[k].1.len(), std::cmp::Reverse(k)))
    {
        let kind = ready[best].0;
        let batch = std::mem::take(&mut ready[best].1);
        let run = batch
            .iter()
            .map(|&i| {
                let args = &arith[i].as_ref().expect("arithmetic").1;
                let arg = |k: usize| args.get(k).or(args.first()).copied().unwrap_or(0);
                (i as u32, [arg(0), arg(1)])
            })
            .collect();
        for &i in &batch {
            for &u in &users[i] {
                pending[u] -= 1;
                if pending[u] == 0 {
                    make_ready(&mut ready, u);
                }
            }
        }
        runs.push((kind, run));
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::Inputs;

    /// Each lane of a batched forward-dynamics run equals the scalar interpreter to the bit.
    #[test]
    fn lanes_equal_the_scalar_interpreter() {
        let text = include_str!("../../../models/planar2.ron");
        let model = crate::model::Model::parse(text, "models/planar2.ron").expect("a valid model");
        let a = crate::analyze(model);
        let fd = a.functions.get("forward_dynamics").expect("fd");
        let batch = Batch::new(fd);
        let state = |s: Symbol, l: usize| {
            let k = s.index as f64;
            0.3 * l as f64 - 0.7 * k + [0.1, 0.2, 0.0, -0.4][(s.kind as usize).min(3)]
        };
        let mut scratch = batch.scratch();
        let mut out = vec![[0.0; LANES]; 2];
        let failed = batch.run_first(
            |s| std::array::from_fn(|l| state(s, l)),
            &mut scratch,
            &mut out,
        );
        for l in 0..LANES {
            assert!(failed[l].is_none());
            let v = |kind: crate::expr::SignalKind| -> Vec<f64> {
                (0..2)
                    .map(|i| {
                        state(
                            Symbol {
                                kind,
                                index: i as u16,
                            },
                            l,
                        )
                    })
                    .collect()
            };
            use crate::expr::SignalKind as S;
            let (q, qd, tau) = (v(S::Q), v(S::Qd), v(S::Tau));
            let scalar = fd
                .run(&Inputs {
                    q: &q,
                    qd: &qd,
                    tau: &tau,
                    ..Default::default()
                })
                .expect("no guard fails")
                .remove(0);
            for k in 0..2 {
                assert_eq!(out[k][l].to_bits(), scalar[k].to_bits(), "lane {l}, q̈{k}");
            }
        }
    }
}
