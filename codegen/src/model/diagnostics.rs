//! Errors about model files, rendered for people: file, line and column for syntax errors
//! and for everything wrong in a URDF file (with the offending line and a caret), the field
//! path for semantic problems of a RON file.

use std::fmt::Write as _;

/// One semantic problem, located by its field path (e.g. `joints[1].axis`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// Where: a path of field names and indices from the top of the file.
    pub field: String,
    /// What is wrong and how to fix it; lowercase, no final period.
    pub message: String,
}

/// One problem of a URDF file, located at the element or attribute it is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UrdfProblem {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// What is wrong and how to fix it; lowercase, no final period.
    pub message: String,
    /// The text of the offending line.
    pub source_line: String,
    /// A warning (the model is usable as written), not an error: listed beside the errors of
    /// a refused file, so that one run reports everything.
    pub warning: bool,
}

/// What a warning's message ends with when strict mode makes it an error.
pub(crate) const REFUSED_IN_STRICT_MODE: &str = " (a warning, refused in strict mode)";

impl UrdfProblem {
    /// This warning as the error strict mode makes it.
    pub(crate) fn into_strict_error(self) -> UrdfProblem {
        UrdfProblem {
            message: format!("{}{REFUSED_IN_STRICT_MODE}", self.message),
            warning: false,
            ..self
        }
    }
}

/// A problem that leaves a loaded model usable as written (e.g. an inertia tensor that breaks
/// the triangle inequality), located like an error: printed by the CLI on stderr, listed by
/// `armgen check`, an error under `--strict` ([`super::Model::deny_warnings`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Warning {
    /// In a URDF file, at a line and column.
    Urdf {
        /// The path as given.
        path: String,
        /// Where and what.
        problem: UrdfProblem,
    },
    /// In a RON file, at a field path.
    Field {
        /// The path as given.
        path: String,
        /// Where and what.
        problem: Problem,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::Urdf { path, problem: p } => f.write_str(&render_located(
                "warning",
                path,
                p.line,
                p.column,
                &p.message,
                &p.source_line,
            )),
            Warning::Field { path, problem: p } => {
                write!(f, "warning: {path}: {}: {}", p.field, p.message)
            }
        }
    }
}

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("error: {path}: cannot read the model file: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not valid RON for the schema.
    #[error("{}", render_syntax(.path, *.line, *.column, .message, .source_line))]
    Syntax {
        /// The path as given.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
        /// The text of the offending line.
        source_line: String,
    },
    /// A URDF file that is not XML, not a robot armgen can import, or whose imported model
    /// breaks a semantic rule; every problem found is listed, each at its element.
    #[error("{}", render_urdf(.path, .problems))]
    Urdf {
        /// The path as given.
        path: String,
        /// All problems, in document order of the checks that found them (at least one).
        problems: Vec<UrdfProblem>,
    },
    /// The file parsed but breaks semantic rules; every problem found is listed.
    #[error("{}", render_problems(.path, .problems))]
    Invalid {
        /// The path as given.
        path: String,
        /// All problems, in the order the checks found them.
        problems: Vec<Problem>,
    },
}

impl ModelError {
    pub(crate) fn syntax(path: &str, text: &str, e: ron::error::SpannedError) -> Self {
        let lines: Vec<&str> = text.lines().collect();
        let line = e.position.line.max(1);
        let current = lines.get(line - 1).copied().unwrap_or("");
        // RON counts columns in bytes; people and editors count characters. RON also reports
        // the column just past the offending token at the end of a line: keep the caret on it.
        let column = char_column(current, e.position.col);
        let (line, column, message) = explain(&lines, line, column, &e.code);
        ModelError::Syntax {
            path: path.to_string(),
            line,
            column,
            message,
            source_line: lines.get(line - 1).copied().unwrap_or("").to_string(),
        }
    }

    /// A file that is not UTF-8 text, located at its first invalid byte.
    pub(crate) fn not_utf8(path: &str, e: std::string::FromUtf8Error) -> Self {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let valid = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
        let line = valid.matches('\n').count() + 1;
        let start = valid.rfind('\n').map_or(0, |k| k + 1);
        let column = valid[start..].chars().count() + 1;
        let rest = &bytes[start..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        ModelError::Syntax {
            path: path.to_string(),
            line,
            column,
            message: format!(
                "the file is not UTF-8 text (byte 0x{:02X} here); save it as UTF-8",
                bytes[at]
            ),
            source_line: String::from_utf8_lossy(&rest[..end])
                .trim_end_matches('\r')
                .to_string(),
        }
    }

    /// The line and column: of a RON syntax error, or of the first problem of a URDF file.
    pub fn location(&self) -> Option<(usize, usize)> {
        match self {
            ModelError::Syntax { line, column, .. } => Some((*line, *column)),
            ModelError::Urdf { problems, .. } => problems.first().map(|p| (p.line, p.column)),
            _ => None,
        }
    }
}

/// The 1-based character column of the 1-based byte column `byte_col` in `line`, at most one
/// past the end.
fn char_column(line: &str, byte_col: usize) -> usize {
    let mut end = byte_col.saturating_sub(1).min(line.len());
    while !line.is_char_boundary(end) {
        end -= 1;
    }
    line[..end].chars().count() + 1
}

/// Rewrites RON's message for people and moves the caret where the fix goes: after the value
/// that lacks its comma, onto the start of a misspelt name.
fn explain(
    lines: &[&str],
    line: usize,
    column: usize,
    code: &ron::Error,
) -> (usize, usize, String) {
    use ron::Error as E;
    let text = |l: usize| lines.get(l - 1).copied().unwrap_or("");
    match code {
        E::ExpectedComma => {
            let (line, column) = after_previous_token(lines, line, column);
            (line, column, "expected `,` after this value".to_string())
        }
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => {
            let column = start_of_name(text(line), column, found);
            let message = format!(
                "unknown field `{found}`{}{} ({})",
                within(outer),
                suggestion(found, expected),
                alternatives("fields", expected)
            );
            (line, column, message)
        }
        E::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => {
            let column = start_of_name(text(line), column, found);
            let within = outer
                .as_deref()
                .map(|o| format!(" of `{o}`"))
                .unwrap_or_default();
            let message = format!(
                "unknown variant `{found}`{within}{} ({})",
                suggestion(found, expected),
                alternatives("variants", expected)
            );
            (line, column, message)
        }
        E::DuplicateStructField { field, outer } => {
            let column = start_of_name(text(line), column, field);
            (
                line,
                column,
                format!(
                    "field `{field}` is given twice{}; remove one",
                    within(outer)
                ),
            )
        }
        E::MissingStructField { field, outer } => (
            line,
            column,
            format!("missing field `{field}`{}; add it", within(outer)),
        ),
        other => (line, column, expected_message(lines, line, column, other)),
    }
}

/// The message of every other RON error, the caret left where RON puts it: for an
/// "expected …" error, what the file has there instead.
fn expected_message(lines: &[&str], line: usize, column: usize, code: &ron::Error) -> String {
    use ron::Error as E;
    let found = || {
        found_at(lines, line, column)
            .map(|f| format!(", found {f}"))
            .unwrap_or_default()
    };
    match code {
        E::ExpectedFloat => format!("expected a number{}", found()),
        E::ExpectedInteger => format!("expected an integer{}", found()),
        E::ExpectedString => format!("expected a string in double quotes{}", found()),
        E::ExpectedBoolean
        | E::ExpectedArray
        | E::ExpectedArrayEnd
        | E::ExpectedStructLike
        | E::ExpectedNamedStructLike(_)
        | E::ExpectedStructLikeEnd
        | E::ExpectedOption
        | E::ExpectedOptionEnd
        | E::ExpectedIdentifier
        | E::ExpectedMapColon => format!("{}{}", lowercase_first(&code.to_string()), found()),
        other => lowercase_first(&other.to_string()),
    }
}

/// ` in `Link``, or ` in the model` for the top level.
fn within(outer: &Option<String>) -> String {
    match outer.as_deref() {
        Some("ModelFile") => " in the model".to_string(),
        Some(o) => format!(" in `{o}`"),
        None => String::new(),
    }
}

fn alternatives(what: &str, expected: &[&str]) -> String {
    if expected.is_empty() {
        return format!("there are no {what} here");
    }
    format!("{what} are: {}", expected.join(", "))
}

/// `; did you mean `mass`?` when one expected name is a small edit away from `found`: at most
/// two single-character edits (Levenshtein, case-insensitive), and fewer than the longer
/// name's length (so that `x` does not suggest `y`); the first of the nearest wins.
pub(super) fn suggestion(found: &str, expected: &[&str]) -> String {
    expected
        .iter()
        .map(|e| {
            (
                strsim::levenshtein(&found.to_lowercase(), &e.to_lowercase()),
                *e,
            )
        })
        .filter(|&(d, e)| d <= 2 && d < found.chars().count().max(e.chars().count()))
        .min_by_key(|&(d, _)| d)
        .map(|(_, e)| format!("; did you mean `{e}`?"))
        .unwrap_or_default()
}

/// The column where `name` starts, when it ends just before `column` (RON reports the position
/// after a field name); otherwise `column`.
fn start_of_name(line: &str, column: usize, name: &str) -> usize {
    let before: String = line.chars().take(column - 1).collect();
    let trimmed = before.trim_end();
    if !name.is_empty() && trimmed.ends_with(name) {
        trimmed.chars().count() - name.chars().count() + 1
    } else {
        column
    }
}

/// The position just after the last token before (`line`, `column`), skipping blanks and line
/// comments: where a missing comma belongs.
fn after_previous_token(lines: &[&str], line: usize, column: usize) -> (usize, usize) {
    let current = lines.get(line - 1).copied().unwrap_or("");
    let before: String = current.chars().take(column - 1).collect();
    let code = before.trim_end();
    if !code.is_empty() {
        return (line, code.chars().count() + 1);
    }
    for l in (1..line).rev() {
        let code = without_comment(lines[l - 1]).trim_end();
        if !code.is_empty() {
            return (l, code.chars().count() + 1);
        }
    }
    (line, column)
}

/// `line` without a trailing `//` comment (one outside a string).
fn without_comment(line: &str) -> &str {
    let mut in_string = false;
    let mut escaped = false;
    let mut previous_slash = false;
    for (i, c) in line.char_indices() {
        if in_string {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_string = true,
            '/' if previous_slash => return &line[..i - 1],
            _ => {}
        }
        previous_slash = c == '/';
    }
    line
}

/// What the file has at (`line`, `column`), for "expected X, found Y".
fn found_at(lines: &[&str], line: usize, column: usize) -> Option<String> {
    let rest: String = lines.get(line - 1)?.chars().skip(column - 1).collect();
    let Some(c) = rest.chars().next() else {
        return (line >= lines.len()).then(|| "the end of the file".to_string());
    };
    Some(match c {
        '"' => "a string".to_string(),
        '0'..='9' | '-' | '+' | '.' => "a number".to_string(),
        c if c.is_alphabetic() || c == '_' => {
            let word: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            format!("`{word}`")
        }
        c => format!("`{c}`"),
    })
}

fn render_syntax(path: &str, line: usize, column: usize, message: &str, source: &str) -> String {
    render_located("error", path, line, column, message, source)
}

/// `label: path:line:column: message`, then the line with a caret under the column.
fn render_located(
    label: &str,
    path: &str,
    line: usize,
    column: usize,
    message: &str,
    source: &str,
) -> String {
    let number = line.to_string();
    let pad = " ".repeat(number.len());
    let caret_pad: String = source
        .chars()
        .take(column - 1)
        .map(|c| if c == '\t' { '\t' } else { ' ' })
        .collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{label}: {path}:{line}:{column}: {}",
        lowercase_first(message)
    );
    let _ = writeln!(out, "{pad} |");
    let _ = writeln!(out, "{number} | {source}");
    let _ = write!(out, "{pad} | {caret_pad}^");
    out
}

/// Each problem like a syntax error, a blank line between them (each takes four lines).
/// The most problems a message lists; the rest are counted (a generated file with 20 000 bad
/// joints gets a screenful, not megabytes).
pub const MAX_LISTED_PROBLEMS: usize = 20;

/// "N problems in FILE", with how many are not shown.
fn problem_count(path: &str, total: usize) -> String {
    if total > MAX_LISTED_PROBLEMS {
        format!(
            "{total} problems in {path} (the first {MAX_LISTED_PROBLEMS} shown, {} more not)",
            total - MAX_LISTED_PROBLEMS
        )
    } else {
        format!("{total} problems in {path}")
    }
}

fn render_urdf(path: &str, problems: &[UrdfProblem]) -> String {
    let mut out = String::new();
    for (k, p) in problems.iter().take(MAX_LISTED_PROBLEMS).enumerate() {
        if k > 0 {
            out += "\n\n";
        }
        let label = if p.warning { "warning" } else { "error" };
        out += &render_located(label, path, p.line, p.column, &p.message, &p.source_line);
    }
    if problems.len() > 1 {
        let _ = write!(out, "\n\n{}", problem_count(path, problems.len()));
        let warnings = problems.iter().filter(|p| p.warning).count();
        if warnings > 0 {
            let _ = write!(
                out,
                " ({warnings} of them {}, which alone would not refuse the file)",
                if warnings == 1 {
                    "a warning"
                } else {
                    "warnings"
                }
            );
        }
    }
    out
}

fn render_problems(path: &str, problems: &[Problem]) -> String {
    let mut out = String::new();
    for (k, p) in problems.iter().take(MAX_LISTED_PROBLEMS).enumerate() {
        if k > 0 {
            out.push('\n');
        }
        let _ = write!(out, "error: {path}: {}: {}", p.field, p.message);
    }
    if problems.len() > 1 {
        let _ = write!(out, "\n{}", problem_count(path, problems.len()));
    }
    out
}

pub(super) fn lowercase_first(s: &str) -> String {
    let mut chars = s.chars();
    match chars.next() {
        Some(c) => c.to_lowercase().chain(chars).collect(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The message of the syntax error of `text` (which must not parse), checked to be
    /// located at `at` (line, column).
    fn syntax_error_at(text: &str, at: (usize, usize)) -> String {
        let e = ron::Options::default()
            .from_str::<crate::model::schema::ModelFile>(text)
            .expect_err("the text must not parse");
        let e = ModelError::syntax("m.ron", text, e);
        assert_eq!(e.location(), Some(at), "{e}");
        e.to_string()
    }

    const BODY: &str = r#"    gravity: (0.0, -9.81, 0.0),
    links: [(name: "base"), (name: "bob", mass: 0.5)],
    joints: [(name: "pivot", parent: "base", child: "bob", axis: (0.0, 0.0, 1.0))],
    end_effector: (link: "bob"),
)"#;

    #[test]
    fn columns_count_characters_not_bytes() {
        // "à" and "θ" are two bytes each; the caret must still sit after the closing quote.
        let text = format!("(\n    name: \"p\",\n    description: \"à θ\" \"x\",\n{BODY}");
        let e = syntax_error_at(&text, (3, 23));
        assert!(e.ends_with("|                       ^"), "{e}");
    }

    #[test]
    fn a_missing_comma_is_shown_after_the_value_across_lines_and_comments() {
        let text = format!("(\n    name: \"p\" // the name\n    // more comment\n\n{BODY}");
        let e = syntax_error_at(&text, (2, 14));
        assert!(e.contains("expected `,` after this value"), "{e}");
    }

    #[test]
    fn comments_are_cut_outside_strings_only() {
        assert_eq!(without_comment(r#"  a: "x//y", // c"#), r#"  a: "x//y", "#);
        assert_eq!(without_comment(r#"  a: "x\"//y""#), r#"  a: "x\"//y""#);
    }

    #[test]
    fn unknown_names_point_at_their_start_and_suggest_the_nearest() {
        let text = format!("(\n    nmae: \"p\",\n{BODY}");
        let e = syntax_error_at(&text, (2, 5));
        assert!(
            e.contains("unknown field `nmae` in the model; did you mean `name`?"),
            "{e}"
        );
        assert_eq!(suggestion("zzz", &["name", "mass"]), "");
        assert_eq!(
            suggestion("MAS", &["mass", "name"]),
            "; did you mean `mass`?"
        );
        assert_eq!(suggestion("x", &["y"]), "");
    }
}
