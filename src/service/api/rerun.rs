//! `POST /v1/screenings/{id}/rerun`: a screening run again in one call, after a platform or
//! payload revision. Every file's stored request (with the platform or payload the body
//! names instead of its own) is validated again, and checked again unless its basis (the
//! build and the revisions it resolves to) is the one its last check ran on: then the new
//! screening's file takes that result, so a rerun checks only what the revision touched.

use axum::body::Body;
use axum::extract::{Extension, Path, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};

use super::jobs::services;
use super::screenings::{ScreeningStatus, accept_made, no_screening, refused};
use super::{AppState, Arrival};
use crate::ground::error::Error;
use crate::service::problem::Problem;
use crate::service::problem::responses::*;
use crate::service::requests::{self, CallContext, Revise};
use crate::service::store::{FileWork, JobState, NewScreeningFile, RerunSource};

/// Run screening `id` again: a new screening of the same files, each checked on what its
/// request names now (a name: its latest revision) or on what the body names instead.
#[utoipa::path(post, path = "/v1/screenings/{id}/rerun", tag = "screenings",
    params(("id" = String, Path, description = "The screening to run again")),
    request_body(content = Option<Revise>, content_type = "application/json",
        description = "What to change in every file's request (nothing when the body is empty)"),
    responses(
        (status = 202, description = "Accepted: a new screening of the same files, in the \
            same order (`rerun_of` names the old one); a file whose basis did not change is \
            done from the start with the result it had (`reused_from`)",
            body = ScreeningStatus,
            headers(("location" = String, description = "/v1/screenings/{id}"))),
        Malformed,
        Unauthorized,
        Forbidden,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        TooManyJobs,
        Unavailable,
    ))]
pub async fn rerun(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    Path(id): Path<String>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let (bytes, room) = match state.read_body(arrival.0, &headers, body).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    let run = async {
        let services = services(&state)?;
        let revise = revise_of(&headers, &bytes)?;
        let (old, sources) = services
            .store
            .rerun_basis(&id)
            .await?
            .ok_or_else(|| no_screening(&id))?;
        let make =
            move |limits: &CallContext, record_all| files(sources, &revise, limits, record_all);
        accept_made(&state, arrival.0, room, Some(old.id), make).await
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// The body: empty or `null` (change nothing), or a JSON `Revise`.
fn revise_of(headers: &HeaderMap, bytes: &[u8]) -> Result<Revise, Problem> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Ok(Revise::default());
    }
    let media = super::body::media_type(headers);
    if media != "application/json" {
        return Err(super::body::unsupported(&media, "application/json"));
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let revise: Option<Revise> = serde_path_to_error::deserialize(&mut de)
        .map_err(|e| Error::malformed(e.path().to_string(), e.inner().to_string()))?;
    Ok(revise.unwrap_or_default())
}

/// Every file of the rerun; a replacement platform or payload must resolve (a mistake
/// there is the request's, not every file's).
fn files(
    old: Vec<RerunSource>,
    revise: &Revise,
    limits: &CallContext,
    record_all: bool,
) -> Result<Vec<NewScreeningFile>, Problem> {
    if let Some(p) = &revise.platform {
        p.resolve(&limits.catalog)?;
    }
    if let Some(Some(p)) = &revise.payload {
        p.resolve(&limits.catalog)?;
    }
    Ok(old
        .into_iter()
        .map(|f| again(f, revise, limits, record_all))
        .collect::<Result<_, Error>>()?)
}

/// One file again: refused as it was when it was sent unread, its old result when its
/// request and basis are unchanged, or else a check (or a refusal, validated as when sent).
fn again(
    f: RerunSource,
    revise: &Revise,
    limits: &CallContext,
    record_all: bool,
) -> Result<NewScreeningFile, Error> {
    if f.request.is_empty() {
        let work = FileWork::Refused {
            request: String::new(),
            problem: f.problem.unwrap_or_default(),
            row: f.outcome.unwrap_or_default(),
        };
        return Ok(NewScreeningFile {
            name: f.name,
            work,
            record: false,
        });
    }
    let request = match requests::revised(&f.request, revise) {
        Ok(r) => r,
        Err(e) => return refused(f.name, f.request, e),
    };
    let checked =
        requests::stored_request(&request, limits).and_then(|req| requests::validate(&req, limits));
    let basis = match checked {
        Ok(sources) => requests::basis(&sources),
        Err(e) => return refused(f.name, request, e),
    };
    let unchanged = f.state == JobState::Done && f.basis.as_deref() == Some(basis.as_str());
    let (work, record) = if unchanged {
        let from = f.job_id;
        (FileWork::Reused { from, request }, false)
    } else {
        (FileWork::Check(request), f.record || record_all)
    };
    Ok(NewScreeningFile {
        name: f.name,
        work,
        record,
    })
}

#[cfg(test)]
mod tests {
    use super::super::screenings::tests::{check, limits_down};
    use super::*;

    fn source(request: serde_json::Value) -> RerunSource {
        RerunSource {
            job_id: "j".into(),
            name: "f".into(),
            state: JobState::Done,
            request: request.to_string(),
            record: false,
            basis: None,
            problem: None,
            outcome: None,
        }
    }

    /// A rerun whose files name a registered platform that cannot be read now is refused as
    /// a whole (503), not accepted with every file refused for the service's fault.
    #[test]
    fn a_storage_fault_refuses_the_rerun_not_its_files() {
        let (revise, limits) = (Revise::default(), limits_down());
        let preset = files(vec![source(check("hexapod-6x3"))], &revise, &limits, false);
        assert!(matches!(preset.unwrap()[0].work, FileWork::Check(_)));
        let named = files(vec![source(check("rig"))], &revise, &limits, false).unwrap_err();
        assert_eq!(named.status, 503, "{named:?}");
    }
}
