//! The charts' colours, one per role, so a reader (and a test) tells a limit from a trace.

use plotters::style::RGBColor;

/// Width of every chart (px): readable on a 1080p console and in the README.
pub const WIDTH_PX: u32 = 1200;
/// Height of the title strip (px).
pub const TITLE_PX: u32 = 44;
/// Pixel columns a trace is decimated to (about the plotting width of a full-width panel).
pub const COLUMNS: usize = 1_100;

/// Limit lines (capacity, speed, acceleration, zero margin, half frequency).
pub const LIMIT: RGBColor = RGBColor(170, 0, 17);
/// Mechanical end stops.
pub const END_STOP: RGBColor = RGBColor(0, 0, 0);
/// The stroke kept free beyond the usable band, up to the end stops.
pub const MARGIN: RGBColor = RGBColor(215, 215, 215);
/// Time intervals of a violation.
pub const VIOLATION: RGBColor = RGBColor(255, 214, 214);
/// A limit that moves with time (the speed-derated capacity).
pub const DERATED: RGBColor = RGBColor(255, 170, 34);
/// Reference lines that are not limits (natural frequencies, content frequency, a
/// datasheet's bound).
pub const REFERENCE: RGBColor = RGBColor(136, 102, 255);
/// The frame of a panel's legend (drawn below the plot, never over a trace).
pub const LEGEND_BORDER: RGBColor = RGBColor(160, 160, 161);
/// Verdict colours of the title.
pub const PASS: RGBColor = RGBColor(20, 120, 40);
pub const FAIL: RGBColor = RGBColor(190, 20, 20);

/// Trace colours: Paul Tol's "muted" scheme (made for colour-blind readers), nine hues of
/// different lightness, one per leg of the largest platform. With the line roles above they
/// stay at least 15 CIELAB units apart in normal vision and under simulated deuteranopia,
/// protanopia and tritanopia (`tests::palette_is_told_apart_by_colour_blind_readers`).
pub const SERIES: [RGBColor; 9] = [
    RGBColor(0x33, 0x22, 0x88),
    RGBColor(0x11, 0x77, 0x33),
    RGBColor(0x44, 0xAA, 0x99),
    RGBColor(0x88, 0xCC, 0xEE),
    RGBColor(0xDD, 0xCC, 0x77),
    RGBColor(0xCC, 0x66, 0x77),
    RGBColor(0xAA, 0x44, 0x99),
    RGBColor(0x88, 0x22, 0x55),
    RGBColor(0x99, 0x99, 0x33),
];

/// The line colours with a role (limits, end stops, derated capacity, references).
pub const ROLES: [RGBColor; 4] = [LIMIT, END_STOP, DERATED, REFERENCE];

/// The colour of trace `i`.
pub fn series(i: usize) -> RGBColor {
    SERIES[i % SERIES.len()]
}

/// `#rrggbb`, as the SVG writes a colour.
pub fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}
