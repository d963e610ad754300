//! Decimation of a trace for display: at most a budget of points, every extreme kept.

/// Reduces a trace to at most `max_points` points for display, keeping its shape honest:
/// **min/max per bucket** (M4). The samples are cut into consecutive buckets of equal sample
/// count (equal time, for a trace sampled at a fixed period); each bucket keeps its first and
/// last sample and the samples where each plotted coordinate is smallest and largest, in their
/// original order. Every peak and dip of the original — the first-tick torque spike, an
/// overshoot, encoder chatter — is therefore drawn at its true value, and the line covers the
/// pixels the full trace would. For a time series (x non-decreasing) the x extremes are the
/// first and last samples, so a bucket keeps at most 4 points; for a path in the plane (both
/// coordinates vary) at most 6.
///
/// A bucket's first sample is the neighbour of the previous bucket's last; it is dropped when
/// each of its coordinates lies between those of the points before and after it in the output
/// (the segment joining them passes through its values, so no extreme is lost). A smooth
/// monotone stretch then keeps one point per bucket, so the number of buckets is chosen as the
/// largest of `max_points / k`, k = 1, 2, …, whose output fits the budget (k = 4 or 6 always
/// fits): fine buckets where the trace is smooth, no zig-zag from pixel rounding. Non-finite
/// points are dropped first; traces already within the budget are returned unchanged.
pub fn decimate(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if finite.len() <= max_points {
        return finite;
    }
    let time_series = finite.windows(2).all(|w| w[0].0 <= w[1].0);
    let per_bucket = if time_series { 4 } else { 6 };
    let mut out = Vec::new();
    for k in 1..=per_bucket {
        out = buckets(&finite, (max_points / k).max(1), time_series);
        if out.len() <= max_points {
            break;
        }
    }
    out
}

/// One pass of [`decimate`] with `buckets` buckets (at most 4 or 6 points each).
fn buckets(finite: &[(f64, f64)], buckets: usize, time_series: bool) -> Vec<(f64, f64)> {
    type Key = fn(&(f64, f64)) -> f64;
    let n = finite.len();
    // (point, whether it is kept only as a bucket's first sample)
    let mut kept: Vec<((f64, f64), bool)> = Vec::new();
    let mut keep = Vec::with_capacity(6);
    let keys: &[Key] = if time_series {
        &[|p| p.1]
    } else {
        &[|p| p.0, |p| p.1]
    };
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, (b + 1) * n / buckets);
        if lo == hi {
            continue;
        }
        let slice = &finite[lo..hi];
        let last = slice.len() - 1;
        keep.clear();
        keep.extend([0, last]);
        for &key in keys {
            let (mut min, mut max) = (0, 0);
            for (i, p) in slice.iter().enumerate() {
                if key(p) < key(&slice[min]) {
                    min = i;
                }
                if key(p) > key(&slice[max]) {
                    max = i;
                }
            }
            // An extreme equal to the first or last value is already drawn by that point.
            for i in [min, max] {
                if key(&slice[i]) != key(&slice[0]) && key(&slice[i]) != key(&slice[last]) {
                    keep.push(i);
                }
            }
        }
        keep.sort_unstable();
        keep.dedup();
        kept.extend(keep.iter().map(|&i| (slice[i], b > 0 && i == 0)));
    }
    let between = |v: f64, a: f64, b: f64| a.min(b) <= v && v <= a.max(b);
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(kept.len());
    for (k, &(p, bucket_start)) in kept.iter().enumerate() {
        if bucket_start {
            if let (Some(&before), Some(&(after, _))) = (out.last(), kept.get(k + 1)) {
                let (before, after): ((f64, f64), (f64, f64)) = (before, after);
                if between(p.0, before.0, after.0) && between(p.1, before.1, after.1) {
                    continue;
                }
            }
        }
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::plots::MAX_POINTS;

    #[test]
    fn decimation_keeps_every_extreme_within_the_budget() {
        // A decaying oscillation with a one-sample spike, 100 001 samples.
        let pts: Vec<(f64, f64)> = (0..=100_000)
            .map(|i| {
                let t = i as f64 * 1e-4;
                let spike = if i == 12_345 { 5.0 } else { 0.0 };
                (t, (-t).exp() * (40.0 * t).sin() + spike)
            })
            .collect();
        let d = decimate(&pts, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS, "{} points", d.len());
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        let max = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max(&d), max(&pts));
        assert_eq!(min(&d), min(&pts));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "in time order");
        // Each bucket's envelope is kept, not just the global one.
        let i = 80_000;
        let local = &pts[i..i + 200];
        assert!(d.iter().any(|p| p.0 >= local[0].0 && p.1 >= max(local)));
    }

    #[test]
    fn decimation_of_a_path_keeps_both_coordinates_extremes_and_drops_nan() {
        let mut pts: Vec<(f64, f64)> = (0..50_000)
            .map(|i| {
                let s = i as f64 * 1e-3;
                (s.cos() * (1.0 + 0.1 * (7.0 * s).sin()), s.sin())
            })
            .collect();
        pts[100] = (f64::NAN, 0.0);
        pts[200] = (0.0, f64::INFINITY);
        let d = decimate(&pts, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS);
        assert!(d.iter().all(|p| p.0.is_finite() && p.1.is_finite()));
        let finite: Vec<_> = pts
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        for key in [|p: &(f64, f64)| p.0, |p: &(f64, f64)| p.1] {
            let (lo, hi) = finite
                .iter()
                .map(|p| key(p))
                .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
            assert!(d.iter().any(|p| key(p) == lo) && d.iter().any(|p| key(p) == hi));
        }
        assert_eq!(
            decimate(&pts[..10], MAX_POINTS).len(),
            10,
            "short traces kept"
        );
    }
}
