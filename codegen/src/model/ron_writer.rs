//! Writes a [`ModelFile`] as RON that [`Model::parse`](super::Model::parse) reads back to the
//! same model: the inverse of the schema, for `armgen import`.
//!
//! Hand-formatted rather than through serde's `Serialize`: the output follows the layout of
//! the hand-written models (one link or joint per entry, wrapped at 100 columns, fields at
//! their default left out), carries a header comment, which serde cannot write, and needs no
//! second derive on every schema type that could drift from the `Deserialize` one. Numbers
//! are printed with `{:?}`, Rust's shortest representation that parses back to the same
//! `f64`, so a written model is bit-for-bit the model it came from.

use std::fmt::Write as _;

use super::schema::{
    Controller, EndEffector, Inertia, InverseKinematics, Joint, JointKind, Link, ModelFile,
    Waypoint, Weight, WeightSet,
};

/// Lines are wrapped before this many characters where the items allow it.
const WIDTH: usize = 100;

/// The model as RON, without a header comment.
pub fn to_ron(file: &ModelFile) -> String {
    to_ron_with_comment(file, &[])
}

/// The model as RON, after a `//` comment of the given paragraphs (wrapped at 100 columns).
pub fn to_ron_with_comment(file: &ModelFile, paragraphs: &[String]) -> String {
    to_ron_with_comments(file, paragraphs, &SectionComments::default())
}

/// Comments written inside the controller and waypoint sections, above the item each field
/// names: the reasons a generated section gives for its values (`armgen import`'s scaffold).
/// Each is a list of paragraphs, wrapped at 100 columns; empty lists write nothing.
#[derive(Clone, Debug, Default)]
pub struct SectionComments {
    /// Above `controller:`.
    pub controller: Vec<String>,
    /// Above `operating_point:`.
    pub operating_point: Vec<String>,
    /// Above `form:`.
    pub form: Vec<String>,
    /// Above `sample_period:`.
    pub sample_period: Vec<String>,
    /// Above the `weights:` list.
    pub weights: Vec<String>,
    /// Above each weight set, by its index in the list (read back as the set's
    /// [`NamedWeights::source`](super::NamedWeights::source)).
    pub weight_sets: Vec<Vec<String>>,
    /// Above `waypoints:`.
    pub waypoints: Vec<String>,
    /// Above each waypoint, by its index.
    pub each_waypoint: Vec<Vec<String>>,
}

/// [`to_ron_with_comment`] with comments inside the controller and waypoint sections.
pub fn to_ron_with_comments(
    file: &ModelFile,
    paragraphs: &[String],
    notes: &SectionComments,
) -> String {
    let mut out = String::new();
    for paragraph in paragraphs {
        let mut lines = crate::text::wrap(paragraph, WIDTH - 3);
        if lines.is_empty() {
            lines.push(String::new());
        }
        for line in lines {
            let _ = writeln!(out, "// {line}");
        }
    }
    out += "(\n";
    let _ = writeln!(out, "    name: {},", string(&file.name));
    if !file.description.is_empty() {
        let _ = writeln!(out, "    description: {},", string(&file.description));
    }
    let _ = writeln!(out, "    gravity: {},", triple(file.gravity));
    if file.derivation != super::schema::Derivation::Auto {
        let _ = writeln!(out, "    derivation: {:?},", file.derivation);
    }
    out += "    links: [\n";
    for link in &file.links {
        out += &entry(&link_fields(link), "        ");
    }
    out += "    ],\n    joints: [\n";
    for joint in &file.joints {
        out += &entry(&joint_fields(joint), "        ");
    }
    out += "    ],\n";
    let _ = writeln!(
        out,
        "    end_effector: {},",
        end_effector(&file.end_effector)
    );
    if let Some(c) = &file.controller {
        out += &controller(c, notes);
    }
    if let Some(InverseKinematics { kind, branch }) = &file.ik {
        let _ = writeln!(out, "    ik: (kind: {kind:?}, branch: {branch:?}),");
    }
    if !file.waypoints.is_empty() {
        out += &comment(&notes.waypoints, "    ");
        out += "    waypoints: [\n";
        for (k, Waypoint { name, xyz }) in file.waypoints.iter().enumerate() {
            if let Some(note) = notes.each_waypoint.get(k) {
                out += &comment(note, "        ");
            }
            let fields = [
                format!("name: {}", string(name)),
                format!("xyz: {}", triple(*xyz)),
            ];
            out += &entry(&fields, "        ");
        }
        out += "    ],\n";
    }
    out += ")\n";
    out
}

/// `(a, b, …),` on one line after `indent`, or wrapped with continuation lines aligned after
/// the opening parenthesis.
fn entry(fields: &[String], indent: &str) -> String {
    let continuation = format!("{indent} ");
    let mut out = String::new();
    let mut line = format!("{indent}(");
    for (k, field) in fields.iter().enumerate() {
        let last = k + 1 == fields.len();
        let piece = if last {
            format!("{field}),")
        } else {
            format!("{field},")
        };
        let fresh = line.len() == indent.len() + 1 || line == continuation;
        if !fresh && line.chars().count() + 1 + piece.chars().count() > WIDTH {
            out += line.trim_end();
            out.push('\n');
            line = continuation.clone();
        } else if !fresh {
            line.push(' ');
        }
        // A field too long for a line of its own is broken inside its parentheses.
        let column = line.chars().count();
        let mut parts = split_field(&piece, column).into_iter();
        line += &parts.next().unwrap_or_default();
        for part in parts {
            out += line.trim_end();
            out.push('\n');
            line = part;
        }
    }
    if fields.is_empty() {
        line += "),";
    }
    out += &line;
    out.push('\n');
    out
}

/// `piece` (starting at `column`) as lines of at most [`WIDTH`] characters where it can be
/// broken: after the commas directly inside its first parenthesis, continuation lines
/// aligned after that parenthesis, the items spread evenly over the fewest lines (an inertia
/// gives its moments on one line, its products on the next). Unchanged when it fits or has no
/// such comma.
fn split_field(piece: &str, column: usize) -> Vec<String> {
    if column + piece.chars().count() <= WIDTH {
        return vec![piece.to_string()];
    }
    // Broken at the shallowest depth that has commas: inside the first parenthesis, or inside
    // the list within it (`q: Diagonal([…])`).
    let Some((open, items)) = (1..=2).find_map(|level| {
        let (open, items) = items_at(piece, level)?;
        (items.len() > 1).then_some((open, items))
    }) else {
        return vec![piece.to_string()];
    };
    let align = column + piece[..=open].chars().count();
    let fits = |lines: &[Vec<&str>]| {
        lines.iter().enumerate().all(|(k, line)| {
            let at = if k == 0 { column } else { align };
            at + line.join(" ").chars().count() <= WIDTH
        })
    };
    let chunks =
        |per: usize| -> Vec<Vec<&str>> { items.chunks(per).map(<[&str]>::to_vec).collect() };
    // The fewest lines with the items spread evenly; greedy filling if no even spread fits.
    let spread = (1..=items.len())
        .map(|lines| chunks(items.len().div_ceil(lines)))
        .find(|c| fits(c));
    let lines = spread.unwrap_or_else(|| {
        let mut lines: Vec<Vec<&str>> = vec![Vec::new()];
        let mut width = column;
        for &item in &items {
            let last = lines.last_mut().expect("one line");
            if !last.is_empty() && width + 1 + item.chars().count() > WIDTH {
                lines.push(vec![item]);
                width = align + item.chars().count();
            } else {
                width += item.chars().count() + usize::from(!last.is_empty());
                last.push(item);
            }
        }
        lines
    });
    lines
        .iter()
        .enumerate()
        .map(|(k, line)| {
            let text = line.join(" ");
            if k == 0 {
                text
            } else {
                format!("{}{text}", " ".repeat(align))
            }
        })
        .collect()
}

/// The opener that starts depth `level` of `piece` and the items after it, each ending after
/// a comma at that depth (the last at the end of the piece); `None` without such an opener.
fn items_at(piece: &str, level: i32) -> Option<(usize, Vec<&str>)> {
    let mut items = Vec::new();
    // Signed: the piece may close the entry it ends (`…)),`) below its own depth 0.
    let (mut depth, mut in_string, mut start, mut open) = (0_i32, false, 0, None);
    for (i, c) in piece.char_indices() {
        match c {
            '"' => in_string = !in_string,
            '(' | '[' if !in_string => {
                depth += 1;
                if depth == level && open.is_none() {
                    open = Some(i);
                }
            }
            ')' | ']' if !in_string => depth -= 1,
            ',' if !in_string && depth == level && open.is_some() => {
                items.push(piece[start..=i].trim_start());
                start = i + 1;
            }
            _ => {}
        }
    }
    items.push(piece[start..].trim_start());
    open.map(|open| (open, items))
}

fn link_fields(link: &Link) -> Vec<String> {
    let mut fields = vec![format!("name: {}", string(&link.name))];
    if link.mass != 0.0 {
        fields.push(format!("mass: {}", number(link.mass)));
    }
    if link.com != [0.0; 3] {
        fields.push(format!("com: {}", triple(link.com)));
    }
    if let Some(t) = &link.inertia {
        fields.push(format!("inertia: {}", inertia(t)));
    }
    fields
}

fn inertia(t: &Inertia) -> String {
    let mut parts = vec![
        format!("ixx: {}", number(t.ixx)),
        format!("iyy: {}", number(t.iyy)),
        format!("izz: {}", number(t.izz)),
    ];
    for (name, v) in [("ixy", t.ixy), ("ixz", t.ixz), ("iyz", t.iyz)] {
        if v != 0.0 {
            parts.push(format!("{name}: {}", number(v)));
        }
    }
    format!("({})", parts.join(", "))
}

fn joint_fields(joint: &Joint) -> Vec<String> {
    let mut fields = vec![format!("name: {}", string(&joint.name))];
    if joint.kind != JointKind::Revolute {
        fields.push(format!("kind: {:?}", joint.kind));
    }
    fields.push(format!("parent: {}", string(&joint.parent)));
    fields.push(format!("child: {}", string(&joint.child)));
    let mut origin = Vec::new();
    if joint.origin.xyz != [0.0; 3] {
        origin.push(format!("xyz: {}", triple(joint.origin.xyz)));
    }
    if joint.origin.rpy != [0.0; 3] {
        origin.push(format!("rpy: {}", triple(joint.origin.rpy)));
    }
    if !origin.is_empty() {
        fields.push(format!("origin: ({})", origin.join(", ")));
    }
    fields.push(format!("axis: {}", triple(joint.axis)));
    if joint.friction != 0.0 {
        fields.push(format!("friction: {}", number(joint.friction)));
    }
    if joint.coulomb != 0.0 {
        fields.push(format!("coulomb: {}", number(joint.coulomb)));
    }
    if joint.armature != 0.0 {
        fields.push(format!("armature: {}", number(joint.armature)));
    }
    if let Some(m) = &joint.mimic {
        fields.push(format!(
            "mimic: (joint: {}, multiplier: {}, offset: {})",
            string(&m.joint),
            number(m.multiplier),
            number(m.offset)
        ));
    }
    if let Some(l) = &joint.limits {
        let mut parts = Vec::new();
        for (name, v, default) in [
            ("lower", l.lower, f64::NEG_INFINITY),
            ("upper", l.upper, f64::INFINITY),
            ("effort", l.effort, f64::INFINITY),
            ("velocity", l.velocity, f64::INFINITY),
        ] {
            if v != default {
                parts.push(format!("{name}: {}", number(v)));
            }
        }
        // All at their defaults, the limits are the same as none.
        if !parts.is_empty() {
            fields.push(format!("limits: ({})", parts.join(", ")));
        }
    }
    fields
}

fn end_effector(e: &EndEffector) -> String {
    if e.point == [0.0; 3] {
        format!("(link: {})", string(&e.link))
    } else {
        format!("(link: {}, point: {})", string(&e.link), triple(e.point))
    }
}

/// `// ` lines of `paragraphs` after `indent`, wrapped at [`WIDTH`].
fn comment(paragraphs: &[String], indent: &str) -> String {
    let mut out = String::new();
    for paragraph in paragraphs {
        let lines = crate::text::wrap(paragraph, WIDTH - indent.len() - 3);
        for line in lines {
            let _ = writeln!(out, "{indent}// {line}");
        }
    }
    out
}

fn controller(c: &Controller, notes: &SectionComments) -> String {
    const IN: &str = "        ";
    let mut out = comment(&notes.controller, "    ");
    out += "    controller: (\n";
    if let Some(p) = &c.operating_point {
        out += &comment(&notes.operating_point, IN);
        match &p.q {
            Some(q) => {
                let _ = writeln!(out, "{IN}operating_point: (q: {}),", list(q));
            }
            None => {
                let _ = writeln!(out, "{IN}operating_point: (),");
            }
        }
    }
    out += &comment(&notes.form, IN);
    let _ = writeln!(out, "{IN}form: {:?},", c.form);
    out += &comment(&notes.sample_period, IN);
    let _ = writeln!(out, "{IN}sample_period: {},", number(c.sample_period));
    if let Some(w) = &c.default_weights {
        let _ = writeln!(out, "{IN}default_weights: {},", string(w));
    }
    if let Some(sets) = &c.weights {
        out += &comment(&notes.weights, IN);
        out += &format!("{IN}weights: [\n");
        for (k, set) in sets.iter().enumerate() {
            if let Some(note) = notes.weight_sets.get(k) {
                out += &comment(note, "            ");
            }
            out += &entry(&weight_set_fields(set), "            ");
        }
        out += &format!("{IN}],\n");
    }
    if let Some(w) = &c.waypoint_weights {
        let _ = writeln!(out, "{IN}waypoint_weights: {},", string(w));
    }
    if let Some(k) = &c.reference_gain {
        out += &format!("{IN}reference_gain: [\n");
        for row in k {
            let _ = writeln!(out, "            {},", list(row));
        }
        out += &format!("{IN}],\n");
    }
    out += "    ),\n";
    out
}

fn weight_set_fields(set: &WeightSet) -> Vec<String> {
    let WeightSet { name, q, r } = set;
    let mut fields = Vec::new();
    if let Some(name) = name {
        fields.push(format!("name: {}", string(name)));
    }
    if let Some(q) = q {
        fields.push(format!("q: {}", weight(q)));
    }
    if let Some(r) = r {
        fields.push(format!("r: {}", weight(r)));
    }
    fields
}

fn weight(w: &Weight) -> String {
    match w {
        Weight::Diagonal(d) => format!("Diagonal({})", list(d)),
        Weight::Full(rows) => format!(
            "Full([{}])",
            rows.iter().map(|r| list(r)).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// An `f64` that parses back to itself: `{:?}` is the shortest round-trip form (`1.0`,
/// `0.089159`, `1e-7`, `inf`).
fn number(v: f64) -> String {
    crate::text::number::number(v, crate::text::number::Target::Ron)
}

fn triple(v: [f64; 3]) -> String {
    format!("({}, {}, {})", number(v[0]), number(v[1]), number(v[2]))
}

fn list(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter().map(|&x| number(x)).collect::<Vec<_>>().join(", ")
    )
}

/// A RON string literal: quotes, backslashes and control characters escaped.
fn string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out += "\\\"",
            '\\' => out += "\\\\",
            '\n' => out += "\\n",
            '\r' => out += "\\r",
            '\t' => out += "\\t",
            c if c.is_control() => {
                let _ = write!(out, "\\u{{{:x}}}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;

    fn parse_file(text: &str) -> ModelFile {
        ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .unwrap_or_else(|e| panic!("{e}\n{text}"))
    }

    /// Every model of the repository, written and read back, is the same file (compared by
    /// its Debug text, which shows every f64 exactly).
    #[test]
    fn every_repository_model_round_trips() {
        for name in ["pendulum", "planar2", "sofyan3dof"] {
            let path = format!("{}/../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).unwrap();
            let file = parse_file(&text);
            let written = to_ron(&file);
            assert_eq!(
                format!("{:?}", parse_file(&written)),
                format!("{file:?}"),
                "{name}:\n{written}"
            );
            Model::parse(&written, "written.ron").unwrap_or_else(|e| panic!("{e}\n{written}"));
        }
    }

    #[test]
    fn awkward_numbers_and_names_round_trip() {
        let text = r#"(
            name: "m",
            description: "a \"quoted\" \\ description\twith a tab",
            gravity: (0.0, 0.0, -9.81),
            links: [(name: "base"), (name: "b\"x", mass: 1e-7, com: (1e20, -0.0, 5e-324),
                     inertia: (ixx: 0.1, iyy: 0.2, izz: 0.30000000000000004, ixy: -1e-12))],
            joints: [(name: "j", kind: Prismatic, parent: "base", child: "b\"x",
                      origin: (rpy: (0.1, 0.2, 0.3)), axis: (0.0, 1.0, 0.0), armature: 0.5,
                      limits: (effort: 2.5, velocity: 1.0))],
            end_effector: (link: "b\"x", point: (0.1, 0.0, 0.0)),
        )"#;
        let file = parse_file(text);
        let written = to_ron(&file);
        assert_eq!(
            format!("{:?}", parse_file(&written)),
            format!("{file:?}"),
            "{written}"
        );
        assert!(written.contains("mass: 1e-7"), "{written}");
        assert!(
            written.contains("limits: (effort: 2.5, velocity: 1.0)"),
            "{written}"
        );
    }

    #[test]
    fn comments_wrap_and_long_entries_break_after_a_field() {
        let file = parse_file(
            r#"(name: "m", gravity: (0.0, 0.0, -9.81),
                links: [(name: "base"), (name: "a_rather_long_link_name", mass: 1.25, com: (0.125, -0.25, 0.5),
                         inertia: (ixx: 0.0010000000000000002, iyy: 0.002, izz: 0.0025,
                                   ixy: 0.0001, ixz: 0.0002, iyz: 0.0003))],
                joints: [(name: "j", parent: "base", child: "a_rather_long_link_name", axis: (0.0, 0.0, 1.0))],
                end_effector: (link: "a_rather_long_link_name"))"#,
        );
        let words = "word ".repeat(40);
        let written = to_ron_with_comment(&file, &[words.trim().to_string()]);
        let comment: Vec<&str> = written
            .lines()
            .take_while(|l| l.starts_with("//"))
            .collect();
        assert_eq!(comment.len(), 3, "{written}");
        assert!(
            written.lines().all(|l| l.chars().count() <= WIDTH),
            "{written}"
        );
        // The inertia on a line of its own, then broken after the moments, aligned inside.
        assert!(
            written.contains(concat!(
                "\n         inertia: (ixx: 0.0010000000000000002, iyy: 0.002, izz: 0.0025,\n",
                "                   ixy: 0.0001, ixz: 0.0002, iyz: 0.0003)),\n"
            )),
            "{written}"
        );
        assert_eq!(format!("{:?}", parse_file(&written)), format!("{file:?}"));
    }
}
