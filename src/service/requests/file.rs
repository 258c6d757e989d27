//! A check whose trajectory comes as a file, CSV or JSON told apart by content: the body of
//! `POST /v1/check` with `Content-Type: text/csv`, a multipart request's `trajectory` part,
//! and `hexguard check --trajectory FILE` (or `-`, standard input). One set of options for
//! all three: the query string, the multipart `options` part and the CLI flags.

use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use crate::analysis::check::tube::TrackingError;
use crate::model::derate::Derate;

use super::{CallContext, CheckRequest, PayloadRef, PlatformRef};
use crate::description::{AngleUnit, Axes, DerivativeMethod, FlatRows, TrajectoryInput};
use crate::ground::error::Result;
use crate::trajectory::csv::{self, CsvOptions};

/// Conventions and options of a check whose trajectory is a file. For a JSON trajectory,
/// the conventions given here override the file's own.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct FileCheckOptions {
    /// Preset name (a query parameter of a CSV body; a multipart request sends a
    /// `platform` part instead).
    #[serde(default)]
    pub platform: Option<String>,
    /// Payload preset name: with it the report has forces.
    #[serde(default)]
    pub payload: Option<String>,
    /// The poses are absolute in B.
    #[serde(default)]
    pub absolute: Option<bool>,
    /// Unit of angles without a unit suffix: deg (default) or rad.
    #[serde(default)]
    pub angle_unit: Option<AngleUnit>,
    /// z_up (default) or aerospace (x forward, y right, z down).
    #[serde(default)]
    pub axes: Option<Axes>,
    /// smooth (default) or three_point.
    #[serde(default)]
    pub derivative_method: Option<DerivativeMethod>,
    /// Cutoff of the smooth derivative (Hz). Default 20.
    #[serde(default)]
    #[param(minimum = 0.001, maximum = 10000)]
    pub bandwidth_hz: Option<f64>,
    /// CSV column names the aliases do not know: `name:target,...`, e.g.
    /// `Zeit:t,HubMM:heave_mm,frame:ignore`.
    #[serde(default)]
    pub columns: Option<String>,
    /// A CSV line that repeats the previous line's time: `error` (default, refused with its
    /// line number) or `drop` (dropped, counted in a warning).
    #[serde(default)]
    pub duplicate_times: Option<csv::DuplicateTimes>,
    /// Per-sample series every N samples.
    #[serde(default)]
    #[param(minimum = 1)]
    pub series_every: Option<usize>,
    /// Most violation intervals listed.
    #[serde(default)]
    pub max_violations: Option<usize>,
    /// Gravity (m/s^2). Default 9.80665.
    #[serde(default)]
    pub gravity_m_s2: Option<f64>,
    /// Answer with this chart as SVG instead of the report (any body, not only a file).
    #[serde(default)]
    pub chart: Option<crate::description::ChartKind>,
    /// Answer with the report and every chart the check has (JSON; any body).
    #[serde(default)]
    pub charts: Option<bool>,
    /// A text answer lists every violation interval, not only the events (any body).
    #[serde(default)]
    pub rows: Option<bool>,
    /// Keep a screening record of this check (`record` of a JSON check).
    #[serde(default)]
    pub record: Option<bool>,
    /// A name for the check in its record (`label` of a JSON check; a form's default is the
    /// trajectory part's file name).
    #[serde(default)]
    pub label: Option<String>,
    /// The trajectory continues a motion in progress: its first sample's velocity is no
    /// step from rest (`continues_motion` of a JSON trajectory).
    #[serde(default)]
    pub continues_motion: Option<bool>,
    /// Check between samples too (default true; `options.between_samples`).
    #[serde(default)]
    pub between_samples: Option<bool>,
    /// What a pass needs: samples (default) or certified (`options.require`).
    #[serde(default)]
    pub require: Option<crate::analysis::check::Require>,
    /// For a failing check, the advice (`options.advice`, default true).
    #[serde(default)]
    pub advice: Option<bool>,
    /// Tolerance tube (`options.tracking_error.position_m`, m).
    #[serde(default)]
    pub tracking_error_position_m: Option<f64>,
    /// Tolerance tube (`options.tracking_error.angle_deg`, deg).
    #[serde(default)]
    pub tracking_error_angle_deg: Option<f64>,
    /// Tolerance tube (`options.tracking_error.velocity_m_s`, m/s).
    #[serde(default)]
    pub tracking_error_velocity_m_s: Option<f64>,
    /// Tolerance tube (`options.tracking_error.acceleration_m_s2`, m/s^2).
    #[serde(default)]
    pub tracking_error_acceleration_m_s2: Option<f64>,
    /// Derating (`options.derate.stroke_m`, m at each end).
    #[serde(default)]
    pub derate_stroke_m: Option<f64>,
    /// Derating (`options.derate.speed`, a factor in (0, 1]).
    #[serde(default)]
    pub derate_speed: Option<f64>,
    /// Derating (`options.derate.acceleration`, a factor in (0, 1]).
    #[serde(default)]
    pub derate_acceleration: Option<f64>,
    /// Derating (`options.derate.force`, a factor in (0, 1]).
    #[serde(default)]
    pub derate_force: Option<f64>,
    /// Derating (`options.derate.joint_angle_deg`, deg).
    #[serde(default)]
    pub derate_joint_angle_deg: Option<f64>,
}

impl FileCheckOptions {
    /// Options as JSON (a multipart `options` part), errors naming the field.
    pub fn from_json(bytes: &[u8]) -> Result<Self> {
        super::from_json(bytes, "options")
    }

    /// The tolerance tube these options give, if any of its fields is set.
    fn tracking_error(&self) -> Option<TrackingError> {
        let te = TrackingError {
            position_m: self.tracking_error_position_m,
            angle_deg: self.tracking_error_angle_deg,
            velocity_m_s: self.tracking_error_velocity_m_s,
            acceleration_m_s2: self.tracking_error_acceleration_m_s2,
        };
        (te != TrackingError::default()).then_some(te)
    }

    /// The derating these options give, if any of its fields is set.
    fn derate(&self) -> Option<Derate> {
        let d = Derate {
            stroke_m: self.derate_stroke_m,
            speed: self.derate_speed,
            acceleration: self.derate_acceleration,
            force: self.derate_force,
            joint_angle_deg: self.derate_joint_angle_deg,
        };
        (d != Derate::default()).then_some(d)
    }

    /// The trajectory conventions given here put over `t`'s.
    fn apply(&self, t: &mut TrajectoryInput) {
        if let Some(a) = self.absolute {
            t.absolute = a;
        }
        if let Some(u) = self.angle_unit {
            t.angle_unit = u;
        }
        if let Some(a) = self.axes {
            t.axes = a;
        }
        if let Some(m) = self.derivative_method {
            t.derivatives.method = m;
        }
        if let Some(b) = self.bandwidth_hz {
            t.derivatives.bandwidth_hz = b;
        }
        if let Some(c) = self.continues_motion {
            t.continues_motion = c;
        }
    }
}

/// What a trajectory file holds, by its first character: `{` a trajectory object, `[` an
/// array of rows, anything else CSV.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    Json,
    JsonRows,
    Csv,
}

impl FileKind {
    pub fn sniff(bytes: &[u8]) -> FileKind {
        let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        match body.iter().find(|b| !b.is_ascii_whitespace()) {
            Some(b'{') => FileKind::Json,
            Some(b'[') => FileKind::JsonRows,
            _ => FileKind::Csv,
        }
    }
}

/// The check of a trajectory file on `platform` (and the `payload`), with `options`.
pub fn file_check(
    platform: PlatformRef,
    payload: Option<PayloadRef>,
    bytes: &[u8],
    options: &FileCheckOptions,
    limits: &CallContext,
) -> Result<CheckRequest> {
    let mut notes = Vec::new();
    let mut unitless_translations = false;
    let mut trajectory = match FileKind::sniff(bytes) {
        FileKind::Json => {
            super::from_json_within::<TrajectoryInput>(bytes, "trajectory", &limits.trajectory)?
        }
        FileKind::JsonRows => TrajectoryInput::from_rows(super::from_json_within::<FlatRows>(
            bytes,
            "trajectory.rows",
            &limits.trajectory,
        )?),
        FileKind::Csv => {
            let csv_options = CsvOptions {
                columns: match &options.columns {
                    Some(c) => csv::parse_columns(c)?,
                    None => Vec::new(),
                },
                angle_unit: options.angle_unit.unwrap_or_default(),
                duplicate_times: options.duplicate_times.unwrap_or_default(),
            };
            let read = csv::parse(bytes, &limits.trajectory, &csv_options)
                .map_err(|e| e.within("trajectory"))?;
            notes = read.warnings;
            unitless_translations = read.unitless_translations;
            TrajectoryInput::from_rows(read.rows)
        }
    };
    options.apply(&mut trajectory);
    let mut req = CheckRequest::new(platform, trajectory)
        .with_listing(
            options
                .max_violations
                .unwrap_or(crate::analysis::check::CheckOptions::default().max_violations),
            options.series_every,
        )
        .with_payload(payload, options.gravity_m_s2);
    req.notes = notes;
    req.unitless_translations = unitless_translations;
    req.record = options.record.unwrap_or(false);
    req.label = options.label.clone();
    if let Some(b) = options.between_samples {
        req.options.between_samples = b;
    }
    if let Some(r) = options.require {
        req.options.require = r;
    }
    if let Some(a) = options.advice {
        req.options.advice = a;
    }
    req.options.tracking_error = options.tracking_error();
    req.options.derate = options.derate();
    Ok(req)
}

/// What a trajectory file is checked on and how, apart from the file: a CSV body's query, a
/// form's other parts, the CLI's flags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileSource {
    pub platform: PlatformRef,
    #[serde(default)]
    pub payload: Option<PayloadRef>,
    #[serde(default)]
    pub options: FileCheckOptions,
    /// The file's name (a form's trajectory part, the CLI's path), kept in the record.
    #[serde(default)]
    pub file_name: Option<String>,
}

impl FileSource {
    /// The check of `bytes`, the file.
    pub fn check(&self, bytes: &[u8], limits: &CallContext) -> Result<CheckRequest> {
        Ok(file_check(
            self.platform.clone(),
            self.payload.clone(),
            bytes,
            &self.options,
            limits,
        )?
        .from_file(self.file_name.clone()))
    }
}

/// A trajectory file with what it is checked on, as a check job keeps it until it runs. The
/// job runs `FileSource::check` on it, so a job's report is the synchronous check's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileJob {
    pub source: FileSource,
    /// The file as it came (CSV or JSON text).
    pub content: String,
}

/// A stored job request is a JSON check's body as it came, or a file job under this key (a
/// check body cannot start so: `CheckRequest` has no `file` field).
const FILE_JOB_KEY: &str = "{\"file\":";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StoredFileJob {
    file: FileJob,
}

#[derive(Serialize)]
struct StoringFileJob<'a> {
    file: &'a FileJob,
}

impl FileJob {
    /// The job of `bytes`; a file that is not UTF-8 cannot be read as CSV or JSON anyway.
    pub fn new(source: FileSource, bytes: &[u8]) -> Result<FileJob> {
        let content = std::str::from_utf8(bytes).map_err(|e| {
            crate::ground::error::Error::malformed(
                "trajectory",
                format!("the file is not UTF-8 text: {e}"),
            )
        })?;
        Ok(FileJob {
            source,
            content: content.to_string(),
        })
    }

    /// The text a job stores.
    pub fn stored(&self) -> String {
        serde_json::to_string(&StoringFileJob { file: self }).unwrap_or_default()
    }
}

/// The check request a stored job holds: a file job, or a JSON check's body.
pub fn stored_request(text: &str, limits: &CallContext) -> Result<CheckRequest> {
    if text.starts_with(FILE_JOB_KEY) {
        let stored: StoredFileJob =
            super::from_json_within(text.as_bytes(), "", &limits.trajectory)?;
        stored
            .file
            .source
            .check(stored.file.content.as_bytes(), limits)
    } else {
        super::from_json_within(text.as_bytes(), "", &limits.trajectory)
    }
}
