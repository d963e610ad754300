//! Polynomial normal form: expansion and the reduction sin²qᵢ = 1 − cos²qᵢ.
//!
//! Mechanics outputs (the mass matrix, energies, gravity, Christoffel sums) are polynomials in
//! the trig atoms sᵢ, cᵢ and the velocities. Expanding them into monomials and replacing every
//! sᵢ² by 1 − cᵢ² gives a *unique* representative modulo the ideal (sᵢ² + cᵢ² − 1) — a
//! Gröbner normal form, since the generators have pairwise coprime leading terms — so two
//! derivations of the same physical quantity normalise to the same node. Anything that is
//! not polynomial (a library call, a negative power) is treated as an opaque atom.

use std::collections::BTreeMap;

use super::{ExprId, ExprPool, Node};

/// A monomial: atoms with positive exponents, sorted by atom id.
type Monomial = Vec<(ExprId, u32)>;
/// A polynomial: monomial → coefficient. A `BTreeMap` so iteration order is deterministic.
type Poly = BTreeMap<Monomial, f64>;

/// Coefficients smaller than this, relative to the largest of the same polynomial, are
/// rounding residue of cancellations (e.g. cos(π/2) ≈ 6e-17 in a numeric rotation) and dropped.
const RELATIVE_DROP: f64 = 1e-14;

/// Expands expressions into the normal form, memoising expansions per node.
///
/// Keep one normaliser per pool and reuse it: the memo is what keeps repeated
/// normalisation of overlapping expressions cheap.
#[derive(Default)]
pub struct Normalizer {
    expanded: Vec<Option<Poly>>,
}

impl Normalizer {
    /// A normaliser with an empty memo.
    pub fn new() -> Self {
        Self::default()
    }

    /// The normal form of `e`, as a node of the same pool.
    pub fn normalize(&mut self, pool: &mut ExprPool, e: ExprId) -> ExprId {
        let poly = self.expand(pool, e);
        rebuild(pool, &poly)
    }

    fn expand(&mut self, pool: &mut ExprPool, e: ExprId) -> Poly {
        if let Some(Some(p)) = self.expanded.get(e.index()) {
            return p.clone();
        }
        let p = match pool.node(e).clone() {
            Node::Const(v) => constant_poly(v.get()),
            Node::Symbol(_) | Node::Sin(_) | Node::Cos(_) | Node::Call(..) => atom_poly(e),
            Node::Sum { terms, constant } => {
                let mut acc = constant_poly(constant.get());
                for &(c, t) in terms.iter() {
                    let pt = self.expand(pool, t);
                    add_scaled(&mut acc, &pt, c.get());
                }
                acc
            }
            Node::Product(factors) => {
                let mut acc = constant_poly(1.0);
                for &(base, exp) in factors.iter() {
                    let pf = if exp > 0 {
                        let pb = self.expand(pool, base);
                        let mut pw = constant_poly(1.0);
                        for _ in 0..exp {
                            pw = multiply(pool, &pw, &pb);
                        }
                        pw
                    } else {
                        let atom = pool.powi(base, exp);
                        atom_poly(atom)
                    };
                    acc = multiply(pool, &acc, &pf);
                }
                acc
            }
        };
        let p = clean(p);
        if self.expanded.len() <= e.index() {
            self.expanded.resize(e.index() + 1, None);
        }
        self.expanded[e.index()] = Some(p.clone());
        p
    }
}

fn constant_poly(c: f64) -> Poly {
    let mut p = Poly::new();
    if c != 0.0 {
        p.insert(Vec::new(), c);
    }
    p
}

fn atom_poly(atom: ExprId) -> Poly {
    let mut p = Poly::new();
    p.insert(vec![(atom, 1)], 1.0);
    p
}

fn add_scaled(acc: &mut Poly, p: &Poly, c: f64) {
    for (m, &v) in p {
        *acc.entry(m.clone()).or_insert(0.0) += c * v;
    }
}

/// Drops exact zeros and rounding residue.
fn clean(mut p: Poly) -> Poly {
    let max = p.values().fold(0.0_f64, |m, v| m.max(v.abs()));
    p.retain(|_, v| *v != 0.0 && v.abs() > RELATIVE_DROP * max);
    p
}

fn multiply(pool: &mut ExprPool, a: &Poly, b: &Poly) -> Poly {
    let mut out = Poly::new();
    for (ma, &ca) in a {
        for (mb, &cb) in b {
            let m = merge_monomials(ma, mb);
            reduce_into(pool, m, ca * cb, &mut out);
        }
    }
    clean(out)
}

fn merge_monomials(a: &Monomial, b: &Monomial) -> Monomial {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        if j == b.len() || (i < a.len() && a[i].0 < b[j].0) {
            out.push(a[i]);
            i += 1;
        } else if i == a.len() || b[j].0 < a[i].0 {
            out.push(b[j]);
            j += 1;
        } else {
            out.push((a[i].0, a[i].1 + b[j].1));
            i += 1;
            j += 1;
        }
    }
    out
}

/// Adds `c · m` to `out`, rewriting sᵢ² → 1 − cᵢ² until no sine has exponent ≥ 2.
fn reduce_into(pool: &mut ExprPool, m: Monomial, c: f64, out: &mut Poly) {
    let position = m.iter().position(|&(atom, e)| e >= 2 && matches!(pool.node(atom), Node::Sin(_)));
    let Some(k) = position else {
        *out.entry(m).or_insert(0.0) += c;
        return;
    };
    let Node::Sin(joint) = *pool.node(m[k].0) else { unreachable!() };
    let cosine = pool.cos_q(joint as usize);
    let mut lowered = m.clone();
    lowered[k].1 -= 2;
    lowered.retain(|&(_, e)| e > 0);
    // s^e · rest = s^(e−2) · rest − s^(e−2) · c² · rest
    let with_cos2 = merge_monomials(&lowered, &vec![(cosine, 2)]);
    reduce_into(pool, lowered, c, out);
    reduce_into(pool, with_cos2, -c, out);
}

fn rebuild(pool: &mut ExprPool, p: &Poly) -> ExprId {
    let mut terms = Vec::with_capacity(p.len());
    let mut constant = 0.0;
    for (m, &c) in p {
        if m.is_empty() {
            constant += c;
            continue;
        }
        let factors: Vec<(ExprId, i32)> = m.iter().map(|&(a, e)| (a, e as i32)).collect();
        let term = pool.product(factors);
        terms.push((c, term));
    }
    pool.linear_combination(terms, constant)
}
