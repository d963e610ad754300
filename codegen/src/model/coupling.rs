//! Mimic joints: coupled coordinates q_m = multiplier · q_leader + offset, not degrees of
//! freedom. A model with mimic joints has two numberings of its joints: the independent ones
//! (`Model::joints`, the order of q) and the full one, where the mimic joints count on past
//! them (`Model::mimics`). The full coordinates are an affine function of q,
//! q_full = G q + b with the constant Jacobian G ([`Model::coupling_jacobian`]), and the
//! dynamics of the model are those of the full tree projected by G (mechanics does that).

use super::{JointSpec, Model};

/// How a mimic joint follows an independent joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// The index (in `Model::joints`) of the joint it follows.
    pub leader: usize,
    /// q_m = multiplier · q_leader + offset.
    pub multiplier: f64,
    /// The offset (rad or m).
    pub offset: f64,
}

impl Model {
    /// Joint `j` in the full numbering: an independent joint below `dof()`, a mimic joint
    /// from there on.
    pub fn full_joint(&self, j: usize) -> &JointSpec {
        let n = self.joints.len();
        if j < n {
            &self.joints[j]
        } else {
            &self.mimics[j - n]
        }
    }

    /// Every joint, independent ones first, then the mimic joints.
    pub fn full_joints(&self) -> impl Iterator<Item = &JointSpec> {
        self.joints.iter().chain(&self.mimics)
    }

    /// The model with its mimic joints made independent joints (numbered as in
    /// [`Model::full_joint`]): the tree whose dynamics the coupled model projects. The model
    /// itself when it has no mimic joints.
    pub fn with_mimics_as_joints(&self) -> Model {
        let mut full = self.clone();
        full.joints.extend(self.mimics.iter().cloned().map(|mut j| {
            j.mimic = None;
            j
        }));
        full.mimics.clear();
        // Controller sizes follow the independent joints; the full tree is only derived.
        full.controller = None;
        full
    }

    /// G, the constant Jacobian ∂q_full/∂q (`[full joint][joint]`).
    pub fn coupling_jacobian(&self) -> Vec<Vec<f64>> {
        let n = self.dof();
        self.full_joints()
            .enumerate()
            .map(|(i, j)| {
                let mut row = vec![0.0; n];
                match j.mimic {
                    Some(c) => row[c.leader] = c.multiplier,
                    None => row[i] = 1.0,
                }
                row
            })
            .collect()
    }

    /// q_full = G q + b.
    pub fn full_positions(&self, q: &[f64]) -> Vec<f64> {
        let mut out = q.to_vec();
        out.extend(
            self.mimics
                .iter()
                .filter_map(|m| m.mimic)
                .map(|c| c.multiplier * q[c.leader] + c.offset),
        );
        out
    }

    /// Gᵀ A G for an N_full × N_full matrix `a`.
    pub fn project_matrix(&self, a: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let g = self.coupling_jacobian();
        let n = self.dof();
        let mut out = vec![vec![0.0; n]; n];
        for (r, row) in a.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                for i in 0..n {
                    if g[r][i] == 0.0 {
                        continue;
                    }
                    for k in 0..n {
                        out[i][k] += g[r][i] * v * g[c][k];
                    }
                }
            }
        }
        out
    }
}
