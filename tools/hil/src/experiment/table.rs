//! A result table: per row a label and, per column, the firmware's value beside the host's.
//! One value, rendered two ways: as the runner's text (fixed-width columns, the host in
//! brackets) and as the report's Markdown (the same cells, a column the report leaves out
//! skipped).

use std::fmt::Write as _;

/// How a column's numbers are written.
#[derive(Clone, Copy, Debug)]
pub struct Format {
    /// Decimals.
    pub decimals: usize,
    /// Width in the text table (right-aligned); 0 in Markdown.
    pub width: usize,
}

/// A column of a result table.
#[derive(Clone, Debug)]
pub struct Column {
    /// Its heading in Markdown.
    pub heading: &'static str,
    /// Its numbers in the text.
    pub text: Format,
    /// Its decimals in Markdown; `None`: the report does not show the column.
    pub markdown: Option<usize>,
}

impl Column {
    /// A column of `decimals` in a field `width` wide in the text, and of `markdown`
    /// decimals in the report.
    pub fn new(
        heading: &'static str,
        decimals: usize,
        width: usize,
        markdown: Option<usize>,
    ) -> Column {
        Column {
            heading,
            text: Format { decimals, width },
            markdown,
        }
    }

    /// A distance in centimetres: three decimals, seven characters wide in the text.
    pub fn centimetres(heading: &'static str) -> Column {
        Column::new(heading, 3, 7, Some(3))
    }
}

/// How the text table lays out a row: the label padded to `label_width`, then `gap`, then
/// per cell a space, "firmware [host]" and `trail`.
#[derive(Clone, Copy, Debug)]
pub struct TextLayout {
    /// The width the label is padded to (left-aligned).
    pub label_width: usize,
    /// After the label.
    pub gap: &'static str,
    /// After each cell.
    pub trail: &'static str,
}

/// One row: its label and one (firmware, host) pair per column; `None` is a value that does
/// not exist (a step that never rises), written "—".
#[derive(Clone, Debug)]
pub struct Row {
    /// The row's label (a joint, a waypoint).
    pub label: String,
    /// Per column, the firmware's value and the host's.
    pub cells: Vec<[Option<f64>; 2]>,
}

/// A result table, firmware beside host.
#[derive(Clone, Debug)]
pub struct Table {
    /// The first column's heading (Markdown).
    pub label: &'static str,
    /// The columns after the label.
    pub columns: Vec<Column>,
    /// The rows.
    pub rows: Vec<Row>,
}

/// A value with `decimals`, "—" when it does not exist, right-aligned to `width`.
fn number(v: Option<f64>, Format { decimals, width }: Format) -> String {
    let s = v.map_or_else(|| "—".to_string(), |v| format!("{v:.decimals$}"));
    format!("{s:>width$}")
}

impl Table {
    /// The rows as text, one line each (the caller writes the heading).
    pub fn text(&self, layout: TextLayout) -> String {
        let mut out = String::new();
        for row in &self.rows {
            let _ = write!(
                out,
                "{:<width$}{}",
                row.label,
                layout.gap,
                width = layout.label_width
            );
            for (c, [firmware, host]) in self.columns.iter().zip(&row.cells) {
                let _ = write!(
                    out,
                    " {} [{}]{}",
                    number(*firmware, c.text),
                    number(*host, c.text),
                    layout.trail
                );
            }
            out.push('\n');
        }
        out
    }

    /// The table as Markdown, heading included; the columns without Markdown decimals left
    /// out.
    pub fn markdown(&self) -> String {
        let shown: Vec<(usize, &Column, usize)> = self
            .columns
            .iter()
            .enumerate()
            .filter_map(|(k, c)| c.markdown.map(|d| (k, c, d)))
            .collect();
        let mut out = format!("| {} |", self.label);
        for (_, c, _) in &shown {
            let _ = write!(out, " {} |", c.heading);
        }
        out.push_str("\n|---|");
        for _ in &shown {
            out.push_str("---|");
        }
        out.push('\n');
        for row in &self.rows {
            let _ = write!(out, "| {} |", row.label);
            for &(k, _, decimals) in &shown {
                let [firmware, host] = row.cells[k];
                let f = Format { decimals, width: 0 };
                let _ = write!(out, " {} [{}] |", number(firmware, f), number(host, f));
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        Table {
            label: "joint",
            columns: vec![
                Column {
                    heading: "rise (s)",
                    text: Format {
                        decimals: 3,
                        width: 7,
                    },
                    markdown: Some(2),
                },
                Column {
                    heading: "peak (N·m)",
                    text: Format {
                        decimals: 3,
                        width: 6,
                    },
                    markdown: None,
                },
            ],
            rows: vec![Row {
                label: "θ1".into(),
                cells: vec![[Some(0.25), None], [Some(1.5), Some(1.25)]],
            }],
        }
    }

    #[test]
    fn one_table_renders_as_text_and_as_markdown() {
        let t = table();
        let layout = TextLayout {
            label_width: 0,
            gap: " ",
            trail: "",
        };
        assert_eq!(t.text(layout), "θ1    0.250 [      —]  1.500 [ 1.250]\n");
        assert_eq!(
            t.markdown(),
            "| joint | rise (s) |\n|---|---|\n| θ1 | 0.25 [—] |\n"
        );
    }
}
