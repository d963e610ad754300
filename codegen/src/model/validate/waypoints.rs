//! Rules of the waypoints: their number within armgen's limit, unique names, finite positions.

use super::checker::Checker;
use crate::model::schema::Waypoint;
use crate::model::{MAX_MAGNITUDE, MAX_WAYPOINTS};

/// At most [`MAX_WAYPOINTS`] waypoints.
pub(super) fn check_count(c: &mut Checker, waypoints: &[Waypoint]) {
    c.count_within("waypoints", waypoints.len(), MAX_WAYPOINTS, "waypoints", "");
}

/// Unique names and finite, bounded positions.
pub(super) fn check(c: &mut Checker, waypoints: &[Waypoint]) {
    let _ = c.names(
        "waypoints",
        "waypoint",
        waypoints.iter().map(|w| w.name.as_str()),
    );
    for (i, w) in waypoints.iter().enumerate() {
        c.within(
            &format!("waypoints[{i}].xyz"),
            &format!("waypoint `{}`", w.name),
            &w.xyz,
            MAX_MAGNITUDE,
        );
    }
}
