//! RFC 9457 problem details: every error response of the service is `application/problem+json`
//! with the HTTP status, a title, a detail sentence and the offending fields.

use axum::body::Body;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::ground::error::{Error, FieldError, truncate};

pub const CONTENT_TYPE: &str = "application/problem+json";

/// Longest detail, field path or reason in a problem (characters).
pub const MAX_TEXT: usize = 1000;
/// Most field errors listed in one problem.
pub const MAX_ERRORS: usize = 100;

/// An RFC 9457 problem details object.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Problem {
    /// A URI reference naming the problem type.
    #[serde(rename = "type")]
    pub type_uri: String,
    /// Short summary of the problem type.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong in this occurrence.
    pub detail: String,
    /// Each offending field with the reason (extension member).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}

impl Problem {
    /// A problem; its texts are cut to `MAX_TEXT` characters each, so that whatever a caller
    /// sent (a megabyte of field name, say) is never echoed back in full.
    pub fn new(
        status: StatusCode,
        slug: &str,
        detail: impl Into<String>,
        errors: Vec<FieldError>,
    ) -> Self {
        let cut = |s: String| truncate(&s, MAX_TEXT).into_owned();
        Problem {
            type_uri: format!("https://hexguard.dev/problems/{slug}"),
            title: status.canonical_reason().unwrap_or("Error").to_string(),
            status: status.as_u16(),
            detail: cut(detail.into()),
            errors: errors
                .into_iter()
                .take(MAX_ERRORS)
                .map(|e| FieldError {
                    field: cut(e.field),
                    reason: cut(e.reason),
                })
                .collect(),
        }
    }

    /// A malformed body (bad JSON, wrong type) at `field`.
    pub fn bad_request(field: &str, reason: String) -> Self {
        let detail = if field.is_empty() {
            reason.clone()
        } else {
            format!("{field}: {reason}")
        };
        Problem::new(
            StatusCode::BAD_REQUEST,
            "malformed-request",
            detail,
            vec![FieldError::new(field, reason)],
        )
    }
}

impl From<Error> for Problem {
    fn from(e: Error) -> Self {
        let (status, slug) = match &e {
            Error::Invalid(_) => (StatusCode::UNPROCESSABLE_ENTITY, "invalid-input"),
            Error::Malformed(_) => (StatusCode::BAD_REQUEST, "malformed-request"),
            Error::TooLarge(_) => (StatusCode::PAYLOAD_TOO_LARGE, "too-large"),
            Error::NotFound(_) => (StatusCode::NOT_FOUND, "not-found"),
            Error::DeadlineExceeded { .. } => (StatusCode::SERVICE_UNAVAILABLE, "timeout"),
            Error::Cancelled => (StatusCode::SERVICE_UNAVAILABLE, "cancelled"),
            Error::Unaffordable { .. } => (StatusCode::SERVICE_UNAVAILABLE, "overloaded"),
            Error::Conflict(_) => (StatusCode::CONFLICT, "conflict"),
            Error::Storage(_) => (StatusCode::SERVICE_UNAVAILABLE, "storage-unavailable"),
            Error::Drawing(_) => (StatusCode::INTERNAL_SERVER_ERROR, "drawing-failed"),
            Error::Internal(_) => (StatusCode::INTERNAL_SERVER_ERROR, "internal-error"),
        };
        Problem::new(status, slug, e.to_string(), e.field_errors())
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_vec(&self).unwrap_or_default();
        let mut res = (status, Body::from(body)).into_response();
        res.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(CONTENT_TYPE));
        if status == StatusCode::SERVICE_UNAVAILABLE {
            // Every 503 is passing (busy, stopping, storage): say when to come back.
            let after = if self.type_uri.ends_with("/storage-unavailable") {
                "5"
            } else {
                "1"
            };
            res.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static(after));
        }
        res
    }
}

impl IntoResponse for Error {
    fn into_response(self) -> Response {
        Problem::from(self).into_response()
    }
}

/// Turns the plain error responses that layers and the router produce (413 from the body
/// limit, 503 from the timeout, 404 and 405 from routing) into problem details, so that a
/// caller meets one error format.
pub async fn normalize(res: Response) -> Response {
    let status = res.status();
    // Our own typed answers (a problem, or JSON such as /readyz's 503) stay as they are.
    let is_json = res.headers().get(header::CONTENT_TYPE).is_some_and(|v| {
        v.as_bytes().starts_with(CONTENT_TYPE.as_bytes()) || v == "application/json"
    });
    if !(status.is_client_error() || status.is_server_error()) || is_json {
        return res;
    }
    let (parts, body) = res.into_parts();
    let text = axum::body::to_bytes(body, 4096).await.unwrap_or_default();
    let text = String::from_utf8_lossy(&text).trim().to_string();
    let (slug, detail) = match status {
        StatusCode::PAYLOAD_TOO_LARGE => ("too-large", "the request body is larger than the service's limit".to_string()),
        StatusCode::SERVICE_UNAVAILABLE => (
            "timeout",
            "the request did not finish within the service's time limit; send a shorter trajectory or retry later".to_string(),
        ),
        StatusCode::NOT_FOUND => ("not-found", "no such endpoint".to_string()),
        StatusCode::METHOD_NOT_ALLOWED => ("method-not-allowed", "this endpoint does not take that method".to_string()),
        _ => ("error", if text.is_empty() { status.to_string() } else { text }),
    };
    let mut out = Problem::new(status, slug, detail, Vec::new()).into_response();
    for (k, v) in parts.headers.iter() {
        if k != header::CONTENT_TYPE && k != header::CONTENT_LENGTH {
            out.headers_mut().insert(k.clone(), v.clone());
        }
    }
    out
}

/// The problem answers of the OpenAPI document, one type per status with its one
/// description, so that every path says the same of a status: each path lists the ones it
/// may give, e.g. `responses((status = 200, ...), Malformed, Invalid, Unavailable)`. What
/// happened in a given case is in the problem's `type`, `detail` and `errors`.
pub mod responses {
    use std::collections::BTreeMap;

    use utoipa::openapi::header::HeaderBuilder;
    use utoipa::openapi::schema::{ObjectBuilder, Type};
    use utoipa::openapi::{ContentBuilder, Ref, RefOr, Response, ResponseBuilder};

    fn problem(
        status: &str,
        description: &str,
        retry_after: bool,
    ) -> BTreeMap<String, RefOr<Response>> {
        let content = ContentBuilder::new()
            .schema(Some(Ref::from_schema_name("Problem")))
            .build();
        let mut r = ResponseBuilder::new()
            .description(description)
            .content(super::CONTENT_TYPE, content);
        if retry_after {
            let seconds = ObjectBuilder::new().schema_type(Type::String);
            let header = HeaderBuilder::new()
                .schema(Some(seconds))
                .description(Some("Seconds to wait before trying again"))
                .build();
            r = r.header("retry-after", header);
        }
        BTreeMap::from([(status.to_string(), RefOr::T(r.build()))])
    }

    macro_rules! problem_responses {
        ($($name:ident $status:literal $retry:literal $description:literal;)*) => {
            $(
                #[doc = $description]
                pub struct $name;

                impl utoipa::IntoResponses for $name {
                    fn responses() -> BTreeMap<String, RefOr<Response>> {
                        problem($status, $description, $retry)
                    }
                }
            )*
        };
    }

    problem_responses! {
        Malformed "400" false "Malformed: the body or the query cannot be read as this call's \
            input (the field and the reason are in `errors`)";
        Unauthorized "401" false "No valid token (`Authorization: Bearer TOKEN`)";
        Forbidden "403" false "Refused: the token lacks the scope this call needs, or a web \
            page of another origin may not change anything here";
        NotFound "404" false "Not found: an unknown preset, registered name or revision, job \
            or record (the field says which), or a route that is switched off";
        Conflict "409" false "In conflict with what is stored: a built-in preset's name or \
            revision, a job that has finished or is not done, a record that keeps no \
            trajectory (the detail says which)";
        TooLarge "413" false "Too large: the body, the trajectory or the batch is over the \
            service's limit (the field and both numbers are in `errors`)";
        Unsupported "415" false "Unsupported: a Content-Type or content coding this call does \
            not read";
        Invalid "422" false "Invalid input: every offending field with the reason, or a state \
            the computation cannot answer (a singular force system)";
        TooManyJobs "429" true "Too many jobs queued or running, service-wide";
        Unavailable "503" true "Not now: timed out, overloaded (the work would not finish in \
            time), shutting down, or the storage would not commit a write (the `type` says \
            which)";
    }
}
