//! The unrolled LDLᵀ factorisation of the mass matrix as expressions: the pivots the
//! forward dynamics guards, solves M x = b and the symmetric M⁻¹ of the linearisation.

use crate::expr::{ExprId, ExprPool};

/// The unrolled LDLᵀ factorisation of a symmetric matrix: M = L D Lᵀ, L unit lower
/// triangular. Structural zeros of M fold away (the paper's M has M12 = M13 = 0).
pub(super) struct Ldlt {
    l: Vec<Vec<ExprId>>,
    /// The pivots D, which must be positive.
    pub d: Vec<ExprId>,
}

impl Ldlt {
    /// Factorises a symmetric `m`.
    pub fn new(pool: &mut ExprPool, m: &[Vec<ExprId>]) -> Self {
        let n = m.len();
        let mut l = vec![vec![pool.zero(); n]; n];
        let mut d = vec![pool.zero(); n];
        for j in 0..n {
            let mut terms = vec![(1.0, m[j][j])];
            for k in 0..j {
                let t = pool.product([(l[j][k], 2), (d[k], 1)]);
                terms.push((-1.0, t));
            }
            d[j] = pool.linear_combination(terms, 0.0);
            for i in j + 1..n {
                let mut terms = vec![(1.0, m[i][j])];
                for k in 0..j {
                    let t = pool.product([(l[i][k], 1), (l[j][k], 1), (d[k], 1)]);
                    terms.push((-1.0, t));
                }
                let num = pool.linear_combination(terms, 0.0);
                l[i][j] = pool.div(num, d[j]);
            }
        }
        Ldlt { l, d }
    }

    /// M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹, symmetric: W = L⁻¹ by forward substitution, then
    /// (M⁻¹)_ij = Σ_{k ≥ max(i, j)} W_ki W_kj / d_k, each entry computed once.
    pub fn inverse(&self, pool: &mut ExprPool) -> Vec<Vec<ExprId>> {
        let n = self.d.len();
        let mut w = vec![vec![pool.zero(); n]; n];
        for i in 0..n {
            w[i][i] = pool.one();
            for j in (0..i).rev() {
                // W_ij = −Σ_{j ≤ k < i} L_ik W_kj
                let terms: Vec<(f64, ExprId)> = (j..i)
                    .map(|k| (-1.0, pool.mul(self.l[i][k], w[k][j])))
                    .collect();
                w[i][j] = pool.linear_combination(terms, 0.0);
            }
        }
        let mut out = vec![vec![pool.zero(); n]; n];
        for i in 0..n {
            for j in i..n {
                let terms: Vec<ExprId> = (j..n)
                    .map(|k| {
                        let ww = pool.mul(w[k][i], w[k][j]);
                        pool.div(ww, self.d[k])
                    })
                    .collect();
                out[i][j] = pool.sum(terms);
                out[j][i] = out[i][j];
            }
        }
        out
    }

    /// x with M x = b.
    pub fn solve(&self, pool: &mut ExprPool, b: &[ExprId]) -> Vec<ExprId> {
        let n = b.len();
        let mut y = vec![pool.zero(); n];
        for i in 0..n {
            let mut terms = vec![(1.0, b[i])];
            for k in 0..i {
                let t = pool.mul(self.l[i][k], y[k]);
                terms.push((-1.0, t));
            }
            y[i] = pool.linear_combination(terms, 0.0);
        }
        let mut x = vec![pool.zero(); n];
        for i in (0..n).rev() {
            let z = pool.div(y[i], self.d[i]);
            let mut terms = vec![(1.0, z)];
            for k in i + 1..n {
                let t = pool.mul(self.l[k][i], x[k]);
                terms.push((-1.0, t));
            }
            x[i] = pool.linear_combination(terms, 0.0);
        }
        x
    }
}
