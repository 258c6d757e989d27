//! `GET /metrics` in Prometheus text format, through the `metrics` facade and its
//! Prometheus recorder (installed once per process; the CLI installs none, so its counters
//! cost nothing). Every label set is bounded: routes are axum's matched path templates
//! (`/v1/checks/{id}`, never a raw path), methods and statuses are finite, verdicts and job
//! states are enums.
//!
//! Counted where they happen: requests here (`track`), checks in `requests::check_with`,
//! pool waits in `pool`, jobs in `jobs`. Gauges that describe a state (pool, database, jobs
//! by state) are read when scraped.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use metrics::{Unit, describe_counter, describe_gauge, describe_histogram, gauge, histogram};
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};

use super::AppState;
use crate::service::problem::Problem;
use crate::service::problem::responses::*;

/// Latency buckets (s): from a single-pose call (~0.1 ms) to a long check (tens of s).
const SECONDS_BUCKETS: [f64; 16] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
    120.0,
];

/// How often histograms are drained into their buckets without a scrape.
pub(crate) const UPKEEP: Duration = Duration::from_secs(5);

/// The process's recorder; None when another recorder was installed first (then /metrics
/// says so with a 503 rather than answering an empty page).
pub(crate) fn handle() -> Option<&'static PrometheusHandle> {
    static HANDLE: OnceLock<Option<PrometheusHandle>> = OnceLock::new();
    HANDLE
        .get_or_init(|| {
            let h = PrometheusBuilder::new()
                .set_buckets_for_metric(Matcher::Suffix("_seconds".into()), &SECONDS_BUCKETS)
                .ok()?
                .install_recorder()
                .ok()?;
            describe();
            Some(h)
        })
        .as_ref()
}

fn describe() {
    describe_counter!(
        "hexguard_http_requests_total",
        "HTTP requests answered, by route, method and status"
    );
    describe_histogram!(
        "hexguard_http_request_duration_seconds",
        Unit::Seconds,
        "Time from arrival to the answer's head, by route and method"
    );
    describe_counter!(
        "hexguard_checks_total",
        "Trajectory checks finished, by verdict (pass, fail)"
    );
    describe_counter!("hexguard_check_samples_total", "Trajectory samples checked");
    describe_counter!(
        "hexguard_force_samples_total",
        "Samples of a force program (legs, hinges, feet), by how they were decided"
    );
    describe_counter!(
        "hexguard_solver_calls_total",
        "Samples of a force program that needed clarabel, by program"
    );
    describe_histogram!(
        "hexguard_cpu_pool_wait_seconds",
        Unit::Seconds,
        "Time a computation waited for a CPU worker"
    );
    describe_gauge!(
        "hexguard_cpu_pool_waiting",
        "Computations waiting for a CPU worker"
    );
    describe_gauge!("hexguard_cpu_pool_busy", "CPU workers in use");
    describe_gauge!("hexguard_cpu_pool_workers", "CPU workers");
    describe_counter!(
        "hexguard_jobs_submitted_total",
        "Check jobs accepted by this replica"
    );
    describe_counter!(
        "hexguard_jobs_finished_total",
        "Check jobs this replica ran to an end, by state"
    );
    describe_gauge!(
        "hexguard_jobs",
        "Check jobs in the database (all replicas), by state"
    );
    describe_gauge!(
        "hexguard_db_connections",
        "Database pool connections, by state (idle, in_use)"
    );
    describe_gauge!("hexguard_db_connections_max", "Largest database pool");
}

/// The route label of a request: its matched path template, or `unmatched`.
fn route(req: &Request) -> String {
    req.extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |p| p.as_str().to_string())
}

fn method(m: &Method) -> &'static str {
    match *m {
        Method::GET => "GET",
        Method::POST => "POST",
        Method::PUT => "PUT",
        Method::DELETE => "DELETE",
        Method::HEAD => "HEAD",
        Method::OPTIONS => "OPTIONS",
        _ => "other",
    }
}

/// Count a request and time it to its answer's head (a streamed body is not waited for).
pub(crate) async fn track(req: Request, next: Next) -> Response {
    let start = Instant::now();
    let (route, method) = (route(&req), method(req.method()));
    let res = next.run(req).await;
    let status = res.status().as_str().to_string();
    let labels = [("route", route), ("method", method.to_string())];
    histogram!("hexguard_http_request_duration_seconds", &labels).record(start.elapsed());
    let mut labels = labels.to_vec();
    labels.push(("status", status));
    metrics::counter!("hexguard_http_requests_total", &labels).increment(1);
    res
}

/// Prometheus metrics of this replica (and the jobs of all replicas).
#[utoipa::path(get, path = "/metrics", tag = "service",
    responses(
        (status = 200, description = "Prometheus text format 0.0.4", body = String, content_type = "text/plain"),
        NotFound,
        Unavailable,
    ))]
pub async fn render(State(state): State<AppState>) -> Response {
    use axum::http::StatusCode;
    if !state.metrics {
        let detail = "metrics are off on this replica (--no-metrics)";
        return Problem::new(StatusCode::NOT_FOUND, "metrics-off", detail, vec![]).into_response();
    }
    let Some(h) = handle() else {
        let detail = "another metrics recorder is installed in this process";
        let s = StatusCode::SERVICE_UNAVAILABLE;
        return Problem::new(s, "metrics-unavailable", detail, vec![]).into_response();
    };
    let load = state.load();
    gauge!("hexguard_cpu_pool_waiting").set(load.waiting as f64);
    gauge!("hexguard_cpu_pool_busy").set(load.busy as f64);
    gauge!("hexguard_cpu_pool_workers").set(load.cpu_workers as f64);
    if let Some(s) = state.services() {
        let db = s.store.pool_use();
        gauge!("hexguard_db_connections", "state" => "idle").set(db.idle as f64);
        gauge!("hexguard_db_connections", "state" => "in_use").set(db.in_use as f64);
        gauge!("hexguard_db_connections_max").set(db.max as f64);
        // A database that does not answer leaves the last counts; the probes say why.
        if let Ok(counts) = s.store.job_counts().await {
            for (state, n) in counts {
                gauge!("hexguard_jobs", "state" => <&str>::from(state)).set(n as f64);
            }
        }
    }
    h.run_upkeep();
    let mut res = h.render().into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
    );
    res
}
