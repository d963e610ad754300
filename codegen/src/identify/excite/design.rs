//! The excitation design: Fourier coefficients chosen to minimise the condition number of the
//! stacked base regressor, inside the joint limits (Swevers, Ganseman, Tükel, De Schutter and
//! Van Brussel 1997).
//!
//! The search runs over every joint's (q0, a, b). Each candidate is first held inside the
//! kinematic limits by construction ([`fit_kinematic`]: amplitudes only scaled down, q0
//! clamped); the effort limit is a ranked penalty — a candidate's score is (effort excess,
//! condition number) compared in that order, so any point inside the effort limits beats any
//! outside. The effort is τ = Y_b β at the design samples (the rows the condition number is
//! built from, so it costs no extra evaluation), and the result is checked again on the fine
//! grid of [`Fourier::extrema`], its amplitudes shrunk by 0.9 at a time if needed.

use nalgebra::DMatrix;

use super::limits::{fit_kinematic, kinematic_excess, resolve, Bounds};
use super::nelder_mead::{minimize, SplitMix64};
use super::{Design, ExciteError, ExciteOptions};
use crate::identify::{BaseRegressor, Fourier, JointLimits};

/// A candidate's rank: the relative effort excess (0 inside every limit), then an estimate of
/// the condition number (from the Gram matrix's eigenvalues; ∞ when rank-deficient).
type Score = (f64, f64);

/// The stacked base regressor's rows at `count` equally spaced samples over one period,
/// with the relative effort excess over the `bounds` with `margin` at those samples.
struct Stacked {
    rows: DMatrix<f64>,
    effort_excess: f64,
}

fn stack(
    y: &dyn BaseRegressor,
    beta: &[f64],
    f: &Fourier,
    count: usize,
    bounds: &[Bounds],
    margin: f64,
) -> Stacked {
    let (n, r) = (y.dof(), y.base_count());
    let mut rows = DMatrix::zeros(count * n, r);
    let mut block = vec![0.0; n * r];
    let mut excess: f64 = 0.0;
    for (i, p) in f.sample_uniform(count).iter().enumerate() {
        y.eval(&p.q, &p.qd, &p.qdd, &mut block);
        for j in 0..n {
            let row = &block[j * r..(j + 1) * r];
            rows.row_mut(i * n + j).copy_from_slice(row);
            if let Some(limit) = bounds[j].effort {
                let tau: f64 = row.iter().zip(beta).map(|(y, b)| y * b).sum();
                excess = excess.max(tau.abs() / ((1.0 - margin) * limit) - 1.0);
            }
        }
    }
    let effort_excess = if excess.is_nan() || rows.iter().any(|v| !v.is_finite()) {
        f64::INFINITY
    } else {
        excess.max(0.0)
    };
    Stacked {
        rows,
        effort_excess,
    }
}

/// Column scaling to unit norm when `equilibrate` (a zero column stays zero).
fn scaled(mut w: DMatrix<f64>, equilibrate: bool) -> DMatrix<f64> {
    if equilibrate {
        for mut col in w.column_iter_mut() {
            let norm = col.norm();
            if norm > 0.0 {
                col /= norm;
            }
        }
    }
    w
}

/// The condition number σ_max / σ_min of `w` (after scaling), by its singular values;
/// ∞ when σ_min is zero.
pub fn condition_number(w: DMatrix<f64>, equilibrate: bool) -> f64 {
    if w.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let sv = scaled(w, equilibrate).svd(false, false).singular_values;
    let (max, min) = (sv.max(), sv.min());
    if min > 0.0 {
        max / min
    } else {
        f64::INFINITY
    }
}

/// WᵀW, each entry one dot product of two (contiguous) columns, the lower triangle mirrored.
fn gram(w: &DMatrix<f64>) -> DMatrix<f64> {
    let r = w.ncols();
    let mut g = DMatrix::zeros(r, r);
    for a in 0..r {
        for b in a..r {
            let dot = w.column(a).dot(&w.column(b));
            (g[(a, b)], g[(b, a)]) = (dot, dot);
        }
    }
    g
}

/// The cheaper estimate the search ranks by: √(λ_max / λ_min) of WᵀW.
fn condition_estimate(w: DMatrix<f64>, equilibrate: bool) -> f64 {
    if w.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let eig = gram(&scaled(w, equilibrate)).symmetric_eigenvalues();
    let (max, min) = (eig.max(), eig.min());
    if min > 0.0 && max.is_finite() {
        (max / min).sqrt()
    } else {
        f64::INFINITY
    }
}

/// The design vector: per joint q0, then a_1..a_K, then b_1..b_K.
fn encode(f: &Fourier) -> Vec<f64> {
    (0..f.dof())
        .flat_map(|j| {
            std::iter::once(f.q0[j])
                .chain(f.a[j].iter().copied())
                .chain(f.b[j].iter().copied())
        })
        .collect()
}

fn decode(x: &[f64], n: usize, k: usize, period: f64) -> Fourier {
    let chunk = |j: usize| &x[j * (2 * k + 1)..(j + 1) * (2 * k + 1)];
    Fourier {
        period,
        q0: (0..n).map(|j| chunk(j)[0]).collect(),
        a: (0..n).map(|j| chunk(j)[1..=k].to_vec()).collect(),
        b: (0..n).map(|j| chunk(j)[k + 1..].to_vec()).collect(),
    }
}

/// The seeded random start: a_jk, b_jk uniform in [−1, 1] / k, q0 mid-range, then scaled to
/// fill the kinematic limits.
fn random_start(n: usize, o: &ExciteOptions, bounds: &[Bounds]) -> Fourier {
    let mut rng = SplitMix64::new(o.seed);
    let k = o.harmonics;
    let coefficients = |rng: &mut SplitMix64| {
        (1..=k)
            .map(|h| rng.symmetric() / h as f64)
            .collect::<Vec<_>>()
    };
    let a: Vec<_> = (0..n).map(|_| coefficients(&mut rng)).collect();
    let b: Vec<_> = (0..n).map(|_| coefficients(&mut rng)).collect();
    let q0 = bounds
        .iter()
        .map(|b| (b.position.0 + b.position.1) / 2.0)
        .collect();
    let raw = Fourier {
        period: o.period,
        q0,
        a,
        b,
    };
    fit_kinematic(&raw, bounds, o.margin, f64::INFINITY)
}

/// The initial simplex steps: a tenth of the position range for q0, and for each coefficient
/// a fifth of the velocity limit over K (so a joint at rest is moved too).
fn steps(bounds: &[Bounds], k: usize) -> Vec<f64> {
    bounds
        .iter()
        .flat_map(|b| {
            let c = 0.2 * b.velocity / k as f64;
            std::iter::once(0.1 * (b.position.1 - b.position.0))
                .chain(std::iter::repeat_n(c, 2 * k))
        })
        .collect()
}

fn check_inputs(
    y: &dyn BaseRegressor,
    beta: &[f64],
    limits: &[JointLimits],
    o: &ExciteOptions,
) -> Result<(), ExciteError> {
    let (n, r) = (y.dof(), y.base_count());
    let bad = |name: &'static str, value: String| Err(ExciteError::BadOption { name, value });
    if limits.len() != n {
        return bad(
            "limits",
            format!("{} joints' limits for {n} joints", limits.len()),
        );
    }
    if beta.len() != r {
        return bad(
            "base parameter values",
            format!("{} values for {r} base parameters", beta.len()),
        );
    }
    if !(o.period.is_finite() && o.period > 0.0) {
        return bad("period", o.period.to_string());
    }
    if o.harmonics == 0 {
        return bad("harmonics", "0".into());
    }
    if !(0.0..1.0).contains(&o.margin) {
        return bad("margin", o.margin.to_string());
    }
    if o.samples * n < r {
        return Err(ExciteError::TooFewSamples {
            samples: o.samples,
            dof: n,
            base: r,
        });
    }
    if let Some(s) = &o.start {
        if s.dof() != n
            || s.harmonics() != o.harmonics
            || s.b.iter().chain(&s.a).any(|c| c.len() != o.harmonics)
        {
            return bad(
                "start",
                format!(
                    "{} joints × {} harmonics, expected {n} × {}",
                    s.dof(),
                    s.harmonics(),
                    o.harmonics
                ),
            );
        }
    }
    Ok(())
}

/// Designs an excitation trajectory for the base regressor `y` with base parameter values
/// `beta` (the prior, for the effort limits) inside `limits` (one per joint).
///
/// The search evaluates Y_b at `options.samples` points per candidate and stops after
/// `options.budget` regressor evaluations; the whole design makes at most
/// budget + 4 · samples + 62 · (64 K) evaluations (the start checked for non-finite values,
/// the start scored, start and result given their exact condition numbers; the start and at
/// most 61 versions of the result checked on the fine grid when a joint has an effort limit).
/// For 7 joints, K = 5 and the defaults that is ≤ 120 240. The same inputs give the same
/// bits.
pub fn design_excitation(
    y: &dyn BaseRegressor,
    beta: &[f64],
    limits: &[JointLimits],
    options: &ExciteOptions,
) -> Result<Design, ExciteError> {
    check_inputs(y, beta, limits, options)?;
    let o = options;
    let bounds = resolve(limits, &o.defaults)?;
    let (n, k, count) = (y.dof(), o.harmonics, o.samples);
    let start = start_of(o, &bounds, n);
    let mut evaluations = count;
    non_finite_check(y, &start, count)?;
    let score = |f: &Fourier, evaluations: &mut usize| -> Score {
        *evaluations += count;
        let s = stack(y, beta, f, count, &bounds, o.margin);
        (s.effort_excess, condition_estimate(s.rows, o.equilibrate))
    };
    let start_score = score(&start, &mut evaluations);
    let max_evals = (o.budget / count).max(1);
    let (x, _) = minimize(
        |x: &[f64]| {
            score(
                &fit_kinematic(&decode(x, n, k, o.period), &bounds, o.margin, 1.0),
                &mut evaluations,
            )
        },
        &encode(&start),
        &steps(&bounds, k),
        max_evals,
    );
    let found = fit_kinematic(&decode(&x, n, k, o.period), &bounds, o.margin, 1.0);
    let found = within_effort(y, beta, found, &bounds, o.margin, &mut evaluations);
    let start_ok = start_score.0 == 0.0
        && effort_excess_fine(y, beta, &start, &bounds, o.margin, &mut evaluations) == 0.0;
    let exact = |f: &Fourier, e: &mut usize| {
        *e += count;
        condition_number(
            stack(y, beta, f, count, &bounds, o.margin).rows,
            o.equilibrate,
        )
    };
    let start_condition = exact(&start, &mut evaluations);
    let (trajectory, condition) = match found {
        Ok(f) => {
            let c = exact(&f, &mut evaluations);
            if start_ok && start_condition <= c {
                (start.clone(), start_condition)
            } else {
                (f, c)
            }
        }
        Err(_) if start_ok => (start.clone(), start_condition),
        Err(e) => return Err(e),
    };
    debug_assert!(kinematic_excess(&trajectory, &bounds, o.margin) <= 1e-9);
    Ok(Design {
        trajectory,
        condition,
        start,
        start_condition,
        bounds,
        margin: o.margin,
        samples: count,
        equilibrated: o.equilibrate,
        evaluations,
    })
}

/// The search's start: `options.start` held inside the limits, or the seeded random start.
fn start_of(o: &ExciteOptions, bounds: &[Bounds], n: usize) -> Fourier {
    match &o.start {
        Some(s) => {
            let given = Fourier {
                period: o.period,
                ..s.clone()
            };
            fit_kinematic(&given, bounds, o.margin, 1.0)
        }
        None => random_start(n, o, bounds),
    }
}

/// An error if Y_b is not finite somewhere on `f`'s `count` samples.
fn non_finite_check(y: &dyn BaseRegressor, f: &Fourier, count: usize) -> Result<(), ExciteError> {
    let mut block = vec![0.0; y.dof() * y.base_count()];
    for p in f.sample_uniform(count) {
        y.eval(&p.q, &p.qd, &p.qdd, &mut block);
        if let Some(i) = block.iter().position(|v| !v.is_finite()) {
            let (joint, column) = (i / y.base_count() + 1, i % y.base_count() + 1);
            return Err(ExciteError::NonFinite {
                t: p.t,
                joint,
                column,
                q: p.q,
            });
        }
    }
    Ok(())
}

/// The relative effort excess of `f` on the fine grid of [`Fourier::extrema_grid`].
fn effort_excess_fine(
    y: &dyn BaseRegressor,
    beta: &[f64],
    f: &Fourier,
    bounds: &[Bounds],
    margin: f64,
    evaluations: &mut usize,
) -> f64 {
    if bounds.iter().all(|b| b.effort.is_none()) {
        return 0.0;
    }
    let grid = f.extrema_grid();
    *evaluations += grid;
    stack(y, beta, f, grid, bounds, margin).effort_excess
}

/// `f` with its amplitudes shrunk by 0.9 until the effort limits hold on the fine grid (at
/// most 60 times), or the joint whose limit cannot be met.
fn within_effort(
    y: &dyn BaseRegressor,
    beta: &[f64],
    mut f: Fourier,
    bounds: &[Bounds],
    margin: f64,
    evaluations: &mut usize,
) -> Result<Fourier, ExciteError> {
    for _ in 0..=60 {
        if effort_excess_fine(y, beta, &f, bounds, margin, evaluations) == 0.0 {
            return Ok(f);
        }
        f.a.iter_mut()
            .chain(f.b.iter_mut())
            .flatten()
            .for_each(|c| *c *= 0.9);
    }
    Err(effort_unreachable(y, beta, &f, bounds, margin))
}

/// The error for the first joint whose effort limit the (nearly static) trajectory `f` breaks.
fn effort_unreachable(
    y: &dyn BaseRegressor,
    beta: &[f64],
    f: &Fourier,
    bounds: &[Bounds],
    margin: f64,
) -> ExciteError {
    let (n, r) = (y.dof(), y.base_count());
    let mut block = vec![0.0; n * r];
    let mut peak = vec![0.0f64; n];
    for p in f.sample_uniform(f.extrema_grid()) {
        y.eval(&p.q, &p.qd, &p.qdd, &mut block);
        for (j, pk) in peak.iter_mut().enumerate() {
            let tau: f64 = block[j * r..(j + 1) * r]
                .iter()
                .zip(beta)
                .map(|(y, b)| y * b)
                .sum();
            *pk = pk.max(tau.abs());
        }
    }
    let joint = (0..n)
        .find(|&j| {
            bounds[j]
                .effort
                .is_some_and(|l| !(peak[j] <= (1.0 - margin) * l))
        })
        .unwrap_or(0);
    ExciteError::EffortUnreachable {
        joint: joint + 1,
        peak: peak[joint],
        limit: bounds[joint].effort.unwrap_or(0.0),
        margin,
    }
}
