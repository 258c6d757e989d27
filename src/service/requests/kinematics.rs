//! POST /v1/kinematics/inverse and /v1/kinematics/forward, and the poses a caller writes:
//! six values named by DOF, offsets from neutral or absolute, in the caller's angle unit.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{CallContext, PlatformRef};
use crate::description::{AngleUnit, Axes, Dof6, PoseInput};
use crate::ground::error::{Error, Result};
use crate::ground::pose::{Coords, DOF_NAMES, Motion};
use crate::model::Platform;
use crate::model::kinematics::{self, KinematicsData};
use crate::physics::forward;
use crate::trajectory::free_names;

/// How a caller writes six values: the angle unit and the axes. Conversions happen here, at
/// the edge; inside everything is SI in z-up axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Convention {
    pub unit: AngleUnit,
    pub axes: Axes,
}

impl Convention {
    pub fn new(unit: AngleUnit, axes: Axes) -> Self {
        Self { unit, axes }
    }

    /// The factor from the caller's units and axes to SI z-up, per coordinate (its own
    /// inverse's reciprocal: the axes' signs are their own inverse).
    fn factors(self) -> Coords {
        let (s, a) = (self.unit.to_rad(), self.axes.signs());
        std::array::from_fn(|k| a[k] * if k >= 3 { s } else { 1.0 })
    }

    /// Six values written in this frame, in SI z-up.
    pub fn si(self, v: &Coords) -> Coords {
        let f = self.factors();
        std::array::from_fn(|k| v[k] * f[k])
    }

    /// Six SI z-up values, written in this frame.
    pub fn written(self, q: &Coords) -> Coords {
        let f = self.factors();
        // `+ 0.0`: a flipped zero is written 0, not -0.
        std::array::from_fn(|k| q[k] / f[k] + 0.0)
    }
}

/// Six values of a caller's in SI z-up, and back.
pub(super) trait Si {
    fn to_si(self, frame: Convention) -> Coords;
    fn from_si(q: &Coords, frame: Convention) -> Self;
}

impl Si for Dof6 {
    fn to_si(self, frame: Convention) -> Coords {
        frame.si(&[
            self.surge, self.sway, self.heave, self.roll, self.pitch, self.yaw,
        ])
    }

    fn from_si(q: &Coords, frame: Convention) -> Self {
        let v = frame.written(q);
        Dof6 {
            surge: v[0],
            sway: v[1],
            heave: v[2],
            roll: v[3],
            pitch: v[4],
            yaw: v[5],
        }
    }
}

/// POST /v1/kinematics/inverse: `pose` (one) or `poses` (a batch).
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "hexapod-6x3",
    "poses": [{"pose": {"heave": 0.1, "pitch": 2.0}},
              {"pose": {"surge": 0.2}, "velocity": {"surge": 0.3}}]
}))]
pub struct InverseRequest {
    pub platform: PlatformRef,
    /// Poses are absolute in B rather than offsets from neutral.
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub angle_unit: AngleUnit,
    /// The axes the poses are written in (and given back in).
    #[serde(default)]
    pub axes: Axes,
    #[serde(default)]
    pub pose: Option<PoseInput>,
    #[serde(default)]
    pub poses: Option<Vec<PoseInput>>,
}

/// The inverse kinematics of one leg at one pose.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LegKinematics {
    pub leg: usize,
    pub name: String,
    /// Joint-centre to joint-centre length (m).
    pub length_m: f64,
    /// length - min_length (m).
    pub stroke_m: f64,
    /// Inside [min_length, max_length].
    pub within_stroke: bool,
    /// Inside the usable stroke (margins kept).
    pub within_usable_stroke: bool,
    /// l' (m/s).
    pub rate_m_s: f64,
    /// l'' (m/s^2).
    pub acceleration_m_s2: f64,
    /// u, from base joint to platform joint, in B.
    pub unit_vector: [f64; 3],
    /// Angle between the leg and the base joint's reference axis (angle unit).
    pub base_joint_angle: f64,
    /// Angle between the leg and the platform joint's reference axis (angle unit).
    pub platform_joint_angle: f64,
}

/// The inverse kinematics at one pose.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PoseKinematics {
    /// The pose, absolute in B (m, angle unit).
    pub absolute: Dof6,
    /// The pose as offsets from neutral.
    pub offset: Dof6,
    pub legs: Vec<LegKinematics>,
    /// Rows [u_i, r_i x u_i] of the leg Jacobian (l' = J [v; omega]), one per leg.
    pub jacobian: Vec<[f64; 6]>,
    /// 2-norm condition number of the actuated legs' scaled Jacobian over the free DOF.
    pub condition_number: f64,
    /// condition_number above the platform's singularity limit.
    pub singular: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct InverseResponse {
    pub platform: String,
    pub angle_unit: AngleUnit,
    /// The axes the poses are given in (the Jacobian and unit vectors are in B, z up).
    pub axes: Axes,
    pub results: Vec<PoseKinematics>,
}

/// Poses of a kinematics request, or an error naming the field.
pub(super) fn batch<T: Clone>(
    one: &Option<T>,
    many: &Option<Vec<T>>,
    names: (&str, &str),
    max: usize,
) -> Result<Vec<T>> {
    let items = match (one, many) {
        (Some(p), None) => vec![p.clone()],
        (None, Some(v)) => v.clone(),
        _ => {
            return Err(Error::invalid(
                names.0,
                format!("give exactly one of `{}` and `{}`", names.0, names.1),
            ));
        }
    };
    if items.is_empty() {
        return Err(Error::invalid(names.1, "the batch is empty"));
    }
    if items.len() > max {
        return Err(Error::TooLarge(crate::FieldError::new(
            names.1,
            format!("{} items is more than the limit of {max}", items.len()),
        )));
    }
    Ok(items)
}

/// Absolute coordinates of a caller's pose; blocked DOF of a pivot must stay at neutral.
pub(super) fn absolute_coords(
    model: &Platform,
    q: &Coords,
    absolute: bool,
    field: &str,
) -> Result<Coords> {
    let out: Coords = std::array::from_fn(|k| {
        if absolute {
            q[k]
        } else {
            q[k] + model.neutral[k]
        }
    });
    check_dofs(model, q, Order::Pose, field, |k| {
        (out[k] - model.neutral[k]).abs() > 1e-9
    })?;
    Ok(out)
}

/// Rates (`Order::Rate`) or accelerations of a caller's pose in SI; blocked DOF must be zero.
fn rates(
    model: &Platform,
    v: &Option<Dof6>,
    order: Order,
    frame: Convention,
    field: &str,
) -> Result<Coords> {
    let c = v.map_or([0.0; 6], |d| d.to_si(frame));
    check_dofs(model, &c, order, field, |k| c[k] != 0.0)?;
    Ok(c)
}

/// Which derivative a set of six values is, for its ceilings.
#[derive(Debug, Clone, Copy)]
enum Order {
    Pose,
    Rate,
    Acceleration,
}

impl Order {
    /// The ceiling (SI) and unit of DOF `k`.
    fn ceiling(self, k: usize) -> (f64, &'static str) {
        use crate::ground::ceilings as c;
        match (self, k >= 3) {
            (Order::Pose, false) => (c::POSITION_M, "m"),
            (Order::Pose, true) => (c::ANGLE_RAD, "rad"),
            (Order::Rate, false) => (c::SPEED_M_S, "m/s"),
            (Order::Rate, true) => (c::ANGULAR_RATE_RAD_S, "rad/s"),
            (Order::Acceleration, false) => (c::ACCELERATION_M_S2, "m/s^2"),
            (Order::Acceleration, true) => (c::ANGULAR_ACCELERATION_RAD_S2, "rad/s^2"),
        }
    }
}

/// Every value (SI) finite and within its ceiling, and no blocked DOF of a pivot moved
/// (`moves(k)`).
fn check_dofs(
    model: &Platform,
    values: &Coords,
    order: Order,
    field: &str,
    moves: impl Fn(usize) -> bool,
) -> Result<()> {
    let free = model.free_dofs();
    for k in 0..6 {
        let f = || format!("{field}.{}", DOF_NAMES[k]);
        let (ceiling, unit) = order.ceiling(k);
        let mut e = crate::ground::error::Errors::default();
        if !e.bounded(&f(), values[k], ceiling, unit) {
            return Err(e.into_error().expect("pushed"));
        }
        if !free[k] && moves(k) {
            return Err(Error::invalid(
                f(),
                format!(
                    "platform '{}' has a pivot: its free DOF are {}",
                    model.name,
                    free_names(&free)
                ),
            ));
        }
    }
    Ok(())
}

/// The field path of item `i`: `one` for a single item, `many[i]` in a batch.
pub(super) fn item_field(single: bool, one: &str, many: &str, i: usize) -> String {
    if single {
        one.to_string()
    } else {
        format!("{many}[{i}]")
    }
}

/// The absolute coordinates and motion state of a caller's pose, rates and accelerations.
pub(super) fn motion_of(
    model: &Platform,
    p: &PoseInput,
    absolute: bool,
    frame: Convention,
    field: &str,
) -> Result<(Coords, Motion)> {
    let q = absolute_coords(
        model,
        &p.pose.to_si(frame),
        absolute,
        &format!("{field}.pose"),
    )?;
    let qd = rates(
        model,
        &p.velocity,
        Order::Rate,
        frame,
        &format!("{field}.velocity"),
    )?;
    let qdd = rates(
        model,
        &p.acceleration,
        Order::Acceleration,
        frame,
        &format!("{field}.acceleration"),
    )?;
    Ok((q, model.motion(&q, &qd, &qdd)))
}

/// The pose a motion reaches, absolute (its position as the motion has it: a pivot's
/// follows its attitude) and as an offset from neutral, both in the caller's convention.
pub(super) fn reached(model: &Platform, q: &Coords, m: &Motion, frame: Convention) -> (Dof6, Dof6) {
    let mut abs = *q;
    abs[..3].copy_from_slice(m.position.as_slice());
    let offset = std::array::from_fn(|k| abs[k] - model.neutral[k]);
    (Dof6::from_si(&abs, frame), Dof6::from_si(&offset, frame))
}

/// Answer an inverse-kinematics request.
pub fn inverse(req: &InverseRequest, limits: &CallContext) -> Result<InverseResponse> {
    let (model, _) = req.platform.resolve(&limits.catalog)?;
    let items = batch(&req.pose, &req.poses, ("pose", "poses"), limits.max_batch)?;
    let unit = req.angle_unit;
    let frame = Convention::new(unit, req.axes);
    let scale = 1.0 / unit.to_rad();
    let mut data = KinematicsData::new(&model);
    let mut results = Vec::with_capacity(items.len());
    for (i, p) in items.iter().enumerate() {
        limits.budget.check()?;
        let field = item_field(req.pose.is_some(), "pose", "poses", i);
        let (q, m) = motion_of(&model, p, req.absolute, frame, &field)?;
        kinematics::inverse(&model, &m, &mut data);
        let kappa = kinematics::condition_number(&model, &m, &mut data);
        let legs = model
            .legs
            .iter()
            .zip(&data.legs)
            .enumerate()
            .map(|(j, (leg, s))| LegKinematics {
                leg: j + 1,
                name: leg.name.clone(),
                length_m: s.length,
                stroke_m: s.length - leg.min_length_m,
                within_stroke: leg.within_stroke(s.length),
                within_usable_stroke: kinematics::leg_excess(leg, s).within_usable_stroke(),
                rate_m_s: s.rate,
                acceleration_m_s2: s.acceleration,
                unit_vector: [s.unit.x, s.unit.y, s.unit.z],
                base_joint_angle: s.cos_base.clamp(-1.0, 1.0).acos() * scale,
                platform_joint_angle: s.cos_platform.clamp(-1.0, 1.0).acos() * scale,
            })
            .collect();
        let (absolute, offset) = reached(&model, &q, &m, frame);
        results.push(PoseKinematics {
            absolute,
            offset,
            legs,
            jacobian: data.legs.iter().map(kinematics::jacobian_row).collect(),
            condition_number: kappa,
            singular: kappa > model.singularity_limit,
        });
    }
    Ok(InverseResponse {
        platform: model.name.clone(),
        angle_unit: unit,
        axes: req.axes,
        results,
    })
}

/// POST /v1/kinematics/forward: `lengths_m` (one set) or `batch` (several).
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "two-dof-universal",
    "lengths_m": [0.2437005963612084, 0.241565763197209]
}))]
pub struct ForwardRequest {
    pub platform: PlatformRef,
    /// Leg lengths (m): one per leg, or one per actuated leg.
    #[serde(default)]
    pub lengths_m: Option<Vec<f64>>,
    /// Several length sets.
    #[serde(default)]
    pub batch: Option<Vec<Vec<f64>>>,
    /// Starting pose for Newton-Raphson (offsets from neutral unless `absolute`).
    #[serde(default)]
    pub start: Option<Dof6>,
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub angle_unit: AngleUnit,
    /// The axes the poses are written in (and given back in).
    #[serde(default)]
    pub axes: Axes,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ForwardResult {
    /// The pose, absolute in B (m, angle unit).
    pub absolute: Dof6,
    /// The pose as offsets from neutral.
    pub offset: Dof6,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Largest length residual at the solution (m).
    pub residual_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ForwardResponse {
    pub platform: String,
    pub angle_unit: AngleUnit,
    /// The axes the poses are given in.
    pub axes: Axes,
    /// Convergence tolerance on the length residual (m).
    pub tolerance_m: f64,
    pub results: Vec<ForwardResult>,
}

/// Answer a forward-kinematics request.
pub fn forward(req: &ForwardRequest, limits: &CallContext) -> Result<ForwardResponse> {
    let (model, _) = req.platform.resolve(&limits.catalog)?;
    let sets = batch(
        &req.lengths_m,
        &req.batch,
        ("lengths_m", "batch"),
        limits.max_batch,
    )?;
    let unit = req.angle_unit;
    let frame = Convention::new(unit, req.axes);
    let start = match &req.start {
        Some(s) => Some(absolute_coords(
            &model,
            &s.to_si(frame),
            req.absolute,
            "start",
        )?),
        None => None,
    };
    let mut results = Vec::with_capacity(sets.len());
    for (i, lengths) in sets.iter().enumerate() {
        limits.budget.check()?;
        let sol = forward::solve(&model, lengths, start).map_err(|e| {
            if req.batch.is_some() {
                e.within(&format!("batch[{i}]"))
            } else {
                e
            }
        })?;
        results.push(ForwardResult {
            absolute: Dof6::from_si(&sol.q, frame),
            offset: Dof6::from_si(&std::array::from_fn(|k| sol.q[k] - model.neutral[k]), frame),
            iterations: sol.iterations,
            residual_m: sol.residual_m,
        });
    }
    Ok(ForwardResponse {
        platform: model.name.clone(),
        angle_unit: unit,
        axes: req.axes,
        tolerance_m: forward::TOLERANCE_M,
        results,
    })
}
