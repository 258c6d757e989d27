//! The endpoints: parse, hand the work to the CPU pool, answer. No physics here.

use axum::Json;
use axum::body::{Body, Bytes};
use axum::extract::{Extension, Query, State};
use axum::http::{HeaderMap, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::body::{self, media_type};
use super::{AppState, Arrival, form, pool};
use crate::service::chart::{self, ChartKind, ChartedReport, Wanted};
use crate::service::problem::Problem;
use crate::service::problem::responses::*;
use crate::service::requests::{
    self, CallContext, CheckRequest, DynamicsRequest, DynamicsResponse, EnvelopeRequest,
    EnvelopeResponse, FeasibilityResponse, FileCheckOptions, ForwardRequest, ForwardResponse,
    FrequenciesRequest, FrequenciesResponse, InverseRequest, InverseResponse, Report, ScanRequest,
    ScanResponse, TipoverRequest, TipoverResponse,
};
use crate::service::text;

#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    pub status: &'static str,
    pub version: &'static str,
}

/// Liveness: the service answers. Never waits for the CPU pool or the request limit.
#[utoipa::path(get, path = "/healthz", tag = "service",
    responses((status = 200, description = "The service is up", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health {
        status: "ok",
        version: env!("CARGO_PKG_VERSION"),
    })
}

/// Whether the service takes more work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReadyStatus {
    /// A CPU worker is free, or nobody waits for one.
    Ready,
    /// Every CPU worker is busy and requests wait for one.
    Saturated,
    /// Shutdown has begun: requests in flight finish, new ones should go elsewhere.
    ShuttingDown,
    /// The database would not commit a write now (full, read-only, gone, unreachable):
    /// records, jobs and registrations would be refused.
    StorageUnavailable,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct Readiness {
    pub status: ReadyStatus,
    /// CPU workers, and how many are busy.
    pub cpu_workers: usize,
    pub cpu_busy: usize,
    /// Requests waiting for a CPU worker.
    pub waiting: usize,
    /// Whether a write would be committed now.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub storage: Option<crate::service::store::StorageStatus>,
}

/// Readiness: 200 while the service takes more work; 503 while it is saturated (every CPU
/// worker busy and requests waiting), shutting down, or its database would not commit a
/// write (the last write failed and a probe write of its size fails too). Never waits for
/// a CPU worker; a storage probe takes at most 2 s.
#[utoipa::path(get, path = "/readyz", tag = "service",
    responses(
        (status = 200, description = "Ready for more work", body = Readiness),
        (status = 503, description = "Saturated, shutting down, or its storage would not commit a write", body = Readiness),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Response {
    let storage = match state.services() {
        Some(s) => Some(s.store.readiness(&state.jobs.replica).await),
        None => None,
    };
    let load = state.load();
    let status = if load.shutting_down {
        ReadyStatus::ShuttingDown
    } else if storage.as_ref().is_some_and(|s| !s.available) {
        ReadyStatus::StorageUnavailable
    } else if load.busy >= load.cpu_workers && load.waiting > 0 {
        ReadyStatus::Saturated
    } else {
        ReadyStatus::Ready
    };
    let code = if status == ReadyStatus::Ready {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    let body = Readiness {
        status,
        cpu_workers: load.cpu_workers,
        cpu_busy: load.busy,
        waiting: load.waiting,
        storage,
    };
    (code, Json(body)).into_response()
}

/// A check as `multipart/form-data` (`curl -F platform=@my.json -F trajectory=@console.csv`):
/// each part a file or a value.
#[derive(Debug, ToSchema)]
#[allow(dead_code)]
pub struct CheckForm {
    /// A preset name, or a platform description (JSON).
    pub platform: String,
    /// The trajectory: CSV, a trajectory object (JSON) or an array of rows (JSON).
    #[schema(format = Binary)]
    pub trajectory: String,
    /// A payload preset name, or a body description (JSON).
    pub payload: Option<String>,
    /// Conventions and options (JSON): the query parameters of a CSV check, as an object.
    pub options: Option<FileCheckOptions>,
}

/// Check a trajectory against every limit of a platform.
///
/// The body is a JSON `CheckRequest`; or a trajectory file (CSV, or JSON rows or a
/// trajectory object; `Content-Type: text/csv`) with the platform and options in the query
/// string; or `multipart/form-data` with parts `platform`, `trajectory`, `payload` and
/// `options`. The answer is JSON, or with `Accept: text/plain` the CLI's text report, or
/// with `?chart=strokes|speeds|forces|hinges|tipover|frequencies` that chart as SVG, or
/// with `?charts=true` the report and every chart the check has (JSON); either way the
/// `hexguard-verdict` header carries `pass` or `fail`.
#[utoipa::path(post, path = "/v1/check", tag = "check",
    params(FileCheckOptions),
    request_body(description = "A check request (JSON), a trajectory file (CSV), or a form",
        content((CheckRequest = "application/json"), (String = "text/csv"), (CheckForm = "multipart/form-data"))),
    responses(
        (status = 200, description = "The report (verdict pass or fail)",
            headers(("hexguard-verdict" = String, description = "fail, pass; certified (every instant) or pass; at samples")),
            content((ChartedReport = "application/json"), (String = "text/plain"), (String = "image/svg+xml"))),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn check(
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
    let text = body::wants_text(&headers);
    let (answer, rows) = match Answer::of(&uri, &headers) {
        Ok(a) => a,
        Err(p) => return p.into_response(),
    };
    let form = match media_type(&headers).as_str() {
        "multipart/form-data" => match form::read(&headers, bytes.clone()).await {
            Ok(f) => Some(f),
            Err(p) => return p.into_response(),
        },
        _ => None,
    };
    let record_all = state.record_all;
    // Parsing a large body is CPU work too: it runs on the pool, not on the async threads.
    state
        .run_response(arrival.0, move |limits| {
            let _room = room;
            let started = std::time::Instant::now();
            let req = match form {
                Some(f) => f.request(&limits)?,
                None => check_request(&limits, &uri, &headers, &bytes)?,
            };
            drop(bytes);
            let parsed = started.elapsed();
            let (report, charts) = match answer {
                Answer::Report => (requests::check_and_record(&req, &limits, record_all)?, None),
                Answer::Charts(w) => {
                    let (r, c) = crate::service::charted::check(
                        &req,
                        &limits,
                        record_all,
                        w,
                        "query.chart",
                    )?;
                    (r, Some(c))
                }
            };
            tracing::info!(
                platform = %report.check.platform,
                samples = report.check.samples,
                verdict = report.check.verdict.label(),
                violations = report.check.violation_count,
                parse_ms = parsed.as_secs_f64() * 1e3,
                check_ms = (started.elapsed() - parsed).as_secs_f64() * 1e3,
                "check done"
            );
            match (answer, charts) {
                (Answer::Charts(Wanted::One(_)), Some(mut c)) => Ok(body::with_verdict(
                    body::svg(c.remove(0).chart.svg),
                    report.check.verdict_text(),
                )),
                (_, Some(charts)) => {
                    let verdict = report.check.verdict_text();
                    let res = pool::json_response(&ChartedReport {
                        report,
                        charts: Some(charts),
                    })?;
                    Ok(body::with_verdict(res, verdict))
                }
                _ => check_response(&report, text.then_some(rows)),
            }
        })
        .await
}

/// What a check answers with, from its query and `Accept`.
#[derive(Debug, Clone, Copy)]
enum Answer {
    Report,
    Charts(Wanted),
}

/// The chart choice of a check's query (any body; a file body's options are read apart).
#[derive(Debug, Default, Deserialize)]
struct ChartQuery {
    #[serde(default)]
    chart: Option<ChartKind>,
    #[serde(default)]
    charts: Option<bool>,
    /// A text answer lists every violation interval, not only the events.
    #[serde(default)]
    rows: Option<bool>,
}

impl Answer {
    /// The answer, and whether a text answer lists every violation row.
    fn of(uri: &Uri, headers: &HeaderMap) -> Result<(Self, bool), Problem> {
        let q = Query::<ChartQuery>::try_from_uri(uri)
            .map_err(|e| Problem::bad_request("query", e.body_text()))?
            .0;
        let rows = q.rows.unwrap_or(false);
        Ok((Self::chosen(&q, headers)?, rows))
    }

    fn chosen(q: &ChartQuery, headers: &HeaderMap) -> Result<Self, Problem> {
        let svg = body::accepts(headers, "image/svg+xml");
        Ok(match (q.chart, q.charts.unwrap_or(false)) {
            (Some(_), true) => {
                return Err(Problem::bad_request(
                    "query.charts",
                    "ask for one chart (?chart=) or all of them (?charts=true), not both".into(),
                ));
            }
            (Some(k), false) => Answer::Charts(Wanted::One(k)),
            (None, true) => Answer::Charts(Wanted::All),
            (None, false) if svg => {
                return Err(Problem::bad_request(
                    "query.chart",
                    "an SVG answer needs ?chart=strokes|speeds|forces|hinges|tipover|frequencies"
                        .into(),
                ));
            }
            (None, false) => Answer::Report,
        })
    }
}

/// The request a body holds: a JSON check request, or a trajectory file with the platform
/// and options in the query string.
fn check_request(
    limits: &CallContext,
    uri: &Uri,
    headers: &HeaderMap,
    bytes: &Bytes,
) -> Result<CheckRequest, Problem> {
    if !body::is_file_type(&media_type(headers)) {
        return body::json::<CheckRequest>(headers, bytes, &limits.trajectory);
    }
    Ok(body::file_source(uri)?.check(bytes, limits)?)
}

/// The report as JSON, or as text (`Some(rows)`: with every violation row or the events
/// alone), with the verdict in a header.
fn check_response(report: &Report, text: Option<bool>) -> Result<Response, Problem> {
    let res = if let Some(rows) = text {
        pool::finite_or_problem(report)?;
        (
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            crate::service::text::render(report, rows),
        )
            .into_response()
    } else {
        pool::json_response(report)?
    };
    Ok(body::with_verdict(res, report.check.verdict_text()))
}

/// Inverse kinematics of one pose or a batch.
#[utoipa::path(post, path = "/v1/kinematics/inverse", tag = "kinematics",
    request_body(content = InverseRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Leg lengths, rates, joint angles, Jacobian and condition number per pose", body = InverseResponse),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn inverse(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    state
        .run_json_express(arrival.0, headers, body, requests::inverse)
        .await
}

/// Forward kinematics (leg lengths to pose) by Newton-Raphson.
#[utoipa::path(post, path = "/v1/kinematics/forward", tag = "kinematics",
    request_body(content = ForwardRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The pose per length set, with iterations and residual", body = ForwardResponse),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn forward(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    state
        .run_json_express(arrival.0, headers, body, requests::forward)
        .await
}

/// Inverse dynamics: the leg forces for one motion state or a batch.
#[utoipa::path(post, path = "/v1/dynamics/inverse", tag = "dynamics",
    request_body(content = DynamicsRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Leg forces, capacities, pivot reactions and gas pressures per state", body = DynamicsResponse),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn inverse_dynamics(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    state
        .run_json(arrival.0, headers, body, requests::inverse_dynamics)
        .await
}

/// Force distribution within the capacities for one state or a batch.
#[utoipa::path(post, path = "/v1/feasibility", tag = "dynamics",
    request_body(content = DynamicsRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Per state: the solver status, the distributed forces, the least excess when infeasible, capacity margins, hinge reactions", body = FeasibilityResponse),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn feasibility(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    state
        .run_json(arrival.0, headers, body, requests::feasibility)
        .await
}

/// Tip-over limit angles of a payload: roll and pitch each sign and a sweep of directions.
#[utoipa::path(post, path = "/v1/tipover", tag = "dynamics",
    request_body(content = TipoverRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Per direction the largest feasible tilt, its binding constraint and the pair reaction angles", body = TipoverResponse),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn tipover(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    state
        .run_json(arrival.0, headers, body, requests::tipover_limits)
        .await
}

/// The motion envelope as a datasheet gives it: per DOF the excursions, velocity and
/// acceleration and what binds them, the amplitude-frequency chart, and combined-DOF
/// polygons; with `?chart=envelope|polygons` that chart as SVG.
#[utoipa::path(post, path = "/v1/envelope", tag = "datasheet",
    params(EnvelopeQuery),
    request_body(content = EnvelopeRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The datasheet of the platform (with the payload, if given; `Accept: text/plain`: the CLI's table), or one of its charts",
            content((EnvelopeResponse = "application/json"), (String = "text/plain"), (String = "image/svg+xml"))),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn envelope(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    uri: Uri,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let q = match Query::<EnvelopeQuery>::try_from_uri(&uri) {
        Ok(q) => q.0,
        Err(e) => return Problem::bad_request("query", e.body_text()).into_response(),
    };
    let Some(kind) = q.chart else {
        return state
            .run_table(
                arrival.0,
                headers,
                body,
                requests::envelope,
                &[
                    ("text/plain", text::envelope),
                    ("text/csv", text::console_limits),
                ],
            )
            .await;
    };
    let (bytes, room) = match state.read_body(arrival.0, &headers, body).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    state
        .run_response(arrival.0, move |limits| {
            let _room = room;
            let req = body::json::<EnvelopeRequest>(&headers, &bytes, &limits.trajectory)?;
            let e = requests::envelope(&req, &limits)?;
            let c = chart::for_envelope(&e.platform, &e.envelope, kind, "query.chart")?;
            Ok(body::svg(c.svg))
        })
        .await
}

/// The chart choice of `/v1/envelope`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct EnvelopeQuery {
    /// Answer with this chart as SVG: `envelope` (amplitude-frequency) or `polygons`.
    #[serde(default)]
    pub chart: Option<ChartKind>,
}

/// The six generalised natural frequencies and mode shapes at one pose or a batch.
#[utoipa::path(post, path = "/v1/frequencies", tag = "datasheet",
    request_body(content = FrequenciesRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Per pose the frequencies, lowest first, and the modes with their dominant DOF (`Accept: text/plain`: the CLI's table)",
            content((FrequenciesResponse = "application/json"), (String = "text/plain"))),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn frequencies(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    state
        .run_table(
            arrival.0,
            headers,
            body,
            requests::frequencies,
            &[("text/plain", text::frequencies)],
        )
        .await
}

/// The workspace safety scan: the worst condition number, joint angle, force against
/// capacity, force-angle stability and natural frequency over the reachable workspace.
#[utoipa::path(post, path = "/v1/workspace/scan", tag = "datasheet",
    request_body(content = ScanRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Each worst value with its pose and its verdict (`Accept: text/plain`: the CLI's table)",
            content((ScanResponse = "application/json"), (String = "text/plain"))),
        Malformed,
        NotFound,
        TooLarge,
        Unsupported,
        Invalid,
        Unavailable,
    ))]
pub async fn workspace_scan(
    State(state): State<AppState>,
    Extension(arrival): Extension<Arrival>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    state
        .run_table(
            arrival.0,
            headers,
            body,
            requests::workspace_scan,
            &[("text/plain", text::scan)],
        )
        .await
}
