//! The time budget of one computation: a deadline, and a flag its caller raises when nobody
//! waits for the answer any more (the HTTP request timed out or its client went away). Every
//! long loop polls it, so abandoned work stops within a few milliseconds and frees its core.

use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crate::ground::error::{Error, Result};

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
    /// What work has cost lately, to refuse what cannot finish in time before it starts.
    pace: Option<Arc<Pace>>,
}

/// A kind of work whose cost grows with its size, as `Pace` learns it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// Samples of a check without forces (trajectory and kinematic monitors).
    Samples,
    /// Samples of a check with forces (inverse dynamics, force distribution, supports).
    SamplesWithForces,
}

/// What each kind of work has cost per unit lately (s), learned from the work that
/// finished: a moving average over large runs only (below `Pace::MIN_UNITS` the fixed cost
/// of a call dominates and would overstate the rate).
#[derive(Debug, Default)]
pub struct Pace {
    /// f64 bits of the seconds per unit, per `Work`; 0 until learned.
    per_unit_s: [AtomicU64; 2],
}

impl Pace {
    /// Runs smaller than this are neither learned from nor refused.
    pub const MIN_UNITS: u64 = 10_000;
    /// Weight of the newest run in the average.
    const WEIGHT: f64 = 0.3;

    fn slot(&self, work: Work) -> &AtomicU64 {
        &self.per_unit_s[work as usize]
    }

    /// The expected time of `units` of `work` (None: not learned yet, or too small to say).
    pub fn estimate(&self, work: Work, units: u64) -> Option<Duration> {
        let rate = f64::from_bits(self.slot(work).load(Ordering::Relaxed));
        (units >= Self::MIN_UNITS && rate > 0.0)
            .then(|| Duration::from_secs_f64(rate * units as f64))
    }

    /// `units` of `work` took `spent`.
    pub fn learn(&self, work: Work, units: u64, spent: Duration) {
        if units < Self::MIN_UNITS {
            return;
        }
        let x = spent.as_secs_f64() / units as f64;
        let slot = self.slot(work);
        let old = f64::from_bits(slot.load(Ordering::Relaxed));
        let new = if old > 0.0 {
            old + Self::WEIGHT * (x - old)
        } else {
            x
        };
        slot.store(new.to_bits(), Ordering::Relaxed);
    }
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
            pace: None,
        }
    }

    /// The same budget, refusing work that `pace` expects to outlast it (`afford`).
    pub(crate) fn with_pace(mut self, pace: Arc<Pace>) -> Self {
        self.pace = Some(pace);
        self
    }

    /// Ok unless what is left of the budget is shorter than the time `units` of `work`
    /// are expected to take (`Unaffordable` then: refused before it starts, rather than
    /// cancelled halfway with its core's time lost).
    pub fn afford(&self, work: Work, units: u64) -> Result<()> {
        let (Some(deadline), Some(pace)) = (self.deadline, &self.pace) else {
            return Ok(());
        };
        let Some(needed) = pace.estimate(work, units) else {
            return Ok(());
        };
        let left = deadline.saturating_duration_since(Instant::now());
        if needed > left {
            return Err(Error::Unaffordable {
                needed_s: needed.as_secs_f64(),
                left_s: left.as_secs_f64(),
            });
        }
        Ok(())
    }

    /// `units` of `work` took `spent` (for the next `afford`).
    pub fn learn(&self, work: Work, units: u64, spent: Duration) {
        if let Some(p) = &self.pace {
            p.learn(work, units, spent);
        }
    }

    /// A part of this budget: `fraction` of what is left of it from now (all of it without a
    /// deadline), with the same cancellation, progress and pace. Its deadline passing ends
    /// the part's work only, and the rest of this budget is still there for the answer.
    pub fn share(&self, fraction: f64) -> Self {
        let mut part = self.clone();
        if let Some(d) = self.deadline {
            let now = Instant::now();
            let left = d
                .saturating_duration_since(now)
                .mul_f64(fraction.clamp(0.0, 1.0));
            part.deadline = Some(now + left);
            part.total_s = left.as_secs_f64();
        }
        part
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
        // 80 intervals (20 ms): a thread descheduled for some of them (a loaded machine)
        // still sees two or more.
        let (n, spent) = yields_while_polling(&b, 80 * GIVE_WAY_EVERY);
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
    fn work_that_cannot_finish_in_time_is_refused_before_it_starts() {
        let pace = Arc::new(Pace::default());
        let b = Budget::from(Instant::now(), Duration::from_secs(1)).with_pace(pace.clone());
        assert!(
            b.afford(Work::Samples, 1_000_000).is_ok(),
            "nothing learned yet"
        );
        pace.learn(Work::Samples, 100, Duration::from_secs(100));
        assert!(
            b.afford(Work::Samples, 1_000_000).is_ok(),
            "small runs teach nothing"
        );
        // 10 us a sample: 60 000 samples take 0.6 s, 200 000 take 2 s.
        pace.learn(Work::Samples, 100_000, Duration::from_secs(1));
        assert!(b.afford(Work::Samples, 60_000).is_ok());
        assert!(matches!(
            b.afford(Work::Samples, 200_000),
            Err(Error::Unaffordable { needed_s, left_s }) if needed_s > 1.9 && left_s <= 1.0
        ));
        assert!(
            b.afford(Work::SamplesWithForces, 200_000).is_ok(),
            "its own rate"
        );
        assert!(
            b.afford(Work::Samples, 9_999).is_ok(),
            "too small to refuse"
        );
        pace.learn(Work::Samples, 100_000, Duration::from_secs(2));
        let rate = pace.estimate(Work::Samples, 100_000).unwrap().as_secs_f64();
        assert!((rate - 1.3).abs() < 1e-9, "moving average: {rate}");
        let unpaced = Budget::from(Instant::now(), Duration::from_secs(1));
        assert!(unpaced.afford(Work::Samples, 1 << 40).is_ok());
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
