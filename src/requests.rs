//! What a caller asks and gets back, independent of transport: the request and response
//! types shared by the HTTP service and the CLI, and the calls that answer them. Everything
//! here is plain library code; `api` and the CLI only parse, dispatch and format.

use std::borrow::Cow;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::advice;
use crate::budget::Budget;
use crate::check::{self, CheckOptions, Report, RunLimits};
use crate::description::PlatformDescription;
use crate::dynamics::{
    self, Body, BodyDescription, DynamicsData, DynamicsModel, STANDARD_GRAVITY, WrenchDescription,
    WrenchSeries, payloads,
};
use crate::error::{Error, Result};
use crate::feasibility::Status;
use crate::forward;
use crate::hinges::{self, HingeData, HingeDescription, HingeModel};
use crate::kinematics::{self, KinematicsData};
use crate::model::Platform;
use crate::pose::{Coords, DOF_NAMES, Motion};
use crate::presets;
use crate::tipover::{self, TipoverOptions, TipoverReport};
use crate::trajectory::{AngleUnit, Trajectory, TrajectoryInput, TrajectoryLimits, free_names};

/// Every size limit of one call, and its time budget.
#[derive(Debug, Clone)]
pub struct Limits {
    pub trajectory: TrajectoryLimits,
    pub max_series_rows: usize,
    /// Most poses (or length sets) in one kinematics batch.
    pub max_batch: usize,
    /// When the call must give up (a request's deadline, or its caller gone).
    pub budget: Budget,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            trajectory: TrajectoryLimits::default(),
            max_series_rows: 100_000,
            max_batch: 10_000,
            budget: Budget::unlimited(),
        }
    }
}

/// A platform by preset name (a string) or inline (a `PlatformDescription` object).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum PlatformRef {
    /// Name of a built-in preset, e.g. `hexapod-6x3`.
    Preset(String),
    /// A full description.
    Inline(Box<PlatformDescription>),
}

impl<'de> Deserialize<'de> for PlatformRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        name_or_object(d, "a preset name or a platform description object")
            .map(|e| e.either(PlatformRef::Preset, |x| PlatformRef::Inline(Box::new(x))))
    }
}

/// A value that is a preset name (string) or an inline object of type `T`.
enum NameOr<T> {
    Name(String),
    Object(T),
}

impl<T> NameOr<T> {
    fn either<R>(self, name: impl FnOnce(String) -> R, object: impl FnOnce(T) -> R) -> R {
        match self {
            NameOr::Name(n) => name(n),
            NameOr::Object(o) => object(o),
        }
    }
}

/// Deserialize a string as a name or a map as `T`, in place, so that error paths reach into
/// the object (an untagged enum would lose them).
fn name_or_object<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
    expecting: &'static str,
) -> std::result::Result<NameOr<T>, D::Error> {
    struct V<T>(&'static str, std::marker::PhantomData<T>);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
        type Value = NameOr<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(self.0)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<NameOr<T>, E> {
            Ok(NameOr::Name(v.to_string()))
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<NameOr<T>, A::Error> {
            T::deserialize(de::value::MapAccessDeserializer::new(map)).map(NameOr::Object)
        }
    }
    d.deserialize_any(V(expecting, std::marker::PhantomData))
}

/// A payload by preset name (a string) or inline (a `BodyDescription` object).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum PayloadRef {
    /// Name of a payload preset, e.g. `6x3-top-assembly`.
    Preset(String),
    /// Mass properties in P.
    Inline(BodyDescription),
}

impl<'de> Deserialize<'de> for PayloadRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        name_or_object(d, "a payload preset name or a body description object")
            .map(|e| e.either(PayloadRef::Preset, PayloadRef::Inline))
    }
}

impl PayloadRef {
    pub fn resolve(&self) -> Result<Body> {
        match self {
            PayloadRef::Preset(name) => {
                let p = payloads::get(name).ok_or_else(|| {
                    Error::NotFound(crate::FieldError::new(
                        "payload",
                        format!(
                            "no payload preset named '{}'; the payload presets are: {}",
                            crate::error::truncate(name, crate::ceilings::ECHO_CHARS),
                            payloads::NAMES.join(", ")
                        ),
                    ))
                })?;
                Body::from_description(&p.body, "payload")
            }
            PayloadRef::Inline(d) => Body::from_description(d, "payload"),
        }
    }
}

/// The dynamic inputs a request may add: payload, gravity and an external wrench.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DynamicsInput {
    /// The payload on the platform; with it (or with a platform `body`) the check computes
    /// forces.
    #[serde(default)]
    pub payload: Option<PayloadRef>,
    /// Gravity (m/s^2) along -z of B. Default 9.80665.
    #[serde(default)]
    pub gravity_m_s2: Option<f64>,
    /// A constant wrench on the payload (e.g. a machining force).
    #[serde(default)]
    pub external_wrench: Option<WrenchDescription>,
    /// A wrench on the payload that changes along the trajectory (checks only; linear
    /// between its samples, held beyond its ends). Not together with `external_wrench`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external_wrench_series: Option<WrenchSeries>,
    /// Hinges that hold the payload on the platform (3 to 16). Absent: the payload preset's
    /// own hinges if it has any, else the payload is rigidly part of the platform. With
    /// hinges the check reports their reactions, the lift-off margin and the force-angle
    /// stability, and the tip-over limits include them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hinges: Vec<HingeDescription>,
}

impl DynamicsInput {
    /// The dynamics model, or none when there is nothing to move (no payload, no body); a
    /// wrench series may have at most `max_series_samples` samples.
    pub fn model(
        &self,
        platform: &Platform,
        max_series_samples: usize,
    ) -> Result<Option<DynamicsModel>> {
        if self.payload.is_none() && platform.description.body.is_none() {
            return Ok(None);
        }
        let payload = self
            .payload
            .as_ref()
            .map(PayloadRef::resolve)
            .transpose()
            .map_err(|e| e.within("dynamics"))?;
        let mut dm = DynamicsModel::new(
            platform,
            payload.as_ref(),
            self.gravity_m_s2.unwrap_or(STANDARD_GRAVITY),
            self.external_wrench.unwrap_or_default(),
        )?;
        if let Some(series) = &self.external_wrench_series {
            if self.external_wrench.is_some() {
                return Err(Error::invalid(
                    "dynamics.external_wrench_series",
                    "give external_wrench or external_wrench_series, not both",
                ));
            }
            series.validate("dynamics.external_wrench_series", max_series_samples)?;
            dm.external_series = Some(series.clone());
        }
        Ok(Some(dm))
    }

    /// The payload's hinge model, when hinges are given.
    pub fn hinge_model(&self, dm: Option<&DynamicsModel>) -> Result<Option<HingeModel>> {
        let payload = dm.map_or(Body::NONE, |d| d.payload);
        if !self.hinges.is_empty() {
            return HingeModel::new(&self.hinges, &payload, "dynamics.hinges").map(Some);
        }
        let preset = match &self.payload {
            Some(PayloadRef::Preset(name)) => payloads::get(name).map(|p| p.hinges),
            _ => None,
        };
        match preset {
            Some(h) if !h.is_empty() => HingeModel::new(&h, &payload, "payload").map(Some),
            _ => Ok(None),
        }
    }
}

impl PlatformRef {
    /// The preset, or the inline description validated; errors name fields under `platform`.
    pub fn resolve(&self) -> Result<Cow<'static, Platform>> {
        match self {
            PlatformRef::Preset(name) => presets::get(name).map(Cow::Borrowed),
            PlatformRef::Inline(d) => Platform::from_description(d)
                .map(Cow::Owned)
                .map_err(|e| e.within("platform")),
        }
    }
}

/// POST /v1/check.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckRequest {
    pub platform: PlatformRef,
    pub trajectory: TrajectoryInput,
    #[serde(default)]
    pub options: CheckOptions,
    /// Payload, gravity and external wrench: with a payload the report has forces.
    #[serde(default)]
    pub dynamics: DynamicsInput,
}

/// Run a check; `limits.budget` stops it early.
pub fn check(req: &CheckRequest, limits: &Limits) -> Result<Report> {
    let s = req.options.soft_start_s;
    if !(s.is_finite() && s >= 0.0) {
        return Err(Error::invalid(
            "options.soft_start_s",
            format!("must be a finite number of seconds >= 0, got {s}"),
        ));
    }
    let model = req.platform.resolve()?;
    let tr =
        Trajectory::from_input_within(&req.trajectory, &model, &limits.trajectory, &limits.budget)
            .map_err(|e| e.within("trajectory"))?;
    let run = RunLimits {
        budget: limits.budget.clone(),
        max_series_rows: limits.max_series_rows,
    };
    let dm = req.dynamics.model(&model, limits.trajectory.max_samples)?;
    let hm = req.dynamics.hinge_model(dm.as_ref())?;
    let feet = feet_model(&model, dm.as_ref())?;
    let dynamics = dm.as_ref().map(|d| check::Dynamics {
        model: d,
        hinges: hm.as_ref(),
        feet: feet.as_ref(),
    });
    let unit = req.trajectory.angle_unit;
    let mut report = check::run_with(&model, dynamics, &tr, &req.options, unit, &run)?;
    if report.verdict == check::Verdict::Fail && req.options.advice {
        report.advice = Some(advice::advise(
            &model,
            dynamics,
            &tr,
            &report,
            &req.options,
            unit,
            &run,
        )?);
    }
    if let Some(d) = dynamics.filter(|_| req.options.tipover) {
        let options = TipoverOptions {
            yaw_deg: model.neutral[5].to_degrees(),
            ..TipoverOptions::default()
        };
        report.tipover = Some(tipover::limits(&model, d, &options, &limits.budget)?);
    }
    Ok(report)
}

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

impl Dof6 {
    fn to_si(self, unit: AngleUnit) -> Coords {
        let s = unit.to_rad();
        [
            self.surge,
            self.sway,
            self.heave,
            self.roll * s,
            self.pitch * s,
            self.yaw * s,
        ]
    }

    fn from_si(q: &Coords, unit: AngleUnit) -> Self {
        let s = 1.0 / unit.to_rad();
        Dof6 {
            surge: q[0],
            sway: q[1],
            heave: q[2],
            roll: q[3] * s,
            pitch: q[4] * s,
            yaw: q[5] * s,
        }
    }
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

/// POST /v1/kinematics/inverse: `pose` (one) or `poses` (a batch).
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct InverseRequest {
    pub platform: PlatformRef,
    /// Poses are absolute in B rather than offsets from neutral.
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub angle_unit: AngleUnit,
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
    pub results: Vec<PoseKinematics>,
}

/// Poses of a kinematics request, or an error naming the field.
fn batch<T: Clone>(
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
fn absolute_coords(model: &Platform, q: &Coords, absolute: bool, field: &str) -> Result<Coords> {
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
    unit: AngleUnit,
    field: &str,
) -> Result<Coords> {
    let c = v.map_or([0.0; 6], |d| d.to_si(unit));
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
        use crate::ceilings as c;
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
        let mut e = crate::error::Errors::default();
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
fn item_field(single: bool, one: &str, many: &str, i: usize) -> String {
    if single {
        one.to_string()
    } else {
        format!("{many}[{i}]")
    }
}

/// The absolute coordinates and motion state of a caller's pose, rates and accelerations.
fn motion_of(
    model: &Platform,
    p: &PoseInput,
    absolute: bool,
    unit: AngleUnit,
    field: &str,
) -> Result<(Coords, Motion)> {
    let q = absolute_coords(
        model,
        &p.pose.to_si(unit),
        absolute,
        &format!("{field}.pose"),
    )?;
    let qd = rates(
        model,
        &p.velocity,
        Order::Rate,
        unit,
        &format!("{field}.velocity"),
    )?;
    let qdd = rates(
        model,
        &p.acceleration,
        Order::Acceleration,
        unit,
        &format!("{field}.acceleration"),
    )?;
    Ok((q, model.motion(&q, &qd, &qdd)))
}

/// Answer an inverse-kinematics request.
pub fn inverse(req: &InverseRequest, limits: &Limits) -> Result<InverseResponse> {
    let model = req.platform.resolve()?;
    let items = batch(&req.pose, &req.poses, ("pose", "poses"), limits.max_batch)?;
    let unit = req.angle_unit;
    let scale = 1.0 / unit.to_rad();
    let mut data = KinematicsData::new(&model);
    let mut results = Vec::with_capacity(items.len());
    for (i, p) in items.iter().enumerate() {
        limits.budget.check()?;
        let field = item_field(req.pose.is_some(), "pose", "poses", i);
        let (q, m) = motion_of(&model, p, req.absolute, unit, &field)?;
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
                within_stroke: s.length >= leg.min_length_m && s.length <= leg.max_length_m,
                within_usable_stroke: {
                    let (lo, hi) = leg.usable_stroke_m();
                    let stroke = s.length - leg.min_length_m;
                    stroke >= lo && stroke <= hi
                },
                rate_m_s: s.rate,
                acceleration_m_s2: s.acceleration,
                unit_vector: [s.unit.x, s.unit.y, s.unit.z],
                base_joint_angle: s.cos_base.clamp(-1.0, 1.0).acos() * scale,
                platform_joint_angle: s.cos_platform.clamp(-1.0, 1.0).acos() * scale,
            })
            .collect();
        let mut abs = q;
        abs[..3].copy_from_slice(m.position.as_slice());
        results.push(PoseKinematics {
            absolute: Dof6::from_si(&abs, unit),
            offset: Dof6::from_si(&std::array::from_fn(|k| abs[k] - model.neutral[k]), unit),
            legs,
            jacobian: data.legs.iter().map(kinematics::jacobian_row).collect(),
            condition_number: kappa,
            singular: kappa > model.singularity_limit,
        });
    }
    Ok(InverseResponse {
        platform: model.name.clone(),
        angle_unit: unit,
        results,
    })
}

/// POST /v1/kinematics/forward: `lengths_m` (one set) or `batch` (several).
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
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
    /// Convergence tolerance on the length residual (m).
    pub tolerance_m: f64,
    pub results: Vec<ForwardResult>,
}

/// Answer a forward-kinematics request.
pub fn forward(req: &ForwardRequest, limits: &Limits) -> Result<ForwardResponse> {
    let model = req.platform.resolve()?;
    let sets = batch(
        &req.lengths_m,
        &req.batch,
        ("lengths_m", "batch"),
        limits.max_batch,
    )?;
    let unit = req.angle_unit;
    let start = match &req.start {
        Some(s) => Some(absolute_coords(
            &model,
            &s.to_si(unit),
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
            absolute: Dof6::from_si(&sol.q, unit),
            offset: Dof6::from_si(&std::array::from_fn(|k| sol.q[k] - model.neutral[k]), unit),
            iterations: sol.iterations,
            residual_m: sol.residual_m,
        });
    }
    Ok(ForwardResponse {
        platform: model.name.clone(),
        angle_unit: unit,
        tolerance_m: forward::TOLERANCE_M,
        results,
    })
}

/// POST /v1/dynamics/inverse: the forces for one motion state (`state`) or a batch (`states`).
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DynamicsRequest {
    pub platform: PlatformRef,
    #[serde(default)]
    pub dynamics: DynamicsInput,
    /// Poses are absolute in B rather than offsets from neutral.
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub angle_unit: AngleUnit,
    #[serde(default)]
    pub state: Option<PoseInput>,
    #[serde(default)]
    pub states: Option<Vec<PoseInput>>,
    /// /v1/dynamics/inverse: payload masses (kg) for a pre-charge curve (the 6x3 report's
    /// Figure 21): the payload scaled to each mass, centre of mass kept, inertia in
    /// proportion. At most 1000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precharge_masses_kg: Option<Vec<f64>>,
}

/// The pre-charge for one payload mass.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PrechargePoint {
    pub payload_mass_kg: f64,
    /// Per gas group.
    pub precharge: Vec<dynamics::Precharge>,
}

/// The axial force of one leg.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LegForce {
    pub leg: usize,
    pub name: String,
    /// Driven (force required) or passive (gas spring, force produced).
    pub actuated: bool,
    /// Axial force (N), > 0 pushes the joints apart.
    pub force_n: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity_push_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity_pull_n: Option<f64>,
    /// -capacity_pull <= force <= capacity_push, when the capacity is known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub within_capacity: Option<bool>,
}

/// The inverse dynamics at one state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StateForces {
    pub legs: Vec<LegForce>,
    /// Pivot reaction force on the platform, in B (N); zero without a pivot.
    pub reaction_force_n: [f64; 3],
    /// Universal pivot's torque about its cross axis (N m).
    pub reaction_torque_n_m: f64,
    /// Absolute pressure of each gas group (Pa), in the platform's order.
    pub gas_pressure_pa: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DynamicsResponse {
    pub platform: String,
    /// Mass of platform and payload together (kg).
    pub moving_mass_kg: f64,
    /// Legs without mass data, treated as massless.
    pub massless_legs: Vec<String>,
    /// Per gas group, the reservoir pressure that leaves the least static load on the
    /// actuated legs at the neutral pose, for this payload.
    pub precharge: Vec<dynamics::Precharge>,
    /// The pre-charge against payload mass, when `precharge_masses_kg` is given.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub precharge_curve: Vec<PrechargePoint>,
    pub results: Vec<StateForces>,
}

/// Pre-charge per gas group for the request's payload scaled to each mass.
fn precharge_curve(req: &DynamicsRequest, model: &Platform) -> Result<Vec<PrechargePoint>> {
    let Some(masses) = &req.precharge_masses_kg else {
        return Ok(Vec::new());
    };
    const MAX: usize = 1000;
    if masses.len() > MAX {
        return Err(Error::TooLarge(crate::FieldError::new(
            "precharge_masses_kg",
            format!("at most {MAX} masses, got {}", masses.len()),
        )));
    }
    let base = match &req.dynamics.payload {
        Some(p) => p.resolve().map_err(|e| e.within("dynamics"))?,
        None => {
            return Err(Error::invalid(
                "dynamics.payload",
                "a pre-charge curve scales a payload: give one",
            ));
        }
    };
    let mut out = Vec::with_capacity(masses.len());
    for (i, &m) in masses.iter().enumerate() {
        let mut e = crate::error::Errors::default();
        e.non_negative_bounded(
            &format!("precharge_masses_kg[{i}]"),
            m,
            crate::ceilings::MASS_KG,
            "kg",
        );
        e.finish(())?;
        let ratio = if base.mass_kg > 0.0 {
            m / base.mass_kg
        } else {
            0.0
        };
        let body = Body {
            mass_kg: m,
            com: base.com,
            inertia: base.inertia * ratio,
        };
        let dm = DynamicsModel::new(
            model,
            Some(&body),
            req.dynamics.gravity_m_s2.unwrap_or(STANDARD_GRAVITY),
            req.dynamics.external_wrench.unwrap_or_default(),
        )?;
        out.push(PrechargePoint {
            payload_mass_kg: m,
            precharge: (0..dm.gas.len())
                .filter_map(|k| dynamics::precharge(model, &dm, k))
                .collect(),
        });
    }
    Ok(out)
}

/// Answer an inverse-dynamics request.
pub fn inverse_dynamics(req: &DynamicsRequest, limits: &Limits) -> Result<DynamicsResponse> {
    let model = req.platform.resolve()?;
    let (dm, _) = dynamics_models(req, &model, limits.trajectory.max_samples)?;
    // A pre-charge curve alone needs no state.
    let curve_only =
        req.state.is_none() && req.states.is_none() && req.precharge_masses_kg.is_some();
    let items = if curve_only {
        Vec::new()
    } else {
        batch(
            &req.state,
            &req.states,
            ("state", "states"),
            limits.max_batch,
        )?
    };
    let mut kin = KinematicsData::new(&model);
    let mut out = DynamicsData::new(&model, &dm);
    let mut results = Vec::with_capacity(items.len());
    for (i, p) in items.iter().enumerate() {
        limits.budget.check()?;
        let field = item_field(req.state.is_some(), "state", "states", i);
        let (_, m) = motion_of(&model, p, req.absolute, req.angle_unit, &field)?;
        kinematics::inverse(&model, &m, &mut kin);
        dynamics::inverse(&model, &dm, &m, &kin, &mut out).map_err(|e| e.within(&field))?;
        results.push(state_forces(&model, &out));
    }
    Ok(DynamicsResponse {
        platform: model.name.clone(),
        moving_mass_kg: dm.body.mass_kg,
        massless_legs: dm
            .massless_legs()
            .iter()
            .map(|&i| model.legs[i].name.clone())
            .collect(),
        precharge: (0..dm.gas.len())
            .filter_map(|k| dynamics::precharge(&model, &dm, k))
            .collect(),
        precharge_curve: precharge_curve(req, &model)?,
        results,
    })
}

/// The capacity margin of one state along one wrench axis.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StateMargin {
    /// `fx`..`mz`, with `sign` +1 or -1.
    pub axis: &'static str,
    pub sign: i8,
    pub unit: &'static str,
    /// Extra wrench the actuators could still add (least-squares direction); absent when
    /// unbounded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

/// One hinge's reaction at a state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HingeReaction {
    pub name: String,
    /// Force of the platform on the payload, in P axes (N).
    pub force_p_n: [f64; 3],
    /// Along the hinge normal (N; < 0 pulls) and across it.
    pub normal_n: f64,
    pub tangential_n: f64,
}

/// The payload hinges at one state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HingeState {
    pub status: Status,
    pub feasible: bool,
    /// Least widening of the hinge limits that would make the balance feasible (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub excess_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<String>,
    pub reactions: Vec<HingeReaction>,
    /// Least normal reaction over the resting hinges (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift_off_margin_n: Option<f64>,
    /// Force-angle stability measure (deg), with a support polygon.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_angle_deg: Option<f64>,
}

/// The force distribution at one state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StateFeasibility {
    /// How the program came out (direct, least_squares, solved, infeasible, ...).
    pub status: Status,
    /// A distribution within every capacity exists.
    pub feasible: bool,
    /// For infeasible states: the least widening of every capacity that would make one
    /// exist (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub excess_n: Option<f64>,
    /// The constraint with the largest excess.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<String>,
    /// Every constraint at its widened bound (infeasible states).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub active: Vec<String>,
    pub solver_iterations: u32,
    /// The distributed forces (the constrained optimum where one exists, else the least-excess
    /// forces).
    pub forces: StateForces,
    pub capacity_margin: Vec<StateMargin>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hinges: Option<HingeState>,
}

/// POST /v1/feasibility.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FeasibilityResponse {
    pub platform: String,
    /// Unknowns of the actuator program (actuated legs and pivot reactions).
    pub unknowns: usize,
    pub solver: &'static str,
    pub results: Vec<StateFeasibility>,
}

/// The resolved models of a dynamics request.
fn dynamics_models(
    req: &DynamicsRequest,
    model: &Platform,
    max_series_samples: usize,
) -> Result<(DynamicsModel, Option<HingeModel>)> {
    let dm = match req.dynamics.model(model, max_series_samples)? {
        Some(dm) => dm,
        None => DynamicsModel::new(
            model,
            None,
            req.dynamics.gravity_m_s2.unwrap_or(STANDARD_GRAVITY),
            req.dynamics.external_wrench.unwrap_or_default(),
        )?,
    };
    let hm = req.dynamics.hinge_model(Some(&dm))?;
    Ok((dm, hm))
}

fn state_forces(model: &Platform, out: &DynamicsData) -> StateForces {
    let legs = model
        .legs
        .iter()
        .zip(&out.forces)
        .enumerate()
        .map(|(j, (leg, &f))| {
            let cap = leg.capacity_n().filter(|_| leg.actuated);
            LegForce {
                leg: j + 1,
                name: leg.name.clone(),
                actuated: leg.actuated,
                force_n: f,
                capacity_push_n: cap.map(|c| c.0),
                capacity_pull_n: cap.map(|c| c.1),
                within_capacity: cap.map(|c| f <= c.0 * (1.0 + 1e-9) && -f <= c.1 * (1.0 + 1e-9)),
            }
        })
        .collect();
    let r = out.reaction_force;
    StateForces {
        legs,
        reaction_force_n: [r.x, r.y, r.z],
        reaction_torque_n_m: out.reaction_torque,
        gas_pressure_pa: out.gas_pressure.clone(),
    }
}

/// Answer a feasibility request: per state the force distribution within the capacities,
/// its margins and, with hinges, the hinge balance.
pub fn feasibility(req: &DynamicsRequest, limits: &Limits) -> Result<FeasibilityResponse> {
    let model = req.platform.resolve()?;
    let (dm, hm) = dynamics_models(req, &model, limits.trajectory.max_samples)?;
    let items = batch(
        &req.state,
        &req.states,
        ("state", "states"),
        limits.max_batch,
    )?;
    let mut kin = KinematicsData::new(&model);
    let mut out = DynamicsData::new(&model, &dm);
    let mut hd = hm.as_ref().map(HingeData::new);
    let mut resp = vec![0.0; 6 * dm.program.len()];
    let mut results = Vec::with_capacity(items.len());
    for (i, p) in items.iter().enumerate() {
        limits.budget.check()?;
        let field = item_field(req.state.is_some(), "state", "states", i);
        let (_, m) = motion_of(&model, p, req.absolute, req.angle_unit, &field)?;
        kinematics::inverse(&model, &m, &mut kin);
        dynamics::inverse(&model, &dm, &m, &kin, &mut out).map_err(|e| e.within(&field))?;
        let o = dynamics::distribute(&model, &dm, &kin, &mut out);
        let capacity_margin = margins(&dm.program, &out.program, &mut resp, o.status.feasible());
        let hinges = match (hm.as_ref(), hd.as_mut()) {
            (Some(hm), Some(hd)) => Some(hinge_state(hm, &dm, &m, hd)),
            _ => None,
        };
        results.push(StateFeasibility {
            status: o.status,
            feasible: o.status.feasible(),
            excess_n: o.status.infeasible().then_some(o.excess),
            binding: o.binding.map(|c| dm.program.describe(c)),
            active: out
                .program
                .active
                .iter()
                .map(|&c| dm.program.describe(c))
                .collect(),
            solver_iterations: o.iterations,
            forces: state_forces(&model, &out),
            capacity_margin,
            hinges,
        });
    }
    Ok(FeasibilityResponse {
        platform: model.name.clone(),
        unknowns: dm.program.len(),
        solver: check::SOLVER_SETTINGS,
        results,
    })
}

/// Per axis and sign, the largest extra wrench the least-squares response keeps in bounds.
fn margins(
    p: &crate::feasibility::ForceProgram,
    d: &crate::feasibility::ForceData,
    resp: &mut [f64],
    feasible: bool,
) -> Vec<StateMargin> {
    let m = d.margins(p, resp, feasible);
    (0..12)
        .map(|j| {
            let (axis, unit) = crate::feasibility::AXES[j / 2];
            let v = m[j];
            StateMargin {
                axis,
                sign: if j % 2 == 0 { 1 } else { -1 },
                unit,
                margin: v.is_finite().then_some(v),
            }
        })
        .collect()
}

fn hinge_state(hm: &HingeModel, dm: &DynamicsModel, m: &Motion, hd: &mut HingeData) -> HingeState {
    let o = hinges::reactions(hm, &dm.gravity, &dm.external, m, hd);
    let mut lift_off: Option<f64> = None;
    let reactions = hm
        .hinges
        .iter()
        .zip(&hd.reactions)
        .map(|(h, r)| {
            let (normal_n, tangential_n) = hinges::split(h, r);
            if matches!(h.kind, crate::hinges::HingeKind::Resting { .. }) {
                lift_off = Some(lift_off.map_or(normal_n, |l| l.min(normal_n)));
            }
            HingeReaction {
                name: h.name.clone(),
                force_p_n: [r.x, r.y, r.z],
                normal_n,
                tangential_n,
            }
        })
        .collect();
    HingeState {
        status: o.status,
        feasible: o.status.feasible(),
        excess_n: o.status.infeasible().then_some(o.excess),
        binding: o.binding.map(|c| hinges::describe(hm, c, &hd.program.x)),
        reactions,
        lift_off_margin_n: lift_off,
        force_angle_deg: hd.stability_rad.map(f64::to_degrees),
    }
}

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

/// The base's feet under the whole machine, when the platform describes them.
fn feet_model(model: &Platform, dm: Option<&DynamicsModel>) -> Result<Option<HingeModel>> {
    let (Some(b), Some(dm)) = (&model.description.base_supports, dm) else {
        return Ok(None);
    };
    let body = dynamics::machine_body(model, dm);
    HingeModel::with_noun(&b.feet, &body, "platform.base_supports.feet", "foot").map(Some)
}

/// Answer a tip-over request.
pub fn tipover_limits(req: &TipoverRequest, limits: &Limits) -> Result<TipoverResponse> {
    let model = req.platform.resolve()?;
    let dm = req
        .dynamics
        .model(&model, limits.trajectory.max_samples)?
        .ok_or_else(|| {
            Error::invalid(
                "dynamics.payload",
                "tip-over limits need a payload (or a platform body with mass)",
            )
        })?;
    let hm = req.dynamics.hinge_model(Some(&dm))?;
    let feet = feet_model(&model, Some(&dm))?;
    let d = check::Dynamics {
        model: &dm,
        hinges: hm.as_ref(),
        feet: feet.as_ref(),
    };
    Ok(TipoverResponse {
        platform: model.name.clone(),
        limits: tipover::limits(&model, d, &req.tipover, &limits.budget)?,
    })
}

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
            neutral: Dof6::from_si(&p.neutral, AngleUnit::Deg),
            condition_number_at_neutral: p.condition_number_at(&p.neutral),
            singularity_limit: p.singularity_limit,
        }
    }
}

/// GET /v1/platforms/{name}: the summary and the full description (every leg explicit).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PlatformDetail {
    pub summary: PlatformSummary,
    pub description: PlatformDescription,
}

impl PlatformDetail {
    pub fn of(p: &Platform) -> Self {
        PlatformDetail {
            summary: PlatformSummary::of(p),
            description: p.description.clone(),
        }
    }
}
