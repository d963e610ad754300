//! Reading a logged motion: a CSV file of time, joint positions, optionally velocities and
//! accelerations, and joint torques (SI units). It owns the file format and its diagnostics;
//! it never filters, differentiates or fits (see [`super::filter`], [`super::fit`](mod@super::fit)).
//!
//! The format: lines starting with `#` (after optional blanks) are comments, blank lines are
//! skipped, the first other line is the header, every later line one sample. Fields are
//! separated by commas and may be padded with blanks; there is no quoting (every field is a
//! number). Columns may come in any order, and columns the reader does not know are ignored
//! (a firmware's extra channels). For joint `k` (1-based) named `name`:
//!
//! | quantity | accepted column names | required |
//! | --- | --- | --- |
//! | time (s) | `t` | yes |
//! | position | `qk`, `name`, `q_name` | yes |
//! | velocity | `qdk`, `qd_name` | all joints or none |
//! | acceleration | `qddk`, `qdd_name` | all joints or none |
//! | torque or force | `tauk`, `tau_name` | yes |
//!
//! The reader is our own (some 200 lines) rather than the `csv` crate: the fields are numbers
//! only, and an own reader keeps exact 1-based line and character columns for every message.

use std::fmt::Write as _;
use std::path::Path;

/// The fewest samples a log may have: central differences need a sample on each side.
pub const MIN_SAMPLES: usize = 3;

/// A log as read: every sample's values, and where each sample was in the file.
///
/// Invariant: every vector has one entry per sample (joint-valued ones `dof` per sample,
/// row-major: sample `k`, joint `j` at `k * dof + j`), there are at least [`MIN_SAMPLES`]
/// samples, every value is finite and the time strictly increases.
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    /// The file name as given (used in messages).
    pub file: String,
    /// Degrees of freedom n.
    pub dof: usize,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Joint positions (rad or m), N × n.
    pub q: Vec<f64>,
    /// Joint velocities, N × n, when the log has them.
    pub qd: Option<Vec<f64>>,
    /// Joint accelerations, N × n, when the log has them.
    pub qdd: Option<Vec<f64>>,
    /// Joint torques or forces (N·m or N), N × n.
    pub tau: Vec<f64>,
    /// Each sample's 1-based line in the file.
    pub lines: Vec<usize>,
    /// Each sample's 1-based column of its time field.
    pub time_columns: Vec<usize>,
}

/// Why a log could not be used; each message starts with `file:line:column:`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LogError {
    /// The file could not be read.
    #[error("{file}: cannot read the log: {message}")]
    Io {
        /// The path as given.
        file: String,
        /// The operating system's reason.
        message: String,
    },
    /// A problem at one place of the file.
    #[error("{file}:{line}:{column}: {message}")]
    At {
        /// The path as given.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column (characters).
        column: usize,
        /// What is wrong and, where it helps, the fix.
        message: String,
    },
}

/// What a header column holds.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Slot {
    Time,
    Q(usize),
    Qd(usize),
    Qdd(usize),
    Tau(usize),
}

/// One field of a line: its text (trimmed) and 1-based character column.
struct Field<'a> {
    text: &'a str,
    column: usize,
}

/// The fields of a line, split at commas, with the character column of each field's text.
fn fields(line: &str) -> Vec<Field<'_>> {
    let mut out = Vec::new();
    let mut column = 1;
    for raw in line.split(',') {
        let leading = raw.len() - raw.trim_start().len();
        out.push(Field {
            text: raw.trim(),
            column: column + raw[..leading].chars().count(),
        });
        column += raw.chars().count() + 1;
    }
    out
}

/// The lines that carry data or the header: (1-based line number, text).
fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines().enumerate().filter_map(|(i, line)| {
        let trimmed = line.trim();
        (!trimmed.is_empty() && !trimmed.starts_with('#')).then_some((i + 1, line))
    })
}

/// The slot a header name fills, if any.
fn slot_of(name: &str, joint_names: &[String]) -> Option<Slot> {
    if name == "t" {
        return Some(Slot::Time);
    }
    for (j, joint) in joint_names.iter().enumerate() {
        let k = j + 1;
        let is =
            |prefix: &str| name == format!("{prefix}{k}") || name == format!("{prefix}_{joint}");
        if is("q") || name == joint {
            return Some(Slot::Q(j));
        }
        if is("qd") {
            return Some(Slot::Qd(j));
        }
        if is("qdd") {
            return Some(Slot::Qdd(j));
        }
        if is("tau") {
            return Some(Slot::Tau(j));
        }
    }
    None
}

/// Where each quantity is in a row: field index per slot.
struct Columns {
    /// The header's column names, in order.
    names: Vec<String>,
    time: usize,
    q: Vec<usize>,
    qd: Option<Vec<usize>>,
    qdd: Option<Vec<usize>>,
    tau: Vec<usize>,
}

impl Log {
    /// Reads and parses the log at `path` for joints named `joint_names` (in joint order).
    pub fn read(path: &Path, joint_names: &[String]) -> Result<Log, LogError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| LogError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Log::parse(&text, &file, joint_names)
    }

    /// Parses the text of a log; `file_name` is used in messages only.
    pub fn parse(text: &str, file_name: &str, joint_names: &[String]) -> Result<Log, LogError> {
        let at = |line: usize, column: usize, message: String| LogError::At {
            file: file_name.to_string(),
            line,
            column,
            message,
        };
        let mut lines = content_lines(text);
        let Some((header_line, header)) = lines.next() else {
            return Err(at(1, 1, "the log has no header row (t, q1…, tau1…)".into()));
        };
        let columns =
            header_columns(header, joint_names).map_err(|(c, m)| at(header_line, c, m))?;
        let dof = joint_names.len();
        let mut log = Log {
            file: file_name.to_string(),
            dof,
            time: Vec::new(),
            q: Vec::new(),
            qd: columns.qd.as_ref().map(|_| Vec::new()),
            qdd: columns.qdd.as_ref().map(|_| Vec::new()),
            tau: Vec::new(),
            lines: Vec::new(),
            time_columns: Vec::new(),
        };
        for (number, line) in lines {
            log.push_row(&columns, line, number)
                .map_err(|(c, m)| at(number, c, m))?;
        }
        if log.time.len() < MIN_SAMPLES {
            let (line, column) = (text.lines().count().max(1), 1);
            let message = format!(
                "the log has {} samples; at least {MIN_SAMPLES} are needed",
                log.time.len()
            );
            return Err(at(line, column, message));
        }
        Ok(log)
    }

    /// The number N of samples.
    pub fn samples(&self) -> usize {
        self.time.len()
    }

    /// Parses one data row and appends it; errors are (column, message).
    fn push_row(
        &mut self,
        columns: &Columns,
        line: &str,
        number: usize,
    ) -> Result<(), (usize, String)> {
        let row = fields(line);
        let count = columns.names.len();
        if row.len() != count {
            let column = match row.get(count) {
                Some(extra) => extra.column,
                None => line.chars().count() + 1,
            };
            let message = format!(
                "this row has {} fields, the header has {} ({})",
                row.len(),
                count,
                columns.names.join(",")
            );
            return Err((column, message));
        }
        let value = |i: usize| number_in(&row[i], &columns.names[i]);
        let t = value(columns.time)?;
        if let Some(&previous) = self.time.last() {
            if !(t > previous) {
                let message = format!(
                    "time {t} s does not follow the previous sample's {previous} s: time must strictly increase"
                );
                return Err((row[columns.time].column, message));
            }
        }
        for &i in &columns.q {
            self.q.push(value(i)?);
        }
        if let (Some(qd), Some(at)) = (self.qd.as_mut(), columns.qd.as_ref()) {
            for &i in at {
                qd.push(value(i)?);
            }
        }
        if let (Some(qdd), Some(at)) = (self.qdd.as_mut(), columns.qdd.as_ref()) {
            for &i in at {
                qdd.push(value(i)?);
            }
        }
        for &i in &columns.tau {
            self.tau.push(value(i)?);
        }
        self.time.push(t);
        self.lines.push(number);
        self.time_columns.push(row[columns.time].column);
        Ok(())
    }
}

/// A field's finite value; errors are (column, message) naming the column.
fn number_in(field: &Field<'_>, name: &str) -> Result<f64, (usize, String)> {
    if field.text.is_empty() {
        return Err((
            field.column,
            format!("column `{name}` is empty: expected a number"),
        ));
    }
    let value: f64 = field.text.parse().map_err(|_| {
        let message = format!("column `{name}`: `{}` is not a number", field.text);
        (field.column, message)
    })?;
    if !value.is_finite() {
        let message = format!("column `{name}`: `{}` is not a finite number", field.text);
        return Err((field.column, message));
    }
    Ok(value)
}

/// Reads the header: every required column found once; errors are (column, message).
fn header_columns(header: &str, joint_names: &[String]) -> Result<Columns, (usize, String)> {
    let dof = joint_names.len();
    let names = fields(header);
    let mut time = None;
    let (mut q, mut qd, mut qdd, mut tau) = (
        vec![None; dof],
        vec![None; dof],
        vec![None; dof],
        vec![None; dof],
    );
    for (i, field) in names.iter().enumerate() {
        let Some(slot) = slot_of(field.text, joint_names) else {
            continue;
        };
        let place = match slot {
            Slot::Time => &mut time,
            Slot::Q(j) => &mut q[j],
            Slot::Qd(j) => &mut qd[j],
            Slot::Qdd(j) => &mut qdd[j],
            Slot::Tau(j) => &mut tau[j],
        };
        if let Some(first) = *place {
            let first: &Field<'_> = &names[first];
            let message = format!(
                "column `{}` holds the same quantity as column `{}` at column {}",
                field.text, first.text, first.column
            );
            return Err((field.column, message));
        }
        *place = Some(i);
    }
    let mut missing = Vec::new();
    if time.is_none() {
        missing.push("t".to_string());
    }
    let required = |found: &[Option<usize>], prefix: &str, missing: &mut Vec<String>| {
        for (j, at) in found.iter().enumerate() {
            if at.is_none() {
                missing.push(format!("{prefix}{}", j + 1));
            }
        }
    };
    required(&q, "q", &mut missing);
    let optional = |found: &[Option<usize>], prefix: &str, missing: &mut Vec<String>| {
        if found.iter().any(Option::is_some) {
            required(found, prefix, missing);
        }
    };
    optional(&qd, "qd", &mut missing);
    optional(&qdd, "qdd", &mut missing);
    required(&tau, "tau", &mut missing);
    if !missing.is_empty() {
        return Err((1, missing_message(&missing, &names, joint_names)));
    }
    let all = |found: Vec<Option<usize>>| found.into_iter().collect::<Option<Vec<usize>>>();
    Ok(Columns {
        names: names.iter().map(|f| f.text.to_string()).collect(),
        time: time.unwrap_or_default(),
        q: all(q).unwrap_or_default(),
        qd: all(qd),
        qdd: all(qdd),
        tau: all(tau).unwrap_or_default(),
    })
}

/// "missing columns q2, tau2 (the header has t, q1, tau1; …)".
fn missing_message(missing: &[String], names: &[Field<'_>], joint_names: &[String]) -> String {
    let plural = if missing.len() == 1 { "" } else { "s" };
    let mut message = format!("missing column{plural} {}", missing.join(", "));
    let present: Vec<&str> = names.iter().map(|f| f.text).collect();
    let _ = write!(message, " (the header has {}", present.join(", "));
    if let Some(first) = joint_names.first() {
        let _ = write!(
            message,
            "; joint 1's position may also be `{first}` or `q_{first}`, its torque `tau_{first}`"
        );
    }
    message.push(')');
    message
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (1..=n).map(|k| format!("joint{k}")).collect()
    }

    fn error(text: &str, n: usize) -> String {
        Log::parse(text, "log.csv", &names(n))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn columns_in_any_order_with_comments_names_and_extra_columns() {
        let text = "# a comment\n\
                    tau_joint2, t ,q1,joint2,tau1,extra\n\
                    \n\
                    5, 0.0, 0.1, 0.2, 1.5, 9\n\
                    # between samples\n\
                    6, 0.001, 0.11, 0.21, 1.6, 9\n\
                    7, 0.002, 0.12, 0.22, 1.7, 9\n";
        let log = Log::parse(text, "log.csv", &names(2)).unwrap();
        assert_eq!(log.time, [0.0, 0.001, 0.002]);
        assert_eq!(log.q, [0.1, 0.2, 0.11, 0.21, 0.12, 0.22]);
        assert_eq!(log.tau, [1.5, 5.0, 1.6, 6.0, 1.7, 7.0]);
        assert_eq!((log.qd.clone(), log.qdd.clone()), (None, None));
        assert_eq!(log.lines, [4, 6, 7]);
        assert_eq!(log.time_columns, [4, 4, 4]);
    }

    #[test]
    fn velocities_and_accelerations_are_read_when_present() {
        let text = "t,q1,qd1,qdd1,tau1\n0,1,2,3,4\n1,5,6,7,8\n2,9,10,11,12\n";
        let log = Log::parse(text, "log.csv", &names(1)).unwrap();
        assert_eq!(log.qd, Some(vec![2.0, 6.0, 10.0]));
        assert_eq!(log.qdd, Some(vec![3.0, 7.0, 11.0]));
    }

    #[test]
    fn missing_columns_are_listed() {
        let message = error("t,q1,qd2,tau1\n", 2);
        assert!(
            message.starts_with("log.csv:1:1: missing columns q2, qd1, tau2"),
            "{message}"
        );
        assert!(
            message.contains("the header has t, q1, qd2, tau1"),
            "{message}"
        );
    }

    #[test]
    fn a_wrong_field_count_names_line_and_column() {
        let text = "# header next\nt,q1,tau1\n0,1,2\n1,2\n";
        assert_eq!(
            error(text, 1),
            "log.csv:4:4: this row has 2 fields, the header has 3 (t,q1,tau1)"
        );
        let text = "t,q1,tau1\n0,1,2,3\n";
        assert!(error(text, 1).starts_with("log.csv:2:7: this row has 4 fields"));
    }

    #[test]
    fn non_numbers_and_non_finite_values_name_their_column() {
        let text = "t,q1,tau1\n0,1,2\n1, x ,2\n";
        assert_eq!(
            error(text, 1),
            "log.csv:3:4: column `q1`: `x` is not a number"
        );
        let text = "t,q1,tau1\n0,1,2\n1,2,NaN\n";
        assert_eq!(
            error(text, 1),
            "log.csv:3:5: column `tau1`: `NaN` is not a finite number"
        );
        let text = "t,q1,tau1\n0,1,2\n1,-inf,3\n";
        assert_eq!(
            error(text, 1),
            "log.csv:3:3: column `q1`: `-inf` is not a finite number"
        );
        let text = "t,q1,tau1\n0,,2\n";
        assert_eq!(
            error(text, 1),
            "log.csv:2:3: column `q1` is empty: expected a number"
        );
    }

    #[test]
    fn time_must_strictly_increase() {
        let text = "q1,t,tau1\n0,0.0,0\n0,0.1,0\n0,0.1,0\n";
        let message = error(text, 1);
        assert!(
            message.starts_with("log.csv:4:3: time 0.1 s does not follow"),
            "{message}"
        );
    }

    #[test]
    fn too_few_samples_and_no_header_are_errors() {
        let message = error("t,q1,tau1\n0,0,0\n1,0,0\n", 1);
        assert!(
            message.contains("the log has 2 samples; at least 3"),
            "{message}"
        );
        assert!(error("# only a comment\n", 1).starts_with("log.csv:1:1: the log has no header"));
    }

    #[test]
    fn a_column_given_twice_is_an_error() {
        let message = error("t,q1,joint1,tau1\n", 1);
        assert_eq!(
            message,
            "log.csv:1:6: column `joint1` holds the same quantity as column `q1` at column 3"
        );
    }

    #[test]
    fn reading_a_missing_file_names_it() {
        let message = Log::read(Path::new("/nonexistent/log.csv"), &names(1)).unwrap_err();
        assert!(message
            .to_string()
            .starts_with("/nonexistent/log.csv: cannot read the log"));
    }
}
