//! SVG plots of the experiments (plotters, rendered to strings).
//!
//! Every plot is a pure function of its data: no timestamps, no randomness, so the same model
//! gives byte-identical SVG. Traces are decimated for display ([`decimate`]) to at most
//! [`MAX_POINTS`] points, which keeps each SVG under [`MAX_SVG_BYTES`]; non-finite samples are
//! dropped, so no `NaN` reaches the file.

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::types::{RangedCoordf64, RangedCoordi32};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::control::experiments::{StepExperiment, WaypointExperiment};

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

/// Reduces a trace to at most `max_points` points for display, keeping its shape honest:
/// **min/max per bucket** (M4). The samples are cut into consecutive buckets of equal sample
/// count (equal time, for a trace sampled at a fixed period); each bucket keeps its first and
/// last sample and the samples where each plotted coordinate is smallest and largest, in their
/// original order. Every peak and dip of the original — the first-tick torque spike, an
/// overshoot, encoder chatter — is therefore drawn at its true value, and the line covers the
/// pixels the full trace would. For a time series (x non-decreasing) the x extremes are the
/// first and last samples, so a bucket keeps at most 4 points; for a path in the plane (both
/// coordinates vary) at most 6.
///
/// A bucket's first sample is the neighbour of the previous bucket's last; it is dropped when
/// each of its coordinates lies between those of the points before and after it in the output
/// (the segment joining them passes through its values, so no extreme is lost). A smooth
/// monotone stretch then keeps one point per bucket, so the number of buckets is chosen as the
/// largest of `max_points / k`, k = 1, 2, …, whose output fits the budget (k = 4 or 6 always
/// fits): fine buckets where the trace is smooth, no zig-zag from pixel rounding. Non-finite
/// points are dropped first; traces already within the budget are returned unchanged.
pub fn decimate(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if finite.len() <= max_points {
        return finite;
    }
    let time_series = finite.windows(2).all(|w| w[0].0 <= w[1].0);
    let per_bucket = if time_series { 4 } else { 6 };
    let mut out = Vec::new();
    for k in 1..=per_bucket {
        out = buckets(&finite, (max_points / k).max(1), time_series);
        if out.len() <= max_points {
            break;
        }
    }
    out
}

/// One pass of [`decimate`] with `buckets` buckets (at most 4 or 6 points each).
fn buckets(finite: &[(f64, f64)], buckets: usize, time_series: bool) -> Vec<(f64, f64)> {
    type Key = fn(&(f64, f64)) -> f64;
    let n = finite.len();
    // (point, whether it is kept only as a bucket's first sample)
    let mut kept: Vec<((f64, f64), bool)> = Vec::new();
    let mut keep = Vec::with_capacity(6);
    let keys: &[Key] = if time_series {
        &[|p| p.1]
    } else {
        &[|p| p.0, |p| p.1]
    };
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, (b + 1) * n / buckets);
        if lo == hi {
            continue;
        }
        let slice = &finite[lo..hi];
        let last = slice.len() - 1;
        keep.clear();
        keep.extend([0, last]);
        for &key in keys {
            let (mut min, mut max) = (0, 0);
            for (i, p) in slice.iter().enumerate() {
                if key(p) < key(&slice[min]) {
                    min = i;
                }
                if key(p) > key(&slice[max]) {
                    max = i;
                }
            }
            // An extreme equal to the first or last value is already drawn by that point.
            for i in [min, max] {
                if key(&slice[i]) != key(&slice[0]) && key(&slice[i]) != key(&slice[last]) {
                    keep.push(i);
                }
            }
        }
        keep.sort_unstable();
        keep.dedup();
        kept.extend(keep.iter().map(|&i| (slice[i], b > 0 && i == 0)));
    }
    let between = |v: f64, a: f64, b: f64| a.min(b) <= v && v <= a.max(b);
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(kept.len());
    for (k, &(p, bucket_start)) in kept.iter().enumerate() {
        if bucket_start {
            if let (Some(&before), Some(&(after, _))) = (out.last(), kept.get(k + 1)) {
                let (before, after): ((f64, f64), (f64, f64)) = (before, after);
                if between(p.0, before.0, after.0) && between(p.1, before.1, after.1) {
                    continue;
                }
            }
        }
        out.push(p);
    }
    out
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

/// Draws the legend box of a chart.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.85))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(err)
}
/// The time axis of a step plot.
struct StepWindow {
    /// The longest run (s).
    t_max: f64,
    /// The slowest set's 2 % settling time (s), none when a set has not settled in the run.
    settled: Option<f64>,
    /// The window shown (s).
    t_show: f64,
}

impl StepWindow {
    /// 1.5 × the slowest 2 % settling time of the sets (rounded up to a round number), or the
    /// whole run when a set has not settled in it.
    fn of(experiments: &[&StepExperiment], j: usize) -> StepWindow {
        let t_max = experiments
            .iter()
            .filter_map(|e| e.runs[j].t.last().copied())
            .filter(|t| t.is_finite() && *t > 0.0)
            .fold(0.0, f64::max);
        let t_max = if t_max > 0.0 { t_max } else { 1.0 };
        let settled = experiments
            .iter()
            .map(|e| e.metrics.get(j).and_then(|m| m.settling_time))
            .try_fold(0.0, |acc: f64, t| {
                t.filter(|t| t.is_finite()).map(|t| acc.max(t))
            });
        let t_show = match settled {
            Some(t) if t > 0.0 && nice_ceil(1.5 * t) < t_max => nice_ceil(1.5 * t),
            _ => t_max,
        };
        StepWindow {
            t_max,
            settled,
            t_show,
        }
    }
}

/// One decimated trace per weight set of joint `j`'s run within the window: `value(e, i)`
/// at sample i against time.
fn step_traces(
    experiments: &[&StepExperiment],
    j: usize,
    t_show: f64,
    value: &dyn Fn(&StepExperiment, usize) -> f64,
) -> Vec<Vec<(f64, f64)>> {
    experiments
        .iter()
        .map(|e| {
            let run = &e.runs[j];
            let pts: Vec<(f64, f64)> = (0..run.t.len().min(run.q.len()).min(run.u.len()))
                .take_while(|&i| run.t[i] <= t_show)
                .map(|i| (run.t[i], value(e, i)))
                .collect();
            decimate(&pts, MAX_POINTS)
        })
        .collect()
}

/// The lines under a step plot's title: which joints hold where, and the window shown.
fn step_notes(first: &StepExperiment, j: usize, w: &StepWindow) -> Vec<String> {
    let n = first.targets[j].len();
    let held: Vec<String> = (0..n)
        .filter(|&k| k != j)
        .map(|k| format!("θ{}", k + 1))
        .collect();
    let held_at: Vec<String> = (0..n)
        .filter(|&k| k != j)
        .map(|k| format!("{}°", short(first.targets[j][k].to_degrees(), 1)))
        .collect();
    let mut notes = Vec::new();
    if !held.is_empty() {
        notes.push(format!(
            "θ{} steps in its own run; {} hold at {} (the operating point)",
            j + 1,
            held.join(", "),
            held_at.join(", ")
        ));
    }
    if w.t_show < w.t_max {
        notes.push(format!(
            "the first {} s of the {} s run: every set is within 2 % of the step by {} s",
            short(w.t_show, 3),
            short(w.t_max, 3),
            short((w.settled.unwrap_or(w.t_max) * 100.0).ceil() / 100.0, 2)
        ));
    }
    notes
}

/// A chart of a value against time on an SVG area.
type TimeChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A step plot's panel over `0..t_show` × `lo..hi` on `area`, its mesh drawn.
fn time_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    t_show: f64,
    (lo, hi): (f64, f64),
    y_desc: String,
) -> Result<TimeChart<'a, 'b>, String> {
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_show, lo..hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_desc)
        .max_light_lines(2)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// One line per weight set, labelled with the set's name.
fn set_lines(
    chart: &mut TimeChart<'_, '_>,
    experiments: &[&StepExperiment],
    traces: &[Vec<(f64, f64)>],
) -> Result<(), String> {
    for (k, (e, pts)) in experiments.iter().zip(traces).enumerate() {
        let c = color(k);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(err)?
            .label(e.weights.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    Ok(())
}

/// The top panel of a step plot: joint `j`'s angle per set, the step target dashed.
fn step_angle_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    experiments: &[&StepExperiment],
    angles: &[Vec<(f64, f64)>],
    j: usize,
    t_show: f64,
    (start, target): (f64, f64),
) -> Result<(), String> {
    let range = range(angles.iter().flatten().map(|p| p.1).chain([start, target]));
    let mut chart = time_chart(area, t_show, range, format!("θ{} (deg)", j + 1))?;
    let reference = ShapeStyle::from(&BLACK).stroke_width(1);
    chart
        .draw_series(DashedLineSeries::new(
            [(0.0, target), (t_show, target)],
            6,
            4,
            reference,
        ))
        .map_err(err)?
        .label(format!("reference: step target {}°", short(target, 1)))
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (7, 0)], reference)
                + PathElement::new(vec![(11, 0), (18, 0)], reference)
        });
    set_lines(&mut chart, experiments, angles)?;
    chart
        .draw_series(std::iter::once(Text::new(
            format!("target {}°", short(target, 1)),
            (t_show, target),
            ("sans-serif", 13)
                .into_font()
                .into_text_style(area)
                .pos(Pos::new(HPos::Right, VPos::Bottom)),
        )))
        .map_err(err)?;
    legend(&mut chart, SeriesLabelPosition::LowerRight)
}

/// The paper's Figures 7 and 8 for one joint: the step of joint `joint` (0-based) under every
/// weight set in `experiments`, overlaid — the joint angle over time with the step target
/// marked (top) and the joint's torque over time (bottom). Each joint steps in its own run of
/// the step test while the other joints hold at the operating point; the caption says so.
pub fn step_comparison(experiments: &[&StepExperiment], joint: usize) -> Result<String, String> {
    let first = experiments.first().ok_or("no step experiments to plot")?;
    if experiments
        .iter()
        .any(|e| joint >= e.runs.len() || joint >= e.targets.len())
    {
        return Err(format!("no step run of joint {}", joint + 1));
    }
    let j = joint;
    let start = first.starts[j][j].to_degrees();
    let target = first.targets[j][j].to_degrees();
    let window = StepWindow::of(experiments, j);
    let t_show = window.t_show;
    // Decimated traces, one per weight set: angle (deg) and torque (N·m) against time.
    let angles = step_traces(experiments, j, t_show, &|e, i| {
        e.runs[j].q[i][j].to_degrees()
    });
    let torques = step_traces(experiments, j, t_show, &|e, i| e.runs[j].u[i][j]);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 780)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut root = root
            .titled(
                &format!(
                    "Step of θ{}: {}° → {}°, every weight set ({})",
                    j + 1,
                    short(start, 1),
                    short(target, 1),
                    first.law.label()
                ),
                ("sans-serif", 20),
            )
            .map_err(err)?;
        for note in &step_notes(first, j, &window) {
            root = root.titled(note, ("sans-serif", 15)).map_err(err)?;
        }
        let (top, bottom) = root.split_vertically(380);
        step_angle_panel(&top, experiments, &angles, j, t_show, (start, target))?;
        let range = range(torques.iter().flatten().map(|p| p.1).chain([0.0]));
        let mut chart = time_chart(&bottom, t_show, range, format!("τ{} (N·m)", j + 1))?;
        set_lines(&mut chart, experiments, &torques)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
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

/// Widens (lo, hi) ranges so that one unit is the same number of pixels on both axes of a
/// plotting area of `pixels` (width, height): equal aspect ratio.
fn equal_aspect(x: (f64, f64), y: (f64, f64), pixels: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(pixels.0.max(1)), f64::from(pixels.1.max(1)));
    let scale = ((x.1 - x.0) / w).max((y.1 - y.0) / h);
    let widen = |(lo, hi): (f64, f64), px: f64| {
        let mid = 0.5 * (lo + hi);
        (mid - 0.5 * scale * px, mid + 0.5 * scale * px)
    };
    (widen(x, w), widen(y, h))
}

/// The waypoint markers of one view: waypoints that fall within a few pixels of each other
/// (1 and 3 are one point; 2 is below them in the top view) share one marker and one label,
/// "1, 2 pick, 3". `cm` projects a position (m) to the view (cm).
fn waypoint_groups(
    e: &WaypointExperiment,
    cm: &dyn Fn(&[f64; 3]) -> (f64, f64),
    px_per_cm: f64,
) -> Vec<((f64, f64), Vec<String>)> {
    let mut groups: Vec<((f64, f64), Vec<String>)> = Vec::new();
    for (k, r) in e.rows.iter().enumerate() {
        let p = cm(&r.reference);
        let label = waypoint_label(k, &r.name);
        match groups
            .iter_mut()
            .find(|(q, _)| ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt() * px_per_cm < 12.0)
        {
            Some((_, labels)) => labels.push(label),
            None => groups.push((p, vec![label])),
        }
    }
    groups
}

/// One orthographic view of the tool path: coordinates `a` (horizontal) and `b` (vertical).
fn path_view(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    e: &WaypointExperiment,
    paths: &[(&str, Vec<[f64; 3]>)],
    (a, b): (usize, usize),
    title: &str,
    legend_at: Option<SeriesLabelPosition>,
) -> Result<(), String> {
    const AXES: [&str; 3] = ["x (cm)", "y (cm)", "z (cm)"];
    let area = area.titled(title, ("sans-serif", 16)).map_err(err)?;
    let builder = |area| {
        let mut b = ChartBuilder::on(area);
        b.margin(12).x_label_area_size(40).y_label_area_size(50);
        b
    };
    // The plotting area's size in pixels, from a chart that draws nothing (no caption), so
    // that the ranges can be chosen for equal aspect.
    let pixels = builder(&area)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(err)?
        .plotting_area()
        .dim_in_pixel();
    let cm = |p: &[f64; 3]| (p[a] * 100.0, p[b] * 100.0);
    let all = || {
        paths
            .iter()
            .flat_map(|(_, p)| p.iter())
            .chain(e.rows.iter().map(|r| &r.reference))
    };
    let ((x_lo, x_hi), (y_lo, y_hi)) = equal_aspect(
        range(all().map(|p| cm(p).0)),
        range(all().map(|p| cm(p).1)),
        pixels,
    );
    let mut chart = builder(&area)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(AXES[a])
        .y_desc(AXES[b])
        .max_light_lines(1)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    for (k, (label, path)) in paths.iter().enumerate() {
        let c = color(k);
        let pts: Vec<(f64, f64)> = path.iter().map(cm).collect();
        chart
            .draw_series(LineSeries::new(
                decimate(&pts, MAX_POINTS),
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(label.to_string())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    let px_per_cm = f64::from(pixels.0.max(1)) / (x_hi - x_lo);
    let groups = waypoint_groups(e, &cm, px_per_cm);
    let font = ("sans-serif", 13).into_font().into_text_style(&area);
    chart
        .draw_series(groups.iter().map(|(p, labels)| {
            EmptyElement::at(*p)
                + Circle::new((0, 0), 5, BLACK.stroke_width(2))
                + Text::new(labels.join(", "), (8, -18), font.clone())
        }))
        .map_err(err)?
        .label("waypoint (number, name)")
        .legend(|(x, y)| Circle::new((x + 9, y), 4, BLACK.stroke_width(2)));
    if let Some(position) = legend_at {
        legend(&mut chart, position)?;
    }
    Ok(())
}

/// The paper's Figure 9: the tool path in three orthographic views — top (x–y), side (x–z)
/// and front (y–z), each at equal aspect ratio — with every waypoint marked and labelled with
/// its number and name. `paths` are (label, tool positions in m) pairs, e.g. nominal and
/// disturbed.
pub fn waypoint_plot(
    e: &WaypointExperiment,
    paths: &[(&str, Vec<[f64; 3]>)],
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1260, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled("Tool path and waypoints", ("sans-serif", 20))
            .map_err(err)?;
        let views = root.split_evenly((1, 3));
        path_view(
            &views[0],
            e,
            paths,
            (0, 1),
            "top view (x–y)",
            Some(SeriesLabelPosition::LowerLeft),
        )?;
        path_view(&views[1], e, paths, (0, 2), "side view (x–z)", None)?;
        path_view(&views[2], e, paths, (1, 2), "front view (y–z)", None)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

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
    for (ri, (label, e)) in runs.iter().enumerate() {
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
            .map_err(err)?
            .label(label.to_string())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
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
    requirement_line(&mut chart, scale, slots)?;
    if axis == 0 {
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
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
        .map_err(err)?
        .label(scale.requirement_label.clone())
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], REQUIREMENT.stroke_width(2)));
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
        // Headroom above the requirement line for the legend.
        y_hi: (worst.max(requirement_cm) * 1.6).max(1e-3),
        requirement_cm,
        requirement_label: format!("requirement: ≤ {} cm", short(requirement_cm, 3)),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1260, 460)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                "Error at each waypoint, per axis (at the end of its hold)",
                ("sans-serif", 20),
            )
            .map_err(err)?;
        for (axis, panel) in root.split_evenly((1, 3)).iter().enumerate() {
            error_panel(panel, axis, runs, &scale)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The trade-off of a weight set as R is scaled by ρ (see `control::tune::tradeoff`): per
/// joint, peak |τ| against rise time, one point per ρ, labelled with ρ. Points whose step never
/// rises are left out (their rise time does not exist).
pub fn tradeoff_plot(
    rows: &[crate::control::tune::TradeoffRow],
    weights: &str,
) -> Result<String, String> {
    let n = rows.first().map_or(0, |r| r.1.len());
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (420 * n.max(1) as u32, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!("Trade-off of `{weights}`: R scaled by ρ = 0.1 … 10 (each joint steps in its own run)"),
                ("sans-serif", 18),
            )
            .map_err(err)?;
        let panels = root.split_evenly((1, n.max(1)));
        for (j, panel) in panels.iter().enumerate() {
            let points: Vec<(f64, f64, f64)> = rows
                .iter()
                .filter_map(|(rho, joints)| {
                    let (rise, peak, _) = joints[j];
                    rise.filter(|r| r.is_finite() && peak.is_finite())
                        .map(|r| (r, peak, *rho))
                })
                .collect();
            let (x_lo, x_hi) = range(points.iter().map(|p| p.0));
            let (y_lo, y_hi) = range(points.iter().map(|p| p.1));
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("θ{}", j + 1), ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(
                    x_lo.min(x_hi)..x_hi.max(x_lo + 1e-6),
                    y_lo.min(y_hi)..y_hi.max(y_lo + 1e-6),
                )
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("rise time 10–90 % (s)")
                .y_desc("peak |τ| (N·m)")
                .draw()
                .map_err(err)?;
            let c = color(j);
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|p| (p.0, p.1)),
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(points.iter().map(|p| {
                    EmptyElement::at((p.0, p.1))
                        + Circle::new((0, 0), 3, c.filled())
                        + Text::new(format!("ρ={}", short(p.2, 2)), (5, -12), ("sans-serif", 11))
                }))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_extreme_within_the_budget() {
        // A decaying oscillation with a one-sample spike, 100 001 samples.
        let pts: Vec<(f64, f64)> = (0..=100_000)
            .map(|i| {
                let t = i as f64 * 1e-4;
                let spike = if i == 12_345 { 5.0 } else { 0.0 };
                (t, (-t).exp() * (40.0 * t).sin() + spike)
            })
            .collect();
        let d = decimate(&pts, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS, "{} points", d.len());
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        let max = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max(&d), max(&pts));
        assert_eq!(min(&d), min(&pts));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "in time order");
        // Each bucket's envelope is kept, not just the global one.
        let i = 80_000;
        let local = &pts[i..i + 200];
        assert!(d.iter().any(|p| p.0 >= local[0].0 && p.1 >= max(local)));
    }

    #[test]
    fn decimation_of_a_path_keeps_both_coordinates_extremes_and_drops_nan() {
        let mut pts: Vec<(f64, f64)> = (0..50_000)
            .map(|i| {
                let s = i as f64 * 1e-3;
                (s.cos() * (1.0 + 0.1 * (7.0 * s).sin()), s.sin())
            })
            .collect();
        pts[100] = (f64::NAN, 0.0);
        pts[200] = (0.0, f64::INFINITY);
        let d = decimate(&pts, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS);
        assert!(d.iter().all(|p| p.0.is_finite() && p.1.is_finite()));
        let finite: Vec<_> = pts
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        for key in [|p: &(f64, f64)| p.0, |p: &(f64, f64)| p.1] {
            let (lo, hi) = finite
                .iter()
                .map(|p| key(p))
                .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
            assert!(d.iter().any(|p| key(p) == lo) && d.iter().any(|p| key(p) == hi));
        }
        assert_eq!(
            decimate(&pts[..10], MAX_POINTS).len(),
            10,
            "short traces kept"
        );
    }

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

    #[test]
    fn equal_aspect_gives_one_scale_on_both_axes() {
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 20.0), (5.0, 10.0), (400, 300));
        assert!(((x1 - x0) / 400.0 - (y1 - y0) / 300.0).abs() < 1e-12);
        assert!(x0 <= 0.0 && x1 >= 20.0 && y0 <= 5.0 && y1 >= 10.0);
    }
}
