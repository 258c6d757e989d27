//! The charts' colours, one per role, so a reader (and a test) tells a limit from a trace.

use plotters::style::RGBColor;

/// Width of every chart (px): readable on a 1080p console and in the README.
pub const WIDTH_PX: u32 = 1200;
/// Height of the title strip (px).
pub const TITLE_PX: u32 = 44;
/// Pixel columns a trace is decimated to (about the plotting width of a full-width panel).
pub const COLUMNS: usize = 1_100;

/// Limit lines (capacity, speed, acceleration, zero margin, half frequency).
pub const LIMIT: RGBColor = RGBColor(200, 30, 30);
/// Mechanical end stops.
pub const END_STOP: RGBColor = RGBColor(40, 40, 40);
/// The stroke kept free beyond the usable band, up to the end stops.
pub const MARGIN: RGBColor = RGBColor(215, 215, 215);
/// Time intervals of a violation.
pub const VIOLATION: RGBColor = RGBColor(255, 214, 214);
/// A limit that moves with time (the speed-derated capacity).
pub const DERATED: RGBColor = RGBColor(230, 120, 0);
/// Reference lines that are not limits (natural frequencies, content frequency).
pub const REFERENCE: RGBColor = RGBColor(90, 90, 200);
/// Verdict colours of the title.
pub const PASS: RGBColor = RGBColor(20, 120, 40);
pub const FAIL: RGBColor = RGBColor(190, 20, 20);

/// Trace colours (none of them a role colour above).
pub const SERIES: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
    RGBColor(255, 187, 120),
    RGBColor(0, 0, 128),
];

/// The colour of trace `i`.
pub fn series(i: usize) -> RGBColor {
    SERIES[i % SERIES.len()]
}

/// `#rrggbb`, as the SVG writes a colour.
pub fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}
