//! Poses, rates and accelerations as a caller writes them: six values named by DOF.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Six values named by DOF: offsets, absolute coordinates, rates or accelerations (m, m/s,
/// m/s^2 for surge, sway, heave; the angle unit, per s, per s^2 for roll, pitch, yaw).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Dof6 {
    #[serde(default)]
    pub surge: f64,
    #[serde(default)]
    pub sway: f64,
    #[serde(default)]
    pub heave: f64,
    #[serde(default)]
    pub roll: f64,
    #[serde(default)]
    pub pitch: f64,
    #[serde(default)]
    pub yaw: f64,
}

/// A pose with optional rates and accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseInput {
    #[serde(default)]
    pub pose: Dof6,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Dof6>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<Dof6>,
}
