//! Identified parameters written back into a RON model file's text, everything else kept:
//! comments, layout, the controller section. Each link's `mass`, `com` and `inertia` and
//! each joint's `friction`, `coulomb` and `armature` is replaced (or added) in place, with a
//! block comment after it saying it was identified (and its σ where the caller knows one).
//!
//! The text is scanned, not parsed into a tree: only the `links` and `joints` lists of the
//! top-level tuple are visited, strings and comments skipped, and each entry's fields found
//! by their key at the entry's own nesting depth. The result is checked by the caller by
//! loading it back.

/// What to write for one link: its name in the file and the identified values.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkValues {
    /// The link's `name`.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia about the centre of mass in link axes: ixx, iyy, izz, ixy, ixz, iyz (kg·m²).
    pub inertia: [f64; 6],
    /// The comment written after the values, e.g. `identified from log.csv`.
    pub note: String,
}

/// What to write for one joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointValues {
    /// The joint's `name`.
    pub name: String,
    /// Viscous friction (N·m·s/rad or N·s/m).
    pub friction: f64,
    /// Coulomb friction (N·m or N).
    pub coulomb: f64,
    /// Armature (kg·m² or kg).
    pub armature: f64,
    /// The comment written after the values.
    pub note: String,
}

/// A span of the text: a field's value's start and end (exclusive).
#[derive(Clone, Copy, Debug)]
struct Field {
    value_start: usize,
    value_end: usize,
}

/// The byte after a string literal or comment starting at `i`, or `None` when none starts.
fn skip_literal(b: &[u8], i: usize) -> Option<usize> {
    match (b[i], b.get(i + 1)) {
        (b'"', _) => {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            Some((j + 1).min(b.len()))
        }
        (b'/', Some(b'/')) => Some(
            b[i..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(b.len(), |p| i + p),
        ),
        (b'/', Some(b'*')) => Some(
            b[i + 2..]
                .windows(2)
                .position(|w| w == b"*/")
                .map_or(b.len(), |p| i + 2 + p + 2),
        ),
        _ => None,
    }
}

/// The index of the bracket closing the one at `open`.
fn closing(b: &[u8], open: usize) -> Option<usize> {
    let mut depth = 0usize;
    let mut i = open;
    while i < b.len() {
        if let Some(next) = skip_literal(b, i) {
            i = next;
            continue;
        }
        match b[i] {
            b'(' | b'[' => depth += 1,
            b')' | b']' => {
                depth -= 1;
                if depth == 0 {
                    return Some(i);
                }
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// The `key: value` fields directly inside the bracket at `open`, by key.
fn fields(text: &str, open: usize) -> Vec<(String, Field)> {
    let b = text.as_bytes();
    let end = closing(b, open).unwrap_or(b.len());
    let mut out = Vec::new();
    let mut i = open + 1;
    let mut value: Option<(String, usize)> = None;
    let mut finish = |value: &mut Option<(String, usize)>, at: usize| {
        if let Some((key, value_start)) = value.take() {
            let value_end = value_start + text[value_start..at].trim_end().len();
            out.push((
                key,
                Field {
                    value_start,
                    value_end,
                },
            ));
        }
    };
    while i < end {
        if let Some(next) = skip_literal(b, i) {
            // A comment ends a value that is already complete; trailing space is trimmed.
            if value.is_some() && b[i] == b'/' {
                let v = value.as_ref().expect("checked");
                if !text[v.1..i].trim().is_empty() {
                    finish(&mut value, i);
                }
            }
            i = next;
            continue;
        }
        match b[i] {
            b'(' | b'[' => i = closing(b, i).unwrap_or(end),
            b',' => finish(&mut value, i),
            c if value.is_none() && (c.is_ascii_alphabetic() || c == b'_') => {
                let len = b[i..]
                    .iter()
                    .take_while(|c| c.is_ascii_alphanumeric() || **c == b'_')
                    .count();
                let after = i
                    + len
                    + b[i + len..]
                        .iter()
                        .take_while(|c| c.is_ascii_whitespace())
                        .count();
                if b.get(after) == Some(&b':') {
                    let start = after
                        + 1
                        + b[after + 1..]
                            .iter()
                            .take_while(|c| c.is_ascii_whitespace())
                            .count();
                    value = Some((text[i..i + len].to_string(), start));
                    i = start;
                    continue;
                }
                i += len;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    finish(&mut value, end);
    out
}

/// The opening brackets of the entries of the list whose `[` is at `open`.
fn entries(text: &str, open: usize) -> Vec<usize> {
    let b = text.as_bytes();
    let end = closing(b, open).unwrap_or(b.len());
    let mut out = Vec::new();
    let mut i = open + 1;
    while i < end {
        if let Some(next) = skip_literal(b, i) {
            i = next;
            continue;
        }
        if b[i] == b'(' {
            out.push(i);
            i = closing(b, i).unwrap_or(end);
        }
        i += 1;
    }
    out
}

/// A number as RON reads it back exactly.
fn num(v: f64) -> String {
    crate::text::number::number(v, crate::text::number::Target::Ron)
}

/// One edit: replace `range` by `with`.
type Edit = (std::ops::Range<usize>, String);

/// Edits setting `key` to `value` in the entry at `open`, or adding it before its `)`.
fn set(
    text: &str,
    open: usize,
    found: &[(String, Field)],
    key: &str,
    value: String,
    out: &mut Vec<Edit>,
) {
    match found.iter().find(|(k, _)| k == key) {
        Some((_, f)) => out.push((f.value_start..f.value_end, value)),
        None => {
            let close = closing(text.as_bytes(), open).expect("an entry is closed");
            let before = text[..close].trim_end();
            let comma = if before.ends_with(',') || before.ends_with('(') {
                ""
            } else {
                ","
            };
            let at = before.len();
            out.push((at..at, format!("{comma} {key}: {value}")));
        }
    }
}

/// The entry of list `list` (a `[` index) whose `name` is `name`.
fn entry_named(text: &str, list: usize, name: &str) -> Option<(usize, Vec<(String, Field)>)> {
    entries(text, list).into_iter().find_map(|open| {
        let f = fields(text, open);
        let (_, n) = f.iter().find(|(k, _)| k == "name")?;
        (text[n.value_start..n.value_end].trim_matches('"') == name).then_some((open, f))
    })
}

/// `text` with the links' and joints' values replaced; `Err` names what was not found.
pub fn rewrite(text: &str, links: &[LinkValues], joints: &[JointValues]) -> Result<String, String> {
    let b = text.as_bytes();
    let mut top = 0;
    while top < b.len() {
        match skip_literal(b, top) {
            Some(next) => top = next,
            None if b[top] == b'(' => break,
            None => top += 1,
        }
    }
    let top_fields = fields(text, top);
    let list = |key: &str| -> Result<usize, String> {
        let (_, f) = top_fields
            .iter()
            .find(|(k, _)| k == key)
            .ok_or(format!("no `{key}` list"))?;
        Ok(f.value_start)
    };
    let (link_list, joint_list) = (list("links")?, list("joints")?);
    let mut edits: Vec<Edit> = Vec::new();
    for l in links {
        let (open, f) =
            entry_named(text, link_list, &l.name).ok_or(format!("no link `{}`", l.name))?;
        let [xx, yy, zz, xy, xz, yz] = l.inertia.map(num);
        let [cx, cy, cz] = l.com.map(num);
        let c = format!(" /* {} */", l.note);
        set(
            text,
            open,
            &f,
            "mass",
            format!("{}{c}", num(l.mass)),
            &mut edits,
        );
        set(
            text,
            open,
            &f,
            "com",
            format!("({cx}, {cy}, {cz})"),
            &mut edits,
        );
        let inertia = format!("(ixx: {xx}, iyy: {yy}, izz: {zz}, ixy: {xy}, ixz: {xz}, iyz: {yz})");
        set(text, open, &f, "inertia", inertia, &mut edits);
    }
    for j in joints {
        let (open, f) =
            entry_named(text, joint_list, &j.name).ok_or(format!("no joint `{}`", j.name))?;
        let c = format!(" /* {} */", j.note);
        set(text, open, &f, "friction", num(j.friction), &mut edits);
        set(text, open, &f, "coulomb", num(j.coulomb), &mut edits);
        set(
            text,
            open,
            &f,
            "armature",
            format!("{}{c}", num(j.armature)),
            &mut edits,
        );
    }
    edits.sort_by_key(|(r, _)| (r.start, r.end));
    let mut out = String::with_capacity(text.len() + 64 * edits.len());
    let mut at = 0;
    for (range, with) in edits {
        out.push_str(&text[at..range.start]);
        out.push_str(&with);
        at = range.end;
    }
    out.push_str(&text[at..]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"// the arm
(
    name: "arm", // its name
    links: [
        (name: "base"),
        (name: "a", mass: 1.0, com: (0.1, 0.0, 0.0)), // a comment (with brackets)
        (name: "b", /* mass: 9.0, */ mass: 2.0,
         inertia: (ixx: 1.0, iyy: 1.0, izz: 1.0)),
    ],
    joints: [
        (name: "j1", parent: "base", child: "a", friction: 0.1),
        (name: "j2", parent: "a", child: "b"),
    ],
)"#;

    #[test]
    fn values_are_replaced_or_added_and_everything_else_is_kept() {
        let link = |name: &str, mass| LinkValues {
            name: name.into(),
            mass,
            com: [0.5, 0.25, 0.0],
            inertia: [1.5, 2.5, 3.5, 0.0, 0.0, 0.0],
            note: "identified".into(),
        };
        let joint = |name: &str| JointValues {
            name: name.into(),
            friction: 0.5,
            coulomb: 0.25,
            armature: 0.125,
            note: "identified".into(),
        };
        let out = rewrite(
            TEXT,
            &[link("a", 3.0), link("b", 4.0)],
            &[joint("j1"), joint("j2")],
        )
        .unwrap();
        for kept in [
            "// the arm",
            "// its name",
            "// a comment (with brackets)",
            "/* mass: 9.0, */",
        ] {
            assert!(out.contains(kept), "{kept} kept:\n{out}");
        }
        assert!(out.contains(r#"(name: "a", mass: 3.0 /* identified */, com: (0.5, 0.25, 0.0), inertia: (ixx: 1.5"#), "{out}");
        assert!(
            out.contains("mass: 4.0 /* identified */,\n         inertia: (ixx: 1.5"),
            "{out}"
        );
        assert!(
            out.contains(r#"friction: 0.5, coulomb: 0.25, armature: 0.125 /* identified */)"#),
            "{out}"
        );
        assert!(
            !out.contains("mass: 2.0") && !out.contains("mass: 1.0"),
            "{out}"
        );
        // The schema reads it back: the values are where the keys say.
        let parsed: ron::Value = ron::from_str(&out).unwrap();
        assert!(format!("{parsed:?}").contains("4.0"));
    }

    #[test]
    fn a_name_not_in_the_file_is_an_error() {
        let j = JointValues {
            name: "nope".into(),
            friction: 0.0,
            coulomb: 0.0,
            armature: 0.0,
            note: String::new(),
        };
        assert_eq!(rewrite(TEXT, &[], &[j]).unwrap_err(), "no joint `nope`");
    }
}
