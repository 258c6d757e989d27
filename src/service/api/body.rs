//! Request bodies: JSON parsed with the path of any error (`trajectory.rows[3][2]`), or CSV
//! for trajectories; what the caller accepts; the verdict header and SVG answers.

use axum::body::Bytes;
use axum::extract::Query;
use axum::http::{HeaderMap, HeaderValue, Uri, header};
use axum::response::{IntoResponse, Response};
use serde::de::DeserializeOwned;

use crate::description::within_bounds;
use crate::ground::error::{Error, FieldError};
use crate::service::problem::Problem;
use crate::service::requests::{FileCheckOptions, FileSource, PayloadRef, PlatformRef};
use crate::trajectory::TrajectoryLimits;

/// The header that carries a check's verdict, for scripts.
pub const VERDICT_HEADER: &str = "hexguard-verdict";

/// `res` with the verdict in its header (`CheckReport::verdict_text`).
pub fn with_verdict(mut res: Response, verdict: &'static str) -> Response {
    res.headers_mut()
        .insert(VERDICT_HEADER, HeaderValue::from_static(verdict));
    res
}

/// A chart as `image/svg+xml`.
pub fn svg(svg: String) -> Response {
    ([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response()
}

/// The media type of a request, lower-cased without parameters.
pub fn media_type(headers: &HeaderMap) -> String {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|s| {
            s.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        })
        .unwrap_or_default()
}

/// Parse a JSON body into `T`; a syntax or type error becomes a 400 naming the field.
///
/// The fast parse runs without path tracking; only a body that fails is parsed again with
/// `serde_path_to_error` to name the field.
/// Trajectory rows in the body are bounded by `limits` as they are read: past them the
/// parse stops at that row and the answer is a 413.
pub fn json<T: DeserializeOwned>(
    headers: &HeaderMap,
    bytes: &Bytes,
    limits: &TrajectoryLimits,
) -> Result<T, Problem> {
    let mt = media_type(headers);
    if !(mt == "application/json" || mt.ends_with("+json")) {
        return Err(unsupported(&mt, "application/json"));
    }
    let bounds = limits.row_bounds();
    let (fast, _) = within_bounds(bounds, || serde_json::from_slice(bytes));
    fast.map_err(|_| {
        let de = &mut serde_json::Deserializer::from_slice(bytes);
        let (slow, beyond) = within_bounds(bounds, || serde_path_to_error::deserialize::<_, T>(de));
        match slow {
            Ok(_) => Problem::bad_request("", "the body could not be parsed".into()),
            Err(e) => {
                let path = e.path().to_string();
                let path = if path == "." { String::new() } else { path };
                let reason = e.into_inner().to_string();
                if beyond {
                    Problem::from(Error::TooLarge(FieldError::new(path, reason)))
                } else {
                    Problem::bad_request(&path, reason)
                }
            }
        }
    })
}

/// Media types a trajectory file may come as (its content tells CSV from JSON): `text/csv`,
/// and what curl sends for `--data-binary @file` without a type.
pub fn is_file_type(media_type: &str) -> bool {
    matches!(
        media_type,
        "text/csv"
            | "text/plain"
            | "application/octet-stream"
            | "application/x-www-form-urlencoded"
    )
}

/// `Accept` names `media_type` (exactly; parameters and weights aside).
pub fn accepts(headers: &HeaderMap, media_type: &str) -> bool {
    headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|t| {
            t.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .eq_ignore_ascii_case(media_type)
        })
}

/// The caller prefers the text report: `text/plain` comes before any JSON type in `Accept`.
pub fn wants_text(headers: &HeaderMap) -> bool {
    prefers(headers, "text/plain")
}

/// `Accept` names `media_type` before any JSON type (or `*/*`): the caller asks for it
/// rather than the JSON answer.
pub fn prefers(headers: &HeaderMap, media_type: &str) -> bool {
    let Some(accept) = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()) else {
        return false;
    };
    for t in accept.split(',') {
        let t = t
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        if t == media_type {
            return true;
        }
        if t == "application/json" || t.ends_with("+json") || t == "*/*" {
            return false;
        }
    }
    false
}

/// What a trajectory file body is checked on: its query.
pub fn file_source(uri: &Uri) -> Result<FileSource, Problem> {
    let q = Query::<FileCheckOptions>::try_from_uri(uri)
        .map_err(|e| Problem::bad_request("query", e.body_text()))?
        .0;
    let platform = q.platform.clone().ok_or_else(|| {
        Problem::bad_request(
            "query.platform",
            "a trajectory file needs ?platform=<preset name>; send your own platform as \
             multipart/form-data (curl -F platform=@my.json -F trajectory=@console.csv)"
                .into(),
        )
    })?;
    Ok(FileSource {
        platform: PlatformRef::Preset(platform),
        payload: q.payload.clone().map(PayloadRef::Preset),
        options: q,
        file_name: None,
    })
}

pub fn unsupported(got: &str, want: &str) -> Problem {
    Problem::new(
        axum::http::StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported-media-type",
        format!(
            "Content-Type '{}' is not accepted here; send {want}",
            if got.is_empty() { "(none)" } else { got }
        ),
        Vec::new(),
    )
}

impl From<serde_json::Error> for Problem {
    fn from(e: serde_json::Error) -> Self {
        Problem::from(Error::invalid("", e.to_string()))
    }
}
