//! Things a caller should know that are not limit violations: typed, so that a console can
//! act on the kind and a person can read the message.

use serde::Serialize;
use utoipa::ToSchema;

/// What a warning is about.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    ToSchema,
    strum::IntoStaticStr,
    strum::VariantArray,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum WarningKind {
    /// A leg's peak acceleration is within two noise floors of its limit: the verdict on it
    /// rests on the resolution of the samples.
    AccelerationNearNoiseFloor,
    /// Three-point differences of these samples would be dominated by their rounding.
    ThreePointNoiseDominated,
    /// The samples come slower than twice the derivative bandwidth.
    SampleRateBelowBandwidth,
    /// Too few samples for the smooth derivative: three-point differences were used.
    TooFewSamplesToSmooth,
    /// Angles declared in degrees that barely move while the translations do: probably
    /// radians.
    AnglesProbablyRadians,
    /// Translations far beyond the platform's stroke: probably millimetres.
    TranslationsProbablyMillimetres,
    /// CSV columns that were not used.
    ColumnsIgnored,
    /// DOF columns absent from a CSV, taken as zero.
    ColumnsMissing,
    /// CSV lines that repeated the previous line's time, dropped (`duplicate_times: drop`).
    DuplicateTimesDropped,
    /// The trajectory's content reaches half the platform's lowest natural frequency, above
    /// which a servo loop cannot follow it well.
    NearNaturalFrequency,
}

impl WarningKind {
    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// One warning: its kind and a sentence for a person.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Warning {
    pub kind: WarningKind,
    pub message: String,
}

impl Warning {
    pub fn new(kind: WarningKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
        }
    }
}
