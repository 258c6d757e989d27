//! POST /v1/envelope, /v1/frequencies and /v1/workspace/scan (and `hexguard envelope`,
//! `frequencies`, `scan`): the platform's datasheet, computed from the machine the checks use.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::kinematics::{Convention, batch, item_field, motion_of, reached};
use super::{CallContext, DynamicsInput, Forces, PlatformRef, machine};
use crate::analysis::envelope::{self, EnvelopeOptions, EnvelopeReport};
use crate::analysis::scan::{self, ScanOptions, ScanReport};
use crate::description::{AngleUnit, Axes, Dof6, PoseInput};
use crate::ground::error::{Error, Result};
use crate::physics::frequencies::{Modal, Mode};

/// POST /v1/envelope.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "hexapod-6x3",
    "dynamics": {"payload": "6x3-top-assembly"},
    "envelope": {"frequencies_hz": [0.5, 2.0], "directions": 12}
}))]
pub struct EnvelopeRequest {
    pub platform: PlatformRef,
    /// With a payload the actuator capacities and hinges bind too.
    #[serde(default)]
    pub dynamics: DynamicsInput,
    #[serde(default)]
    pub envelope: EnvelopeOptions,
}

/// The datasheet of a platform.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct EnvelopeResponse {
    pub platform: String,
    /// Whether forces (a payload or platform body) entered the limits.
    pub with_forces: bool,
    #[serde(flatten)]
    pub envelope: EnvelopeReport,
}

/// Answer an envelope request.
pub fn envelope(req: &EnvelopeRequest, limits: &CallContext) -> Result<EnvelopeResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::IfMoving)?;
    Ok(EnvelopeResponse {
        platform: machine.platform.name.clone(),
        with_forces: machine.dynamics.is_some(),
        envelope: envelope::envelope(&machine, &req.envelope, &limits.workers, &limits.budget)?,
    })
}

/// POST /v1/frequencies: one `pose` or a batch of `poses` (offsets from neutral unless
/// `absolute`); neither means the neutral pose.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "hydraulic-natural-frequency",
    "poses": [{"pose": {}}, {"pose": {"heave": 0.4, "pitch": 5.0}}]
}))]
pub struct FrequenciesRequest {
    pub platform: PlatformRef,
    /// The payload (the platform's own body counts too).
    #[serde(default)]
    pub dynamics: DynamicsInput,
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub angle_unit: AngleUnit,
    #[serde(default)]
    pub axes: Axes,
    #[serde(default)]
    pub pose: Option<PoseInput>,
    #[serde(default)]
    pub poses: Option<Vec<PoseInput>>,
}

/// The six modes of one pose, lowest first.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PoseModes {
    /// The pose, as offsets from neutral (m, `angle_unit`, in `axes`).
    pub offset: Dof6,
    pub frequencies_hz: [f64; 6],
    pub modes: Vec<Mode>,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FrequenciesResponse {
    pub platform: String,
    /// The moving mass the modes carry (platform body and payload; the legs besides), kg.
    pub moving_mass_kg: f64,
    pub angle_unit: AngleUnit,
    /// The axes the poses are given in (mode shapes and shares are in B, z up).
    pub axes: Axes,
    pub results: Vec<PoseModes>,
}

/// Answer a frequencies request.
pub fn frequencies(req: &FrequenciesRequest, limits: &CallContext) -> Result<FrequenciesResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::Always)?;
    let dm = machine.dynamics.as_ref().expect("forces asked for");
    let model = &machine.platform;
    let (modal, mut data) = Modal::new(model, dm)?;
    let neutral = (req.pose.is_none() && req.poses.is_none()).then(PoseInput::default);
    let one = req.pose.or(neutral);
    let items = batch(&one, &req.poses, ("pose", "poses"), limits.max_batch)?;
    let convention = Convention::new(req.angle_unit, req.axes);
    let mut results = Vec::with_capacity(items.len());
    for (i, p) in items.iter().enumerate() {
        limits.budget.check()?;
        let field = item_field(one.is_some(), "pose", "poses", i);
        let (q, m) = motion_of(model, p, req.absolute, convention, &field)?;
        let modes = modal.modes(&q, &mut data).map_err(|e| e.within(&field))?;
        results.push(PoseModes {
            offset: reached(model, &q, &m, convention).1,
            frequencies_hz: modes.map(|m| m.frequency_hz),
            modes: modes.to_vec(),
        });
    }
    Ok(FrequenciesResponse {
        platform: model.name.clone(),
        moving_mass_kg: dm.body.mass_kg,
        angle_unit: req.angle_unit,
        axes: req.axes,
        results,
    })
}

/// POST /v1/workspace/scan.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "hexapod-6x3",
    "dynamics": {"payload": "6x3-top-assembly"},
    "scan": {"points_per_dof": 3}
}))]
pub struct ScanRequest {
    pub platform: PlatformRef,
    #[serde(default)]
    pub dynamics: DynamicsInput,
    #[serde(default)]
    pub scan: ScanOptions,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ScanResponse {
    pub platform: String,
    #[serde(flatten)]
    pub scan: ScanReport,
}

/// Answer a scan request.
pub fn workspace_scan(req: &ScanRequest, limits: &CallContext) -> Result<ScanResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::IfMoving)?;
    if machine.platform.free_count() == 0 {
        return Err(Error::invalid(
            "platform",
            "the platform has no free DOF to scan",
        ));
    }
    Ok(ScanResponse {
        platform: machine.platform.name.clone(),
        scan: scan::scan(&machine, &req.scan, &limits.workers, &limits.budget)?,
    })
}
