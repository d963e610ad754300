//! Linear-quadratic regulators: continuous (CARE) and discrete (DARE) algebraic Riccati
//! equations, with zero-order-hold discretisation.
//!
//! CARE: the matrix sign function of the Hamiltonian (Newton iteration with determinantal
//! scaling) gives a stabilising first solution, which Newton–Kleinman iterations (one
//! Lyapunov solve each) refine to full accuracy — both methods with a long accuracy record
//! (Roberts 1971, Byers 1987; Kleinman 1968). DARE: the structure-preserving doubling
//! algorithm (Chu, Fan, Lin 2005), quadratically convergent. Every solution comes with its
//! relative residual, the closed-loop eigenvalues and a stabilising check; inputs that have no
//! stabilising solution get a clear error instead of a meaningless gain.

use nalgebra::{Complex, DMatrix, DVector};

/// Why no LQR gain exists (or could be computed).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LqrError {
    /// R is not symmetric positive definite.
    #[error("R must be symmetric positive definite")]
    RNotPositiveDefinite,
    /// Q is not symmetric positive semi-definite.
    #[error("Q must be symmetric positive semi-definite (smallest eigenvalue {0:e})")]
    QNotPositiveSemiDefinite(f64),
    /// A mode with Re λ ≥ 0 (|λ| ≥ 1 discrete) that B cannot move.
    #[error("(A, B) is not stabilisable: the mode λ = {re} {im:+}i cannot be moved by the inputs")]
    NotStabilisable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// A mode with Re λ ≥ 0 that Q does not see.
    #[error("(A, Q^½) is not detectable: the mode λ = {re} {im:+}i has no weight in Q, so the cost cannot see it")]
    NotDetectable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// The Hamiltonian (or symplectic pencil) has eigenvalues on the stability boundary.
    #[error("the Hamiltonian has eigenvalues on the imaginary axis (|Re λ| = {0:e}): no stabilising solution")]
    ImaginaryAxis(f64),
    /// An iteration did not converge.
    #[error("the Riccati iteration did not converge ({0})")]
    NoConvergence(&'static str),
    /// Matrix sizes do not fit.
    #[error("matrix sizes do not fit: {0}")]
    Dimensions(String),
    /// A or B has an entry that is not finite (the model overflows at the operating point).
    #[error("the linearised model is not finite here (an entry of A or B is {0}): the operating point is outside the range the model can be evaluated in")]
    NotFinite(f64),
}

/// The most QR sweeps of an eigenvalue computation: convergence takes a few per eigenvalue,
/// so this only stops a matrix that cannot converge (nalgebra's default is unbounded).
const EIGEN_SWEEPS: usize = 10_000;

/// Eigenvalues of a real square matrix by a Schur decomposition with a capped iteration;
/// `None` when an entry is not finite or the iteration does not converge, at machine precision
/// or at the looser tolerances a defective eigenvalue needs.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    // A defective eigenvalue — the zero-order-hold model of a gravity-compensated arm without
    // friction has every mode at z = 1, in 2×2 Jordan blocks, plus rounding — can keep the QR
    // iteration from meeting machine precision (the UR5's 12×12 does); such an eigenvalue is
    // only defined to about the square root of the rounding anyway, so looser tolerances follow.
    // The shifted QR iteration can also stall on such a cluster from one start and not from
    // another: Aᵀ and the reversal P A P have A's eigenvalues exactly (an orthogonal
    // similarity, a transpose) and start it elsewhere.
    let n = m.nrows();
    let starts: [&dyn Fn() -> DMatrix<f64>; 3] = [&|| m.clone(), &|| m.transpose(), &|| {
        DMatrix::from_fn(n, n, |i, j| m[(n - 1 - i, n - 1 - j)])
    }];
    starts.iter().find_map(|start| {
        let start = start();
        [f64::EPSILON, 1e-12, 1e-9].iter().find_map(|&tolerance| {
            let schur = nalgebra::linalg::Schur::try_new(start.clone(), tolerance, EIGEN_SWEEPS)?;
            Some(schur.complex_eigenvalues().iter().copied().collect())
        })
    })
}

fn check_finite(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), LqrError> {
    match a.iter().chain(b.iter()).find(|v| !v.is_finite()) {
        Some(&v) => Err(LqrError::NotFinite(v)),
        None => Ok(()),
    }
}

/// A solved regulator: u = −K x minimises ∫ xᵀQx + uᵀRu (or the discrete sum).
#[derive(Clone, Debug)]
pub struct LqrSolution {
    /// The gain, inputs × states.
    pub k: DMatrix<f64>,
    /// The stabilising Riccati solution, symmetric positive semi-definite.
    pub p: DMatrix<f64>,
    /// Relative residual of the Riccati equation (Frobenius norms).
    pub residual: f64,
    /// Eigenvalues of A − BK.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    /// True when every closed-loop eigenvalue has Re < 0 (|λ| < 1 discrete).
    pub stabilising: bool,
}

fn check_sizes(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(), LqrError> {
    let (n, m) = (a.nrows(), b.ncols());
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) {
        return Err(LqrError::Dimensions(format!(
            "A {:?}, B {:?}, Q {:?}, R {:?}",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape()
        )));
    }
    Ok(())
}

fn symmetric_part(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

fn check_weights(q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<(), LqrError> {
    let scale = r.amax().max(f64::MIN_POSITIVE);
    if (r - r.transpose()).amax() > 1e-12 * scale || symmetric_part(r).cholesky().is_none() {
        return Err(LqrError::RNotPositiveDefinite);
    }
    let qs = symmetric_part(q);
    let smallest = qs.clone().symmetric_eigenvalues().min();
    if smallest < -1e-12 * qs.amax().max(f64::MIN_POSITIVE) {
        return Err(LqrError::QNotPositiveSemiDefinite(smallest));
    }
    Ok(())
}

/// A symmetric square root factor C with CᵀC = Q (for detectability).
fn sqrt_factor(q: &DMatrix<f64>) -> DMatrix<f64> {
    let e = symmetric_part(q).symmetric_eigen();
    let d = e.eigenvalues.map(|v| v.max(0.0).sqrt());
    DMatrix::from_diagonal(&d) * e.eigenvectors.transpose()
}

/// Numerical rank of a complex matrix by its singular values.
fn rank(m: &DMatrix<Complex<f64>>) -> usize {
    let sv = m.clone().svd(false, false).singular_values;
    let tol = sv.max() * 1e-9 * (m.nrows().max(m.ncols()) as f64);
    sv.iter().filter(|&&s| s > tol.max(1e-300)).count()
}

fn to_complex(m: &DMatrix<f64>) -> DMatrix<Complex<f64>> {
    m.map(|v| Complex::new(v, 0.0))
}

/// PBH tests on every mode that needs stabilising (`unstable` decides which).
fn check_modes(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    unstable: impl Fn(Complex<f64>) -> bool,
) -> Result<(), LqrError> {
    let n = a.nrows();
    let modes = eigenvalues(a).ok_or(LqrError::NoConvergence("eigenvalues of A"))?;
    for lambda in modes.into_iter().filter(|&l| unstable(l)) {
        let shifted = to_complex(a) - DMatrix::<Complex<f64>>::identity(n, n) * lambda;
        let mut ctrl = DMatrix::<Complex<f64>>::zeros(n, n + b.ncols());
        ctrl.view_mut((0, 0), (n, n)).copy_from(&shifted);
        ctrl.view_mut((0, n), (n, b.ncols()))
            .copy_from(&to_complex(b));
        if rank(&ctrl) < n {
            return Err(LqrError::NotStabilisable {
                re: lambda.re,
                im: lambda.im,
            });
        }
        let mut obs = DMatrix::<Complex<f64>>::zeros(n + c.nrows(), n);
        obs.view_mut((0, 0), (n, n)).copy_from(&shifted);
        obs.view_mut((n, 0), (c.nrows(), n))
            .copy_from(&to_complex(c));
        if rank(&obs) < n {
            return Err(LqrError::NotDetectable {
                re: lambda.re,
                im: lambda.im,
            });
        }
    }
    Ok(())
}

fn frobenius(m: &DMatrix<f64>) -> f64 {
    m.norm()
}

/// AᵀP + PA − PBR⁻¹BᵀP + Q, and its relative size.
fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> (DMatrix<f64>, f64) {
    let atp = a.transpose() * p;
    let pbrbp = p * b * r_inv * b.transpose() * p;
    let res = &atp + atp.transpose() - &pbrbp + q;
    let scale = 2.0 * frobenius(&atp) + frobenius(&pbrbp) + frobenius(q);
    let rel = frobenius(&res) / scale.max(f64::MIN_POSITIVE);
    (res, rel)
}

/// Solves X from Aᵀ X + X A = −C (A n×n) through the Kronecker form.
fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    // vec(AᵀX + XA) = (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(X), column-major vec.
    let big = id.kronecker(&a.transpose()) + a.transpose().kronecker(&id);
    let rhs = DVector::from_iterator(n * n, c.iter().map(|v| -v));
    let x = big.lu().solve(&rhs)?;
    Some(symmetric_part(&DMatrix::from_column_slice(
        n,
        n,
        x.as_slice(),
    )))
}

/// The matrix sign function by scaled Newton iteration.
fn sign(h: &DMatrix<f64>) -> Result<DMatrix<f64>, LqrError> {
    let n = h.nrows() as f64;
    let mut z = h.clone();
    for _ in 0..100 {
        let inv = z.clone().try_inverse().ok_or(LqrError::NoConvergence(
            "singular iterate in the sign function",
        ))?;
        let det = z.determinant().abs();
        let c = if det > 0.0 && det.is_finite() {
            det.powf(1.0 / n)
        } else {
            1.0
        };
        let next = (&z / c + inv * c) * 0.5;
        let change = frobenius(&(&next - &z)) / frobenius(&next).max(f64::MIN_POSITIVE);
        z = next;
        if change < 1e-13 {
            return Ok(z);
        }
    }
    Err(LqrError::NoConvergence("sign function"))
}

fn closed_loop(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<Vec<Complex<f64>>, LqrError> {
    let mut e =
        eigenvalues(&(a - b * k)).ok_or(LqrError::NoConvergence("closed-loop eigenvalues"))?;
    e.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(e)
}

/// The input checks both Riccati solvers make, in the order their errors are reported: sizes,
/// finite entries, weights, every mode that `unstable` selects stabilisable and detectable
/// through Q, then R invertible. Returns the state dimension N, R⁻¹ and G = B R⁻¹ Bᵀ.
fn checked(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    unstable: impl Fn(Complex<f64>) -> bool,
) -> Result<(usize, DMatrix<f64>, DMatrix<f64>), LqrError> {
    check_sizes(a, b, q, r)?;
    check_finite(a, b)?;
    check_weights(q, r)?;
    check_modes(a, b, &sqrt_factor(q), unstable)?;
    let r_inv = symmetric_part(r)
        .try_inverse()
        .ok_or(LqrError::RNotPositiveDefinite)?;
    let g = b * &r_inv * b.transpose();
    Ok((a.nrows(), r_inv, g))
}

/// Continuous-time LQR: P solves AᵀP + PA − PBR⁻¹BᵀP + Q = 0, K = R⁻¹BᵀP.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<LqrSolution, LqrError> {
    let (n, r_inv, g) = checked(a, b, q, r, |l| l.re >= -1e-12 * (1.0 + l.norm()))?;
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let boundary = eigenvalues(&h)
        .ok_or(LqrError::NoConvergence("eigenvalues of the Hamiltonian"))?
        .iter()
        .map(|l| l.re.abs() / (1.0 + l.norm()))
        .fold(f64::INFINITY, f64::min);
    if boundary < 1e-10 {
        return Err(LqrError::ImaginaryAxis(boundary));
    }
    let w = sign(&h)?;
    // sign(H) is −1 on the stable invariant subspace: (W + I)[I; P] = 0 ⇔
    // [W12; W22 + I] P = −[W11 + I; W21].
    let id = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &id));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + &id)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    let p0 = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|_| LqrError::NoConvergence("invariant subspace"))?;
    let mut p = symmetric_part(&p0);
    // Newton–Kleinman refinement: K_i = R⁻¹BᵀP_i; (A − BK_i)ᵀP + P(A − BK_i) = −(Q + K_iᵀRK_i).
    let mut best = care_residual(a, b, q, &r_inv, &p).1;
    for _ in 0..20 {
        if best < 1e-14 {
            break;
        }
        let k = &r_inv * b.transpose() * &p;
        let acl = a - b * &k;
        let c = q + k.transpose() * r * &k;
        let Some(next) = lyapunov(&acl, &c) else {
            break;
        };
        let rel = care_residual(a, b, q, &r_inv, &next).1;
        if rel < best {
            best = rel;
            p = next;
        } else {
            break;
        }
    }
    let k = &r_inv * b.transpose() * &p;
    let eig = closed_loop(a, b, &k)?;
    let stabilising = eig.iter().all(|l| l.re < 0.0);
    Ok(LqrSolution {
        k,
        p,
        residual: best,
        closed_loop_eigenvalues: eig,
        stabilising,
    })
}

/// Exact zero-order-hold discretisation: [Ad Bd; 0 I] = exp([A B; 0 0]·T).
pub fn discretize(a: &DMatrix<f64>, b: &DMatrix<f64>, period: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = DMatrix::<f64>::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * period));
    big.view_mut((0, n), (n, m)).copy_from(&(b * period));
    if !big.iter().all(|v| v.is_finite()) {
        // No exponential of a non-finite matrix (its scaling would not end); `dare` then
        // reports the model as not finite.
        return (
            DMatrix::from_element(n, n, f64::NAN),
            DMatrix::from_element(n, m, f64::NAN),
        );
    }
    let e = big.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// P − (AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q), relative.
fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let apa = a.transpose() * p * a;
    let bpa = b.transpose() * p * a;
    let s = r + b.transpose() * p * b;
    let Some(s_inv) = s.try_inverse() else {
        return f64::INFINITY;
    };
    let corr = bpa.transpose() * s_inv * &bpa;
    let res = p - (&apa - &corr + q);
    frobenius(&res)
        / (frobenius(p) + frobenius(&apa) + frobenius(&corr) + frobenius(q)).max(f64::MIN_POSITIVE)
}

/// Discrete-time LQR: P solves P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q, K = (R + BᵀPB)⁻¹BᵀPA.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<LqrSolution, LqrError> {
    let (n, _, g) = checked(a, b, q, r, |l| l.norm() >= 1.0 - 1e-12)?;
    let id = DMatrix::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (a.clone(), g, symmetric_part(q));
    let mut converged = false;
    for _ in 0..100 {
        let w = (&id + &gk * &hk)
            .try_inverse()
            .ok_or(LqrError::NoConvergence("doubling: singular I + GH"))?;
        let a_next = &ak * &w * &ak;
        let g_next = symmetric_part(&(&gk + &ak * &w * &gk * ak.transpose()));
        let h_next = symmetric_part(&(&hk + ak.transpose() * &hk * &w * &ak));
        let change = frobenius(&(&h_next - &hk)) / frobenius(&h_next).max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(LqrError::ImaginaryAxis(0.0));
        }
        if change < 1e-15 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(LqrError::NoConvergence("doubling algorithm"));
    }
    let p = hk;
    let s = r + b.transpose() * &p * b;
    let k = s
        .try_inverse()
        .ok_or(LqrError::NoConvergence("R + BᵀPB singular"))?
        * b.transpose()
        * &p
        * a;
    let residual = dare_residual(a, b, q, r, &p);
    let eig = closed_loop(a, b, &k)?;
    let stabilising = eig.iter().all(|l| l.norm() < 1.0);
    Ok(LqrSolution {
        k,
        p,
        residual,
        closed_loop_eigenvalues: eig,
        stabilising,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, v)
    }

    #[test]
    fn double_integrator_has_the_textbook_gain() {
        let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        for (q1, q2, r) in [(1.0, 1.0, 1.0), (20.0, 3.0, 0.5), (100.0, 0.0, 7.0)] {
            let s = care(&a, &b, &m(2, 2, &[q1, 0.0, 0.0, q2]), &m(1, 1, &[r])).unwrap();
            let k1 = (q1 / r).sqrt();
            let k2 = (q2 / r + 2.0 * k1).sqrt();
            assert!(
                (s.k[(0, 0)] - k1).abs() < 1e-12 * k1 && (s.k[(0, 1)] - k2).abs() < 1e-12 * k2,
                "{} vs {k1} {k2}",
                s.k
            );
            assert!(s.residual < 1e-13 && s.stabilising);
        }
    }

    #[test]
    fn scalar_systems_match_closed_forms() {
        for (a, b, q, r) in [
            (1.0, 2.0, 3.0, 0.5),
            (-2.0, 0.3, 1.0, 4.0),
            (0.0, 1.0, 1.0, 1.0),
        ] {
            let [am, bm, qm, rm] = [a, b, q, r].map(|v| m(1, 1, &[v]));
            let s = care(&am, &bm, &qm, &rm).unwrap();
            let p = (a * r + (a * a * r * r + b * b * q * r).sqrt()) / (b * b);
            assert!((s.p[(0, 0)] - p).abs() < 1e-12 * p, "{} vs {p}", s.p);
            // discrete scalar: p = a²p − a²b²p²/(r + b²p) + q, the positive root of
            // b²p² + (r(1 − a²) − qb²)p − qr = 0
            let d = dare(&am, &bm, &qm, &rm).unwrap();
            let (qa, qb, qc) = (b * b, r * (1.0 - a * a) - q * b * b, -q * r);
            let pd = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
            assert!((d.p[(0, 0)] - pd).abs() < 1e-11 * pd, "{} vs {pd}", d.p);
            assert!(d.stabilising && d.residual < 1e-13);
        }
    }

    #[test]
    fn discrete_gain_converges_to_continuous_gain() {
        let a = m(2, 2, &[0.0, 1.0, 2.0, -0.1]);
        let b = m(2, 1, &[0.0, 1.0]);
        let (q, r) = (m(2, 2, &[10.0, 0.0, 0.0, 1.0]), m(1, 1, &[0.1]));
        let kc = care(&a, &b, &q, &r).unwrap().k;
        let mut last = f64::INFINITY;
        for period in [1e-1, 1e-2, 1e-3, 1e-4] {
            let (ad, bd) = discretize(&a, &b, period);
            // The discrete cost sums per sample: weights scale with the period.
            let kd = dare(&ad, &bd, &(&q * period), &(&r * period)).unwrap().k;
            let err = (&kd - &kc).amax() / kc.amax();
            assert!(err < last, "period {period}: {err} not below {last}");
            last = err;
        }
        assert!(last < 1e-3, "{last}");
    }

    #[test]
    fn impossible_problems_are_reported() {
        let a = m(2, 2, &[1.0, 0.0, 0.0, 2.0]);
        let b = m(2, 1, &[1.0, 0.0]);
        let q = DMatrix::identity(2, 2);
        let r = m(1, 1, &[1.0]);
        assert!(
            matches!(care(&a, &b, &q, &r), Err(LqrError::NotStabilisable { re, .. }) if (re - 2.0).abs() < 1e-12)
        );
        let b2 = m(2, 1, &[1.0, 1.0]);
        let q0 = m(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        assert!(matches!(
            care(&a, &b2, &q0, &r),
            Err(LqrError::NotDetectable { .. })
        ));
        assert_eq!(
            care(&a, &b2, &q, &m(1, 1, &[-1.0])).unwrap_err(),
            LqrError::RNotPositiveDefinite
        );
        // An undamped oscillator with no state weight on it: Hamiltonian on the imaginary axis.
        let osc = m(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let err = care(&osc, &b2, &DMatrix::zeros(2, 2), &r).unwrap_err();
        assert!(
            matches!(
                err,
                LqrError::NotDetectable { .. } | LqrError::ImaginaryAxis(_)
            ),
            "{err:?}"
        );
    }
}
