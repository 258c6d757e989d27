//! The runner of check jobs: it claims queued jobs from the database (a lease, renewed by a
//! heartbeat every second from the claim on), runs each on a CPU worker with a budget of its
//! own (`--job-timeout-s`, from when it starts), and finishes it with its report and, when
//! asked, its record in one transaction. The HTTP routes of the jobs are `api::jobs`.
//!
//! Policy: jobs use the same CPU workers as synchronous requests, at most half of them at
//! once (at least one), in every phase, so a long screening never holds every core. A
//! replica that dies leaves its jobs `running` with a stopped heartbeat; once the lease
//! (`--job-lease-s`, 15 s) has run out any replica puts them back in the queue and they run
//! again (a check has no side effects, so a re-run gives the same report), up to
//! `MAX_ATTEMPTS`; then they fail with the reason.

use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use crate::ground::budget::{Budget, CancelOnDrop, Progress};
use crate::ground::error::Error;
use crate::service::cpu::{Cpu, Lane};
use crate::service::problem::Problem;
use crate::service::requests::{self, CallContext, Catalog, Services};
use crate::service::screening::Outcome;
use crate::service::store::{Finished, Job};
use crate::service::store_services::{StoreServices, log_record};

/// A running job's heartbeat is this old: its replica is gone (the default lease).
pub const LEASE: Duration = Duration::from_secs(15);
/// Runs of one job before it is given up.
const MAX_ATTEMPTS: i64 = 3;
const HEARTBEAT: Duration = Duration::from_secs(1);
/// How often an idle runner asks for a queued job.
const IDLE_POLL: Duration = Duration::from_millis(200);
/// How often at most while the storage fails.
const FAILING_POLL: Duration = Duration::from_secs(5);

/// What the jobs may use.
#[derive(Debug, Clone)]
pub struct JobConfig {
    pub timeout: Duration,
    pub max_open: usize,
    pub parallel: usize,
    /// This process's name in the jobs table: unique among the replicas.
    pub replica: String,
    pub lease: Duration,
}

/// `NAME-xxxxxxxx`: the configured name (else the host's) and a random suffix, so that two
/// processes given one name still hold distinct leases.
pub(crate) fn replica_name(configured: Option<&str>) -> String {
    let host = std::fs::read_to_string("/etc/hostname").unwrap_or_default();
    let base = configured.unwrap_or(host.trim());
    let base = if base.is_empty() { "hexguard" } else { base };
    let suffix = uuid::Uuid::new_v4().simple().to_string();
    format!(
        "{}-{}",
        crate::ground::error::truncate(base, 48),
        &suffix[..8]
    )
}

/// What the runner works with: the database, the CPU pool, the jobs' configuration and the
/// size limits of every call.
pub struct Runner {
    pub services: Arc<StoreServices>,
    pub cpu: Cpu,
    pub config: JobConfig,
    pub limits: CallContext,
}

/// Start the runner: it claims queued jobs while fewer than `parallel` run here, and puts
/// jobs of stopped replicas back in the queue. A job holds one of the `parallel` slots
/// from its claim to its end, and every extra worker it borrows takes a slot too: the jobs
/// of a replica never hold more than `parallel` CPU workers, in any phase.
pub fn spawn(runner: Runner) -> tokio::task::JoinHandle<()> {
    let runner = Arc::new(runner);
    tokio::spawn(async move {
        let s = runner.services.clone();
        let slots = Arc::new(tokio::sync::Semaphore::new(runner.config.parallel));
        let lease = runner.config.lease;
        let sweep_every = (lease / 3).min(Duration::from_secs(5));
        let mut last_sweep = Instant::now() - lease;
        let mut idle = IDLE_POLL;
        loop {
            if last_sweep.elapsed() >= sweep_every {
                last_sweep = Instant::now();
                let stale = SystemTime::now() - lease;
                let before = humantime::format_rfc3339_micros(stale).to_string();
                if let Ok((requeued, failed)) = s.store.recover(&before, MAX_ATTEMPTS).await
                    && requeued + failed > 0
                {
                    tracing::warn!(requeued, failed, "jobs of a stopped replica recovered");
                }
            }
            let Ok(slot) = slots.clone().acquire_owned().await else {
                return;
            };
            match s.store.claim(&runner.config.replica).await {
                Ok(Some(job)) => {
                    idle = IDLE_POLL;
                    let st = runner.clone();
                    let quota = slots.clone();
                    tokio::spawn(async move {
                        run_job(st, job, quota).await;
                        drop(slot);
                    });
                }
                Ok(None) => {
                    drop(slot);
                    idle = IDLE_POLL;
                    tokio::time::sleep(idle).await;
                }
                Err(_) => {
                    // The storage fails: ask it less often until it answers again.
                    drop(slot);
                    idle = (idle * 2).min(FAILING_POLL);
                    tokio::time::sleep(idle).await;
                }
            }
        }
    })
}

/// Run one claimed job to its end (`run_claimed`), every log line of it, on the CPU pool
/// too, in a span with the job's id, its attempt and who submitted it.
async fn run_job(state: Arc<Runner>, job: Job, quota: Arc<tokio::sync::Semaphore>) {
    use tracing::Instrument;
    let span = tracing::info_span!(
        "job",
        job = %job.id,
        attempt = job.attempts,
        replica = %state.config.replica,
        caller = job.requester.as_deref().unwrap_or("-"),
    );
    run_claimed(state, job, quota).instrument(span).await;
}

/// Run one claimed job to its end: done (report, and record in the same transaction),
/// failed (problem), or stopped when cancelled. The lease is renewed from the claim on,
/// while the job waits for a CPU worker too, so a busy replica keeps its jobs.
async fn run_claimed(state: Arc<Runner>, job: Job, quota: Arc<tokio::sync::Semaphore>) {
    let s = state.services.clone();
    let replica = state.config.replica.clone();
    let started = Instant::now();
    let (guard, flag) = CancelOnDrop::new();
    let progress = Arc::new(Progress::default());
    let work = compute_job(&state, &job, flag.clone(), progress.clone(), quota);
    tokio::pin!(work);
    let outcome = loop {
        tokio::select! {
            done = &mut work => break done,
            _ = tokio::time::sleep(HEARTBEAT) => {
                let (d, t) = progress.get();
                if !s.store.heartbeat(&job.id, &replica, d, t).await.unwrap_or(true) {
                    // Cancelled, or taken back: stop, whether running or still waiting.
                    flag.store(true, std::sync::atomic::Ordering::Relaxed);
                }
            }
        }
    };
    guard.disarm();
    // A panic in the computation: the same problem as any other defect's.
    let outcome = outcome.unwrap_or_else(|_| {
        Err(Error::Internal(
            "the computation failed unexpectedly".into(),
        ))
    });
    let (outcome, row) = match outcome {
        Ok((done, row)) => (Ok(done), row),
        Err(Error::Cancelled) => {
            metrics::counter!("hexguard_jobs_finished_total", "state" => "cancelled").increment(1);
            return;
        }
        Err(e) => {
            let spent = started.elapsed().as_secs_f64();
            let row = (job.name.as_ref()).map(|n| row_json(&Outcome::failed(n.clone(), &e, spent)));
            let problem = serde_json::to_string(&Problem::from(e)).unwrap_or_default();
            (Err(problem), row)
        }
    };
    let recorded = match &outcome {
        Ok(Finished {
            record: Some(r), ..
        }) => Some(r.summary.clone()),
        _ => None,
    };
    let state_label = if outcome.is_ok() { "done" } else { "failed" };
    match s.store.finish(&job.id, &replica, outcome, row).await {
        Ok(true) => {
            metrics::counter!("hexguard_jobs_finished_total", "state" => state_label).increment(1);
            tracing::info!(state = state_label, "job finished");
            if let Some(r) = recorded {
                log_record(&r);
            }
        }
        Ok(false) => tracing::info!("job was cancelled"),
        Err(e) => tracing::error!(error = %e, "job result not stored"),
    }
}

/// What a job computes: its report as JSON, its record (when asked) and its row of a
/// screening (JSON, for a file of one), once a CPU worker is free; `Err` of the outer
/// result when the computation panicked. Cancelled (by `cancel`) while it waits as well as
/// while it runs.
async fn compute_job(
    state: &Runner,
    job: &Job,
    cancel: Arc<std::sync::atomic::AtomicBool>,
    progress: Arc<Progress>,
    quota: Arc<tokio::sync::Semaphore>,
) -> Result<Result<Computed, Error>, ()> {
    let permit = tokio::select! {
        p = state.cpu.worker(Lane::Cpu, None) => match p {
            Ok(p) => p,
            Err(_) => return Ok(Err(Error::Cancelled)),
        },
        _ = cancelled(cancel.clone()) => return Ok(Err(Error::Cancelled)),
    };
    let limits = CallContext {
        budget: Budget::from(Instant::now(), state.config.timeout)
            .with_cancel(cancel)
            .with_progress(progress)
            .giving_way(),
        workers: state.cpu.extra_workers().within_quota(quota),
        catalog: Catalog {
            services: Some(state.services.clone() as Arc<dyn Services>),
            requester: job.requester.clone(),
        },
        ..state.limits.clone()
    };
    let (request, id, record) = (job.request.clone(), job.id.clone(), job.record);
    let (name, started) = (job.name.clone(), Instant::now());
    let span = tracing::Span::current();
    let work = state.cpu.spawn(Lane::Cpu, move || {
        let _permit = permit;
        let _span = span.entered();
        let req = requests::stored_request(&request, &limits)?;
        let report = requests::check(&req, &limits)?;
        let basis = requests::basis(&report.sources);
        let rec = record.then(|| {
            let mut r = requests::record_of(&req, &report, &limits, Some(id.clone()));
            r.summary.id = uuid::Uuid::new_v4().to_string();
            r.summary.created_at = crate::service::store::now();
            r
        });
        let mut report = report;
        report.record_id = rec.as_ref().map(|r| r.summary.id.clone());
        let spent = started.elapsed().as_secs_f64();
        let row = name.map(|n| row_json(&Outcome::checked(n, &report, spent)));
        let done = Finished {
            report: serde_json::to_string(&report).unwrap_or_default(),
            record: rec,
            basis: Some(basis),
        };
        Ok::<_, Error>((done, row))
    });
    work.await.map_err(drop)
}

/// What a done job leaves, and its screening row (JSON).
type Computed = (Finished, Option<String>);

fn row_json(o: &Outcome) -> String {
    serde_json::to_string(o).unwrap_or_default()
}

/// Resolves once `flag` is raised (polled: the flag is a plain atomic).
async fn cancelled(flag: Arc<std::sync::atomic::AtomicBool>) {
    while !flag.load(std::sync::atomic::Ordering::Relaxed) {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}
