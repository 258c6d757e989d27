//! The connection loop: HTTP/1.1 with a header read timeout (which also closes idle
//! keep-alive connections), a bound on open connections, and a graceful shutdown that
//! ends within its grace period whatever the clients do.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;
use tokio::task::JoinSet;

use super::{AppState, ServiceConfig, app};

/// File descriptors kept free for what the process opens besides connections.
const SPARE_FDS: u64 = 32;

/// Serve until SIGTERM or Ctrl-C, then finish the requests in flight (within the grace
/// period).
pub async fn serve(config: ServiceConfig) -> std::io::Result<()> {
    // Refused before anything is bound or logged as listening.
    refuse_open_without_tokens(&config, config.addr)?;
    let listener = TcpListener::bind(config.addr).await?;
    tracing::info!(addr = %listener.local_addr()?, "hexguard listening");
    serve_on(listener, &config, shutdown_signal()).await
}

/// The connection bound: the configured one, or fewer when the process may not open that
/// many files (so that accepting never fails for want of a descriptor).
fn connection_limit(config: &ServiceConfig) -> usize {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes into the struct it is given and reads nothing else.
    let soft = if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) } == 0 {
        lim.rlim_cur
    } else {
        u64::MAX
    };
    let room = usize::try_from(soft.saturating_sub(SPARE_FDS)).unwrap_or(usize::MAX);
    config.max_connections.min(room).max(1)
}

/// Serve on a bound listener until `shutdown` completes (tests pass their own).
pub async fn serve_on(
    listener: TcpListener,
    config: &ServiceConfig,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let state = open_state(config, listener.local_addr()?).await?;
    let runner = super::jobs::spawn_runner(state.clone());
    let upkeep = spawn_metrics_upkeep(config.metrics);
    let service = TowerToHyperService::new(app(state.clone(), config));
    let limit = connection_limit(config);
    if limit < config.max_connections {
        tracing::warn!(
            configured = config.max_connections,
            limit,
            "the open-file limit bounds the connections below the configured number"
        );
    }
    let slots = Arc::new(Semaphore::new(limit));
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(config.header_read_timeout)
        .keep_alive(true);
    let graceful = GracefulShutdown::new();
    let mut tasks = JoinSet::new();
    tokio::pin!(shutdown);
    loop {
        let (stream, _peer) = tokio::select! {
            _ = &mut shutdown => break,
            accepted = listener.accept() => match accepted {
                Ok(c) => c,
                Err(e) => {
                    // Out of descriptors or a connection reset before accept: wait, go on.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            // Reap finished connections so the set does not grow.
            Some(_) = tasks.join_next(), if !tasks.is_empty() => continue,
        };
        let Ok(slot) = slots.clone().try_acquire_owned() else {
            // Full: close at once rather than leave it in the backlog.
            drop(stream);
            continue;
        };
        let _ = stream.set_nodelay(true);
        let conn = http.serve_connection(TokioIo::new(stream), service.clone());
        let conn = graceful.watch(conn);
        tasks.spawn(async move {
            let _ = conn.await;
            drop(slot);
        });
    }
    state.shutting_down.store(true, Ordering::Relaxed);
    drop(listener);
    tracing::info!(
        connections = tasks.len(),
        grace_s = config.shutdown_grace.as_secs_f64(),
        "shutting down: finishing requests in flight"
    );
    if tokio::time::timeout(config.shutdown_grace, graceful.shutdown())
        .await
        .is_err()
    {
        tracing::warn!(
            connections = tasks.len(),
            "grace period over: closing the connections left"
        );
    }
    // Dropping a connection drops its request's future, which cancels its computation.
    tasks.abort_all();
    while tasks.join_next().await.is_some() {}
    // Jobs still running here go back to the queue for this or another replica to run again
    // (a job that finishes after this is not ours any more: its result is not stored twice).
    runner.abort();
    upkeep.abort();
    release_jobs(&state).await;
    Ok(())
}

/// The state of a service on `addr`: refused off loopback without tokens; the database
/// opened (a bad URL, an unreachable server or a corrupt file is an error here).
async fn open_state(
    config: &ServiceConfig,
    addr: std::net::SocketAddr,
) -> std::io::Result<AppState> {
    refuse_open_without_tokens(config, addr)?;
    let url = config.database.as_deref().unwrap_or("sqlite::memory:");
    let pool_size = u32::try_from(config.cpu_workers.max(1) * 2 + 2).unwrap_or(u32::MAX);
    let store = crate::service::store::Store::open(url, pool_size)
        .await
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    tracing::info!(backend = store.backend, "database open");
    let services = crate::service::store_services::StoreServices::new(
        store,
        tokio::runtime::Handle::current(),
    );
    let state = AppState::new(config).with_services(services);
    Ok(state)
}

/// A non-loopback address without tokens is refused unless the site said it trusts its
/// network (`--insecure-no-auth`).
fn refuse_open_without_tokens(
    config: &ServiceConfig,
    addr: std::net::SocketAddr,
) -> std::io::Result<()> {
    if config.tokens.is_none() && !addr.ip().is_loopback() && !config.insecure_no_auth {
        return Err(std::io::Error::other(format!(
            "refusing to serve on {addr} without tokens: give --tokens FILE (or \
             --insecure-no-auth, on a network you trust)"
        )));
    }
    Ok(())
}

/// Drain the metrics' histograms now and then, scraped or not (they would grow otherwise).
fn spawn_metrics_upkeep(on: bool) -> tokio::task::JoinHandle<()> {
    let handle = if on { super::metrics::handle() } else { None };
    tokio::spawn(async move {
        let Some(h) = handle else { return };
        let mut tick = tokio::time::interval(super::metrics::UPKEEP);
        loop {
            tick.tick().await;
            h.run_upkeep();
        }
    })
}

/// Put this replica's running jobs back in the queue.
async fn release_jobs(state: &AppState) {
    if let Some(s) = state.services() {
        match s.store.release(&state.jobs.replica).await {
            Ok(n) if n > 0 => tracing::info!(jobs = n, "running jobs put back in the queue"),
            Ok(_) => {}
            Err(e) => tracing::warn!(error = %e, "running jobs left to the heartbeat recovery"),
        }
    }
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
    tracing::info!("shutdown signal received");
}
