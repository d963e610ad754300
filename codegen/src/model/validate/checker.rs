//! The collection every rule group pushes its problems into, and the checks of single values
//! and name lists the groups share. A check reports and carries on, so that one run reports
//! everything wrong with a file.

use std::collections::BTreeMap;

use crate::model::{Problem, MAX_MAGNITUDE};

/// The problems found so far, in the order the rules found them.
#[derive(Default)]
pub(super) struct Checker {
    pub(super) problems: Vec<Problem>,
    /// Problems that leave the model usable (the model's warnings).
    pub(super) warnings: Vec<Problem>,
}

impl Checker {
    /// Adds a warning at `field`.
    pub(super) fn warn(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.warnings.push(Problem {
            field: field.into(),
            message: message.into(),
        });
    }

    /// Adds a problem at `field`.
    pub(super) fn report(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            field: field.into(),
            message: message.into(),
        });
    }

    /// Reports a list at `field` of more than `limit` items, `items` naming them in the
    /// plural; `why`, when not empty, follows the message (e.g. " (it grows with …)").
    pub(super) fn count_within(
        &mut self,
        field: &str,
        count: usize,
        limit: usize,
        items: &str,
        why: &str,
    ) {
        if count > limit {
            self.report(
                field,
                format!("{count} {items} is more than armgen's limit of {limit}{why}"),
            );
        }
    }

    /// Reports the first value that is NaN or infinite; `what` names the item, e.g.
    /// "link `bob`: centre of mass".
    pub(super) fn finite(&mut self, field: &str, what: &str, values: &[f64]) -> bool {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            self.report(field, format!("{what} must be finite, got {v:?}"));
            false
        } else {
            true
        }
    }

    /// [`Checker::finite`], and every magnitude at most `limit` (see [`MAX_MAGNITUDE`]).
    pub(super) fn within(&mut self, field: &str, what: &str, values: &[f64], limit: f64) -> bool {
        if !self.finite(field, what, values) {
            return false;
        }
        if let Some(v) = values.iter().find(|v| v.abs() > limit) {
            self.report(
                field,
                format!("{what} must be at most {limit:e} in magnitude (armgen's limit for model constants, in SI units), got {v:?}"),
            );
            return false;
        }
        true
    }

    /// A finite, non-negative value of at most [`MAX_MAGNITUDE`].
    pub(super) fn non_negative(&mut self, field: &str, what: &str, v: f64) {
        if !v.is_finite() {
            self.report(field, format!("{what} must be a finite number, got {v:?}"));
        } else if v < 0.0 {
            self.report(field, format!("{what} must be non-negative, got {v:?}"));
        } else {
            self.within(field, what, &[v], MAX_MAGNITUDE);
        }
    }

    /// Checks names are non-empty and unique; returns name → first index.
    pub(super) fn names<'a>(
        &mut self,
        list: &str,
        what: &str,
        names: impl Iterator<Item = &'a str>,
    ) -> BTreeMap<String, usize> {
        self.names_at(list, what, names.enumerate())
    }

    /// [`Checker::names`] of some entries of a list, each with its index (entries without a
    /// name are left out, reported elsewhere).
    pub(super) fn names_at<'a>(
        &mut self,
        list: &str,
        what: &str,
        names: impl Iterator<Item = (usize, &'a str)>,
    ) -> BTreeMap<String, usize> {
        let mut seen = BTreeMap::new();
        for (i, name) in names {
            if name.trim().is_empty() {
                self.report(
                    format!("{list}[{i}].name"),
                    format!("{what} name must not be empty"),
                );
            } else if let Some(&first) = seen.get(name) {
                self.report(
                    format!("{list}[{i}].name"),
                    format!(
                        "{what} `{name}` is defined twice (first at {list}[{first}]); rename one"
                    ),
                );
            } else {
                seen.insert(name.to_string(), i);
            }
        }
        seen
    }
}

/// One entry of a list, as the checks of its values name it: its field path (`joints[2]`)
/// and how messages call it ("joint `elbow`").
pub(super) struct Item {
    pub(super) at: String,
    named: String,
}

impl Item {
    /// Entry `index` of the model's list `list`, a `kind` named `name`.
    pub(super) fn new(list: &str, index: usize, kind: &str, name: &str) -> Self {
        Item {
            at: format!("{list}[{index}]"),
            named: format!("{kind} `{name}`"),
        }
    }

    /// [`Checker::finite`] of the entry's `field`, which messages call `what`.
    pub(super) fn finite(&self, c: &mut Checker, field: &str, what: &str, values: &[f64]) -> bool {
        c.finite(&self.field(field), &self.what(what), values)
    }

    /// [`Checker::within`] of the entry's `field`, which messages call `what`.
    pub(super) fn within(&self, c: &mut Checker, field: &str, what: &str, values: &[f64]) -> bool {
        c.within(&self.field(field), &self.what(what), values, MAX_MAGNITUDE)
    }

    /// [`Checker::non_negative`] of the entry's `field`, which messages call `what`.
    pub(super) fn non_negative(&self, c: &mut Checker, field: &str, what: &str, v: f64) {
        c.non_negative(&self.field(field), &self.what(what), v);
    }

    fn field(&self, field: &str) -> String {
        format!("{}.{field}", self.at)
    }

    fn what(&self, what: &str) -> String {
        format!("{}: {what}", self.named)
    }
}

/// The names in file order, for "(links are: …)"; long lists are cut and counted.
pub(super) fn listing(names: &BTreeMap<String, usize>) -> String {
    let mut by_index: Vec<(&usize, &String)> = names.iter().map(|(n, i)| (i, n)).collect();
    by_index.sort();
    /// More names than this are counted, not listed.
    const SHOWN: usize = 12;
    let shown: Vec<&str> = by_index
        .iter()
        .take(SHOWN)
        .map(|(_, n)| n.as_str())
        .collect();
    let mut out = shown.join(", ");
    if by_index.len() > SHOWN {
        out += &format!(" and {} more", by_index.len() - SHOWN);
    }
    out
}
