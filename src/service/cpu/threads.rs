//! The threads the CPU pool's work runs on: a blocking pool of their own (a tokio runtime
//! that only lends its blocking threads), each thread lowered in scheduling priority when it
//! starts (nice 10 by default). When a core is contended, the threads that read requests
//! and answer cheap calls (the runtime's workers, the express lane, the probes: normal
//! priority) run first, and the site's other processes (a motion console) before the
//! service's long checks. The CPU pool's permits still bound how many run; the budget's
//! polls hand the core over (`Budget::giving_way`), since the kernel may not preempt.
//!
//! A thread cannot raise its priority back without privileges, which is why the lowered
//! threads are a pool apart rather than the main runtime's blocking threads.

use tokio::runtime::{Builder, Runtime};
use tokio::task::JoinHandle;

/// How the CPU pool's threads are scheduled against the rest of the service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CpuPriority {
    /// A nice increment over the process's own: 0 (as the rest) to 19 (the lowest weight,
    /// 1.5 % of a nice-0 thread's).
    Nice(u8),
    /// Linux's SCHED_IDLE: runs only when no normal thread wants the core.
    Idle,
}

impl std::str::FromStr for CpuPriority {
    type Err = String;

    /// `idle`, or a nice increment from 0 to 19.
    fn from_str(text: &str) -> Result<Self, String> {
        let text = text.trim();
        if text.eq_ignore_ascii_case("idle") {
            return Ok(Self::Idle);
        }
        match text.parse::<u8>() {
            Ok(n) if n <= 19 => Ok(Self::Nice(n)),
            _ => Err(format!(
                "must be 'idle' or a nice increment from 0 to 19, got '{text}'"
            )),
        }
    }
}

impl std::fmt::Display for CpuPriority {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Nice(n) => write!(f, "{n}"),
            Self::Idle => f.write_str("idle"),
        }
    }
}

/// The CPU pool's threads; gone with the service.
pub struct CpuThreads {
    /// None when it could not start: the work then runs on the main runtime's blocking pool.
    runtime: Option<Runtime>,
}

impl std::fmt::Debug for CpuThreads {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CpuThreads").finish_non_exhaustive()
    }
}

impl CpuThreads {
    /// Up to `threads` threads at `priority`. If the runtime cannot start (no threads left),
    /// the work runs on the main runtime's blocking pool, at normal priority.
    pub fn new(threads: usize, priority: CpuPriority) -> Self {
        let runtime = Builder::new_current_thread()
            .thread_name("hexguard-cpu")
            .max_blocking_threads(threads.max(1))
            .on_thread_start(move || lower(priority))
            .build()
            .inspect_err(|e| tracing::warn!(error = %e, "the CPU pool runs at normal priority"))
            .ok();
        Self { runtime }
    }

    /// Run `f` on one of the threads.
    pub fn spawn<F, R>(&self, f: F) -> JoinHandle<R>
    where
        F: FnOnce() -> R + Send + 'static,
        R: Send + 'static,
    {
        match &self.runtime {
            Some(rt) => rt.spawn_blocking(f),
            None => tokio::task::spawn_blocking(f),
        }
    }
}

impl Drop for CpuThreads {
    /// Dropping a runtime waits for its threads, which an async context must not do: the
    /// threads are let go instead (work still running stops on its cancelled budget).
    fn drop(&mut self) {
        if let Some(rt) = self.runtime.take() {
            rt.shutdown_background();
        }
    }
}

/// Lower the calling thread (threads it starts inherit it). Failure is logged, not fatal:
/// the work is the same, only its scheduling order differs.
#[cfg(target_os = "linux")]
fn lower(priority: CpuPriority) {
    // SAFETY: the calls act on the calling thread (who = 0) and read only their arguments.
    let rc = unsafe {
        match priority {
            CpuPriority::Nice(0) => 0,
            CpuPriority::Nice(n) => {
                // Relative to the process's own (a service started under `nice` stays below).
                let now = libc::getpriority(libc::PRIO_PROCESS, 0);
                libc::setpriority(libc::PRIO_PROCESS, 0, (now + i32::from(n)).min(19))
            }
            CpuPriority::Idle => {
                let param = libc::sched_param { sched_priority: 0 };
                libc::sched_setscheduler(0, libc::SCHED_IDLE, &param)
            }
        }
    };
    if rc != 0 {
        let e = std::io::Error::last_os_error();
        tracing::warn!(error = %e, ?priority, "a CPU thread keeps normal priority");
    }
}

#[cfg(not(target_os = "linux"))]
fn lower(_priority: CpuPriority) {}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    fn nice_of_this_thread() -> i32 {
        // SAFETY: reads the calling thread's nice value.
        unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) }
    }

    fn policy_of_this_thread() -> i32 {
        // SAFETY: reads the calling thread's policy.
        unsafe { libc::sched_getscheduler(0) }
    }

    #[test]
    fn priorities_parse_and_print_alike() {
        for text in ["idle", "0", "7", "19"] {
            let p: CpuPriority = text.parse().unwrap();
            assert_eq!(p.to_string(), text);
        }
        assert_eq!(" IDLE ".parse(), Ok(CpuPriority::Idle));
        for bad in ["20", "-1", "", "low", "1.5"] {
            assert!(bad.parse::<CpuPriority>().is_err(), "{bad}");
        }
    }

    #[tokio::test]
    async fn the_threads_run_lowered_and_the_caller_does_not() {
        let before = nice_of_this_thread();
        let threads = CpuThreads::new(2, CpuPriority::Nice(7));
        let nice = threads.spawn(nice_of_this_thread).await.unwrap();
        assert_eq!(nice, (before + 7).min(19));
        assert_eq!(nice_of_this_thread(), before);
        // Threads started from a lowered thread (the workers of a scan) inherit it.
        let inherited = threads
            .spawn(|| std::thread::spawn(nice_of_this_thread).join().unwrap())
            .await
            .unwrap();
        assert_eq!(inherited, nice);
    }

    #[tokio::test]
    async fn idle_threads_are_sched_idle() {
        let threads = CpuThreads::new(1, CpuPriority::Idle);
        let policy = threads.spawn(policy_of_this_thread).await.unwrap();
        assert_eq!(policy, libc::SCHED_IDLE);
        assert_eq!(policy_of_this_thread(), libc::SCHED_OTHER);
        // Dropped inside an async context without a panic.
        drop(threads);
    }
}
