//! Lowering expression DAGs to a straight-line [`Program`], with value numbering.

use std::collections::HashMap;

use super::{Guard, Op, Output, Program, Shape, Temp};
use crate::expr::{Angle, ExprId, ExprPool, Func, Node, Real, SignalKind, Symbol};

/// The outputs of one function before lowering.
pub struct FunctionSpec {
    /// Function name.
    pub name: String,
    /// Doc text.
    pub doc: String,
    /// Input vectors, in signature order.
    pub inputs: Vec<SignalKind>,
    /// (name, rows, cols, row-major expressions).
    pub outputs: Vec<(String, usize, usize, Vec<ExprId>)>,
    /// (expression, threshold, pivot, meaning): the program fails unless expression > threshold.
    pub guards: Vec<(ExprId, f64, usize, String)>,
    /// See [`Program::fallible`].
    pub fallible: bool,
}

struct Lowering<'p> {
    pool: &'p ExprPool,
    /// How many products of the function divide by each denominator: shared denominators
    /// are inverted once and multiplied (one division instead of many).
    denominator_uses: HashMap<Vec<(ExprId, i32)>, usize>,
    ops: Vec<Op>,
    numbering: HashMap<Op, Temp>,
    temps: Vec<Option<Temp>>,
}

impl Lowering<'_> {
    fn emit(&mut self, op: Op) -> Temp {
        let op = match op {
            // Commutative ops in a canonical operand order, so a·b and b·a number alike.
            Op::Add(a, b) if b < a => Op::Add(b, a),
            Op::Mul(a, b) if b < a => Op::Mul(b, a),
            other => other,
        };
        if let Some(&t) = self.numbering.get(&op) {
            return t;
        }
        let t = Temp(self.ops.len() as u32);
        self.ops.push(op.clone());
        self.numbering.insert(op, t);
        t
    }

    fn constant(&mut self, v: f64) -> Temp {
        self.emit(Op::Const(Real::new(v)))
    }

    fn temp(&self, id: ExprId) -> Temp {
        self.temps[id.index()].expect("children are lowered before parents")
    }

    /// `acc + c · t` (acc = None means "nothing yet").
    fn accumulate(&mut self, acc: Option<Temp>, c: f64, t: Temp) -> Temp {
        match acc {
            None => {
                if c == 1.0 {
                    t
                } else if c == -1.0 {
                    self.emit(Op::Neg(t))
                } else {
                    let k = self.constant(c);
                    self.emit(Op::Mul(k, t))
                }
            }
            Some(a) => {
                if c == 1.0 {
                    self.emit(Op::Add(a, t))
                } else if c == -1.0 {
                    self.emit(Op::Sub(a, t))
                } else if c < 0.0 {
                    let k = self.constant(-c);
                    let m = self.emit(Op::Mul(k, t));
                    self.emit(Op::Sub(a, m))
                } else {
                    let k = self.constant(c);
                    let m = self.emit(Op::Mul(k, t));
                    self.emit(Op::Add(a, m))
                }
            }
        }
    }

    /// `base ^ n` for n ≥ 1 by repeated squaring.
    fn power(&mut self, base: Temp, n: u32) -> Temp {
        match n {
            1 => base,
            _ if n % 2 == 0 => {
                let h = self.power(base, n / 2);
                self.emit(Op::Mul(h, h))
            }
            _ => {
                let h = self.power(base, n - 1);
                self.emit(Op::Mul(h, base))
            }
        }
    }

    /// sin or cos of an angle sum, built from the single-joint sines and cosines by the
    /// addition theorems (sin(A + b) = sA·cb + cA·sb, cos(A + b) = cA·cb − sA·sb), so a
    /// function calls at most one sin and one cos per joint.
    fn trig(&mut self, angle: Angle, sine: bool) -> Temp {
        if angle.len() == 1 {
            let k = angle.joints().next().expect("one joint");
            let q = self.emit(Op::Input(Symbol::q(k)));
            return self.emit(Op::Call(if sine { Func::Sin } else { Func::Cos }, vec![q]));
        }
        let (rest, last) = angle.split_last();
        let (sa, ca) = (self.trig(rest, true), self.trig(rest, false));
        let last = Angle::joint(last);
        let (sb, cb) = (self.trig(last, true), self.trig(last, false));
        if sine {
            let x = self.emit(Op::Mul(sa, cb));
            let y = self.emit(Op::Mul(ca, sb));
            self.emit(Op::Add(x, y))
        } else {
            let x = self.emit(Op::Mul(ca, cb));
            let y = self.emit(Op::Mul(sa, sb));
            self.emit(Op::Sub(x, y))
        }
    }

    fn lower_node(&mut self, id: ExprId) -> Temp {
        match self.pool.node(id) {
            Node::Const(v) => self.emit(Op::Const(*v)),
            Node::Symbol(s) => self.emit(Op::Input(*s)),
            Node::Sin(a) => self.trig(*a, true),
            Node::Cos(a) => self.trig(*a, false),
            Node::Sum { terms, constant } => {
                // Start from a positive term when there is one: saves a negation.
                let mut order: Vec<(f64, ExprId)> = terms.iter().map(|&(c, t)| (c.get(), t)).collect();
                if let Some(k) = order.iter().position(|&(c, _)| c > 0.0) {
                    let first = order.remove(k);
                    order.insert(0, first);
                }
                let mut acc = None;
                for (c, t) in order {
                    let tt = self.temp(t);
                    acc = Some(self.accumulate(acc, c, tt));
                }
                let k = constant.get();
                let acc = acc.expect("a sum has terms");
                if k > 0.0 {
                    let kt = self.constant(k);
                    self.emit(Op::Add(acc, kt))
                } else if k < 0.0 {
                    let kt = self.constant(-k);
                    self.emit(Op::Sub(acc, kt))
                } else {
                    acc
                }
            }
            Node::Product(factors) => {
                let mut numerator = None;
                let mut denominator = None;
                for &(b, e) in factors.iter() {
                    let p = self.power(self.temp(b), e.unsigned_abs());
                    let slot = if e > 0 { &mut numerator } else { &mut denominator };
                    *slot = Some(match *slot {
                        None => p,
                        Some(acc) => self.emit(Op::Mul(acc, p)),
                    });
                }
                let shared = self.denominator_uses.get(&denominator_key(factors)).copied().unwrap_or(0) > 1;
                match (numerator, denominator) {
                    (Some(n), None) => n,
                    (Some(n), Some(d)) if shared => {
                        let one = self.constant(1.0);
                        let r = self.emit(Op::Div(one, d));
                        self.emit(Op::Mul(n, r))
                    }
                    (Some(n), Some(d)) => self.emit(Op::Div(n, d)),
                    (None, Some(d)) => {
                        let one = self.constant(1.0);
                        self.emit(Op::Div(one, d))
                    }
                    (None, None) => unreachable!("a product has factors"),
                }
            }
            Node::Call(f, args) => {
                let a: Vec<Temp> = args.iter().map(|&x| self.temp(x)).collect();
                self.emit(Op::Call(*f, a))
            }
        }
    }
}

/// Outputs that are matrices whatever their size (a 1-DOF mass matrix is still 1×1).
fn name_is_matrix(name: &str) -> bool {
    matches!(name, "mass_matrix" | "coriolis_matrix" | "gravity_jacobian" | "dq" | "dqd" | "A" | "B" | "end_effector_jacobian")
}

/// Outputs that are numbers.
fn name_is_scalar(name: &str) -> bool {
    name.ends_with("energy") || name == "lagrangian"
}

fn denominator_key(factors: &[(ExprId, i32)]) -> Vec<(ExprId, i32)> {
    factors.iter().filter(|f| f.1 < 0).copied().collect()
}

/// Lowers a function's outputs and guards to one program.
pub fn lower(pool: &ExprPool, spec: FunctionSpec) -> Program {
    let mut roots: Vec<ExprId> = spec.outputs.iter().flat_map(|o| o.3.iter().copied()).collect();
    roots.extend(spec.guards.iter().map(|g| g.0));
    let order = pool.reachable(&roots);
    let mut denominator_uses = HashMap::new();
    for &id in &order {
        if let Node::Product(factors) = pool.node(id) {
            let key = denominator_key(factors);
            if !key.is_empty() {
                *denominator_uses.entry(key).or_insert(0) += 1;
            }
        }
    }
    let mut l = Lowering { pool, denominator_uses, ops: Vec::new(), numbering: HashMap::new(), temps: vec![None; pool.len()] };
    for id in order {
        let t = l.lower_node(id);
        l.temps[id.index()] = Some(t);
    }
    let outputs = spec
        .outputs
        .iter()
        .map(|(name, rows, cols, values)| Output {
            name: name.clone(),
            shape: if *cols > 1 || name_is_matrix(name) {
                Shape::Matrix
            } else if *rows == 1 && name_is_scalar(name) {
                Shape::Scalar
            } else {
                Shape::Vector
            },
            rows: *rows,
            cols: *cols,
            values: values.iter().map(|&v| l.temp(v)).collect(),
        })
        .collect();
    let mut guards: Vec<Guard> = spec
        .guards
        .iter()
        .map(|(e, threshold, pivot, meaning)| Guard {
            value: l.temp(*e),
            threshold: *threshold,
            pivot: *pivot,
            meaning: meaning.clone(),
        })
        .collect();
    guards.sort_by_key(|g| g.value);
    Program { name: spec.name, doc: spec.doc, inputs: spec.inputs, ops: l.ops, outputs, guards, fallible: spec.fallible }
}
