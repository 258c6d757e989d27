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
use crate::ground::pose::Dof;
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
    /// The axes the answer is written in: z_up (default) or aerospace (x forward, y right,
    /// z down), where positive heave is down and positive pitch nose up.
    #[serde(default)]
    pub axes: Axes,
    /// The unit of the answer's rotations: deg (default) or rad.
    #[serde(default)]
    pub angle_unit: AngleUnit,
}

/// The datasheet of a platform.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct EnvelopeResponse {
    pub platform: String,
    /// Whether forces (a payload or platform body) entered the limits.
    pub with_forces: bool,
    /// The axes the excursions and polygons are written in.
    pub axes: Axes,
    /// The unit of rotations (and their rates) in the answer.
    pub angle_unit: AngleUnit,
    #[serde(flatten)]
    pub envelope: EnvelopeReport,
}

/// Answer an envelope request.
pub fn envelope(req: &EnvelopeRequest, limits: &CallContext) -> Result<EnvelopeResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::IfMoving)?;
    let e = envelope::envelope(&machine, &req.envelope, &limits.workers, &limits.budget)?;
    Ok(EnvelopeResponse {
        platform: machine.platform.name.clone(),
        with_forces: machine.dynamics.is_some(),
        axes: req.axes,
        angle_unit: req.angle_unit,
        envelope: envelope_written(e, Convention::new(req.angle_unit, req.axes)),
    })
}

/// An envelope (z-up, m and deg) written in the caller's convention: a DOF whose sign flips
/// swaps its positive and negative excursions (both are magnitudes) and flips its polygon
/// coordinates; speeds, accelerations and amplitudes are magnitudes and keep their sign.
/// Rotations go from deg to the angle unit.
fn envelope_written(mut e: EnvelopeReport, c: Convention) -> EnvelopeReport {
    let s = c.axes.signs();
    let per_deg = 1f64.to_radians() / c.unit.to_rad();
    let unit = |d: Dof| if (d as usize) < 3 { 1.0 } else { per_deg };
    for d in &mut e.dofs {
        if s[d.dof as usize] < 0.0 {
            std::mem::swap(&mut d.positive, &mut d.negative);
        }
        let u = unit(d.dof);
        for l in [
            &mut d.positive,
            &mut d.negative,
            &mut d.max_velocity,
            &mut d.max_acceleration,
        ] {
            l.value *= u;
        }
    }
    for chart in &mut e.amplitude_frequency {
        let u = unit(chart.dof);
        for p in &mut chart.points {
            p.amplitude *= u;
            p.bound *= u;
        }
    }
    for p in &mut e.combined {
        let [a, b] = p.dofs.map(|d| s[d as usize] * unit(d));
        for v in &mut p.vertices {
            // `+ 0.0`: a flipped zero is written 0, not -0.
            *v = [a * v[0] + 0.0, b * v[1] + 0.0];
        }
    }
    e
}

/// A box of offsets per DOF ([low, high], m or deg) from one axes' signs to the other's (its
/// own inverse): a flipped DOF's box is [-high, -low].
fn box_in_axes(b: [[f64; 2]; 6], axes: Axes) -> [[f64; 2]; 6] {
    let s = axes.signs();
    std::array::from_fn(|k| {
        if s[k] < 0.0 {
            [-b[k][1] + 0.0, -b[k][0] + 0.0]
        } else {
            b[k]
        }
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
    /// The axes the poses and mode shapes are written in (a share is the same in any).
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
            modes: modes.iter().map(|m| mode_in_axes(m, req.axes)).collect(),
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

/// A mode (its shape a twist in z-up axes, SI) written in `axes`.
fn mode_in_axes(m: &Mode, axes: Axes) -> Mode {
    let s = axes.signs();
    Mode {
        shape: std::array::from_fn(|k| s[k] * m.shape[k] + 0.0),
        ..*m
    }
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
    /// The axes `scan.bounds`, the answer's bounds and the worst poses are written in:
    /// z_up (default) or aerospace.
    #[serde(default)]
    pub axes: Axes,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ScanResponse {
    pub platform: String,
    /// The axes the bounds and poses are written in.
    pub axes: Axes,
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
    let options = ScanOptions {
        bounds: req.scan.bounds.map(|b| box_in_axes(b, req.axes)),
        ..req.scan.clone()
    };
    let mut r = scan::scan(&machine, &options, &limits.workers, &limits.budget)?;
    r.bounds = box_in_axes(r.bounds, req.axes);
    let s = req.axes.signs();
    for w in &mut r.worst {
        w.pose = std::array::from_fn(|k| s[k] * w.pose[k] + 0.0);
    }
    Ok(ScanResponse {
        platform: machine.platform.name.clone(),
        axes: req.axes,
        scan: r,
    })
}
