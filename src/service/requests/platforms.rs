//! GET /v1/platforms and /v1/platforms/{name}: the presets with their key figures and full
//! descriptions.

use serde::Serialize;
use utoipa::ToSchema;

use super::kinematics::Si;
use crate::description::{Dof6, PlatformDescription};
use crate::ground::pose::DOF_NAMES;
use crate::model::Platform;
use crate::model::kinematics;

/// One line of GET /v1/platforms.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PlatformSummary {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    pub legs: usize,
    pub actuated_legs: usize,
    /// The coordinates a trajectory may move.
    pub free_dofs: Vec<String>,
    /// Neutral pose, absolute in B (m, deg).
    pub neutral: Dof6,
    /// Scaled-Jacobian condition number at the neutral pose.
    pub condition_number_at_neutral: f64,
    pub singularity_limit: f64,
}

impl PlatformSummary {
    pub fn of(p: &Platform) -> Self {
        let free = p.free_dofs();
        PlatformSummary {
            name: p.name.clone(),
            source: p.description.source.clone(),
            legs: p.legs.len(),
            actuated_legs: p.actuated.len(),
            free_dofs: (0..6)
                .filter(|&k| free[k])
                .map(|k| DOF_NAMES[k].to_string())
                .collect(),
            neutral: Dof6::from_si(&p.neutral, super::kinematics::Convention::default()),
            condition_number_at_neutral: kinematics::condition_number_at(p, &p.neutral),
            singularity_limit: p.singularity_limit,
        }
    }
}

/// GET /v1/platforms/{name}: the summary and the full description (every leg explicit).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PlatformDetail {
    pub summary: PlatformSummary,
    /// 0 for a built-in preset; 1, 2, ... for registered revisions.
    pub revision: i64,
    /// SHA-256 (hex) of `description` as printed here (canonical JSON).
    pub sha256: String,
    pub description: PlatformDescription,
}

impl PlatformDetail {
    /// A preset (revision 0).
    pub fn of(p: &Platform) -> Self {
        Self::at(p, 0)
    }

    /// `p` as revision `revision`.
    pub fn at(p: &Platform, revision: i64) -> Self {
        PlatformDetail {
            summary: PlatformSummary::of(p),
            revision,
            sha256: super::description_sha256(&p.description),
            description: p.description.clone(),
        }
    }
}
