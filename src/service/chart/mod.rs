//! Charts as SVG, drawn by the server from a report (plotters' SVG backend): leg strokes,
//! speeds and accelerations, forces and the valve locus, hinge margins, the tip-over polar,
//! natural frequencies against the trajectory's spectrum, and the datasheet's envelope and
//! polygons. One mechanism draws them all (`panel`); traces are decimated min/max per pixel
//! column (`columns`), so a one-sample spike is never lost. The same report gives the same
//! bytes.

mod check;
pub mod columns;
mod datasheet;
mod panel;
mod polar;
pub mod style;

use serde::Serialize;
use utoipa::ToSchema;

pub use crate::description::ChartKind;
pub use check::{CheckInput, Wanted, for_check};
pub use datasheet::for_envelope;

/// Where a panel's data lie in the picture: drawn (x, y) maps linearly to pixels, so a
/// reader can mark a time (the console page does) or check a line's value (the tests do).
/// y is drawn in units of `y_scale` SI units (kN: 1000), as log10 of them when `y_log`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct Frame {
    /// Pixel x of `x.0` and of `x.1`.
    pub x_px: (i32, i32),
    /// Pixel y of `y.0` and of `y.1` (y grows downwards).
    pub y_px: (i32, i32),
    /// The data range along x (log10 of it when `x_log`).
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub x_log: bool,
    /// x is time (s): a marked time can be drawn on it.
    pub x_time: bool,
    /// The range along y is log10 of the drawn values.
    pub y_log: bool,
    /// SI value of one drawn unit along y (1000 where forces are drawn in kN, 0.001 for
    /// mm; 1 where the label gives the unit).
    pub y_scale: f64,
}

impl Frame {
    /// The value (SI, or the label's unit) at pixel row `py`.
    pub fn y_at(&self, py: f64) -> f64 {
        let (a, b) = (self.y_px.0 as f64, self.y_px.1 as f64);
        let drawn = self.y.0 + (py - a) / (b - a) * (self.y.1 - self.y.0);
        self.y_scale * if self.y_log { 10f64.powf(drawn) } else { drawn }
    }

    /// The data x of pixel column `px` (log10 of it when `x_log`).
    pub fn x_at(&self, px: f64) -> f64 {
        let (a, b) = (self.x_px.0 as f64, self.x_px.1 as f64);
        self.x.0 + (px - a) / (b - a) * (self.x.1 - self.x.0)
    }

    /// The pixel column of data x.
    pub fn px_of(&self, x: f64) -> f64 {
        let (a, b) = (self.x_px.0 as f64, self.x_px.1 as f64);
        a + (x - self.x.0) / (self.x.1 - self.x.0) * (b - a)
    }

    /// Value units (as `y_at`) per pixel along a linear y axis.
    pub fn y_per_px(&self) -> f64 {
        self.y_scale * ((self.y.1 - self.y.0) / (self.y_px.1 - self.y_px.0) as f64).abs()
    }
}

/// One drawn chart.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Chart {
    pub title: String,
    /// The picture (image/svg+xml).
    pub svg: String,
    /// Per panel, in drawing order (rows, then columns).
    pub frames: Vec<Frame>,
}

/// A chart with its kind, for a JSON answer that carries several.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct NamedChart {
    pub kind: ChartKind,
    #[serde(flatten)]
    pub chart: Chart,
}

/// A check's report, with every chart it has when asked (`POST /v1/check?charts=true`).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ChartedReport {
    #[serde(flatten)]
    pub report: crate::service::requests::Report,
    /// With `?charts=true`: each chart the check has.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub charts: Option<Vec<NamedChart>>,
}

#[cfg(test)]
mod tests;
