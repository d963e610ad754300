//! The waypoint error chart: per axis, the error at each waypoint of each run against the
//! requirement.

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::types::{RangedCoordf64, RangedCoordi32};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{color, err, legend_height, legend_strip, short, waypoint_label, Key, REQUIREMENT};
use crate::control::experiments::WaypointExperiment;

/// What every panel of the error chart shares: the waypoints' labels, the y range and the
/// requirement line.
struct ErrorScale {
    /// One label per waypoint ([`waypoint_label`]).
    labels: Vec<String>,
    /// The top of the y axis (cm).
    y_hi: f64,
    /// The requirement (cm).
    requirement_cm: f64,
    /// The requirement line's label.
    requirement_label: String,
}

/// Width of one waypoint's slot on the error chart's x axis: thousandths of a slot (integer,
/// since plotters formats its labels), waypoint k in [1000 k, 1000 (k + 1)), its label at the
/// slot's centre.
const SLOT: i32 = 1000;

/// An error in cm, 0 when it is not finite (a bar must have a height).
fn error_cm(v: f64) -> f64 {
    if v.is_finite() {
        v * 100.0
    } else {
        0.0
    }
}

/// One panel of the error chart: the error in `axis` at each waypoint, one bar per run, the
/// value above each bar, and the requirement line.
fn error_panel(
    panel: &DrawingArea<SVGBackend<'_>, Shift>,
    axis: usize,
    runs: &[(&str, &WaypointExperiment)],
    scale: &ErrorScale,
) -> Result<(), String> {
    let name = ["x", "y", "z"][axis];
    let n = scale.labels.len();
    let slots = n.max(1) as i32;
    let keys: Vec<i32> = (0..slots).map(|k| k * SLOT + SLOT / 2).collect();
    let mut chart = ChartBuilder::on(panel)
        .caption(format!("error in {name}"), ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((0..slots * SLOT).with_key_points(keys), 0.0..scale.y_hi)
        .map_err(err)?;
    let label_of = |v: &i32| {
        usize::try_from(v.div_euclid(SLOT))
            .ok()
            .and_then(|k| scale.labels.get(k).cloned())
            .unwrap_or_default()
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .max_light_lines(1)
        .x_desc("waypoint")
        .y_desc(format!("|error in {name}| (cm)"))
        .x_label_formatter(&label_of)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    let width = (SLOT * 7 / 10) / runs.len().max(1) as i32;
    for (ri, (_, e)) in runs.iter().enumerate() {
        let c = color(ri);
        let bar = |k: usize, r: &crate::control::experiments::WaypointRow| {
            let x0 = k as i32 * SLOT + SLOT * 15 / 100 + ri as i32 * width;
            (x0, error_cm(r.error()[axis]))
        };
        chart
            .draw_series(e.rows.iter().take(n).enumerate().map(|(k, r)| {
                let (x0, v) = bar(k, r);
                Rectangle::new([(x0, 0.0), (x0 + width, v)], c.filled())
            }))
            .map_err(err)?;
        // The value above each bar (read upwards), so that an error too small to
        // see as a bar still reads "0.000".
        let font = ("sans-serif", 10)
            .into_font()
            .transform(FontTransform::Rotate270)
            .into_text_style(panel)
            .pos(Pos::new(HPos::Left, VPos::Center));
        chart
            .draw_series(e.rows.iter().take(n).enumerate().map(|(k, r)| {
                let (x0, v) = bar(k, r);
                EmptyElement::at((x0 + width / 2, v))
                    + Text::new(format!("{v:.3}"), (0, -3), font.clone())
            }))
            .map_err(err)?;
    }
    requirement_line(&mut chart, scale, slots)
}

/// A panel of the error chart.
type ErrorChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<WithKeyPoints<RangedCoordi32>, RangedCoordf64>>;

/// The requirement across an error panel of `slots` waypoints, labelled at its left end.
fn requirement_line(
    chart: &mut ErrorChart<'_, '_>,
    scale: &ErrorScale,
    slots: i32,
) -> Result<(), String> {
    let requirement = scale.requirement_cm;
    chart
        .draw_series(LineSeries::new(
            [(0, requirement), (slots * SLOT, requirement)],
            REQUIREMENT.stroke_width(2),
        ))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Text::new(
            scale.requirement_label.clone(),
            (SLOT / 20, requirement),
            ("sans-serif", 12)
                .into_font()
                .color(&REQUIREMENT)
                .pos(Pos::new(HPos::Left, VPos::Bottom)),
        )))
        .map_err(err)?;
    Ok(())
}

/// The per-waypoint error chart: for each axis a panel with, per waypoint, the error
/// |reached − reference| in cm of each run (e.g. nominal and disturbed) as bars side by side,
/// against a labelled line at `requirement` (m), e.g. the paper's 1 cm.
pub fn waypoint_errors(
    runs: &[(&str, &WaypointExperiment)],
    requirement: f64,
) -> Result<String, String> {
    let first = runs.first().ok_or("no waypoint runs to plot")?.1;
    let labels: Vec<String> = first
        .rows
        .iter()
        .enumerate()
        .map(|(k, r)| waypoint_label(k, &r.name))
        .collect();
    let requirement_cm = requirement * 100.0;
    let worst = runs
        .iter()
        .flat_map(|(_, e)| e.rows.iter().flat_map(|r| r.error()))
        .map(error_cm)
        .fold(0.0, f64::max);
    let scale = ErrorScale {
        labels,
        // Headroom above the tallest bar for its value, read upwards.
        y_hi: (worst.max(requirement_cm) * 1.4).max(1e-3),
        requirement_cm,
        requirement_label: format!("requirement: ≤ {} cm", short(requirement_cm, 3)),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1260, 490)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                "Error at each waypoint, per axis (at the end of its hold)",
                ("sans-serif", 20),
            )
            .map_err(err)?;
        let mut entries: Vec<(String, Key)> = runs
            .iter()
            .enumerate()
            .map(|(k, (label, _))| (label.to_string(), Key::Bar(color(k))))
            .collect();
        entries.push((scale.requirement_label.clone(), Key::Line(REQUIREMENT)));
        let (strip, panels) = root.split_vertically(legend_height(&root, &entries));
        legend_strip(&strip, &entries)?;
        for (axis, panel) in panels.split_evenly((1, 3)).iter().enumerate() {
            error_panel(panel, axis, runs, &scale)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}
