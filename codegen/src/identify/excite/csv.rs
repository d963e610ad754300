//! The excitation trajectory as CSV, and its coefficients read back from the comment lines.
//!
//! Every number is written with Rust's `{:e}`: the shortest decimal that reads back to the
//! same f64, in exponent form (`2.5e-1`, `1e1`), so the file is deterministic and a
//! firmware's `strtod` rebuilds the coefficients bit for bit.

use super::limits::Bounds;
use super::Design;
use crate::identify::Fourier;

/// One period of `design`'s trajectory sampled at `rate` (Hz, t_i = i / rate while
/// t_i < period) as CSV text.
///
/// The file opens with `#` comment lines, one `key = value` each (values comma-separated):
///
/// ```text
/// # armgen excitation trajectory: one period sampled at 1e3 Hz; repeat it for more
/// # q_j(t) = q0_j + sum_k (a_jk sin(k w t) - b_jk cos(k w t)) / (k w), w = 2 pi / period, k = 1..K
/// # period = 1e1
/// # harmonics = 5
/// # joints = 2
/// # names = shoulder,elbow
/// # q0 = <q0_1>,<q0_2>
/// # a1 = <a_11>,...,<a_1K>
/// # b1 = <b_11>,...,<b_1K>
/// # a2 = ...
/// # b2 = ...
/// # condition_number = <cond(W_b) of this trajectory>
/// # start_condition_number = <cond(W_b) of the search's start>
/// # condition_columns = raw            (or equilibrated: columns scaled to unit norm)
/// # condition_samples = 100
/// # margin = 5e-2
/// # limit1 = position <lo>,<hi> velocity <v> acceleration <a> effort <e or none>
/// ```
///
/// `names` appears only when `names` is given. Then the header row: `t,q1..qn,qd1..qdn,
/// qdd1..qddn`, or with `names` `t,q_<name>..,qd_<name>..,qdd_<name>..`; then one row per
/// sample. [`Fourier::from_csv_comments`] reads the coefficients back.
pub fn write_trajectory_csv(design: &Design, rate: f64, names: Option<&[String]>) -> String {
    let f = &design.trajectory;
    let n = f.dof();
    let mut out = comments(design, rate, names);
    let label = |j: usize| names.map_or_else(|| (j + 1).to_string(), |ns| format!("_{}", ns[j]));
    let mut header = vec!["t".to_string()];
    for prefix in ["q", "qd", "qdd"] {
        header.extend((0..n).map(|j| format!("{prefix}{}", label(j))));
    }
    out.push_str(&header.join(","));
    out.push('\n');
    for p in f.sample(rate) {
        let row = std::iter::once(p.t).chain(p.q).chain(p.qd).chain(p.qdd);
        out.push_str(&row.map(|v| format!("{v:e}")).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:e}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn limit_line(j: usize, b: &Bounds) -> String {
    let effort = b.effort.map_or("none".to_string(), |e| format!("{e:e}"));
    format!(
        "# limit{} = position {:e},{:e} velocity {:e} acceleration {:e} effort {effort}\n",
        j + 1,
        b.position.0,
        b.position.1,
        b.velocity,
        b.acceleration
    )
}

fn comments(d: &Design, rate: f64, names: Option<&[String]>) -> String {
    let f = &d.trajectory;
    let mut s = format!(
        "# armgen excitation trajectory: one period sampled at {rate:e} Hz; repeat it for more\n"
    );
    s += "# q_j(t) = q0_j + sum_k (a_jk sin(k w t) - b_jk cos(k w t)) / (k w), w = 2 pi / period, k = 1..K\n";
    s += &format!(
        "# period = {:e}\n# harmonics = {}\n# joints = {}\n",
        f.period,
        f.harmonics(),
        f.dof()
    );
    if let Some(names) = names {
        s += &format!("# names = {}\n", names.join(","));
    }
    s += &format!("# q0 = {}\n", list(&f.q0));
    for j in 0..f.dof() {
        s += &format!(
            "# a{} = {}\n# b{} = {}\n",
            j + 1,
            list(&f.a[j]),
            j + 1,
            list(&f.b[j])
        );
    }
    s += &format!(
        "# condition_number = {:e}\n# start_condition_number = {:e}\n",
        d.condition, d.start_condition
    );
    let columns = if d.equilibrated {
        "equilibrated"
    } else {
        "raw"
    };
    s += &format!(
        "# condition_columns = {columns}\n# condition_samples = {}\n",
        d.samples
    );
    s += &format!("# margin = {:e}\n", d.margin);
    for (j, b) in d.bounds.iter().enumerate() {
        s += &limit_line(j, b);
    }
    s
}

/// The `key = value` comment lines at the top of `text` with their line numbers (from 1);
/// the first line not starting with `#` ends them.
fn comment_pairs(text: &str) -> Vec<(usize, &str, &str)> {
    text.lines()
        .enumerate()
        .map_while(|(i, line)| line.strip_prefix('#').map(|rest| (i + 1, rest)))
        .filter_map(|(line, rest)| {
            rest.split_once('=')
                .map(|(k, v)| (line, k.trim(), v.trim()))
        })
        .collect()
}

fn numbers(line: usize, key: &str, value: &str) -> Result<Vec<f64>, String> {
    value
        .split(',')
        .map(|v| match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!(
                "line {line}: `{key}`: `{}` is not a finite number",
                v.trim()
            )),
        })
        .collect()
}

impl Fourier {
    /// The trajectory whose coefficients the comment lines of `text` state, in the format
    /// [`write_trajectory_csv`] writes: the keys `period`, `harmonics`, `joints`, `q0` (n values) and
    /// `a1`, `b1`, …, `an`, `bn` (K values each) are read; other keys are ignored. An error
    /// names the line (from 1) and the key.
    pub fn from_csv_comments(text: &str) -> Result<Fourier, String> {
        let pairs = comment_pairs(text);
        let find = |key: &str| {
            pairs
                .iter()
                .find(|(_, k, _)| *k == key)
                .map(|&(l, _, v)| (l, v))
        };
        let need = |key: &str| find(key).ok_or(format!("no `# {key} = …` comment line"));
        let count = |key: &str| -> Result<usize, String> {
            let (line, v) = need(key)?;
            v.parse()
                .map_err(|_| format!("line {line}: `{key}`: `{v}` is not a whole number"))
        };
        let (pl, pv) = need("period")?;
        let period = numbers(pl, "period", pv)?;
        if period.len() != 1 || period[0] <= 0.0 {
            return Err(format!(
                "line {pl}: `period`: `{pv}` is not one positive number"
            ));
        }
        let (k, n) = (count("harmonics")?, count("joints")?);
        let vector = |key: &str, len: usize| -> Result<Vec<f64>, String> {
            let (line, v) = need(key)?;
            let xs = numbers(line, key, v)?;
            if xs.len() != len {
                return Err(format!(
                    "line {line}: `{key}` has {} values, expected {len}",
                    xs.len()
                ));
            }
            Ok(xs)
        };
        let q0 = vector("q0", n)?;
        let a = (1..=n)
            .map(|j| vector(&format!("a{j}"), k))
            .collect::<Result<_, _>>()?;
        let b = (1..=n)
            .map(|j| vector(&format!("b{j}"), k))
            .collect::<Result<_, _>>()?;
        Ok(Fourier {
            period: period[0],
            q0,
            a,
            b,
        })
    }
}
