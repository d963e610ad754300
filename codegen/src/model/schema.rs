//! The RON schema of a model file, as serde types. Only shape lives here; every semantic rule
//! is in `validate`.

use serde::Deserialize;

/// A whole model file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// A C identifier: prefixes emitted C functions and names generated modules.
    pub name: String,
    /// Free text shown in reports.
    #[serde(default)]
    pub description: String,
    /// Gravity acceleration in the base frame (m/s²), e.g. `(0.0, 0.0, -9.81)`.
    pub gravity: [f64; 3],
    /// Rigid bodies. Exactly one (the base) is not the child of any joint.
    pub links: Vec<Link>,
    /// One degree of freedom each, in the order of the joint vector q, except mimic joints
    /// (`mimic`), which are coupled coordinates.
    pub joints: Vec<Joint>,
    /// The point whose position forward kinematics reports.
    pub end_effector: EndEffector,
    /// Operating point, LQR weights and controller form.
    #[serde(default)]
    pub controller: Option<Controller>,
    /// The closed-form inverse kinematics the model declares.
    #[serde(default)]
    pub ik: Option<InverseKinematics>,
    /// Cartesian targets (m) for the waypoint experiment.
    #[serde(default)]
    pub waypoints: Vec<Waypoint>,
    /// How the equations of motion are derived (default `Auto`: the cheaper form per
    /// function).
    #[serde(default)]
    pub derivation: Derivation,
}

/// A model file that names a URDF file and the part of it to import instead of listing links
/// and joints: `(urdf: "robots/talos.urdf", root: "torso_2_link", tip: "arm_left_7_link",
/// lock: {"arm_left_1_joint": 0.3}, controller: (…))`. The path is relative to the model
/// file; the import is that of `armgen import` with the same options, and the sections after
/// the selection are those of a [`ModelFile`].
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfModelFile {
    /// The URDF file, relative to this file.
    pub urdf: String,
    /// The model name (default: the robot's name in lower-case snake case).
    #[serde(default)]
    pub name: Option<String>,
    /// The link that becomes the fixed base (default: the tree's root).
    #[serde(default)]
    pub root: Option<String>,
    /// The end of the kept chain (default: every joint below the root is kept).
    #[serde(default)]
    pub tip: Option<String>,
    /// Joints held at a value (rad or m), merged like fixed joints.
    #[serde(default)]
    pub lock: std::collections::BTreeMap<String, f64>,
    /// The link of the end effector (default: the tip, else the deepest link).
    #[serde(default)]
    pub tool: Option<String>,
    /// How the URDF's mimic joints are modelled: `Couple` (default) or `Lock`, as
    /// `armgen import --mimic`.
    #[serde(default)]
    pub mimic: super::urdf::MimicMode,
    /// As in [`ModelFile`].
    #[serde(default)]
    pub controller: Option<Controller>,
    /// As in [`ModelFile`].
    #[serde(default)]
    pub ik: Option<InverseKinematics>,
    /// As in [`ModelFile`].
    #[serde(default)]
    pub waypoints: Vec<Waypoint>,
    /// As in [`ModelFile`].
    #[serde(default)]
    pub derivation: Derivation,
}

/// Which derivation armgen emits.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum Derivation {
    /// Both forms where the Lagrangian one stays within its budget; per function the one
    /// with the lower cost.
    #[default]
    Auto,
    /// The expanded Lagrangian form only (falls back to the recursive form, with a note in
    /// `armgen stats`, when the expansion exceeds its budget).
    Lagrangian,
    /// The recursive Newton–Euler / composite-rigid-body form only.
    Recursive,
}

/// A rigid body. A link without mass and inertia is a frame only.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// Unique name.
    pub name: String,
    /// Mass (kg), ≥ 0.
    #[serde(default)]
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    #[serde(default)]
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, in link-frame axes (kg·m²); none = point mass.
    #[serde(default)]
    pub inertia: Option<Inertia>,
}

/// The six independent entries of a symmetric inertia tensor.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inertia {
    /// I_xx (kg·m²).
    pub ixx: f64,
    /// I_yy (kg·m²).
    pub iyy: f64,
    /// I_zz (kg·m²).
    pub izz: f64,
    /// I_xy (kg·m²).
    #[serde(default)]
    pub ixy: f64,
    /// I_xz (kg·m²).
    #[serde(default)]
    pub ixz: f64,
    /// I_yz (kg·m²).
    #[serde(default)]
    pub iyz: f64,
}

/// Revolute (angle in rad) or prismatic (displacement in m).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis.
    #[default]
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// The units of the joint's position and of its effort: ("rad", "N·m") or ("m", "N").
    pub fn units(self) -> (&'static str, &'static str) {
        match self {
            JointKind::Revolute => ("rad", "N·m"),
            JointKind::Prismatic => ("m", "N"),
        }
    }
}

/// A joint frame placed in the parent link frame, URDF style: translate by `xyz`, rotate by
/// roll-pitch-yaw (`R = Rz(yaw)·Ry(pitch)·Rx(roll)`), then move about/along `axis`.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// Translation (m).
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad).
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// Joint limits (informational for the simulation and the report). An absent entry is
/// unlimited (±∞).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Lower position limit (rad or m).
    #[serde(default = "neg_infinity")]
    pub lower: f64,
    /// Upper position limit (rad or m).
    #[serde(default = "infinity")]
    pub upper: f64,
    /// Largest effort magnitude (N·m or N).
    #[serde(default = "infinity")]
    pub effort: f64,
    /// Largest speed magnitude (rad/s or m/s); informational, kept from URDF `<limit velocity>`.
    #[serde(default = "infinity")]
    pub velocity: f64,
}

fn infinity() -> f64 {
    f64::INFINITY
}
fn neg_infinity() -> f64 {
    f64::NEG_INFINITY
}

/// One degree of freedom.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// Unique name.
    pub name: String,
    /// Revolute (default) or prismatic.
    #[serde(default)]
    pub kind: JointKind,
    /// The link the joint is mounted on.
    pub parent: String,
    /// The link the joint moves.
    pub child: String,
    /// Placement of the joint frame in the parent frame.
    #[serde(default)]
    pub origin: Origin,
    /// Axis in the joint frame; normalised on load, must not be zero.
    pub axis: [f64; 3],
    /// Viscous friction coefficient (N·m·s/rad or N·s/m), ≥ 0.
    #[serde(default)]
    pub friction: f64,
    /// Coulomb friction magnitude (N·m or N), ≥ 0: the force f·sign(q̇) opposing motion (see
    /// `Dynamics::coulomb` for the model the simulation uses).
    #[serde(default)]
    pub coulomb: f64,
    /// Rotor inertia reflected to the joint (kg·m² or kg), ≥ 0; added to M's diagonal.
    #[serde(default)]
    pub armature: f64,
    /// Position and effort limits.
    #[serde(default)]
    pub limits: Option<Limits>,
    /// A coupled coordinate instead of a degree of freedom: this joint's position is
    /// `multiplier · q_leader + offset` (URDF `<mimic>`).
    #[serde(default)]
    pub mimic: Option<Mimic>,
}

/// The coupling of a mimic joint to the joint it follows.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Mimic {
    /// The name of the joint it follows (an independent joint, not another mimic joint).
    pub joint: String,
    /// q = multiplier · q_leader + offset (default 1).
    #[serde(default = "one")]
    pub multiplier: f64,
    /// … + offset (rad or m; default 0).
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

/// The tool point: a point fixed in a link.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffector {
    /// The link that carries it.
    pub link: String,
    /// Its position in that link's frame (m).
    #[serde(default)]
    pub point: [f64; 3],
}

/// How the controller cancels gravity (see DESIGN.md).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum ControllerForm {
    /// u = G(q_ref) − K(x − x_ref), K designed on the linearisation with the gravity gradient.
    #[default]
    Feedforward,
    /// u = G(q) − K(x − x_ref), K designed on the gravity-compensated plant.
    GravityCompensation,
}

/// A weight matrix: diagonal entries or a full (symmetric) matrix.
#[derive(Clone, Debug, Deserialize)]
pub enum Weight {
    /// The diagonal.
    Diagonal(Vec<f64>),
    /// Every entry, row by row.
    Full(Vec<Vec<f64>>),
}

/// One named LQR weight set. Every field is required; they are optional here only so that
/// validation can list every missing one at once (with its meaning and an example) instead
/// of the parser stopping at the first.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightSet {
    /// Unique name, used by `--weights`.
    #[serde(default)]
    pub name: Option<String>,
    /// State weight (2N × 2N), positive semi-definite.
    #[serde(default)]
    pub q: Option<Weight>,
    /// Input weight (N × N), positive definite.
    #[serde(default)]
    pub r: Option<Weight>,
}

/// The operating point the controller is designed at.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Joint positions q* (rad or m); q̇* = 0. Required (optional for the parser only, as in
    /// [`Controller`]).
    #[serde(default)]
    pub q: Option<Vec<f64>>,
}

/// The controller section. `operating_point`, `default_weights` and `weights` are required;
/// they are `Option`s so that the parser accepts a section without them and validation lists
/// every missing field in one message (the validated form is
/// [`ControllerSpec`](super::ControllerSpec)).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// x* = (q*, 0).
    #[serde(default)]
    pub operating_point: Option<OperatingPoint>,
    /// Feedforward (default) or gravity compensation.
    #[serde(default)]
    pub form: ControllerForm,
    /// Control period (s) of the discrete controller, > 0.
    #[serde(default = "default_sample_period")]
    pub sample_period: f64,
    /// The weight set used when none is named.
    #[serde(default)]
    pub default_weights: Option<String>,
    /// Named weight sets (at least one).
    #[serde(default)]
    pub weights: Option<Vec<WeightSet>>,
    /// The weight set of the waypoint experiment (default: `default_weights`).
    #[serde(default)]
    pub waypoint_weights: Option<String>,
    /// A gain printed in a source, kept for comparison (N × 2N).
    #[serde(default)]
    pub reference_gain: Option<Vec<Vec<f64>>>,
}

fn default_sample_period() -> f64 {
    0.01
}

/// Which elbow solution closed-form IK returns.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
pub enum ElbowBranch {
    /// θ3 ∈ (0, π): the branch of the paper's eqs. 7–10 (θ2 = a − b, θ3 = π − c).
    Positive,
    /// θ3 ∈ (−π, 0): the mirror solution (θ2 = a + b).
    Negative,
}

/// The closed-form IK a model declares.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InverseKinematics {
    /// The solver family; only the yaw–pitch–pitch arm for now.
    pub kind: IkKind,
    /// The elbow solution.
    pub branch: ElbowBranch,
}

/// Closed-form IK families.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
pub enum IkKind {
    /// Yaw about the base z axis, then two parallel pitch joints (3 DOF).
    YawPitchPitch,
}

/// A named Cartesian target.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Label shown in tables.
    pub name: String,
    /// Target end-effector position (m).
    pub xyz: [f64; 3],
}
