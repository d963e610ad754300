//! The regressor functions and the base parameters: `regressor` (Y, N × 13N, in the standard
//! parameters of [`crate::mechanics::regressor`]) and `base_regressor` (Y_b, N × r, in the
//! base parameters β), lowered like every other function.
//!
//! **Base parameters by Gautier's numerical method.** Y is evaluated at [`SAMPLES`] generic
//! states and stacked into W; its columns are taken in order (joint 1's parameters first)
//! and a column is kept when it is independent of those kept before it: its residual after
//! projection onto them (modified Gram–Schmidt, twice) is above [`INDEPENDENCE_TOLERANCE`]
//! of its norm. A dropped column is a combination of kept ones, W_d = W_kept k_d (least
//! squares), so Y π = Y_kept (π_kept + Σ_d k_d π_d): each base parameter is its standard
//! parameter plus the dropped ones grouped into it, and Y_b is the kept columns of Y.
//! Taking columns base first groups a link's parameters into those of the links towards the
//! base, the shape of Khalil's grouping rules; the numerical method is used instead of the
//! rules because it needs no case analysis of the joint geometry (parallel and
//! perpendicular axes, prismatic joints, trees) and finds every identifiability the rules
//! miss (a link whose first joint's axis is vertical, a parameter that gravity alone cannot
//! tell apart).

use nalgebra::{DMatrix, DVector};

use super::halton::{primes, radical_inverse};
use super::lower::{FunctionSpec, OutputSpec};
use super::{lower_functions, Inputs, Lowered, Program};
use crate::expr::SignalKind::{Qd, Qdd, Q};
use crate::mechanics::regressor::{self, PARAMETER_SUFFIXES, PER_JOINT};

/// A column is independent of the columns before it when its residual is above this share
/// of its norm. Dependent columns come out at rounding level (1e-14 and below); generic
/// independent ones at 1e-3 and above.
pub const INDEPENDENCE_TOLERANCE: f64 = 1e-8;

/// A coefficient k of a grouping whose contribution |k|·‖W_kept‖/‖W_dropped‖ is below this
/// is rounding and set to zero.
const COEFFICIENT_FLOOR: f64 = 1e-10;

/// The base parameters of a model.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseParameters {
    /// The standard parameters' names, `link.m`, `link.mx`, …, `link.ia` (see
    /// [`PARAMETER_SUFFIXES`]), [`PER_JOINT`] per joint.
    pub standard_names: Vec<String>,
    /// The standard parameter behind each base parameter (the kept columns of Y), ascending.
    pub kept: Vec<usize>,
    /// Each base parameter as (standard parameter, coefficient) pairs, its own first with
    /// coefficient 1, then the dropped parameters grouped into it.
    pub combinations: Vec<Vec<(usize, f64)>>,
    /// The standard parameters that appear in no base parameter: they have no effect on
    /// the joint torques.
    pub unidentifiable: Vec<usize>,
}

impl BaseParameters {
    /// β = K π.
    pub fn values(&self, pi: &[f64]) -> Vec<f64> {
        combination_values(&self.combinations, pi)
    }

    /// Base parameter `k`'s name: its standard parameter's, with `R` when others are
    /// grouped into it (Khalil's notation).
    pub fn name(&self, k: usize) -> String {
        combination_name(&self.combinations[k], &self.standard_names)
    }

    /// Base parameter `k` as text, e.g. `link2.izz + 0.0225·link3.m + link3.iyy`.
    pub fn expression(&self, k: usize) -> String {
        let mut out = String::new();
        for (n, &(i, c)) in self.combinations[k].iter().enumerate() {
            let name = &self.standard_names[i];
            let sign = if c < 0.0 { " − " } else { " + " };
            match (n, c) {
                (0, _) => out.push_str(name),
                (_, c) if (c.abs() - 1.0).abs() < 1e-12 => out.push_str(&format!("{sign}{name}")),
                (_, c) => out.push_str(&format!("{sign}{}·{name}", rounded(c.abs()))),
            }
        }
        out
    }
}

/// The values of combinations of standard parameters: Σ coefficient · π_index per row.
pub fn combination_values(rows: &[Vec<(usize, f64)>], pi: &[f64]) -> Vec<f64> {
    rows.iter()
        .map(|row| row.iter().map(|&(i, c)| c * pi[i]).sum())
        .collect()
}

/// A combination's name: its first standard parameter's, with `R` when others are grouped
/// into it (Khalil's notation, e.g. `link2.izzR`).
pub fn combination_name(row: &[(usize, f64)], standard_names: &[String]) -> String {
    let name = &standard_names[row[0].0];
    if row.len() > 1 {
        format!("{name}R")
    } else {
        name.clone()
    }
}

/// A coefficient for reading: 12 significant digits (the grouping is computed numerically,
/// so its last digits are rounding), in the plain number format.
fn rounded(c: f64) -> String {
    let r: f64 = format!("{c:.11e}")
        .parse()
        .expect("a formatted float reads back");
    crate::text::number::number(r, crate::text::number::Target::Plain)
}

/// The identification functions of a model: the regressor, the base regressor and the base
/// parameters.
#[derive(Clone, Debug)]
pub struct Identification {
    /// `regressor`: Y(q, q̇, q̈), one output N × 13N.
    pub regressor: Program,
    /// `base_regressor`: Y_b(q, q̇, q̈), one output N × r.
    pub base_regressor: Program,
    /// The base parameters.
    pub parameters: BaseParameters,
}

impl Lowered {
    /// Derives and lowers the regressor and the base regressor, and finds the base
    /// parameters. The programs are not added to [`Lowered::functions`] (see
    /// [`Lowered::add_identification`]).
    pub fn identification(&mut self) -> Identification {
        let model = &self.model;
        let n = model.dof();
        let pool = &mut self.derivation.pool;
        let y = regressor::regressor(pool, model);
        let columns = y[0].len();
        let flat: Vec<_> = y.iter().flatten().copied().collect();
        let spec = |name: &str, doc: String, cols: usize, values| {
            FunctionSpec::infallible(
                name,
                doc,
                vec![Q, Qd, Qdd],
                n,
                vec![OutputSpec::matrix(name, n, cols, values)],
            )
        };
        let doc = format!("Joint-torque regressor Y(q, q̇, q̈), N×{columns} row-major: τ = Y π for the {PER_JOINT} standard parameters per joint (mass, first moments m·c, inertia about the link origin in the link frame as xx, xy, yy, xz, yz, zz; viscous friction, Coulomb friction, armature).");
        let full = spec("regressor", doc, columns, flat);
        let standard = lower_functions(&mut self.derivation, &[full]).remove(0);
        let names = standard_names(model);
        let parameters = base_parameters(&standard, n, columns, names);
        let values = y
            .iter()
            .flat_map(|row| parameters.kept.iter().map(move |&c| row[c]))
            .collect();
        let r = parameters.kept.len();
        let doc = format!("Base regressor Y_b(q, q̇, q̈), N×{r} row-major: τ = Y_b β for the base parameters β (armgen derive lists them as combinations of the standard parameters).");
        let base = spec("base_regressor", doc, r, values);
        let base_regressor = lower_functions(&mut self.derivation, &[base]).remove(0);
        Identification {
            regressor: standard,
            base_regressor,
            parameters,
        }
    }

    /// Adds the regressor and the base regressor to the emitted functions, after the others.
    pub fn add_identification(&mut self) -> BaseParameters {
        let id = self.identification();
        self.functions.programs.push(id.regressor);
        self.functions.programs.push(id.base_regressor);
        id.parameters
    }
}

/// `link.m`, `link.mx`, …, per joint, named after the joint's moving link.
fn standard_names(model: &crate::model::Model) -> Vec<String> {
    let model = model.with_mimics_as_joints();
    model
        .joints
        .iter()
        .flat_map(|j| {
            let link = model.links[j.child].name.clone();
            PARAMETER_SUFFIXES.map(move |s| format!("{link}.{s}"))
        })
        .collect()
}

/// The number of generic states Y is stacked at: N rows each, four rows per column of Y
/// (more for a model with mimic joints, whose columns are those of its full tree).
pub const SAMPLES: usize = 4 * PER_JOINT;

/// A generic state number `k`: Halton point k + 1 of 3N coordinates, q in [−π, π], q̇ and q̈
/// in [−2, 2] (deterministic).
fn state(k: usize, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let bases = primes(3 * n);
    let halton = |i: usize| radical_inverse(k + 1, bases[i]);
    let q = (0..n)
        .map(|i| (2.0 * halton(i) - 1.0) * std::f64::consts::PI)
        .collect();
    let qd = (0..n).map(|i| 4.0 * halton(n + i) - 2.0).collect();
    let qdd = (0..n).map(|i| 4.0 * halton(2 * n + i) - 2.0).collect();
    (q, qd, qdd)
}

/// W: Y stacked at [`SAMPLES`] generic states.
fn stacked(program: &Program, n: usize, columns: usize) -> DMatrix<f64> {
    let s = SAMPLES * columns.div_ceil(PER_JOINT * n);
    let mut w = DMatrix::zeros(s * n, columns);
    for k in 0..s {
        let (q, qd, qdd) = state(k, n);
        let inputs = Inputs {
            q: &q,
            qd: &qd,
            qdd: &qdd,
            ..Default::default()
        };
        let y = program.run(&inputs).expect("the regressor has no guards");
        for row in 0..n {
            for c in 0..columns {
                w[(k * n + row, c)] = y[0][row * columns + c];
            }
        }
    }
    w
}

/// Gautier's numerical base parameters of a lowered regressor (see the module docs).
fn base_parameters(
    program: &Program,
    n: usize,
    columns: usize,
    standard_names: Vec<String>,
) -> BaseParameters {
    let w = stacked(program, n, columns);
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    for c in 0..w.ncols() {
        let col = w.column(c).into_owned();
        let norm = col.norm();
        let mut v = col.clone();
        for _ in 0..2 {
            for b in &basis {
                let d = b.dot(&v);
                v -= b * d;
            }
        }
        if norm > 0.0 && v.norm() > INDEPENDENCE_TOLERANCE * norm {
            basis.push(&v / v.norm());
            kept.push(c);
        } else if norm > 0.0 {
            dropped.push(c);
        }
    }
    let mut combinations: Vec<Vec<(usize, f64)>> = kept.iter().map(|&k| vec![(k, 1.0)]).collect();
    let w_kept = DMatrix::from_columns(&kept.iter().map(|&k| w.column(k)).collect::<Vec<_>>());
    let svd = w_kept.clone().svd(true, true);
    let mut grouped = vec![false; w.ncols()];
    for &d in &dropped {
        let col = w.column(d).into_owned();
        let k = svd.solve(&col, 1e-300).expect("U and V were computed");
        for (i, &coefficient) in k.iter().enumerate() {
            let share = coefficient.abs() * w_kept.column(i).norm() / col.norm();
            if share > COEFFICIENT_FLOOR {
                combinations[i].push((d, coefficient));
                grouped[d] = true;
            }
        }
    }
    let unidentifiable = (0..w.ncols())
        .filter(|&c| !kept.contains(&c) && !grouped[c])
        .collect();
    BaseParameters {
        standard_names,
        kept,
        combinations,
        unidentifiable,
    }
}
