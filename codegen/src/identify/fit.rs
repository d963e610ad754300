//! Weighted least squares for the base parameters β from samples and a [`BaseRegressor`]
//! (Gautier's method), with each estimate's standard deviation and the residuals per joint.
//! It owns the normal equations and the rank (excitation) check; it never reads files.
//!
//! **The normal equations**, per joint j: A_j = Σ_k Y_jkᵀ Y_jk (r × r), b_j = Σ_k Y_jkᵀ τ_jk,
//! c_j = Σ_k τ_jk², accumulated over blocks of samples (a matrix product per block) instead of
//! storing the stacked W (N n × r): memory is n r² whatever the log's length. The price is
//! conditioning: cond(A) = cond(W)², so the solve loses twice the digits a QR of W would. The
//! columns are therefore equilibrated first (A → D A D with unit diagonal, D_ii = 1/√A_ii),
//! which removes the part of the condition number that is only units and scale; after it a
//! cond(W) of 1e4 still leaves β about 8 correct digits. The residual ‖W_j β − τ_j‖² =
//! βᵀ A_j β − 2 βᵀ b_j + c_j is a difference of large numbers: it is accurate to about
//! 1e-8 · ‖τ_j‖ (so a noise-free fit reports an RMS of that order, not zero).
//!
//! **Weighting**: ordinary least squares first; then joint j's rows are weighted by 1/σ̂_j,
//! σ̂_j² = ‖ρ_j‖² / (N_j − r/n) from its residual ρ_j, and the weighted problem is solved
//! again. σ̂_j is floored at 1e-6 of joint j's torque RMS (a joint fitted better than that is
//! fitted exactly: noise-free data must not get weights from rounding). The covariance is
//! σ̂_w² (W_wᵀ W_w)⁻¹ with σ̂_w² the weighted residual over N n − r degrees of freedom.
//!
//! **Excitation**: fewer torque rows than base parameters is an error; so is an equilibrated
//! normal matrix whose smallest eigenvalue is below [`RANK_TOLERANCE`] of its largest (the
//! stacked regressor's singular values 1e-5 apart): the eigenvector of the smallest
//! eigenvalue is the combination of base parameters the trajectory does not excite.

use std::fmt::Write as _;

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::filter::{Derivatives, Samples};
use super::log::{Log, LogError};
use super::{BaseRegressor, Parameters};

/// The smallest eigenvalue of the equilibrated normal matrix, relative to its largest, for
/// the base parameters to count as excited.
pub const RANK_TOLERANCE: f64 = 1e-10;

/// Samples per block of the accumulation (one matrix product per block and joint).
const BLOCK: usize = 256;

/// One joint's normal equations: A_j, b_j, c_j and the number of rows.
#[derive(Clone, Debug, PartialEq)]
pub struct JointNormal {
    /// A_j = Σ Y_jᵀ Y_j (r × r).
    pub gram: DMatrix<f64>,
    /// b_j = Σ Y_jᵀ τ_j.
    pub moment: DVector<f64>,
    /// c_j = Σ τ_j².
    pub torque_squares: f64,
    /// The number N_j of rows (samples).
    pub rows: usize,
}

impl JointNormal {
    /// ‖W_j β − τ_j‖² = βᵀ A_j β − 2 βᵀ b_j + c_j, clamped at 0 (see the module doc).
    pub fn residual_squares(&self, beta: &DVector<f64>) -> f64 {
        let quadratic = beta.dot(&(&self.gram * beta));
        (quadratic - 2.0 * beta.dot(&self.moment) + self.torque_squares).max(0.0)
    }
}

/// The normal equations of every joint.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalEquations {
    /// One per joint.
    pub joints: Vec<JointNormal>,
}

impl NormalEquations {
    /// Accumulates the normal equations of `samples` for `regressor`, block by block.
    pub fn accumulate(regressor: &dyn BaseRegressor, samples: &Samples) -> NormalEquations {
        let (n, r) = (regressor.dof(), regressor.base_count());
        assert_eq!(
            samples.dof, n,
            "samples and regressor disagree on the degrees of freedom"
        );
        let mut joints: Vec<JointNormal> = (0..n)
            .map(|_| JointNormal {
                gram: DMatrix::zeros(r, r),
                moment: DVector::zeros(r),
                torque_squares: 0.0,
                rows: 0,
            })
            .collect();
        let mut y = vec![0.0; BLOCK * n * r];
        // Per joint, the block's rows as columns (r × BLOCK) and its torques.
        let mut blocks = vec![DMatrix::<f64>::zeros(r, BLOCK); n];
        let mut torques = vec![DVector::<f64>::zeros(BLOCK); n];
        for start in (0..samples.len()).step_by(BLOCK) {
            let count = BLOCK.min(samples.len() - start);
            let at = start * n..(start + count) * n;
            let y = &mut y[..count * n * r];
            regressor.eval_block(
                &samples.q[at.clone()],
                &samples.qd[at.clone()],
                &samples.qdd[at],
                y,
            );
            for i in 0..count {
                let k = start + i;
                let yi = &y[i * n * r..(i + 1) * n * r];
                for j in 0..n {
                    blocks[j]
                        .column_mut(i)
                        .copy_from_slice(&yi[j * r..(j + 1) * r]);
                    torques[j][i] = samples.tau[k * n + j];
                }
            }
            for j in 0..n {
                let block = blocks[j].columns(0, count);
                let tau = torques[j].rows(0, count);
                let joint = &mut joints[j];
                joint.gram.gemm(1.0, &block, &block.transpose(), 1.0);
                joint.moment.gemv(1.0, &block, &tau, 1.0);
                joint.torque_squares += tau.norm_squared();
                joint.rows += count;
            }
        }
        NormalEquations { joints }
    }

    /// Σ_j w_j² A_j and Σ_j w_j² b_j for joint weights `w`.
    pub fn weighted(&self, weights: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
        let r = self.joints[0].moment.len();
        let (mut a, mut b) = (DMatrix::zeros(r, r), DVector::zeros(r));
        for (joint, w) in self.joints.iter().zip(weights) {
            a += &joint.gram * (w * w);
            b += &joint.moment * (w * w);
        }
        (a, b)
    }

    /// The total number of torque rows.
    pub fn rows(&self) -> usize {
        self.joints.iter().map(|j| j.rows).sum()
    }

    /// Residual RMS per joint for `beta` (N·m or N).
    pub fn rms(&self, beta: &DVector<f64>) -> Vec<f64> {
        let rms = |j: &JointNormal| (j.residual_squares(beta) / j.rows.max(1) as f64).sqrt();
        self.joints.iter().map(rms).collect()
    }
}

/// Why β could not be estimated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer torque rows than base parameters.
    #[error(
        "{file}: too short to excite the parameters: {rows} torque rows ({samples} samples × {dof} joints) for {parameters} base parameters; log at least {} samples",
        parameters.div_ceil(*dof)
    )]
    TooShort {
        /// The log's file name.
        file: String,
        /// Torque rows N n.
        rows: usize,
        /// Samples N.
        samples: usize,
        /// Joints n.
        dof: usize,
        /// Base parameters r.
        parameters: usize,
    },
    /// The normal matrix is numerically rank deficient.
    #[error(
        "{file}: the trajectory does not excite the base-parameter combination {combination} \
         (the torques do not change along it: relative excitation {ratio:.1e}{}); \
         excite the joints with more motion or more harmonics",
        if *others > 0 { format!(", and {others} more such combinations") } else { String::new() }
    )]
    NotExcited {
        /// The log's file name.
        file: String,
        /// The combination, e.g. `0.71·link1.mxR − 0.71·link2.my`.
        combination: String,
        /// √(λ_min / λ_max) of the equilibrated normal matrix.
        ratio: f64,
        /// How many further eigenvalues are below the tolerance.
        others: usize,
    },
}

/// A weighted least-squares estimate of β.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The estimate β̂, one per base parameter.
    pub beta: Vec<f64>,
    /// Each estimate's standard deviation.
    pub sigma: Vec<f64>,
    /// The covariance σ̂_w² (W_wᵀ W_w)⁻¹.
    pub covariance: DMatrix<f64>,
    /// σ̂_j per joint (N·m or N): joint j's rows were weighted by 1/σ̂_j.
    pub joint_sigma: Vec<f64>,
    /// Residual RMS per joint on the fitting data (N·m or N).
    pub fit_rms: Vec<f64>,
    /// The condition number of the equilibrated, weighted stacked regressor.
    pub condition: f64,
    /// The weighted normal matrix W_wᵀ W_w (what the consistent fit's data term uses).
    pub weighted_gram: DMatrix<f64>,
    /// The unweighted normal equations.
    pub normal: NormalEquations,
}

/// Gautier's weighted least squares of the base parameters (see the module doc).
pub fn fit(
    regressor: &dyn BaseRegressor,
    parameters: &Parameters,
    samples: &Samples,
) -> Result<Fit, FitError> {
    let r = regressor.base_count();
    if samples.len() * samples.dof < r {
        return Err(FitError::TooShort {
            file: samples.file.clone(),
            rows: samples.len() * samples.dof,
            samples: samples.len(),
            dof: samples.dof,
            parameters: r,
        });
    }
    let normal = NormalEquations::accumulate(regressor, samples);
    fit_normal(normal, parameters, &samples.file)
}

/// The weighted fit from accumulated normal equations; `file` names the log in errors.
pub fn fit_normal(
    normal: NormalEquations,
    parameters: &Parameters,
    file: &str,
) -> Result<Fit, FitError> {
    let n = normal.joints.len();
    let r = normal.joints[0].moment.len();
    let (a, b) = normal.weighted(&vec![1.0; n]);
    let ordinary = Solved::new(&a, &b, parameters, file)?;
    let joint_sigma = joint_sigmas(&normal, &ordinary.beta, r);
    let weights: Vec<f64> = joint_sigma.iter().map(|s| 1.0 / s).collect();
    let (a, b) = normal.weighted(&weights);
    let weighted = Solved::new(&a, &b, parameters, file)?;
    let beta = weighted.beta;
    let weighted_squares: f64 = normal
        .joints
        .iter()
        .zip(&weights)
        .map(|(joint, w)| w * w * joint.residual_squares(&beta))
        .sum();
    let freedom = normal.rows().saturating_sub(r).max(1) as f64;
    let covariance = weighted.inverse * (weighted_squares / freedom);
    Ok(Fit {
        sigma: covariance
            .diagonal()
            .iter()
            .map(|v| v.max(0.0).sqrt())
            .collect(),
        fit_rms: normal.rms(&beta),
        beta: beta.iter().copied().collect(),
        covariance,
        joint_sigma,
        condition: weighted.condition,
        weighted_gram: a,
        normal,
    })
}

/// σ̂_j per joint from the ordinary fit's residuals, floored (see the module doc).
fn joint_sigmas(normal: &NormalEquations, beta: &DVector<f64>, r: usize) -> Vec<f64> {
    let n = normal.joints.len();
    let torque_rms: Vec<f64> = normal
        .joints
        .iter()
        .map(|j| (j.torque_squares / j.rows.max(1) as f64).sqrt())
        .collect();
    let largest = torque_rms.iter().copied().fold(0.0, f64::max);
    normal
        .joints
        .iter()
        .zip(&torque_rms)
        .map(|(joint, &rms)| {
            let freedom = (joint.rows as f64 - r as f64 / n as f64).max(1.0);
            let sigma = (joint.residual_squares(beta) / freedom).sqrt();
            let floor = 1e-6 * rms.max(1e-3 * largest);
            if floor > 0.0 {
                sigma.max(floor)
            } else {
                1.0
            }
        })
        .collect()
}

impl Fit {
    /// Residual RMS per joint of this fit's β on other samples (a held-out log), computed
    /// from the residuals themselves (N·m or N).
    pub fn validate(&self, regressor: &dyn BaseRegressor, samples: &Samples) -> Vec<f64> {
        residual_rms(regressor, &self.beta, samples)
    }

    /// [`Fit::validate`] on a held-out log, its derivatives computed as `derivatives` says
    /// (the same filter as the fitting log's, normally).
    pub fn validate_log(
        &self,
        regressor: &dyn BaseRegressor,
        log: &Log,
        derivatives: Derivatives,
    ) -> Result<Vec<f64>, LogError> {
        let (samples, _) = super::filter::samples(log, derivatives)?;
        Ok(self.validate(regressor, &samples))
    }
}

/// Residual RMS per joint of τ − Y_b β over `samples`.
pub fn residual_rms(regressor: &dyn BaseRegressor, beta: &[f64], samples: &Samples) -> Vec<f64> {
    let (n, r) = (regressor.dof(), regressor.base_count());
    let mut y = vec![0.0; n * r];
    let mut squares = vec![0.0; n];
    for k in 0..samples.len() {
        let at = k * n..(k + 1) * n;
        regressor.eval(
            &samples.q[at.clone()],
            &samples.qd[at.clone()],
            &samples.qdd[at],
            &mut y,
        );
        for j in 0..n {
            let predicted: f64 = y[j * r..(j + 1) * r]
                .iter()
                .zip(beta)
                .map(|(y, b)| y * b)
                .sum();
            squares[j] += (samples.tau[k * n + j] - predicted).powi(2);
        }
    }
    let count = samples.len().max(1) as f64;
    squares.iter().map(|s| (s / count).sqrt()).collect()
}

/// A solve of A β = b through the equilibrated eigen-decomposition.
struct Solved {
    beta: DVector<f64>,
    inverse: DMatrix<f64>,
    condition: f64,
}

impl Solved {
    fn new(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        parameters: &Parameters,
        file: &str,
    ) -> Result<Solved, FitError> {
        let r = a.nrows();
        let d = DVector::from_iterator(
            r,
            (0..r).map(|i| {
                if a[(i, i)] > 0.0 {
                    1.0 / a[(i, i)].sqrt()
                } else {
                    1.0
                }
            }),
        );
        let scaled = DMatrix::from_fn(r, r, |i, k| d[i] * a[(i, k)] * d[k]);
        let eigen = SymmetricEigen::new(scaled);
        let largest = eigen.eigenvalues.max();
        let (smallest_at, smallest) = eigen.eigenvalues.argmin();
        let below = eigen
            .eigenvalues
            .iter()
            .filter(|&&l| !(l > RANK_TOLERANCE * largest))
            .count();
        if below > 0 {
            let direction = eigen.eigenvectors.column(smallest_at).component_mul(&d);
            return Err(FitError::NotExcited {
                file: file.to_string(),
                combination: combination(&direction, parameters),
                ratio: (smallest.max(0.0) / largest).sqrt(),
                others: below - 1,
            });
        }
        let inverse_values = eigen.eigenvalues.map(|l| 1.0 / l);
        let vectors = &eigen.eigenvectors;
        let scaled_inverse =
            vectors * DMatrix::from_diagonal(&inverse_values) * vectors.transpose();
        let inverse = DMatrix::from_fn(r, r, |i, k| d[i] * scaled_inverse[(i, k)] * d[k]);
        Ok(Solved {
            beta: &inverse * b,
            inverse,
            condition: (largest / smallest).sqrt(),
        })
    }
}

/// `direction` (in β) as text: terms of at least 1e-3 of the largest, largest first (at most
/// [`SHOWN_TERMS`]), scaled so the largest coefficient is 1, e.g. `link1.mxR − 0.5·link2.m`.
fn combination(direction: &DVector<f64>, parameters: &Parameters) -> String {
    let largest = direction.amax();
    let sign = direction
        .iter()
        .copied()
        .find(|v| v.abs() == largest)
        .map_or(1.0, f64::signum);
    let mut terms: Vec<(usize, f64)> = direction
        .iter()
        .enumerate()
        .map(|(k, &v)| (k, sign * v / largest))
        .filter(|(_, v)| v.abs() >= 1e-3)
        .collect();
    terms.sort_by(|x, y| y.1.abs().total_cmp(&x.1.abs()).then(x.0.cmp(&y.0)));
    let more = terms.len().saturating_sub(SHOWN_TERMS);
    terms.truncate(SHOWN_TERMS);
    let mut text = String::new();
    for (i, (k, v)) in terms.iter().enumerate() {
        let name = parameters.base_name(*k);
        let magnitude = v.abs();
        let op = match (i, *v < 0.0) {
            (0, false) => "",
            (0, true) => "−",
            (_, false) => " + ",
            (_, true) => " − ",
        };
        text.push_str(op);
        if (magnitude - 1.0).abs() < 5e-4 {
            text.push_str(&name);
        } else {
            let _ = write!(text, "{}·{name}", significant(magnitude));
        }
    }
    if more > 0 {
        let _ = write!(text, " + … ({more} smaller terms)");
    }
    text
}

/// The most terms a combination shows, largest first.
const SHOWN_TERMS: usize = 8;

/// `x` to 3 significant digits, trailing zeros dropped.
fn significant(x: f64) -> String {
    let digits = (2 - x.log10().floor() as i32).max(0) as usize;
    let text = format!("{x:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::test_arms::*;
    use rand::SeedableRng;

    fn pendulum_truth() -> Vec<f64> {
        link(2.0, [0.3, 0.04, 0.0], [0.3, 0.02, 0.02], [0.05, 0.1, 0.01])
    }

    fn relative_error(estimate: &[f64], truth: &[f64]) -> f64 {
        estimate
            .iter()
            .zip(truth)
            .map(|(e, t)| (e - t).abs() / t.abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn noise_free_data_recover_the_pendulums_base_parameters() {
        let truth = pendulum_truth();
        let parameters = pendulum_parameters(truth.clone());
        let beta = parameters.base_values(&truth);
        let samples = simulate(&Pendulum, &beta, &exciting(1), (200.0, 10.0), |_| 0.0);
        let fit = fit(&Pendulum, &parameters, &samples).unwrap();
        assert!(
            relative_error(&fit.beta, &beta) < 1e-8,
            "{:?} vs {beta:?}",
            fit.beta
        );
        let torque_rms =
            (samples.tau.iter().map(|t| t * t).sum::<f64>() / samples.len() as f64).sqrt();
        assert!(fit.fit_rms[0] < 1e-6 * torque_rms, "{:?}", fit.fit_rms);
        assert!(
            fit.sigma
                .iter()
                .zip(&beta)
                .all(|(s, b)| *s < 1e-6 * b.abs()),
            "{:?}",
            fit.sigma
        );
    }

    #[test]
    fn noise_free_data_recover_the_planar_arms_base_parameters() {
        let truth = planar_truth();
        let parameters = planar_parameters(truth.clone());
        let beta = parameters.base_values(&truth);
        let samples = simulate(&Planar2R, &beta, &exciting(2), (200.0, 10.0), |_| 0.0);
        let fit = fit(&Planar2R, &parameters, &samples).unwrap();
        assert!(
            relative_error(&fit.beta, &beta) < 1e-8,
            "{:?} vs {beta:?}",
            fit.beta
        );
        assert!(
            fit.condition > 1.0 && fit.condition < 1e4,
            "{}",
            fit.condition
        );
        let held_out = simulate(&Planar2R, &beta, &exciting(2), (50.0, 3.0), |_| 0.0);
        assert!(fit
            .validate(&Planar2R, &held_out)
            .iter()
            .all(|&rms| rms < 1e-9));
    }

    /// Gaussian torque noise of 0.05 and 0.02 N·m: every estimate of the first run within 3σ of
    /// the truth; over 40 runs the estimates' spread matches the reported σ (within 30 %), the weights σ̂_j and
    /// the residual RMS match the noise, and a held-out log's RMS is the noise's.
    #[test]
    fn with_torque_noise_the_estimates_are_within_their_reported_sigma() {
        let truth = planar_truth();
        let parameters = planar_parameters(truth.clone());
        let beta = parameters.base_values(&truth);
        let noise = [0.05, 0.02];
        let runs = 40;
        let mut squared_z = vec![0.0; beta.len()];
        let mut beyond_3_sigma = 0;
        let mut rng = rand::rngs::StdRng::seed_from_u64(24);
        for run in 0..runs {
            let samples = simulate(&Planar2R, &beta, &exciting(2), (100.0, 10.0), |j| {
                noise[j] * gaussian(&mut rng)
            });
            let fit = fit(&Planar2R, &parameters, &samples).unwrap();
            for k in 0..beta.len() {
                let z = (fit.beta[k] - beta[k]) / fit.sigma[k];
                if run == 0 {
                    assert!(z.abs() < 3.0, "{} is {z:.2}σ off", parameters.base_name(k));
                }
                beyond_3_sigma += usize::from(z.abs() >= 3.0);
                squared_z[k] += z * z / runs as f64;
            }
            for j in 0..2 {
                assert!(
                    (fit.joint_sigma[j] / noise[j] - 1.0).abs() < 0.1,
                    "{:?}",
                    fit.joint_sigma
                );
                assert!(
                    (fit.fit_rms[j] / noise[j] - 1.0).abs() < 0.1,
                    "{:?}",
                    fit.fit_rms
                );
            }
            if run == 0 {
                let held_out = simulate(&Planar2R, &beta, &exciting(2), (100.0, 5.0), |j| {
                    noise[j] * gaussian(&mut rng)
                });
                let rms = fit.validate(&Planar2R, &held_out);
                assert!(
                    (0..2).all(|j| (rms[j] / noise[j] - 1.0).abs() < 0.1),
                    "{rms:?}"
                );
            }
        }
        // 440 estimates: 1.2 expected beyond 3σ (P(|z| ≥ 3) = 0.0027), 5 or more has P < 1 %.
        assert!(beyond_3_sigma <= 4, "{beyond_3_sigma} estimates beyond 3σ");
        // E[z²] = 1 when σ is right; over 40 runs its estimate has a spread of about √(2/40).
        for (k, z2) in squared_z.iter().enumerate() {
            assert!(
                (z2.sqrt() - 1.0).abs() < 0.3,
                "{}: rms z {}",
                parameters.base_name(k),
                z2.sqrt()
            );
        }
    }

    /// The whole path from a CSV log of positions and torques only (1 kHz, 10 s, noise-free):
    /// read, filtered, differentiated, fitted. The central differences' errors (≈ 5e-6 of q̈)
    /// bound the recovery: every β within 1e-4 relative, the held-out RMS under 1e-4 N·m.
    #[test]
    fn a_csv_log_of_positions_and_torques_is_identified() {
        let truth = planar_truth();
        let parameters = planar_parameters(truth.clone());
        let beta = parameters.base_values(&truth);
        let simulated = simulate(&Planar2R, &beta, &exciting(2), (1000.0, 10.0), |_| 0.0);
        let mut text = String::from("# planar arm, simulated\ntau2,t,q1,q2,tau1\n");
        for k in 0..simulated.len() {
            let (q, tau) = (
                &simulated.q[2 * k..2 * k + 2],
                &simulated.tau[2 * k..2 * k + 2],
            );
            let _ = writeln!(
                text,
                "{},{},{},{},{}",
                tau[1], simulated.time[k], q[0], q[1], tau[0]
            );
        }
        let names = vec!["shoulder".to_string(), "elbow".to_string()];
        let log = crate::identify::log::Log::parse(&text, "arm.csv", &names).unwrap();
        let (samples, note) = crate::identify::filter::samples(&log, Default::default()).unwrap();
        assert!(note.is_some());
        let fit = fit(&Planar2R, &parameters, &samples).unwrap();
        assert!(
            relative_error(&fit.beta, &beta) < 1e-4,
            "{:?} vs {beta:?}",
            fit.beta
        );
        let held_out = simulate(&Planar2R, &beta, &exciting(2), (50.0, 3.0), |_| 0.0);
        let rms = fit.validate(&Planar2R, &held_out);
        assert!(rms.iter().all(|&r| r < 1e-4), "{rms:?}");
        // The fitting log itself as a held-out log: its RMS is the fit's, to rounding.
        let again = fit
            .validate_log(&Planar2R, &log, Default::default())
            .unwrap();
        assert!(
            (0..2).all(|j| (again[j] - fit.fit_rms[j]).abs() < 1e-6),
            "{again:?} {:?}",
            fit.fit_rms
        );
    }

    #[test]
    fn a_log_shorter_than_the_parameters_is_an_error() {
        let truth = planar_truth();
        let parameters = planar_parameters(truth.clone());
        let beta = parameters.base_values(&truth);
        let samples = simulate(&Planar2R, &beta, &exciting(2), (1.0, 5.0), |_| 0.0);
        let message = fit(&Planar2R, &parameters, &samples)
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "simulated: too short to excite the parameters: 10 torque rows (5 samples × 2 joints) \
             for 11 base parameters; log at least 6 samples"
        );
    }

    /// A pendulum whose table lists izz and ia as two base parameters: their columns are the
    /// same q̈, so the data cannot tell them apart and the error names izz − ia.
    #[test]
    fn a_combination_the_trajectory_cannot_excite_is_named() {
        struct Ungrouped;
        impl BaseRegressor for Ungrouped {
            fn dof(&self) -> usize {
                1
            }
            fn base_count(&self) -> usize {
                6
            }
            fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
                out[0] = qdd[0];
                Pendulum.eval(q, qd, qdd, &mut out[1..]);
            }
        }
        let mut parameters = pendulum_parameters(pendulum_truth());
        parameters.base[0] = vec![(index(0, "izz"), 1.0)];
        parameters.base.insert(1, vec![(index(0, "ia"), 1.0)]);
        let beta = [0.2, 0.05, 0.6, 0.08, 0.05, 0.1];
        let samples = simulate(&Ungrouped, &beta, &exciting(1), (100.0, 5.0), |_| 0.0);
        let message = fit(&Ungrouped, &parameters, &samples)
            .unwrap_err()
            .to_string();
        assert!(
            message.starts_with(
                "simulated: the trajectory does not excite the base-parameter combination "
            ),
            "{message}"
        );
        let combination = message.split("combination ").nth(1).unwrap();
        assert!(
            combination.starts_with("link1.izz − link1.ia (")
                || combination.starts_with("link1.ia − link1.izz ("),
            "{message}"
        );
        assert!(!message.contains("more such"), "{message}");
    }

    /// The 2R arm with its elbow locked: IA2, FV2 and FC2 have no torque at all.
    #[test]
    fn a_joint_that_never_moves_leaves_its_parameters_unexcited() {
        let truth = planar_truth();
        let parameters = planar_parameters(truth.clone());
        let beta = parameters.base_values(&truth);
        let mut trajectory = exciting(2);
        trajectory.a[1] = vec![0.0; 3];
        trajectory.b[1] = vec![0.0; 3];
        let samples = simulate(&Planar2R, &beta, &trajectory, (100.0, 5.0), |_| 0.0);
        let message = fit(&Planar2R, &parameters, &samples)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("and 2 more such combinations"),
            "{message}"
        );
        let named = ["link2.ia", "link2.fv", "link2.fc"];
        assert!(named.iter().any(|n| message.contains(n)), "{message}");
    }

    #[test]
    fn combinations_print_three_significant_digits() {
        let parameters = planar_parameters(planar_truth());
        let direction = DVector::from_vec(vec![
            -0.5, 0.0, 1e-5, -1.0, 0.123456, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ]);
        assert_eq!(
            combination(&direction, &parameters),
            "link2.izz + 0.5·link1.izzR − 0.123·link2.mx"
        );
    }
}
