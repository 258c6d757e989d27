//! What a caller asks and gets back, independent of transport: the request and response
//! types shared by the HTTP service and the CLI, and the calls that answer them. Everything
//! here is plain library code; `api` and the CLI only parse, dispatch and format. Each call
//! resolves its `Machine` once (`machine`), then runs the core on it.

mod check;
mod datasheet;
mod dynamics;
mod file;
mod kinematics;
mod platforms;
mod tipover;

use std::borrow::Cow;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::budget::Budget;
use crate::description::{
    BodyDescription, HingeDescription, PlatformDescription, WrenchDescription, WrenchSeries,
};
use crate::dynamics::{DynamicsModel, STANDARD_GRAVITY};
use crate::error::{Error, Result};
use crate::hinges::HingeModel;
use crate::machine::Machine;
use crate::model::{Body, Platform};
use crate::presets::{self, payloads};
use crate::trajectory::TrajectoryLimits;

pub use crate::advice::{Advice, SoftStartAdvice};
pub use check::{CheckRequest, NaturalFrequencySummary, Report, check};
pub use datasheet::{
    EnvelopeRequest, EnvelopeResponse, FrequenciesRequest, FrequenciesResponse, PoseModes,
    ScanRequest, ScanResponse, envelope, frequencies, workspace_scan,
};
pub use dynamics::{
    DynamicsRequest, DynamicsResponse, FeasibilityResponse, HingeReaction, HingeState, LegForce,
    PrechargePoint, StateFeasibility, StateForces, StateMargin, feasibility, inverse_dynamics,
};
pub use file::{FileCheckOptions, FileKind, file_check};
pub use kinematics::{
    ForwardRequest, ForwardResponse, ForwardResult, InverseRequest, InverseResponse, LegKinematics,
    PoseKinematics, forward, inverse,
};
pub use platforms::{PlatformDetail, PlatformSummary};
pub use tipover::{TipoverRequest, TipoverResponse, tipover_limits};

/// Every size limit of one call, and its time budget.
#[derive(Debug, Clone)]
pub struct Limits {
    pub trajectory: TrajectoryLimits,
    pub max_series_rows: usize,
    /// Most poses (or length sets) in one kinematics batch.
    pub max_batch: usize,
    /// When the call must give up (a request's deadline, or its caller gone).
    pub budget: Budget,
    /// The CPU workers one call may spread its independent evaluations over.
    pub workers: crate::workers::Workers,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            trajectory: TrajectoryLimits::default(),
            max_series_rows: 100_000,
            max_batch: 10_000,
            budget: Budget::unlimited(),
            workers: Default::default(),
        }
    }
}

/// Parse JSON into `T`; a syntax or type error names its field under `what` (HTTP 400,
/// CLI exit 2).
pub fn from_json<T: serde::de::DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." {
            what.to_string()
        } else {
            crate::error::join_path(what, &path)
        };
        Error::malformed(field, e.into_inner().to_string())
    })
}

/// Text that is a JSON object, or else a name (a form field, a CLI argument's file).
fn name_or_json<T: serde::de::DeserializeOwned>(bytes: &[u8], what: &str) -> Result<NameOr<T>> {
    if FileKind::sniff(bytes) == FileKind::Json {
        return from_json(bytes, what).map(NameOr::Object);
    }
    let name = std::str::from_utf8(bytes)
        .map_err(|_| Error::malformed(what, "is neither a JSON object nor a name in UTF-8"))?;
    Ok(NameOr::Name(name.trim().to_string()))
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
    /// A preset name, or a body description as JSON.
    pub fn from_text(bytes: &[u8]) -> Result<Self> {
        Ok(name_or_json(bytes, "payload")?.either(PayloadRef::Preset, PayloadRef::Inline))
    }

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
    /// There is something to move: a payload, or a platform body.
    pub fn moves(&self, platform: &Platform) -> bool {
        self.payload.is_some() || platform.description.body.is_some()
    }

    /// The dynamics model (gravity by default the standard one); a wrench series may have at
    /// most `max_series_samples` samples.
    pub fn model(&self, platform: &Platform, max_series_samples: usize) -> Result<DynamicsModel> {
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
        Ok(dm)
    }

    /// The payload's hinge model, when hinges are given (here or by the payload preset).
    pub(crate) fn hinge_model(&self, dm: Option<&DynamicsModel>) -> Result<Option<HingeModel>> {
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
    /// A preset name, or a platform description as JSON.
    pub fn from_text(bytes: &[u8]) -> Result<Self> {
        Ok(name_or_json(bytes, "platform")?
            .either(PlatformRef::Preset, |d| PlatformRef::Inline(Box::new(d))))
    }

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

/// When a call builds the dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Forces {
    /// When there is something to move (a payload or a platform body).
    IfMoving,
    /// Always (a call about forces).
    Always,
}

/// The machine a request names: its platform resolved, and its dynamics, hinges and feet
/// when forces are asked for. Built once per request.
fn machine(
    platform: &PlatformRef,
    dynamics: &DynamicsInput,
    limits: &Limits,
    forces: Forces,
) -> Result<Machine> {
    let platform = platform.resolve()?;
    if forces == Forces::IfMoving && !dynamics.moves(&platform) {
        if !dynamics.hinges.is_empty() {
            // Hinges with nothing to hold: the hinge model says so.
            dynamics.hinge_model(None)?;
        }
        return Ok(Machine::kinematic(platform));
    }
    let dm = dynamics.model(&platform, limits.trajectory.max_samples)?;
    let hinges = dynamics.hinge_model(Some(&dm))?;
    Machine::with_dynamics(platform, dm, hinges)
}
