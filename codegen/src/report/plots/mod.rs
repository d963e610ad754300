//! SVG plots of the experiments (plotters, rendered to strings).
//!
//! Every plot is a pure function of its data: no timestamps, no randomness, so the same model
//! gives byte-identical SVG. Traces are decimated for display ([`decimate`]) to at most
//! [`MAX_POINTS`] points, which keeps each SVG under [`MAX_SVG_BYTES`]; non-finite samples are
//! dropped, so no `NaN` reaches the file.
//!
//! One file per figure: [`step`] (Figures 7 and 8), [`path`] (Figure 9), [`errors`] (the
//! waypoint errors), [`tradeoff`]; this module holds what they share (palette, ranges,
//! labels, the legend); [`decimate`] thins the traces.

mod decimate;
mod errors;
mod path;
mod step;
mod tradeoff;

pub use decimate::decimate;
pub use errors::waypoint_errors;
pub use path::waypoint_plot;
pub use step::step_comparison;
pub use tradeoff::tradeoff_plot;

use plotters::coord::Shift;
use plotters::prelude::*;

/// Most points drawn for one trace (one polyline).
pub const MAX_POINTS: usize = 2000;

/// Largest SVG a plot of the report may be (bytes).
pub const MAX_SVG_BYTES: usize = 300_000;

/// Ten distinguishable colours (the tab10 palette); more series cycle through them.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of the requirement line of the error chart.
const REQUIREMENT: RGBColor = RGBColor(200, 0, 0);

fn color(k: usize) -> RGBColor {
    COLORS[k % COLORS.len()]
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// The smallest of 1, 2, 2.5, 5 × 10^k that is ≥ v (v > 0).
fn nice_ceil(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&c| c >= v * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// (lo, hi) of the finite values, padded by 8 % (at least 1e-3); (0, 1) when there are none.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

/// A number for a label: at most `digits` decimals, trailing zeros dropped, no "-0".
fn short(v: f64, digits: usize) -> String {
    let s = format!("{:.*}", digits, v + 0.0);
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The fill of a legend strip's frame: every legend of the report is drawn outside the
/// plotting areas, in a strip framed with this colour (the tests find it by it).
pub const LEGEND_FILL: RGBColor = RGBColor(250, 250, 250);

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
enum Key {
    /// A solid line of this colour.
    Line(RGBColor),
    /// A black dashed line (a reference).
    Dashed,
    /// A black circle (a waypoint).
    Marker,
    /// A filled box of this colour (a bar).
    Bar(RGBColor),
}

/// The height of one row of a legend strip (px).
const LEGEND_ROW: i32 = 24;

/// The width (px) of a legend label.
fn text_width(area: &DrawingArea<SVGBackend<'_>, Shift>, label: &str) -> i32 {
    let style = TextStyle::from(("sans-serif", 13).into_font());
    area.estimate_text_size(label, &style)
        .map_or(8 * label.chars().count() as i32, |s| s.0 as i32)
}

/// The entries' positions in rows across `width` px: (x, row) of each entry's key.
fn legend_layout(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Key)],
    width: i32,
) -> Vec<(i32, i32)> {
    let (mut x, mut row) = (10, 0);
    let mut at = Vec::new();
    for (label, _) in entries {
        let w = 28 + text_width(area, label) + 18;
        if x > 10 && x + w > width - 10 {
            (x, row) = (10, row + 1);
        }
        at.push((x, row));
        x += w;
    }
    at
}

/// Rows a legend strip of `entries` needs across `width` px.
fn legend_rows(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Key)],
    width: i32,
) -> i32 {
    legend_layout(area, entries, width)
        .last()
        .map_or(0, |&(_, row)| row + 1)
}

/// Draws a legend strip on `area` (which holds no plot): the entries in rows, in a frame
/// filled with [`LEGEND_FILL`]. A legend outside the plots never covers data.
fn legend_strip(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Key)],
) -> Result<(), String> {
    let (w, _) = area.dim_in_pixel();
    let layout = legend_layout(area, entries, w as i32);
    let rows = layout.last().map_or(0, |&(_, row)| row + 1);
    let right = layout
        .iter()
        .zip(entries)
        .map(|(&(x, _), (label, _))| x + 28 + text_width(area, label))
        .max()
        .unwrap_or(10);
    area.draw(&Rectangle::new(
        [(4, 2), (right + 8, rows * LEGEND_ROW + 4)],
        LEGEND_FILL.filled(),
    ))
    .map_err(err)?;
    area.draw(&Rectangle::new(
        [(4, 2), (right + 8, rows * LEGEND_ROW + 4)],
        BLACK.stroke_width(1),
    ))
    .map_err(err)?;
    let font = ("sans-serif", 13).into_font();
    for (&(x, row), (label, key)) in layout.iter().zip(entries) {
        let y = row * LEGEND_ROW + 3 + LEGEND_ROW / 2;
        match *key {
            Key::Line(c) => area.draw(&PathElement::new(
                vec![(x, y), (x + 20, y)],
                c.stroke_width(2),
            )),
            Key::Dashed => area
                .draw(&PathElement::new(
                    vec![(x, y), (x + 8, y)],
                    BLACK.stroke_width(1),
                ))
                .and_then(|()| {
                    area.draw(&PathElement::new(
                        vec![(x + 12, y), (x + 20, y)],
                        BLACK.stroke_width(1),
                    ))
                }),
            Key::Marker => area.draw(&Circle::new((x + 10, y), 4, BLACK.stroke_width(2))),
            Key::Bar(c) => area.draw(&Rectangle::new(
                [(x + 3, y - 5), (x + 17, y + 5)],
                c.filled(),
            )),
        }
        .map_err(err)?;
        area.draw(&Text::new(
            label.clone(),
            (x + 28, y),
            font.clone()
                .into_text_style(area)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// The height (px) of a legend strip of `entries` across `area`'s width, margins included.
fn legend_height(area: &DrawingArea<SVGBackend<'_>, Shift>, entries: &[(String, Key)]) -> u32 {
    let (w, _) = area.dim_in_pixel();
    (legend_rows(area, entries, w as i32) * LEGEND_ROW + 10) as u32
}

/// The label drawn beside waypoint `k` (0-based): its name, prefixed by its number 1, 2, …
/// unless the name already starts with that number.
pub fn waypoint_label(k: usize, name: &str) -> String {
    let number = (k + 1).to_string();
    match name.strip_prefix(&number) {
        Some(rest) if !rest.starts_with(|c: char| c.is_ascii_digit()) => name.to_string(),
        _ if name.is_empty() => number,
        _ => format!("{number} {name}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_labels_never_give_nan() {
        assert_eq!(range(std::iter::empty()), (0.0, 1.0));
        assert_eq!(range([f64::NAN, f64::INFINITY].into_iter()), (0.0, 1.0));
        let (lo, hi) = range([2.0, 2.0].into_iter());
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(short(-0.0001, 1), "0");
        assert_eq!(short(90.0, 1), "90");
        assert_eq!(short(1.25, 3), "1.25");
        assert_eq!(waypoint_label(1, "2 pick"), "2 pick");
        assert_eq!(waypoint_label(0, "1"), "1");
        assert_eq!(waypoint_label(0, "home"), "1 home");
        assert_eq!(waypoint_label(0, "12"), "1 12");
        assert_eq!(waypoint_label(2, ""), "3");
    }
}
