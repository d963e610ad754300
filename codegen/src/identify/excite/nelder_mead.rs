//! A deterministic Nelder–Mead simplex search with the adaptive coefficients of Gao and Han
//! (2012) for many dimensions, and a small seeded generator (SplitMix64) for random starts.
//!
//! The search only compares scores, so any totally ordered score works (the excitation design
//! ranks a limit violation before the condition number). It restarts from the best vertex
//! when the simplex collapses, and stops after a fixed number of evaluations.

use std::cmp::Ordering;

/// SplitMix64 (Steele, Lea and Flood 2014): a seeded, portable stream of 64-bit values.
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The stream for `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A value uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn order<S: PartialOrd>(a: &S, b: &S) -> Ordering {
    a.partial_cmp(b).unwrap_or(Ordering::Equal)
}

/// The point `c + t (x − c)`.
fn along(c: &[f64], x: &[f64], t: f64) -> Vec<f64> {
    c.iter().zip(x).map(|(c, x)| c + t * (x - c)).collect()
}

struct Simplex<S> {
    vertices: Vec<(Vec<f64>, S)>,
}

impl<S: PartialOrd + Copy> Simplex<S> {
    fn sort(&mut self) {
        self.vertices.sort_by(|a, b| order(&a.1, &b.1));
    }

    fn centroid(&self) -> Vec<f64> {
        let d = self.vertices.len() - 1;
        let mut c = vec![0.0; self.vertices[0].0.len()];
        for (x, _) in &self.vertices[..d] {
            c.iter_mut().zip(x).for_each(|(c, x)| *c += x / d as f64);
        }
        c
    }

    /// Largest coordinate distance of any vertex from the best, relative to `steps`.
    fn diameter(&self, steps: &[f64]) -> f64 {
        let best = &self.vertices[0].0;
        self.vertices[1..]
            .iter()
            .flat_map(|(x, _)| {
                x.iter()
                    .zip(best)
                    .zip(steps)
                    .map(|((x, b), s)| (x - b).abs() / s)
            })
            .fold(0.0, f64::max)
    }
}

/// Minimises `score` from `x0` with initial steps `steps` (one per coordinate, non-zero),
/// evaluating it at most `max_evals` times. Returns the best point and its score.
pub fn minimize<S, F>(mut score: F, x0: &[f64], steps: &[f64], max_evals: usize) -> (Vec<f64>, S)
where
    S: PartialOrd + Copy,
    F: FnMut(&[f64]) -> S,
{
    let d = x0.len() as f64;
    let (alpha, gamma, rho, sigma) = (1.0, 1.0 + 2.0 / d, 0.75 - 0.5 / d, 1.0 - 1.0 / d);
    let mut evals = 1;
    let mut best = (x0.to_vec(), score(x0));
    // One iteration makes at most d + 2 evaluations (reflection, expansion or contraction,
    // shrink), a restart d.
    let d_evals = x0.len();
    while evals + d_evals <= max_evals {
        let mut s = start_simplex(&mut score, &best, steps, &mut evals);
        while evals + d_evals + 2 <= max_evals && s.diameter(steps) > 1e-9 {
            s.sort();
            let c = s.centroid();
            let worst = s.vertices.last().unwrap().clone();
            let (f_best, f_second) = (s.vertices[0].1, s.vertices[s.vertices.len() - 2].1);
            let xr = along(&c, &worst.0, -alpha);
            let fr = score(&xr);
            evals += 1;
            let accepted = if order(&fr, &f_best).is_lt() {
                let xe = along(&c, &xr, gamma);
                let fe = score(&xe);
                evals += 1;
                Some(if order(&fe, &fr).is_lt() {
                    (xe, fe)
                } else {
                    (xr, fr)
                })
            } else if order(&fr, &f_second).is_lt() {
                Some((xr, fr))
            } else {
                let outside = order(&fr, &worst.1).is_lt();
                let xc = along(&c, if outside { &xr } else { &worst.0 }, rho);
                let fc = score(&xc);
                evals += 1;
                let bar = if outside { fr } else { worst.1 };
                order(&fc, &bar).is_lt().then_some((xc, fc))
            };
            match accepted {
                Some(v) => *s.vertices.last_mut().unwrap() = v,
                None => shrink(&mut s, sigma, &mut score, &mut evals),
            }
        }
        s.sort();
        if order(&s.vertices[0].1, &best.1).is_le() {
            best = s.vertices.swap_remove(0);
        }
    }
    best
}

fn start_simplex<S, F>(
    score: &mut F,
    best: &(Vec<f64>, S),
    steps: &[f64],
    evals: &mut usize,
) -> Simplex<S>
where
    S: PartialOrd + Copy,
    F: FnMut(&[f64]) -> S,
{
    let mut vertices = vec![best.clone()];
    for (i, step) in steps.iter().enumerate() {
        let mut x = best.0.clone();
        x[i] += step;
        let f = score(&x);
        *evals += 1;
        vertices.push((x, f));
    }
    Simplex { vertices }
}

fn shrink<S, F>(s: &mut Simplex<S>, sigma: f64, score: &mut F, evals: &mut usize)
where
    S: PartialOrd + Copy,
    F: FnMut(&[f64]) -> S,
{
    let best = s.vertices[0].0.clone();
    for v in &mut s.vertices[1..] {
        v.0 = along(&best, &v.0, sigma);
        v.1 = score(&v.0);
        *evals += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_rosenbrock() {
        let rosen = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let (x, f) = minimize(rosen, &[-1.2, 1.0], &[0.5, 0.5], 2000);
        assert!(f < 1e-8, "f = {f}, x = {x:?}");
        assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 1e-3);
    }

    #[test]
    fn respects_the_budget_and_ranks_scores_lexicographically() {
        let mut count = 0;
        // Infeasible (first component > 0) outside the unit disc; minimise x + y inside it.
        let score = |x: &[f64]| {
            count += 1;
            ((x[0] * x[0] + x[1] * x[1] - 1.0).max(0.0), x[0] + x[1])
        };
        let (x, f) = minimize(score, &[0.0, 0.0], &[0.3, 0.3], 500);
        assert!(count <= 500);
        assert_eq!(f.0, 0.0);
        let expect = -std::f64::consts::SQRT_2;
        assert!((f.1 - expect).abs() < 1e-3, "{f:?} at {x:?}");
    }

    #[test]
    fn splitmix_is_seeded_and_in_range() {
        let (mut a, mut b) = (SplitMix64::new(7), SplitMix64::new(7));
        for _ in 0..1000 {
            let (x, y) = (a.symmetric(), b.symmetric());
            assert_eq!(x.to_bits(), y.to_bits());
            assert!((-1.0..1.0).contains(&x));
        }
    }
}
