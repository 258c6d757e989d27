//! Check jobs and screening records over HTTP: `POST /v1/checks` (202 and a Location),
//! `GET /v1/checks/{id}` (a job's state and progress, or a record), `DELETE` (cancel),
//! `GET /v1/checks/{id}/events` (server-sent progress) and `GET /v1/checks` (the records).
//! The runner that claims and runs the jobs is `service::job_runner`.

use std::convert::Infallible;
use std::sync::Arc;
use std::time::{Duration, SystemTime};

use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, Uri, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use super::{AppState, Arrival, ServiceConfig};
use crate::ground::error::{Error, FieldError};
use crate::service::job_runner::{self, JobConfig};
use crate::service::problem::Problem;
use crate::service::problem::responses::*;
use crate::service::requests::{self, CheckRequest, FileCheckOptions};
use crate::service::store::{Job, JobState, NewJob, Record, RecordFilter, RecordSummary};

/// The jobs' configuration from the service's.
pub(crate) fn job_config(config: &ServiceConfig, cpu_workers: usize) -> JobConfig {
    JobConfig {
        timeout: config.job_timeout,
        max_open: config.max_jobs,
        parallel: (cpu_workers / 2).max(1),
        replica: job_runner::replica_name(config.replica.as_deref()),
        lease: config.job_lease,
    }
}

/// Start the runner of this service's jobs on its CPU pool and database.
pub fn spawn_runner(state: AppState) -> tokio::task::JoinHandle<()> {
    let Some(services) = state.services().cloned() else {
        return tokio::spawn(async {});
    };
    job_runner::spawn(job_runner::Runner {
        services,
        cpu: state.cpu().clone(),
        config: state.jobs.clone(),
        limits: state.limits().clone(),
    })
}

/// Progress of a running job.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct JobProgress {
    /// Work done, 0 to 1: it never goes back (when the advice adds checks it waits until
    /// the work done passes it again) and reaches 1 when the job is done.
    pub fraction: f64,
    /// Units done and known so far (samples checked, and the advice's and tip-over's
    /// work); absent until the job has a CPU worker and its work is known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub done: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total: Option<i64>,
    /// Since it started running (s).
    pub elapsed_s: f64,
}

/// A job's state, as `GET /v1/checks/{id}` gives it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct JobStatus {
    pub id: String,
    pub state: JobState,
    pub created_at: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub started_at: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<String>,
    /// Runs so far (more than one after a replica stopped under it).
    pub attempts: i64,
    /// The replica running it, or that finished it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replica: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub progress: Option<JobProgress>,
    /// The report, when done.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub report: Option<serde_json::Value>,
    /// The problem, when failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub problem: Option<serde_json::Value>,
    /// Where the whole state is, report and problem included: in the server-sent events,
    /// which leave those out.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
}

pub(super) fn elapsed_since(rfc3339: &str) -> f64 {
    humantime::parse_rfc3339_weak(rfc3339)
        .ok()
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .map_or(0.0, |d| d.as_secs_f64())
}

impl JobStatus {
    fn of(j: &Job) -> Self {
        let parse = |t: &Option<String>| t.as_deref().and_then(|t| serde_json::from_str(t).ok());
        JobStatus {
            report: parse(&j.result),
            problem: parse(&j.problem),
            ..JobStatus::without_results(j)
        }
    }

    /// The state without the report and the problem.
    fn without_results(j: &Job) -> Self {
        let known = j.total_units > 0;
        let progress = (j.state == JobState::Running).then(|| JobProgress {
            fraction: j.progress.clamp(0.0, 1.0),
            done: known.then_some(j.done_units),
            total: known.then_some(j.total_units),
            elapsed_s: j.started_at.as_deref().map_or(0.0, elapsed_since),
        });
        JobStatus {
            id: j.id.clone(),
            state: j.state,
            created_at: j.created_at.clone(),
            started_at: j.started_at.clone(),
            finished_at: j.finished_at.clone(),
            attempts: j.attempts,
            replica: j.claimed_by.clone(),
            progress,
            report: None,
            problem: None,
            link: None,
        }
    }

    /// The state as a server-sent event carries it: the report and the problem (a report
    /// may be hundreds of kB) left at the link.
    fn event_of(j: &Job) -> Self {
        JobStatus {
            link: Some(format!("/v1/checks/{}", j.id)),
            ..JobStatus::without_results(j)
        }
    }
}

pub(super) fn services(
    state: &AppState,
) -> Result<Arc<crate::service::store_services::StoreServices>, Problem> {
    state
        .services()
        .cloned()
        .ok_or_else(|| Error::Storage("this service runs without a database".into()).into())
}

fn location(id: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("/v1/checks/{id}"))
        .unwrap_or(HeaderValue::from_static("/v1/checks"))
}

/// Accept a check as a job: the same body as `POST /v1/check` (JSON, a trajectory file with
/// its query, or a multipart form).
#[utoipa::path(post, path = "/v1/checks", tag = "jobs",
    params(FileCheckOptions),
    request_body(content(
        (CheckRequest = "application/json"),
        (String = "text/csv"),
        (String = "multipart/form-data"))),
    responses(
        (status = 202, description = "Accepted: watch it at the Location", body = JobStatus,
            headers(("location" = String, description = "/v1/checks/{id}"))),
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
    uri: Uri,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let (bytes, room) = match state.read_body(arrival.0, &headers, body).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    let run = async {
        let services = services(&state)?;
        let form = match super::body::media_type(&headers).as_str() {
            "multipart/form-data" => Some(super::form::read(&headers, bytes.clone()).await?),
            _ => None,
        };
        // Read and validated as a synchronous check would be (platform resolved, sizes,
        // options, the file parsed), on a CPU worker, before anything is stored.
        let (text, record) = state
            .compute(arrival.0, move |limits| {
                let _room = room;
                let (req, text) = job_request(&limits, &uri, &headers, bytes, form)?;
                requests::validate(&req, &limits)?;
                Ok((text, req.record))
            })
            .await?;
        let job = NewJob {
            request: text,
            record: record || state.record_all,
            requester: super::auth::caller(),
        };
        let Some(job) = services.store.enqueue(job, state.jobs.max_open).await? else {
            return Ok(too_many_jobs(state.jobs.max_open));
        };
        metrics::counter!("hexguard_jobs_submitted_total").increment(1);
        tracing::info!(job = %job.id, record = job.record, "job accepted");
        let mut r = (StatusCode::ACCEPTED, Json(JobStatus::of(&job))).into_response();
        r.headers_mut().insert(header::LOCATION, location(&job.id));
        Ok::<_, Problem>(r)
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// A job's check request and the text the job stores: a JSON check's body as it came, or
/// the file with what it is checked on (`FileJob`).
fn job_request(
    limits: &requests::CallContext,
    uri: &Uri,
    headers: &HeaderMap,
    bytes: axum::body::Bytes,
    form: Option<super::form::Form>,
) -> Result<(CheckRequest, String), Problem> {
    let (source, file) = match form {
        Some(f) => f.source()?,
        None if super::body::is_file_type(&super::body::media_type(headers)) => {
            (super::body::file_source(uri)?, bytes)
        }
        None => {
            let req = super::body::json::<CheckRequest>(headers, &bytes, &limits.trajectory)?;
            let text = String::from_utf8(bytes.to_vec())
                .map_err(|_| Problem::bad_request("", "the body is not UTF-8 text".into()))?;
            return Ok((req, text));
        }
    };
    let job = requests::FileJob::new(source, &file)?;
    drop(file);
    let req = job.source.check(job.content.as_bytes(), limits)?;
    Ok((req, job.stored()))
}

pub(super) fn too_many_jobs(max_open: usize) -> Response {
    let mut r = Problem::new(
        StatusCode::TOO_MANY_REQUESTS,
        "too-many-jobs",
        format!("{max_open} jobs are queued or running already; retry later"),
        vec![],
    )
    .into_response();
    r.headers_mut()
        .insert(header::RETRY_AFTER, HeaderValue::from_static("10"));
    r
}

/// What `GET /v1/checks/{id}` finds: a job, or a record.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(untagged)]
pub enum CheckEntry {
    Job(JobStatus),
    Record(Record),
}

/// A job's state (with its report when done), or a recorded check; with `?chart=` a chart
/// of a finished job (or of the record a job wrote) as SVG, drawn by running its request
/// again against the revisions it ran against.
#[utoipa::path(get, path = "/v1/checks/{id}", tag = "jobs",
    params(("id" = String, Path, description = "A job's or a record's id"), EntryQuery),
    responses(
        (status = 200, description = "The job's state, or the record, or a chart of it",
            content((CheckEntry = "application/json"), (String = "image/svg+xml"))),
        Malformed,
        Unauthorized,
        Forbidden,
        NotFound,
        Conflict,
        Invalid,
        Unavailable,
    ))]
pub async fn get(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    Path(id): Path<String>,
    Query(q): Query<EntryQuery>,
) -> Response {
    if let Some(kind) = q.chart {
        return chart(state, arrival, id, kind).await;
    }
    let run = async {
        let s = services(&state)?;
        if let Some(j) = s.store.job_state(&id).await? {
            return Ok(Json(CheckEntry::Job(JobStatus::of(&j))).into_response());
        }
        match s.store.get_record(&id).await? {
            Some(r) => Ok(Json(CheckEntry::Record(r)).into_response()),
            None => Err(not_found(&id)),
        }
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// The chart choice of `GET /v1/checks/{id}`.
#[derive(Debug, Default, serde::Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct EntryQuery {
    /// Answer with this chart of the check as SVG.
    #[serde(default)]
    pub chart: Option<crate::service::chart::ChartKind>,
}

/// The finished job behind `id` (a job's id, or a record's that a job wrote).
async fn finished_job(
    s: &crate::service::store_services::StoreServices,
    id: &str,
) -> Result<Job, Problem> {
    let job_id = match s.store.job_state(id).await? {
        Some(j) => j.id,
        None => match s.store.get_record(id).await? {
            Some(r) => r.summary.job_id.ok_or_else(|| {
                conflict(
                    "this record was written by a synchronous check, which keeps no \
                          trajectory: submit checks as jobs (POST /v1/checks) to chart them \
                          later, or ask POST /v1/check?chart=",
                )
            })?,
            None => return Err(not_found(id)),
        },
    };
    let job = s.store.job(&job_id).await?.ok_or_else(|| not_found(id))?;
    if job.state != JobState::Done {
        return Err(conflict(&format!(
            "the job is {}, not done",
            <&str>::from(job.state)
        )));
    }
    Ok(job)
}

fn conflict(reason: &str) -> Problem {
    Error::Conflict(FieldError::new("id", reason)).into()
}

/// Chart `kind` of a finished job: its request pinned to the revisions it ran against, run
/// again on the CPU pool; refused when the run does not see what the job saw.
async fn chart(
    state: AppState,
    arrival: Arrival,
    id: String,
    kind: crate::service::chart::ChartKind,
) -> Response {
    let found = async {
        let s = services(&state)?;
        let job = finished_job(&s, &id).await?;
        let report: serde_json::Value = serde_json::from_str(job.result.as_deref().unwrap_or(""))
            .map_err(|_| {
            Problem::from(Error::Storage("the job's report is unreadable".into()))
        })?;
        let sources: requests::Sources = serde_json::from_value(report["sources"].clone())
            .map_err(|_| {
                Problem::from(Error::Storage("the job's sources are unreadable".into()))
            })?;
        Ok::<_, Problem>((job, report, sources))
    };
    let (job, report, sources) = match found.await {
        Ok(f) => f,
        Err(p) => return p.into_response(),
    };
    state
        .run_response(arrival.0, move |limits| {
            let req = requests::stored_request(&job.request, &limits)?;
            let mut req = req.pinned(&sources);
            req.record = false;
            // No chart shows the advice, and only one the tip-over: a long failing job's
            // chart is its check alone, within the budget.
            req.options.advice = false;
            req.options.tipover &= kind == crate::service::chart::ChartKind::Tipover;
            let wanted = crate::service::chart::Wanted::One(kind);
            let (again, mut charts) = crate::service::charted::check(&req, &limits, false, wanted, "query.chart")?;
            if serde_json::to_value(&again.sources).ok().as_ref() != Some(&report["sources"])
                || report["trajectory_sha256"] != again.trajectory_sha256.as_str()
            {
                return Err(conflict("the platform, payload or trajectory no longer hash as they did when the job ran"));
            }
            let svg = super::body::svg(charts.remove(0).chart.svg);
            Ok(super::body::with_verdict(svg, again.check.verdict_text()))
        })
        .await
}

fn not_found(id: &str) -> Problem {
    Error::NotFound(FieldError::new(
        "id",
        format!(
            "no job or record '{}'",
            crate::ground::error::truncate(id, 64)
        ),
    ))
    .into()
}

/// Cancel a queued or running job.
#[utoipa::path(delete, path = "/v1/checks/{id}", tag = "jobs",
    params(("id" = String, Path, description = "A job's id")),
    responses(
        (status = 200, description = "Cancelled (or the state it had already reached)", body = JobStatus),
        Unauthorized,
        Forbidden,
        NotFound,
        Conflict,
        Unavailable,
    ))]
pub async fn cancel(State(state): State<AppState>, Path(id): Path<String>) -> Response {
    let run = async {
        let s = services(&state)?;
        let before = s
            .store
            .job_state(&id)
            .await?
            .ok_or_else(|| not_found(&id))?;
        if before.state.is_final() && before.state != JobState::Cancelled {
            return Err(Error::Conflict(FieldError::new(
                "id",
                format!("the job is {} already", <&str>::from(before.state)),
            ))
            .into());
        }
        s.store.cancel(&id).await?;
        let j = s
            .store
            .job_state(&id)
            .await?
            .ok_or_else(|| not_found(&id))?;
        Ok::<_, Problem>(Json(JobStatus::of(&j)).into_response())
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// A job's progress as server-sent events: `progress` every half second while it is
/// queued or running, then one `done`, `failed` or `cancelled` with its final state.
#[utoipa::path(get, path = "/v1/checks/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "A job's id")),
    responses(
        (status = 200, description = "Server-sent events, each a JobStatus as JSON without the report or problem (at its `link`)", content_type = "text/event-stream", body = JobEvent),
        NotFound,
        Unavailable,
    ))]
pub async fn events(State(state): State<AppState>, Path(id): Path<String>) -> Response {
    let s = match services(&state) {
        Ok(s) => s,
        Err(p) => return p.into_response(),
    };
    match s.store.job_state(&id).await {
        Ok(Some(_)) => {}
        Ok(None) => return not_found(&id).into_response(),
        Err(e) => return e.into_response(),
    }
    let stream = async_stream(s, id);
    Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response()
}

/// The event stream of one job, polled from the database (so any replica can serve it).
fn async_stream(
    s: Arc<crate::service::store_services::StoreServices>,
    id: String,
) -> impl futures_util::Stream<Item = Result<Event, Infallible>> {
    polled((s, id), |(s, id)| async move {
        let job = s.store.job_state(&id).await.ok().flatten()?;
        let name: &'static str = match job.state {
            JobState::Queued | JobState::Running => "progress",
            other => other.into(),
        };
        let event = named_event(name, &JobStatus::event_of(&job));
        Some((event, job.state.is_final(), (s, id)))
    })
}

/// Server-sent events polled every half second: `step` reads the state (and carries what
/// it needs to the next poll) and says whether the event is the last; the stream ends
/// after it, or when the state cannot be read.
pub(super) fn polled<S, F, Fut>(
    start: S,
    step: F,
) -> impl futures_util::Stream<Item = Result<Event, Infallible>>
where
    F: Fn(S) -> Fut + Copy,
    Fut: std::future::Future<Output = Option<(Event, bool, S)>>,
{
    futures_util::stream::unfold(Some(start), move |state| async move {
        let (event, last, next) = step(state?).await?;
        if !last {
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
        Some((Ok(event), (!last).then_some(next)))
    })
}

/// An event named `name` carrying `data` as JSON.
pub(super) fn named_event(name: &'static str, data: &impl Serialize) -> Event {
    Event::default()
        .event(name)
        .json_data(data)
        .unwrap_or_else(|_| Event::default().event(name))
}

/// One server-sent event of a job (the schema of each event of the stream).
#[derive(Debug, Clone, Serialize, ToSchema)]
#[allow(dead_code)]
pub struct JobEvent {
    /// `progress`, then one of `done`, `failed`, `cancelled`.
    pub event: String,
    /// The job's `JobStatus` as JSON text, without the report or problem: `link` names
    /// where they are.
    pub data: String,
}

/// A page of records.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RecordPage {
    pub records: Vec<RecordSummary>,
    /// Give it as `cursor` for the next page; absent on the last.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub next: Option<String>,
}

/// The screening records, newest first; `Accept: text/csv` or `text/plain` gives the page
/// as CSV or a text table, with the next page in a `Link: <...>; rel="next"` header.
#[utoipa::path(get, path = "/v1/checks", tag = "jobs",
    params(RecordFilter),
    responses(
        (status = 200, description = "A page of records", content(
            (RecordPage = "application/json"), (String = "text/csv"), (String = "text/plain")),
            headers(("link" = String, description = "The next page, when there is one"))),
        Malformed,
        Unauthorized,
        Forbidden,
        Invalid,
        Unavailable,
    ))]
pub async fn list(
    State(state): State<AppState>,
    Query(f): Query<RecordFilter>,
    uri: Uri,
    headers: HeaderMap,
) -> Response {
    let run = async {
        let (records, next) = services(&state)?.store.records(&f).await?;
        let text = if super::body::prefers(&headers, "text/csv") {
            Some(("text/csv", crate::service::text::records::csv(&records)?))
        } else if super::body::prefers(&headers, "text/plain") {
            Some(("text/plain", crate::service::text::records::table(&records)))
        } else {
            None
        };
        let mut r = match text {
            Some((media, body)) => {
                let mut r = body.into_response();
                let ct = HeaderValue::from_str(&format!("{media}; charset=utf-8"))
                    .expect("a valid media type");
                r.headers_mut().insert(header::CONTENT_TYPE, ct);
                r
            }
            None => Json(RecordPage {
                records,
                next: next.clone(),
            })
            .into_response(),
        };
        if let Some(link) = next.as_deref().and_then(|n| next_link(&uri, n)) {
            r.headers_mut().insert(header::LINK, link);
        }
        Ok::<_, Problem>(r)
    };
    run.await.unwrap_or_else(IntoResponse::into_response)
}

/// `<path?query&cursor=NEXT>; rel="next"`: this listing's query with the next cursor.
fn next_link(uri: &Uri, next: &str) -> Option<HeaderValue> {
    let kept: Vec<&str> = uri
        .query()
        .unwrap_or("")
        .split('&')
        .filter(|p| !p.is_empty() && !p.starts_with("cursor="))
        .collect();
    let cursor: String = next
        .bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect();
    let query = kept
        .into_iter()
        .chain(std::iter::once(format!("cursor={cursor}").as_str()))
        .collect::<Vec<_>>()
        .join("&");
    HeaderValue::from_str(&format!("<{}?{query}>; rel=\"next\"", uri.path())).ok()
}
