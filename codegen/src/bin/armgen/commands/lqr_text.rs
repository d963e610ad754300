//! `armgen lqr`'s text output: the design in lines a terminal shows — q* and u* one row per
//! joint, K split into its position and velocity blocks (columns in blocks that fit 100
//! characters), and the closed-loop modes with natural frequency and damping, all with units.

use std::fmt::Write as _;

use arm_codegen::control::lqr::LqrSolution;
use arm_codegen::control::modes::{modes, Mode};
use arm_codegen::model::{JointKind, Model};
use nalgebra::DMatrix;

/// Lines are at most this wide (for any joint count).
const WIDTH: usize = 100;
/// The width of one number column.
const COLUMN: usize = 11;

/// What the text shows besides the solution.
pub struct Shown<'a> {
    /// The law's label.
    pub law: &'a str,
    /// The weight set's name.
    pub weights: &'a str,
    /// q*.
    pub q_star: &'a [f64],
    /// u* applied at x*.
    pub u_star: &'a [f64],
    /// The sample period of a discrete design.
    pub period: Option<f64>,
}

/// The whole text.
pub fn render(model: &Model, shown: &Shown<'_>, s: &LqrSolution) -> String {
    let mut out = format!(
        "{} — weights `{}`, {}\nresidual {:.2e}, stabilising: {}\n\n",
        shown.law,
        shown.weights,
        match shown.period {
            Some(t) => format!("discrete at T = {t} s (zero-order hold)"),
            None => "continuous".to_string(),
        },
        s.residual,
        s.stabilising
    );
    out += &operating_point(model, shown);
    let (position, velocity) = gain_units(model);
    let n = model.dof();
    out += &format!(
        "\nK, u = u* − K (x − x*): row i the input of joint i, column j the state of joint j\nK_q, position block ({position}):\n"
    );
    out += &block(model, &s.k.columns(0, n).into_owned(), "q");
    out += &format!("K_q̇, velocity block ({velocity}):\n");
    out += &block(model, &s.k.columns(n, n).into_owned(), "q̇");
    out += &closed_loop(
        &modes(&s.closed_loop_eigenvalues, shown.period),
        shown.period,
    );
    out
}

/// The row labels' width: the longest joint name, at most 24 characters.
fn label_width(model: &Model) -> usize {
    model
        .joints
        .iter()
        .map(|j| j.name.chars().count())
        .max()
        .unwrap_or(0)
        .clamp(5, 24)
        + 2
}

/// A joint name cut to `width − 2` characters and padded.
fn label(name: &str, width: usize) -> String {
    let cut: String = name.chars().take(width - 2).collect();
    format!("{cut:<width$}")
}

fn operating_point(model: &Model, shown: &Shown<'_>) -> String {
    let w = label_width(model);
    let all = |kind| model.joints.iter().all(|j| j.kind == kind);
    let (q_unit, u_unit) = if all(JointKind::Revolute) {
        ("rad", "N·m")
    } else if all(JointKind::Prismatic) {
        ("m", "N")
    } else {
        ("rad or m", "N·m or N")
    };
    let mut out = format!(
        "{}{:>14}  {:>14}\n",
        label("joint", w),
        format!("q* ({q_unit})"),
        format!("u* ({u_unit})")
    );
    let scale = shown.u_star.iter().fold(0.0_f64, |m, u| m.max(u.abs()));
    for (k, j) in model.joints.iter().enumerate() {
        let _ = writeln!(
            out,
            "{}{:>14}  {:>14}",
            label(&j.name, w),
            number(shown.q_star[k]),
            number(snap(shown.u_star[k], scale))
        );
    }
    out
}

/// The units of K's blocks, by the joints' kinds.
fn gain_units(model: &Model) -> (&'static str, &'static str) {
    let all = |kind| model.joints.iter().all(|j| j.kind == kind);
    if all(JointKind::Revolute) {
        ("N·m/rad", "N·m·s/rad")
    } else if all(JointKind::Prismatic) {
        ("N/m", "N·s/m")
    } else {
        (
            "N·m/rad, N·m/m, N/rad or N/m by the joints' kinds",
            "N·m·s/rad, N·m·s/m, N·s/rad or N·s/m",
        )
    }
}

/// An N × N block, its columns in groups that fit [`WIDTH`].
fn block(model: &Model, m: &DMatrix<f64>, state: &str) -> String {
    let w = label_width(model);
    let per = ((WIDTH - w) / COLUMN).max(1);
    let mut out = String::new();
    let n = m.ncols();
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let mut head = " ".repeat(w);
        for c in start..end {
            // Padded by what a terminal shows: a combining mark (q̇) takes no column.
            let name = format!("{state}{}", c + 1);
            let shown = name.chars().filter(|&ch| ch != '\u{307}').count();
            head += &" ".repeat(COLUMN.saturating_sub(shown));
            head += &name;
        }
        out += head.trim_end();
        out.push('\n');
        let scale = m.amax();
        for (r, j) in model.joints.iter().enumerate() {
            let mut line = label(&j.name, w);
            for c in start..end {
                line += &format!("{:>COLUMN$}", number(snap(m[(r, c)], scale)));
            }
            out += &line;
            out.push('\n');
        }
    }
    out
}

/// The modes, slowest first.
fn closed_loop(modes: &[Mode], period: Option<f64>) -> String {
    let mut out = match period {
        Some(_) => {
            "\nclosed-loop eigenvalues z of the discrete loop, and s = ln(z)/T, slowest first:\n"
                .to_string()
                + &format!(
                    "{:>24}  {:>26}  {:>12}  {:>6}\n",
                    "z", "s (1/s)", "ω_n (rad/s)", "ζ"
                )
        }
        None => {
            "\nclosed-loop eigenvalues s, slowest first:\n".to_string()
                + &format!("{:>26}  {:>12}  {:>6}\n", "s (1/s)", "ω_n (rad/s)", "ζ")
        }
    };
    for m in modes {
        let tail = format!(
            "{:>26}  {:>12}  {:>6.3}",
            complex(m.s.re, m.s.im, m.pair),
            number(m.natural_frequency),
            m.damping
        );
        match m.z {
            Some(z) => {
                let _ = writeln!(out, "{:>24}  {tail}", complex(z.re, z.im, m.pair));
            }
            None => {
                let _ = writeln!(out, "{tail}");
            }
        }
    }
    out
}

/// Entries below [`ZERO`] of the largest magnitude `scale` of their matrix are rounding (the
/// gain of a decoupled joint pair is 1e-19 where it is 0 in exact arithmetic), shown as 0.
fn snap(v: f64, scale: f64) -> f64 {
    if v.abs() <= ZERO * scale {
        0.0
    } else {
        v
    }
}

/// See [`snap`].
const ZERO: f64 = 1e-12;

/// `a ± bi` for a pair, `a` for a real mode.
fn complex(re: f64, im: f64, pair: bool) -> String {
    if pair {
        format!("{} ± {}i", number(re), number(im.abs()))
    } else {
        number(re)
    }
}

/// About 5 significant digits in at most 10 characters: fixed point in [1e-3, 1e5), else
/// scientific; a zero (or a rounding zero like −0) as 0.
fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = 4usize.saturating_sub(a.log10().floor().max(0.0) as usize);
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}
