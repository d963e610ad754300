//! Why no joint solution was found, in words that name the target, the distances and the
//! joints.

use std::fmt;

/// A joint of a solution outside its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitViolation {
    /// The joint's name.
    pub joint: String,
    /// Its value in the solution (rad or m).
    pub value: f64,
    /// Its lower limit.
    pub lower: f64,
    /// Its upper limit.
    pub upper: f64,
}

impl fmt::Display for LimitViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "joint `{}` at {} outside [{}, {}]",
            self.joint,
            metres(self.value),
            metres(self.lower),
            metres(self.upper)
        )
    }
}

/// Why no joint solution was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The closed form rejected the target; the message names the distance and the reach.
    #[error(
        "unreachable target ({x:?}, {y:?}, {z:?}) m: it is {} m from the shoulder, {reason}",
        metres(*distance)
    )]
    Unreachable {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// Target z.
        z: f64,
        /// Distance from the shoulder (m).
        distance: f64,
        /// What is violated.
        reason: String,
    },
    /// The target is farther from the base than the arm's length: no search is made.
    #[error(
        "the target ({x:?}, {y:?}, {z:?}) m is outside the workspace: it is {} m from the base, and the arm reaches at most {} m from it",
        metres(*distance),
        metres(*reach)
    )]
    OutsideWorkspace {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// Target z.
        z: f64,
        /// Distance from the base (m).
        distance: f64,
        /// The sum of the lengths from the base to the tool (m).
        reach: f64,
    },
    /// No seed reached the target, within the limits or without them.
    #[error(
        "no joint solution found for the target ({x:?}, {y:?}, {z:?}) m{}: from {seeds} seeds (within the joint limits and without them) the tool came no closer than {error:.3e} m{} ({iterations} iterations in all){}",
        if *oriented { " with its orientation" } else { "" },
        orientation_error.map_or_else(String::new, |r| format!(" and {r:.3e} rad")),
        reach.map_or_else(String::new, |r| format!("; the arm reaches at most {} m from its base, the target is {} m away", metres(r), metres(x.hypot(*y).hypot(*z))))
    )]
    NoConvergence {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// Target z.
        z: f64,
        /// Whether an orientation was asked for too.
        oriented: bool,
        /// The smallest remaining distance from the tool to the target (m).
        error: f64,
        /// The orientation error there (rad), with an orientation target.
        orientation_error: Option<f64>,
        /// The iterations made over all seeds.
        iterations: usize,
        /// The seeds tried.
        seeds: usize,
        /// An upper bound of the distance from the base the tool can reach (the sum of the
        /// lengths along the chain to it), when every joint on the way is revolute.
        reach: Option<f64>,
    },
    /// The target is reached only with joints outside their limits.
    #[error(
        "no joint solution within the joint limits found for the target ({x:?}, {y:?}, {z:?}) m{} from {seeds} seeds; the target is reachable outside them, at q = {q:?} with {}",
        if *oriented { " with its orientation" } else { "" },
        violations.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
    )]
    OutsideLimits {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// Target z.
        z: f64,
        /// Whether an orientation was asked for too.
        oriented: bool,
        /// A solution that ignores the limits (rad or m).
        q: Vec<f64>,
        /// Its joints outside their limits.
        violations: Vec<LimitViolation>,
        /// The seeds tried within the limits.
        seeds: usize,
    },
    /// The target itself is not usable: not finite, a matrix that is not a rotation, or an
    /// orientation for an arm with fewer than six joints.
    #[error("{0}")]
    InvalidTarget(String),
}

/// A distance for a message: four decimals, or the shortest exact form when it is huge or tiny
/// (never 300 digits).
pub(super) fn metres(v: f64) -> String {
    if v.is_finite() && (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:?}")
    }
}
