//! Which chart a caller asks for (`?chart=`), drawn by `chart`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// What a chart shows.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    ToSchema,
    strum::IntoStaticStr,
    strum::EnumIter,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum ChartKind {
    /// Leg strokes against time: the usable band, the end stops, the violations.
    Strokes,
    /// Leg speeds and accelerations against their limits.
    Speeds,
    /// Actuator forces against push and pull capacity (and the speed-derated limit); the
    /// load locus against the valve parabola for hydraulic legs.
    Forces,
    /// Hinge and foot lift-off margin and force-angle stability against time.
    Hinges,
    /// Tip-over limit angle per tilt direction, coloured by what binds.
    Tipover,
    /// Natural frequencies against the trajectory's acceleration spectrum.
    Frequencies,
    /// The datasheet's amplitude-frequency envelope per DOF.
    Envelope,
    /// The datasheet's combined-DOF polygons.
    Polygons,
}

impl ChartKind {
    /// The charts of a check.
    pub const CHECK: [ChartKind; 6] = [
        ChartKind::Strokes,
        ChartKind::Speeds,
        ChartKind::Forces,
        ChartKind::Hinges,
        ChartKind::Tipover,
        ChartKind::Frequencies,
    ];
    /// The charts of the datasheet (`/v1/envelope`).
    pub const ENVELOPE: [ChartKind; 2] = [ChartKind::Envelope, ChartKind::Polygons];

    /// As the API spells it.
    pub fn label(self) -> &'static str {
        self.into()
    }
}
