//! The CPU pool: at most `workers` computations at once (checks, charts, jobs), on threads
//! of their own at a lower scheduling priority (`threads`), and an express lane of as many
//! permits for small kinematics at normal priority. A computation holds its worker until it
//! has really stopped, so the pool size is a true bound on the cores in use. The pool also
//! counts who waits for a worker (for `/readyz`) and keeps the pace of recent checks (to
//! refuse one that could not finish in time before it starts).

mod threads;

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio::task::JoinHandle;

use crate::ground::budget::Pace;
use crate::ground::workers::Workers;
pub use threads::{CpuPriority, CpuThreads};

/// Which permits a computation takes, and so where and how it runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lane {
    /// The CPU pool: its lowered threads, a budget that gives way.
    Cpu,
    /// Small kinematics: the main runtime's blocking threads, normal priority.
    Express,
}

/// Why no worker was had.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoWorker {
    /// The deadline came first.
    TimedOut,
    /// The pool is closed (the service is stopping).
    Closed,
}

/// The pool; cheap to clone (every clone is the same pool).
#[derive(Clone)]
pub struct Cpu {
    permits: Arc<Semaphore>,
    express: Arc<Semaphore>,
    workers: usize,
    threads: Arc<CpuThreads>,
    waiting: Arc<AtomicUsize>,
    pace: Arc<Pace>,
}

impl Cpu {
    /// `workers` workers (at least one) whose threads run at `priority`.
    pub fn new(workers: usize, priority: CpuPriority) -> Self {
        let workers = workers.max(1);
        Self {
            permits: Arc::new(Semaphore::new(workers)),
            express: Arc::new(Semaphore::new(workers)),
            workers,
            // A worker's scan may start more threads of its own; jobs share the permits.
            threads: Arc::new(CpuThreads::new(workers + 2, priority)),
            waiting: Arc::new(AtomicUsize::new(0)),
            pace: Arc::new(Pace::default()),
        }
    }

    /// A worker of `lane`, waited for until `deadline` (None: as long as it takes); the
    /// wait is counted in `waiting` however it ends (a worker, the deadline, the future
    /// dropped because its request timed out or its client went away).
    pub async fn worker(
        &self,
        lane: Lane,
        deadline: Option<Instant>,
    ) -> Result<OwnedSemaphorePermit, NoWorker> {
        let queued = Instant::now();
        let permits = match lane {
            Lane::Cpu => &self.permits,
            Lane::Express => &self.express,
        };
        let permit = {
            let _waiting = Waiting::enter(&self.waiting);
            let acquire = permits.clone().acquire_owned();
            match deadline {
                Some(d) => tokio::time::timeout_at(d.into(), acquire).await,
                None => Ok(acquire.await),
            }
        };
        metrics::histogram!("hexguard_cpu_pool_wait_seconds").record(queued.elapsed());
        match permit {
            Err(_) => Err(NoWorker::TimedOut),
            Ok(Err(_)) => Err(NoWorker::Closed),
            Ok(Ok(p)) => Ok(p),
        }
    }

    /// Run `f` on `lane`'s threads: the lowered ones for the CPU pool, the runtime's
    /// blocking pool for the express lane.
    pub fn spawn<F, R>(&self, lane: Lane, f: F) -> JoinHandle<R>
    where
        F: FnOnce() -> R + Send + 'static,
        R: Send + 'static,
    {
        match lane {
            Lane::Cpu => self.threads.spawn(f),
            Lane::Express => tokio::task::spawn_blocking(f),
        }
    }

    /// Where a computation that holds a worker borrows more: the pool's free permits.
    pub fn extra_workers(&self) -> Workers {
        Workers::from_pool(self.permits.clone(), self.workers)
    }

    pub fn pace(&self) -> &Arc<Pace> {
        &self.pace
    }

    /// Workers in all.
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// Workers busy now.
    pub fn busy(&self) -> usize {
        self.workers - self.permits.available_permits().min(self.workers)
    }

    /// Computations waiting for a worker now.
    pub fn waiting(&self) -> usize {
        self.waiting.load(Ordering::Relaxed)
    }
}

/// One computation counted in `waiting` while this lives.
struct Waiting<'a>(&'a AtomicUsize);

impl<'a> Waiting<'a> {
    fn enter(count: &'a AtomicUsize) -> Self {
        count.fetch_add(1, Ordering::Relaxed);
        Waiting(count)
    }
}

impl Drop for Waiting<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<Cpu>();
};
