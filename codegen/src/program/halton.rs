//! Halton points: deterministic, evenly spread samples of a box, one prime base per
//! coordinate — the generic states the base parameters are found at, and the inverse
//! kinematics' seeds.

/// Element `index` (from 1) of the van der Corput sequence in `base`, in (0, 1).
pub fn radical_inverse(mut index: usize, base: usize) -> f64 {
    let (mut value, mut scale) = (0.0, 1.0 / base as f64);
    while index > 0 {
        value += (index % base) as f64 * scale;
        index /= base;
        scale /= base as f64;
    }
    value
}

/// The first `n` primes (the Halton bases, one per coordinate).
pub fn primes(n: usize) -> Vec<usize> {
    let mut out = Vec::with_capacity(n);
    let mut k = 2;
    while out.len() < n {
        if out.iter().all(|p| k % p != 0) {
            out.push(k);
        }
        k += 1;
    }
    out
}
