//! Loading and validating model files: the only part of armgen that can fail on user input.
//!
//! [`Model::load`] reads a RON file, parses it ([`schema`]) and checks every semantic rule
//! ([`validate`]), collecting all problems before it returns. A file whose name ends in
//! `.urdf` is imported instead ([`urdf`]: fixed joints merged, unsupported features refused)
//! and then validated by the same rules. What is wrong but leaves the dynamics defined (an
//! inertia no rigid body has) is a located [`Warning`] in [`Model::warnings`], not an error. A [`Model`] that exists is valid: everything
//! downstream may rely on its invariants and never reports user errors. [`ron_writer`]
//! writes a [`schema::ModelFile`] back as RON (`armgen import`).

mod coupling;
mod diagnostics;
mod mass_check;
pub mod ron_writer;
pub(crate) mod rotation;
pub mod schema;
pub mod urdf;
mod validate;

use std::fmt;
use std::path::Path;

pub use coupling::Coupling;
pub use diagnostics::{ModelError, Problem, UrdfProblem, Warning, MAX_LISTED_PROBLEMS};

/// Rotation-matrix entries of joint origins (and of URDF inertial and fixed-joint origins)
/// that lie strictly within this distance of 0, 1 or −1 are replaced by it, so that a quarter
/// turn written with a few digits (`1.57079632679`, 4.9e-12 off π/2) gives exact zeros: no
/// dead terms in the derived expressions. 1e-9 rad is far below any mechanical tolerance and
/// far above the error of angles printed with 9 or more significant digits.
/// [`Model::snapped_rotations`] lists the entries of a model this changes.
pub const ROTATION_SNAP: f64 = 1e-9;

/// The largest magnitude of a model constant in SI units (m, kg, kg·m², m/s², N·m·s/rad,
/// N·m, rad): far beyond any robot arm, and small enough that the derived constants (products
/// of a few of them) stay finite in `f32`.
pub const MAX_MAGNITUDE: f64 = 1e6;

/// How far a principal moment may be negative before an inertia tensor is refused, whatever
/// its size (kg·m²): 1e-7 is a gram at a centimetre, far below any link that matters to the
/// dynamics of an arm, and above the defects vendor files carry on sensor and antenna links
/// (Tiago's −3.5e-8). The tolerance is the larger of this and [`INERTIA_RELATIVE`] of the
/// largest principal moment.
pub const INERTIA_FLOOR: f64 = 1e-7;

/// The tolerance of the inertia rules relative to the tensor's largest principal moment:
/// a smallest moment down to −1e-9 of the largest is rounding (nothing is said), as is a
/// triangle inequality short by that much.
pub const INERTIA_RELATIVE: f64 = 1e-9;

/// The largest magnitude of an entry of a controller weight matrix Q or R.
pub const MAX_WEIGHT: f64 = 1e9;

/// The longest control period (s).
pub const MAX_SAMPLE_PERIOD: f64 = 10.0;

/// The most joints a model may have. Generation grows with the cube of the joint count (the
/// linearisation's M⁻¹ products): a 48-joint spatial chain takes about 3.5 s and 0.6 GB.
pub const MAX_JOINTS: usize = 48;

/// A pivot of the LDLᵀ factorisation of M below this fraction of the joint's inertia at the
/// zero configuration means M is singular there (for the paper's point-mass arm pointing
/// straight up, M11 is 1e-35 against 1e-2 at q = 0). Validation refuses a joint whose pivot is
/// this small at every configuration it tries (`mass_check`); the emitted forward dynamics
/// guards each pivot with it (`program`).
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-10;

/// The most waypoints a model may list.
pub const MAX_WAYPOINTS: usize = 1000;

/// The most controller weight sets a model may list.
pub const MAX_WEIGHT_SETS: usize = 100;

/// Changes smaller than this are rounding of an angle that is already the nearest `f64` to a
/// multiple of π/2 (cos(π/2) = 6.1e-17 in floating point), not an approximation in the file:
/// [`Model::snapped_rotations`] does not list them.
const ROUNDING: f64 = 1e-15;

/// The joint-origin rotation entries of one joint that [`ROTATION_SNAP`] changed by more than
/// rounding (see [`Model::snapped_rotations`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SnappedRotation {
    /// The joint's index.
    pub joint: usize,
    /// The joint's name.
    pub name: String,
    /// How many of the nine entries were snapped.
    pub entries: usize,
    /// The largest |snapped − computed| among them.
    pub largest_change: f64,
}

/// `note: joint `x`: 2 rotation entries within 1e-9 of 0/±1 snapped (largest change 4.9e-12)`.
impl fmt::Display for SnappedRotation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "note: joint `{}`: {} rotation {} within {ROTATION_SNAP:e} of 0/±1 snapped (largest change {:.1e})",
            self.name,
            self.entries,
            if self.entries == 1 { "entry" } else { "entries" },
            self.largest_change
        )
    }
}
pub use schema::{
    Controller, ControllerForm, Derivation, ElbowBranch, IkKind, Inertia, InverseKinematics,
    JointKind, Waypoint,
};

/// A validated model.
///
/// Invariants: names are unique; the joints form a tree over the links with one root (the
/// base); every number is finite; axes are unit vectors; masses, friction and armature are
/// non-negative; no inertia tensor has a principal moment below −max(1e-9 · largest,
/// [`INERTIA_FLOOR`]) (one that is not positive semi-definite within that, or breaks the
/// triangle inequality, is in [`Model::warnings`]); controller weights have the right sizes, Q is PSD and R is PD.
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
    /// The independent joints, in file order (the order of q).
    pub joints: Vec<JointSpec>,
    /// The mimic joints (coupled coordinates, each with its [`JointSpec::mimic`]), in file
    /// order. Joint indices past `joints` count on into this list ([`Model::full_joint`]):
    /// [`LinkSpec::parent_joint`] uses that numbering.
    pub mimics: Vec<JointSpec>,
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
    /// Which derivation to emit.
    pub derivation: Derivation,
    /// What the file gets wrong without making the dynamics undefined, each located; the
    /// model uses the file as written. [`Model::deny_warnings`] refuses them (`--strict`).
    pub warnings: Vec<Warning>,
}

/// The comment lines just above each `(name: "…"` entry of the controller's `weights` list,
/// by name, joined with spaces (`//` removed).
fn weight_comments(text: &str) -> std::collections::BTreeMap<String, String> {
    let mut out = std::collections::BTreeMap::new();
    let Some(start) = text.find("controller:") else {
        return out;
    };
    // The line that opens the list (not `default_weights:` or `waypoint_weights:`).
    let mut offset = start;
    let mut list = None;
    for line in text[start..].split_inclusive('\n') {
        if line.trim_start().starts_with("weights:") {
            list = Some(offset + (line.len() - line.trim_start().len()));
            break;
        }
        offset += line.len();
    }
    let Some(list) = list else {
        return out;
    };
    // The comment above `weights:` speaks for the sets without their own.
    let line_start = text[..list].rfind('\n').map_or(0, |k| k + 1);
    let above: Vec<&str> = text[..line_start]
        .lines()
        .rev()
        .map_while(|l| l.trim().strip_prefix("//").map(str::trim))
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    let header = above.join(" ");
    let mut comment: Vec<&str> = Vec::new();
    let mut depth = 0i32;
    let mut opened = false;
    for line in text[list..].lines() {
        let t = line.trim();
        if let Some(c) = t.strip_prefix("//") {
            comment.push(c.trim());
            continue;
        }
        if let Some(rest) = t.strip_prefix("(name:") {
            let name = rest.trim_start().trim_start_matches('"');
            if let Some(end) = name.find('"') {
                let own = comment.join(" ");
                out.insert(
                    name[..end].to_string(),
                    if own.is_empty() { header.clone() } else { own },
                );
            }
        }
        comment.clear();
        // The list ends where its brackets close (strings and comments hold none here that
        // matter: names are identifiers-like and comments were skipped above).
        let code = t.split("//").next().unwrap_or("");
        for ch in code.chars() {
            match ch {
                '[' => {
                    depth += 1;
                    opened = true;
                }
                ']' => depth -= 1,
                _ => {}
            }
        }
        if opened && depth <= 0 {
            break;
        }
    }
    out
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
    /// The joint whose child this link is; `None` for the base. An index past
    /// `Model::joints` is a mimic joint ([`Model::full_joint`]).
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
    /// Coulomb friction magnitude (N·m or N).
    pub coulomb: f64,
    /// Armature (kg·m² or kg).
    pub armature: f64,
    /// Lower and upper position limits and effort limit (infinite when absent).
    pub limits: (f64, f64, f64),
    /// Speed limit (rad/s or m/s), informational; infinite when absent.
    pub velocity_limit: f64,
    /// Its position in the file's `joints` list (the field paths of messages).
    pub file_index: usize,
    /// For a mimic joint: its coupling to an independent joint.
    pub mimic: Option<Coupling>,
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
    /// Index into `weights` of the waypoint experiment's set.
    pub waypoint_weights: usize,
    /// Named weight sets with full matrices: (name, Q 2N×2N, R N×N).
    pub weights: Vec<NamedWeights>,
    /// A gain printed in a source, for comparison.
    pub reference_gain: Option<Vec<Vec<f64>>>,
}

impl ControllerSpec {
    /// The index of the weight set `name` in `weights`; the error names the sets there are.
    pub fn weight_index(&self, name: &str) -> Result<usize, String> {
        self.weights
            .iter()
            .position(|w| w.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.weights.iter().map(|w| w.name.as_str()).collect();
                format!(
                    "weight set `{name}` is not defined (weight sets are: {})",
                    names.join(", ")
                )
            })
    }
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
    /// Where the set comes from, in the model file's words: the comment lines just above it
    /// in the `weights` list (empty when there are none).
    pub source: String,
}

/// The geometry of a yaw–pitch–pitch arm, read off its joints (see
/// [`Model::yaw_pitch_pitch`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YawPitchPitch {
    /// Height of the shoulder axis above the base origin (m).
    pub shoulder_height: f64,
    /// Shoulder-to-elbow length (m).
    pub upper_arm: f64,
    /// Elbow-to-tool length (m).
    pub forearm: f64,
    /// +1 when q1 > 0 turns counter-clockwise seen from above (yaw axis +z), −1 for −z.
    pub yaw_sign: f64,
    /// +1 when q2, q3 > 0 raise the arm (pitch axes −y), −1 for +y.
    pub pitch_sign: f64,
    /// The elbow solution the model selects.
    pub branch: ElbowBranch,
}

impl YawPitchPitch {
    /// The largest distance from the shoulder the tool reaches (m).
    pub fn reach(&self) -> f64 {
        self.upper_arm + self.forearm
    }
    /// The smallest distance from the shoulder the tool reaches (m).
    pub fn inner_reach(&self) -> f64 {
        (self.upper_arm - self.forearm).abs()
    }
}

impl Model {
    /// Each joint's effort limit (N·m or N), or `default` for a joint without one.
    pub fn effort_limits_or(&self, default: f64) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| {
                if j.limits.2.is_finite() {
                    j.limits.2
                } else {
                    default
                }
            })
            .collect()
    }

    /// Whether any joint has a position or an effort limit.
    pub fn has_limits(&self) -> bool {
        self.joints
            .iter()
            .any(|j| j.limits.0.is_finite() || j.limits.1.is_finite() || j.limits.2.is_finite())
    }

    /// The controller section, or the error every controller experiment gives without one.
    pub fn controller_section(&self) -> Result<&ControllerSpec, String> {
        self.controller
            .as_ref()
            .ok_or_else(|| "the model has no controller section".to_string())
    }

    /// What to do about a missing controller section, for the message of a command that
    /// needs one: the `armgen import` command that scaffolds one for a URDF file, and the
    /// required fields, each with its meaning and an example sized to the model (one per line).
    pub fn no_controller_help(&self) -> String {
        let path = Path::new(&self.source);
        let is_urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        let import = if is_urdf {
            let stem = path
                .file_stem()
                .map_or_else(|| self.name.clone(), |s| s.to_string_lossy().into_owned());
            format!(
                "`armgen import {} --out {stem}.ron` writes a RON model with one scaffolded from the joint limits (operating point, Bryson weights, sample period, waypoints), or",
                self.source
            )
        } else {
            "for a URDF robot, `armgen import ROBOT.urdf --out ROBOT.ron` writes a RON model with one scaffolded from the joint limits, or".to_string()
        };
        format!(
            "{import} add `controller: (…)` with these fields:{}",
            validate::controller_fields::required(self.dof())
        )
    }

    /// The yaw–pitch–pitch geometry, when the joints have that structure: joint 1 about ±z at
    /// the base axis, joint 2 about ±y at (0, 0, h) above it, joint 3 about the same axis at
    /// (l2, 0, 0) along link 2, the tool at (l3, 0, 0) on link 3, no fixed rotations.
    pub fn yaw_pitch_pitch(&self) -> Result<YawPitchPitch, String> {
        if self.dof() != 3 || self.joints.iter().any(|j| j.kind != JointKind::Revolute) {
            return Err(format!(
                "it needs 3 revolute joints, the model has {} joints",
                self.dof()
            ));
        }
        let [j1, j2, j3] = [&self.joints[0], &self.joints[1], &self.joints[2]];
        let zero = |v: f64| v.abs() < 1e-12;
        if j2.parent != j1.child || j3.parent != j2.child || self.end_effector.0 != j3.child {
            return Err(
                "joints 1, 2, 3 and the end effector must form one chain in that order".into(),
            );
        }
        if self.joints.iter().any(|j| j.rpy.iter().any(|&a| !zero(a))) {
            return Err("joint origins must have no rotation (rpy = 0)".into());
        }
        let off = |v: f64| !zero(v);
        if off(j1.axis[0]) || off(j1.axis[1]) || off(j1.xyz[0]) || off(j1.xyz[1]) {
            return Err(format!(
                "joint `{}` must turn about the vertical z axis through the base origin",
                j1.name
            ));
        }
        if off(j2.axis[0]) || off(j2.axis[2]) || off(j2.xyz[0]) || off(j2.xyz[1]) {
            return Err(format!(
                "joint `{}` must turn about a horizontal y axis straight above joint `{}`",
                j2.name, j1.name
            ));
        }
        if j3.axis != j2.axis || off(j3.xyz[1]) || off(j3.xyz[2]) || j3.xyz[0] <= 0.0 {
            return Err(format!(
                "joint `{}` must turn about the same axis as `{}`, at (l2, 0, 0) with l2 > 0",
                j3.name, j2.name
            ));
        }
        let p = self.end_effector.1;
        if off(p[1]) || off(p[2]) || p[0] <= 0.0 {
            return Err(
                "the end effector must sit at (l3, 0, 0) on the last link with l3 > 0".into(),
            );
        }
        let branch = self
            .ik
            .as_ref()
            .map_or(ElbowBranch::Positive, |ik| ik.branch);
        Ok(YawPitchPitch {
            shoulder_height: j1.xyz[2] + j2.xyz[2],
            upper_arm: j3.xyz[0],
            forearm: p[0],
            yaw_sign: j1.axis[2].signum(),
            pitch_sign: -j2.axis[1].signum(),
            branch,
        })
    }

    /// Reads, parses and validates a model file. `path` is shown in messages as given.
    pub fn load(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ModelError::Io {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ModelError::not_utf8(&shown, e))?;
        Self::parse(&text, &shown)
    }

    /// Parses and validates model text; `source` names it in messages. A `source` ending in
    /// `.urdf` (any case) is read as URDF ([`urdf`], end effector by its default rule),
    /// anything else as RON.
    pub fn parse(text: &str, source: &str) -> Result<Model, ModelError> {
        // A byte-order mark some editors write is not part of the text.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let is_urdf = Path::new(source)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if is_urdf {
            return urdf::import(text, source, &urdf::ImportOptions::default())?.into_model();
        }
        let mut model = match urdf::load_reference(text, source) {
            Some(model) => model?,
            None => {
                let options = ron::Options::default()
                    .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
                let file: schema::ModelFile = options
                    .from_str(text)
                    .map_err(|e| ModelError::syntax(source, text, e))?;
                validate::validate(file, source)?
            }
        };
        if let Some(ctl) = &mut model.controller {
            let comments = weight_comments(text);
            for w in &mut ctl.weights {
                w.source = comments.get(&w.name).cloned().unwrap_or_default();
            }
        }
        Ok(model)
    }

    /// The model, or its warnings as the errors of a refused file (strict mode: `--strict`,
    /// `Build::strict`).
    pub fn deny_warnings(self) -> Result<Model, ModelError> {
        let Some(first) = self.warnings.first() else {
            return Ok(self);
        };
        let path = match first {
            Warning::Urdf { path, .. } | Warning::Field { path, .. } => path.clone(),
        };
        let mut located = Vec::new();
        let mut fields = Vec::new();
        for w in self.warnings {
            match w {
                Warning::Urdf { problem, .. } => located.push(problem.into_strict_error()),
                Warning::Field { problem, .. } => fields.push(Problem {
                    message: format!("{}{}", problem.message, diagnostics::REFUSED_IN_STRICT_MODE),
                    ..problem
                }),
            }
        }
        Err(if located.is_empty() {
            ModelError::Invalid {
                path,
                problems: fields,
            }
        } else {
            ModelError::Urdf {
                path,
                problems: located,
            }
        })
    }

    /// The joints whose origin rotation has entries that [`ROTATION_SNAP`] moved onto 0 or
    /// ±1 by more than floating-point rounding, in joint order: the file gives a quarter turn
    /// (or a half turn) to only a few digits, and the kinematics uses the exact one.
    pub fn snapped_rotations(&self) -> Vec<SnappedRotation> {
        let mut out = Vec::new();
        for (index, joint) in self.joints.iter().enumerate() {
            let computed = rotation::rpy_matrix_unsnapped(joint.rpy);
            let changes: Vec<f64> = computed
                .iter()
                .flatten()
                .map(|&v| (rotation::snap(v) - v).abs())
                .filter(|&d| d > ROUNDING)
                .collect();
            if !changes.is_empty() {
                out.push(SnappedRotation {
                    joint: index,
                    name: joint.name.clone(),
                    entries: changes.len(),
                    largest_change: changes.iter().copied().fold(0.0, f64::max),
                });
            }
        }
        out
    }

    /// Degrees of freedom (the number of joints).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints from the base to `link`, base first (mimic joints numbered past the
    /// independent ones, see [`Model::full_joint`]).
    pub fn chain_to(&self, link: usize) -> Vec<usize> {
        let mut chain = Vec::new();
        let mut l = link;
        while let Some(j) = self.links[l].parent_joint {
            chain.push(j);
            l = self.full_joint(j).parent;
        }
        chain.reverse();
        chain
    }
}
