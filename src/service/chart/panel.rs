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

/// The SI unit of a panel's y values, when the drawing chooses the prefix that reads best.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YUnit {
    /// `y_label` carries its own unit.
    #[default]
    AsLabelled,
    /// Newtons: drawn in N, kN or MN.
    Newton,
    /// Metres: drawn in mm when every value is under 0.1 m, else in m.
    Metre,
}

/// The drawing's unit for values of `unit` whose largest magnitude is `peak`: (SI value of
/// one drawn unit, its symbol). Forces of tens of kilonewtons read as "53.9 kN", not
/// "53900"; a 50 mm stroke as "50", not "0.05".
pub fn engineering(unit: YUnit, peak: f64) -> (f64, &'static str) {
    match unit {
        YUnit::AsLabelled => (1.0, ""),
        YUnit::Newton if peak >= 1e6 => (1e6, "MN"),
        YUnit::Newton if peak >= 1e3 => (1e3, "kN"),
        YUnit::Newton => (1.0, "N"),
        YUnit::Metre if peak < 0.1 => (1e-3, "mm"),
        YUnit::Metre => (1.0, "m"),
    }
}

/// How a panel's y values are drawn: divided by `scale` (SI per drawn unit), on a log10
/// axis when `log`.
#[derive(Debug, Clone, Copy)]
struct YAxis {
    scale: f64,
    log: bool,
    unit: &'static str,
}

impl YAxis {
    /// The unit by the panel's largest value; a log axis when asked for and the positive
    /// trace values span more than a decade.
    fn of(p: &Panel) -> Self {
        let peak = y_values(p)
            .filter(|v| v.is_finite())
            .fold(0.0, |a: f64, v| a.max(v.abs()));
        let (scale, unit) = engineering(p.y_unit, peak);
        let (lo, hi) = trace_values(p)
            .filter(|&v| v.is_finite() && v > 0.0)
            .fold((f64::INFINITY, 0.0), |(a, b): (f64, f64), v| {
                (a.min(v), b.max(v))
            });
        let log = p.y_log_when_wide && lo.is_finite() && hi > 10.0 * lo;
        Self { scale, log, unit }
    }

    /// A value as drawn (NaN where a log axis has none).
    fn map(&self, v: f64) -> f64 {
        let v = v / self.scale;
        match self.log {
            true if v > 0.0 => v.log10(),
            true => f64::NAN,
            false => v,
        }
    }

    fn label(&self, p: &Panel) -> String {
        match p.y_unit {
            YUnit::AsLabelled => p.y_label.clone(),
            _ => format!("{} ({})", p.y_label, self.unit),
        }
    }
}

/// One panel of a chart.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    /// The quantity along y, with its unit unless `y_unit` lets the drawing choose it.
    pub y_label: String,
    pub y_unit: YUnit,
    /// Draw y on a log10 axis when the positive values span more than a decade
    /// (amplitudes over frequency); values <= 0 are then not drawn.
    pub y_log_when_wide: bool,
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

/// The y values of every trace point (SI).
fn trace_values(p: &Panel) -> impl Iterator<Item = f64> + '_ {
    p.traces.iter().flat_map(|t| t.points.iter().map(|q| q.1))
}

/// The y values a panel must show (SI): traces, levels and margins.
fn y_values(p: &Panel) -> impl Iterator<Item = f64> + '_ {
    trace_values(p)
        .chain(p.levels.iter().map(|l| l.value))
        .chain(p.margins.iter().flat_map(|m| [m.0, m.1]))
}

/// The y range (as drawn) that shows every trace, level and margin, padded by 6 %.
fn y_range(p: &Panel, axis: &YAxis) -> (f64, f64) {
    let values = y_values(p)
        .map(|v| axis.map(v))
        .chain((p.include_zero && !axis.log).then_some(0.0))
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
    let entries = legend_entries(p);
    let (w, h) = area.dim_in_pixel();
    let (spots, strip_px) = legend_layout(&entries, w);
    let (plot, strip) = area.split_vertically(h.saturating_sub(strip_px));
    let axis = YAxis::of(p);
    let (x0, x1) = p.x_range;
    let (y0, y1) = y_range(p, &axis);
    let mut chart = ChartBuilder::on(&plot)
        .caption(&p.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(drawing)?;
    let y_desc = axis.label(p);
    chart
        .configure_mesh()
        .x_labels(if p.x_log { 8 } else { 10 })
        .x_desc(p.x_label.as_str())
        .y_desc(y_desc.as_str())
        .x_label_formatter(&|v| tick(*v, p.x_log))
        .y_label_formatter(&|v| tick(*v, axis.log))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(drawing)?;
    draw_content(&mut chart, p, &axis, ((x0, x1), (y0, y1)), columns)?;
    draw_legend(&strip, &entries, &spots)?;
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
        y_log: axis.log,
        y_scale: axis.scale,
    })
}

/// A tick label; on a log axis (ticks between decades) two significant digits read best.
fn tick(v: f64, log: bool) -> String {
    if log {
        format!("{}", round_to(10f64.powf(v), 2))
    } else {
        format!("{}", round_sig(v))
    }
}

/// One line of a legend: a trace, a level or a vertical with a name.
pub struct Entry<'a> {
    pub label: &'a str,
    pub colour: RGBColor,
    /// Drawn as a dot (a locus, a class of points), else as a line.
    pub dot: bool,
}

/// The named traces, levels and verticals of `p`, each (label, colour) once.
fn legend_entries(p: &Panel) -> Vec<Entry<'_>> {
    let traces = p.traces.iter().enumerate().map(|(i, t)| Entry {
        label: &t.name,
        colour: t.colour.unwrap_or(style::series(i)),
        dot: t.mark == Mark::Dots,
    });
    let lines = p.levels.iter().chain(&p.verticals).map(|l| Entry {
        label: &l.label,
        colour: l.colour,
        dot: false,
    });
    let mut out: Vec<Entry> = Vec::new();
    for e in traces.chain(lines).filter(|e| !e.label.is_empty()) {
        if !out
            .iter()
            .any(|o| o.label == e.label && o.colour == e.colour)
        {
            out.push(e);
        }
    }
    out
}

const LEGEND_FONT_PX: u32 = 12;
const LEGEND_ROW_PX: i32 = 18;

/// Where each entry goes in a strip `width` px wide (rows of entries, wrapped), and the
/// strip's height (0 without entries). Text width is estimated at 0.6 em per character,
/// on the generous side, since an SVG has no font metrics.
pub fn legend_layout(entries: &[Entry], width: u32) -> (Vec<(i32, i32)>, u32) {
    if entries.is_empty() {
        return (Vec::new(), 0);
    }
    let (mut x, mut row) = (12, 0);
    let mut spots = Vec::with_capacity(entries.len());
    for e in entries {
        let text = (0.6 * LEGEND_FONT_PX as f64 * e.label.chars().count() as f64) as i32;
        let w = 26 + text + 18;
        if x > 12 && x + w > width as i32 - 12 {
            (x, row) = (12, row + 1);
        }
        spots.push((x, 6 + row * LEGEND_ROW_PX));
        x += w;
    }
    (spots, ((row + 1) * LEGEND_ROW_PX + 12) as u32)
}

/// The legend in its strip (below a panel's plot, beside the polar): a framed box, a line
/// (or dot) and a label per entry.
pub fn draw_legend(strip: &Area, entries: &[Entry], spots: &[(i32, i32)]) -> Result<()> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, h) = strip.dim_in_pixel();
    let frame = [(6, 2), (w as i32 - 6, h as i32 - 4)];
    strip
        .draw(&Rectangle::new(frame, style::LEGEND_BORDER.stroke_width(1)))
        .map_err(drawing)?;
    let font = ("sans-serif", LEGEND_FONT_PX).into_font();
    for (e, &(x, y)) in entries.iter().zip(spots) {
        let mid = y + LEGEND_ROW_PX / 2;
        if e.dot {
            let dot = Circle::new((x + 9, mid), 3, e.colour.filled());
            strip.draw(&dot).map_err(drawing)?;
        } else {
            let line = PathElement::new(vec![(x, mid), (x + 18, mid)], e.colour.stroke_width(2));
            strip.draw(&line).map_err(drawing)?;
        }
        let text = Text::new(e.label, (x + 24, mid - 7), font.clone());
        strip.draw(&text).map_err(drawing)?;
    }
    Ok(())
}

/// A panel's violation intervals, margins, traces, levels and verticals, y drawn by `axis`.
fn draw_content(
    chart: &mut Cart,
    p: &Panel,
    axis: &YAxis,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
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
    let margins = p.margins.iter().map(|&(a, b)| (axis.map(a), axis.map(b)));
    chart
        .draw_series(
            margins
                .filter(|m| m.0.is_finite() && m.1.is_finite())
                .map(|(a, b)| Rectangle::new([(x0, a), (x1, b)], fill(style::MARGIN))),
        )
        .map_err(drawing)?;
    for (i, t) in p.traces.iter().enumerate() {
        let colour = t.colour.unwrap_or(style::series(i));
        draw_trace(chart, t, axis, colour, (x0, x1), columns)?;
    }
    let lines = p
        .levels
        .iter()
        .map(|l| (l, axis.map(l.value)))
        .filter(|(_, y)| y.is_finite())
        .map(|(l, y)| (l, [(x0, y), (x1, y)]))
        .chain(
            p.verticals
                .iter()
                .map(|l| (l, [(l.value, y0), (l.value, y1)])),
        );
    for (l, ends) in lines {
        chart
            .draw_series(LineSeries::new(ends, l.colour.stroke_width(2)))
            .map_err(drawing)?;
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
    axis: &YAxis,
    c: RGBColor,
    x: (f64, f64),
    columns: usize,
) -> Result<()> {
    let drawn = t.points.iter().map(|&(px, py)| (px, axis.map(py)));
    match t.mark {
        Mark::Line => {
            for run in columns::min_max(drawn, x, columns) {
                chart
                    .draw_series(LineSeries::new(run, c.stroke_width(1)))
                    .map_err(drawing)?;
            }
        }
        Mark::Dots => {
            chart
                .draw_series(
                    cells(chart, drawn)
                        .into_iter()
                        .map(|p| Circle::new(p, 2, c.filled())),
                )
                .map_err(drawing)?;
        }
    }
    Ok(())
}

/// One point per 2 px cell, in first-seen order: a locus of 60 000 samples stays a few
/// thousand SVG elements.
fn cells(chart: &Cart, points: impl IntoIterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    let mut seen = std::collections::HashSet::new();
    points
        .into_iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .filter(|p| {
            let (x, y) = chart.backend_coord(p);
            seen.insert((x / 2, y / 2))
        })
        .collect()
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
