//! Lowering expression DAGs to a straight-line [`Program`], with value numbering.

use rustc_hash::FxHashMap as HashMap;

use super::optimize::Factorizer;
use super::{Guard, Op, Output, Program, Shape, Side, Temp};
use crate::expr::{Angle, ExprId, ExprPool, Func, Node, Real, SignalKind, Symbol};

/// One named output before lowering: its type in emitted code, its size and its
/// expressions, row-major.
#[derive(Clone)]
pub struct OutputSpec {
    /// Name, e.g. `mass_matrix`.
    pub name: String,
    /// Scalar, vector or matrix, whatever the size (a 1-DOF mass matrix is still a matrix).
    pub shape: Shape,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The expressions, row-major.
    pub values: Vec<ExprId>,
}

impl OutputSpec {
    /// A number.
    pub fn scalar(name: &str, value: ExprId) -> Self {
        OutputSpec {
            name: name.into(),
            shape: Shape::Scalar,
            rows: 1,
            cols: 1,
            values: vec![value],
        }
    }
    /// A vector.
    pub fn vector(name: &str, values: Vec<ExprId>) -> Self {
        OutputSpec {
            name: name.into(),
            shape: Shape::Vector,
            rows: values.len(),
            cols: 1,
            values,
        }
    }
    /// A `rows × cols` matrix given row-major.
    pub fn matrix(name: &str, rows: usize, cols: usize, values: Vec<ExprId>) -> Self {
        assert_eq!(
            values.len(),
            rows * cols,
            "matrix `{name}` has the wrong number of entries"
        );
        OutputSpec {
            name: name.into(),
            shape: Shape::Matrix,
            rows,
            cols,
            values,
        }
    }
}

/// A guard before lowering: the function fails with `code` unless `value` lies strictly on
/// `side` of `threshold` (see [`Guard`]).
#[derive(Clone, Debug)]
pub struct GuardSpec {
    /// The guarded expression.
    pub value: ExprId,
    /// Which side of the threshold is admissible.
    pub side: Side,
    /// The bound.
    pub threshold: f64,
    /// The status code on failure (≥ 1).
    pub code: usize,
    /// What failing means, for messages.
    pub meaning: String,
}

impl GuardSpec {
    /// Requires `value > threshold`.
    pub fn above(value: ExprId, threshold: f64, code: usize, meaning: String) -> Self {
        Self {
            value,
            side: Side::Above,
            threshold,
            code,
            meaning,
        }
    }

    /// Requires `value < threshold`.
    pub fn below(value: ExprId, threshold: f64, code: usize, meaning: String) -> Self {
        Self {
            side: Side::Below,
            ..Self::above(value, threshold, code, meaning)
        }
    }
}

/// The outputs of one function before lowering.
#[derive(Clone)]
pub struct FunctionSpec {
    /// Function name.
    pub name: String,
    /// Doc text.
    pub doc: String,
    /// Input vectors, in signature order.
    pub inputs: Vec<SignalKind>,
    /// The model's joint count, which sets the inputs' lengths ([`SignalKind::len`]).
    pub dof: usize,
    /// The outputs.
    pub outputs: Vec<OutputSpec>,
    /// The conditions under which the outputs mean something.
    pub guards: Vec<GuardSpec>,
    /// See [`Program::fallible`].
    pub fallible: bool,
    /// See [`Program::failure`].
    pub failure: super::FailureKind,
    /// For one of several ways to compute the same function: which (e.g. `"ABA"`); empty
    /// when there is only one.
    pub variant: String,
}

impl FunctionSpec {
    /// A function that cannot fail (no guards), computed one way.
    pub fn infallible(
        name: &str,
        doc: impl Into<String>,
        inputs: Vec<SignalKind>,
        dof: usize,
        outputs: Vec<OutputSpec>,
    ) -> Self {
        FunctionSpec {
            name: name.into(),
            doc: doc.into(),
            inputs,
            dof,
            outputs,
            guards: Vec::new(),
            fallible: false,
            failure: super::FailureKind::SingularMassMatrix,
            variant: String::new(),
        }
    }
}

struct Lowering<'p> {
    pool: &'p ExprPool,
    /// How many products of the function divide by each denominator: shared denominators
    /// are inverted once and multiplied (one division instead of many).
    denominator_uses: HashMap<Vec<(ExprId, i32)>, usize>,
    /// In how many products of the function each pair of factors occurs together (see
    /// [`Lowering::multiply_out`]).
    pair_counts: HashMap<(Factor, Factor), usize>,
    /// Angle sums computed by one library call on q_a + q_b (the others come from the
    /// addition theorems); chosen by [`choose_direct_angles`].
    direct_angles: Vec<Angle>,
    ops: Vec<Op>,
    numbering: HashMap<Op, Temp>,
    /// The lowered value of each node as (temporary, negated): a negation is not emitted
    /// when the node is made; sums subtract the temporary, products carry the sign, and only
    /// a consumer that needs the value itself (an output, a guard, a call) emits `−t`. So a
    /// sum whose terms are all negative, or whose negation was lowered already, costs no
    /// extra operation.
    temps: Vec<Option<(Temp, bool)>>,
    /// Whether negations are deferred (see `temps`); off, every node's value is its
    /// temporary. `lower` tries both and keeps the cheaper program.
    defer_negation: bool,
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

    fn signed(&self, id: ExprId) -> (Temp, bool) {
        self.temps[id.index()].expect("children are lowered before parents")
    }

    /// The value of a node itself, with a negation emitted if it was deferred.
    fn temp(&mut self, id: ExprId) -> Temp {
        match self.signed(id) {
            (t, false) => t,
            (t, true) => self.emit(Op::Neg(t)),
        }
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
        if self.direct_angles.contains(&angle) {
            let mut parts = angle.joints().map(|k| Op::Input(Symbol::q(k)));
            let first = parts.next().expect("a sum has summands");
            let mut acc = self.emit(first);
            for p in parts {
                let t = self.emit(p);
                acc = self.emit(Op::Add(acc, t));
            }
            return self.emit(Op::Call(
                if sine { Func::Sin } else { Func::Cos },
                vec![acc],
            ));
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

    /// The lowered value of `−e` when that sum exists and was lowered already.
    fn negated_twin(&self, id: ExprId) -> Option<(Temp, bool)> {
        let Node::Sum { terms, constant } = self.pool.node(id) else {
            return None;
        };
        let negated = Node::Sum {
            terms: terms
                .iter()
                .map(|&(c, t)| (Real::new(-c.get()), t))
                .collect(),
            constant: Real::new(-constant.get()),
        };
        let twin = self.pool.find(&negated)?;
        self.temps[twin.index()]
    }

    /// The product of `tokens`, multiplied pairwise: first a pair whose product the program
    /// has already, then the pair that occurs together in the most products of the function
    /// ([`Lowering::pair_counts`]), the earliest pair on a tie. So `l_ik · l_jk · d_k⁻¹`
    /// reuses `l_jk · d_k⁻¹` wherever that was computed, one multiplication instead of two.
    fn multiply_out(&mut self, mut tokens: Vec<(Temp, Factor)>) -> Temp {
        while tokens.len() > 1 {
            let score = |i: usize, j: usize| {
                let (a, b) = (tokens[i].0.min(tokens[j].0), tokens[i].0.max(tokens[j].0));
                if self.numbering.contains_key(&Op::Mul(a, b)) {
                    usize::MAX
                } else {
                    pair_key(&tokens[i].1, &tokens[j].1)
                        .and_then(|k| self.pair_counts.get(&k).copied())
                        .unwrap_or(0)
                }
            };
            let mut best = (score(0, 1), 0, 1);
            for i in 0..tokens.len() {
                for j in i + 1..tokens.len() {
                    let s = score(i, j);
                    if s > best.0 {
                        best = (s, i, j);
                    }
                }
            }
            let (_, i, j) = best;
            let (tj, _) = tokens.remove(j);
            let (ti, _) = tokens.remove(i);
            let t = self.emit(Op::Mul(ti, tj));
            tokens.push((t, Factor::Computed));
        }
        tokens.pop().expect("a product has factors").0
    }

    /// The temporary of one node, and whether it holds the node's negation (deferred to
    /// the users; see [`Lowering::signed`]).
    fn lower_node(&mut self, id: ExprId) -> (Temp, bool) {
        let plain = |t: Temp| (t, false);
        match self.pool.node(id) {
            Node::Const(v) => plain(self.emit(Op::Const(*v))),
            Node::Symbol(s) => plain(self.emit(Op::Input(*s))),
            Node::Sin(a) => plain(self.trig(*a, true)),
            Node::Cos(a) => plain(self.trig(*a, false)),
            Node::Sum { terms, .. } if terms.len() > 1 && self.negated_twin(id).is_some() => {
                let (t, negated) = self.negated_twin(id).expect("checked");
                if self.defer_negation {
                    (t, !negated)
                } else {
                    plain(self.emit(Op::Neg(t)))
                }
            }
            Node::Sum { terms, constant } => {
                let parts = self.group_coefficients(terms);
                self.add_parts(parts, constant.get())
            }
            Node::Product(factors) => self.lower_product(factors),
            Node::Share(x) => self.signed(*x),
            Node::Call(f, args) => {
                let a: Vec<Temp> = args.iter().map(|&x| self.temp(x)).collect();
                plain(self.emit(Op::Call(*f, a)))
            }
        }
    }

    /// The terms of a sum as (coefficient, temporary), those whose coefficients share a
    /// magnitude added first and scaled once: a·x − a·y + b·z → a·(x − y) + b·z. Groups keep
    /// the order of their first term.
    fn group_coefficients(&mut self, terms: &[(Real, ExprId)]) -> Vec<(f64, Temp)> {
        let mut groups: Vec<(f64, Vec<(f64, Temp)>)> = Vec::new();
        for &(c, t) in terms.iter() {
            let (tt, negated) = self.signed(t);
            let c = if negated { -c.get() } else { c.get() };
            let t = tt;
            let magnitude = c.abs();
            match groups.iter_mut().find(|g| g.0 == magnitude) {
                Some(g) => g.1.push((c / magnitude, t)),
                None => groups.push((magnitude, vec![(c / magnitude, t)])),
            }
        }
        let mut parts: Vec<(f64, Temp)> = Vec::new();
        for (magnitude, members) in groups {
            if members.len() == 1 || magnitude == 1.0 {
                parts.extend(members.iter().map(|&(s, t)| (s * magnitude, t)));
                continue;
            }
            // Σ ±t, then one multiplication (a leading minus folds into the sign).
            let mut order = members;
            let negate = order.iter().all(|m| m.0 < 0.0);
            if negate {
                order.iter_mut().for_each(|m| m.0 = -m.0);
            }
            if let Some(k) = order.iter().position(|m| m.0 > 0.0) {
                let first = order.remove(k);
                order.insert(0, first);
            }
            let mut inner = None;
            for (s, t) in order {
                inner = Some(self.accumulate(inner, s, t));
            }
            let inner = inner.expect("a group has members");
            parts.push((if negate { -magnitude } else { magnitude }, inner));
        }
        parts
    }

    /// Σ cᵢ tᵢ + k, starting from a positive term when there is one, else from a positive
    /// constant (k − a·x, not −a·x + k): saves a negation. With neither, lowers −(sum) and
    /// returns `true`, the sign deferred to the users.
    fn add_parts(&mut self, mut parts: Vec<(f64, Temp)>, constant: f64) -> (Temp, bool) {
        let mut k = constant;
        let negated = self.defer_negation && k <= 0.0 && parts.iter().all(|&(c, _)| c < 0.0);
        if negated {
            k = -k;
            parts.iter_mut().for_each(|p| p.0 = -p.0);
        }
        let mut acc = None;
        if let Some(i) = parts.iter().position(|&(c, _)| c > 0.0) {
            let first = parts.remove(i);
            parts.insert(0, first);
        } else if k > 0.0 {
            acc = Some(self.constant(k));
            k = 0.0;
        }
        for (c, tt) in parts {
            acc = Some(self.accumulate(acc, c, tt));
        }
        let acc = acc.expect("a sum has terms");
        let t = if k > 0.0 {
            let kt = self.constant(k);
            self.emit(Op::Add(acc, kt))
        } else if k < 0.0 {
            let kt = self.constant(-k);
            self.emit(Op::Sub(acc, kt))
        } else {
            acc
        };
        (t, negated)
    }

    /// A product: the numerator's factors multiplied out ([`Lowering::multiply_out`]), a
    /// denominator shared with other products of the function inverted once and multiplied,
    /// any other divided; and whether the result is negated (odd powers of negated factors).
    fn lower_product(&mut self, factors: &[(ExprId, i32)]) -> (Temp, bool) {
        let mut tokens: Vec<(Temp, Factor)> = Vec::new();
        let mut denominator = None;
        let mut negated = false;
        for &(b, e) in factors.iter() {
            let (t, neg) = self.signed(b);
            negated ^= neg && e % 2 != 0;
            let p = self.power(t, e.unsigned_abs());
            if e > 0 {
                tokens.push((p, Factor::Power(b, e)));
            } else {
                denominator = Some(match denominator {
                    None => p,
                    Some(acc) => self.emit(Op::Mul(acc, p)),
                });
            }
        }
        let key = denominator_key(factors);
        let shared = self.denominator_uses.get(&key).copied().unwrap_or(0) > 1;
        let t = match denominator {
            None => self.multiply_out(tokens),
            Some(d) if shared => {
                let one = self.constant(1.0);
                let r = self.emit(Op::Div(one, d));
                tokens.push((r, Factor::Reciprocal(key)));
                self.multiply_out(tokens)
            }
            Some(d) if tokens.is_empty() => {
                let one = self.constant(1.0);
                self.emit(Op::Div(one, d))
            }
            Some(d) => {
                let n = self.multiply_out(tokens);
                self.emit(Op::Div(n, d))
            }
        };
        (t, negated)
    }
}

/// The cost of one sin or cos call in floating-point operations. On the ATmega328P a
/// `sinf` takes about 1 700 cycles against 140 for an `fmul` (12×); on x86-64 a libm `sin`
/// costs a few tens of cycles against one or two for a multiply. 12 is the stated model for
/// both targets.
pub const TRIG_COST: usize = 12;

/// Decides, for every angle sum A the function needs (as sin A and/or cos A), whether to call
/// sin/cos on q_a + q_b + … directly or to build it by the addition theorems from the
/// single-joint sines and cosines, whichever costs less under [`TRIG_COST`] given what the
/// function computes anyway. Deterministic: angles are visited by size, then by joint set.
fn choose_direct_angles(pool: &ExprPool, order: &[ExprId]) -> Vec<Angle> {
    use std::collections::BTreeMap;
    // angle → (needs sin, needs cos)
    let mut needed: BTreeMap<(usize, Angle), (bool, bool)> = BTreeMap::new();
    for &id in order {
        let (a, sine) = match pool.node(id) {
            Node::Sin(a) => (*a, true),
            Node::Cos(a) => (*a, false),
            _ => continue,
        };
        let e = needed.entry((a.len(), a)).or_insert((false, false));
        if sine {
            e.0 = true;
        } else {
            e.1 = true;
        }
    }
    // Single-joint calls the function makes anyway.
    let mut available: Vec<(Angle, bool)> = Vec::new();
    for (&(len, a), &(s, c)) in &needed {
        if len == 1 {
            if s {
                available.push((a, true));
            }
            if c {
                available.push((a, false));
            }
        }
    }
    let mut direct = Vec::new();
    for (&(len, a), &(s, c)) in &needed {
        if len < 2 {
            continue;
        }
        let twins = usize::from(s) + usize::from(c);
        let missing = a
            .joints()
            .flat_map(|k| [(Angle::joint(k), true), (Angle::joint(k), false)])
            .filter(|x| !available.contains(x))
            .count();
        // Products: 2 mul + 1 add per needed twin (per split level), plus the missing calls.
        let products = 3 * twins * (len - 1) + TRIG_COST * missing;
        let calls = TRIG_COST * twins + (len - 1);
        if calls < products {
            direct.push(a);
        } else {
            available.extend(
                a.joints()
                    .flat_map(|k| [(Angle::joint(k), true), (Angle::joint(k), false)]),
            );
        }
    }
    direct
}

/// A factor of a product as lowering multiplies it out: a base to a positive power, the
/// reciprocal of a shared denominator, or a partial product already computed.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Factor {
    Power(ExprId, i32),
    Reciprocal(Vec<(ExprId, i32)>),
    Computed,
}

/// The pair as a key of [`Lowering::pair_counts`] (ordered), or None for a partial product.
fn pair_key(a: &Factor, b: &Factor) -> Option<(Factor, Factor)> {
    if *a == Factor::Computed || *b == Factor::Computed {
        return None;
    }
    Some(if a <= b {
        (a.clone(), b.clone())
    } else {
        (b.clone(), a.clone())
    })
}

/// The factors of a product node as [`Lowering::multiply_out`] sees them.
fn product_tokens(
    factors: &[(ExprId, i32)],
    denominator_uses: &HashMap<Vec<(ExprId, i32)>, usize>,
) -> Vec<Factor> {
    let mut out: Vec<Factor> = factors
        .iter()
        .filter(|f| f.1 > 0)
        .map(|&(b, e)| Factor::Power(b, e))
        .collect();
    let key = denominator_key(factors);
    if !key.is_empty() && denominator_uses.get(&key).copied().unwrap_or(0) > 1 {
        out.push(Factor::Reciprocal(key));
    }
    out
}

fn denominator_key(factors: &[(ExprId, i32)]) -> Vec<(ExprId, i32)> {
    factors.iter().filter(|f| f.1 < 0).copied().collect()
}

/// Factors every output and guard (Horner form, [`Factorizer`]) and lowers the function. One
/// factorizer shared across a model's functions keeps their factored forms shared too.
pub fn factor_and_lower(
    pool: &mut ExprPool,
    factorizer: &mut Factorizer,
    mut spec: FunctionSpec,
) -> Program {
    for o in &mut spec.outputs {
        o.values = o
            .values
            .iter()
            .map(|&e| factorizer.factor(pool, e))
            .collect();
    }
    for g in &mut spec.guards {
        g.value = factorizer.factor(pool, g.value);
    }
    lower(pool, spec)
}

/// Lowers a function's outputs and guards to one program: with negations deferred to their
/// users and, for programs small enough that lowering twice costs little, also without; the
/// cheaper under [`super::OpCounts::cost`] is kept (the eager one on a tie).
pub fn lower(pool: &ExprPool, spec: FunctionSpec) -> Program {
    /// Above this many operations only the deferred lowering is made.
    const TRY_BOTH_BELOW: usize = 400;
    let deferred = lower_with(pool, &spec, true);
    if deferred.ops.len() >= TRY_BOTH_BELOW {
        return deferred;
    }
    let eager = lower_with(pool, &spec, false);
    if deferred.op_counts().cost() < eager.op_counts().cost() {
        deferred
    } else {
        eager
    }
}

/// One lowering: every node the outputs and guards reach, in id order (children first),
/// then the outputs and guards read off their temporaries, dead ops removed.
fn lower_with(pool: &ExprPool, spec: &FunctionSpec, defer_negation: bool) -> Program {
    let mut roots: Vec<ExprId> = spec
        .outputs
        .iter()
        .flat_map(|o| o.values.iter().copied())
        .collect();
    roots.extend(spec.guards.iter().map(|g| g.value));
    let order = pool.reachable(&roots);
    let denominator_uses = denominator_uses(pool, &order);
    let pair_counts = pair_counts(pool, &order, &denominator_uses);
    let direct_angles = choose_direct_angles(pool, &order);
    let mut l = Lowering {
        pool,
        denominator_uses,
        pair_counts,
        direct_angles,
        ops: Vec::new(),
        numbering: HashMap::default(),
        temps: vec![None; pool.len()],
        defer_negation,
    };
    for id in order {
        let t = l.lower_node(id);
        l.temps[id.index()] = Some(t);
    }
    let mut program = l.into_program(spec);
    remove_dead_ops(&mut program);
    program
}

/// How many products of `order` divide by each denominator (see
/// [`Lowering::denominator_uses`]).
fn denominator_uses(pool: &ExprPool, order: &[ExprId]) -> HashMap<Vec<(ExprId, i32)>, usize> {
    let mut uses = HashMap::default();
    for &id in order {
        if let Node::Product(factors) = pool.node(id) {
            let key = denominator_key(factors);
            if !key.is_empty() {
                *uses.entry(key).or_insert(0) += 1;
            }
        }
    }
    uses
}

/// In how many products of three or more factors of `order` each pair of factors occurs
/// together (see [`Lowering::pair_counts`]).
fn pair_counts(
    pool: &ExprPool,
    order: &[ExprId],
    denominator_uses: &HashMap<Vec<(ExprId, i32)>, usize>,
) -> HashMap<(Factor, Factor), usize> {
    let mut counts: HashMap<(Factor, Factor), usize> = HashMap::default();
    for &id in order {
        if let Node::Product(factors) = pool.node(id) {
            let fs = product_tokens(factors, denominator_uses);
            if fs.len() < 3 {
                continue;
            }
            for i in 0..fs.len() {
                for j in i + 1..fs.len() {
                    if let Some(k) = pair_key(&fs[i], &fs[j]) {
                        *counts.entry(k).or_insert(0) += 1;
                    }
                }
            }
        }
    }
    counts
}

impl Lowering<'_> {
    /// The program of `spec` from the lowered nodes: outputs and guards as temporaries, the
    /// guards in temporary order (an output or guard whose negation was deferred gets its
    /// negation here).
    fn into_program(mut self, spec: &FunctionSpec) -> Program {
        let outputs = spec
            .outputs
            .iter()
            .map(|o| Output {
                name: o.name.clone(),
                shape: o.shape,
                rows: o.rows,
                cols: o.cols,
                values: o.values.iter().map(|&v| self.temp(v)).collect(),
            })
            .collect();
        let mut guards: Vec<Guard> = spec
            .guards
            .iter()
            .map(|g| Guard {
                value: self.temp(g.value),
                side: g.side,
                threshold: g.threshold,
                code: g.code,
                meaning: g.meaning.clone(),
            })
            .collect();
        guards.sort_by_key(|g| g.value);
        let mut p = Program {
            name: spec.name.clone(),
            doc: spec.doc.clone(),
            inputs: spec.inputs.clone(),
            dof: spec.dof,
            ops: self.ops,
            outputs,
            guards,
            fallible: spec.fallible,
            failure: spec.failure,
            trig: None,
        };
        p.choose_trig_kernel();
        p
    }
}

/// The final pass over a chosen program (`factor_sums` in `factor.rs`): common factors of
/// its sums pulled out and its sums added pairwise. Run once per emitted function, after
/// the forms and variants were compared (it changes counts by a few per cent at most, and
/// running it on every candidate cost a quarter of the UR5's generation time).
///
/// A rewrite can leave a product used once that was shared (its other user rewritten) or
/// make two temporaries equal, exposing more: repeated while anything is saved, up to four
/// rounds. Not for programs of over `REFINE_UP_TO` operations (chains of over a dozen
/// joints): there a round costs about a tenth of a second and saved 0.3 % (the 30-joint
/// chain's linearize: 360 660 -> 359 660 ops).
///
/// Then the statements are put in the order that keeps few values live
/// ([`super::schedule::schedule`]), for every program.
pub fn refine(program: &mut Program) {
    const REFINE_UP_TO: usize = 50_000;
    if program.ops.len() <= REFINE_UP_TO {
        for _ in 0..4 {
            let Some(saved) = super::factor::factor_sums(program) else {
                break;
            };
            remove_dead_ops(program);
            if !saved {
                break;
            }
        }
    }
    super::schedule::schedule(program);
}

/// The name of the function [`aba_derivatives`] makes. The emitters print it as a call of
/// `linearize` and a copy of the blocks (the same ops, so the same bits, without a second
/// copy of the model's largest function in every header).
pub const ABA_DERIVATIVES: &str = "aba_derivatives";

/// `aba_derivatives` from the lowered `linearize`: the blocks of A and B that are not
/// constant, ∂q̈/∂q, ∂q̈/∂q̇ and M⁻¹ (what Pinocchio's `computeABADerivatives` gives), as the
/// same ops with the constant blocks' zeros and ones dropped. Lowering it as a function of
/// its own would repeat the model's most expensive lowering for the same program.
pub fn aba_derivatives(linearize: &Program) -> Program {
    let n = linearize.dof;
    let (a, b) = (&linearize.outputs[0].values, &linearize.outputs[1].values);
    let block = |name: &str, at: &dyn Fn(usize, usize) -> Temp| Output {
        name: name.into(),
        shape: Shape::Matrix,
        rows: n,
        cols: n,
        values: (0..n * n).map(|e| at(e / n, e % n)).collect(),
    };
    let mut p = linearize.clone();
    p.name = ABA_DERIVATIVES.into();
    p.doc = "The derivatives of the forward dynamics q̈(q, q̇, τ) at any state and input, as Pinocchio's `computeABADerivatives` gives them: `dqdd_dq` = ∂q̈/∂q, `dqdd_dqd` = ∂q̈/∂q̇ (with the viscous friction) and `minv` = M⁻¹ = ∂q̈/∂τ, each N×N row-major; `linearize`'s A and B without their constant blocks. Coulomb friction is left out, as in `linearize`. Fails (status 1) where M is singular.".into();
    p.outputs = vec![
        block("dqdd_dq", &|i, j| a[(n + i) * 2 * n + j]),
        block("dqdd_dqd", &|i, j| a[(n + i) * 2 * n + n + j]),
        block("minv", &|i, j| b[(n + i) * n + j]),
    ];
    remove_dead_ops(&mut p);
    super::schedule::schedule(&mut p);
    p
}

/// Drops ops no output or guard needs (e.g. a negation whose users subtract its operand
/// instead) and renumbers the rest, keeping their order.
fn remove_dead_ops(p: &mut Program) {
    let mut live = vec![false; p.ops.len()];
    let mut stack: Vec<Temp> = p
        .outputs
        .iter()
        .flat_map(|o| o.values.iter().copied())
        .chain(p.guards.iter().map(|g| g.value))
        .collect();
    while let Some(t) = stack.pop() {
        if std::mem::replace(&mut live[t.0 as usize], true) {
            continue;
        }
        p.ops[t.0 as usize].for_each_operand(|x| stack.push(x));
    }
    if live.iter().all(|&l| l) {
        return;
    }
    let mut new_index = vec![Temp(u32::MAX); p.ops.len()];
    let mut ops = Vec::with_capacity(p.ops.len());
    for (i, op) in p.ops.iter().enumerate() {
        if live[i] {
            new_index[i] = Temp(ops.len() as u32);
            ops.push(op.map_operands(|t| new_index[t.0 as usize]));
        }
    }
    p.renumber(ops, &new_index);
}
