//! The time budget of one computation: a deadline, and a flag its caller raises when nobody
//! waits for the answer any more (the HTTP request timed out or its client went away). Every
//! long loop polls it, so abandoned work stops within a few milliseconds and frees its core.

use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// When a computation must give up. Cheap to clone; `check` costs one clock read and one
/// atomic load.
#[derive(Debug, Clone, Default)]
pub struct Budget {
    deadline: Option<Instant>,
    /// The whole budget (s), for the message.
    total_s: f64,
    cancel: Option<Arc<AtomicBool>>,
    /// Where long loops count the work they do, for whoever watches (a progress bar, a job).
    progress: Option<Arc<Progress>>,
    /// Offer the core to other threads at most every `GIVE_WAY_EVERY` (the service's CPU
    /// pool; see `give_way`).
    give_way: bool,
}

/// How often a computation that gives way offers its core. The kernel does not always
/// preempt a busy thread when one of higher priority wakes on its core: measured here
/// (Linux 6.18, preempt=none, 250 Hz, `perf sched`), a SCHED_IDLE check ran on for up to
/// 2 ms, to its tick, beside a runnable request thread. A yield at a poll point hands the
/// core over within this interval instead. Cost and effect: docs/performance.md.
pub const GIVE_WAY_EVERY: Duration = Duration::from_micros(250);

/// Work announced and done, in units the loops choose (samples checked, poses evaluated):
/// `total` grows as work is announced, so `done / total` is the fraction of what is known.
#[derive(Debug, Default)]
pub struct Progress {
    total: AtomicU64,
    done: AtomicU64,
}

impl Progress {
    /// (done, total) so far.
    pub fn get(&self) -> (u64, u64) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

impl Budget {
    /// No deadline, no cancellation (the CLI, tests, benchmarks).
    pub fn unlimited() -> Self {
        Self::default()
    }

    /// A budget of `total` that started at `start` (a request's arrival).
    pub fn from(start: Instant, total: Duration) -> Self {
        Self {
            deadline: Some(start + total),
            total_s: total.as_secs_f64(),
            cancel: None,
            progress: None,
            give_way: false,
        }
    }

    /// The same budget, its polls also offering the core to other threads now and then.
    pub(crate) fn giving_way(mut self) -> Self {
        self.give_way = true;
        self
    }

    /// The same budget, counting its work in `progress`.
    pub fn with_progress(mut self, progress: Arc<Progress>) -> Self {
        self.progress = Some(progress);
        self
    }

    /// Announce `units` more work to come.
    #[inline]
    pub fn announce(&self, units: u64) {
        if let Some(p) = &self.progress {
            p.total.fetch_add(units, Ordering::Relaxed);
        }
    }

    /// Count `units` of work done.
    #[inline]
    pub fn advance(&self, units: u64) {
        if let Some(p) = &self.progress {
            p.done.fetch_add(units, Ordering::Relaxed);
        }
    }

    /// The same budget, also ended by `flag` becoming true.
    pub(crate) fn with_cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// Ok while the budget lasts; `DeadlineExceeded` past the deadline, `Cancelled` once the
    /// caller gave up.
    #[inline]
    pub fn check(&self) -> Result<()> {
        if self
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            return Err(Error::Cancelled);
        }
        if self.deadline.is_none() && !self.give_way {
            return Ok(());
        }
        let now = Instant::now();
        if self.give_way {
            give_way(now);
        }
        match self.deadline {
            Some(d) if now > d => Err(Error::DeadlineExceeded {
                budget_s: self.total_s,
            }),
            _ => Ok(()),
        }
    }
}

/// Yield the core (`sched_yield`) if this thread has not for `GIVE_WAY_EVERY`: the
/// scheduler then runs a waiting thread of higher priority at once, or this one again.
fn give_way(now: Instant) {
    thread_local! {
        static LAST: Cell<Option<Instant>> = const { Cell::new(None) };
    }
    LAST.with(|last| match last.get() {
        Some(t) if now.saturating_duration_since(t) < GIVE_WAY_EVERY => {}
        _ => {
            std::thread::yield_now();
            last.set(Some(now));
            #[cfg(test)]
            tests::YIELDS.with(|n| n.set(n.get() + 1));
        }
    });
}

/// Raises its flag when dropped, unless disarmed: held by the future that waits for the
/// work, so that dropping that future (a timeout, a closed connection) cancels the work.
#[derive(Debug)]
pub struct CancelOnDrop {
    flag: Arc<AtomicBool>,
    armed: bool,
}

impl CancelOnDrop {
    pub fn new() -> (Self, Arc<AtomicBool>) {
        let flag = Arc::new(AtomicBool::new(false));
        (
            Self {
                flag: flag.clone(),
                armed: true,
            },
            flag,
        )
    }

    /// The work finished: nothing to cancel.
    pub(crate) fn disarm(mut self) {
        self.armed = false;
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if self.armed {
            self.flag.store(true, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        pub(super) static YIELDS: Cell<u64> = const { Cell::new(0) };
    }

    /// Poll `b` for `span`, and count the yields of this thread meanwhile.
    fn yields_while_polling(b: &Budget, span: Duration) -> (u64, Duration) {
        let before = YIELDS.with(Cell::get);
        let start = Instant::now();
        while start.elapsed() < span {
            b.check().unwrap();
        }
        (YIELDS.with(Cell::get) - before, start.elapsed())
    }

    #[test]
    fn a_giving_way_budget_yields_once_per_interval() {
        let b = Budget::from(Instant::now(), Duration::from_secs(60)).giving_way();
        let (n, spent) = yields_while_polling(&b, 4 * GIVE_WAY_EVERY);
        let most = (spent.as_secs_f64() / GIVE_WAY_EVERY.as_secs_f64()).floor() as u64 + 1;
        assert!(n >= 2, "{n} yields in {spent:?}");
        assert!(n <= most, "{n} yields in {spent:?}, at most {most}");
        for quiet in [
            Budget::unlimited(),
            Budget::from(Instant::now(), Duration::from_secs(60)),
        ] {
            assert_eq!(yields_while_polling(&quiet, GIVE_WAY_EVERY * 2).0, 0);
        }
    }

    #[test]
    fn deadline_and_cancel_end_the_budget() {
        assert!(Budget::unlimited().check().is_ok());
        let past = Budget::from(
            Instant::now() - Duration::from_secs(2),
            Duration::from_secs(1),
        );
        assert!(matches!(
            past.check(),
            Err(Error::DeadlineExceeded { budget_s }) if budget_s == 1.0
        ));
        let (guard, flag) = CancelOnDrop::new();
        let b = Budget::from(Instant::now(), Duration::from_secs(60)).with_cancel(flag);
        assert!(b.check().is_ok());
        drop(guard);
        assert!(matches!(b.check(), Err(Error::Cancelled)));
        let (guard, flag) = CancelOnDrop::new();
        let b = Budget::unlimited().with_cancel(flag);
        guard.disarm();
        assert!(b.check().is_ok(), "a disarmed guard cancels nothing");
    }
}
