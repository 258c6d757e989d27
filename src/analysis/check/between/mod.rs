//! What holds between the samples: every leg limit (stroke, speed, acceleration, joint
//! angles) over every step of the motion the check assumes between samples (the analytic
//! definition, or the quintic Hermite interpolant of the samples).
//!
//! Per step, rigorous bounds on the leg's quantities (`bounds`) decide most steps at once;
//! a step whose bound straddles a limit is bisected, branch and bound on the excess, until
//! it is decided (within), a violation is found at some instant (reported with its time, as
//! a violation `between_samples`), or the depth runs out (undecided, with the bound left).
//! docs/certification.md says what is proven and under which assumptions.

mod bounds;
mod coverage;
mod search;
mod singularity;

use std::borrow::Cow;

use crate::ground::budget::Budget;
use crate::ground::error::Result;
use crate::model::kinematics::{self, KinematicsData, LegState};
use crate::model::{Leg, Platform};
use crate::trajectory::Trajectory;
use crate::trajectory::interpolant::Interpolant;

pub use coverage::{Coverage, CoverageLevel, CoverageStatus, QuantityCoverage, Undecided};

use super::intervals::{Sink, ViolationKind};
use super::legs::{LEG_KINDS, LegMonitors, kind_excess, monitored};
use super::tube::{self, Tube};
use bounds::{LegEnclosure, MotionBounds, PointBounds};
pub(super) use coverage::{Findings, LegKindStats};

/// Bisections of one step for one limit: a step is 2^-24 of its length at the deepest.
const MAX_DEPTH: u32 = 24;
/// Evaluations of one step for one limit before it is left undecided.
const MAX_EVALS: usize = 256;
/// Evaluations of the whole search, per step and leg: a noisy export whose every step
/// straddles a limit costs a few times the sampled check, then is left undecided.
const EVALS_PER_STEP_AND_LEG: usize = 4;
/// Once a violation is found, the peak is located to this fraction of its excess.
const PEAK_TOLERANCE: f64 = 1e-3;
/// Steps between two looks at the budget.
const BUDGET_STRIDE: usize = 256;
/// Steps one bound per leg is tried over before each step's own (`Between::block`): long
/// enough to share the work, short enough that one leg near a limit costs little.
const BLOCK_STEPS: usize = 32;

/// A part of a step with the leg's states at both ends.
#[derive(Debug, Clone, Copy)]
struct Node {
    ta: f64,
    sa: LegState,
    tb: f64,
    sb: LegState,
    depth: u32,
}

impl search::Part for Node {
    fn span(&self) -> (f64, f64) {
        (self.ta, self.tb)
    }

    fn depth(&self) -> u32 {
        self.depth
    }
}

/// What a step holds for one limit of one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Outcome {
    Within,
    /// (time, value, excess) of the worst instant found.
    Violated(f64, f64, f64),
    /// (time, the largest bound on the excess left).
    Undecided(f64, f64),
}

/// The per-call workspace of the search between samples.
pub(super) struct Between<'a> {
    model: &'a Platform,
    ip: Interpolant<'a>,
    pinned: bool,
    /// Per leg, the platform joint's distance from the point the pose moves (the platform
    /// origin, or a pivot's centre): the tube's own when there is one.
    arms: Cow<'a, [f64]>,
    /// The tolerance tube every bound and evaluation is widened by, when asked.
    tube: Option<&'a Tube>,
    monitors: Vec<LegMonitors>,
    stats: [LegKindStats; 6],
    stack: Vec<Node>,
    /// The condition number's search.
    singularity: singularity::SingularitySearch,
    /// Evaluations left to the whole search.
    evals_left: usize,
    /// The states of the block being filled (`BLOCK_STEPS + 1`; the first `filled` held).
    ring: Vec<KinematicsData>,
    filled: usize,
    /// Per leg, whether the block's bound decided every limit for all its steps.
    decided: Vec<bool>,
    /// Whether blocks are tried at all (off: every step on its own, as a test compares).
    block_tier: bool,
    /// The samples this search covers, first and last (`part`): the whole trajectory, or
    /// a part of it whose steps another search covers before or after.
    first: usize,
    last: usize,
}

impl<'a> Between<'a> {
    pub fn new(
        model: &'a Platform,
        ip: Interpolant<'a>,
        tube: Option<&'a Tube>,
        angle_unit: &'static str,
        scale: f64,
    ) -> Self {
        let pivot = model.mobility.pivot();
        let arms = tube.map_or_else(|| Cow::Owned(tube::arms(model)), |t| t.arms_m().into());
        let monitors = model
            .legs
            .iter()
            .enumerate()
            .map(|(i, leg)| {
                let mut m = LegMonitors::new(i, leg, angle_unit, scale);
                m.trackers().for_each(|t| t.info.between_samples = true);
                m
            })
            .collect();
        Self {
            model,
            ip,
            pinned: pivot.is_some(),
            arms,
            tube,
            monitors,
            stats: Default::default(),
            stack: Vec::with_capacity(2 * MAX_DEPTH as usize + 2),
            singularity: singularity::SingularitySearch::new(model),
            evals_left: 0,
            ring: (0..=BLOCK_STEPS)
                .map(|_| KinematicsData::new(model))
                .collect(),
            filled: 0,
            decided: vec![false; model.legs.len()],
            block_tier: tier::on(),
            first: 0,
            last: usize::MAX,
        }
    }

    /// The same search over samples `first..=last` only (`first` on a block's boundary, a
    /// multiple of `BLOCK_STEPS`, so that its blocks are those of the whole), for `join`.
    pub fn part(mut self, first: usize, last: usize) -> Self {
        debug_assert_eq!(first % BLOCK_STEPS, 0);
        (self.first, self.last) = (first, last);
        self
    }

    /// Where parts of `n` samples begin: at every multiple of `BLOCK_STEPS` nearest each
    /// of `fractions` of the steps (increasing, in (0, 1)), the first at 0.
    pub fn part_starts(n: usize, fractions: &[f64]) -> Vec<usize> {
        let steps = n.saturating_sub(1);
        let mut starts = vec![0];
        for f in fractions {
            let k = ((f * steps as f64 / BLOCK_STEPS as f64).round() as usize) * BLOCK_STEPS;
            if k > *starts.last().unwrap_or(&0) && k < steps {
                starts.push(k);
            }
        }
        starts
    }

    /// The last sample of this part of `tr`.
    fn last_of(&self, tr: &Trajectory) -> usize {
        self.last.min(tr.len().saturating_sub(1))
    }

    /// Its steps, and whether they end the trajectory (so that its intervals close).
    fn span(&self, tr: &Trajectory) -> (usize, bool) {
        let last = self.last_of(tr);
        (last.saturating_sub(self.first), last + 1 >= tr.len())
    }

    /// Search every step of `tr`; violations found go to `sink`.
    pub fn run(mut self, tr: &Trajectory, budget: &Budget, sink: &mut Sink) -> Result<Self> {
        self.begin(tr);
        let mut cur = KinematicsData::new(self.model);
        for i in self.first..=self.last_of(tr) {
            self.states(tr, i, &mut cur);
            self.visit(tr, i, &mut cur, budget, sink)?;
        }
        self.end(tr, sink);
        Ok(self)
    }

    /// Before the first `visit`: the evaluations the search may spend. A part may spend
    /// what the whole search may: at each of its steps it has at least what one search over
    /// every step would have left there, so it decides at least as much; on one worker the
    /// parts of a search may take up to twice its evaluations.
    pub fn begin(&mut self, tr: &Trajectory) {
        self.evals_left = EVALS_PER_STEP_AND_LEG * tr.len() * self.model.legs.len();
        self.singularity.begin(EVALS_PER_STEP_AND_LEG * tr.len());
    }

    /// Sample `i`'s kinematics with the scaled Jacobian's rows (samples in order, from the
    /// part's first; others are passed over): the steps up to it are searched a block at a
    /// time. The samples' own pass feeds its states here, so that one worker evaluates each
    /// sample once. `kin` is kept (swapped, not copied): it comes back holding an earlier
    /// sample's, for the caller to overwrite; only a part's last sample, which the next
    /// part starts from, is copied.
    pub fn visit(
        &mut self,
        tr: &Trajectory,
        i: usize,
        kin: &mut KinematicsData,
        budget: &Budget,
        sink: &mut Sink,
    ) -> Result<()> {
        let last = self.last_of(tr);
        if i < self.first || i > last {
            return Ok(());
        }
        // Every part's steps, and one more for the whole's last sample: `tr.len()` in all.
        let (steps, ends) = self.span(tr);
        if let Some(r) = (i - self.first).checked_sub(1)
            && r % BUDGET_STRIDE == 0
        {
            budget.check()?;
            budget.advance(BUDGET_STRIDE.min(steps + usize::from(ends) - r) as u64);
        }
        if i == last && !ends {
            self.ring[self.filled].clone_from(kin);
        } else {
            std::mem::swap(&mut self.ring[self.filled], kin);
        }
        self.filled += 1;
        if self.filled == self.ring.len() {
            self.flush(tr, i, sink);
        }
        Ok(())
    }

    /// After the last `visit`: the steps still held are searched, and, where the part
    /// ends the trajectory, the intervals still open are closed (an earlier part's are
    /// left open for `join`).
    pub fn end(&mut self, tr: &Trajectory, sink: &mut Sink) {
        if tr.is_empty() {
            return;
        }
        self.flush(tr, self.last_of(tr), sink);
        if self.span(tr).1 {
            for m in &mut self.monitors {
                m.close(sink);
            }
            self.singularity.tracker.close(sink);
        }
    }

    /// This search, ended, followed by `later`, the part right after it (ended, its
    /// violations in `later_sink`): what one search over both parts would hold, its sink
    /// `sink` (see `Tracker::join`) with `later_sink` taken in. The counts and the worst
    /// undecided bounds add up as one search's would; the evaluations each part could spend
    /// were its own.
    pub fn join(mut self, later: Between<'a>, sink: &mut Sink, mut later_sink: Sink) -> Self {
        for (a, b) in self.monitors.iter_mut().zip(later.monitors) {
            a.join(b, sink, &mut later_sink);
        }
        let (s, l) = (&mut self.singularity, later.singularity);
        s.tracker.join(l.tracker, sink, &mut later_sink);
        s.stats.then(&l.stats);
        for (a, b) in self.stats.iter_mut().zip(later.stats.iter()) {
            a.then(b);
        }
        sink.take_in(later_sink);
        self.last = later.last;
        self
    }

    /// After a part's first step: the intervals open began there (`Tracker::mark_head`).
    fn mark_heads(&mut self) {
        self.monitors.iter_mut().for_each(LegMonitors::mark_heads);
        self.singularity.tracker.mark_head();
    }

    /// The kinematics at sample i, with the scaled Jacobian's rows.
    fn states(&self, tr: &Trajectory, i: usize, out: &mut KinematicsData) {
        let m = self.model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
        kinematics::inverse(self.model, &m, out);
        kinematics::scaled_rows(self.model, &m, out);
    }

    /// Search the steps between the states held, the last of them sample `last`; the last
    /// state stays, as the next block's first.
    fn flush(&mut self, tr: &Trajectory, last: usize, sink: &mut Sink) {
        let n = self.filled;
        if n >= 2 {
            let ring = std::mem::take(&mut self.ring);
            self.block(tr, last + 1 - n, &ring[..n], sink);
            self.ring = ring;
            self.ring.swap(0, n - 1);
        }
        self.filled = n.min(1);
    }

    /// The steps from sample `k0` between `states`: first one bound per leg over all of
    /// them (`bounds::enclose_block`), then step by step for the legs it leaves open.
    fn block(&mut self, tr: &Trajectory, k0: usize, states: &[KinematicsData], sink: &mut Sink) {
        let steps = states.len() - 1;
        let times = &tr.time_s[k0..=k0 + steps];
        let h = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        let mb = MotionBounds::new(&self.ip.block_bounds(k0, k0 + steps), self.pinned);
        for (i, leg) in self.model.legs.iter().enumerate() {
            let p = mb.point(self.arms[i]);
            let enc = bounds::enclose_block(&bounds::SampleRange::of(states, i), &p, h)
                .map(|e| self.tube.map_or(e, |t| e.widened(t, i, &p)));
            self.decided[i] = self.block_tier && enc.is_some_and(|e| bounds::limits_hold(leg, &e));
        }
        tier::count(&self.decided);
        let on = self.block_tier;
        let s = &mut self.singularity;
        s.block(self.model, k0, states, (h, &mb), &self.arms, self.tube, on);
        for (j, w) in states.windows(2).enumerate() {
            self.step(tr, k0 + j, (&w[0], &w[1]), &mb, j == 0, sink);
            if j == 0 && k0 == self.first && k0 > 0 {
                self.mark_heads();
            }
        }
    }

    /// One step: per leg its block's decision, or a cheap bound per limit and a search
    /// where it straddles the limit; the condition number's the same way. `block` bounds
    /// the motion over the step's whole block; `first`: the block's first step, where a
    /// leg decided for the block records it (later records of "within" change nothing).
    fn step(
        &mut self,
        tr: &Trajectory,
        k: usize,
        (prev, cur): (&KinematicsData, &KinematicsData),
        block: &MotionBounds,
        first: bool,
        sink: &mut Sink,
    ) {
        let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
        let (ip, pinned) = (self.ip, self.pinned);
        // The step's own coarse bounds, only where the block's did not decide.
        let mut coarse: Option<MotionBounds> = None;
        let mut coarse = || {
            *coarse.get_or_insert_with(|| MotionBounds::new(&ip.coarse_bounds(k, ta, tb), pinned))
        };
        for i in 0..self.model.legs.len() {
            if self.decided[i] {
                if first {
                    self.monitors[i]
                        .trackers()
                        .for_each(|t| t.step(ta, 0.0, -1.0, sink));
                }
                continue;
            }
            self.leg_step(
                k,
                i,
                (ta, &prev.legs[i]),
                (tb, &cur.legs[i]),
                &coarse(),
                sink,
            );
        }
        let ends = ((ta, prev), (tb, cur));
        self.singularity.step(
            self.model,
            &ip,
            k,
            ends,
            block,
            &mut coarse,
            &self.arms,
            self.tube,
            sink,
        );
    }

    /// Leg `i` over step `k` from its states at both ends, `coarse` bounding the motion.
    fn leg_step(
        &mut self,
        k: usize,
        i: usize,
        (ta, sa): (f64, &LegState),
        (tb, sb): (f64, &LegState),
        coarse: &MotionBounds,
        sink: &mut Sink,
    ) {
        let leg = &self.model.legs[i];
        let plain = both(sa, sb, |s| kinematics::leg_excess(leg, s));
        let arm = self.arms[i];
        let enc = enclose(self.tube, i, sa, sb, &coarse.point(arm), tb - ta);
        // The (widened) enclosure holds the ends' tube too: the plain ends suffice here.
        if enc.is_some_and(|e| bounds::within_all(leg, &e, &plain)) {
            // The common case, far from every limit: nothing to record but the step.
            self.monitors[i]
                .trackers()
                .for_each(|t| t.step(ta, 0.0, -1.0, sink));
            return;
        }
        let ex = match self.tube {
            Some(_) => both(sa, sb, |s| excesses(self.tube, i, leg, s)),
            None => plain,
        };
        let mut fine: Option<Option<LegEnclosure>> = None;
        for (j, &kind) in LEG_KINDS.iter().enumerate() {
            if !monitored(leg, kind) {
                continue;
            }
            let ends = [0, 1].map(|e| kind_excess(kind, &ex[e], [sa, sb][e]).1);
            // Only an excess beyond what the samples show is news.
            let floor = ends[0].max(ends[1]).max(0.0);
            let bound_of = |e: Option<bounds::LegEnclosure>| {
                e.map_or(f64::INFINITY, |e| bounds::excess_bound(kind, leg, &e))
            };
            let decided = bound_of(enc) <= floor || {
                let e = *fine.get_or_insert_with(|| {
                    let mb = MotionBounds::new(&self.ip.bounds(k, ta, tb), self.pinned);
                    enclose(self.tube, i, sa, sb, &mb.point(arm), tb - ta)
                });
                bound_of(e) <= floor
            };
            let outcome = if decided {
                Outcome::Within
            } else {
                self.stats[j].refined_steps += 1;
                let node = Node {
                    ta,
                    sa: *sa,
                    tb,
                    sb: *sb,
                    depth: 0,
                };
                self.search(k, i, kind, node, floor)
            };
            self.record(i, j, kind, outcome, ta, sink);
        }
    }

    fn record(
        &mut self,
        i: usize,
        j: usize,
        kind: ViolationKind,
        o: Outcome,
        t: f64,
        sink: &mut Sink,
    ) {
        let Some(tracker) = self.monitors[i].tracker(kind) else {
            return;
        };
        match o {
            Outcome::Violated(t, value, excess) => tracker.step(t, value, excess, sink),
            Outcome::Within => tracker.step(t, 0.0, -1.0, sink),
            Outcome::Undecided(t_u, bound) => {
                tracker.step(t, 0.0, -1.0, sink);
                self.stats[j].undecided(i, t_u, bound);
            }
        }
    }

    /// Branch and bound on the excess of one limit of leg `i` over a part of step `k`.
    /// Only an excess above `floor` (>= 0) counts as found.
    fn search(
        &mut self,
        k: usize,
        i: usize,
        kind: ViolationKind,
        root: Node,
        floor: f64,
    ) -> Outcome {
        let (model, ip, pinned, arm) = (self.model, self.ip, self.pinned, self.arms[i]);
        let tube = self.tube;
        let leg = &model.legs[i];
        search::branch_and_bound(
            &mut self.stack,
            root,
            floor,
            &mut self.evals_left,
            |n| {
                let mb = MotionBounds::new(&ip.bounds(k, n.ta, n.tb), pinned);
                let enc = enclose(tube, i, &n.sa, &n.sb, &mb.point(arm), n.tb - n.ta);
                enc.map_or(f64::INFINITY, |e| bounds::excess_bound(kind, leg, &e))
            },
            |n, tm| {
                let [q, qd, qdd] = ip.state(k, tm);
                let sm = kinematics::leg_state(leg, &model.motion(&q, &qd, &qdd));
                let depth = n.depth + 1;
                let left = Node {
                    tb: tm,
                    sb: sm,
                    depth,
                    ..*n
                };
                let right = Node {
                    ta: tm,
                    sa: sm,
                    depth,
                    ..*n
                };
                (reading(tube, i, kind, leg, &sm), left, right)
            },
        )
    }

    /// What was found: per leg limit, the monitors, and the condition number's.
    pub fn finish(self) -> Findings {
        Findings::Searched {
            interpolant: self.ip.kind(),
            stats: Box::new(self.stats),
            monitors: self.monitors,
            singularity: (self.singularity.stats, self.singularity.tracker.count()),
        }
    }
}

/// Fold what the search found into the sampled intervals: a violation found between samples
/// that touches a sampled interval of the same limit (within `step_s`, the longest step)
/// raises that interval's peak where it is larger and is not counted again; one that stands
/// alone has no violating samples. `total` is the count of every interval.
pub(super) fn merge(violations: &mut Vec<super::Violation>, total: &mut usize, step_s: f64) {
    let (found, mut kept): (Vec<_>, Vec<_>) = violations.drain(..).partition(|v| v.between_samples);
    for mut v in found {
        let touching = kept.iter_mut().find(|w| {
            !w.between_samples
                && (w.kind, w.leg) == (v.kind, v.leg)
                && v.start_s <= w.end_s + step_s
                && v.end_s >= w.start_s - step_s
        });
        match touching {
            Some(w) => {
                if v.excess > w.excess {
                    (w.peak, w.peak_time_s, w.excess) = (v.peak, v.peak_time_s, v.excess);
                    w.beyond_mechanical_end = v.beyond_mechanical_end;
                    w.between_samples = true;
                }
                *total -= 1;
            }
            None => {
                v.samples = 0;
                kept.push(v);
            }
        }
    }
    *violations = kept;
}

/// `f` at both ends of a step. Not `array::map`: its closure stayed out of line, and wrote
/// each excess to memory for a wider load to read back (a store-forwarding stall that was a
/// tenth of the analytic check).
#[inline(always)]
fn both<T>(sa: &LegState, sb: &LegState, f: impl Fn(&LegState) -> T) -> [T; 2] {
    [f(sa), f(sb)]
}

/// Leg `i`'s excesses at state `s`, of the worst motion in the tube when there is one.
fn excesses(tube: Option<&Tube>, i: usize, leg: &Leg, s: &LegState) -> kinematics::LegExcess {
    let e = kinematics::leg_excess(leg, s);
    match tube {
        Some(t) => tube::widen(leg, s, &e, &t.at(i, s)),
        None => e,
    }
}

/// (value, excess) of limit `kind` of leg `i` at state `s`, as the sampled check measures
/// it (the worst motion in the tube when there is one).
fn reading(
    tube: Option<&Tube>,
    i: usize,
    kind: ViolationKind,
    leg: &Leg,
    s: &LegState,
) -> (f64, f64) {
    match tube {
        None => bounds::excess_at(kind, leg, s),
        Some(t) => {
            let a = t.at(i, s);
            let (value, excess) = kind_excess(
                kind,
                &tube::widen(leg, s, &kinematics::leg_excess(leg, s), &a),
                s,
            );
            (tube::worst_value(kind, value, &a), excess)
        }
    }
}

/// The block tier is always on; tests turn it off (on their thread) to compare, and count
/// the leg blocks it decided.
#[cfg(not(test))]
mod tier {
    pub fn on() -> bool {
        true
    }
    #[inline]
    pub fn count(_: &[bool]) {}
}

#[cfg(test)]
pub(super) mod tier {
    use std::cell::Cell;

    thread_local! {
        static TIER: Cell<(bool, usize)> = const { Cell::new((true, 0)) };
    }

    pub fn on() -> bool {
        TIER.with(|t| t.get().0)
    }

    pub fn count(decided: &[bool]) {
        let n = decided.iter().filter(|&&d| d).count();
        TIER.with(|t| t.set((t.get().0, t.get().1 + n)));
    }

    /// Turn the tier on or off for checks started on this thread; the leg blocks decided
    /// since the last call.
    pub fn set(on: bool) -> usize {
        TIER.with(|t| t.replace((on, 0)).1)
    }
}

/// Leg `i`'s enclosure over a step, widened by the tube's allowance over it.
fn enclose(
    tube: Option<&Tube>,
    i: usize,
    sa: &LegState,
    sb: &LegState,
    p: &PointBounds,
    h: f64,
) -> Option<LegEnclosure> {
    let e = bounds::enclose(sa, sb, p, h)?;
    Some(match tube {
        Some(t) => e.widened(t, i, p),
        None => e,
    })
}

#[cfg(test)]
mod tests;
