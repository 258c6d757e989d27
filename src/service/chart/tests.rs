//! The charts read back: the SVG parsed, its lines mapped to data through the panel frames,
//! and compared with the report and the platform's limits.

use roxmltree::Document;

use super::style::{self, hex};
use super::{ChartKind, Frame, Wanted};
use crate::analysis::check::ViolationKind;
use crate::service::charted::check as run_check;
use crate::service::requests::{CallContext, CheckRequest};

/// A heave too deep for the 6x3 (stroke violations at the retracted end), with a payload.
fn failing() -> CheckRequest {
    serde_json::from_value(serde_json::json!({
        "platform": "hexapod-6x3",
        "trajectory": {"analytic": {"duration_s": 8, "sample_rate_hz": 250,
            "soft_start": {"duration_s": 1},
            "heave": {"sinusoids": [{"amplitude": 0.6, "frequency_hz": 0.4}]}}},
        "dynamics": {"payload": "6x3-top-assembly"}
    }))
    .unwrap()
}

/// A polyline's points (px).
fn points(n: &roxmltree::Node) -> Vec<(f64, f64)> {
    n.attribute("points")
        .unwrap_or("")
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// The polylines of `colour` inside frame `f`'s plotting area.
fn lines(doc: &Document, colour: &str, f: &Frame) -> Vec<Vec<(f64, f64)>> {
    let (x0, x1) = (f.x_px.0.min(f.x_px.1) as f64, f.x_px.0.max(f.x_px.1) as f64);
    let (y0, y1) = (f.y_px.0.min(f.y_px.1) as f64, f.y_px.0.max(f.y_px.1) as f64);
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(colour))
        .map(|n| points(&n))
        .filter(|p| {
            p.iter()
                .all(|q| q.0 >= x0 - 1.0 && q.0 <= x1 + 1.0 && q.1 >= y0 - 1.0 && q.1 <= y1 + 1.0)
        })
        .collect()
}

/// Horizontal lines spanning the whole plotting width: their data y values.
fn levels(doc: &Document, colour: &str, f: &Frame) -> Vec<f64> {
    let width = (f.x_px.1 - f.x_px.0).abs() as f64;
    lines(doc, colour, f)
        .into_iter()
        .filter(|p| p.len() == 2 && (p[1].0 - p[0].0).abs() >= width - 1.0 && p[0].1 == p[1].1)
        .map(|p| f.y_at(p[0].1))
        .collect()
}

fn near(values: &[f64], v: f64, tol: f64) -> bool {
    values.iter().any(|x| (x - v).abs() <= tol)
}

#[test]
fn stroke_chart_shows_limits_bands_and_extremes_where_the_report_has_them() {
    let req = failing();
    let (report, charts) = run_check(
        &req,
        &CallContext::default(),
        false,
        Wanted::One(ChartKind::Strokes),
        "chart",
    )
    .unwrap();
    assert!(
        report.check.series.is_none(),
        "the request asked for no series"
    );
    let c = &charts[0].chart;
    let doc = Document::parse(&c.svg).unwrap();
    let p = crate::model::presets::get("hexapod-6x3").unwrap();
    assert_eq!(c.frames.len(), p.legs.len());
    assert!(c.title.starts_with("FAIL - hexapod-6x3"));
    let (checked, _) = (
        crate::service::requests::check_with(&req, &CallContext::default(), true).unwrap(),
        (),
    );
    let s = checked.report.check.series.as_ref().unwrap();
    assert_eq!(s.every, 1);
    let mut banded = 0;
    for (i, (leg, f)) in p.legs.iter().zip(&c.frames).enumerate() {
        let tol = f.y_per_px() * 1.01;
        let lim = levels(&doc, &hex(style::LIMIT), f);
        assert!(
            near(&lim, leg.usable_stroke_m.0, tol) && near(&lim, leg.usable_stroke_m.1, tol),
            "leg {i}: {lim:?}"
        );
        let stops = levels(&doc, &hex(style::END_STOP), f);
        assert!(
            near(&stops, 0.0, tol) && near(&stops, leg.stroke_m(), tol),
            "leg {i}: {stops:?}"
        );
        // One trace per panel (a legend swatch has two points), whose extremes are the
        // series' own, to the pixel.
        let traces: Vec<_> = lines(&doc, &hex(style::series(0)), f)
            .into_iter()
            .filter(|p| p.len() > 2)
            .collect();
        assert_eq!(traces.len(), 1, "leg {i}");
        let strokes: Vec<f64> = (0..s.length_m.len())
            .map(|k| s.length_m.row(k)[i] - leg.min_length_m)
            .collect();
        let (lo, hi) = strokes
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let py: Vec<f64> = traces[0].iter().map(|q| q.1).collect();
        let drawn_hi = f.y_at(py.iter().cloned().fold(f64::MAX, f64::min));
        let drawn_lo = f.y_at(py.iter().cloned().fold(f64::MIN, f64::max));
        assert!(
            (drawn_hi - hi).abs() <= tol && (drawn_lo - lo).abs() <= tol,
            "leg {i}: {drawn_lo}..{drawn_hi} vs {lo}..{hi}"
        );
        // A violation band per stroke interval of this leg, starting where it starts.
        let bands: Vec<f64> = doc
            .descendants()
            .filter(|n| {
                n.has_tag_name("rect")
                    && n.attribute("fill") == Some(hex(style::VIOLATION).as_str())
            })
            .map(|n| {
                let at = |a| n.attribute(a).unwrap().parse::<f64>().unwrap();
                (at("x"), at("y"))
            })
            .filter(|&(x, y)| {
                let top = f.y_px.0.min(f.y_px.1) as f64;
                x >= f.x_px.0 as f64 && x <= f.x_px.1 as f64 && (y - top).abs() <= 1.0
            })
            .map(|(x, _)| x)
            .collect();
        let mine: Vec<_> = report
            .check
            .violations
            .iter()
            .filter(|v| {
                v.leg == Some(i + 1)
                    && matches!(v.kind, ViolationKind::StrokeMin | ViolationKind::StrokeMax)
            })
            .collect();
        assert_eq!(bands.len(), mine.len(), "leg {i}");
        for v in &mine {
            assert!(
                bands.iter().any(|&x| (x - f.px_of(v.start_s)).abs() <= 1.0),
                "leg {i}: band at {}",
                v.start_s
            );
        }
        banded += mine.len();
    }
    assert!(banded > 0, "the trajectory breaks the strokes");
}

#[test]
fn charts_are_deterministic_and_only_those_the_check_has() {
    let req = failing();
    let l = CallContext::default();
    let (_, a) = run_check(&req, &l, false, Wanted::All, "chart").unwrap();
    let (_, b) = run_check(&req, &l, false, Wanted::All, "chart").unwrap();
    assert_eq!(a, b);
    let kinds: Vec<_> = a.iter().map(|c| c.kind).collect();
    // The preset payload has no hinges; the 6x3 gives stiffness, so frequencies are drawn.
    assert_eq!(
        kinds,
        [
            ChartKind::Strokes,
            ChartKind::Speeds,
            ChartKind::Forces,
            ChartKind::Tipover,
            ChartKind::Frequencies
        ]
    );
    for c in &a {
        Document::parse(&c.chart.svg).unwrap();
    }
    let e = run_check(
        &req,
        &l,
        false,
        Wanted::One(ChartKind::Hinges),
        "query.chart",
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("query.chart") && e.to_string().contains("hinges"),
        "{e}"
    );
    let mut bare = failing();
    bare.dynamics = Default::default();
    let e = run_check(
        &bare,
        &l,
        false,
        Wanted::One(ChartKind::Forces),
        "query.chart",
    )
    .unwrap_err();
    assert!(e.to_string().contains("payload"), "{e}");
}

#[test]
fn speed_and_force_charts_draw_the_limits_of_the_platform() {
    let req = failing();
    let l = CallContext::default();
    let p = crate::model::presets::get("hexapod-6x3").unwrap();
    let (_, speeds) = run_check(&req, &l, false, Wanted::One(ChartKind::Speeds), "c").unwrap();
    let c = &speeds[0].chart;
    let doc = Document::parse(&c.svg).unwrap();
    let f = &c.frames[0];
    let lim = levels(&doc, &hex(style::LIMIT), f);
    for leg in &p.legs {
        assert!(
            near(&lim, leg.max_speed_m_s, f.y_per_px())
                && near(&lim, -leg.max_speed_m_s, f.y_per_px())
        );
    }
    // One trace per leg in the speed panel.
    let traced = (0..p.legs.len())
        .filter(|&i| {
            lines(&doc, &hex(style::series(i)), f)
                .iter()
                .any(|q| q.len() > 2)
        })
        .count();
    assert_eq!(traced, p.legs.len());
    let (_, forces) = run_check(&req, &l, false, Wanted::One(ChartKind::Forces), "c").unwrap();
    let c = &forces[0].chart;
    let doc = Document::parse(&c.svg).unwrap();
    let f = &c.frames[0];
    let lim = levels(&doc, &hex(style::LIMIT), f);
    for leg in p.legs.iter().filter(|l| l.actuated) {
        let (push, pull) = leg.capacity_n().unwrap();
        assert!(
            near(&lim, push, f.y_per_px()) && near(&lim, -pull, f.y_per_px()),
            "{lim:?}"
        );
    }
}

#[test]
fn tipover_polar_has_a_point_per_direction() {
    let (report, charts) = run_check(
        &failing(),
        &CallContext::default(),
        false,
        Wanted::One(ChartKind::Tipover),
        "c",
    )
    .unwrap();
    let t = report.tipover.unwrap();
    let doc = Document::parse(&charts[0].chart.svg).unwrap();
    // Every direction a filled dot, plus one legend swatch per binding class.
    let dots = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle"))
        .count();
    let mut classes: Vec<_> = t
        .sweep
        .iter()
        .map(|d| d.binding.as_ref().map(|b| b.text.clone()))
        .collect();
    classes.sort();
    classes.dedup();
    assert_eq!(dots, t.sweep.len() + classes.len());
}

#[test]
fn the_valve_chart_point_gives_the_monitored_flow_ratio() {
    let h = crate::model::Hydraulic {
        bore_m2: 0.01,
        annulus_m2: 0.006,
        supply_pa: 2.1e7,
        no_load_flow_m3_s: Some(0.004),
    };
    for (f, v) in [(5.0e4, 0.2), (-3.0e4, -0.3), (1.0e5, 0.05), (0.0, 0.1)] {
        let (x, y) = h.load_point(f, v).unwrap();
        let ratio = h.flow_ratio(f, v).unwrap();
        assert!(
            (y / (1.0 - x).sqrt() - ratio).abs() < 1e-12 * ratio.max(1.0),
            "{f} {v}"
        );
    }
}

#[test]
fn datasheet_charts_have_a_panel_per_dof_and_per_pair() {
    let e = datasheet();
    let c = super::for_envelope(&e.platform, &e.envelope, ChartKind::Envelope, "c").unwrap();
    assert_eq!(c.frames.len(), 6);
    let p = super::for_envelope(&e.platform, &e.envelope, ChartKind::Polygons, "c").unwrap();
    assert_eq!(p.frames.len(), e.envelope.combined.len());
    let doc = Document::parse(&p.svg).unwrap();
    let outline = lines(&doc, &hex(style::LIMIT), &p.frames[0])
        .into_iter()
        .max_by_key(|q| q.len())
        .unwrap();
    assert_eq!(outline.len(), e.envelope.combined[0].vertices.len() + 1);
    assert!(super::for_envelope(&e.platform, &e.envelope, ChartKind::Strokes, "c").is_err());
}

#[test]
fn hinge_chart_draws_the_series_whose_least_value_the_summary_reports() {
    let req: CheckRequest = serde_json::from_value(serde_json::json!({
        "platform": "flight-simulator",
        "trajectory": {"analytic": {"duration_s": 6, "sample_rate_hz": 200,
            "soft_start": {"duration_s": 1},
            "heave": {"sinusoids": [{"amplitude": 0.15, "frequency_hz": 1.2}]},
            "roll": {"sinusoids": [{"amplitude": 6.0, "frequency_hz": 0.5}]}}},
        "dynamics": {"payload": "flight-simulator-cabin"}
    }))
    .unwrap();
    let l = CallContext::default();
    let checked = crate::service::requests::check_with(&req, &l, true).unwrap();
    let s = checked.report.check.series.as_ref().unwrap();
    let h = s.hinges.as_ref().expect("the cabin rests on hinges");
    let least = h
        .lift_off_margin_n
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let summary = checked
        .report
        .check
        .dynamics
        .as_ref()
        .unwrap()
        .hinges
        .as_ref()
        .unwrap();
    assert_eq!(
        Some(least),
        summary.lift_off_margin_n,
        "the series holds the summary's least value"
    );
    let angle = h
        .force_angle_deg
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(
        (Some(angle) == summary.min_force_angle_deg),
        "{angle} vs {:?}",
        summary.min_force_angle_deg
    );
    let (_, charts) = run_check(&req, &l, false, Wanted::One(ChartKind::Hinges), "c").unwrap();
    let c = &charts[0].chart;
    let panels = 2 * (1 + usize::from(s.base_supports.is_some()));
    assert_eq!(c.frames.len(), panels);
    let doc = Document::parse(&c.svg).unwrap();
    let f = &c.frames[0];
    assert!(near(
        &levels(&doc, &hex(style::LIMIT), f),
        0.0,
        f.y_per_px()
    ));
    let trace = lines(&doc, &hex(style::series(0)), f)
        .into_iter()
        .filter(|p| p.len() > 2)
        .flatten();
    let lowest_px = trace.map(|p| p.1).fold(f64::MIN, f64::max);
    assert!(
        (f.y_at(lowest_px) - least).abs() <= f.y_per_px(),
        "{} vs {least}",
        f.y_at(lowest_px)
    );
}

/// Drawing changes no number of the report: the charted check's report, its series aside,
/// is the plain check's to the bit (the chart series skips the exact condition number).
#[test]
fn a_charted_check_reports_what_the_plain_check_reports() {
    let req = failing();
    let l = CallContext::default();
    let plain = crate::service::requests::check(&req, &l).unwrap();
    let mut charted = crate::service::requests::check_with(&req, &l, true)
        .unwrap()
        .report;
    assert!(charted.check.series.is_some());
    charted.check.series = None;
    assert_eq!(plain, charted);
    let (drawn, _) = run_check(&req, &l, false, Wanted::All, "c").unwrap();
    assert_eq!(plain, drawn);
}

/// Every chart a request can ask for: the failing check's, the cabin's hinge chart, the
/// datasheet's two.
fn every_chart() -> Vec<super::Chart> {
    let l = CallContext::default();
    let (_, all) = run_check(&failing(), &l, false, Wanted::All, "c").unwrap();
    let mut charts: Vec<super::Chart> = all.into_iter().map(|c| c.chart).collect();
    let cabin: CheckRequest = serde_json::from_value(serde_json::json!({
        "platform": "flight-simulator",
        "trajectory": {"analytic": {"duration_s": 4, "sample_rate_hz": 100,
            "roll": {"sinusoids": [{"amplitude": 6.0, "frequency_hz": 0.5}]}}},
        "dynamics": {"payload": "flight-simulator-cabin"}
    }))
    .unwrap();
    let (_, hinges) = run_check(&cabin, &l, false, Wanted::One(ChartKind::Hinges), "c").unwrap();
    charts.extend(hinges.into_iter().map(|c| c.chart));
    let e = datasheet();
    for kind in [ChartKind::Envelope, ChartKind::Polygons] {
        charts.push(super::for_envelope(&e.platform, &e.envelope, kind, "c").unwrap());
    }
    charts
}

/// The 6x3's datasheet at three frequencies and 12 directions.
fn datasheet() -> crate::service::requests::EnvelopeResponse {
    let req: crate::service::requests::EnvelopeRequest =
        serde_json::from_value(serde_json::json!({
            "platform": "hexapod-6x3",
            "envelope": {"frequencies_hz": [0.2, 1.0, 4.0], "directions": 12}
        }))
        .unwrap();
    crate::service::requests::envelope(&req, &CallContext::default()).unwrap()
}

/// A box (x0, y0, x1, y1) in pixels.
type PxBox = (f64, f64, f64, f64);

fn overlap(a: PxBox, b: PxBox) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

fn bounds(points: &[(f64, f64)]) -> PxBox {
    points.iter().fold(
        (f64::MAX, f64::MAX, f64::MIN, f64::MIN),
        |(a, b, c, d), p| (a.min(p.0), b.min(p.1), c.max(p.0), d.max(p.1)),
    )
}

/// Legends stand outside the plotting areas: no legend box overlaps a panel's plot or the
/// bounding box of any trace, and each holds its labels.
#[test]
fn legends_hide_no_trace() {
    let colours: Vec<String> = style::SERIES
        .iter()
        .chain(&style::ROLES)
        .map(|&c| hex(c))
        .collect();
    for c in every_chart() {
        let doc = Document::parse(&c.svg).unwrap();
        let legends: Vec<PxBox> = doc
            .descendants()
            .filter(|n| n.has_tag_name("rect"))
            .filter(|n| n.attribute("stroke") == Some(hex(style::LEGEND_BORDER).as_str()))
            .map(|n| {
                let v = |k| n.attribute(k).unwrap().parse::<f64>().unwrap();
                (v("x"), v("y"), v("x") + v("width"), v("y") + v("height"))
            })
            .collect();
        assert!(!legends.is_empty(), "{}: no legend", c.title);
        for f in &c.frames {
            let plot = bounds(&[
                (f.x_px.0 as f64, f.y_px.0 as f64),
                (f.x_px.1 as f64, f.y_px.1 as f64),
            ]);
            assert!(
                legends.iter().all(|&l| !overlap(l, plot)),
                "{}: a legend over a plot",
                c.title
            );
        }
        let traces = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .filter(|n| colours.iter().any(|c| n.attribute("stroke") == Some(c)))
            .map(|n| points(&n))
            .filter(|p| p.len() > 2);
        for t in traces {
            let b = bounds(&t);
            assert!(
                legends.iter().all(|&l| !overlap(l, b)),
                "{}: {b:?}",
                c.title
            );
        }
        let texts = doc.descendants().filter(|n| n.has_tag_name("text"));
        let labelled = texts
            .filter_map(|n| {
                Some((
                    n.attribute("x")?.parse().ok()?,
                    n.attribute("y")?.parse().ok()?,
                ))
            })
            .filter(|&(x, y): &(f64, f64)| {
                legends
                    .iter()
                    .any(|l| overlap(*l, (x, y, x + 1.0, y + 1.0)))
            })
            .count();
        assert!(labelled >= legends.len(), "{}: empty legends", c.title);
    }
}

/// The SVG has a text element that reads `text`.
fn has_text(svg: &str, text: &str) -> bool {
    let doc = Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .any(|n| n.text().is_some_and(|t| t.trim() == text))
}

/// Forces of tens of kilonewtons are drawn in kN (the limits still where the platform puts
/// them, `speed_and_force_charts_draw_the_limits_of_the_platform`), a stroke of a metre in
/// m; the prefix follows the magnitude.
#[test]
fn units_follow_the_magnitude() {
    use super::panel::{YUnit, engineering};
    let l = CallContext::default();
    let (_, forces) =
        run_check(&failing(), &l, false, Wanted::One(ChartKind::Forces), "c").unwrap();
    let c = &forces[0].chart;
    assert!(
        has_text(&c.svg, "force (kN)") && c.frames[0].y_scale == 1e3,
        "{}",
        c.title
    );
    let (_, strokes) =
        run_check(&failing(), &l, false, Wanted::One(ChartKind::Strokes), "c").unwrap();
    assert!(has_text(&strokes[0].chart.svg, "stroke (m)"));
    assert_eq!(engineering(YUnit::Newton, 950.0), (1.0, "N"));
    assert_eq!(engineering(YUnit::Newton, 53_900.0), (1e3, "kN"));
    assert_eq!(engineering(YUnit::Newton, 2.5e6), (1e6, "MN"));
    assert_eq!(engineering(YUnit::Metre, 0.05), (1e-3, "mm"));
    assert_eq!(engineering(YUnit::Metre, 1.45), (1.0, "m"));
    assert_eq!(engineering(YUnit::AsLabelled, 1e9), (1.0, ""));
}

/// The amplitude-frequency envelope spans decades (amplitude falls as 1/f^2 where the
/// acceleration binds): drawn on a log axis exactly where the panel's amplitudes span more
/// than ten times, and the drawn line reads back the report's amplitudes.
#[test]
fn a_wide_amplitude_axis_is_logarithmic() {
    let e = datasheet();
    let c = super::for_envelope(&e.platform, &e.envelope, ChartKind::Envelope, "c").unwrap();
    let doc = Document::parse(&c.svg).unwrap();
    let mut logs = 0;
    for (f, curve) in c.frames.iter().zip(&e.envelope.amplitude_frequency) {
        let a: Vec<f64> = curve.points.iter().map(|p| p.amplitude).collect();
        let positive = a.iter().copied().filter(|&v| v > 0.0);
        let (lo, hi) = positive.fold((f64::MAX, 0.0f64), |(l, h), v| (l.min(v), h.max(v)));
        assert_eq!(f.y_log, hi > 10.0 * lo, "{:?}: {a:?}", curve.dof);
        logs += usize::from(f.y_log);
        let line = lines(&doc, &hex(style::series(0)), f)
            .into_iter()
            .max_by_key(|q| q.len())
            .unwrap();
        for (p, v) in line.iter().zip(a.iter().filter(|&&v| v > 0.0 || !f.y_log)) {
            let read = f.y_at(p.1);
            let tol = if f.y_log { 0.02 * v } else { f.y_per_px() };
            assert!((read - v).abs() <= tol, "{:?}: {read} vs {v}", curve.dof);
        }
    }
    assert!(logs > 0, "no panel of the 6x3's envelope spans a decade");
}

/// Linear RGB in [0, 1] to CIELAB (D65).
fn lab([r, g, b]: [f64; 3]) -> [f64; 3] {
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f64| {
        if t > 216.0 / 24389.0 {
            t.cbrt()
        } else {
            (24389.0 / 27.0 * t + 16.0) / 116.0
        }
    };
    [
        116.0 * f(y) - 16.0,
        500.0 * (f(x) - f(y)),
        200.0 * (f(y) - f(z)),
    ]
}

/// A colour in linear RGB as seen with full deuteranopia, protanopia or tritanopia (Machado,
/// Oliveira and Fernandes 2009, severity 1, on linear RGB), clipped to the gamut; `None`:
/// normal vision.
fn seen(c: plotters::style::RGBColor, m: Option<&[[f64; 3]; 3]>) -> [f64; 3] {
    let lin = |v: u8| {
        let v = v as f64 / 255.0;
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    let l = [lin(c.0), lin(c.1), lin(c.2)];
    let Some(m) = m else { return l };
    std::array::from_fn(|i| (m[i][0] * l[0] + m[i][1] * l[1] + m[i][2] * l[2]).clamp(0.0, 1.0))
}

/// The trace palette with the line roles: every pair at least 15 CIELAB units apart (CIE76)
/// in normal vision and under each simulated colour-vision deficiency, and every colour
/// stands off the white background.
#[test]
fn palette_is_told_apart_by_colour_blind_readers() {
    const DEUTAN: [[f64; 3]; 3] = [
        [0.367322, 0.860646, -0.227968],
        [0.280085, 0.672501, 0.047413],
        [-0.011820, 0.042940, 0.968881],
    ];
    const PROTAN: [[f64; 3]; 3] = [
        [0.152286, 1.052583, -0.204868],
        [0.114503, 0.786281, 0.099216],
        [-0.003882, -0.048116, 1.051998],
    ];
    const TRITAN: [[f64; 3]; 3] = [
        [1.255528, -0.076749, -0.178779],
        [-0.078411, 0.930809, 0.147602],
        [0.004733, 0.691367, 0.303900],
    ];
    let colours: Vec<_> = style::SERIES.iter().chain(&style::ROLES).copied().collect();
    let white = plotters::style::RGBColor(255, 255, 255);
    for m in [None, Some(&DEUTAN), Some(&PROTAN), Some(&TRITAN)] {
        let de = |a, b| {
            let (p, q) = (lab(seen(a, m)), lab(seen(b, m)));
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        };
        for (i, &a) in colours.iter().enumerate() {
            assert!(
                de(a, white) >= 20.0,
                "{} on white: {:.1}",
                hex(a),
                de(a, white)
            );
            for &b in &colours[i + 1..] {
                assert!(
                    de(a, b) >= 15.0,
                    "{} and {}: {:.1}",
                    hex(a),
                    hex(b),
                    de(a, b)
                );
            }
        }
    }
}
