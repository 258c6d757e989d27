//! Wrenches a caller puts on the payload: constant, or sampled along the trajectory.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A constant wrench on the payload.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchDescription {
    /// Force in B (N).
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default)]
    pub force_n: [f64; 3],
    /// Moment in B (N m), besides the force's own moment.
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default)]
    pub moment_n_m: [f64; 3],
    /// Point of application in P (m).
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default)]
    pub point_m: [f64; 3],
}

/// A wrench on the payload that changes along the trajectory (e.g. measured machining
/// forces): linear between its samples, held beyond its ends. In B, applied at `point_m`
/// in P.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchSeries {
    /// Strictly increasing times (s), on the trajectory's clock.
    pub time_s: Vec<f64>,
    /// Force per time (N).
    pub force_n: Vec<[f64; 3]>,
    /// Moment per time (N m), besides the force's own; empty for none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub moment_n_m: Vec<[f64; 3]>,
    /// Point of application in P (m).
    #[serde(default)]
    #[schema(min_items = 3, max_items = 3)]
    pub point_m: [f64; 3],
}
