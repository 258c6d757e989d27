//! POST /v1/tipover: the tip-over limit angles of a payload on its platform.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{CallContext, DynamicsInput, Forces, PlatformRef, machine};
use crate::analysis::tipover::{self, TipoverOptions, TipoverReport};
use crate::description::Axes;
use crate::ground::error::{Error, Result};

/// POST /v1/tipover.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "flight-simulator",
    "dynamics": {"payload": "flight-simulator-cabin"},
    "tipover": {"directions": 8}
}))]
pub struct TipoverRequest {
    pub platform: PlatformRef,
    /// Payload (required), hinges, gravity, external wrench.
    pub dynamics: DynamicsInput,
    #[serde(default)]
    pub tipover: TipoverOptions,
    /// The axes `tipover.yaw_deg`, `tipover.acceleration_m_s2` and the answer's directions
    /// are written in.
    #[serde(default)]
    pub axes: Axes,
}

/// The tip-over limits with the platform's name.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TipoverResponse {
    pub platform: String,
    /// The axes the directions are given in.
    pub axes: Axes,
    #[serde(flatten)]
    pub limits: TipoverReport,
}

/// Answer a tip-over request.
pub fn tipover_limits(req: &TipoverRequest, limits: &CallContext) -> Result<TipoverResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::IfMoving)?;
    if machine.dynamics.is_none() {
        return Err(Error::invalid(
            "dynamics.payload",
            "tip-over limits need a payload (or a platform body with mass)",
        ));
    }
    let options = options_from(&req.tipover, req.axes);
    Ok(TipoverResponse {
        platform: machine.platform.name.clone(),
        axes: req.axes,
        limits: in_axes(
            tipover::limits(&machine, &options, &limits.budget)?,
            req.axes,
        ),
    })
}

/// The caller's yaw and steady acceleration in z-up axes.
fn options_from(o: &TipoverOptions, axes: Axes) -> TipoverOptions {
    let s = axes.signs();
    TipoverOptions {
        yaw_deg: s[5] * o.yaw_deg + 0.0,
        acceleration_m_s2: std::array::from_fn(|k| s[k] * o.acceleration_m_s2[k]),
        ..o.clone()
    }
}

/// A tilt axis direction (deg from x towards y) in `axes`: y flips, so the angle does.
fn direction(d: f64, axes: Axes) -> f64 {
    match axes {
        Axes::ZUp => d,
        Axes::Aerospace => (360.0 - d) % 360.0,
    }
}

/// The limits written in `axes`: with y and z flipped, positive pitch is the other way
/// (nose up) and every tilt direction is mirrored about x.
pub(super) fn in_axes(mut r: TipoverReport, axes: Axes) -> TipoverReport {
    if axes == Axes::ZUp {
        return r;
    }
    let s = axes.signs();
    // `+ 0.0`: a flipped zero is written 0, not -0.
    r.yaw_deg = r.yaw_deg * s[5] + 0.0;
    r.acceleration_m_s2 = std::array::from_fn(|k| s[k] * r.acceleration_m_s2[k] + 0.0);
    std::mem::swap(&mut r.pitch_positive, &mut r.pitch_negative);
    for l in [
        &mut r.roll_positive,
        &mut r.roll_negative,
        &mut r.pitch_positive,
        &mut r.pitch_negative,
    ]
    .into_iter()
    .chain(r.sweep.iter_mut())
    {
        l.direction_deg = direction(l.direction_deg, axes);
    }
    r.sweep
        .sort_by(|a, b| a.direction_deg.total_cmp(&b.direction_deg));
    r.least_limit_direction_deg = r.least_limit_direction_deg.map(|d| direction(d, axes));
    r
}
