//! The tip-over polar chart: the limit tilt angle per direction (radius, deg) around the
//! level pose, each direction coloured by what binds there.

use plotters::prelude::*;

use super::panel::{self, drawing};
use super::style::{self, TITLE_PX};
use super::{Chart, Frame};
use crate::analysis::tipover::{DirectionLimit, LimitStatus, TipoverReport};
use crate::ground::error::Result;

/// Height of the polar chart (px): a square plot beside its legend.
const HEIGHT_PX: u32 = 760;

/// Radius and colour class of one direction: its limit (or the searched maximum when none
/// was reached, 0 when the level pose is infeasible) and its binding's name.
fn point(d: &DirectionLimit, max_tilt_deg: f64) -> (f64, String) {
    match d.status {
        LimitStatus::Limited => (
            d.limit_deg.unwrap_or(0.0),
            d.binding
                .as_ref()
                .map_or_else(|| "limit".into(), |b| b.text.clone()),
        ),
        LimitStatus::NotReached => (max_tilt_deg, format!("no limit up to {max_tilt_deg} deg")),
        LimitStatus::InfeasibleLevel => (0.0, "infeasible when level".into()),
    }
}

/// Draw the sweep of `t`.
pub fn tipover(title: &str, pass: Option<bool>, t: &TipoverReport) -> Result<Chart> {
    let r_max = t.max_tilt_deg.max(1e-3) * 1.08;
    let points: Vec<(f64, f64, String)> = t
        .sweep
        .iter()
        .map(|d| {
            let (r, b) = point(d, t.max_tilt_deg);
            let a = d.direction_deg.to_radians();
            (r * a.cos(), r * a.sin(), b)
        })
        .collect();
    let mut classes: Vec<&str> = points.iter().map(|p| p.2.as_str()).collect();
    classes.sort_unstable();
    classes.dedup();
    let mut svg = String::new();
    let frame;
    {
        let (root, body) = panel::canvas(&mut svg, HEIGHT_PX, title, pass)?;
        let side = HEIGHT_PX - TITLE_PX;
        let (plot, beside) = body.split_horizontally(side + 80);
        let mut chart = ChartBuilder::on(&plot)
            .caption(
                format!(
                    "limit tilt (deg) per direction: 0 = roll +, 90 = pitch +; yaw {} deg",
                    t.yaw_deg
                ),
                ("sans-serif", 15),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(-r_max..r_max, -r_max..r_max)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("tilt about x (deg)")
            .y_desc("tilt about y (deg)")
            .draw()
            .map_err(drawing)?;
        rings(&mut chart, t.max_tilt_deg)?;
        directions(&mut chart, &points, &classes)?;
        legend(&beside, &classes)?;
        let (a, b) = (
            chart.backend_coord(&(-r_max, -r_max)),
            chart.backend_coord(&(r_max, r_max)),
        );
        frame = Frame {
            x_px: (a.0, b.0),
            y_px: (a.1, b.1),
            x: (-r_max, r_max),
            y: (-r_max, r_max),
            x_log: false,
            x_time: false,
            y_log: false,
            y_scale: 1.0,
        };
        root.present().map_err(drawing)?;
    }
    Ok(Chart {
        title: title.to_string(),
        svg,
        frames: vec![frame],
    })
}

type Cart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The legend beside the plot, 40 px down: a dot per binding class, the limit outline.
fn legend(beside: &panel::Area, classes: &[&str]) -> Result<()> {
    let entries: Vec<panel::Entry> = classes
        .iter()
        .enumerate()
        .map(|(k, class)| panel::Entry {
            label: class,
            colour: style::series(k),
            dot: true,
        })
        .chain(std::iter::once(panel::Entry {
            label: "tip-over limit",
            colour: style::LIMIT,
            dot: false,
        }))
        .collect();
    let column = beside.margin(40, 0, 0, 12);
    let (spots, height) = panel::legend_layout(&entries, column.dim_in_pixel().0);
    let (strip, _) = column.split_vertically(height);
    panel::draw_legend(&strip, &entries, &spots)
}

/// A dot per direction, coloured by its binding's class, and the outline of the limits.
fn directions(chart: &mut Cart, points: &[(f64, f64, String)], classes: &[&str]) -> Result<()> {
    for (k, class) in classes.iter().enumerate() {
        let c = style::series(k);
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.2 == *class)
                    .map(|p| Circle::new((p.0, p.1), 4, c.filled())),
            )
            .map_err(drawing)?;
    }
    let mut outline: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
    outline.extend(outline.first().copied());
    chart
        .draw_series(LineSeries::new(outline, style::LIMIT.stroke_width(2)))
        .map_err(drawing)?;
    Ok(())
}

/// Grey rings every quarter of the searched range, and the eight principal directions.
fn rings(chart: &mut Cart, max_tilt_deg: f64) -> Result<()> {
    let grey = RGBColor(200, 200, 200);
    for k in 1..=4 {
        let r = max_tilt_deg * k as f64 / 4.0;
        let ring = (0..=120).map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 120.0;
            (r * a.cos(), r * a.sin())
        });
        chart
            .draw_series(LineSeries::new(ring, grey.stroke_width(1)))
            .map_err(drawing)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{r:.1}"),
                (r * 0.72, r * 0.70),
                ("sans-serif", 11),
            )))
            .map_err(drawing)?;
    }
    for k in 0..8 {
        let a = std::f64::consts::FRAC_PI_4 * k as f64;
        let spoke = [(0.0, 0.0), (max_tilt_deg * a.cos(), max_tilt_deg * a.sin())];
        chart
            .draw_series(LineSeries::new(spoke, grey.stroke_width(1)))
            .map_err(drawing)?;
    }
    Ok(())
}
