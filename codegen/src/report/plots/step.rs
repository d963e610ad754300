//! The paper's Figures 7 and 8: one joint's step under every weight set, angle and torque.

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    color, decimate, err, legend_height, legend_strip, nice_ceil, range, short, Key, MAX_POINTS,
};
use crate::control::experiments::StepExperiment;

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

/// One line per weight set, in the set's colour (the legend strip above names them).
fn set_lines(
    chart: &mut TimeChart<'_, '_>,
    traces: &[(usize, &Vec<(f64, f64)>)],
) -> Result<(), String> {
    for &(k, pts) in traces {
        chart
            .draw_series(LineSeries::new(
                pts.iter().copied(),
                color(k).stroke_width(2),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// The top panel of a step plot: joint `j`'s angle per set, the step target dashed.
fn step_angle_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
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
        .map_err(err)?;
    let traces: Vec<(usize, &Vec<(f64, f64)>)> = angles.iter().enumerate().collect();
    set_lines(&mut chart, &traces)?;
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
    Ok(())
}

/// The torque panels of a step plot: one per weight set, each with its own τ range (so that
/// one set's spike does not flatten the others), captioned with the set's name and peak.
fn torque_panels(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    experiments: &[&StepExperiment],
    torques: &[Vec<(f64, f64)>],
    j: usize,
    t_show: f64,
) -> Result<(), String> {
    let columns = TORQUE_COLUMNS.min(experiments.len().max(1));
    let rows = experiments.len().div_ceil(columns).max(1);
    let panels = area.split_evenly((rows, columns));
    for (k, ((e, pts), panel)) in experiments.iter().zip(torques).zip(&panels).enumerate() {
        let peak = pts.iter().fold(0.0_f64, |m, p| m.max(p.1.abs()));
        let panel = panel
            .titled(
                &format!("{} (peak |τ{}| {} N·m)", e.weights, j + 1, short(peak, 3)),
                ("sans-serif", 14).into_font().color(&color(k)),
            )
            .map_err(err)?;
        let range = range(pts.iter().map(|p| p.1).chain([0.0]));
        let mut chart = time_chart(&panel, t_show, range, format!("τ{} (N·m)", j + 1))?;
        set_lines(&mut chart, &[(k, pts)])?;
    }
    Ok(())
}

/// Torque panels per row of a step plot.
const TORQUE_COLUMNS: usize = 3;

/// Height of one row of torque panels (px).
const TORQUE_ROW: u32 = 230;

/// The paper's Figures 7 and 8 for one joint: the step of joint `joint` (0-based) under every
/// weight set in `experiments` — the joint angle over time, every set overlaid, with the step
/// target marked (top), and the joint's torque over time in one panel per set, each with its
/// own range (bottom); the legend in a strip above the plots. Each joint steps in its own run of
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
    let rows = experiments.len().div_ceil(TORQUE_COLUMNS).max(1) as u32;
    let notes = step_notes(first, j, &window);
    let mut entries: Vec<(String, Key)> = experiments
        .iter()
        .enumerate()
        .map(|(k, e)| (e.weights.clone(), Key::Line(color(k))))
        .collect();
    entries.push((
        format!("reference: step target {}°", short(target, 1)),
        Key::Dashed,
    ));
    let mut svg = String::new();
    {
        let height = 30 + 22 * notes.len() as u32 + 40 + 380 + rows * TORQUE_ROW;
        let root = SVGBackend::with_string(&mut svg, (960, height)).into_drawing_area();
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
        for note in &notes {
            root = root.titled(note, ("sans-serif", 15)).map_err(err)?;
        }
        let (strip, rest) = root.split_vertically(legend_height(&root, &entries));
        legend_strip(&strip, &entries)?;
        let (top, bottom) = rest.split_vertically(380);
        step_angle_panel(&top, &angles, j, t_show, (start, target))?;
        torque_panels(&bottom, experiments, &torques, j, t_show)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
