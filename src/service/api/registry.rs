//! The registry over HTTP: `PUT`, `GET`, `DELETE /v1/platforms/{name}` and
//! `/v1/payloads/{name}`, their revisions, and the listings with the presets (revision 0,
//! read-only).

use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::{AppState, Arrival};
use crate::description::{BodyDescription, PlatformDescription};
use crate::ground::error::{Error, FieldError};
use crate::model::presets::{self, payloads};
use crate::service::problem::Problem;
use crate::service::problem::responses::*;
use crate::service::register;
use crate::service::requests::{PlatformDetail, PlatformSummary, Services, description_sha256};
use crate::service::store::{Kind, Revision};

/// A stored revision, as `PUT` answers it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Registered {
    pub kind: Kind,
    pub name: String,
    #[serde(flatten)]
    pub revision: Revision,
    /// False when the description equals the latest revision, which is returned.
    pub created: bool,
}

/// The revisions of one name.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Revisions {
    pub name: String,
    pub retired: bool,
    pub revisions: Vec<Revision>,
}

/// A payload as the registry gives it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PayloadDetail {
    pub name: String,
    /// 0 for a built-in payload preset.
    pub revision: i64,
    pub sha256: String,
    pub body: BodyDescription,
}

/// `?revision=N`.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
pub struct RevisionQuery {
    /// A fixed revision (default: the latest).
    pub revision: Option<i64>,
}

fn services(
    state: &AppState,
) -> Result<&std::sync::Arc<crate::service::store_services::StoreServices>, Problem> {
    state
        .services()
        .ok_or_else(|| Error::Storage("this service runs without a database".into()).into())
}

/// Read a JSON body and make a registration of it, on a CPU worker (validating a large
/// description is CPU work), then store it and answer.
async fn register<T, F>(
    state: &AppState,
    arrival: Arrival,
    (headers, body): (HeaderMap, Body),
    member: &'static str,
    make: F,
) -> Response
where
    T: serde::de::DeserializeOwned + 'static,
    F: FnOnce(T) -> crate::ground::error::Result<register::Registration> + Send + 'static,
{
    let (bytes, room) = match state.read_body(arrival.0, &headers, body).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    let run = async {
        let store = &services(state)?.store;
        let r = state
            .compute(arrival.0, move |limits| {
                let _room = room;
                let d = super::body::json::<T>(&headers, &bytes, &limits.trajectory)
                    .map_err(|e| what_get_gave(e, &bytes, member))?;
                Ok(make(d)?)
            })
            .await?;
        let by = super::auth::caller();
        let stored = r.store(store, by.as_deref()).await?;
        Ok::<_, Problem>(created(r.kind, &r.name, stored))
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// A body that is what `GET` gives (the description wrapped with its revision and hash) is
/// refused with the member to send (`member`: `description` of a platform, `body` of a
/// payload), not with "unknown field `summary`".
fn what_get_gave(e: Problem, bytes: &[u8], member: &str) -> Problem {
    let wrapped = serde_json::from_slice::<serde_json::Map<String, serde_json::Value>>(bytes)
        .is_ok_and(|m| m.contains_key(member) && m.contains_key("sha256"));
    if !wrapped {
        return e;
    }
    Problem::bad_request(
        member,
        format!(
            "this is what GET answers ({member} with its revision and sha256): send its \
             `{member}` member alone (`jq .{member}`)"
        ),
    )
}

fn created(kind: Kind, name: &str, r: (Revision, bool)) -> Response {
    let kind_path = match kind {
        Kind::Platform => "platforms",
        Kind::Payload => "payloads",
    };
    let status = if r.1 {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    let location = format!("/v1/{kind_path}/{name}?revision={}", r.0.revision);
    let body = Registered {
        kind,
        name: name.to_string(),
        revision: r.0,
        created: r.1,
    };
    let mut res = (status, Json(body)).into_response();
    if let Ok(v) = HeaderValue::from_str(&location) {
        res.headers_mut().insert(header::LOCATION, v);
    }
    res
}

/// Register a platform: a new immutable revision (201), or the latest when identical (200).
#[utoipa::path(put, path = "/v1/platforms/{name}", tag = "registry",
    params(("name" = String, Path, description = "The name to register under")),
    request_body(content = PlatformDescription, content_type = "application/json"),
    responses(
        (status = 201, description = "A new revision", body = Registered),
        (status = 200, description = "Identical to the latest revision, which is returned", body = Registered),
        Malformed,
        Unauthorized,
        Forbidden,
        TooLarge,
        Unsupported,
        Conflict,
        Invalid,
        Unavailable,
    ))]
pub async fn put_platform(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    Path(name): Path<String>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let make = move |d: PlatformDescription| register::platform(&name, d);
    register(&state, arrival, (headers, body), "description", make).await
}

/// Register a payload (its mass properties in P) the same way.
#[utoipa::path(put, path = "/v1/payloads/{name}", tag = "registry",
    params(("name" = String, Path, description = "The name to register under")),
    request_body(content = BodyDescription, content_type = "application/json"),
    responses(
        (status = 201, description = "A new revision", body = Registered),
        (status = 200, description = "Identical to the latest revision, which is returned", body = Registered),
        Malformed,
        Unauthorized,
        Forbidden,
        TooLarge,
        Unsupported,
        Conflict,
        Invalid,
        Unavailable,
    ))]
pub async fn put_payload(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    Path(name): Path<String>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let make = move |d: BodyDescription| register::payload(&name, d);
    register(&state, arrival, (headers, body), "body", make).await
}

/// One platform: a built-in preset (revision 0), or a registered one's latest revision (or
/// `?revision=N`), validated and every leg written out.
#[utoipa::path(get, path = "/v1/platforms/{name}", tag = "platforms",
    params(("name" = String, Path, description = "Preset or registered name, e.g. hexapod-6x3"), RevisionQuery),
    responses(
        (status = 200, description = "The platform's summary and full description", body = PlatformDetail),
        Malformed,
        NotFound,
        Unavailable,
    ))]
pub async fn get_platform(
    State(state): State<AppState>,
    Path(name): Path<String>,
    Query(q): Query<RevisionQuery>,
) -> Response {
    if q.revision.unwrap_or(0) == 0
        && let Ok(p) = presets::get(&name)
    {
        return Json(PlatformDetail::of(p)).into_response();
    }
    let Some(services) = state.services().cloned() else {
        return presets::get(&name).map(|_| ()).unwrap_err().into_response();
    };
    let found = tokio::task::spawn_blocking(move || {
        services
            .platform(&name, q.revision)
            .map(|found| (found, name))
    })
    .await;
    match found {
        Ok(Ok((Some((p, s)), _))) => {
            Json(PlatformDetail::at(&p, s.revision.unwrap_or(0))).into_response()
        }
        Ok(Ok((None, name))) => not_found("platform", &name, q.revision),
        Ok(Err(e)) => e.into_response(),
        Err(_) => Problem::from(Error::Storage("the lookup failed".into())).into_response(),
    }
}

fn not_found(kind: &str, name: &str, revision: Option<i64>) -> Response {
    let rev = revision.map_or(String::new(), |r| format!(" revision {r}"));
    let builtin = if kind == "platform" {
        presets::NAMES.join(", ")
    } else {
        payloads::NAMES.join(", ")
    };
    Error::NotFound(FieldError::new(
        "name",
        format!(
            "no {kind} '{}'{rev} is registered (or it is retired) or built in; the built-in \
             ones are: {builtin}",
            crate::ground::error::truncate(name, crate::ground::ceilings::ECHO_CHARS)
        ),
    ))
    .into_response()
}

/// One payload: a built-in payload preset (revision 0), or a registered revision.
#[utoipa::path(get, path = "/v1/payloads/{name}", tag = "registry",
    params(("name" = String, Path, description = "Payload preset or registered name"), RevisionQuery),
    responses(
        (status = 200, description = "The payload's mass properties", body = PayloadDetail),
        Malformed,
        NotFound,
        Unavailable,
    ))]
pub async fn get_payload(
    State(state): State<AppState>,
    Path(name): Path<String>,
    Query(q): Query<RevisionQuery>,
) -> Response {
    if q.revision.unwrap_or(0) == 0
        && let Some(p) = payloads::get(&name)
    {
        let sha = description_sha256(&p.body);
        return Json(PayloadDetail {
            name,
            revision: 0,
            sha256: sha,
            body: p.body,
        })
        .into_response();
    }
    let Some(services) = state.services().cloned() else {
        return not_found("payload", &name, q.revision);
    };
    let n = name.clone();
    match tokio::task::spawn_blocking(move || services.payload(&n, q.revision)).await {
        Ok(Ok(Some((body, s)))) => Json(PayloadDetail {
            name,
            revision: s.revision.unwrap_or(0),
            sha256: s.sha256,
            body,
        })
        .into_response(),
        Ok(Ok(None)) => not_found("payload", &name, q.revision),
        Ok(Err(e)) => e.into_response(),
        Err(_) => Problem::from(Error::Storage("the lookup failed".into())).into_response(),
    }
}

async fn revisions(state: &AppState, kind: Kind, name: &str) -> Response {
    let run = async {
        if register::built_in(kind, name) {
            return Err(Problem::from(register::read_only(kind, name)));
        }
        let (revisions, retired) = services(state)?.store.revisions(kind, name).await?;
        if revisions.is_empty() {
            return Ok(not_found(<&str>::from(kind), name, None));
        }
        let body = Revisions {
            name: name.to_string(),
            retired,
            revisions,
        };
        Ok::<_, Problem>(Json(body).into_response())
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// Every revision of a registered platform, oldest first.
#[utoipa::path(get, path = "/v1/platforms/{name}/revisions", tag = "registry",
    params(("name" = String, Path, description = "A registered name")),
    responses(
        (status = 200, description = "The revisions, and whether the name is retired", body = Revisions),
        NotFound,
        Conflict,
        Unavailable,
    ))]
pub async fn platform_revisions(
    State(state): State<AppState>,
    Path(name): Path<String>,
) -> Response {
    revisions(&state, Kind::Platform, &name).await
}

/// Every revision of a registered payload, oldest first.
#[utoipa::path(get, path = "/v1/payloads/{name}/revisions", tag = "registry",
    params(("name" = String, Path, description = "A registered name")),
    responses(
        (status = 200, description = "The revisions, and whether the name is retired", body = Revisions),
        NotFound,
        Conflict,
        Unavailable,
    ))]
pub async fn payload_revisions(
    State(state): State<AppState>,
    Path(name): Path<String>,
) -> Response {
    revisions(&state, Kind::Payload, &name).await
}

async fn retire(state: &AppState, kind: Kind, name: &str) -> Response {
    let run = async {
        if register::retire(&services(state)?.store, kind, name).await? {
            Ok(StatusCode::NO_CONTENT.into_response())
        } else {
            Ok::<_, Problem>(not_found(<&str>::from(kind), name, None))
        }
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// Retire a registered platform: its name no longer resolves, its revisions stay readable.
#[utoipa::path(delete, path = "/v1/platforms/{name}", tag = "registry",
    params(("name" = String, Path, description = "A registered name")),
    responses(
        (status = 204, description = "Retired"),
        Unauthorized,
        Forbidden,
        NotFound,
        Conflict,
        Unavailable,
    ))]
pub async fn delete_platform(State(state): State<AppState>, Path(name): Path<String>) -> Response {
    retire(&state, Kind::Platform, &name).await
}

/// Retire a registered payload.
#[utoipa::path(delete, path = "/v1/payloads/{name}", tag = "registry",
    params(("name" = String, Path, description = "A registered name")),
    responses(
        (status = 204, description = "Retired"),
        Unauthorized,
        Forbidden,
        NotFound,
        Conflict,
        Unavailable,
    ))]
pub async fn delete_payload(State(state): State<AppState>, Path(name): Path<String>) -> Response {
    retire(&state, Kind::Payload, &name).await
}

/// One line of `GET /v1/payloads`.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PayloadLine {
    pub name: String,
    pub revision: i64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
}

/// The built-in platforms (revision 0) and the registered ones (latest revision).
#[utoipa::path(get, path = "/v1/platforms", tag = "platforms",
    responses(
        (status = 200, description = "Every platform with its key figures", body = [PlatformSummary]),
        Unavailable,
    ))]
pub async fn list_platforms(State(state): State<AppState>) -> Response {
    let mut out: Vec<PlatformSummary> = presets::all().iter().map(PlatformSummary::of).collect();
    if let Some(services) = state.services().cloned() {
        let listed = tokio::task::spawn_blocking(
            move || -> crate::ground::error::Result<Vec<PlatformSummary>> {
                let names = tokio::runtime::Handle::current()
                    .block_on(services.store.names(Kind::Platform))?;
                let mut v = Vec::new();
                for (name, rev) in names {
                    if let Some((p, _)) = services.platform(&name, Some(rev))? {
                        v.push(PlatformSummary::of(&p));
                    }
                }
                Ok(v)
            },
        )
        .await;
        match listed {
            Ok(Ok(v)) => out.extend(v),
            Ok(Err(e)) => return e.into_response(),
            Err(_) => {
                return Problem::from(Error::Storage("the listing failed".into())).into_response();
            }
        }
    }
    Json(out).into_response()
}

/// The built-in payloads (revision 0) and the registered ones (latest revision).
#[utoipa::path(get, path = "/v1/payloads", tag = "registry",
    responses(
        (status = 200, description = "Every payload with its revision and mass", body = [PayloadLine]),
        Unavailable,
    ))]
pub async fn list_payloads(State(state): State<AppState>) -> Response {
    let mut out: Vec<PayloadLine> = payloads::NAMES
        .iter()
        .filter_map(|n| {
            payloads::get(n).map(|p| PayloadLine {
                name: n.to_string(),
                revision: 0,
                mass_kg: p.body.mass_kg,
            })
        })
        .collect();
    if let Some(services) = state.services() {
        match services.store.names(Kind::Payload).await {
            Ok(names) => {
                for (name, revision) in names {
                    if let Ok(Some(row)) = services
                        .store
                        .get(Kind::Payload, &name, Some(revision))
                        .await
                        && let Ok(b) = serde_json::from_str::<BodyDescription>(&row.description)
                    {
                        out.push(PayloadLine {
                            name,
                            revision,
                            mass_kg: b.mass_kg,
                        });
                    }
                }
            }
            Err(e) => return e.into_response(),
        }
    }
    Json(out).into_response()
}
