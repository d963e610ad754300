//! SVG plots of the experiments (plotters, rendered to strings).

use plotters::prelude::*;

use crate::control::experiments::{StepExperiment, WaypointExperiment};

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

/// The paper's Figures 7 and 8 for one weight set: each joint's step (its own run) and the
/// torque of that joint, over time.
pub fn step_plot(e: &StepExperiment) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, bottom) = root.split_vertically(320);
        let n = e.runs.len();
        let t_max = e.runs[0].t.last().copied().unwrap_or(1.0);
        let (a_lo, a_hi) = range(
            e.runs
                .iter()
                .enumerate()
                .flat_map(|(j, r)| r.q.iter().map(move |q| q[j].to_degrees())),
        );
        let mut chart = ChartBuilder::on(&top)
            .caption(
                format!("Step response, weights `{}` ({})", e.weights, e.law.label()),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, a_lo..a_hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("joint angle (deg)")
            .draw()
            .map_err(|e| e.to_string())?;
        for j in 0..n {
            let run = &e.runs[j];
            let c = COLORS[j % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    run.t
                        .iter()
                        .zip(&run.q)
                        .map(|(&t, q)| (t, q[j].to_degrees())),
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(format!("θ{}", j + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
            let target = e.targets[j][j].to_degrees();
            chart
                .draw_series(LineSeries::new(
                    [(0.0, target), (t_max, target)],
                    c.mix(0.4),
                ))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()
            .map_err(|e| e.to_string())?;
        let (u_lo, u_hi) = range(
            e.runs
                .iter()
                .enumerate()
                .flat_map(|(j, r)| r.u.iter().map(move |u| u[j])),
        );
        let mut chart = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, u_lo..u_hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("torque (N·m)")
            .draw()
            .map_err(|e| e.to_string())?;
        for j in 0..n {
            let run = &e.runs[j];
            let c = COLORS[j % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    run.t.iter().zip(&run.u).map(|(&t, u)| (t, u[j])),
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(format!("τ{}", j + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The paper's Figure 9: the tool path in the workspace, top view (x–y) and side view (x–z),
/// with the waypoints; `paths` are (label, tool positions) pairs, e.g. nominal and disturbed.
pub fn waypoint_plot(
    e: &WaypointExperiment,
    paths: &[(&str, Vec<[f64; 3]>)],
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(500);
        for (area, (a, b), (xl, yl)) in [
            (left, (0usize, 1usize), ("x (cm)", "y (cm)")),
            (right, (0, 2), ("x (cm)", "z (cm)")),
        ] {
            let all = || {
                paths
                    .iter()
                    .flat_map(|(_, p)| p.iter())
                    .chain(e.rows.iter().map(|r| &r.reference))
            };
            let (x_lo, x_hi) = range(all().map(|p| p[a] * 100.0));
            let (y_lo, y_hi) = range(all().map(|p| p[b] * 100.0));
            let mut chart = ChartBuilder::on(&area)
                .caption(
                    if b == 1 {
                        "Tool path, top view"
                    } else {
                        "Tool path, side view"
                    },
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(xl)
                .y_desc(yl)
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, (label, path)) in paths.iter().enumerate() {
                let c = COLORS[k % COLORS.len()];
                chart
                    .draw_series(LineSeries::new(
                        path.iter().map(|p| (p[a] * 100.0, p[b] * 100.0)),
                        c.stroke_width(2),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(label.to_string())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                    });
            }
            chart
                .draw_series(e.rows.iter().map(|r| {
                    Circle::new(
                        (r.reference[a] * 100.0, r.reference[b] * 100.0),
                        5,
                        BLACK.stroke_width(2),
                    )
                }))
                .map_err(|e| e.to_string())?
                .label("waypoints")
                .legend(|(x, y)| Circle::new((x + 8, y), 4, BLACK.stroke_width(2)));
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
