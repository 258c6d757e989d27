//! What a caller asks and gets back, independent of transport: the request and response
//! types shared by the HTTP service and the CLI, and the calls that answer them. Everything
//! here is plain library code; `api` and the CLI only parse, dispatch and format. Each call
//! resolves its `Machine` once (`machine`), then runs the core on it.

mod catalog;
mod check;
mod datasheet;
mod dynamics;
mod file;
mod kinematics;
mod platforms;
mod rerun;
mod tipover;

use std::borrow::Cow;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::description::{
    BodyDescription, HingeDescription, PlatformDescription, WrenchDescription, WrenchSeries,
};
use crate::ground::budget::Budget;
use crate::ground::error::{Error, Result};
use crate::model::presets::{self, payloads};
use crate::model::{Body, Platform};
use crate::physics::dynamics::{DynamicsModel, STANDARD_GRAVITY};
use crate::physics::hinges::HingeModel;
use crate::physics::machine::Machine;
use crate::trajectory::TrajectoryLimits;

pub use crate::analysis::advice::{Advice, SoftStartAdvice};
pub use catalog::{
    Catalog, Services, Source, description_sha256, split_revision, trajectory_sha256,
};
pub use check::{
    CheckRequest, Checked, NaturalFrequencySummary, Report, check, check_and_record, check_with,
    record, record_of, validate,
};
pub use datasheet::{
    EnvelopeRequest, EnvelopeResponse, FrequenciesRequest, FrequenciesResponse, PoseModes,
    ScanRequest, ScanResponse, envelope, frequencies, workspace_scan,
};
pub use dynamics::{
    DynamicsRequest, DynamicsResponse, FeasibilityResponse, HingeReaction, HingeState, LegForce,
    PrechargePoint, StateFeasibility, StateForces, StateMargin, feasibility, inverse_dynamics,
};
pub use file::{FileCheckOptions, FileJob, FileKind, FileSource, file_check, stored_request};
pub use kinematics::{
    ForwardRequest, ForwardResponse, ForwardResult, InverseRequest, InverseResponse, LegKinematics,
    PoseKinematics, forward, inverse,
};
pub use platforms::{PlatformDetail, PlatformSummary};
pub use rerun::{RecordedCheck, Revise, basis, revised};
pub use tipover::{TipoverRequest, TipoverResponse, tipover_limits};

/// What one call runs with: its size limits, its time budget, the CPU workers it may
/// borrow, and the catalog its names resolve in (with who calls).
#[derive(Debug, Clone)]
pub struct CallContext {
    pub trajectory: TrajectoryLimits,
    pub max_series_rows: usize,
    /// Most poses (or length sets) in one kinematics batch.
    pub max_batch: usize,
    /// When the call must give up (a request's deadline, or its caller gone).
    pub budget: Budget,
    /// The CPU workers one call may spread its independent evaluations over.
    pub workers: crate::ground::workers::Workers,
    /// The registry and the records, and who calls.
    pub catalog: Catalog,
}

impl Default for CallContext {
    fn default() -> Self {
        Self {
            trajectory: TrajectoryLimits::default(),
            max_series_rows: 100_000,
            max_batch: 10_000,
            budget: Budget::unlimited(),
            workers: Default::default(),
            catalog: Catalog::default(),
        }
    }
}

/// Parse JSON into `T`; a syntax or type error names its field under `what` (HTTP 400,
/// CLI exit 2).
///
/// The parse runs without tracking its path; only input that fails is parsed again with
/// `serde_path_to_error` to name the field.
pub fn from_json<T: serde::de::DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T> {
    serde_json::from_slice(bytes).or_else(|_| {
        let de = &mut serde_json::Deserializer::from_slice(bytes);
        match serde_path_to_error::deserialize(de) {
            Ok(v) => Ok(v),
            Err(e) => {
                let path = e.path().to_string();
                let field = if path == "." {
                    what.to_string()
                } else {
                    crate::ground::error::join_path(what, &path)
                };
                Err(Error::malformed(field, e.into_inner().to_string()))
            }
        }
    })
}

/// `from_json` of input that may hold trajectory rows: they are bounded by `limits` as
/// they are read (too large at the first row past them).
pub fn from_json_within<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    what: &str,
    limits: &crate::trajectory::TrajectoryLimits,
) -> Result<T> {
    let (out, beyond) =
        crate::description::within_bounds(limits.row_bounds(), || from_json(bytes, what));
    match out {
        Err(Error::Malformed(e)) if beyond => Err(Error::TooLarge(e)),
        other => other,
    }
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

    /// The payload's mass properties and where they came from: a preset (revision 0), a
    /// registered revision (`name`, `name@N`), or the description sent inline.
    pub fn resolve(&self, catalog: &Catalog) -> Result<(Body, Source)> {
        let (d, source) = match self {
            PayloadRef::Preset(full) => {
                let (name, revision) = split_revision(full);
                match payloads::get(name).filter(|_| revision.unwrap_or(0) == 0) {
                    Some(p) => (p.body, preset_source(name)),
                    None => registered_payload(catalog, full, name, revision)?,
                }
            }
            PayloadRef::Inline(d) => (d.clone(), inline_source("payload", d)),
        };
        Ok((Body::from_description(&d, "payload")?, source))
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
    pub fn model(
        &self,
        platform: &Platform,
        max_series_samples: usize,
        catalog: &Catalog,
    ) -> Result<(DynamicsModel, Option<Source>)> {
        let resolved = self
            .payload
            .as_ref()
            .map(|p| p.resolve(catalog))
            .transpose()
            .map_err(|e| e.within("dynamics"))?;
        let (payload, source) = resolved.map_or((None, None), |(b, s)| (Some(b), Some(s)));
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
        Ok((dm, source))
    }

    /// The payload's hinge model, when hinges are given (here or by the payload preset).
    pub(crate) fn hinge_model(&self, dm: Option<&DynamicsModel>) -> Result<Option<HingeModel>> {
        let payload = dm.map_or(Body::NONE, |d| d.payload);
        if !self.hinges.is_empty() {
            return HingeModel::new(&self.hinges, &payload, "dynamics.hinges").map(Some);
        }
        let preset = match &self.payload {
            Some(PayloadRef::Preset(name)) => {
                let (base, revision) = split_revision(name);
                payloads::get(base)
                    .filter(|_| revision.unwrap_or(0) == 0)
                    .map(|p| p.hinges)
            }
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

    /// The preset (revision 0), a registered revision (`name` the latest, `name@N`), or the
    /// inline description validated; errors name fields under `platform`.
    pub fn resolve(&self, catalog: &Catalog) -> Result<(Cow<'static, Platform>, Source)> {
        match self {
            PlatformRef::Preset(full) => {
                let (name, revision) = split_revision(full);
                if revision.unwrap_or(0) == 0
                    && let Ok(p) = presets::get(name)
                {
                    return Ok((Cow::Borrowed(p), preset_source(name)));
                }
                let found = match &catalog.services {
                    Some(s) => s.platform(name, revision)?,
                    None => None,
                };
                match found {
                    Some((p, source)) => Ok((Cow::Owned((*p).clone()), source)),
                    None => Err(not_registered("platform", full, revision, catalog)),
                }
            }
            PlatformRef::Inline(d) => {
                let p = Platform::from_description(d).map_err(|e| e.within("platform"))?;
                let source = inline_source(&d.name, &p.description);
                Ok((Cow::Owned(p), source))
            }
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
    limits: &CallContext,
    forces: Forces,
) -> Result<Machine> {
    Ok(machine_with_sources(platform, dynamics, limits, forces, None)?.0)
}

/// What a call ran against: the platform and the payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Sources {
    pub platform: Source,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload: Option<Source>,
}

/// `machine`, and where its platform and payload came from; with `derate`, the platform's
/// limits derated before anything is built on them.
fn machine_with_sources(
    platform: &PlatformRef,
    dynamics: &DynamicsInput,
    limits: &CallContext,
    forces: Forces,
    derate: Option<&crate::model::derate::Derate>,
) -> Result<(Machine, Sources)> {
    let (mut platform, source) = platform.resolve(&limits.catalog)?;
    if let Some(d) = derate {
        platform = Cow::Owned(platform.derated(d, "options.derate")?);
    }
    let mut sources = Sources {
        platform: source,
        payload: None,
    };
    if forces == Forces::IfMoving && !dynamics.moves(&platform) {
        if !dynamics.hinges.is_empty() {
            // Hinges with nothing to hold: the hinge model says so.
            dynamics.hinge_model(None)?;
        }
        return Ok((Machine::kinematic(platform), sources));
    }
    let (dm, payload) =
        dynamics.model(&platform, limits.trajectory.max_samples, &limits.catalog)?;
    sources.payload = payload;
    let hinges = dynamics.hinge_model(Some(&dm))?;
    Ok((Machine::with_dynamics(platform, dm, hinges)?, sources))
}

fn preset_source(name: &str) -> Source {
    Source {
        name: name.to_string(),
        revision: Some(0),
        sha256: catalog::preset_sha256(name),
    }
}

fn inline_source<T: Serialize>(name: &str, d: &T) -> Source {
    Source {
        name: name.to_string(),
        revision: None,
        sha256: description_sha256(d),
    }
}

/// A 404 for a name that is neither built in nor registered (or retired, or without that
/// revision); without a registry (the CLI without
/// `--database`, the library's own calls) the sentence says where registered names live.
fn not_registered(what: &str, full: &str, revision: Option<i64>, catalog: &Catalog) -> Error {
    let names = if what == "platform" {
        presets::NAMES.join(", ")
    } else {
        payloads::NAMES.join(", ")
    };
    let rev = revision.map_or(String::new(), |r| format!(" (revision {r})"));
    let name = crate::ground::error::truncate(full, crate::ground::ceilings::ECHO_CHARS);
    let reason = match catalog.services {
        Some(_) => format!(
            "no {what} named '{name}'{rev} is registered or built in; the built-in ones are: {names}"
        ),
        None => format!(
            "no built-in {what} is named '{name}'{rev} (the built-in ones are: {names}), and \
             there is no registry to look it up in: registered names need the database \
             (`--database URL` or HEXGUARD_DATABASE)"
        ),
    };
    Error::NotFound(crate::FieldError::new(what, reason))
}

fn registered_payload(
    catalog: &Catalog,
    full: &str,
    name: &str,
    revision: Option<i64>,
) -> Result<(BodyDescription, Source)> {
    let found = match &catalog.services {
        Some(s) => s.payload(name, revision)?,
        None => None,
    };
    found.ok_or_else(|| not_registered("payload", full, revision, catalog))
}

#[cfg(test)]
mod tests;
