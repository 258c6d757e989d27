//! POST /v1/tipover: the tip-over limit angles of a payload on its platform.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{DynamicsInput, Forces, Limits, PlatformRef, machine};
use crate::error::{Error, Result};
use crate::tipover::{self, TipoverOptions, TipoverReport};

/// POST /v1/tipover.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TipoverRequest {
    pub platform: PlatformRef,
    /// Payload (required), hinges, gravity, external wrench.
    pub dynamics: DynamicsInput,
    #[serde(default)]
    pub tipover: TipoverOptions,
}

/// The tip-over limits with the platform's name.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TipoverResponse {
    pub platform: String,
    #[serde(flatten)]
    pub limits: TipoverReport,
}

/// Answer a tip-over request.
pub fn tipover_limits(req: &TipoverRequest, limits: &Limits) -> Result<TipoverResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::IfMoving)?;
    if machine.dynamics.is_none() {
        return Err(Error::invalid(
            "dynamics.payload",
            "tip-over limits need a payload (or a platform body with mass)",
        ));
    }
    Ok(TipoverResponse {
        platform: machine.platform.name.clone(),
        limits: tipover::limits(&machine, &req.tipover, &limits.budget)?,
    })
}
