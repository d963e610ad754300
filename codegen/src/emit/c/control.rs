//! The controller in a C header: the accessors of its constant tables (the gain, the
//! operating point, the gain table), the sample period, and for the feedforward law the
//! cached reference (`set_reference`, `control_reference`).
//!
//! Tables live in function-local statics behind inline accessors that copy them out: a
//! header-only library then has no unused file-scope objects, each table is stored once,
//! and on the AVR the tables stay in flash (`{UPPER}_TABLE` is PROGMEM there, copied with
//! memcpy_P) instead of taking the Uno's 2 KB of RAM.

use std::fmt::Write as _;

use super::Printer;
use crate::control::emitted::ControlConstants;
use crate::emit::c_comment_text;

/// One table accessor, `{model}_{name}([int i, ]real dest[len])`: copies `len` entries into
/// `dest`, entry i of the table when `indexed`.
struct Table<'a> {
    doc: &'a str,
    name: &'a str,
    dest: &'a str,
    len: usize,
    indexed: bool,
    values: Vec<f64>,
}

/// The entries of an N×2N gain, row-major.
fn row_major(k: &nalgebra::DMatrix<f64>, n: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|i| (0..2 * n).map(move |j| k[(i, j)]))
        .collect()
}

impl Printer {
    /// The gain, operating point and holding input accessors, the sample period, and the
    /// gain table when the controller has one.
    pub(super) fn control_constants(&self, c: &ControlConstants, n: usize, out: &mut String) {
        let rows = 2 * n;
        self.table(out, Table {
            doc: &format!("Copies the LQR gain K, {n}×{rows} row-major (N·m per rad, per rad/s), into k: discrete-time, weights `{}`, T = {} s, at q* ({}).", c.weights, c.period, c.law.label()),
            name: "gain",
            dest: "k",
            len: n * rows,
            indexed: false,
            values: row_major(&c.gain, n),
        });
        self.table(
            out,
            Table {
                doc: "Copies the operating point q* (rad) of the design into q; q̇* = 0.",
                name: "q_star",
                dest: "q",
                len: n,
                indexed: false,
                values: c.q_star.to_vec(),
            },
        );
        self.table(
            out,
            Table {
                doc: "Copies the holding input u* = G(q*) (N·m) into u.",
                name: "u_star",
                dest: "u",
                len: n,
                indexed: false,
                values: c.u_star.to_vec(),
            },
        );
        let period = self.name("SAMPLE_PERIOD");
        self.range.at(format!("macro `{period}`"));
        let _ = writeln!(
            out,
            "/** Control period (s) the gains are designed for. */\n#define {period} {}\n",
            self.literal(c.period)
        );
        if !c.table.is_empty() {
            self.gain_table(c, n, out);
        }
    }

    /// The gain table: its size and, per entry, the joint targets and the gain.
    fn gain_table(&self, c: &ControlConstants, n: usize, out: &mut String) {
        let rows = 2 * n;
        let size = self.name("GAIN_TABLE_SIZE");
        let e = c.table.len();
        let names = c
            .table
            .iter()
            .map(|t| t.0.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(
            out,
            "/** Entries of the gain table: the waypoints {}. */\n#define {size} {e}\n",
            c_comment_text(&names)
        );
        self.table(
            out,
            Table {
                doc: &format!(
                    "Copies the joint targets (rad) of gain-table entry i (0 ≤ i < {size}) into q."
                ),
                name: "gain_table_q",
                dest: "q",
                len: n,
                indexed: true,
                values: c.table.iter().flat_map(|t| t.1.iter().copied()).collect(),
            },
        );
        self.table(out, Table {
            doc: &format!(
                "Copies the gain (row-major {n}×{rows}) designed at gain-table entry i (weights `{}`) into k.",
                c.table_weights
            ),
            name: "gain_table",
            dest: "k",
            len: n * rows,
            indexed: true,
            values: c.table.iter().flat_map(|t| row_major(&t.2, n)).collect(),
        });
    }

    /// One table accessor (see [`Table`]).
    fn table(&self, out: &mut String, t: Table<'_>) {
        let real = self.real();
        let len = t.len;
        let (index, source) = if t.indexed {
            ("int i, ", format!("table + {len} * i"))
        } else {
            ("", "table".to_string())
        };
        let _ = writeln!(out, "/** {} */", c_comment_text(t.doc));
        let _ = writeln!(
            out,
            "static inline void {}({index}{real} {}[{len}]) {{",
            self.name(t.name),
            t.dest
        );
        self.range.at(format!("function `{}`", t.name));
        let entries = t.values.len();
        let values = t
            .values
            .into_iter()
            .map(|x| self.literal(x))
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(
            out,
            "    static const {real} table[{entries}] {} = {{{values}}};",
            self.name("TABLE")
        );
        let _ = writeln!(
            out,
            "    {}({}, {source}, sizeof({real}) * {len});\n}}\n",
            self.name("COPY_TABLE"),
            t.dest
        );
    }

    /// The feedforward law's cached reference: the struct, `set_reference` (the only
    /// trigonometry of the controller) and `control_reference` (one tick).
    pub(super) fn reference(&self, n: usize, out: &mut String) {
        let real = self.real();
        let reference = self.name("reference");
        let (set, control) = (self.name("set_reference"), self.name("control_reference"));
        let (feedforward, tick) = (self.name("control_feedforward"), self.name("control_tick"));
        let _ = writeln!(
            out,
            "/** A reference x_ref = [q_ref; q̇_ref] with its feedforward G(q_ref) cached. */"
        );
        let _ = writeln!(
            out,
            "typedef struct {{
    {real} x_ref[{}];
    {real} g_ref[{n}];
}} {reference};
",
            2 * n
        );
        let _ = writeln!(
            out,
            "/** Sets a reference and caches G(q_ref): the only trigonometry of the controller. */"
        );
        let _ = writeln!(
            out,
            "static inline void {set}({reference} *r, const {real} x_ref[{}]) {{",
            2 * n
        );
        let _ = writeln!(
            out,
            "    int i;
    for (i = 0; i < {}; ++i) r->x_ref[i] = x_ref[i];",
            2 * n
        );
        let _ = writeln!(
            out,
            "    {feedforward}(x_ref, r->g_ref);
}}
"
        );
        let _ = writeln!(out, "/** One control tick for the measured x = [q; q̇]: u = G(q_ref) − K (x − x_ref), no trigonometry. */");
        let _ = writeln!(out, "static inline void {control}(const {reference} *r, const {real} x[{}], {real} u[{n}]) {{", 2 * n);
        let _ = writeln!(
            out,
            "    {tick}(x, r->x_ref, r->g_ref, u);
}}
"
        );
    }
}
