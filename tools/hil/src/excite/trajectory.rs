//! The excitation trajectory as armgen-hil reads it: the Fourier coefficients stated in the
//! `# fourier` comment lines at the top of TRAJ.csv, and the series evaluated in double
//! precision (the host's truth for the firmware's float evaluation).
//!
//! The lines (any order, before the first line that is not a `#` comment; other comment
//! lines are skipped; numbers separated by spaces):
//!
//! ```text
//! # fourier period T              the period (s)
//! # fourier q0 q0_1 … q0_n        the offsets, one per joint: n joints
//! # fourier a1 a_11 … a_1K        joint 1's q̇ cosine coefficients, harmonics 1..K
//! # fourier b1 b_11 … b_1K        joint 1's q̇ sine coefficients
//! # fourier a2 …                  … up to an and bn
//! ```
//!
//! with q_j(t) = q0_j + Σ_k a_jk/(kω) sin(kωt) − b_jk/(kω) cos(kωt), ω = 2π/T. The same keys
//! are also read in the form `# period = T`, `# q0 = q0_1,…,q0_n`, `# a1 = a_11,…,a_1K`
//! (numbers separated by commas; other `# key = value` lines are skipped), which is how
//! `armgen excite`'s trajectory CSV states them.

use std::path::Path;

use arm_codegen::identify::Fourier;

use crate::Error;

/// One `# fourier` line: its key and numbers, each with its 1-based column.
struct Line<'a> {
    number: usize,
    key: (&'a str, usize),
    values: Vec<(f64, usize)>,
}

/// Reads the Fourier coefficients from the `# fourier` lines of the file at `path`.
pub fn read_fourier(path: &Path) -> Result<Fourier, Error> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("error: {}: {e}", path.display())))?;
    parse_fourier(&text).map_err(|e| Error::input(format!("error: {}:{e}", path.display())))
}

/// The words of `text` with their 1-based columns (in characters).
fn words(text: &str) -> Vec<(&str, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (col, (i, c)) in text.char_indices().enumerate() {
        match (c.is_whitespace(), start) {
            (false, None) => start = Some((i, col + 1)),
            (true, Some((s, sc))) => {
                out.push((&text[s..i], sc));
                start = None;
            }
            _ => {}
        }
    }
    if let Some((s, sc)) = start {
        out.push((&text[s..], sc));
    }
    out
}

/// A comment `key = v1,v2,…` with a key of the series (period, q0, a<j>, b<j>) as the words
/// of the `fourier` form (`fourier` at the key's column, then the key and the values, with
/// their columns in `rest`); `None` for any other comment.
fn equals_form(rest: &str) -> Option<Vec<(&str, usize)>> {
    let (key, values) = rest.split_once('=')?;
    let k = key.trim();
    let series = matches!(k, "period" | "q0")
        || (k.len() > 1
            && (k.starts_with('a') || k.starts_with('b'))
            && k[1..].bytes().all(|b| b.is_ascii_digit()));
    if !series {
        return None;
    }
    let key_column = key.chars().take_while(|c| c.is_whitespace()).count() + 1;
    let mut w = vec![("fourier", key_column), (k, key_column)];
    let start = key.chars().count() + 1;
    let mut column = start;
    for item in values.split(',') {
        let lead = item.chars().take_while(|c| c.is_whitespace()).count();
        let v = item.trim();
        if !v.is_empty() {
            w.push((v, column + lead + 1));
        }
        column += item.chars().count() + 1;
    }
    Some(w)
}

/// The `# fourier` lines of the comment block at the top of `text`.
fn fourier_lines(text: &str) -> Result<Vec<Line<'_>>, String> {
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let number = i + 1;
        let Some(rest) = raw.trim_start().strip_prefix('#') else {
            break;
        };
        let offset = raw.chars().count() - rest.chars().count();
        let w: Vec<(&str, usize)> = match equals_form(rest) {
            Some(w) => w,
            None => words(rest),
        }
        .into_iter()
        .map(|(s, c)| (s, c + offset))
        .collect();
        if w.first().map(|x| x.0) != Some("fourier") {
            continue;
        }
        let Some(&key) = w.get(1) else {
            return Err(format!(
                "{number}:{}: `# fourier` without a key (period, q0, a<j>, b<j>)",
                w[0].1
            ));
        };
        let values = w[2..]
            .iter()
            .map(|&(s, c)| match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok((v, c)),
                _ => Err(format!(
                    "{number}:{c}: `{s}` is not a finite number (in `# fourier {}`)",
                    key.0
                )),
            })
            .collect::<Result<_, _>>()?;
        lines.push(Line {
            number,
            key,
            values,
        });
    }
    Ok(lines)
}

/// The Fourier coefficients of the `# fourier` lines at the top of `text`; an error starts
/// with `line:column: `.
pub fn parse_fourier(text: &str) -> Result<Fourier, String> {
    let lines = fourier_lines(text)?;
    let find = |key: &str| -> Result<Option<&Line<'_>>, String> {
        let mut found = lines.iter().filter(|l| l.key.0 == key);
        let first = found.next();
        if let Some(again) = found.next() {
            return Err(format!(
                "{}:{}: `# fourier {key}` given twice (first on line {})",
                again.number,
                again.key.1,
                first.expect("a first").number
            ));
        }
        Ok(first)
    };
    let missing = |key: &str, values: &str| {
        format!("1:1: no `# fourier {key} {values}` (or `# {key} = …`) line in the comments at the top (the excitation trajectory's coefficients)")
    };
    let period_line = find("period")?.ok_or_else(|| missing("period", "T"))?;
    let period = match period_line.values[..] {
        [(t, _)] if t > 0.0 => t,
        _ => {
            return Err(format!(
                "{}:{}: `# fourier period` takes one positive number (s)",
                period_line.number, period_line.key.1
            ))
        }
    };
    let q0_line = find("q0")?.ok_or_else(|| missing("q0", "q0_1 … q0_n"))?;
    let q0: Vec<f64> = q0_line.values.iter().map(|v| v.0).collect();
    if q0.is_empty() {
        return Err(format!(
            "{}:{}: `# fourier q0` takes one offset per joint",
            q0_line.number, q0_line.key.1
        ));
    }
    let n = q0.len();
    for l in &lines {
        let k = l.key.0;
        let known = matches!(k, "period" | "q0")
            || ["a", "b"].iter().any(|p| {
                k.strip_prefix(p)
                    .and_then(|j| j.parse::<usize>().ok())
                    .is_some_and(|j| (1..=n).contains(&j))
            });
        if !known {
            return Err(format!(
                "{}:{}: unknown key `{k}` (expected period, q0, a1..a{n}, b1..b{n} for the {n} joints of q0)",
                l.number, l.key.1
            ));
        }
    }
    let mut a = Vec::with_capacity(n);
    let mut b = Vec::with_capacity(n);
    let mut harmonics = None;
    for j in 1..=n {
        for (p, out) in [("a", &mut a), ("b", &mut b)] {
            let key = format!("{p}{j}");
            let l = find(&key)?.ok_or_else(|| missing(&key, "…"))?;
            let (len, first) = (
                l.values.len(),
                *harmonics.get_or_insert((l.values.len(), l)),
            );
            if len == 0 || len != first.0 {
                return Err(format!(
                    "{}:{}: `# fourier {key}` has {len} coefficients; every a<j> and b<j> needs the same number K ≥ 1 ({} on line {})",
                    l.number, l.key.1, first.0, first.1.number
                ));
            }
            out.push(l.values.iter().map(|v| v.0).collect());
        }
    }
    Ok(Fourier { period, q0, a, b })
}

/// q, q̇, q̈ of the series `f` at time `t` (s), in double precision ([`Fourier::state`]).
pub fn reference(f: &Fourier, t: f64) -> [Vec<f64>; 3] {
    let p = f.state(t);
    [p.q, p.qd, p.qdd]
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_JOINTS: &str = "# an excitation trajectory\n# fourier period 2\n# fourier q0 0.5 -1\n# fourier a1 0.1 0.2\n# fourier b1 0 0.3\n# fourier a2 1 2\n# fourier b2 3 4\nt,q1,q2\n0,0.5,-1\n# fourier a3 9 9\n";

    #[test]
    fn the_comment_lines_give_the_coefficients() {
        let f = parse_fourier(TWO_JOINTS).unwrap();
        assert_eq!(f.period, 2.0);
        assert_eq!(f.q0, vec![0.5, -1.0]);
        assert_eq!(f.a, vec![vec![0.1, 0.2], vec![1.0, 2.0]]);
        assert_eq!(f.b, vec![vec![0.0, 0.3], vec![3.0, 4.0]]);
    }

    /// The `key = v1,v2` form of `armgen excite`'s CSV gives the same series; its other
    /// keys are skipped.
    #[test]
    fn the_equals_form_gives_the_same_coefficients() {
        let text = "# armgen excitation trajectory\n# period = 2e0\n# harmonics = 2\n# joints = 2\n# q0 = 5e-1,-1e0\n# a1 = 1e-1,2e-1\n# b1 = 0e0,3e-1\n# a2 = 1e0,2e0\n# b2 = 3e0,4e0\n# condition_number = 4.2e1\n# limit1 = position -1e0,1e0 velocity 1e0 acceleration 1e0 effort none\nt,q1,q2\n";
        assert_eq!(
            parse_fourier(text).unwrap(),
            parse_fourier(TWO_JOINTS).unwrap()
        );
        let e = parse_fourier(&text.replace("# a1 = 1e-1,2e-1", "# a1 = 1e-1, x")).unwrap_err();
        assert!(e.starts_with("6:14: `x` is not a finite number"), "{e}");
    }

    #[test]
    fn bad_coefficients_name_line_and_column() {
        let cases = [
            (
                TWO_JOINTS.replace("a1 0.1 0.2", "a1 0.1 x"),
                "4:18: `x` is not a finite number",
            ),
            (
                TWO_JOINTS.replace("b2 3 4", "b2 3"),
                "7:11: `# fourier b2` has 1 coefficients",
            ),
            (
                TWO_JOINTS.replace("# fourier period 2\n", ""),
                "no `# fourier period",
            ),
            (
                TWO_JOINTS.replace("period 2", "period -2"),
                "2:11: `# fourier period` takes one positive",
            ),
            (
                TWO_JOINTS.replace("a2 1 2", "c2 1 2"),
                "6:11: unknown key `c2`",
            ),
            (
                TWO_JOINTS.replace("b2 3 4", "a2 3 4"),
                "7:11: `# fourier a2` given twice (first on line 6)",
            ),
            (
                TWO_JOINTS.replace("a1 0.1 0.2", "a1 0.1 NaN"),
                "4:18: `NaN` is not a finite number",
            ),
        ];
        for (text, expected) in cases {
            let e = parse_fourier(&text).unwrap_err();
            assert!(e.contains(expected), "{e}\nexpected: {expected}");
        }
    }

    /// q̇ and q̈ are the derivatives of q (central differences), and q is periodic.
    #[test]
    fn the_series_derivatives_agree_with_finite_differences() {
        let f = parse_fourier(TWO_JOINTS).unwrap();
        let h = 1e-5;
        for &t in &[0.0, 0.3, 1.7] {
            let [q, qd, qdd] = reference(&f, t);
            let [qp, qdp, _] = reference(&f, t + h);
            let [qm, qdm, _] = reference(&f, t - h);
            for j in 0..2 {
                assert!(((qp[j] - qm[j]) / (2.0 * h) - qd[j]).abs() < 1e-8);
                assert!(((qdp[j] - qdm[j]) / (2.0 * h) - qdd[j]).abs() < 1e-7);
                assert!((reference(&f, t + f.period)[0][j] - q[j]).abs() < 1e-12);
            }
        }
        // At t = 0: q = q0 − Σ b/(kω), q̇ = Σ a (ω = π).
        let [q, qd, _] = reference(&f, 0.0);
        let w = std::f64::consts::PI;
        assert!((q[0] - (0.5 - 0.3 / (2.0 * w))).abs() < 1e-15);
        assert!((qd[1] - 3.0).abs() < 1e-15);
    }
}
