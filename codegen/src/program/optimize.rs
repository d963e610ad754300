//! Rewrites that reduce operation counts before lowering, keeping values.
//!
//! [`Factorizer`] turns every sum into a greedy multivariate Horner form: the factor that
//! occurs in most terms is pulled out (`a·c₂² + b·c₂·c₂₃ + d → c₂·(a·c₂ + b·c₂₃) + d`),
//! recursively. Ties go to the smallest id, so the result is deterministic.

use rustc_hash::FxHashMap as HashMap;

use crate::expr::{ExprId, ExprPool, Node};

/// A term of a sum: coefficient and factors with their exponents (sorted by id).
type Term = (f64, Vec<(ExprId, i32)>);

/// Memoised Horner factorisation of the sums of a DAG.
#[derive(Default)]
pub struct Factorizer {
    memo: HashMap<ExprId, ExprId>,
}

impl Factorizer {
    /// An empty memo.
    pub fn new() -> Self {
        Self::default()
    }

    /// The factored form of `e` (same value).
    pub fn factor(&mut self, pool: &mut ExprPool, e: ExprId) -> ExprId {
        if let Some(&f) = self.memo.get(&e) {
            return f;
        }
        let out = match pool.node(e).clone() {
            Node::Const(_) | Node::Symbol(_) | Node::Sin(_) | Node::Cos(_) => e,
            Node::Share(x) => {
                let inner = self.factor(pool, x);
                pool.share(inner)
            }
            Node::Call(func, args) => {
                let a: Vec<ExprId> = args.iter().map(|&x| self.factor(pool, x)).collect();
                pool.call(func, &a)
            }
            Node::Product(factors) => {
                let f: Vec<(ExprId, i32)> = factors
                    .iter()
                    .map(|&(b, x)| (self.factor(pool, b), x))
                    .collect();
                pool.product(f)
            }
            Node::Sum { terms, constant } => {
                let mut split = Vec::with_capacity(terms.len());
                for &(c, t) in terms.iter() {
                    let factors = match pool.node(t).clone() {
                        Node::Product(fs) => {
                            fs.iter().map(|&(b, x)| (self.factor(pool, b), x)).collect()
                        }
                        _ => vec![(self.factor(pool, t), 1)],
                    };
                    split.push((c.get(), factors));
                }
                horner(pool, split, constant.get())
            }
        };
        self.memo.insert(e, out);
        out
    }
}

fn build_term(pool: &mut ExprPool, t: &Term) -> (f64, ExprId) {
    (t.0, pool.product(t.1.iter().copied()))
}

fn horner(pool: &mut ExprPool, terms: Vec<Term>, constant: f64) -> ExprId {
    // How many terms each factor appears in (with a positive exponent). The choice is a
    // total order (most terms, then the smallest id), so the map's order does not matter.
    let best = if terms.len() < 2 {
        None
    } else {
        let mut counts: HashMap<ExprId, usize> = HashMap::default();
        for (_, factors) in &terms {
            for &(b, x) in factors {
                if x > 0 {
                    *counts.entry(b).or_insert(0) += 1;
                }
            }
        }
        counts
            .into_iter()
            .filter(|&(_, n)| n >= 2)
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
            .map(|(id, _)| id)
    };
    let Some(f) = best else {
        let built: Vec<(f64, ExprId)> = terms.iter().map(|t| build_term(pool, t)).collect();
        return pool.linear_combination(built, constant);
    };
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for (c, mut factors) in terms {
        // Pull one f out of the term, in place.
        match factors.iter().position(|&(b, x)| b == f && x > 0) {
            Some(at) => {
                if factors[at].1 > 1 {
                    factors[at].1 -= 1;
                } else {
                    factors.remove(at);
                }
                with.push((c, factors));
            }
            None => without.push((c, factors)),
        }
    }
    let inner = horner(pool, with, 0.0);
    let pulled = pool.mul(f, inner);
    let rest = horner(pool, without, constant);
    pool.add(pulled, rest)
}
