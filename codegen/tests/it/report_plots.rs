//! The report's plots are usable (issue 12): every SVG parses, is at most 300 KB and draws at
//! most 2 000 points per polyline or path, with no NaN or infinity; each step plot overlays
//! every weight set of the step test, named in a legend, with the step target labelled; the
//! path plot numbers every waypoint; the error chart has the labelled 1 cm requirement line;
//! and the error chart comes out byte-identical from an independent rerun of the experiments.
//! Reads the shared `armgen report` run on the built-in paper's arm (`paper_report.rs`).

use std::path::Path;

use arm_codegen::analyze;
use arm_codegen::model::Model;
use arm_codegen::report::paper::{run_waypoints, ReportSettings};
use arm_codegen::report::plots;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
const MAX_BYTES: usize = 300_000;
const MAX_POINTS: usize = 2_000;

/// The number of coordinate pairs in a polyline's `points` or a path's `d`.
fn points(element: roxmltree::Node<'_, '_>) -> usize {
    let text = match element.tag_name().name() {
        "polyline" | "polygon" => element.attribute("points").unwrap_or(""),
        "path" => element.attribute("d").unwrap_or(""),
        _ => return 0,
    };
    let numbers = text
        .split(|c: char| c.is_whitespace() || c == ',' || c.is_ascii_alphabetic())
        .filter(|s| !s.is_empty())
        .count();
    numbers / 2
}

/// The pixel coordinates of a polyline's points.
fn polyline(node: roxmltree::Node<'_, '_>) -> Vec<(f64, f64)> {
    node.attribute("points")
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|p| {
            let (x, y) = p.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

/// The data traces of a plot (polylines of more than two points: a legend's key and a
/// reference line have two), in document order.
fn traces(doc: &roxmltree::Document<'_>) -> Vec<Vec<(f64, f64)>> {
    doc.descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .map(polyline)
        .filter(|p| p.len() > 2)
        .collect()
}

/// The legend boxes of a plot (x0, y0, x1, y1) in pixels: the rectangles filled with the
/// legend's colour.
fn legend_boxes(doc: &roxmltree::Document<'_>) -> Vec<(f64, f64, f64, f64)> {
    let fill = format!(
        "#{:02X}{:02X}{:02X}",
        plots::LEGEND_FILL.0,
        plots::LEGEND_FILL.1,
        plots::LEGEND_FILL.2
    );
    doc.descendants()
        .filter(|n| n.tag_name().name() == "rect" && n.attribute("fill") == Some(fill.as_str()))
        .map(|n| {
            let v = |a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok()).unwrap();
            (v("x"), v("y"), v("x") + v("width"), v("y") + v("height"))
        })
        .collect()
}

/// No legend box covers a data point or a waypoint marker (circles of radius 5, their
/// extent included): checked from the plot's geometry.
fn assert_legends_clear(name: &str, doc: &roxmltree::Document<'_>) {
    let boxes = legend_boxes(doc);
    assert!(!boxes.is_empty(), "{name}: a legend");
    let markers: Vec<(f64, f64)> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "circle" && n.attribute("r") == Some("5"))
        .map(|n| {
            let v = |a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok()).unwrap();
            (v("cx"), v("cy"))
        })
        .collect();
    for &(x0, y0, x1, y1) in &boxes {
        let covers = |(x, y): (f64, f64), pad: f64| {
            x >= x0 - pad && x <= x1 + pad && y >= y0 - pad && y <= y1 + pad
        };
        for t in traces(doc) {
            // A segment crosses the box only if a point of it, sampled every pixel, is in it.
            for w in t.windows(2) {
                let steps = ((w[1].0 - w[0].0).abs().max((w[1].1 - w[0].1).abs()))
                    .ceil()
                    .max(1.0);
                for i in 0..=steps as usize {
                    let s = i as f64 / steps;
                    let p = (
                        w[0].0 + s * (w[1].0 - w[0].0),
                        w[0].1 + s * (w[1].1 - w[0].1),
                    );
                    assert!(
                        !covers(p, 0.0),
                        "{name}: the legend {:?} covers the trace at {p:?}",
                        (x0, y0, x1, y1)
                    );
                }
            }
        }
        for &m in &markers {
            assert!(
                !covers(m, 5.0),
                "{name}: the legend covers the waypoint marker at {m:?}"
            );
        }
    }
}

fn texts<'a>(doc: &'a roxmltree::Document<'a>) -> Vec<&'a str> {
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .filter_map(|n| n.text())
        .map(str::trim)
        .collect()
}

/// One test on purpose (a long one): every check reads the same report run, which takes
/// seconds; each block checks one plot.
#[test]
fn the_report_plots_are_bounded_labelled_and_deterministic() {
    let root = Path::new(WORKSPACE);
    let model = Model::load(root.join("models/sofyan3dof.ron")).expect("the paper's model loads");
    let ctl = model.controller.clone().expect("a controller section");
    let a = analyze(model);
    let settings = ReportSettings::default();
    let files = &crate::paper_report::paper_report().files;
    let md = crate::paper_report::paper_report().markdown();

    let svgs: Vec<&(String, String)> = files.iter().filter(|(n, _)| n.ends_with(".svg")).collect();
    let mut names: Vec<&str> = svgs.iter().map(|(n, _)| n.as_str()).collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "step_joint1.svg",
            "step_joint2.svg",
            "step_joint3.svg",
            "tradeoff_tuned.svg",
            "waypoint_errors.svg",
            "waypoints.svg"
        ]
    );
    for (name, text) in &svgs {
        assert!(
            md.contains(&format!("]({name})")),
            "{name} is embedded in report.md"
        );
        assert!(
            text.len() <= MAX_BYTES,
            "{name}: {} bytes, more than {MAX_BYTES}",
            text.len()
        );
        let doc = roxmltree::Document::parse(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let mut traces = 0;
        for node in doc.descendants().filter(|n| n.is_element()) {
            let count = points(node);
            assert!(
                count <= MAX_POINTS,
                "{name}: a <{}> of {count} points",
                node.tag_name().name()
            );
            traces += usize::from(count > 2);
            for attr in node.attributes() {
                assert!(
                    !attr.value().contains("NaN") && !attr.value().contains("inf"),
                    "{name}: {}=\"{}\"",
                    attr.name(),
                    attr.value()
                );
            }
        }
        if name.starts_with("step") || *name == "waypoints.svg" {
            assert!(traces > 0, "{name} draws its traces");
            assert_legends_clear(name, &doc);
        }
        if *name == "waypoint_errors.svg" {
            assert!(!legend_boxes(&doc).is_empty(), "{name}: a legend");
        }
    }
    let svg = |name: &str| {
        &svgs
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{name}"))
            .1
    };

    // Step plots: one per joint, every weight set of the step test in the legend of both
    // panels (angle and torque), the reference labelled, the single-joint runs said.
    let waypoint_only = ctl.waypoint_weights != ctl.default_weights;
    let sets: Vec<&str> = ctl
        .weights
        .iter()
        .enumerate()
        .filter(|&(k, _)| !(waypoint_only && k == ctl.waypoint_weights))
        .map(|(_, w)| w.name.as_str())
        .collect();
    assert_eq!(sets, ["initial", "q_up", "q_down", "r_up", "r_down"]);
    for j in 1..=3 {
        let name = format!("step_joint{j}.svg");
        let doc = roxmltree::Document::parse(svg(&name)).unwrap();
        let t = texts(&doc);
        for set in &sets {
            assert_eq!(
                t.iter().filter(|s| *s == set).count(),
                1,
                "{name}: weight set `{set}` in the legend; texts: {t:?}"
            );
            assert!(
                t.iter()
                    .any(|s| s.starts_with(&format!("{set} (peak |τ{j}| ")) && s.ends_with(" N·m)")),
                "{name}: a torque panel of `{set}`, its peak stated; texts: {t:?}"
            );
        }
        // One torque panel per set, each with its own range: no set's trace is flattened by
        // another's spike (the tuned set's 30 N·m once squashed the paper's onto zero). The
        // angle traces come first (one per set, the tuned one included), then the torques.
        let all = traces(&doc);
        let k = sets.len() + 1;
        assert_eq!(
            all.len(),
            2 * k,
            "{name}: an angle and a torque trace per set"
        );
        let extent = |t: &Vec<(f64, f64)>| {
            let ys = t.iter().map(|p| p.1);
            ys.clone().fold(f64::MIN, f64::max) - ys.fold(f64::MAX, f64::min)
        };
        let torque: Vec<f64> = all[k..].iter().map(extent).collect();
        let tallest = torque.iter().copied().fold(0.0, f64::max);
        for (set, e) in sets.iter().chain(&["tuned"]).zip(&torque) {
            assert!(
                *e >= 0.5 * tallest && *e >= 50.0,
                "{name}: the torque trace of `{set}` spans {e} px, the tallest {tallest} px"
            );
        }
        assert!(
            t.iter()
                .any(|s| s.starts_with("reference") && s.contains("90°")),
            "{name}: the reference is in the legend"
        );
        assert!(
            t.contains(&"target 90°"),
            "{name}: the target line is labelled"
        );
        assert!(
            t.iter()
                .any(|s| s.contains(&format!("θ{j} steps in its own run"))),
            "{name}: the caption says each joint steps in its own run"
        );
        for axis in ["time (s)", &format!("θ{j} (deg)"), &format!("τ{j} (N·m)")] {
            assert!(t.contains(&axis), "{name}: axis label `{axis}`");
        }
    }

    // The path plot numbers every waypoint, in each of its three views (waypoints that
    // coincide in a view share one label, "1, 2 pick, 3").
    let doc = roxmltree::Document::parse(svg("waypoints.svg")).unwrap();
    let t = texts(&doc);
    for (k, w) in a.model.waypoints.iter().enumerate() {
        assert!(
            w.name.starts_with(&(k + 1).to_string()),
            "the model numbers its waypoints"
        );
        let labelled = t
            .iter()
            .filter(|s| s.split(", ").any(|part| part == w.name))
            .count();
        assert_eq!(
            labelled, 3,
            "waypoint `{}` is labelled in each view; texts: {t:?}",
            w.name
        );
    }

    // The error chart: a horizontal 1 cm line in each of the three axes' panels, labelled, and
    // the waypoints on the x axis.
    let errors = svg("waypoint_errors.svg");
    let doc = roxmltree::Document::parse(errors).unwrap();
    let t = texts(&doc);
    assert!(
        t.iter().filter(|s| **s == "requirement: ≤ 1 cm").count() >= 3,
        "the 1 cm line is labelled in each panel; texts: {t:?}"
    );
    let red_lines = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .filter(|n| n.attribute("stroke") == Some("#C80000"))
        .filter(|n| {
            let ys: Vec<&str> = n
                .attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| p.split(',').nth(1))
                .collect();
            ys.len() == 2 && ys[0] == ys[1]
        })
        .count();
    assert!(
        red_lines >= 3,
        "a horizontal requirement line per panel: {red_lines}"
    );
    for w in &a.model.waypoints {
        assert!(
            t.iter().any(|s| *s == w.name),
            "waypoint `{}` on the x axis",
            w.name
        );
    }
    assert!(t.contains(&"nominal") && t.contains(&"disturbed"));

    // Deterministic: an independent rerun of the waypoint experiments gives the same bytes.
    let (nominal, disturbed) = run_waypoints(&a, &settings, &mut |_| {}).expect("waypoints");
    let again = plots::waypoint_errors(&[("nominal", &nominal), ("disturbed", &disturbed)], 0.01)
        .expect("the error chart");
    assert!(again == *errors, "the error chart differs between two runs");
}
