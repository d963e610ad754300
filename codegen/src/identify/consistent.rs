//! A physically consistent set of standard parameters π that fits the data: every link's
//! pseudo-inertia positive semi-definite and every friction and armature ≥ 0, closest to the
//! model's prior where the data say nothing. It owns the parametrisation and its solver; it
//! reads the data only through a [`Fit`]'s normal equations.
//!
//! **The problem**: minimise ‖Σ^{-1/2}(W_b K π − τ)‖² + λ ‖(π − π_prior) / s‖², with Σ the
//! fit's per-joint noise σ̂_j² (its weights). With the weighted normal equations A_w, b_w and
//! the weighted estimate β̂ = A_w⁻¹ b_w the data term is (K π − β̂)ᵀ A_w (K π − β̂) + const:
//! each iteration costs O((13 n)²) whatever the log's length.
//!
//! **The parametrisation** (Rucker & Wensing 2022): each link's pseudo-inertia
//! J = [[Σ, h], [hᵀ, m]] (Σ = ∫ r rᵀ dm = ½ tr(I)·1 − I, h = m c) is U Uᵀ with
//! U = e^α [[e^{d1}, s12, s13, t1], [0, e^{d2}, s23, t2], [0, 0, e^{d3}, t3], [0, 0, 0, 1]]:
//! every θ = (α, d, s, t) ∈ ℝ¹⁰ gives a positive definite J and every positive definite J has
//! one θ, so the constraint disappears. Friction and armature are kept ≥ 0 as bounds (a
//! projected step: one at 0 whose gradient points outwards stays there); a square θ² would
//! leave one that reached 0 stuck where its gradient vanishes.
//!
//! **The solver**: Levenberg–Marquardt of our own (13 n unknowns with analytic first and
//! second derivatives need no solver crate; an SDP solver would bring a dependency for 4 × 4
//! cones). The cost is a quadratic in π composed with π(θ); the step is the damped Newton step
//! (Gauss–Newton's Pᵀ M P, P = ∂π/∂θ, plus the gradient times π(θ)'s curvature) where that is
//! positive definite, the damped Gauss–Newton step where not. Data weights from hundreds of
//! thousands of rows outweigh the prior by 1e10 and more, which makes the valley of good fits
//! in θ long, narrow and curved; so the data term's weight is raised tenfold per stage, from
//! where it balances the prior's up to 1, each stage starting at the last one's minimum
//! (a continuation; without it LM stalled at a residual 1e3 times the noise in our tests).
//!
//! **λ and the scales**: λ = 1 with s the prior's standard deviations (20 % of each link's
//! size: mass m_s, its mass radius ℓ = √(tr Σ / m_s), so first moments 0.2 m_s ℓ, inertias
//! 0.2 m_s ℓ², friction 0.2 of its prior or of the link's gravity torque m_s g ℓ): the result
//! is then the maximum a posteriori estimate for Gaussian noise of σ̂_j and a Gaussian prior.
//! Where the data excite a parameter combination they outweigh the prior by the number of
//! samples; the prior only decides what they cannot see (K's null space) and where the
//! unconstrained estimate is infeasible.

use nalgebra::{DMatrix, DVector, Matrix4, SymmetricEigen};

use super::fit::Fit;
use super::{Parameters, PER_JOINT};

/// How the consistent fit is set up (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConsistentOptions {
    /// The prior term's weight λ.
    pub lambda: f64,
    /// The prior's standard deviation relative to each link's size.
    pub relative_scale: f64,
    /// The Levenberg–Marquardt iteration limit.
    pub max_iterations: usize,
}

impl Default for ConsistentOptions {
    fn default() -> Self {
        ConsistentOptions {
            lambda: 1.0,
            relative_scale: 0.2,
            max_iterations: 2000,
        }
    }
}

/// A physically consistent estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Consistent {
    /// The standard parameters π, joint by joint ([`PER_JOINT`] each).
    pub pi: Vec<f64>,
    /// Its base parameters K π.
    pub beta: Vec<f64>,
    /// Residual RMS per joint on the fitting data (N·m or N).
    pub fit_rms: Vec<f64>,
    /// The data term (K π − β̂)ᵀ A_w (K π − β̂): how much worse than the unconstrained fit, in
    /// units of the noise (about r for a consistent truth with noise, 0 without).
    pub data_cost: f64,
    /// The prior term λ ‖(π − π_prior) / s‖².
    pub prior_cost: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Whether the last stage ended at a minimum (a relative cost decrease below 1e-13, or no
    /// descent left) before the iteration limit.
    pub converged: bool,
}

/// The pseudo-inertia J = [[½ tr(I)·1 − I, h], [hᵀ, m]] of one link's first 10 standard
/// parameters (m, mx, my, mz, ixx, ixy, iyy, ixz, iyz, izz; inertia about the link frame's
/// origin).
pub fn pseudo_inertia(link: &[f64]) -> Matrix4<f64> {
    let [m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz] = std::array::from_fn(|i| link[i]);
    let half = 0.5 * (ixx + iyy + izz);
    Matrix4::new(
        half - ixx,
        -ixy,
        -ixz,
        hx,
        -ixy,
        half - iyy,
        -iyz,
        hy,
        -ixz,
        -iyz,
        half - izz,
        hz,
        hx,
        hy,
        hz,
        m,
    )
}

/// Whether every link's pseudo-inertia in the standard parameters `pi` (joint by joint) is
/// positive semi-definite, to rounding (eigenvalues ≥ −1e-12 of the largest).
pub fn pseudo_inertia_is_psd(pi: &[f64]) -> bool {
    pi.chunks(PER_JOINT).all(|link| {
        let eigen = SymmetricEigen::new(pseudo_inertia(link));
        let largest = eigen.eigenvalues.amax();
        eigen.eigenvalues.iter().all(|&l| l >= -1e-12 * largest)
    })
}

/// Whether `pi` is physically consistent: pseudo-inertias PSD, friction and armature ≥ 0.
pub fn is_physically_consistent(pi: &[f64]) -> bool {
    pseudo_inertia_is_psd(pi)
        && pi
            .chunks(PER_JOINT)
            .all(|j| j[10..13].iter().all(|&f| f >= 0.0))
}

/// The 10 inertial standard parameters of a pseudo-inertia J (the inverse of
/// [`pseudo_inertia`]; linear in J).
fn link_parameters(j: &Matrix4<f64>) -> [f64; 10] {
    let (sxx, syy, szz) = (j[(0, 0)], j[(1, 1)], j[(2, 2)]);
    [
        j[(3, 3)],
        j[(0, 3)],
        j[(1, 3)],
        j[(2, 3)],
        syy + szz,
        -j[(0, 1)],
        sxx + szz,
        -j[(0, 2)],
        -j[(1, 2)],
        sxx + syy,
    ]
}

/// U(θ) for θ = (α, d1, d2, d3, s12, s13, s23, t1, t2, t3).
fn upper(theta: &[f64]) -> Matrix4<f64> {
    let [_, d1, d2, d3, s12, s13, s23, t1, t2, t3] = std::array::from_fn(|i| theta[i]);
    #[rustfmt::skip]
    let u = Matrix4::new(
        d1.exp(), s12, s13, t1,
        0.0, d2.exp(), s23, t2,
        0.0, 0.0, d3.exp(), t3,
        0.0, 0.0, 0.0, 1.0,
    );
    u * theta[0].exp()
}

/// ∂U/∂θ_i.
fn upper_derivative(theta: &[f64], i: usize) -> Matrix4<f64> {
    let scale = theta[0].exp();
    let mut d = Matrix4::zeros();
    match i {
        0 => return upper(theta),
        1..=3 => d[(i - 1, i - 1)] = scale * theta[i].exp(),
        4 => d[(0, 1)] = scale,
        5 => d[(0, 2)] = scale,
        6 => d[(1, 2)] = scale,
        _ => d[(i - 7, 3)] = scale,
    }
    d
}

/// ∂²U/∂θ_a∂θ_b: U is e^α times entries that are linear in s and t and exponential in d.
fn upper_second(theta: &[f64], a: usize, b: usize) -> Matrix4<f64> {
    match (a, b) {
        (0, other) | (other, 0) => upper_derivative(theta, other),
        (1..=3, _) if a == b => upper_derivative(theta, a),
        _ => Matrix4::zeros(),
    }
}

/// Σ_i g_i ∂²π_i/∂θ∂θᵀ of one joint, 13 × 13: the Newton term Gauss–Newton leaves out.
fn joint_curvature(theta: &[f64], g: &[f64]) -> DMatrix<f64> {
    let u = upper(theta);
    let first: Vec<Matrix4<f64>> = (0..10).map(|i| upper_derivative(theta, i)).collect();
    let mut out = DMatrix::zeros(PER_JOINT, PER_JOINT);
    for a in 0..10 {
        for b in a..10 {
            let uab = upper_second(theta, a, b);
            let d2j = uab * u.transpose()
                + first[a] * first[b].transpose()
                + first[b] * first[a].transpose()
                + u * uab.transpose();
            let value: f64 = link_parameters(&d2j)
                .iter()
                .zip(g)
                .map(|(p, g)| p * g)
                .sum();
            out[(a, b)] = value;
            out[(b, a)] = value;
        }
    }
    // Friction and armature are θ itself: no curvature.
    out
}

/// One joint's 13 standard parameters from its 13 θ.
fn joint_parameters(theta: &[f64]) -> [f64; PER_JOINT] {
    let u = upper(theta);
    let link = link_parameters(&(u * u.transpose()));
    std::array::from_fn(|i| if i < 10 { link[i] } else { theta[i] })
}

/// ∂π/∂θ of one joint, 13 × 13 (column i = ∂π/∂θ_i).
fn joint_jacobian(theta: &[f64]) -> DMatrix<f64> {
    let u = upper(theta);
    let mut out = DMatrix::zeros(PER_JOINT, PER_JOINT);
    for i in 0..10 {
        let du = upper_derivative(theta, i);
        let column = link_parameters(&(du * u.transpose() + u * du.transpose()));
        out.view_mut((0, i), (10, 1)).copy_from_slice(&column);
    }
    for i in 10..PER_JOINT {
        out[(i, i)] = 1.0;
    }
    out
}

/// θ for one joint's standard parameters, made strictly feasible: the pseudo-inertia's
/// negative eigenvalues clamped to 0, then 1e-4 of the link's scale added
/// (diag(m_s ℓ², m_s ℓ², m_s ℓ², m_s)); friction and armature at least 0.
fn joint_theta(pi: &[f64], scale: &[f64]) -> [f64; PER_JOINT] {
    let eigen = SymmetricEigen::new(pseudo_inertia(pi));
    let clamped = eigen.eigenvalues.map(|l| l.max(0.0));
    let mut j =
        eigen.eigenvectors * Matrix4::from_diagonal(&clamped) * eigen.eigenvectors.transpose();
    let (mass, radius2) = (scale[0], scale[4] / scale[0]);
    for i in 0..3 {
        j[(i, i)] += 1e-4 * mass * radius2;
    }
    j[(3, 3)] += 1e-4 * mass;
    // J = U Uᵀ with U upper triangular: the Cholesky factor of the reversed matrix, reversed.
    let reversed = Matrix4::from_fn(|r, c| j[(3 - r, 3 - c)]);
    let l = nalgebra::Cholesky::new(reversed)
        .expect("a clamped pseudo-inertia plus a positive diagonal is positive definite")
        .l();
    let u = Matrix4::from_fn(|r, c| l[(3 - r, 3 - c)]);
    let e = u[(3, 3)];
    let mut theta = [0.0; PER_JOINT];
    theta[0] = e.ln();
    for k in 0..3 {
        theta[1 + k] = (u[(k, k)] / e).ln();
        theta[7 + k] = u[(k, 3)] / e;
    }
    (theta[4], theta[5], theta[6]) = (u[(0, 1)] / e, u[(0, 2)] / e, u[(1, 2)] / e);
    for i in 10..PER_JOINT {
        theta[i] = pi[i].max(0.0);
    }
    theta
}

/// The prior's standard deviations s per standard parameter (see the module doc).
pub fn prior_scales(parameters: &Parameters, relative: f64) -> Vec<f64> {
    let masses: Vec<f64> = parameters
        .prior
        .chunks(PER_JOINT)
        .map(|j| j[0].max(0.0))
        .collect();
    let mean = masses.iter().sum::<f64>() / masses.len().max(1) as f64;
    let typical = if mean > 0.0 { mean } else { 1.0 };
    let mut scales = Vec::with_capacity(parameters.prior.len());
    for (joint, &m) in parameters.prior.chunks(PER_JOINT).zip(&masses) {
        let mass = m.max(0.1 * typical);
        let j = pseudo_inertia(joint);
        let trace = (j[(0, 0)] + j[(1, 1)] + j[(2, 2)]).max(0.0);
        let radius = (trace / mass).sqrt().max(0.01);
        let torque = mass * 9.81 * radius;
        let size = [mass, mass * radius, mass * radius * radius];
        for i in 0..PER_JOINT {
            let floor = match i {
                0 => size[0],
                1..=3 => size[1],
                4..=9 | 12 => size[2],
                _ => torque,
            };
            scales.push(relative * joint[i].abs().max(floor));
        }
    }
    scales
}

/// The quadratic the solver minimises: cost(π) = w (Kπ − β̂)ᵀ A (Kπ − β̂) + λ ‖(π − π₀)/s‖²,
/// w the data term's weight during the continuation (1 at the end).
struct Quadratic {
    k: DMatrix<f64>,
    a: DMatrix<f64>,
    beta_hat: DVector<f64>,
    prior: DVector<f64>,
    /// λ / s² per standard parameter.
    weight: DVector<f64>,
    /// Kᵀ A K.
    data_hessian: DMatrix<f64>,
}

impl Quadratic {
    fn new(fit: &Fit, parameters: &Parameters, options: &ConsistentOptions) -> Quadratic {
        let (r, p) = (parameters.base_count(), parameters.prior.len());
        let mut k = DMatrix::zeros(r, p);
        for (row, terms) in parameters.base.iter().enumerate() {
            for &(i, c) in terms {
                k[(row, i)] += c;
            }
        }
        let scales = prior_scales(parameters, options.relative_scale);
        let weight = DVector::from_iterator(p, scales.iter().map(|s| options.lambda / (s * s)));
        Quadratic {
            data_hessian: k.transpose() * &fit.weighted_gram * &k,
            a: fit.weighted_gram.clone(),
            beta_hat: DVector::from_column_slice(&fit.beta),
            prior: DVector::from_column_slice(&parameters.prior),
            k,
            weight,
        }
    }

    /// (data term, prior term), both unweighted by w.
    fn costs(&self, pi: &DVector<f64>) -> (f64, f64) {
        let misfit = &self.k * pi - &self.beta_hat;
        let offset = pi - &self.prior;
        let prior = offset
            .iter()
            .zip(self.weight.iter())
            .map(|(o, w)| w * o * o)
            .sum();
        (misfit.dot(&(&self.a * &misfit)), prior)
    }

    /// The gradient / 2 at data weight `w`.
    fn gradient(&self, pi: &DVector<f64>, w: f64) -> DVector<f64> {
        let misfit = &self.k * pi - &self.beta_hat;
        self.k.transpose() * (&self.a * misfit) * w + (pi - &self.prior).component_mul(&self.weight)
    }

    /// The Hessian / 2 at data weight `w`.
    fn hessian(&self, w: f64) -> DMatrix<f64> {
        &self.data_hessian * w + DMatrix::from_diagonal(&self.weight)
    }
}

/// Where the solver is: θ, π(θ) and the two cost terms.
#[derive(Clone)]
struct State {
    theta: DVector<f64>,
    pi: DVector<f64>,
    data: f64,
    prior: f64,
}

impl State {
    fn new(theta: DVector<f64>, quadratic: &Quadratic) -> State {
        let pi = parameters_of(&theta);
        let (data, prior) = quadratic.costs(&pi);
        State {
            theta,
            pi,
            data,
            prior,
        }
    }

    fn cost(&self, w: f64) -> f64 {
        w * self.data + self.prior
    }
}

/// Damped Newton iterations at data weight `w` from `state`: (iterations, converged).
fn minimise(quadratic: &Quadratic, state: &mut State, w: f64, limit: usize) -> (usize, bool) {
    let mut damping = 1e-3;
    let hessian_pi = quadratic.hessian(w);
    for iteration in 1..=limit {
        let p = jacobian_of(&state.theta);
        let gradient_pi = quadratic.gradient(&state.pi, w);
        let gradient = p.transpose() * &gradient_pi;
        let gauss_newton = p.transpose() * &hessian_pi * &p;
        let hessian = &gauss_newton + curvature_of(&state.theta, &gradient_pi);
        // Friction and armature at their bound 0 with the gradient pushing outwards stay.
        let fixed: Vec<bool> = (0..gradient.len())
            .map(|i| i % PER_JOINT >= 10 && state.theta[i] <= 0.0 && gradient[i] > 0.0)
            .collect();
        loop {
            // The Newton step where the damped Hessian is positive definite, else Gauss–Newton.
            let step = damped_step(&gauss_newton, &hessian, &gradient, damping, &fixed)
                .or_else(|| damped_step(&gauss_newton, &gauss_newton, &gradient, damping, &fixed));
            let Some(step) = step else {
                damping *= 10.0;
                if damping > 1e12 {
                    // Not even the damped Gauss–Newton matrix factors: rounding has won.
                    return (iteration, false);
                }
                continue;
            };
            let mut theta = &state.theta + step;
            for i in (0..theta.len()).filter(|i| i % PER_JOINT >= 10) {
                theta[i] = theta[i].max(0.0);
            }
            let trial = State::new(theta, quadratic);
            let (before, after) = (state.cost(w), trial.cost(w));
            if after < before {
                *state = trial;
                damping = (damping / 3.0).max(1e-12);
                if before - after <= 1e-13 * before {
                    return (iteration, true);
                }
                break;
            }
            damping *= 4.0;
            if damping > 1e12 {
                // No descent left at the resolution of the cost: a minimum.
                return (iteration, true);
            }
        }
    }
    (limit, false)
}

/// π(θ) for all joints.
fn parameters_of(theta: &DVector<f64>) -> DVector<f64> {
    let values = theta
        .as_slice()
        .chunks(PER_JOINT)
        .flat_map(joint_parameters);
    DVector::from_iterator(theta.len(), values)
}

/// ∂π/∂θ for all joints (block diagonal).
fn jacobian_of(theta: &DVector<f64>) -> DMatrix<f64> {
    block_diagonal(theta, |_, chunk| joint_jacobian(chunk))
}

/// Σ_i g_i ∂²π_i/∂θ∂θᵀ for all joints (block diagonal), for the gradient g = ∂cost/∂π.
fn curvature_of(theta: &DVector<f64>, g: &DVector<f64>) -> DMatrix<f64> {
    block_diagonal(theta, |at, chunk| {
        joint_curvature(chunk, &g.as_slice()[at..at + PER_JOINT])
    })
}

/// A block-diagonal matrix of one 13 × 13 block per joint, `block(offset, θ_joint)`.
fn block_diagonal(
    theta: &DVector<f64>,
    block: impl Fn(usize, &[f64]) -> DMatrix<f64>,
) -> DMatrix<f64> {
    let p = theta.len();
    let mut out = DMatrix::zeros(p, p);
    for (j, chunk) in theta.as_slice().chunks(PER_JOINT).enumerate() {
        let at = j * PER_JOINT;
        out.view_mut((at, at), (PER_JOINT, PER_JOINT))
            .copy_from(&block(at, chunk));
    }
    out
}

/// The physically consistent fit closest to the prior (see the module doc), from a weighted
/// least-squares [`Fit`] of the same model.
pub fn consistent_fit(
    fit: &Fit,
    parameters: &Parameters,
    options: &ConsistentOptions,
) -> Consistent {
    let quadratic = Quadratic::new(fit, parameters, options);
    let scales = prior_scales(parameters, options.relative_scale);
    let start = parameters
        .prior
        .chunks(PER_JOINT)
        .zip(scales.chunks(PER_JOINT))
        .flat_map(|(pi, s)| joint_theta(pi, s));
    let mut state = State::new(
        DVector::from_iterator(parameters.prior.len(), start),
        &quadratic,
    );
    // Continuation: the data term's weight grows tenfold per stage from where it balances the
    // prior's, each stage starting at the last one's minimum (see the module doc).
    let balance = quadratic.weight.sum() / quadratic.data_hessian.trace().max(f64::MIN_POSITIVE);
    let mut w = balance.min(1.0);
    let (mut iterations, mut converged) = (0, false);
    while iterations < options.max_iterations {
        let (used, done) = minimise(
            &quadratic,
            &mut state,
            w,
            options.max_iterations - iterations,
        );
        iterations += used;
        converged = done;
        if w == 1.0 {
            break;
        }
        w = (10.0 * w).min(1.0);
    }
    let State {
        pi, data, prior, ..
    } = state;
    let beta = &quadratic.k * &pi;
    Consistent {
        fit_rms: fit.normal.rms(&beta),
        beta: beta.iter().copied().collect(),
        pi: pi.iter().copied().collect(),
        data_cost: data,
        prior_cost: prior,
        iterations,
        converged,
    }
}

/// The damped Newton step −(H + μ diag G)⁻¹ g over the variables not `fixed` (their step is
/// 0), solved equilibrated by the Gauss–Newton matrix G's diagonal; `None` when the damped
/// matrix is not positive definite.
fn damped_step(
    gauss_newton: &DMatrix<f64>,
    hessian: &DMatrix<f64>,
    gradient: &DVector<f64>,
    damping: f64,
    fixed: &[bool],
) -> Option<DVector<f64>> {
    let p = hessian.nrows();
    let d = DVector::from_iterator(
        p,
        (0..p).map(|i| {
            let h = gauss_newton[(i, i)];
            if h > 0.0 {
                1.0 / h.sqrt()
            } else {
                1.0
            }
        }),
    );
    let scaled = DMatrix::from_fn(p, p, |i, k| match (fixed[i] || fixed[k], i == k) {
        (true, true) => 1.0,
        (true, false) => 0.0,
        (false, diagonal) => d[i] * hessian[(i, k)] * d[k] + if diagonal { damping } else { 0.0 },
    });
    let free_gradient = DVector::from_fn(p, |i, _| if fixed[i] { 0.0 } else { gradient[i] * d[i] });
    let cholesky = nalgebra::Cholesky::new(scaled)?;
    Some(-cholesky.solve(&free_gradient).component_mul(&d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::fit::fit;
    use crate::identify::test_arms::*;

    #[test]
    fn pseudo_inertias_of_bodies_are_psd_and_of_impossible_ones_not() {
        // A point mass (rank one), a box and the composition of both are PSD.
        let point = link(1.5, [0.3, -0.1, 0.2], [0.0; 3], [0.0; 3]);
        let solid = link(2.0, [0.1, 0.0, 0.0], [0.2, 0.05, 0.01], [0.0; 3]);
        assert!(pseudo_inertia_is_psd(&point) && pseudo_inertia_is_psd(&solid));
        assert!(pseudo_inertia_is_psd(
            &[point.clone(), solid.clone()].concat()
        ));
        // Negative mass; the triangle inequality broken (ixx > iyy + izz about the centre of
        // mass); a first moment too large for the inertia (|c| ≫ the mass's radius).
        let mut negative = solid.clone();
        negative[0] = -0.1;
        let mut triangle = link(1.0, [0.0; 3], [0.1, 0.1, 0.1], [0.0; 3]);
        triangle[4] = triangle[6] + triangle[9] + 1e-3;
        let mut far = solid.clone();
        far[1] = 2.0 * 0.5;
        for bad in [negative, triangle, far] {
            assert!(!pseudo_inertia_is_psd(&bad), "{bad:?}");
        }
    }

    #[test]
    fn the_parametrisation_inverts_and_its_jacobian_matches_finite_differences() {
        let pi = link(1.3, [0.2, 0.05, -0.03], [0.2, 0.03, 0.04], [0.3, 0.2, 0.05]);
        let scales = vec![1.0; PER_JOINT];
        let theta = joint_theta(&pi, &scales);
        let back = joint_parameters(&theta);
        // The start adds 1e-4 of the scale to the pseudo-inertia's diagonal.
        for i in 0..PER_JOINT {
            assert!(
                (back[i] - pi[i]).abs() < 3e-4,
                "{i}: {} vs {}",
                back[i],
                pi[i]
            );
        }
        let jacobian = joint_jacobian(&theta);
        for i in 0..PER_JOINT {
            let (mut plus, mut minus) = (theta, theta);
            plus[i] += 1e-6;
            minus[i] -= 1e-6;
            let (a, b) = (joint_parameters(&plus), joint_parameters(&minus));
            for row in 0..PER_JOINT {
                let numeric = (a[row] - b[row]) / 2e-6;
                assert!((jacobian[(row, i)] - numeric).abs() < 1e-7 * (1.0 + numeric.abs()));
            }
        }
    }

    /// The 2R prior of these tests: 30 % off [`planar_truth`] in mass and size, no friction.
    fn prior_30_percent_off() -> Vec<f64> {
        let mut prior = link(1.0, [0.25, 0.0, 0.0], [0.25, 0.02, 0.02], [0.0; 3]);
        prior.extend(link(1.1, [0.2, 0.0, 0.0], [0.2, 0.02, 0.02], [0.0; 3]));
        prior
    }

    /// A prior 30 % off in mass and size and without friction: noise-free data from a
    /// consistent truth are fitted as well as the data allow, and the result is consistent.
    #[test]
    fn noise_free_data_from_a_consistent_truth_are_fitted_consistently() {
        let truth = planar_truth();
        let parameters = planar_parameters(prior_30_percent_off());
        let beta = parameters.base_values(&truth);
        let samples = simulate(&Planar2R, &beta, &exciting(2), (200.0, 10.0), |_| 0.0);
        let fitted = fit(&Planar2R, &parameters, &samples).unwrap();
        let consistent = consistent_fit(&fitted, &parameters, &ConsistentOptions::default());
        assert!(
            is_physically_consistent(&consistent.pi),
            "{:?}",
            consistent.pi
        );
        assert!(consistent.converged, "{} iterations", consistent.iterations);
        for (k, (c, b)) in consistent.beta.iter().zip(&beta).enumerate() {
            assert!(
                (c - b).abs() < 1e-6 * b.abs(),
                "{}: {c} vs {b}",
                parameters.base_name(k)
            );
        }
        let held_out = simulate(&Planar2R, &beta, &exciting(2), (50.0, 3.0), |_| 0.0);
        let rms = crate::identify::fit::residual_rms(&Planar2R, &consistent.beta, &held_out);
        assert!(rms.iter().all(|&r| r < 1e-5), "{rms:?}");
    }

    /// With torque noise (0.05 and 0.02 N·m, 2000 samples) and the prior 30 % off: the result
    /// is consistent and predicts a held-out trajectory's noise-free torques within 0.2 σ
    /// (the estimate's own uncertainty is about σ √(r / N n) ≈ 0.05 σ).
    #[test]
    fn with_noise_the_consistent_fit_predicts_a_held_out_trajectory() {
        use rand::SeedableRng;
        let truth = planar_truth();
        let parameters = planar_parameters(prior_30_percent_off());
        let beta = parameters.base_values(&truth);
        let noise = [0.05, 0.02];
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let samples = simulate(&Planar2R, &beta, &exciting(2), (200.0, 10.0), |j| {
            noise[j] * gaussian(&mut rng)
        });
        let fitted = fit(&Planar2R, &parameters, &samples).unwrap();
        let consistent = consistent_fit(&fitted, &parameters, &ConsistentOptions::default());
        assert!(
            is_physically_consistent(&consistent.pi),
            "{:?}",
            consistent.pi
        );
        let mut trajectory = exciting(2);
        trajectory.q0 = vec![-0.4, 0.9];
        trajectory.a[0][1] = 0.2;
        let held_out = simulate(&Planar2R, &beta, &trajectory, (100.0, 5.0), |_| 0.0);
        let rms = crate::identify::fit::residual_rms(&Planar2R, &consistent.beta, &held_out);
        assert!((0..2).all(|j| rms[j] < 0.2 * noise[j]), "{rms:?}");
    }

    /// Data that ask for an impossible arm (link 2's izz and the elbow's viscous friction
    /// negative): the unconstrained fit reproduces them, the consistent one stays feasible, at
    /// the boundary (izz2 ≈ 0 with link 2's mass on its x axis, fv2 ≈ 0).
    #[test]
    fn an_infeasible_estimate_is_moved_onto_the_feasible_set() {
        let mut truth = planar_truth();
        truth[index(1, "izz")] = -0.01;
        truth[index(1, "fv")] = -0.05;
        let parameters = planar_parameters(truth.clone());
        let beta = parameters.base_values(&truth);
        let samples = simulate(&Planar2R, &beta, &exciting(2), (200.0, 10.0), |_| 0.0);
        let fitted = fit(&Planar2R, &parameters, &samples).unwrap();
        assert!(fitted.beta[3] < -0.0099 && fitted.beta[9] < -0.0499);
        let consistent = consistent_fit(&fitted, &parameters, &ConsistentOptions::default());
        assert!(
            is_physically_consistent(&consistent.pi),
            "{:?}",
            consistent.pi
        );
        assert!(
            consistent.beta[3] >= 0.0 && consistent.beta[9] >= 0.0,
            "{:?}",
            consistent.beta
        );
        assert!(consistent
            .fit_rms
            .iter()
            .zip(&fitted.fit_rms)
            .all(|(c, f)| c > f));
    }
}
