//! The HTTP service (axum): routing, limits, timeouts, request ids, logs and the OpenAPI
//! document. A thin shell: handlers parse, run a `requests` call on the CPU pool, answer.

mod body;
mod handlers;
pub mod problem;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::extract::DefaultBodyLimit;
use axum::http::{HeaderMap, Request, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::{Json, Router};
use serde::Serialize;
use serde::de::DeserializeOwned;
use tokio::sync::Semaphore;
use tower::limit::GlobalConcurrencyLimitLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use tracing::Level;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

use crate::error::Result;
use crate::requests::Limits;
use problem::Problem;

/// Everything a running service is configured with.
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    pub addr: SocketAddr,
    /// Largest request body (bytes).
    pub max_body_bytes: usize,
    /// Time budget of one request, queueing included.
    pub request_timeout: Duration,
    /// Requests in flight at once, service-wide.
    pub max_concurrent_requests: usize,
    /// CPU-bound computations at once (default: the number of cores).
    pub cpu_workers: usize,
    pub limits: Limits,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            addr: SocketAddr::from(([127, 0, 0, 1], 8080)),
            max_body_bytes: 64 * 1024 * 1024,
            request_timeout: Duration::from_secs(30),
            max_concurrent_requests: 64,
            cpu_workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            limits: Limits::default(),
        }
    }
}

/// Shared state of the handlers.
#[derive(Clone)]
pub struct AppState {
    pub limits: Limits,
    timeout: Duration,
    cpu: Arc<Semaphore>,
}

impl AppState {
    pub fn new(config: &ServiceConfig) -> Self {
        Self {
            limits: config.limits,
            timeout: config.request_timeout,
            cpu: Arc::new(Semaphore::new(config.cpu_workers.max(1))),
        }
    }

    /// When a computation started now must give up.
    fn deadline(&self) -> Instant {
        Instant::now() + self.timeout
    }

    /// Parse a JSON body into `R` and answer it with `call`, both on the CPU pool.
    async fn run_json<R, T>(
        &self,
        headers: HeaderMap,
        bytes: Bytes,
        call: fn(&R, &Limits) -> Result<T>,
    ) -> Response
    where
        R: DeserializeOwned + 'static,
        T: Serialize + Send + 'static,
    {
        let limits = Limits {
            deadline: Some(self.deadline()),
            ..self.limits
        };
        self.run_cpu(move || Ok(call(&body::json::<R>(&headers, &bytes)?, &limits)?))
            .await
    }

    /// Run `f` on the blocking pool, at most `cpu_workers` at once, so that long checks
    /// neither stall the async threads nor crowd out each other's cores.
    async fn run_cpu<T, F>(&self, f: F) -> Response
    where
        T: Serialize + Send + 'static,
        F: FnOnce() -> std::result::Result<T, Problem> + Send + 'static,
    {
        let Ok(_permit) = self.cpu.acquire().await else {
            return Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "shutting-down",
                "the service is shutting down",
                vec![],
            )
            .into_response();
        };
        match tokio::task::spawn_blocking(f).await {
            Ok(Ok(v)) => Json(v).into_response(),
            Ok(Err(e)) => e.into_response(),
            Err(join) => {
                tracing::error!(error = %join, "computation panicked");
                Problem::new(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    "internal",
                    "the computation failed unexpectedly",
                    vec![],
                )
                .into_response()
            }
        }
    }
}

#[derive(OpenApi)]
#[openapi(
    info(title = "hexguard", description = "Safety and envelope checks for parallel motion platforms: \
        inverse and forward kinematics, stroke, speed, acceleration, joint-angle and singularity \
        limits along a trajectory, and the actuator forces the motion needs. SI units; attitude angles in degrees unless angle_unit is rad."),
    tags(
        (name = "check", description = "Trajectory envelope checks"),
        (name = "kinematics", description = "Inverse and forward kinematics"),
        (name = "dynamics", description = "Inverse dynamics: actuator forces"),
        (name = "platforms", description = "Built-in reference platforms"),
        (name = "service", description = "Service health"),
    ),
    components(schemas(Problem))
)]
struct ApiDoc;

/// The routes with their OpenAPI description.
fn routes(state: AppState) -> (Router, utoipa::openapi::OpenApi) {
    let (router, api) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(handlers::healthz))
        .routes(routes!(handlers::list_platforms))
        .routes(routes!(handlers::get_platform))
        .routes(routes!(handlers::check))
        .routes(routes!(handlers::inverse))
        .routes(routes!(handlers::forward))
        .routes(routes!(handlers::inverse_dynamics))
        .routes(routes!(handlers::feasibility))
        .routes(routes!(handlers::tipover))
        .with_state(state)
        .split_for_parts();
    (router, api)
}

/// The OpenAPI document of the service, as `openapi/openapi.json` holds it.
pub fn openapi() -> utoipa::openapi::OpenApi {
    routes(AppState::new(&ServiceConfig::default())).1
}

/// The complete service: routes, docs page, and the layers every request passes.
pub fn app(config: &ServiceConfig) -> Router {
    let (router, api) = routes(AppState::new(config));
    router
        .merge(SwaggerUi::new("/docs").url("/openapi.json", api))
        .layer(DefaultBodyLimit::disable())
        .layer(RequestBodyLimitLayer::new(config.max_body_bytes))
        .layer(GlobalConcurrencyLimitLayer::new(config.max_concurrent_requests))
        .layer(TimeoutLayer::with_status_code(StatusCode::SERVICE_UNAVAILABLE, config.request_timeout))
        .layer(axum::middleware::map_response(problem::normalize))
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request<_>| {
                    let id = req
                        .headers()
                        .get("x-request-id")
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("-");
                    tracing::info_span!("request", method = %req.method(), uri = %req.uri(), request_id = %id)
                })
                .on_response(DefaultOnResponse::new().level(Level::INFO)),
        )
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
}

/// Serve until SIGTERM or Ctrl-C, then finish the requests in flight.
pub async fn serve(config: ServiceConfig) -> std::io::Result<()> {
    let listener = tokio::net::TcpListener::bind(config.addr).await?;
    tracing::info!(addr = %listener.local_addr()?, "hexguard listening");
    serve_on(listener, &config, shutdown_signal()).await
}

/// Serve on a bound listener until `shutdown` completes (tests pass their own).
pub async fn serve_on(
    listener: tokio::net::TcpListener,
    config: &ServiceConfig,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    axum::serve(listener, app(config))
        .with_graceful_shutdown(shutdown)
        .await
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received; finishing requests in flight");
}
