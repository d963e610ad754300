//! Common factors of a lowered program's sums, pulled out where that saves multiplications.
//!
//! Lowering sees one expression node at a time, so a sum spread over several nodes (a term
//! that is itself a sum used nowhere else) keeps `a·x + b + a·y` where `a·(x + y) + b` is one
//! multiplication cheaper, and a product spread over several nodes keeps `c₁·(c₂·x)` where
//! `(c₁c₂)·x` is one cheaper. [`factor_sums`] works on the straight-line program instead: it
//! flattens every tree of additions whose inner nodes are used once, and the products of its
//! terms whose inner multiplications are used once, then rebuilds the tree in greedy Horner
//! form (the factor in most terms first, the earliest temporary on a tie) with the numeric
//! factors of each product multiplied together, and keeps the rebuilt tree only when it has
//! fewer operations. Every sum of three or more terms is rebuilt too, added pairwise in the
//! order its terms become ready under a latency model ([`latency`]): the same operations, a
//! shorter critical path (the Panda's forward dynamics ran about 10 % faster). Deterministic;
//! values change only by rounding (reassociation).

use rustc_hash::FxHashMap as HashMap;

use super::{Op, Program, Temp};
use crate::expr::Real;

/// A rebuilt tree: an existing temporary, a product, or a signed sum.
enum Tree {
    Leaf(Temp),
    /// A term left as it was: its temporary and the multiplications it took.
    Kept(Temp, usize),
    Product(Vec<Tree>),
    Sum(Vec<(bool, Tree)>),
}

/// A term of a flattened sum: its sign (true: subtracted), its factors, and the temporary
/// it was (to reuse while its factors are unchanged).
struct Term {
    negative: bool,
    factors: Vec<Temp>,
    original: Option<Temp>,
    /// The multiplications of `original`'s product tree.
    muls: usize,
}

struct Analysis<'a> {
    ops: &'a [Op],
    /// How often each temporary is read (by ops, outputs and guards).
    uses: Vec<u32>,
    /// The op that reads each temporary, for those read by one op (`usize::MAX` for none).
    user: Vec<usize>,
}

impl<'a> Analysis<'a> {
    /// Counts the uses of every temporary of `p`.
    fn new(p: &'a Program) -> Self {
        let n = p.ops.len();
        let mut uses = vec![0u32; n];
        for op in &p.ops {
            op.for_each_operand(|t| uses[t.0 as usize] += 1);
        }
        for t in p
            .outputs
            .iter()
            .flat_map(|o| o.values.iter())
            .chain(p.guards.iter().map(|g| &g.value))
        {
            uses[t.0 as usize] += 1;
        }
        let mut user = vec![usize::MAX; n];
        for (i, op) in p.ops.iter().enumerate() {
            op.for_each_operand(|t| user[t.0 as usize] = i);
        }
        Analysis {
            ops: &p.ops,
            uses,
            user,
        }
    }

    /// Whether op `t` is used once, by an op of `parent_kinds` (so it is part of that op's
    /// tree, not a root of its own).
    fn absorbed(&self, t: usize, parent_kinds: fn(&Op) -> bool) -> bool {
        self.uses[t] == 1 && self.user[t] != usize::MAX && parent_kinds(&self.ops[self.user[t]])
    }

    fn single(&self, t: Temp) -> bool {
        self.uses[t.0 as usize] == 1
    }

    /// Signed leaves of the addition tree at `t` (inner nodes used once), and how many
    /// additions, subtractions and negations the tree has.
    fn sum_leaves(
        &self,
        t: Temp,
        negative: bool,
        root: bool,
        out: &mut Vec<(bool, Temp)>,
    ) -> usize {
        if root || self.single(t) {
            match self.ops[t.0 as usize] {
                Op::Add(a, b) => {
                    return 1
                        + self.sum_leaves(a, negative, false, out)
                        + self.sum_leaves(b, negative, false, out)
                }
                Op::Sub(a, b) => {
                    return 1
                        + self.sum_leaves(a, negative, false, out)
                        + self.sum_leaves(b, !negative, false, out)
                }
                Op::Neg(a) => return 1 + self.sum_leaves(a, !negative, false, out),
                _ => {}
            }
        }
        out.push((negative, t));
        0
    }

    /// Factors of the multiplication tree at `t` (inner nodes used once) and its number of
    /// multiplications.
    fn product_factors(&self, t: Temp, root: bool, out: &mut Vec<Temp>) -> usize {
        if root || self.single(t) {
            if let Op::Mul(a, b) = self.ops[t.0 as usize] {
                return 1
                    + self.product_factors(a, false, out)
                    + self.product_factors(b, false, out);
            }
        }
        out.push(t);
        0
    }

    fn constant(&self, t: Temp) -> Option<f64> {
        match self.ops[t.0 as usize] {
            Op::Const(c) => Some(c.get()),
            _ => None,
        }
    }

    /// The factors with their numbers multiplied into one (first), when there are several.
    fn fold_constants(&self, factors: &[Temp], constants: &mut Vec<f64>) -> Option<Vec<Temp>> {
        let numbers: Vec<f64> = factors.iter().filter_map(|&f| self.constant(f)).collect();
        if numbers.len() < 2 {
            return None;
        }
        let value: f64 = numbers.iter().product();
        // Only where the product is a normal number in single precision too, so that a
        // header emitted as float gets the same literal range as before (1e±30 leaves room).
        if !(1e-30..=1e30).contains(&value.abs()) {
            return None;
        }
        constants.push(value);
        // A constant not in the program yet: marked by an index past the ops, resolved when
        // the tree is emitted.
        let marker = Temp((self.ops.len() + constants.len() - 1) as u32);
        let mut out = vec![marker];
        out.extend(
            factors
                .iter()
                .copied()
                .filter(|&f| self.constant(f).is_none()),
        );
        Some(out)
    }
}

/// Operations of a tree (each product of k factors k − 1, each sum of k terms k − 1, plus
/// one negation when every term of the root sum is subtracted).
fn cost(tree: &Tree) -> (usize, bool) {
    match tree {
        Tree::Leaf(_) => (0, false),
        Tree::Kept(_, muls) => (*muls, false),
        Tree::Product(fs) => {
            let mut n = fs.len() - 1;
            let mut negated = false;
            for f in fs {
                let (c, neg) = cost(f);
                n += c;
                negated ^= neg;
            }
            (n, negated)
        }
        Tree::Sum(terms) => {
            let mut n = terms.len() - 1;
            let mut any_positive = false;
            for (negative, t) in terms {
                let (c, neg) = cost(t);
                n += c;
                any_positive |= *negative == neg;
            }
            (n, !any_positive)
        }
    }
}

/// Greedy Horner form of a sum of terms.
fn horner(terms: Vec<Term>, out: &mut Vec<(bool, Tree)>) {
    // Factors and the number of terms each occurs in (sums are short: a list beats a map).
    let mut counts: Vec<(Temp, usize)> = Vec::new();
    for t in &terms {
        if t.factors.len() < 2 {
            continue;
        }
        for (k, &f) in t.factors.iter().enumerate() {
            if t.factors[..k].contains(&f) {
                continue;
            }
            match counts.iter_mut().find(|c| c.0 == f) {
                Some(c) => c.1 += 1,
                None => counts.push((f, 1)),
            }
        }
    }
    let best = counts
        .into_iter()
        .filter(|&(_, n)| n >= 2)
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(f, _)| f);
    let Some(f) = best else {
        for t in terms {
            out.push((t.negative, product_tree(t)));
        }
        return;
    };
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for mut t in terms {
        match t.factors.iter().position(|&x| x == f) {
            Some(at) if t.factors.len() >= 2 => {
                t.factors.remove(at);
                t.original = None;
                with.push(t);
            }
            _ => without.push(t),
        }
    }
    let mut inner = Vec::new();
    horner(with, &mut inner);
    out.push((false, Tree::Product(vec![Tree::Leaf(f), Tree::Sum(inner)])));
    horner(without, out);
}

fn product_tree(t: Term) -> Tree {
    if let Some(original) = t.original {
        return Tree::Kept(original, t.muls);
    }
    match t.factors.as_slice() {
        [one] => Tree::Leaf(*one),
        _ => Tree::Product(t.factors.into_iter().map(Tree::Leaf).collect()),
    }
}

struct Builder {
    ops: Vec<Op>,
    /// Cycles from the inputs to each op's result under [`latency`], for balancing sums.
    depth: Vec<u32>,
    numbering: HashMap<Op, Temp>,
    map: Vec<Temp>,
    /// Constants made by folding (see [`Analysis::fold_constants`]), by marker.
    folded: Vec<f64>,
    first_marker: usize,
}

impl Builder {
    fn emit(&mut self, op: Op) -> Temp {
        let op = match op {
            Op::Add(a, b) if b < a => Op::Add(b, a),
            Op::Mul(a, b) if b < a => Op::Mul(b, a),
            other => other,
        };
        let next = Temp(self.ops.len() as u32);
        match self.numbering.entry(op) {
            std::collections::hash_map::Entry::Occupied(e) => *e.get(),
            std::collections::hash_map::Entry::Vacant(e) => {
                let mut d = 0;
                e.key()
                    .for_each_operand(|t| d = d.max(self.depth[t.0 as usize]));
                self.depth.push(d + latency(e.key()));
                self.ops.push(e.key().clone());
                e.insert(next);
                next
            }
        }
    }

    fn leaf(&mut self, t: Temp) -> Temp {
        let i = t.0 as usize;
        if i >= self.first_marker {
            let v = self.folded[i - self.first_marker];
            self.emit(Op::Const(Real::new(v)))
        } else {
            self.map[i]
        }
    }

    /// The tree's value, or its negation with `true`.
    fn build(&mut self, tree: &Tree) -> (Temp, bool) {
        match tree {
            Tree::Leaf(t) | Tree::Kept(t, _) => (self.leaf(*t), false),
            Tree::Product(fs) => {
                let mut negated = false;
                let mut acc: Option<Temp> = None;
                for f in fs {
                    let (t, neg) = self.build(f);
                    negated ^= neg;
                    acc = Some(match acc {
                        None => t,
                        Some(a) => self.emit(Op::Mul(a, t)),
                    });
                }
                (acc.expect("a product has factors"), negated)
            }
            Tree::Sum(terms) => {
                let built: Vec<(bool, Temp)> = terms
                    .iter()
                    .map(|(negative, t)| {
                        let (x, neg) = self.build(t);
                        (*negative != neg, x)
                    })
                    .collect();
                // Pairwise, the two terms ready first (least depth, then the earlier term):
                // as many operations as a chain, a shorter critical path.
                let mut ready: std::collections::BinaryHeap<
                    std::cmp::Reverse<(u32, usize, bool, Temp)>,
                > = built
                    .iter()
                    .enumerate()
                    .map(|(i, &(negative, x))| {
                        std::cmp::Reverse((self.depth[x.0 as usize], i, negative, x))
                    })
                    .collect();
                let mut next = built.len();
                while ready.len() > 1 {
                    let std::cmp::Reverse((_, _, na, a)) = ready.pop().expect("two terms");
                    let std::cmp::Reverse((_, _, nb, b)) = ready.pop().expect("two terms");
                    let (t, negative) = match (na, nb) {
                        (false, false) => (self.emit(Op::Add(a, b)), false),
                        (true, true) => (self.emit(Op::Add(a, b)), true),
                        (false, true) => (self.emit(Op::Sub(a, b)), false),
                        (true, false) => (self.emit(Op::Sub(b, a)), false),
                    };
                    ready.push(std::cmp::Reverse((
                        self.depth[t.0 as usize],
                        next,
                        negative,
                        t,
                    )));
                    next += 1;
                }
                let std::cmp::Reverse((_, _, negated, t)) = ready.pop().expect("a sum has terms");
                (t, negated)
            }
        }
    }
}

/// The latency the balancing assumes, in cycles: an addition or multiplication 4 (current
/// x86-64 and Arm cores), a negation 1, a division 14, a library call 40.
fn latency(op: &Op) -> u32 {
    match op {
        Op::Input(_) | Op::Const(_) => 0,
        Op::Add(..) | Op::Sub(..) | Op::Mul(..) => 4,
        Op::Neg(_) => 1,
        Op::Div(..) => 14,
        Op::Call(..) => 40,
    }
}

/// See the module documentation. Returns None when the program is unchanged, else whether
/// a rewrite saved operations (a rebuilt program may have dead ops to remove).
pub fn factor_sums(p: &mut Program) -> Option<bool> {
    let n = p.ops.len();
    let a = Analysis::new(p);
    let is_sum = |op: &Op| matches!(op, Op::Add(..) | Op::Sub(..) | Op::Neg(..));
    let is_mul = |op: &Op| matches!(op, Op::Mul(..));
    let mut constants: Vec<f64> = Vec::new();
    let mut rewrites: HashMap<usize, Tree> = HashMap::default();
    let mut saved = false;
    let mut leaves: Vec<(bool, Temp)> = Vec::new();
    for i in 0..n {
        let rewrite = match a.ops[i] {
            Op::Add(..) | Op::Sub(..) | Op::Neg(..) if !a.absorbed(i, is_sum) => {
                a.rewrite_sum(Temp(i as u32), &mut leaves, &mut constants)
            }
            Op::Mul(x, y)
                if !a.absorbed(i, is_mul)
                    && (a.constant(x).is_some() || a.constant(y).is_some()) =>
            {
                a.fold_product(Temp(i as u32), &mut constants)
                    .map(|tree| (tree, true))
            }
            _ => None,
        };
        if let Some((tree, saves)) = rewrite {
            saved |= saves;
            rewrites.insert(i, tree);
        }
    }
    if rewrites.is_empty() {
        return None;
    }
    rebuild(p, &rewrites, constants);
    Some(saved)
}

impl Analysis<'_> {
    /// The sum rooted at `root` flattened and rebuilt in Horner form, with whether that
    /// saves operations; `None` when the rebuilt tree costs more, or as much with two terms
    /// (three or more are kept at equal cost: only balanced, see `Builder::build`).
    fn rewrite_sum(
        &self,
        root: Temp,
        leaves: &mut Vec<(bool, Temp)>,
        constants: &mut Vec<f64>,
    ) -> Option<(Tree, bool)> {
        leaves.clear();
        let mut old = self.sum_leaves(root, false, true, leaves);
        // Two terms: nothing to balance, and a factor to pull out only when both are
        // products used here alone.
        let is_product = |t: Temp| self.single(t) && matches!(self.ops[t.0 as usize], Op::Mul(..));
        if leaves.len() < 2
            || (leaves.len() == 2 && !(is_product(leaves[0].1) && is_product(leaves[1].1)))
        {
            return None;
        }
        let mut terms = Vec::with_capacity(leaves.len());
        for &(negative, t) in leaves.iter() {
            let mut factors = Vec::new();
            let muls = if self.single(t) {
                self.product_factors(t, true, &mut factors)
            } else {
                factors.push(t);
                0
            };
            old += muls;
            let mut original = Some(t);
            if let Some(f) = self.fold_constants(&factors, constants) {
                factors = f;
                original = None;
            }
            terms.push(Term {
                negative,
                factors,
                original,
                muls,
            });
        }
        let count = terms.len();
        let mut out = Vec::new();
        horner(terms, &mut out);
        let tree = Tree::Sum(out);
        let (new, negated) = cost(&tree);
        let new = new + usize::from(negated);
        if new < old {
            Some((tree, true))
        } else if new == old && count >= 3 {
            Some((tree, false))
        } else {
            None
        }
    }

    /// The product rooted at `root` with its numbers multiplied together, when that saves
    /// multiplications.
    fn fold_product(&self, root: Temp, constants: &mut Vec<f64>) -> Option<Tree> {
        let mut factors = Vec::new();
        let old = self.product_factors(root, true, &mut factors);
        let f = self.fold_constants(&factors, constants)?;
        (f.len() - 1 < old).then(|| Tree::Product(f.into_iter().map(Tree::Leaf).collect()))
    }
}

/// Rebuilds `p` with the rewritten trees in place of their roots, every other op copied
/// (renumbered, value-numbered).
fn rebuild(p: &mut Program, rewrites: &HashMap<usize, Tree>, folded: Vec<f64>) {
    let n = p.ops.len();
    let mut b = Builder {
        ops: Vec::with_capacity(n),
        depth: Vec::with_capacity(n),
        numbering: HashMap::with_capacity_and_hasher(n, Default::default()),
        map: vec![Temp(u32::MAX); n],
        folded,
        first_marker: n,
    };
    for i in 0..n {
        let t = match rewrites.get(&i) {
            Some(tree) => match b.build(tree) {
                (t, false) => t,
                (t, true) => b.emit(Op::Neg(t)),
            },
            None => {
                let op = p.ops[i].map_operands(|t| b.map[t.0 as usize]);
                b.emit(op)
            }
        };
        b.map[i] = t;
    }
    p.renumber(b.ops, &b.map);
}
