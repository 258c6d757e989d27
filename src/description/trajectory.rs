//! A trajectory as a caller sends it: sampled rows (JSON or CSV) or analytic sinusoids.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::rows::FlatRows;

/// Unit of attitude angles (and their rates) in requests and reports.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    ToSchema,
    strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum AngleUnit {
    #[default]
    Deg,
    Rad,
}

impl AngleUnit {
    /// Radians per unit.
    pub fn to_rad(self) -> f64 {
        match self {
            AngleUnit::Deg => std::f64::consts::PI / 180.0,
            AngleUnit::Rad => 1.0,
        }
    }

    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// A trajectory as a caller sends it: `rows` or `analytic`, exactly one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryInput {
    /// The poses are absolute in B rather than offsets from the neutral pose.
    #[serde(default)]
    pub absolute: bool,
    /// Unit of roll, pitch, yaw and their rates and accelerations.
    #[serde(default)]
    pub angle_unit: AngleUnit,
    /// Sampled rows `[t, surge, sway, heave, roll, pitch, yaw]` (s, m, angle unit),
    /// optionally followed by the 6 rates and then the 6 accelerations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec<Vec<f64>>>)]
    pub rows: Option<FlatRows>,
    /// A sum of sinusoids per DOF.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analytic: Option<AnalyticTrajectory>,
}

/// x_k(t) = offset_k + m(t) sum_j A_j sin(w_j t + phase_j), with m the soft-start multiplier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AnalyticTrajectory {
    /// Length of the trajectory (s). Samples are at t = i / sample_rate_hz for i = 0, 1, ...
    /// up to duration_s inclusive: the last sample is at duration_s when it is a whole number
    /// of steps (to 1e-9 of a step), otherwise at the last step before it. At least two
    /// samples: duration_s * sample_rate_hz >= 1.
    pub duration_s: f64,
    /// Sampling rate (Hz).
    pub sample_rate_hz: f64,
    /// Ramp of the sinusoids from 0 to full amplitude (the 6x3 report recommends 5 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soft_start: Option<SoftStart>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surge: Option<DofMotion>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sway: Option<DofMotion>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heave: Option<DofMotion>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll: Option<DofMotion>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch: Option<DofMotion>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<DofMotion>,
}

/// One DOF: a constant offset and sinusoids. Lengths in m; angles in the trajectory's
/// `angle_unit` (deg by default).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DofMotion {
    #[serde(default)]
    pub offset: f64,
    #[serde(default)]
    pub sinusoids: Vec<Sinusoid>,
}

/// A sin(w t + phase); give exactly one of `frequency_hz` and `omega_rad_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Sinusoid {
    /// Amplitude (m, or the angle unit).
    pub amplitude: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega_rad_s: Option<f64>,
    /// Phase, in the trajectory's angle unit (deg by default).
    #[serde(default)]
    pub phase: f64,
}

/// Shape of the soft-start multiplier m(tau), tau = t / duration_s, m = 1 after the ramp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RampShape {
    /// m = tau: the report's ramp. Its kinks at both ends make the acceleration jump there
    /// (the impulses of m'' are not represented).
    Linear,
    /// m = 10 tau^3 - 15 tau^4 + 6 tau^5: smooth to the second derivative.
    #[default]
    Quintic,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SoftStart {
    /// Ramp length (s).
    pub duration_s: f64,
    #[serde(default)]
    pub shape: RampShape,
}
