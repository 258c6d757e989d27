//! The one drawing mechanism of every chart: a grid of panels, each a Cartesian plot with
//! traces, horizontal limits, shaded margins, violation intervals and reference lines,
//! under a title that carries the verdict.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::columns;
use super::style::{self, COLUMNS, TITLE_PX, WIDTH_PX};
use super::{Chart, Frame};
use crate::ground::error::{Error, Result};

/// How a trace is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line through the samples, decimated min/max per pixel column.
    Line,
    /// A dot per sample (at most one per 2 px cell): a locus, not a time history.
    Dots,
}

/// One named trace.
#[derive(Debug, Clone)]
pub struct Trace {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    /// A role colour instead of the series palette (e.g. the derated capacity).
    pub colour: Option<RGBColor>,
}

impl Trace {
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            mark: Mark::Line,
            colour: None,
        }
    }
}

/// A horizontal (or vertical) line at a value, with what it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    pub value: f64,
    pub label: String,
    pub colour: RGBColor,
}

impl Level {
    pub fn limit(value: f64, label: impl Into<String>) -> Self {
        Self {
            value,
            label: label.into(),
            colour: style::LIMIT,
        }
    }
}

/// One panel of a chart.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The x range (data units; log10 of them when `x_log`).
    pub x_range: (f64, f64),
    /// Draw x on a log10 axis (frequencies).
    pub x_log: bool,
    /// x is time (s).
    pub x_time: bool,
    pub traces: Vec<Trace>,
    /// Horizontal lines: limits, end stops.
    pub levels: Vec<Level>,
    /// Vertical lines: natural frequencies, a marked time.
    pub verticals: Vec<Level>,
    /// y ranges shaded as margins (beyond the usable band).
    pub margins: Vec<(f64, f64)>,
    /// x ranges shaded as violations.
    pub intervals: Vec<(f64, f64)>,
    /// Always show y = 0 (margins, forces).
    pub include_zero: bool,
}

pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Draw `panels` in `cols` columns, `panel_px` high each, under `title` coloured by `pass`
/// (`None`: no verdict, a datasheet).
pub fn draw(
    title: &str,
    pass: Option<bool>,
    panels: &[Panel],
    cols: usize,
    panel_px: u32,
) -> Result<Chart> {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let height = TITLE_PX + rows as u32 * panel_px;
    let mut svg = String::new();
    let mut frames = Vec::with_capacity(panels.len());
    {
        let (root, body) = canvas(&mut svg, height, title, pass)?;
        let columns = COLUMNS / cols;
        for (area, p) in body.split_evenly((rows, cols)).iter().zip(panels) {
            frames.push(draw_panel(area, p, columns)?);
        }
        root.present().map_err(drawing)?;
    }
    Ok(Chart {
        title: title.to_string(),
        svg,
        frames,
    })
}

/// A white picture `height` px high with `title` in its strip, coloured by the verdict
/// (`None`: no verdict, a datasheet): the root (to present) and the area below the title.
pub fn canvas<'a>(
    svg: &'a mut String,
    height: u32,
    title: &str,
    pass: Option<bool>,
) -> Result<(Area<'a>, Area<'a>)> {
    let root = SVGBackend::with_string(svg, (WIDTH_PX, height)).into_drawing_area();
    root.fill(&WHITE).map_err(drawing)?;
    let (head, body) = root.split_vertically(TITLE_PX);
    let colour = match pass {
        Some(true) => style::PASS,
        Some(false) => style::FAIL,
        None => BLACK,
    };
    let font = ("sans-serif", 22).into_font().color(&colour);
    head.draw_text(title, &font, (12, 12)).map_err(drawing)?;
    Ok((root, body))
}

/// Map a plotters failure (it can only fail on a broken backend) to an error.
pub fn drawing<E: std::fmt::Debug>(e: E) -> Error {
    Error::Drawing(format!("{e:?}"))
}

/// The y range that shows every trace, level and margin, padded by 6 %.
fn y_range(p: &Panel) -> (f64, f64) {
    let values = p
        .traces
        .iter()
        .flat_map(|t| t.points.iter().map(|q| q.1))
        .chain(p.levels.iter().map(|l| l.value))
        .chain(p.margins.iter().flat_map(|m| [m.0, m.1]))
        .chain(p.include_zero.then_some(0.0))
        .filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06)
        .max(hi.abs().max(lo.abs()) * 1e-3)
        .max(1e-9);
    (lo - pad, hi + pad)
}

fn draw_panel(area: &Area, p: &Panel, columns: usize) -> Result<Frame> {
    let (x0, x1) = p.x_range;
    let (y0, y1) = y_range(p);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(drawing)?;
    let log = p.x_log;
    // On a log axis the ticks fall between decades: two significant digits read best.
    let x_fmt = move |v: &f64| {
        if log {
            format!("{}", round_to(10f64.powf(*v), 2))
        } else {
            format!("{}", round_sig(*v))
        }
    };
    chart
        .configure_mesh()
        .x_labels(if log { 8 } else { 10 })
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&|v| format!("{}", round_sig(*v)))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(drawing)?;
    draw_content(&mut chart, p, (x0, x1), (y0, y1), columns)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(drawing)?;
    let (a, b) = (
        chart.backend_coord(&(x0, y0)),
        chart.backend_coord(&(x1, y1)),
    );
    Ok(Frame {
        x_px: (a.0, b.0),
        y_px: (a.1, b.1),
        x: (x0, x1),
        y: (y0, y1),
        x_log: p.x_log,
        x_time: p.x_time,
    })
}

/// A panel's violation intervals, margins, traces, levels and verticals.
fn draw_content(
    chart: &mut Cart,
    p: &Panel,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    columns: usize,
) -> Result<()> {
    let fill = |c: RGBColor| c.filled();
    chart
        .draw_series(
            p.intervals
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, y0), (b.max(a), y1)], fill(style::VIOLATION))),
        )
        .map_err(drawing)?;
    chart
        .draw_series(
            p.margins
                .iter()
                .map(|&(a, b)| Rectangle::new([(x0, a), (x1, b)], fill(style::MARGIN))),
        )
        .map_err(drawing)?;
    for (i, t) in p.traces.iter().enumerate() {
        let colour = t.colour.unwrap_or(style::series(i));
        draw_trace(chart, t, colour, (x0, x1), columns)?;
    }
    let lines = p
        .levels
        .iter()
        .map(|l| (l, [(x0, l.value), (x1, l.value)]))
        .chain(
            p.verticals
                .iter()
                .map(|l| (l, [(l.value, y0), (l.value, y1)])),
        );
    for (l, ends) in lines {
        let s = chart
            .draw_series(LineSeries::new(ends, l.colour.stroke_width(2)))
            .map_err(drawing)?;
        legend(s, &l.label, l.colour);
    }
    Ok(())
}

type Cart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_trace(
    chart: &mut Cart,
    t: &Trace,
    c: RGBColor,
    x: (f64, f64),
    columns: usize,
) -> Result<()> {
    let mut labelled = false;
    match t.mark {
        Mark::Line => {
            for run in columns::min_max(t.points.iter().copied(), x, columns) {
                let s = chart
                    .draw_series(LineSeries::new(run, c.stroke_width(1)))
                    .map_err(drawing)?;
                if !labelled {
                    legend(s, &t.name, c);
                    labelled = true;
                }
            }
        }
        Mark::Dots => {
            let s = chart
                .draw_series(
                    cells(chart, &t.points)
                        .into_iter()
                        .map(|p| Circle::new(p, 2, c.filled())),
                )
                .map_err(drawing)?;
            legend(s, &t.name, c);
        }
    }
    Ok(())
}

/// One point per 2 px cell, in first-seen order: a locus of 60 000 samples stays a few
/// thousand SVG elements.
fn cells(chart: &Cart, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut seen = std::collections::HashSet::new();
    points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .filter(|p| {
            let (x, y) = chart.backend_coord(p);
            seen.insert((x / 2, y / 2))
        })
        .copied()
        .collect()
}

fn legend<DB: DrawingBackend>(
    s: &mut plotters::chart::SeriesAnno<'_, DB>,
    label: &str,
    c: RGBColor,
) {
    if !label.is_empty() {
        s.label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
}

/// A tick label of at most 4 significant digits, without float noise.
fn round_sig(v: f64) -> f64 {
    round_to(v, 4)
}

/// `v` to `digits` significant digits.
fn round_to(v: f64, digits: i32) -> f64 {
    // A tick at zero computed as 1e-17 is zero.
    if v.abs() < 1e-9 || !v.is_finite() {
        return 0.0;
    }
    let scale = 10f64.powi(digits - 1 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}
