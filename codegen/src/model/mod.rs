//! Loading and validating model files: the only part of armgen that can fail on user input.
//!
//! [`Model::load`] reads a RON file, parses it ([`schema`]) and checks every semantic rule
//! ([`validate`]), collecting all problems before it returns. A [`Model`] that exists is
//! valid: everything downstream may rely on its invariants and never reports user errors.

mod diagnostics;
pub mod schema;
mod validate;

use std::path::Path;

pub use diagnostics::{ModelError, Problem};
pub use schema::{
    Controller, ControllerForm, ElbowBranch, IkKind, Inertia, InverseKinematics, JointKind,
    Waypoint,
};

/// A validated model.
///
/// Invariants: names are unique; the joints form a tree over the links with one root (the
/// base); every number is finite; axes are unit vectors; masses, friction and armature are
/// non-negative; inertia tensors are positive semi-definite and satisfy the triangle
/// inequality; controller weights have the right sizes, Q is PSD and R is PD.
#[derive(Clone, Debug)]
pub struct Model {
    /// The model's name (a C identifier).
    pub name: String,
    /// Free text from the file.
    pub description: String,
    /// The path the model was loaded from, as given (used in `@generated` lines and errors).
    pub source: String,
    /// Gravity in the base frame (m/s²).
    pub gravity: [f64; 3],
    /// Links, in file order.
    pub links: Vec<LinkSpec>,
    /// Joints, in file order (the order of q).
    pub joints: Vec<JointSpec>,
    /// The index of the base link.
    pub root_link: usize,
    /// End effector: link index and point in that link (m).
    pub end_effector: (usize, [f64; 3]),
    /// The controller section, weights expanded to full matrices.
    pub controller: Option<ControllerSpec>,
    /// Closed-form IK declaration.
    pub ik: Option<InverseKinematics>,
    /// Waypoints for experiments.
    pub waypoints: Vec<Waypoint>,
}

/// A validated link.
#[derive(Clone, Debug)]
pub struct LinkSpec {
    /// Name.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia about the COM as a full symmetric 3×3 matrix (kg·m²); zero for a point mass.
    pub inertia: [[f64; 3]; 3],
    /// The joint whose child this link is; `None` for the base.
    pub parent_joint: Option<usize>,
}

/// A validated joint.
#[derive(Clone, Debug)]
pub struct JointSpec {
    /// Name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Translation of the joint frame in the parent frame (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw of the joint frame (rad).
    pub rpy: [f64; 3],
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// Viscous friction (N·m·s/rad or N·s/m).
    pub friction: f64,
    /// Armature (kg·m² or kg).
    pub armature: f64,
    /// Lower and upper position limits and effort limit (infinite when absent).
    pub limits: (f64, f64, f64),
}

/// A validated controller section.
#[derive(Clone, Debug)]
pub struct ControllerSpec {
    /// q* of the operating point (q̇* = 0).
    pub operating_q: Vec<f64>,
    /// Controller form.
    pub form: ControllerForm,
    /// Control period (s).
    pub sample_period: f64,
    /// Index into `weights` of the default set.
    pub default_weights: usize,
    /// Named weight sets with full matrices: (name, Q 2N×2N, R N×N).
    pub weights: Vec<NamedWeights>,
    /// A gain printed in a source, for comparison.
    pub reference_gain: Option<Vec<Vec<f64>>>,
}

/// One weight set, expanded.
#[derive(Clone, Debug)]
pub struct NamedWeights {
    /// Name.
    pub name: String,
    /// State weight, 2N × 2N.
    pub q: Vec<Vec<f64>>,
    /// Input weight, N × N.
    pub r: Vec<Vec<f64>>,
}

impl Model {
    /// Reads, parses and validates a model file. `path` is shown in messages as given.
    pub fn load(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &shown)
    }

    /// Parses and validates model text; `source` names it in messages.
    pub fn parse(text: &str, source: &str) -> Result<Model, ModelError> {
        let options = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let file: schema::ModelFile = options
            .from_str(text)
            .map_err(|e| ModelError::syntax(source, text, e))?;
        validate::validate(file, source)
    }

    /// Degrees of freedom (the number of joints).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints from the base to `link`, base first.
    pub fn chain_to(&self, link: usize) -> Vec<usize> {
        let mut chain = Vec::new();
        let mut l = link;
        while let Some(j) = self.links[l].parent_joint {
            chain.push(j);
            l = self.joints[j].parent;
        }
        chain.reverse();
        chain
    }
}
