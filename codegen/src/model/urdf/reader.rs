//! Reading the attributes and child elements of URDF elements: required attributes, single
//! children, lists of finite numbers, origins. Each problem is reported at its place in the
//! text (the element, or the offending number itself) and reading carries on, so that one run
//! reports everything wrong with a file.

use roxmltree::{Document, Node};

use super::{position, xacro_message, Position};
use crate::model::UrdfProblem;

/// Collects located problems while reading elements.
pub(super) struct Reader<'d, 't> {
    doc: &'d Document<'t>,
    /// Every problem reported so far, in the order found.
    pub(super) problems: Vec<UrdfProblem>,
    /// Every warning (a problem that leaves the model usable as written), in the order found.
    pub(super) warnings: Vec<UrdfProblem>,
}

impl<'d, 't> Reader<'d, 't> {
    /// A reader of `doc` that has found no problem yet.
    pub(super) fn new(doc: &'d Document<'t>) -> Self {
        Reader {
            doc,
            problems: Vec::new(),
            warnings: Vec::new(),
        }
    }

    /// Warns with `message` at byte `offset` of the text.
    pub(super) fn warn(&mut self, offset: usize, message: impl Into<String>) {
        let warning = position(self.doc, offset).warning(message.into());
        self.warnings.push(warning);
    }

    /// Reports `message` at byte `offset` of the text.
    pub(super) fn report(&mut self, offset: usize, message: impl Into<String>) {
        let problem = position(self.doc, offset).problem(message.into());
        self.problems.push(problem);
    }

    /// The place of byte `offset` of the text.
    pub(super) fn at(&self, offset: usize) -> Position {
        position(self.doc, offset)
    }

    /// A required attribute; reports its absence at the element, and a xacro expression in it.
    pub(super) fn required<'a>(
        &mut self,
        node: Node<'a, 't>,
        attribute: &str,
        what: &str,
    ) -> Option<&'a str> {
        let value = node.attribute(attribute);
        if let Some(attr) = node.attribute_node(attribute) {
            if is_xacro_expression(attr.value()) {
                self.report_xacro_expression(attr);
                return None;
            }
        }
        if value.is_none() {
            self.report(
                node.range().start,
                format!(
                    "{what}: `<{}>` has no `{attribute}` attribute; add it",
                    tag(node)
                ),
            );
        }
        value
    }

    /// The child element `name`, reporting its absence at `node` when `required`.
    pub(super) fn child<'a>(
        &mut self,
        node: Node<'a, 't>,
        name: &str,
        what: &str,
        required: bool,
    ) -> Option<Node<'a, 't>> {
        let mut found = node
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == name);
        let first = found.next();
        if let Some(second) = found.next() {
            self.report(
                second.range().start,
                format!(
                    "{what}: `<{}>` has a second `<{name}>`; keep one",
                    tag(node)
                ),
            );
        }
        if first.is_none() && required {
            self.report(
                node.range().start,
                format!(
                    "{what}: `<{}>` has no `<{name}>` element; add it",
                    tag(node)
                ),
            );
        }
        first
    }

    /// A whitespace-separated list of `n` finite numbers in `attribute`, or `default` when the
    /// attribute is absent; problems are reported at the offending number.
    pub(super) fn numbers<const N: usize>(
        &mut self,
        node: Node<'_, 't>,
        attribute: &str,
        what: &str,
        default: Option<[f64; N]>,
    ) -> Option<[f64; N]> {
        let Some(attr) = node.attribute_node(attribute) else {
            if default.is_none() {
                self.required(node, attribute, what);
            }
            return default;
        };
        let range = attr.range_value();
        let raw = &self.doc.input_text()[range.clone()];
        let value = attr.value();
        let described = format!("{what}: `{attribute}` of `<{}>`", tag(node));
        if is_xacro_expression(value) {
            self.report_xacro_expression(attr);
            return None;
        }
        // Offsets of the tokens in the raw text, for the caret; an entity reference in the
        // value moves them, so then every problem points at the start of the value.
        let offsets: Vec<usize> = if raw == value {
            token_offsets(raw)
                .into_iter()
                .map(|o| range.start + o)
                .collect()
        } else {
            vec![range.start; value.split_whitespace().count()]
        };
        let tokens: Vec<&str> = value.split_whitespace().collect();
        if tokens.len() != N {
            let expected = if N == 1 {
                "a number".to_string()
            } else {
                format!("{N} numbers separated by spaces")
            };
            self.report(
                range.start,
                format!("{described} must be {expected}, got `{value}`"),
            );
            return None;
        }
        let mut out = [0.0; N];
        let mut ok = true;
        for (k, token) in tokens.iter().enumerate() {
            match token.parse::<f64>() {
                Ok(v) if v.is_finite() => out[k] = v,
                Ok(_) => {
                    self.report(
                        offsets[k],
                        format!("{described} must be finite, got `{token}`"),
                    );
                    ok = false;
                }
                Err(_) => {
                    self.report(
                        offsets[k],
                        format!("{described} must be a number, got `{token}`"),
                    );
                    ok = false;
                }
            }
        }
        ok.then_some(out)
    }

    /// A single finite number (see [`Reader::numbers`]).
    pub(super) fn number(
        &mut self,
        node: Node<'_, 't>,
        attribute: &str,
        what: &str,
        default: Option<f64>,
    ) -> Option<f64> {
        self.numbers::<1>(node, attribute, what, default.map(|d| [d]))
            .map(|[v]| v)
    }

    /// `xyz` and `rpy` of an optional `<origin>` child (zero when absent).
    pub(super) fn origin(&mut self, node: Node<'_, 't>, what: &str) -> ([f64; 3], [f64; 3]) {
        match self.child(node, "origin", what, false) {
            None => ([0.0; 3], [0.0; 3]),
            Some(origin) => (
                self.numbers(origin, "xyz", what, Some([0.0; 3]))
                    .unwrap_or_default(),
                self.numbers(origin, "rpy", what, Some([0.0; 3]))
                    .unwrap_or_default(),
            ),
        }
    }
}

impl Reader<'_, '_> {
    /// Reports the xacro expression in `attr`'s value, at the value.
    pub(super) fn report_xacro_expression(&mut self, attr: roxmltree::Attribute<'_, '_>) {
        self.report(
            attr.range_value().start,
            xacro_message(&format!("`{}` is a xacro expression", attr.value())),
        );
    }
}

/// A value xacro would expand: `${…}` (a property or an expression) or `$(…)` (a substitution
/// argument such as `$(arg prefix)` or `$(find pkg)`).
pub(super) fn is_xacro_expression(value: &str) -> bool {
    value.contains("${") || value.contains("$(")
}

/// Byte offsets of the whitespace-separated tokens of `s`.
fn token_offsets(s: &str) -> Vec<usize> {
    let mut out = Vec::new();
    let mut previous_blank = true;
    for (i, c) in s.char_indices() {
        let blank = c.is_whitespace();
        if !blank && previous_blank {
            out.push(i);
        }
        previous_blank = blank;
    }
    out
}

/// The element's tag as written (with its prefix, e.g. `xacro:macro`).
pub(super) fn tag(node: Node<'_, '_>) -> String {
    let text = node.document().input_text();
    let start = node.range().start + 1;
    text.get(start..)
        .map(|rest| {
            rest.chars()
                .take_while(|c| !c.is_whitespace() && *c != '>' && *c != '/')
                .collect()
        })
        .unwrap_or_else(|| node.tag_name().name().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_found_at_their_byte_offsets() {
        assert_eq!(token_offsets(" 1  2.5 x"), [1, 4, 8]);
    }
}
