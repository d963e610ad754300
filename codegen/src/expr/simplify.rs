//! Polynomial normal form: expansion, sin²θ = 1 − cos²θ, and the addition theorems.
//!
//! Mechanics outputs (the mass matrix, energies, gravity, Christoffel sums) are polynomials in
//! the trig atoms sin θ, cos θ (θ a joint angle or a sum of joint angles) and the velocities.
//! Normalising expands them into monomials, replaces every sin²θ by 1 − cos²θ, and then
//! contracts pairs of monomials by the angle addition theorems (c₂c₂₃ + s₂s₂₃ → c₃), which
//! keeps the result as compact as the textbook form. With single-joint atoms only, the first
//! two steps alone give a unique representative modulo the ideal (sᵢ² + cᵢ² − 1) (a Gröbner
//! normal form: the generators have coprime leading terms); with angle-sum atoms and
//! contraction the form is deterministic — the same input gives the same node — but two
//! different derivations of one quantity may normalise differently. Anything that is not
//! polynomial (a library call, a negative power) is an opaque atom.

use std::collections::BTreeMap;

use super::{Angle, ExprId, ExprPool, Node};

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
pub struct Normalizer {
    expanded: Vec<Option<Poly>>,
    /// Monomials the normaliser may produce in total before it gives up.
    budget: usize,
    /// Monomials produced so far (memoised expansions and products).
    produced: usize,
    /// Set once `produced` passed `budget`: every later result is a meaningless zero.
    exhausted: bool,
}

impl Default for Normalizer {
    fn default() -> Self {
        Self::with_budget(usize::MAX)
    }
}

impl Normalizer {
    /// A normaliser with an empty memo and no budget.
    pub fn new() -> Self {
        Self::default()
    }

    /// A normaliser that stops after producing `budget` monomials in total (expansion is
    /// exponential in the nesting depth of products of sums; the budget turns running out
    /// of memory into an answer). Check [`Normalizer::exhausted`] after use.
    pub fn with_budget(budget: usize) -> Self {
        Normalizer {
            expanded: Vec::new(),
            budget,
            produced: 0,
            exhausted: false,
        }
    }

    /// Whether the budget ran out: results since then are zeros, not normal forms.
    pub fn exhausted(&self) -> bool {
        self.exhausted
    }

    /// Monomials produced so far.
    pub fn produced(&self) -> usize {
        self.produced
    }

    /// Counts `terms` new monomials against the budget; false once it is spent.
    fn spend(&mut self, terms: usize) -> bool {
        self.produced = self.produced.saturating_add(terms);
        if self.produced > self.budget {
            self.exhausted = true;
        }
        !self.exhausted
    }

    /// The normal form of `e`, as a node of the same pool.
    pub fn normalize(&mut self, pool: &mut ExprPool, e: ExprId) -> ExprId {
        if self.exhausted {
            return pool.zero();
        }
        let poly = self.expand(pool, e);
        if self.exhausted {
            return pool.zero();
        }
        let poly = contract(pool, poly);
        rebuild(pool, &poly)
    }

    fn expand(&mut self, pool: &mut ExprPool, e: ExprId) -> Poly {
        if self.exhausted {
            return Poly::new();
        }
        if let Some(Some(p)) = self.expanded.get(e.index()) {
            return p.clone();
        }
        let p = match pool.node(e).clone() {
            Node::Const(v) => constant_poly(v.get()),
            Node::Symbol(_) | Node::Sin(_) | Node::Cos(_) | Node::Call(..) => atom_poly(e),
            Node::Share(x) => self.expand(pool, x),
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
                            if !self.spend(pw.len() * pb.len()) {
                                return Poly::new();
                            }
                            pw = multiply(pool, &pw, &pb);
                        }
                        pw
                    } else {
                        let atom = pool.powi(base, exp);
                        atom_poly(atom)
                    };
                    if !self.spend(acc.len() * pf.len()) {
                        return Poly::new();
                    }
                    acc = multiply(pool, &acc, &pf);
                }
                acc
            }
        };
        let p = clean(p);
        if !self.spend(p.len()) {
            return Poly::new();
        }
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
    let position = m
        .iter()
        .position(|&(atom, e)| e >= 2 && matches!(pool.node(atom), Node::Sin(_)));
    let Some(k) = position else {
        *out.entry(m).or_insert(0.0) += c;
        return;
    };
    let Node::Sin(angle) = *pool.node(m[k].0) else {
        unreachable!()
    };
    let cosine = pool.cos_angle(angle);
    let mut lowered = m.clone();
    lowered[k].1 -= 2;
    lowered.retain(|&(_, e)| e > 0);
    // s^e · rest = s^(e−2) · rest − s^(e−2) · c² · rest
    let with_cos2 = merge_monomials(&lowered, &vec![(cosine, 2)]);
    reduce_into(pool, lowered, c, out);
    reduce_into(pool, with_cos2, -c, out);
}

/// The trig atom behind an id: (is_sine, angle).
fn trig_atom(pool: &ExprPool, id: ExprId) -> Option<(bool, Angle)> {
    match *pool.node(id) {
        Node::Sin(a) => Some((true, a)),
        Node::Cos(a) => Some((false, a)),
        _ => None,
    }
}

fn with_factor(m: &Monomial, atom: ExprId, delta: i32) -> Monomial {
    let mut out = m.clone();
    match out.iter().position(|&(a, _)| a == atom) {
        Some(k) => {
            let e = out[k].1 as i32 + delta;
            debug_assert!(e >= 0);
            if e == 0 {
                out.remove(k);
            } else {
                out[k].1 = e as u32;
            }
        }
        None => {
            debug_assert!(delta > 0);
            out = merge_monomials(&out, &vec![(atom, delta as u32)]);
        }
    }
    out
}

fn same_coefficient(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

/// Applies the angle addition theorems backwards where a pair of monomials allows it:
/// `cA·cB + sA·sB = cos(B − A)` (A ⊂ B), `cA·cB − sA·sB = cos(A + B)` and
/// `sA·cB + cA·sB = sin(A + B)` (A, B disjoint), `sA·cB − cA·sB = sin(A − B)` (one contains
/// the other). Repeated until nothing changes; deterministic (monomials in map order).
fn contract(pool: &mut ExprPool, mut p: Poly) -> Poly {
    'again: loop {
        let keys: Vec<Monomial> = p.keys().cloned().collect();
        for m1 in &keys {
            let k1 = p[m1];
            let trig: Vec<(ExprId, bool, Angle)> = m1
                .iter()
                .filter_map(|&(id, _)| trig_atom(pool, id).map(|(s, a)| (id, s, a)))
                .collect();
            for &(u, u_sin, a) in &trig {
                for &(v, v_sin, b) in &trig {
                    if u == v || u_sin || a == b {
                        continue; // u is always a cosine here; the partner roles cover the rest
                    }
                    // m1 = r·cos A·(v), partner m2 = r·sin A·(v's partner)
                    let partner_v = if v_sin {
                        pool.cos_angle(b)
                    } else {
                        pool.sin_angle(b)
                    };
                    let su = pool.sin_angle(a);
                    let r = with_factor(&with_factor(m1, u, -1), v, -1);
                    let m2 = with_factor(&with_factor(&r, su, 1), partner_v, 1);
                    let Some(&k2) = p.get(&m2) else { continue };
                    // result: Some((coefficient, is_sine, angle))
                    let result = if !v_sin {
                        // k1 cA cB + k2 sA sB
                        if same_coefficient(k1, k2) && (a.is_subset(b) || b.is_subset(a)) {
                            let d = if a.is_subset(b) {
                                b.minus(a)
                            } else {
                                a.minus(b)
                            };
                            Some((k1, false, d))
                        } else if same_coefficient(k1, -k2) && a.is_disjoint(b) {
                            Some((k1, false, a.plus(b)))
                        } else {
                            None
                        }
                    } else {
                        // k1 cA sB + k2 sA cB
                        if same_coefficient(k1, k2) && a.is_disjoint(b) {
                            Some((k1, true, a.plus(b)))
                        } else if same_coefficient(k1, -k2) && b.is_subset(a) {
                            // k1 (cA sB − sA cB) = k1 sin(B − A) = −k1 sin(A∖B)
                            Some((-k1, true, a.minus(b)))
                        } else if same_coefficient(k1, -k2) && a.is_subset(b) {
                            Some((k1, true, b.minus(a)))
                        } else {
                            None
                        }
                    };
                    let Some((k, sine, angle)) = result else {
                        continue;
                    };
                    p.remove(m1);
                    p.remove(&m2);
                    let atom = if sine {
                        pool.sin_angle(angle)
                    } else {
                        pool.cos_angle(angle)
                    };
                    let m = with_factor(&r, atom, 1);
                    let mut out = Poly::new();
                    reduce_into(pool, m, k, &mut out);
                    add_scaled(&mut p, &out, 1.0);
                    p = clean(p);
                    continue 'again;
                }
            }
        }
        return p;
    }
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
