//! More than one core for one request: independent evaluations (the poses of a workspace
//! scan, the frequencies of an amplitude chart, the searches of the advice) split across
//! CPU workers, each with its own workspace. The service's workers are one pool: a request
//! that already holds one takes more only if they are free at that moment, and gives them
//! back when its work ends, so that the pool size stays a true bound on the cores in use.
//! Every item is computed on its own, so the answer does not depend on how many workers
//! shared it.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::ground::budget::Budget;
use crate::ground::error::Result;

/// Where extra workers come from.
#[derive(Debug, Clone)]
pub struct Workers {
    /// The service's pool (its permits), or none: a fixed count (the CLI, tests).
    pool: Option<Arc<tokio::sync::Semaphore>>,
    /// A share of the pool that this computation's class may hold at most (the jobs'
    /// half): an extra worker takes a permit of it as well as one of the pool.
    quota: Option<Arc<tokio::sync::Semaphore>>,
    /// Most workers one computation uses, its own included.
    max: usize,
}

impl Default for Workers {
    fn default() -> Self {
        Self::fixed(1)
    }
}

/// Extra workers taken from the pool (and from the quota); given back when dropped.
#[derive(Debug)]
pub struct Share {
    pub count: usize,
    _permits: Option<tokio::sync::OwnedSemaphorePermit>,
    _quota: Option<tokio::sync::OwnedSemaphorePermit>,
}

impl Workers {
    /// `n` workers, no pool to share (at least one).
    pub fn fixed(n: usize) -> Self {
        Self {
            pool: None,
            quota: None,
            max: n.max(1),
        }
    }

    /// As many cores as the machine has.
    pub fn all_cores() -> Self {
        Self::fixed(std::thread::available_parallelism().map_or(1, |n| n.get()))
    }

    /// Up to `max` workers of `pool`, one of them the caller's own (already held).
    pub fn from_pool(pool: Arc<tokio::sync::Semaphore>, max: usize) -> Self {
        Self {
            pool: Some(pool),
            quota: None,
            max: max.max(1),
        }
    }

    /// The same, each extra worker also taking a permit of `quota` (whose permits the
    /// caller's class shares; the caller holds one already for its own worker).
    pub fn within_quota(mut self, quota: Arc<tokio::sync::Semaphore>) -> Self {
        self.quota = Some(quota);
        self
    }

    /// The workers available now, for at most `wanted` items: the caller's own and the
    /// extra permits free at this moment (never waits).
    pub fn take(&self, wanted: usize) -> Share {
        let want = self.max.min(wanted).max(1);
        let Some(pool) = &self.pool else {
            return Share {
                count: want,
                _permits: None,
                _quota: None,
            };
        };
        for extra in (1..want).rev() {
            let quota = match &self.quota {
                None => None,
                Some(q) => match q.clone().try_acquire_many_owned(extra as u32) {
                    Ok(p) => Some(p),
                    Err(_) => continue,
                },
            };
            if let Ok(p) = pool.clone().try_acquire_many_owned(extra as u32) {
                return Share {
                    count: extra + 1,
                    _permits: Some(p),
                    _quota: quota,
                };
            }
        }
        Share {
            count: 1,
            _permits: None,
            _quota: None,
        }
    }
}

/// `f` on every item, in parallel on the workers available, each worker with the workspace
/// `init` makes; results in the items' order. Stops at the first error (or when `budget`
/// runs out: `f` should poll it).
pub fn map<T, W, R>(
    items: &[T],
    workers: &Workers,
    budget: &Budget,
    init: impl Fn() -> W + Sync,
    f: impl Fn(&mut W, &T) -> Result<R> + Sync,
) -> Result<Vec<R>>
where
    T: Sync,
    R: Send,
{
    let share = workers.take(items.len());
    if share.count <= 1 {
        let mut w = init();
        return items
            .iter()
            .map(|it| {
                budget.check()?;
                f(&mut w, it)
            })
            .collect();
    }
    let next = AtomicUsize::new(0);
    let mut parts: Vec<Result<Vec<(usize, R)>>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..share.count)
            .map(|_| {
                s.spawn(|| {
                    let mut w = init();
                    let mut out = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(it) = items.get(i) else { break };
                        budget.check()?;
                        out.push((i, f(&mut w, it)?));
                    }
                    Ok(out)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    let mut all = Vec::with_capacity(items.len());
    for p in parts.drain(..) {
        all.extend(p?);
    }
    all.sort_by_key(|(i, _)| *i);
    Ok(all.into_iter().map(|(_, r)| r).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_answer_does_not_depend_on_the_workers() {
        let items: Vec<u64> = (0..1000).collect();
        let run = |n| {
            map(
                &items,
                &Workers::fixed(n),
                &Budget::unlimited(),
                || 0u64,
                |calls, x| {
                    *calls += 1;
                    Ok(x * x + 1)
                },
            )
            .unwrap()
        };
        assert_eq!(run(1), run(4));
        assert_eq!(run(3)[999], 999 * 999 + 1);
    }

    #[test]
    fn a_pool_lends_only_what_is_free() {
        let pool = Arc::new(tokio::sync::Semaphore::new(3));
        let own = pool.clone().try_acquire_owned().unwrap();
        let w = Workers::from_pool(pool.clone(), 8);
        let share = w.take(100);
        assert_eq!(share.count, 3, "its own and the two free");
        assert_eq!(w.take(100).count, 1, "none left to lend");
        drop(share);
        assert_eq!(pool.available_permits(), 2);
        drop(own);
    }

    #[test]
    fn a_quota_bounds_what_a_class_of_work_holds() {
        // Four workers, the jobs' half of them: a job holding one of each takes one more.
        let pool = Arc::new(tokio::sync::Semaphore::new(4));
        let quota = Arc::new(tokio::sync::Semaphore::new(2));
        let _own = pool.clone().try_acquire_owned().unwrap();
        let _slot = quota.clone().try_acquire_owned().unwrap();
        let w = Workers::from_pool(pool.clone(), 8).within_quota(quota.clone());
        let share = w.take(100);
        assert_eq!(share.count, 2, "its own and one within the quota");
        assert_eq!(pool.available_permits(), 2, "two left for requests");
        assert_eq!(w.take(100).count, 1, "the quota is used up");
        drop(share);
        assert_eq!(
            (pool.available_permits(), quota.available_permits()),
            (3, 1)
        );
    }
}
