//! The rule of the joint tree: exactly one root link (the base) and no cycle. Checked only
//! when every link name is unique and every joint names existing, distinct links; otherwise
//! it would repeat the same mistake.

use std::collections::BTreeMap;

use super::checker::Checker;
use crate::model::{JointSpec, LinkSpec};

/// Gives each link its parent joint (`child_of`: link → joint) and checks the tree; returns
/// the root link (0 when there is none).
pub(super) fn check(
    c: &mut Checker,
    links: &mut [LinkSpec],
    joints: &[JointSpec],
    child_of: &BTreeMap<usize, usize>,
    resolved: bool,
) -> usize {
    for (&link, &joint) in child_of {
        links[link].parent_joint = Some(joint);
    }
    let roots: Vec<usize> = (0..links.len())
        .filter(|l| !child_of.contains_key(l))
        .collect();
    let mut root_link = 0;
    if links.is_empty() {
        c.report("links", "a model needs at least one link (the base)");
    } else if !resolved {
        // Already reported: an unknown or repeated link name leaves links without a parent.
    } else if let Some((&base, others)) = roots.split_first() {
        root_link = base;
        for &r in others {
            c.report(
                format!("links[{r}]"),
                format!(
                    "link `{}` is not moved by any joint, so it is not connected to the base `{}`; add a joint with `child: \"{}\"`",
                    links[r].name, links[base].name, links[r].name
                ),
            );
        }
        if others.is_empty() {
            check_cycles(c, links, joints);
        }
    } else {
        c.report("joints", "every link is the child of a joint, so the joints form a cycle; one link must be the base");
    }
    root_link
}

/// With one root and every link resolved, walks up from each link; a walk longer than the
/// number of links has gone round a cycle.
fn check_cycles(c: &mut Checker, links: &[LinkSpec], joints: &[JointSpec]) {
    for start in 0..links.len() {
        let mut l = start;
        let mut steps = 0;
        while let Some(j) = links[l].parent_joint {
            l = joints[j].parent;
            steps += 1;
            if steps > links.len() {
                c.report(
                    "joints",
                    format!(
                        "the joints form a cycle through link `{}`; one link must be the base",
                        links[start].name
                    ),
                );
                return;
            }
        }
    }
}
