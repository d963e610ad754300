//! The model's side of identification: its base regressor as a [`BaseRegressor`] (the
//! lowered `base_regressor` program, run by the interpreter, so identification fits exactly
//! what the emitted function computes), its [`Parameters`], and identified standard
//! parameters turned back into link and joint values.

use super::rewrite::{JointValues, LinkValues};
use super::{BaseRegressor, Parameters, PER_JOINT};
use crate::expr::{SignalKind, Symbol};
use crate::mechanics::regressor::standard_parameters;
use crate::model::Model;
use crate::program::batch::{Batch, Row, LANES};
use crate::program::regressor::BaseParameters;
use crate::program::{Inputs, Program};

/// The lowered base regressor of a model.
pub struct ProgramRegressor {
    program: Program,
    /// The same program for [`LANES`] states at once (the same bits as one by one).
    batch: Batch,
    dof: usize,
    count: usize,
    scratch: std::cell::RefCell<Vec<f64>>,
    rows: std::cell::RefCell<(Vec<Row>, Vec<Row>)>,
}

impl ProgramRegressor {
    /// The base regressor program (`Identification::base_regressor`) of a model with `dof`
    /// joints and `count` base parameters.
    pub fn new(program: Program, dof: usize, count: usize) -> Self {
        let batch = Batch::new(&program);
        let rows = (batch.scratch(), vec![[0.0; LANES]; dof * count]);
        ProgramRegressor {
            program,
            batch,
            dof,
            count,
            scratch: std::cell::RefCell::new(Vec::new()),
            rows: std::cell::RefCell::new(rows),
        }
    }
}

impl BaseRegressor for ProgramRegressor {
    fn dof(&self) -> usize {
        self.dof
    }

    fn base_count(&self) -> usize {
        self.count
    }

    fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let inputs = Inputs {
            q,
            qd,
            qdd,
            ..Default::default()
        };
        self.program
            .run_first(&inputs, &mut self.scratch.borrow_mut(), out)
            .expect("the base regressor has no guards");
    }

    fn eval_block(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let (n, size) = (self.dof, self.dof * self.count);
        let mut rows = self.rows.borrow_mut();
        let (scratch, result) = &mut *rows;
        for (b, y) in out.chunks_mut(LANES * size).enumerate() {
            let lanes = y.len() / size;
            let first = b * LANES;
            // Lanes past the block's end repeat its last state (their results are dropped).
            let at = |v: &[f64], i: usize, l: usize| v[(first + l.min(lanes - 1)) * n + i];
            let input = |s: Symbol| -> Row {
                let i = s.index as usize;
                std::array::from_fn(|l| match s.kind {
                    SignalKind::Q => at(q, i, l),
                    SignalKind::Qd => at(qd, i, l),
                    _ => at(qdd, i, l),
                })
            };
            self.batch.run_first(input, scratch, result);
            for l in 0..lanes {
                for (k, row) in result.iter().enumerate() {
                    y[l * size + k] = row[l];
                }
            }
        }
    }
}

/// The model's parameters: names, its own values as the prior, the base parameters.
pub fn parameters(model: &Model, base: &BaseParameters) -> Parameters {
    Parameters {
        dof: model.dof(),
        standard_names: base.standard_names.clone(),
        prior: standard_parameters(model),
        base: base.combinations.clone(),
    }
}

/// Standard parameters `pi` as link values (mass, centre of mass, inertia about it) and joint
/// values (friction, Coulomb friction, armature), each with `note`. A link whose identified
/// mass is zero keeps its centre of mass at the origin.
///
/// A model with mimic joints has the parameters of its full tree (its mimic joints too).
pub fn values(model: &Model, pi: &[f64], note: &str) -> (Vec<LinkValues>, Vec<JointValues>) {
    let model = &model.with_mimics_as_joints();
    let mut links = Vec::new();
    let mut joints = Vec::new();
    for (j, joint) in model.joints.iter().enumerate() {
        let p = &pi[PER_JOINT * j..PER_JOINT * (j + 1)];
        let m = p[0];
        let c = if m > 0.0 {
            [p[1] / m, p[2] / m, p[3] / m]
        } else {
            [0.0; 3]
        };
        let c2: f64 = c.iter().map(|v| v * v).sum();
        // About the origin (xx, xy, yy, xz, yz, zz) to about the centre of mass.
        let about_com = |v: f64, r: usize, k: usize| {
            let delta = if r == k { c2 } else { 0.0 };
            v - m * (delta - c[r] * c[k])
        };
        let inertia = [
            about_com(p[4], 0, 0),
            about_com(p[6], 1, 1),
            about_com(p[9], 2, 2),
            about_com(p[5], 0, 1),
            about_com(p[7], 0, 2),
            about_com(p[8], 1, 2),
        ];
        links.push(LinkValues {
            name: model.links[joint.child].name.clone(),
            mass: m,
            com: c,
            inertia,
            note: note.to_string(),
        });
        joints.push(JointValues {
            name: joint.name.clone(),
            friction: p[10],
            coulomb: p[11],
            armature: p[12],
            note: note.to_string(),
        });
    }
    (links, joints)
}

/// Each joint's limits as the model states them (a limit the model does not have is `None`;
/// no model states an acceleration limit).
pub fn joint_limits(model: &Model) -> Vec<super::JointLimits> {
    let finite = |v: f64| v.is_finite().then_some(v);
    model
        .joints
        .iter()
        .map(|j| super::JointLimits {
            position: (j.limits.0.is_finite() && j.limits.1.is_finite())
                .then_some((j.limits.0, j.limits.1)),
            velocity: finite(j.velocity_limit),
            acceleration: None,
            effort: finite(j.limits.2),
        })
        .collect()
}

/// A model ready for identification: lowered, with its base regressor and parameters.
pub struct Setup {
    /// The model, its derivation and its functions.
    pub lowered: crate::program::Lowered,
    /// The base parameters as combinations of the standard ones.
    pub base: BaseParameters,
    /// The same for the numerics, with the model's own values as the prior.
    pub parameters: Parameters,
    /// The lowered base regressor.
    pub regressor: ProgramRegressor,
}

impl Setup {
    /// Lowers `model` and its identification functions.
    pub fn new(model: Model) -> Setup {
        let mut lowered = crate::program::Lowered::new(model);
        let id = lowered.identification();
        let parameters = parameters(&lowered.model, &id.parameters);
        let regressor = ProgramRegressor::new(
            id.base_regressor,
            lowered.model.dof(),
            id.parameters.kept.len(),
        );
        Setup {
            lowered,
            base: id.parameters,
            parameters,
            regressor,
        }
    }
}

/// `model` with the standard parameters `pi`: each moving link's mass, centre of mass and
/// inertia and each joint's friction, Coulomb friction and armature (the model the next
/// design uses, as the file [`super::rewrite`] writes would load). A model with mimic joints
/// takes its independent joints' values (its mimic joints' own are in the file written).
pub fn apply(model: &Model, pi: &[f64]) -> Model {
    let (links, joints) = values(model, pi, "");
    let mut m = model.clone();
    for (l, j) in links.iter().zip(&joints) {
        let Some(link) = m.links.iter_mut().find(|x| x.name == l.name) else {
            continue;
        };
        let [xx, yy, zz, xy, xz, yz] = l.inertia;
        link.mass = l.mass;
        link.com = l.com;
        link.inertia = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]];
        if let Some(joint) = m.joints.iter_mut().find(|x| x.name == j.name) {
            joint.friction = j.friction;
            joint.coulomb = j.coulomb;
            joint.armature = j.armature;
        }
    }
    m
}
