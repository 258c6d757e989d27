//! Mass properties as a caller gives them: directly, or as parts.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A rigid body fixed to the platform (payload, or the platform's own structure), in P.
/// Either `mass_kg` (with `com_m` and `inertia_kg_m2`) or `parts`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BodyDescription {
    /// Mass (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Centre of mass in P (m). Default the origin.
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_m: Option<[f64; 3]>,
    /// Inertia tensor about the centre of mass, in P axes (kg m^2), rows of a symmetric
    /// positive-definite 3x3 matrix. Default zero (a point mass).
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<[[f64; 3]; 3]>,
    /// Parts, combined with the parallel-axis theorem.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(no_recursion)]
    pub parts: Vec<BodyDescription>,
}
