//! Errors about model files, rendered for people: file, line and column for syntax errors
//! (with the offending line and a caret), the field path for semantic ones.

use std::fmt::Write as _;

/// One semantic problem, located by its field path (e.g. `joints[1].axis`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// Where: a path of field names and indices from the top of the file.
    pub field: String,
    /// What is wrong and how to fix it; lowercase, no final period.
    pub message: String,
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
        let line = e.position.line.max(1);
        let source_line = text.lines().nth(line - 1).unwrap_or("").to_string();
        // RON reports the column just past the offending token at the end of a line; keep
        // the caret on the line.
        let column = e.position.col.clamp(1, source_line.chars().count() + 1);
        ModelError::Syntax {
            path: path.to_string(),
            line,
            column,
            message: e.code.to_string(),
            source_line,
        }
    }

    /// The RON line and column, for syntax errors.
    pub fn location(&self) -> Option<(usize, usize)> {
        match self {
            ModelError::Syntax { line, column, .. } => Some((*line, *column)),
            _ => None,
        }
    }
}

fn render_syntax(path: &str, line: usize, column: usize, message: &str, source: &str) -> String {
    let number = line.to_string();
    let pad = " ".repeat(number.len());
    let caret_pad: String = source
        .chars()
        .take(column - 1)
        .map(|c| if c == '\t' { '\t' } else { ' ' })
        .collect();
    let mut out = String::new();
    let _ = writeln!(out, "error: {path}:{line}:{column}: {}", lowercase_first(message));
    let _ = writeln!(out, "{pad} |");
    let _ = writeln!(out, "{number} | {source}");
    let _ = write!(out, "{pad} | {caret_pad}^");
    out
}

fn render_problems(path: &str, problems: &[Problem]) -> String {
    let mut out = String::new();
    for (k, p) in problems.iter().enumerate() {
        if k > 0 {
            out.push('\n');
        }
        let _ = write!(out, "error: {path}: {}: {}", p.field, p.message);
    }
    if problems.len() > 1 {
        let _ = write!(out, "\n{} problems in {path}", problems.len());
    }
    out
}

fn lowercase_first(s: &str) -> String {
    let mut chars = s.chars();
    match chars.next() {
        Some(c) => c.to_lowercase().chain(chars).collect(),
        None => String::new(),
    }
}
