//! The paper's Figure 9: the tool path and the waypoints in three orthographic views.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    color, decimate, err, legend_height, legend_strip, range, waypoint_label, Key, MAX_POINTS,
};
use crate::control::experiments::WaypointExperiment;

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
    for (k, (_, path)) in paths.iter().enumerate() {
        let pts: Vec<(f64, f64)> = path.iter().map(cm).collect();
        chart
            .draw_series(LineSeries::new(
                decimate(&pts, MAX_POINTS),
                color(k).stroke_width(2),
            ))
            .map_err(err)?;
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
        .map_err(err)?;
    Ok(())
}

/// The paper's Figure 9: the tool path in three orthographic views — top (x–y), side (x–z)
/// and front (y–z), each at equal aspect ratio — with every waypoint marked and labelled with
/// its number and name; the legend in a strip above the views, clear of the data. `paths` are (label, tool positions in m) pairs, e.g. nominal and
/// disturbed.
pub fn waypoint_plot(
    e: &WaypointExperiment,
    paths: &[(&str, Vec<[f64; 3]>)],
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1260, 550)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled("Tool path and waypoints", ("sans-serif", 20))
            .map_err(err)?;
        let mut entries: Vec<(String, Key)> = paths
            .iter()
            .enumerate()
            .map(|(k, (label, _))| (label.to_string(), Key::Line(color(k))))
            .collect();
        entries.push(("waypoint (number, name)".into(), Key::Marker));
        let (strip, views) = root.split_vertically(legend_height(&root, &entries));
        legend_strip(&strip, &entries)?;
        let views = views.split_evenly((1, 3));
        path_view(&views[0], e, paths, (0, 1), "top view (x–y)")?;
        path_view(&views[1], e, paths, (0, 2), "side view (x–z)")?;
        path_view(&views[2], e, paths, (1, 2), "front view (y–z)")?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_gives_one_scale_on_both_axes() {
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 20.0), (5.0, 10.0), (400, 300));
        assert!(((x1 - x0) / 400.0 - (y1 - y0) / 300.0).abs() < 1e-12);
        assert!(x0 <= 0.0 && x1 >= 20.0 && y0 <= 5.0 && y1 >= 10.0);
    }
}
