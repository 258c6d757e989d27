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

/// The axes a caller's poses are written in. Both are right-handed with x forward and the
/// attitude Rz(yaw) Ry(pitch) Rx(roll); they differ by a half turn about x.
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
pub enum Axes {
    /// x forward, y left, z up: positive heave up, positive roll right side down, positive
    /// pitch nose down, positive yaw nose left.
    #[default]
    ZUp,
    /// Aerospace body axes, x forward, y right, z down: positive sway right, positive heave
    /// down, positive roll right wing down, positive pitch nose up, positive yaw nose right.
    Aerospace,
}

impl Axes {
    /// The sign each coordinate (and its rates) takes from z-up to these axes: a half turn
    /// about x flips y and z, so sway, heave, pitch and yaw change sign.
    pub fn signs(self) -> [f64; 6] {
        match self {
            Axes::ZUp => [1.0; 6],
            Axes::Aerospace => [1.0, -1.0, -1.0, 1.0, -1.0, -1.0],
        }
    }

    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// How rates and accelerations are estimated from sampled rows that do not carry them.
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
pub enum DerivativeMethod {
    /// Local quartic least-squares fits (Savitzky-Golay on the actual grid), the window
    /// chosen per sample from the data's resolution and noise: cutoff `bandwidth_hz`, wider
    /// windows (to a quarter of it) only where the data show no motion they would flatten.
    #[default]
    Smooth,
    /// Three-point differences of neighbouring samples: exact on clean data, dominated by
    /// the rounding of an export (a 0.1 mm step at 1 kHz is 100 m/s^2 of acceleration noise).
    ThreePoint,
}

/// The derivative estimate of sampled rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DerivativeOptions {
    #[serde(default)]
    pub method: DerivativeMethod,
    /// Cutoff of the smooth method (Hz): accelerations at this frequency keep 71 % (-3 dB),
    /// at half of it 97 %. Default 20: motion bases follow little above 10 to 20 Hz.
    #[serde(default = "default_bandwidth_hz")]
    #[schema(minimum = 0.001, maximum = 10000, example = 20.0)]
    pub bandwidth_hz: f64,
}

impl Default for DerivativeOptions {
    fn default() -> Self {
        Self {
            method: DerivativeMethod::default(),
            bandwidth_hz: default_bandwidth_hz(),
        }
    }
}

pub fn default_bandwidth_hz() -> f64 {
    20.0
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
    /// The axes the poses are written in (and the answer's poses are given back in).
    #[serde(default)]
    pub axes: Axes,
    /// How rates and accelerations are estimated for rows without them.
    #[serde(default)]
    pub derivatives: DerivativeOptions,
    /// The trajectory continues a motion in progress. By default the platform is at rest
    /// before the first sample, so a first sample that moves is a step in velocity (an
    /// unbounded acceleration: a `start_step` violation); true says it is not.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub continues_motion: bool,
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
    /// Ramp of the sinusoids from 0 to full amplitude (a few seconds keeps a hexapod's
    /// start-up transient small).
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

impl TrajectoryInput {
    /// Sampled rows with every convention at its default (offsets, degrees, z up, smooth
    /// derivatives).
    pub fn from_rows(rows: FlatRows) -> Self {
        Self {
            absolute: false,
            angle_unit: AngleUnit::default(),
            axes: Axes::default(),
            derivatives: DerivativeOptions::default(),
            continues_motion: false,
            rows: Some(rows),
            analytic: None,
        }
    }

    /// Sinusoids with every convention at its default.
    pub fn from_analytic(analytic: AnalyticTrajectory) -> Self {
        Self {
            rows: None,
            analytic: Some(analytic),
            ..Self::from_rows(FlatRows::default())
        }
    }
}
