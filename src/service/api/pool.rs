//! The CPU pool and the memory bound of the service. A request
//! 1. waits for room for its body in the body budget (bytes held in memory, all requests
//!    together), then reads it;
//! 2. waits for a CPU worker, but never past its deadline (counted from its arrival);
//! 3. runs on the blocking pool, holding the worker until the work has really stopped, with
//!    a budget that ends at the deadline or as soon as the waiting future is dropped (the
//!    timeout answered 503, or the client went away).
//!
//! So the pool size is a true bound on the cores in use, and memory is bounded by the body
//! budget plus one parsed trajectory per worker.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use axum::body::{Body, Bytes};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use super::{ServiceConfig, ShutdownFlag, body};
use crate::ground::budget::{Budget, CancelOnDrop};
use crate::ground::error::Result;
use crate::service::cpu::{Cpu, Lane, NoWorker};
use crate::service::problem::Problem;
use crate::service::requests::CallContext;

/// Body budget permits are KiB (a semaphore counts at most 2^32 permits).
const KIB: usize = 1024;

/// A cheap call (kinematics) whose declared body is at most this big takes the express
/// lane: a few poses, microseconds each, so it never waits behind long checks for a CPU
/// worker. 4 KiB holds about forty poses or a small inline platform.
pub(crate) const EXPRESS_BODY_BYTES: usize = 4 * KIB;

/// Shared state of the handlers.
#[derive(Clone)]
pub struct AppState {
    limits: CallContext,
    timeout: Duration,
    max_body_bytes: usize,
    /// The CPU workers, the express lane, who waits, and the pace of recent checks.
    cpu: Cpu,
    body_kib: Arc<Semaphore>,
    pub(crate) shutting_down: ShutdownFlag,
    /// The database behind the registry, records and jobs (None: the OpenAPI document's
    /// state, which serves nothing).
    services: Option<Arc<crate::service::store_services::StoreServices>>,
    /// Record every check, not only those that ask.
    pub(crate) record_all: bool,
    /// `/metrics` served (and the recorder installed).
    pub(crate) metrics: bool,
    pub(crate) jobs: crate::service::job_runner::JobConfig,
}

/// The state every handler clones and the limits every computation takes cross threads.
const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<AppState>();
    shared::<CallContext>();
};

/// What `/readyz` reads.
#[derive(Debug, Clone, Copy)]
pub struct Load {
    pub cpu_workers: usize,
    pub busy: usize,
    pub waiting: usize,
    pub shutting_down: bool,
}

impl AppState {
    pub fn new(config: &ServiceConfig) -> Self {
        let cpu = Cpu::new(config.cpu_workers, config.cpu_priority);
        Self {
            limits: config.limits.clone(),
            timeout: config.request_timeout,
            max_body_bytes: config.max_body_bytes,
            jobs: super::jobs::job_config(config, cpu.workers()),
            cpu,
            body_kib: Arc::new(Semaphore::new(
                config.max_buffered_body_bytes.max(config.max_body_bytes) / KIB + 1,
            )),
            shutting_down: Default::default(),
            services: None,
            record_all: config.record_all,
            metrics: config.metrics,
        }
    }

    /// The same state with its database.
    pub fn with_services(
        mut self,
        services: Arc<crate::service::store_services::StoreServices>,
    ) -> Self {
        self.services = Some(services);
        self
    }

    pub fn services(&self) -> Option<&Arc<crate::service::store_services::StoreServices>> {
        self.services.as_ref()
    }

    pub(crate) fn cpu(&self) -> &Cpu {
        &self.cpu
    }

    /// The catalog of a call: the database, and the caller.
    pub(crate) fn catalog(&self) -> crate::service::requests::Catalog {
        crate::service::requests::Catalog {
            services: self
                .services
                .clone()
                .map(|s| s as Arc<dyn crate::service::requests::Services>),
            requester: super::auth::caller(),
        }
    }

    pub fn limits(&self) -> &CallContext {
        &self.limits
    }

    pub fn load(&self) -> Load {
        Load {
            cpu_workers: self.cpu.workers(),
            busy: self.cpu.busy(),
            waiting: self.cpu.waiting(),
            shutting_down: self.shutting_down.load(Ordering::Relaxed),
        }
    }

    fn deadline(&self, arrival: Instant) -> Instant {
        arrival + self.timeout
    }

    /// Read the body within the body budget; the permit holds its room until dropped.
    pub async fn read_body(
        &self,
        arrival: Instant,
        headers: &HeaderMap,
        body: Body,
    ) -> std::result::Result<(Bytes, OwnedSemaphorePermit), Response> {
        let bytes = declared_length(headers)
            .unwrap_or(self.max_body_bytes)
            .min(self.max_body_bytes);
        let kib = u32::try_from(bytes / KIB + 1).unwrap_or(u32::MAX);
        let permit = tokio::time::timeout_at(
            self.deadline(arrival).into(),
            self.body_kib.clone().acquire_many_owned(kib),
        )
        .await
        .map_err(|_| timed_out().into_response())?
        .map_err(|_| shutting_down().into_response())?;
        let bytes = axum::body::to_bytes(body, self.max_body_bytes)
            .await
            .map_err(|e| too_large_or_broken(&e))?;
        Ok((bytes, permit))
    }

    /// Parse a JSON body into `R` and answer it with `call`, both on the CPU pool.
    pub async fn run_json<R, T>(
        &self,
        arrival: Instant,
        headers: HeaderMap,
        body: Body,
        call: fn(&R, &CallContext) -> Result<T>,
    ) -> Response
    where
        R: DeserializeOwned + 'static,
        T: Serialize + Send + 'static,
    {
        self.run_json_on(Lane::Cpu, arrival, headers, body, call, &[])
            .await
    }

    /// `run_json` for a call the CLI prints as a table: a caller whose `Accept` prefers one
    /// of `tables`' media types (`text/plain`, `text/csv`) gets that text, anyone else the
    /// JSON.
    pub async fn run_table<R, T>(
        &self,
        arrival: Instant,
        headers: HeaderMap,
        body: Body,
        call: fn(&R, &CallContext) -> Result<T>,
        tables: Tables<T>,
    ) -> Response
    where
        R: DeserializeOwned + 'static,
        T: Serialize + Send + 'static,
    {
        self.run_json_on(Lane::Cpu, arrival, headers, body, call, tables)
            .await
    }

    /// `run_json` for a cheap call: on the express lane when the declared body is small
    /// (`EXPRESS_BODY_BYTES`), else on the CPU pool like any other.
    pub async fn run_json_express<R, T>(
        &self,
        arrival: Instant,
        headers: HeaderMap,
        body: Body,
        call: fn(&R, &CallContext) -> Result<T>,
    ) -> Response
    where
        R: DeserializeOwned + 'static,
        T: Serialize + Send + 'static,
    {
        let lane = match declared_length(&headers) {
            Some(n) if n <= EXPRESS_BODY_BYTES => Lane::Express,
            _ => Lane::Cpu,
        };
        self.run_json_on(lane, arrival, headers, body, call, &[])
            .await
    }

    async fn run_json_on<R, T>(
        &self,
        lane: Lane,
        arrival: Instant,
        headers: HeaderMap,
        body: Body,
        call: fn(&R, &CallContext) -> Result<T>,
        tables: Tables<T>,
    ) -> Response
    where
        R: DeserializeOwned + 'static,
        T: Serialize + Send + 'static,
    {
        let (bytes, room) = match self.read_body(arrival, &headers, body).await {
            Ok(b) => b,
            Err(r) => return r,
        };
        let work = move |limits: CallContext| {
            let _room = room;
            let req = body::json::<R>(&headers, &bytes, &limits.trajectory)?;
            drop(bytes);
            let answer = call(&req, &limits)?;
            match tables.iter().find(|(mt, _)| body::prefers(&headers, mt)) {
                Some(&(mt, render)) => text_response(&answer, mt, render),
                None => json_response(&answer),
            }
        };
        self.run_on(lane, arrival, work).await
    }

    /// Run `f` on the blocking pool, at most `cpu_workers` at once, and answer with its value
    /// as JSON (serialized on the pool too). `f` gets the limits with this request's budget.
    pub async fn run_cpu<T, F>(&self, arrival: Instant, f: F) -> Response
    where
        T: Serialize + Send + 'static,
        F: FnOnce(CallContext) -> std::result::Result<T, Problem> + Send + 'static,
    {
        self.run_response(arrival, move |limits| json_response(&f(limits)?))
            .await
    }

    /// `run_cpu` for work that builds its own response (text, headers) on the pool.
    pub async fn run_response<F>(&self, arrival: Instant, f: F) -> Response
    where
        F: FnOnce(CallContext) -> std::result::Result<Response, Problem> + Send + 'static,
    {
        self.run_on(Lane::Cpu, arrival, f).await
    }

    /// Run `f` on the CPU pool and give back its value (the problem it ended in, or the
    /// pool's: a timeout, a shutdown, a panic).
    pub async fn compute<T, F>(&self, arrival: Instant, f: F) -> std::result::Result<T, Problem>
    where
        T: Send + 'static,
        F: FnOnce(CallContext) -> std::result::Result<T, Problem> + Send + 'static,
    {
        self.run_value(Lane::Cpu, arrival, f).await
    }

    /// Run `f` on the blocking pool holding a permit of `lane` (the CPU pool or the express
    /// lane) until it has stopped.
    async fn run_on<F>(&self, lane: Lane, arrival: Instant, f: F) -> Response
    where
        F: FnOnce(CallContext) -> std::result::Result<Response, Problem> + Send + 'static,
    {
        self.run_value(lane, arrival, f)
            .await
            .unwrap_or_else(IntoResponse::into_response)
    }

    async fn run_value<T, F>(
        &self,
        lane: Lane,
        arrival: Instant,
        f: F,
    ) -> std::result::Result<T, Problem>
    where
        T: Send + 'static,
        F: FnOnce(CallContext) -> std::result::Result<T, Problem> + Send + 'static,
    {
        let permit = match self.cpu.worker(lane, Some(self.deadline(arrival))).await {
            Ok(p) => p,
            Err(NoWorker::TimedOut) => return Err(timed_out()),
            Err(NoWorker::Closed) => return Err(shutting_down()),
        };
        let (guard, flag) = CancelOnDrop::new();
        let budget = Budget::from(arrival, self.timeout)
            .with_cancel(flag)
            .with_pace(self.cpu.pace().clone());
        let limits = CallContext {
            // The CPU pool's work gives way to the threads that answer requests.
            budget: if lane == Lane::Cpu {
                budget.giving_way()
            } else {
                budget
            },
            workers: self.cpu.extra_workers(),
            catalog: self.catalog(),
            ..self.limits.clone()
        };
        // The request's span goes with the work, so its log lines carry the request id.
        let span = tracing::Span::current();
        let work = move || {
            let _span = span.entered();
            // The worker is free only when the work is done (or has stopped), not when an
            // answer left: the pool size bounds the cores in use.
            let _permit = permit;
            limits.budget.check().map_err(Problem::from)?;
            f(limits)
        };
        // The CPU pool's work on its lowered threads; the express lane's at normal priority.
        let out = self.cpu.spawn(lane, work).await.ok();
        guard.disarm();
        out.unwrap_or_else(|| {
            tracing::error!("computation panicked");
            Err(Problem::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "the computation failed unexpectedly",
                vec![],
            ))
        })
    }
}

/// Ok unless the value holds a number an answer cannot carry (NaN or infinite): then a
/// 422 naming where, never a `null` the schema does not allow.
pub(crate) fn finite_or_problem<T: Serialize>(value: &T) -> std::result::Result<(), Problem> {
    match crate::ground::finite_answer::first_non_finite(value) {
        None => Ok(()),
        Some(path) => Err(Problem::from(crate::ground::error::Error::invalid(
            path.clone(),
            format!(
                "the result at `{path}` is not a finite number: the input is beyond what the \
                 computation can represent"
            ),
        ))),
    }
}

/// The value as a JSON answer, unless it holds a non-finite number.
pub(crate) fn json_response<T: Serialize>(value: &T) -> std::result::Result<Response, Problem> {
    finite_or_problem(value)?;
    let bytes = serde_json::to_vec(value).map_err(Problem::from)?;
    let mut res = (StatusCode::OK, Body::from(bytes)).into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        axum::http::HeaderValue::from_static("application/json"),
    );
    Ok(res)
}

/// Text answers a call has beside its JSON: (media type, what writes it).
pub type Tables<T> = &'static [(&'static str, fn(&T) -> String)];

/// `value` as the text `render` writes, of `media_type` in UTF-8, checked finite like any
/// answer.
pub(crate) fn text_response<T: Serialize>(
    value: &T,
    media_type: &str,
    render: fn(&T) -> String,
) -> std::result::Result<Response, Problem> {
    finite_or_problem(value)?;
    let mut res = render(value).into_response();
    let ct = format!("{media_type}; charset=utf-8");
    if let Ok(v) = axum::http::HeaderValue::from_str(&ct) {
        res.headers_mut().insert(header::CONTENT_TYPE, v);
    }
    Ok(res)
}

/// The body length the caller declared (`Content-Length`), if readable.
fn declared_length(headers: &HeaderMap) -> Option<usize> {
    headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse().ok())
}

fn timed_out() -> Problem {
    Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "timeout",
        "the request did not finish within the service's time limit; send a shorter \
         trajectory or retry later",
        Vec::new(),
    )
}

fn shutting_down() -> Problem {
    Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "shutting-down",
        "the service is shutting down",
        vec![],
    )
}

fn too_large_or_broken(e: &axum::Error) -> Response {
    // Anywhere in the chain: a decompressed body reports the limit through its decoder.
    let too_large = std::iter::successors(std::error::Error::source(e), |s| s.source())
        .any(|s| s.is::<http_body_util::LengthLimitError>());
    if too_large {
        return Problem::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "too-large",
            "the request body is larger than the service's limit",
            vec![],
        )
        .into_response();
    }
    Problem::new(
        StatusCode::BAD_REQUEST,
        "malformed-request",
        format!("the request body could not be read: {e}"),
        vec![],
    )
    .into_response()
}
