//! The time budget of one computation: a deadline, and a flag its caller raises when nobody
//! waits for the answer any more (the HTTP request timed out or its client went away). Every
//! long loop polls it, so abandoned work stops within a few milliseconds and frees its core.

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
}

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
        }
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
        match self.deadline {
            Some(d) if Instant::now() > d => Err(Error::DeadlineExceeded {
                budget_s: self.total_s,
            }),
            _ => Ok(()),
        }
    }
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
