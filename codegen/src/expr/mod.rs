//! The symbolic core: a hash-consed expression DAG in one arena.
//!
//! An [`ExprPool`] owns every node; an [`ExprId`] is a 32-bit handle into it. Nodes are
//! interned, so structurally equal expressions have equal ids, and children are always created
//! before their parents, so the node vector is in dependency order (walking it forwards is a
//! valid evaluation schedule). The constructors in [`build`] keep sums and products in a
//! canonical n-ary form (flattened, sorted by id, like terms merged, constants folded).
//!
//! This module knows nothing about RON, mechanics or output languages.
//!
//! **Architecture invariant:** no hash-map iteration order is ever observed. Maps here are
//! only used for lookups (interning and memoisation); everything that reaches an output is
//! ordered by id, and ids are handed out in construction order, which is deterministic.

mod build;
mod diff;
mod display;
mod eval;
mod simplify;

use rustc_hash::FxHashMap as HashMap;

pub(crate) use display::number as number_text;
pub use display::Names;
pub(crate) use display::{Notation, Precedence, Printer};
pub use simplify::Normalizer;

/// A handle to a node of an [`ExprPool`]. Only meaningful for the pool that made it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExprId(u32);

impl ExprId {
    /// The position of the node in its pool.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Which vector of the model's signals a [`Symbol`] belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SignalKind {
    /// Joint position q (rad or m).
    Q,
    /// Joint velocity q̇.
    Qd,
    /// Joint acceleration q̈.
    Qdd,
    /// Joint effort τ (N·m or N).
    Tau,
    /// A Cartesian point (m), e.g. the target of inverse kinematics.
    Point,
    /// The measured state x = [q; q̇] (2N).
    State,
    /// The reference state x_ref = [q_ref; q̇_ref] (2N).
    Reference,
    /// A cached feedforward input, G(q_ref) (N).
    Feedforward,
}

impl SignalKind {
    /// The length of the vector for a model with `dof` joints.
    pub fn len(self, dof: usize) -> usize {
        match self {
            SignalKind::Point => 3,
            SignalKind::State | SignalKind::Reference => 2 * dof,
            _ => dof,
        }
    }
}

/// A free variable: element `index` of a signal vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Symbol {
    /// The signal vector.
    pub kind: SignalKind,
    /// The element, counted from 0.
    pub index: u16,
}

impl Symbol {
    /// Joint position `i`.
    pub fn q(i: usize) -> Self {
        Self {
            kind: SignalKind::Q,
            index: i as u16,
        }
    }
    /// Joint velocity `i`.
    pub fn qd(i: usize) -> Self {
        Self {
            kind: SignalKind::Qd,
            index: i as u16,
        }
    }
    /// Joint acceleration `i`.
    pub fn qdd(i: usize) -> Self {
        Self {
            kind: SignalKind::Qdd,
            index: i as u16,
        }
    }
    /// Joint effort `i`.
    pub fn tau(i: usize) -> Self {
        Self {
            kind: SignalKind::Tau,
            index: i as u16,
        }
    }
}

/// A sum of joint angles q_a + q_b + …, as a set of joint indices (at most 64 joints).
///
/// Rotations about parallel axes compose by adding angles, so the kinematics of a pitch–pitch
/// chain naturally contains sin(q2 + q3); keeping that as one atom keeps M and G compact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Angle(u64);

impl Angle {
    /// The angle of one joint.
    pub fn joint(k: usize) -> Self {
        assert!(k < 64, "at most 64 joints");
        Angle(1 << k)
    }
    /// The sum of two disjoint angle sets.
    pub fn plus(self, other: Angle) -> Self {
        debug_assert!(self.0 & other.0 == 0, "angle sets overlap");
        Angle(self.0 | other.0)
    }
    /// True when q_k is one of the summands.
    pub fn contains(self, k: usize) -> bool {
        k < 64 && self.0 & (1 << k) != 0
    }
    /// The joints summed, ascending.
    pub fn joints(self) -> impl Iterator<Item = usize> {
        (0..64).filter(move |&k| self.0 & (1 << k) != 0)
    }
    /// The number of summands.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }
    /// True for the empty sum (never stored in a node).
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// Splits off the highest joint: (rest, last). Used to build sums from products.
    pub fn split_last(self) -> (Angle, usize) {
        let last = 63 - self.0.leading_zeros() as usize;
        (Angle(self.0 & !(1 << last)), last)
    }
    /// True when every summand of `self` is a summand of `other`.
    pub fn is_subset(self, other: Angle) -> bool {
        self.0 & !other.0 == 0
    }
    /// True when the two sums share no joint.
    pub fn is_disjoint(self, other: Angle) -> bool {
        self.0 & other.0 == 0
    }
    /// The summands of `self` that are not in `other`.
    pub fn minus(self, other: Angle) -> Angle {
        Angle(self.0 & !other.0)
    }
    /// The value for given joint positions.
    pub fn value(self, q: impl Fn(usize) -> f64) -> f64 {
        self.joints().map(q).sum()
    }
}

/// A finite f64 stored by its bits so that it can be hashed; −0 is stored as +0.
///
/// Invariant: never NaN (constructors assert it), so bit equality is value equality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Real(u64);

impl Real {
    /// Wraps a value; panics on NaN, which would be a bug upstream (user input is validated).
    pub fn new(value: f64) -> Self {
        assert!(!value.is_nan(), "NaN reached the expression pool");
        Real(if value == 0.0 { 0 } else { value.to_bits() })
    }
    /// The wrapped value.
    pub fn get(self) -> f64 {
        f64::from_bits(self.0)
    }
}

/// A library function that is not a polynomial operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    /// sin of a general argument (joint angles use the [`Node::Sin`] atom instead).
    Sin,
    /// cos of a general argument.
    Cos,
    /// Square root.
    Sqrt,
    /// Two-argument arctangent, `atan2(y, x)`.
    Atan2,
    /// Arc cosine.
    Acos,
    /// Hyperbolic tangent: the smooth sign of Coulomb friction.
    Tanh,
}

impl Func {
    /// The name used by printers.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Sqrt => "sqrt",
            Func::Atan2 => "atan2",
            Func::Acos => "acos",
            Func::Tanh => "tanh",
        }
    }

    /// Its f64 value, argument `k` being `arg(k)`: the one meaning of a call that the DAG's
    /// evaluation and the lowered program's share.
    pub fn apply(self, arg: impl Fn(usize) -> f64) -> f64 {
        match self {
            Func::Sin => arg(0).sin(),
            Func::Cos => arg(0).cos(),
            Func::Sqrt => arg(0).sqrt(),
            Func::Atan2 => arg(0).atan2(arg(1)),
            Func::Acos => arg(0).acos(),
            Func::Tanh => arg(0).tanh(),
        }
    }
}

/// One node of the DAG. Children are [`ExprId`]s of nodes created earlier.
///
/// Canonical-form invariants, maintained by the constructors in `build`:
/// - `Sum`: at least one term; terms sorted by id, distinct, coefficients non-zero; no term is a
///   `Const` or a `Sum`; not a single term with coefficient 1 and constant 0.
/// - `Product`: factors sorted by id, distinct, exponents non-zero; no factor is a `Const`,
///   a `Product` or a single-term `Sum` without constant; not a single factor with exponent 1.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A number.
    Const(Real),
    /// A free variable.
    Symbol(Symbol),
    /// sin(θ) of a joint angle or a sum of joint angles θ, an atom: ∂sin θ/∂q_k = cos θ for
    /// every summand q_k.
    Sin(Angle),
    /// cos(θ), an atom: ∂cos θ/∂q_k = −sin θ for every summand q_k.
    Cos(Angle),
    /// `constant + Σ coefficient · term`.
    Sum {
        /// (coefficient, term) pairs.
        terms: Box<[(Real, ExprId)]>,
        /// The constant part.
        constant: Real,
    },
    /// `Π base ^ exponent`.
    Product(Box<[(ExprId, i32)]>),
    /// A library call.
    Call(Func, Box<[ExprId]>),
    /// The value of a sum, kept as one term: sums and products do not flatten it, so a
    /// quantity a recursive algorithm reuses (a link's velocity, a force) is computed once
    /// and scaled afterwards, instead of having every coefficient distributed over its terms.
    Share(ExprId),
}

/// The arena of expression nodes. See the module documentation.
#[derive(Default)]
pub struct ExprPool {
    nodes: Vec<Node>,
    /// Interning by the node's hash, so each node is stored once (in `nodes`): the first
    /// node with a hash, and in `collisions` any later ones with the same hash.
    interned: HashMap<u64, ExprId>,
    collisions: HashMap<u64, Vec<ExprId>>,
    derivatives: HashMap<(ExprId, Symbol), ExprId>,
    /// Reused buffers of the sum and product constructors (see `build.rs`), so that building
    /// a node that exists already allocates nothing.
    pub(crate) scratch_terms: Vec<(f64, ExprId)>,
    pub(crate) scratch_sum: Vec<(Real, ExprId)>,
    pub(crate) scratch_factors: Vec<(ExprId, i32)>,
}

impl ExprPool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// The node behind an id.
    pub fn node(&self, id: ExprId) -> &Node {
        &self.nodes[id.index()]
    }

    /// The number of nodes created so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when no node exists yet.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    fn hash_of(node: &Node) -> u64 {
        use std::hash::{Hash, Hasher};
        match node {
            Node::Sum { terms, constant } => Self::hash_sum(terms, *constant),
            Node::Product(factors) => Self::hash_product(factors),
            _ => {
                let mut h = rustc_hash::FxHasher::default();
                node.hash(&mut h);
                h.finish()
            }
        }
    }

    fn hash_sum(terms: &[(Real, ExprId)], constant: Real) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = rustc_hash::FxHasher::default();
        h.write_u8(b's');
        terms.hash(&mut h);
        constant.hash(&mut h);
        h.finish()
    }

    fn hash_product(factors: &[(ExprId, i32)]) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = rustc_hash::FxHasher::default();
        h.write_u8(b'p');
        factors.hash(&mut h);
        h.finish()
    }

    /// The ids with this hash.
    fn with_hash(&self, hash: u64) -> impl Iterator<Item = ExprId> + '_ {
        self.interned
            .get(&hash)
            .copied()
            .into_iter()
            .chain(self.collisions.get(&hash).into_iter().flatten().copied())
    }

    /// Interns the canonical sum `constant + Σ terms`, allocating only when it is new.
    pub(crate) fn intern_sum(&mut self, terms: &[(Real, ExprId)], constant: Real) -> ExprId {
        let hash = Self::hash_sum(terms, constant);
        let found = self.with_hash(hash).find(|id| {
            matches!(&self.nodes[id.index()], Node::Sum { terms: t, constant: k } if **t == *terms && *k == constant)
        });
        match found {
            Some(id) => id,
            None => self.insert(
                Node::Sum {
                    terms: terms.into(),
                    constant,
                },
                hash,
            ),
        }
    }

    /// Interns the canonical product `Π factors`, allocating only when it is new.
    pub(crate) fn intern_product(&mut self, factors: &[(ExprId, i32)]) -> ExprId {
        let hash = Self::hash_product(factors);
        let found = self
            .with_hash(hash)
            .find(|id| matches!(&self.nodes[id.index()], Node::Product(f) if **f == *factors));
        match found {
            Some(id) => id,
            None => self.insert(Node::Product(factors.into()), hash),
        }
    }

    fn find_hashed(&self, node: &Node, hash: u64) -> Option<ExprId> {
        let &first = self.interned.get(&hash)?;
        if self.nodes[first.index()] == *node {
            return Some(first);
        }
        self.collisions
            .get(&hash)?
            .iter()
            .copied()
            .find(|id| self.nodes[id.index()] == *node)
    }

    /// Interns a node that is already in canonical form.
    fn intern(&mut self, node: Node) -> ExprId {
        let hash = Self::hash_of(&node);
        if let Some(id) = self.find_hashed(&node, hash) {
            return id;
        }
        self.insert(node, hash)
    }

    /// Stores a node known not to be in the pool.
    fn insert(&mut self, node: Node, hash: u64) -> ExprId {
        let id = ExprId(u32::try_from(self.nodes.len()).expect("expression pool overflow"));
        self.nodes.push(node);
        match self.interned.entry(hash) {
            std::collections::hash_map::Entry::Occupied(_) => {
                self.collisions.entry(hash).or_default().push(id)
            }
            std::collections::hash_map::Entry::Vacant(slot) => {
                slot.insert(id);
            }
        }
        id
    }

    /// The id of a node if it exists already (never creates one).
    pub fn find(&self, node: &Node) -> Option<ExprId> {
        self.find_hashed(node, Self::hash_of(node))
    }

    /// The constant value of a node, if it is a constant.
    pub fn as_const(&self, id: ExprId) -> Option<f64> {
        match self.node(id) {
            Node::Const(r) => Some(r.get()),
            _ => None,
        }
    }

    /// True when the node is the constant zero.
    pub fn is_zero(&self, id: ExprId) -> bool {
        self.as_const(id) == Some(0.0)
    }

    /// The nodes reachable from `roots`, in ascending id order (a valid evaluation order).
    pub fn reachable(&self, roots: &[ExprId]) -> Vec<ExprId> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<ExprId> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            self.for_each_child(id, |c| stack.push(c));
        }
        seen.iter()
            .enumerate()
            .filter(|(_, &s)| s)
            .map(|(i, _)| ExprId(i as u32))
            .collect()
    }

    /// Calls `f` on every child of a node, in stored order.
    pub fn for_each_child(&self, id: ExprId, mut f: impl FnMut(ExprId)) {
        match self.node(id) {
            Node::Const(_) | Node::Symbol(_) | Node::Sin(_) | Node::Cos(_) => {}
            Node::Sum { terms, .. } => terms.iter().for_each(|&(_, t)| f(t)),
            Node::Product(factors) => factors.iter().for_each(|&(b, _)| f(b)),
            Node::Call(_, args) => args.iter().for_each(|&a| f(a)),
            Node::Share(x) => f(*x),
        }
    }

    /// True when the expression depends on the symbol (through the trig atoms, for q).
    pub fn depends_on(&self, id: ExprId, symbol: Symbol) -> bool {
        self.reachable(&[id])
            .into_iter()
            .any(|n| match *self.node(n) {
                Node::Symbol(s) => s == symbol,
                Node::Sin(a) | Node::Cos(a) => {
                    symbol.kind == SignalKind::Q && a.contains(symbol.index as usize)
                }
                _ => false,
            })
    }
}

#[cfg(test)]
mod tests;
