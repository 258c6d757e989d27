//! How a payload is held on the platform, or the machine on the floor, as a caller describes
//! each support.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The kind of a hinge, as a caller names it.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema, strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum HingeType {
    /// Takes a force in any direction (up to `capacity_n`).
    Bolted,
    /// Pushes only, along `normal_p`, with friction `friction_coefficient` across it.
    Resting,
    /// Takes a force in the plane of its two struts only (`plane_normal_p`).
    Bipod,
}

/// One hinge between the platform and the payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HingeDescription {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Hinge point in P (m).
    #[schema(min_items = 3, max_items = 3)]
    pub position_m: [f64; 3],
    pub kind: HingeType,
    /// Static friction coefficient (> 0) of a resting hinge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction_coefficient: Option<f64>,
    /// Normal of a bipod's strut plane, in P.
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane_normal_p: Option<[f64; 3]>,
    /// Support normal in P, pointing into the payload (the direction the platform pushes).
    /// Default +z of P.
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default = "up")]
    pub normal_p: [f64; 3],
    /// Largest reaction magnitude (N); absent: unlimited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capacity_n: Option<f64>,
}

/// +z of P.
pub fn up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
