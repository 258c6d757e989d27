//! Screenings over HTTP: `POST /v1/screenings` takes a multipart form of many trajectory
//! files with a shared platform, payload and options (or a JSON list of checks), and
//! queues one check job per file on the one job queue, so every replica on the database
//! takes its share. `GET /v1/screenings/{id}` gives the counts and each file's state, and
//! once every file is final the summary as CSV or JUnit XML (`Accept`); `/events` streams
//! the counts; `DELETE` cancels what has not finished.

use std::convert::Infallible;
use std::sync::Arc;

use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::jobs::{services, too_many_jobs};
use super::{AppState, Arrival};
use crate::ground::error::{Error, FieldError};
use crate::service::problem::Problem;
use crate::service::problem::responses::*;
use crate::service::requests::{
    self, CallContext, CheckRequest, FileJob, FileSource, RecordedCheck,
};
use crate::service::screening::{self, Outcome, Summary};
use crate::service::store::{FileWork, JobState, NewScreeningFile, Screening, ScreeningFile};
use crate::service::store_services::StoreServices;

/// Most files in one screening.
pub const MAX_FILES: usize = 10_000;

/// Where a screening is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ScreeningState {
    /// Some files are queued or running.
    Running,
    /// Every file is final: checked (pass or fail) or refused.
    Done,
    /// Every file is final and some were cancelled.
    Cancelled,
}

/// Files per state.
#[derive(Debug, Clone, Copy, Default, Serialize, ToSchema)]
pub struct FileCounts {
    pub files: usize,
    pub queued: usize,
    pub running: usize,
    /// Checked: every limit holds.
    pub pass: usize,
    /// Checked: a limit is broken.
    pub fail: usize,
    /// Not checked: refused, or the check could not finish.
    pub error: usize,
    pub cancelled: usize,
}

/// One file of a screening.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FileState {
    pub name: String,
    /// Its check job (`GET /v1/checks/{job}`: the whole report).
    pub job: String,
    pub state: JobState,
    /// The replica that runs it, or ran it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replica: Option<String>,
    /// Its summary row, once final.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub row: Option<Outcome>,
    /// In a rerun, the job whose result it took: its request and basis (the build and the
    /// revisions it resolves to) were that job's, so it was not checked again.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reused_from: Option<String>,
}

/// A screening's state, as `GET /v1/screenings/{id}` gives it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ScreeningStatus {
    pub id: String,
    pub created_at: String,
    /// The screening this one runs again (`POST /v1/screenings/{id}/rerun`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rerun_of: Option<String>,
    pub state: ScreeningState,
    pub counts: FileCounts,
    /// Files final, and the running ones' share done, of all the files: 0 to 1, never
    /// going back.
    pub progress: f64,
    /// Every file in the order sent (left out of the server-sent events).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<FileState>,
    /// Where the whole state is: `/v1/screenings/{id}`.
    pub link: String,
}

impl ScreeningStatus {
    fn of(s: &Screening, files: &[ScreeningFile], with_files: bool) -> Self {
        let mut counts = FileCounts {
            files: files.len(),
            ..FileCounts::default()
        };
        let mut progress = 0.0;
        for f in files {
            match f.state {
                JobState::Queued => counts.queued += 1,
                JobState::Running => {
                    counts.running += 1;
                    progress += f.progress.min(0.99);
                }
                JobState::Cancelled => counts.cancelled += 1,
                JobState::Done | JobState::Failed => match row_of(f).status {
                    screening::Status::Pass => counts.pass += 1,
                    screening::Status::Fail => counts.fail += 1,
                    screening::Status::Error => counts.error += 1,
                },
            }
            if f.state.is_final() {
                progress += 1.0;
            }
        }
        let open = counts.queued + counts.running;
        ScreeningStatus {
            id: s.id.clone(),
            created_at: s.created_at.clone(),
            rerun_of: s.rerun_of.clone(),
            state: match (open, counts.cancelled) {
                (0, 0) => ScreeningState::Done,
                (0, _) => ScreeningState::Cancelled,
                _ => ScreeningState::Running,
            },
            counts,
            progress: if files.is_empty() {
                1.0
            } else {
                progress / files.len() as f64
            },
            files: if with_files {
                files.iter().map(file_state).collect()
            } else {
                Vec::new()
            },
            link: link(&s.id),
        }
    }
}

fn link(id: &str) -> String {
    format!("/v1/screenings/{id}")
}

fn file_state(f: &ScreeningFile) -> FileState {
    FileState {
        name: f.name.clone(),
        job: f.job_id.clone(),
        state: f.state,
        replica: f.claimed_by.clone(),
        row: f.state.is_final().then(|| row_of(f)),
        reused_from: f.reused_from.clone(),
    }
}

/// A final file's summary row: the one its job wrote, or one that says why there is none.
fn row_of(f: &ScreeningFile) -> Outcome {
    let stored = f
        .outcome
        .as_deref()
        .and_then(|o| serde_json::from_str::<Outcome>(o).ok());
    let mut row = stored.unwrap_or_else(|| {
        let why = match f.state {
            JobState::Cancelled => "cancelled before its check finished",
            _ => "the check stopped without a result (see its job)",
        };
        Outcome::not_checked(f.name.clone(), why.into(), 0.0)
    });
    row.link = Some(format!("/v1/checks/{}", f.job_id));
    row
}

/// A screening as JSON: a check per item, each a `POST /v1/check` body (its `label` names
/// it; without one it is `checks[i]`).
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"checks": [
    {"platform": "hexapod-6x3", "label": "heave 0.1 m",
     "trajectory": {"analytic": {"duration_s": 10, "sample_rate_hz": 100,
        "soft_start": {"duration_s": 2},
        "heave": {"sinusoids": [{"amplitude": 0.1, "frequency_hz": 0.5}]}}}},
    {"platform": "flight-simulator", "label": "pitch 5 deg",
     "trajectory": {"analytic": {"duration_s": 10, "sample_rate_hz": 100,
        "soft_start": {"duration_s": 2},
        "pitch": {"sinusoids": [{"amplitude": 5.0, "frequency_hz": 0.3}]}}}}
]}))]
pub struct ScreeningRequest {
    #[schema(value_type = Vec<ScreeningItem>)]
    pub checks: Vec<serde_json::Value>,
}

/// One item of a JSON screening: a check, or a recorded check again.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[allow(dead_code)]
pub enum ScreeningItem {
    Check(Box<CheckRequest>),
    Recorded(RecordedCheck),
}

/// The files a screening was sent as.
enum Sent {
    Form(super::form::Form),
    Json(axum::body::Bytes),
}

/// Accept a screening: one check job per file, all committed before the 202.
#[utoipa::path(post, path = "/v1/screenings", tag = "screenings",
    request_body(content(
        (String = "multipart/form-data"),
        (ScreeningRequest = "application/json"))),
    responses(
        (status = 202, description = "Accepted: every file queued as a job (or, when it \
            cannot be checked, refused in its row); watch it at the Location",
            body = ScreeningStatus,
            headers(("location" = String, description = "/v1/screenings/{id}"))),
        Malformed,
        Unauthorized,
        Forbidden,
        TooLarge,
        Unsupported,
        Invalid,
        TooManyJobs,
        Unavailable,
    ))]
pub async fn submit(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let (bytes, room) = match state.read_body(arrival.0, &headers, body).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    let run = async {
        services(&state)?;
        let sent = match super::body::media_type(&headers).as_str() {
            "multipart/form-data" => Sent::Form(super::form::read(&headers, bytes).await?),
            "application/json" => Sent::Json(bytes),
            other => {
                return Err(super::body::unsupported(
                    other,
                    "multipart/form-data or application/json",
                ));
            }
        };
        let make = move |limits: &CallContext, record_all| prepare(sent, limits, record_all);
        accept_made(&state, arrival.0, room, None, make).await
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// The files of a screening made on a CPU worker by `make` (with the server's `record_all`;
/// each read and validated as its check would be), committed (a rerun of `rerun_of`), and
/// answered 202 with its state.
pub(super) async fn accept_made<F>(
    state: &AppState,
    arrival: std::time::Instant,
    room: tokio::sync::OwnedSemaphorePermit,
    rerun_of: Option<String>,
    make: F,
) -> Result<Response, Problem>
where
    F: FnOnce(&CallContext, bool) -> Result<Vec<NewScreeningFile>, Problem> + Send + 'static,
{
    let services = services(state)?;
    let record_all = state.record_all;
    let files = state
        .compute(arrival, move |limits| {
            let _room = room;
            make(&limits, record_all)
        })
        .await?;
    accept_files(&services, state.jobs.max_open, files, rerun_of).await
}

/// Commit a screening of `files` (a rerun of `rerun_of`) and answer 202 with its state.
async fn accept_files(
    services: &StoreServices,
    max_open: usize,
    files: Vec<NewScreeningFile>,
    rerun_of: Option<String>,
) -> Result<Response, Problem> {
    let caller = super::auth::caller();
    let Some(sc) = services
        .store
        .enqueue_screening(caller, files, max_open, rerun_of)
        .await?
    else {
        return Ok(too_many_jobs(max_open));
    };
    metrics::counter!("hexguard_screenings_submitted_total").increment(1);
    tracing::info!(screening = %sc.id, files = sc.files, rerun_of = sc.rerun_of.as_deref().unwrap_or("-"), "screening accepted");
    let listed = services.store.screening_files(&sc.id).await?;
    let body = Json(ScreeningStatus::of(&sc, &listed, true));
    let mut r = (StatusCode::ACCEPTED, body).into_response();
    if let Ok(v) = HeaderValue::from_str(&link(&sc.id)) {
        r.headers_mut().insert(header::LOCATION, v);
    }
    Ok(r)
}

/// Each file's job, or its refusal; the shared platform and payload must resolve (a
/// mistake there is the request's, not fifty files').
fn prepare(
    sent: Sent,
    limits: &CallContext,
    record_all: bool,
) -> Result<Vec<NewScreeningFile>, Problem> {
    let files = match sent {
        Sent::Form(form) => form_files(form, limits, record_all)?,
        Sent::Json(bytes) => json_files(&bytes, limits, record_all)?,
    };
    if files.is_empty() {
        return Err(Error::invalid("trajectory", "the screening has no file").into());
    }
    if files.len() > MAX_FILES {
        return Err(Error::invalid(
            "trajectory",
            format!(
                "{} files; a screening holds at most {MAX_FILES}",
                files.len()
            ),
        )
        .into());
    }
    Ok(files)
}

fn form_files(
    form: super::form::Form,
    limits: &CallContext,
    record_all: bool,
) -> Result<Vec<NewScreeningFile>, Problem> {
    let (shared, parts) = form.sources()?;
    shared.platform.resolve(&limits.catalog)?;
    if let Some(p) = &shared.payload {
        p.resolve(&limits.catalog)?;
    }
    let files = parts
        .into_iter()
        .enumerate()
        .map(|(i, (file_name, bytes))| {
            let name = file_name
                .clone()
                .unwrap_or_else(|| format!("trajectory[{i}]"));
            let mut source = FileSource {
                file_name,
                ..shared.clone()
            };
            source.options.label = source.options.label.or_else(|| Some(name.clone()));
            let job = match FileJob::new(source, &bytes) {
                Ok(job) => job,
                Err(e) => return refused(name, String::new(), e),
            };
            let checked = job
                .source
                .check(job.content.as_bytes(), limits)
                .and_then(|req| requests::validate(&req, limits).map(|_| req.record));
            file(name, job.stored(), checked, record_all)
        });
    Ok(files.collect::<Result<_, Error>>()?)
}

fn json_files(
    bytes: &[u8],
    limits: &CallContext,
    record_all: bool,
) -> Result<Vec<NewScreeningFile>, Problem> {
    let sent: ScreeningRequest = serde_json::from_slice(bytes)
        .map_err(|e| Problem::bad_request("", format!("not a screening: {e}")))?;
    let files = sent.checks.into_iter().enumerate();
    Ok(files
        .map(|(i, v)| json_file(i, v, limits, record_all))
        .collect::<Result<_, Error>>()?)
}

/// The `i`th item: a check body (named by its label), or a record's check again (named by
/// the record's label or file name).
fn json_file(
    i: usize,
    v: serde_json::Value,
    limits: &CallContext,
    record_all: bool,
) -> Result<NewScreeningFile, Error> {
    let at = format!("checks[{i}]");
    let path_error = |e: serde_path_to_error::Error<serde_json::Error>| {
        Error::invalid(format!("{at}.{}", e.path()), e.inner().to_string())
    };
    if v.get("from_record").is_some() {
        let found = serde_path_to_error::deserialize::<_, RecordedCheck>(&v)
            .map_err(path_error)
            .and_then(|r| r.request(&limits.catalog).map_err(|e| e.within(&at)));
        let (name, request) = match found {
            Ok((name, request)) => (name.unwrap_or_else(|| at.clone()), request),
            Err(e) => return refused(at, String::new(), e),
        };
        let checked = requests::stored_request(&request, limits)
            .and_then(|req| requests::validate(&req, limits).map(|_| req.record))
            .map_err(|e| e.within(&at));
        return file(name, request, checked, record_all);
    }
    let label = v.get("label").and_then(|l| l.as_str()).map(str::to_string);
    let name = label.unwrap_or_else(|| at.clone());
    let checked = serde_path_to_error::deserialize::<_, CheckRequest>(&v)
        .map_err(path_error)
        .and_then(|req| {
            requests::validate(&req, limits).map_err(|e| e.within(&at))?;
            Ok(req.record)
        });
    file(name, v.to_string(), checked, record_all)
}

/// A file's job (its stored request), or its refusal with the row that says why (and its
/// request, when it could be read: a rerun tries it again).
fn file(
    name: String,
    request: String,
    checked: Result<bool, Error>,
    record_all: bool,
) -> Result<NewScreeningFile, Error> {
    match checked {
        Ok(record) => Ok(NewScreeningFile {
            name,
            work: FileWork::Check(request),
            record: record || record_all,
        }),
        Err(e) => refused(name, request, e),
    }
}

/// A file that cannot be checked for a reason of the caller's: its job failed from the
/// start, with its row. Any other error is the call's.
pub(super) fn refused(name: String, request: String, e: Error) -> Result<NewScreeningFile, Error> {
    // A fault of the service's (the registry or a record could not be read) is not the
    // file's: the whole screening is refused, not acknowledged with a file it never tried.
    if !e.is_callers() {
        return Err(e);
    }
    let row = serde_json::to_string(&Outcome::failed(name.clone(), &e, 0.0)).unwrap_or_default();
    let problem = serde_json::to_string(&Problem::from(e)).unwrap_or_default();
    Ok(NewScreeningFile {
        name,
        work: FileWork::Refused {
            request,
            problem,
            row,
        },
        record: false,
    })
}

/// The media types of a finished screening's summary beside its JSON state.
const JUNIT: &str = "application/junit+xml";

/// A screening's counts and every file's state; with `Accept: text/csv` or
/// `application/junit+xml` (or `application/xml`) its summary, once every file is final.
#[utoipa::path(get, path = "/v1/screenings/{id}", tag = "screenings",
    params(("id" = String, Path, description = "A screening's id")),
    responses(
        (status = 200, description = "The screening's state, or its summary",
            content((ScreeningStatus = "application/json"), (String = "text/csv"),
                (String = "application/junit+xml"))),
        Unauthorized,
        Forbidden,
        NotFound,
        Conflict,
        Unavailable,
    ))]
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Response {
    let run = async {
        let s = services(&state)?;
        let (sc, files) = find(&s, &id).await?;
        let status = ScreeningStatus::of(&sc, &files, true);
        let csv = super::body::prefers(&headers, "text/csv");
        let junit = super::body::prefers(&headers, JUNIT)
            || super::body::prefers(&headers, "application/xml");
        if !(csv || junit) {
            return Ok(Json(status).into_response());
        }
        if status.state == ScreeningState::Running {
            return Err(Problem::from(Error::Conflict(FieldError::new(
                "id",
                format!(
                    "the screening is running: {} of {} files are final; its summary comes \
                     when all are",
                    status.counts.files - status.counts.queued - status.counts.running,
                    status.counts.files
                ),
            ))));
        }
        let summary = summary(&sc, &files);
        let (media, text) = if csv {
            ("text/csv", screening::export::csv(&summary)?)
        } else {
            (
                JUNIT,
                screening::junit::render(&summary, &format!("screening {}", sc.id)),
            )
        };
        let mut r = text.into_response();
        r.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_str(&format!("{media}; charset=utf-8")).expect("a valid media type"),
        );
        Ok::<_, Problem>(r)
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

pub(super) async fn find(
    s: &StoreServices,
    id: &str,
) -> Result<(Screening, Vec<ScreeningFile>), Problem> {
    let sc = screening_of(s, id).await?;
    let files = s.store.screening_files(id).await?;
    Ok((sc, files))
}

/// Screening `id`, or a 404 that names it.
pub(super) async fn screening_of(s: &StoreServices, id: &str) -> Result<Screening, Problem> {
    s.store.screening(id).await?.ok_or_else(|| no_screening(id))
}

/// The 404 for a screening id that names none.
pub(super) fn no_screening(id: &str) -> Problem {
    Problem::from(Error::NotFound(FieldError::new(
        "id",
        format!("no screening '{}'", crate::ground::error::truncate(id, 64)),
    )))
}

/// The rows of a final screening; its time from acceptance to now, the replicas that ran it
/// as its workers.
fn summary(sc: &Screening, files: &[ScreeningFile]) -> Summary {
    let mut replicas: Vec<&str> = files
        .iter()
        .filter_map(|f| f.claimed_by.as_deref())
        .collect();
    replicas.sort_unstable();
    replicas.dedup();
    let rows = files.iter().map(row_of).collect();
    let wall_s = super::jobs::elapsed_since(&sc.created_at);
    Summary::of(rows, wall_s, replicas.len().max(1))
}

/// Cancel every file of a screening that has not finished.
#[utoipa::path(delete, path = "/v1/screenings/{id}", tag = "screenings",
    params(("id" = String, Path, description = "A screening's id")),
    responses(
        (status = 200, description = "Cancelled (what had finished stays)", body = ScreeningStatus),
        Unauthorized,
        Forbidden,
        NotFound,
        Unavailable,
    ))]
pub async fn cancel(State(state): State<AppState>, Path(id): Path<String>) -> Response {
    let run = async {
        let s = services(&state)?;
        screening_of(&s, &id).await?;
        let n = s.store.cancel_screening(&id).await?;
        tracing::info!(screening = %id, cancelled = n, "screening cancelled");
        let (sc, files) = find(&s, &id).await?;
        Ok::<_, Problem>(Json(ScreeningStatus::of(&sc, &files, true)).into_response())
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// One server-sent event of a screening (the schema of each event of the stream).
#[derive(Debug, Clone, Serialize, ToSchema)]
#[allow(dead_code)]
pub struct ScreeningEvent {
    /// `progress`, then one of `done`, `cancelled`.
    pub event: String,
    /// The screening's `ScreeningStatus` as JSON text, without the files: `link` names
    /// where they are.
    pub data: String,
}

/// A screening's progress as server-sent events: `progress` every half second while files
/// are open, then one `done` or `cancelled`; each its `ScreeningStatus` without the files
/// (at its `link`).
#[utoipa::path(get, path = "/v1/screenings/{id}/events", tag = "screenings",
    params(("id" = String, Path, description = "A screening's id")),
    responses(
        (status = 200, description = "Server-sent events, each a ScreeningStatus as JSON without the files", content_type = "text/event-stream", body = ScreeningEvent),
        NotFound,
        Unavailable,
    ))]
pub async fn events(State(state): State<AppState>, Path(id): Path<String>) -> Response {
    let found = async {
        let s = services(&state)?;
        screening_of(&s, &id).await?;
        Ok::<_, Problem>(s)
    };
    let s = match found.await {
        Ok(s) => s,
        Err(p) => return p.into_response(),
    };
    Sse::new(stream(s, id))
        .keep_alive(KeepAlive::default())
        .into_response()
}

/// The events of one screening, polled from the database (any replica can serve them);
/// the progress sent never goes back, though a file taken back from a stopped replica
/// starts again.
fn stream(
    s: Arc<StoreServices>,
    id: String,
) -> impl futures_util::Stream<Item = Result<Event, Infallible>> {
    super::jobs::polled((s, id, 0.0_f64), |(s, id, shown)| async move {
        let (sc, files) = find(&s, &id).await.ok()?;
        let mut status = ScreeningStatus::of(&sc, &files, false);
        status.progress = status.progress.max(shown);
        let name = match status.state {
            ScreeningState::Running => "progress",
            ScreeningState::Done => "done",
            ScreeningState::Cancelled => "cancelled",
        };
        let last = status.state != ScreeningState::Running;
        let event = super::jobs::named_event(name, &status);
        Some((event, last, (s, id, status.progress)))
    })
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::description::BodyDescription;
    use crate::model::Platform;
    use crate::service::requests::{Catalog, Services, Source};
    use crate::service::store::{Record, RecordSummary, Recorded};
    use serde_json::json;

    /// A registry and record store whose database cannot be reached.
    #[derive(Debug)]
    struct Down;

    fn down() -> Error {
        Error::Storage("the database server cannot be reached; nothing was stored".into())
    }

    type Found<T> = crate::ground::error::Result<Option<(T, Source)>>;

    impl Services for Down {
        fn platform(&self, _: &str, _: Option<i64>) -> Found<Arc<Platform>> {
            Err(down())
        }
        fn payload(&self, _: &str, _: Option<i64>) -> Found<BodyDescription> {
            Err(down())
        }
        fn record(&self, _: Record) -> crate::ground::error::Result<RecordSummary> {
            Err(down())
        }
        fn recorded(&self, _: &str) -> crate::ground::error::Result<Option<Recorded>> {
            Err(down())
        }
    }

    /// A call whose registry and records are `Down`.
    pub(in crate::service::api) fn limits_down() -> CallContext {
        CallContext {
            catalog: Catalog {
                services: Some(Arc::new(Down)),
                requester: None,
            },
            ..CallContext::default()
        }
    }

    fn screen(items: &[serde_json::Value]) -> Result<Vec<NewScreeningFile>, Problem> {
        let body = serde_json::to_vec(&json!({ "checks": items })).unwrap();
        json_files(&body, &limits_down(), false)
    }

    /// A one-second heave check on `platform`.
    pub(in crate::service::api) fn check(platform: &str) -> serde_json::Value {
        json!({"platform": platform, "trajectory": {"continues_motion": true, "analytic": {
            "duration_s": 1, "sample_rate_hz": 100,
            "heave": {"sinusoids": [{"amplitude": 0.01, "omega_rad_s": 1.0}]}}}})
    }

    /// A file the caller got wrong is that file's refusal; a file whose registered platform
    /// or record cannot be read refuses the whole screening (503, nothing stored), never a
    /// file acknowledged as refused for a fault of the service's.
    #[test]
    fn a_storage_fault_refuses_the_screening_not_one_file() {
        let mistaken = json!({"platform": "hexapod-6x3", "trajectory": 5});
        let files = screen(&[check("hexapod-6x3"), mistaken]).expect("the caller's mistake");
        assert!(matches!(files[0].work, FileWork::Check(_)));
        assert!(matches!(files[1].work, FileWork::Refused { .. }));
        for unreadable in [check("rig"), json!({"from_record": "r1"})] {
            let p = screen(&[check("hexapod-6x3"), unreadable.clone()]).unwrap_err();
            assert_eq!(p.status, 503, "{unreadable}: {p:?}");
            assert!(p.type_uri.ends_with("storage-unavailable"), "{p:?}");
        }
    }
}
