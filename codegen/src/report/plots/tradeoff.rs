//! The trade-off of a weight set as R is scaled: peak torque against rise time per joint.

use plotters::prelude::*;

use super::{color, err, range, short};

/// The trade-off of a weight set as R is scaled by ρ (see `control::tune::tradeoff`): per
/// joint, peak |τ| against rise time, one point per ρ, labelled with ρ; at most four joints'
/// panels a row. Points whose step never
/// rises are left out (their rise time does not exist).
pub fn tradeoff_plot(
    rows: &[crate::control::tune::TradeoffRow],
    weights: &str,
) -> Result<String, String> {
    let n = rows.first().map_or(0, |r| r.1.len());
    // At most four panels a row, so that a 6- or 7-joint arm stays readable.
    let columns = n.clamp(1, 4);
    let grid_rows = n.div_ceil(columns).max(1);
    let mut svg = String::new();
    {
        let size = (420 * columns as u32, 40 + 380 * grid_rows as u32);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!("Trade-off of `{weights}`: R scaled by ρ = 0.1 … 10 (each joint steps in its own run)"),
                ("sans-serif", 18),
            )
            .map_err(err)?;
        let panels = root.split_evenly((grid_rows, columns));
        for (j, panel) in panels.iter().enumerate().take(n) {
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
