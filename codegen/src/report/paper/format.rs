//! The report's number formats: matrices as fixed-width text blocks, vectors, times of a
//! step response, eigenvalues. Rounding here is for display only; no section computes with
//! these strings.

use std::fmt::Write as _;

use nalgebra::{Complex, DMatrix};

/// A value rounded to `digits` decimals, with a negative zero made positive (no "-0.00000").
pub(super) fn rounded(v: f64, digits: i32) -> f64 {
    let scale = 10f64.powi(digits);
    (v * scale).round() / scale + 0.0
}

/// A matrix as a fenced text block, five decimals in columns of 11.
pub(super) fn matrix(m: &DMatrix<f64>) -> String {
    let mut out = String::from("```text\n");
    for i in 0..m.nrows() {
        let row: Vec<String> = (0..m.ncols())
            .map(|j| format!("{:>11.5}", rounded(m[(i, j)], 5)))
            .collect();
        let _ = writeln!(out, "{}", row.join(" "));
    }
    out.push_str("```\n");
    out
}

/// A vector as "(a, b, c)", five decimals.
pub(super) fn vector(v: &[f64]) -> String {
    format!(
        "({})",
        v.iter()
            .map(|x| format!("{:.5}", rounded(*x, 5)))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// The diagonal of a square matrix given as rows, as a [`vector`].
pub(super) fn diagonal(m: &[Vec<f64>]) -> String {
    vector(&(0..m.len()).map(|i| m[i][i]).collect::<Vec<_>>())
}

/// A time of a step response, "—" when the response never gets there in the run.
pub(super) fn seconds(v: Option<f64>) -> String {
    match v {
        None => "—".into(),
        Some(v) => format!("{v:.3}"),
    }
}

/// Eigenvalues with three decimals, "a" when real, "a+bi" otherwise; `round` first rounds
/// each part to three decimals (so that no "-0.000" appears).
pub(super) fn eigenvalues(values: &[Complex<f64>], round: bool) -> String {
    let r = |v: f64| if round { rounded(v, 3) } else { v };
    values
        .iter()
        .map(|l| {
            if l.im.abs() < 1e-9 {
                format!("{:.3}", r(l.re))
            } else {
                format!("{:.3}{:+.3}i", r(l.re), r(l.im))
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Centimetres with three decimals, from metres.
pub(super) fn cm(w: f64) -> String {
    format!("{:.3} cm", w * 100.0)
}
