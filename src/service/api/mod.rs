//! The HTTP service (axum): routing, limits, timeouts, request ids, logs and the OpenAPI
//! document. A thin shell: handlers read the body, run a `requests` call on the CPU pool
//! (`pool`), answer. The connection loop with its timeouts is `server`.

pub mod auth;
mod body;
pub mod browser;
mod console;
mod form;
mod handlers;
mod jobs;
mod metrics;
mod pool;
mod registry;
mod rerun;
mod screenings;
mod server;

use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::{HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::Response;
use tower::limit::GlobalConcurrencyLimitLayer;
use tower_http::compression::CompressionLayer;
use tower_http::compression::predicate::{NotForContentType, Predicate, SizeAbove};
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::decompression::RequestDecompressionLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use tracing::Level;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::{Config, SwaggerUi};

use crate::service::problem::{self, Problem};
use crate::service::requests::CallContext;
pub use pool::AppState;
pub use server::{serve, serve_on};

/// Everything a running service is configured with.
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    pub addr: std::net::SocketAddr,
    /// Largest request body (bytes).
    pub max_body_bytes: usize,
    /// Request bodies held in memory at once, all requests together (bytes): a request waits
    /// for room before it reads its body, so memory stays bounded however many arrive.
    pub max_buffered_body_bytes: usize,
    /// Time budget of one request from its arrival, queueing included.
    pub request_timeout: Duration,
    /// Requests in flight at once, service-wide (health probes not counted).
    pub max_concurrent_requests: usize,
    /// CPU-bound computations at once (default: the number of cores).
    pub cpu_workers: usize,
    /// How those computations are scheduled against the threads that read requests and
    /// answer cheap calls (default: nice 10 below them).
    pub cpu_priority: crate::service::cpu::CpuPriority,
    /// Open connections at once; more are closed as they arrive.
    pub max_connections: usize,
    /// A connection that has not sent a request's whole header this long after it opened
    /// (or after its last answer, when kept alive) is closed.
    pub header_read_timeout: Duration,
    /// On shutdown, requests in flight get this long to finish; then every connection is
    /// closed.
    pub shutdown_grace: Duration,
    pub limits: CallContext,
    /// The database URL (`sqlite://FILE`, `postgres://...`); None: an in-memory SQLite
    /// database that lives as long as the process.
    pub database: Option<String>,
    /// Record every check, not only those that ask (`"record": true`).
    pub record_all: bool,
    /// Bearer tokens; None: no authentication (refused off loopback unless `insecure_no_auth`).
    pub tokens: Option<std::sync::Arc<auth::Tokens>>,
    pub insecure_no_auth: bool,
    /// Time budget of one check job (from when it starts running).
    pub job_timeout: Duration,
    /// Jobs queued or running at once, service-wide; more are answered 429.
    pub max_jobs: usize,
    /// A job claimed by a replica that has not renewed its lease this long is run again.
    pub job_lease: Duration,
    /// This replica's name in the jobs table and the log (default: the host name); a random
    /// suffix is added.
    pub replica: Option<String>,
    /// Serve `/metrics` and record them (the Prometheus recorder of the process); off, the
    /// counters cost nothing and `/metrics` is a 404.
    pub metrics: bool,
    /// Origins (`https://console.site:8443`) whose browser pages may call the API (CORS);
    /// empty: none, the default.
    pub allowed_origins: Vec<HeaderValue>,
    /// Host names the service answers to without tokens, besides localhost and IP
    /// addresses (`browser`): the defence against DNS rebinding.
    pub allowed_hosts: Vec<String>,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            addr: std::net::SocketAddr::from(([127, 0, 0, 1], 8080)),
            max_body_bytes: 64 * 1024 * 1024,
            max_buffered_body_bytes: 256 * 1024 * 1024,
            request_timeout: Duration::from_secs(30),
            max_concurrent_requests: 64,
            cpu_workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            cpu_priority: crate::service::cpu::CpuPriority::Nice(10),
            max_connections: 1024,
            header_read_timeout: Duration::from_secs(10),
            shutdown_grace: Duration::from_secs(30),
            limits: CallContext::default(),
            database: None,
            record_all: false,
            tokens: None,
            insecure_no_auth: false,
            job_timeout: Duration::from_secs(3600),
            max_jobs: 64,
            job_lease: crate::service::job_runner::LEASE,
            metrics: true,
            replica: None,
            allowed_origins: Vec::new(),
            allowed_hosts: Vec::new(),
        }
    }
}

/// When a request arrived: its time budget counts from here, queueing included.
#[derive(Debug, Clone, Copy)]
pub struct Arrival(pub Instant);

#[derive(OpenApi)]
#[openapi(
    info(title = "hexguard", description = "Safety and envelope checks for parallel motion platforms: \
        inverse and forward kinematics, stroke, speed, acceleration, joint-angle and singularity \
        limits along a trajectory, and the actuator forces the motion needs. SI units; attitude angles in degrees unless angle_unit is rad."),
    tags(
        (name = "check", description = "Trajectory envelope checks"),
        (name = "kinematics", description = "Inverse and forward kinematics"),
        (name = "dynamics", description = "Inverse dynamics: actuator forces"),
        (name = "datasheet", description = "Motion envelope, natural frequencies and workspace scan"),
        (name = "platforms", description = "Built-in reference platforms"),
        (name = "service", description = "Service health"),
        (name = "screenings", description = "Many trajectory files checked as one request, one job per file"),
    ),
    servers((url = "/", description = "This service (paths are relative to where the document is served)")),
    components(schemas(Problem))
)]
struct ApiDoc;

/// The routes that do work, and the probes, each with its OpenAPI description.
fn routes(state: AppState) -> (Router, Router, utoipa::openapi::OpenApi) {
    let (work, work_api) = OpenApiRouter::new()
        .routes(routes!(registry::list_platforms))
        .routes(routes!(
            registry::get_platform,
            registry::put_platform,
            registry::delete_platform
        ))
        .routes(routes!(registry::platform_revisions))
        .routes(routes!(registry::list_payloads))
        .routes(routes!(
            registry::get_payload,
            registry::put_payload,
            registry::delete_payload
        ))
        .routes(routes!(registry::payload_revisions))
        .routes(routes!(jobs::list, jobs::submit))
        .routes(routes!(jobs::get, jobs::cancel))
        .routes(routes!(jobs::events))
        .routes(routes!(screenings::submit))
        .routes(routes!(screenings::get, screenings::cancel))
        .routes(routes!(screenings::events))
        .routes(routes!(rerun::rerun))
        .routes(routes!(handlers::check))
        .routes(routes!(handlers::inverse))
        .routes(routes!(handlers::forward))
        .routes(routes!(handlers::inverse_dynamics))
        .routes(routes!(handlers::feasibility))
        .routes(routes!(handlers::tipover))
        .routes(routes!(handlers::envelope))
        .routes(routes!(handlers::frequencies))
        .routes(routes!(handlers::workspace_scan))
        .with_state(state.clone())
        .split_for_parts();
    let (probes, api) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(handlers::healthz))
        .routes(routes!(handlers::readyz))
        .routes(routes!(metrics::render))
        .with_state(state)
        .split_for_parts();
    let mut api = api;
    api.merge(work_api);
    (work, probes, api)
}

/// The OpenAPI document of the service, as `openapi/openapi.json` holds it.
pub fn openapi() -> utoipa::openapi::OpenApi {
    routes(AppState::new(&ServiceConfig::default())).2
}

/// The complete service: routes, docs page, and the layers every request passes. The
/// probes sit outside the concurrency limit and the timeout, so a liveness probe never waits
/// behind heavy checks.
pub fn app(state: AppState, config: &ServiceConfig) -> Router {
    let (work, probes, api) = routes(state);
    let work = work
        .layer(DefaultBodyLimit::disable())
        .layer(RequestBodyLimitLayer::new(config.max_body_bytes))
        // Outside the body limit, so that the limit counts the bytes a compressed body
        // expands to (a 1 MB gzip of zeros is still refused past --max-body-bytes).
        .layer(RequestDecompressionLayer::new())
        .layer(GlobalConcurrencyLimitLayer::new(
            config.max_concurrent_requests,
        ))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            config.request_timeout,
        ));
    let docs = SwaggerUi::new("/docs")
        .url("/openapi.json", api)
        // The validator badge would send the spec's address to an outside service.
        .config(Config::default().validator_url("none"));
    let console = Router::new()
        .route("/", axum::routing::get(console::index))
        .route("/console.css", axum::routing::get(console::css))
        .route("/console.js", axum::routing::get(console::js));
    let app = Router::new()
        .merge(work)
        .merge(probes)
        .merge(docs)
        .merge(console)
        .layer(axum::middleware::from_fn_with_state(
            config.tokens.clone(),
            auth::authenticate,
        ))
        .layer(axum::middleware::map_response(problem::normalize))
        .layer(CompressionLayer::new().compress_when(compressible()));
    let app = match cors(&config.allowed_origins) {
        Some(c) => app.layer(c),
        None => app,
    };
    let policy = std::sync::Arc::new(browser::BrowserPolicy {
        check_host: config.tokens.is_none(),
        allowed_hosts: config.allowed_hosts.clone(),
        allowed_origins: config.allowed_origins.clone(),
    });
    app.layer(axum::middleware::from_fn_with_state(policy, browser::guard))
        .layer(axum::middleware::from_fn(metrics::track))
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request<_>| {
                    let id = req
                        .headers()
                        .get("x-request-id")
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("-");
                    let uri = loggable_uri(req.uri());
                    tracing::info_span!("request", method = %req.method(), uri = %crate::ground::error::truncate(&uri, 256), request_id = %id, caller = tracing::field::Empty)
                })
                .on_response(DefaultOnResponse::new().level(Level::INFO)),
        )
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
        .layer(axum::middleware::from_fn(stamp))
}

/// Answers worth compressing: above 1 KiB, never a server-sent event stream (each event
/// must reach the caller as it happens) nor gRPC.
fn compressible() -> impl Predicate {
    SizeAbove::new(1024)
        .and(NotForContentType::GRPC)
        .and(NotForContentType::SSE)
}

/// The CORS policy for `origins` (none: no CORS headers at all, so no browser page of
/// another origin may read an answer).
fn cors(origins: &[HeaderValue]) -> Option<CorsLayer> {
    use axum::http::{Method, header};
    if origins.is_empty() {
        return None;
    }
    Some(
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(origins.iter().cloned()))
            .allow_methods([Method::GET, Method::POST, Method::PUT, Method::DELETE])
            .allow_headers([
                header::CONTENT_TYPE,
                header::CONTENT_ENCODING,
                header::AUTHORIZATION,
                header::ACCEPT,
                header::HeaderName::from_static("x-request-id"),
            ])
            .expose_headers([
                header::HeaderName::from_static(body::VERDICT_HEADER),
                header::HeaderName::from_static("x-request-id"),
                header::LOCATION,
                header::RETRY_AFTER,
            ])
            .max_age(Duration::from_secs(600)),
    )
}

/// An `--allowed-origin`: `scheme://host[:port]` exactly, as a browser sends `Origin`.
pub fn parse_origin(s: &str) -> Result<HeaderValue, String> {
    let rest = s
        .strip_prefix("https://")
        .or_else(|| s.strip_prefix("http://"))
        .ok_or_else(|| format!("'{s}' must start with https:// or http://"))?;
    if rest.is_empty() || rest.contains(['/', '?', '#', '*', ' ']) || s.ends_with(':') {
        return Err(format!(
            "'{s}' must be scheme://host[:port] with no path and no wildcard"
        ));
    }
    HeaderValue::from_str(s).map_err(|_| format!("'{s}' is not a valid origin"))
}

/// Longest request id taken from a caller (characters).
pub const MAX_REQUEST_ID: usize = 64;

/// A caller's request id is kept when it is 1 to 64 characters of `A-Za-z0-9._:-`;
/// anything else is dropped, and a fresh one is made, so that ids never carry log noise or
/// control characters into logs and answers.
pub fn acceptable_request_id(v: &HeaderValue) -> bool {
    let b = v.as_bytes();
    !b.is_empty()
        && b.len() <= MAX_REQUEST_ID
        && b.iter()
            .all(|c| c.is_ascii_alphanumeric() || b"._:-".contains(c))
}

/// The outermost layer: note the arrival time, drop an unacceptable request id, and write
/// the content codings in lower case (they are case-insensitive, RFC 9110 8.4.1; the
/// decompression layer knows only the lower-case names).
async fn stamp(mut req: Request, next: Next) -> Response {
    use axum::http::header::CONTENT_ENCODING;
    req.extensions_mut().insert(Arrival(Instant::now()));
    let bad = req
        .headers()
        .get("x-request-id")
        .is_some_and(|v| !acceptable_request_id(v));
    if bad {
        req.headers_mut().remove("x-request-id");
    }
    let lowered = req
        .headers()
        .get(CONTENT_ENCODING)
        .filter(|v| v.as_bytes().iter().any(u8::is_ascii_uppercase))
        .and_then(|v| HeaderValue::from_bytes(&v.as_bytes().to_ascii_lowercase()).ok());
    if let Some(v) = lowered {
        req.headers_mut().insert(CONTENT_ENCODING, v);
    }
    next.run(req).await
}

/// Query parameters whose values are never written to the log (a secret sent where it
/// should not be is refused, and not kept either).
const SECRET_PARAMS: [&str; 6] = ["token", "key", "secret", "password", "auth", "sig"];

/// The URI as the access log writes it: the values of secret-looking query parameters
/// replaced by `REDACTED`.
pub(crate) fn loggable_uri(uri: &axum::http::Uri) -> String {
    let Some(query) = uri.query() else {
        return uri.to_string();
    };
    let redacted: Vec<String> = query
        .split('&')
        .map(|pair| {
            let (name, _) = pair.split_once('=').unwrap_or((pair, ""));
            let lower = name.to_ascii_lowercase();
            if SECRET_PARAMS.iter().any(|s| lower.contains(s)) {
                format!("{name}=REDACTED")
            } else {
                pair.to_string()
            }
        })
        .collect();
    format!("{}?{}", uri.path(), redacted.join("&"))
}

/// Shared by `AppState` and the server loop: set once shutdown begins.
pub(crate) type ShutdownFlag = Arc<std::sync::atomic::AtomicBool>;
