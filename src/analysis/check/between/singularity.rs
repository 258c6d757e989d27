//! The condition number between samples: over a step the scaled Jacobian
//! moves by at most |J'|_F h / 2 from its nearer end, and by Weyl's inequality so does each
//! singular value, so kappa(t) <= (sigma_max + D) / (sigma_min - D) from either end.

use crate::ground::conditioning::{self, ConditionTracker};
use crate::model::Platform;
use crate::model::kinematics::{self, KinematicsData, RowForm};
use crate::trajectory::interpolant::Interpolant;

use super::super::intervals::{MonitorInfo, Sink, Tracker, ViolationKind};
use super::super::tube::Tube;
use super::bounds::MotionBounds;
use super::{LegKindStats, MAX_DEPTH, Outcome};

/// (sigma_min, sigma_max) bounds at one end of an interval.
type Sigma = (f64, f64);

/// A part of a step with the singular-value bounds at both ends.
#[derive(Debug, Clone, Copy)]
struct Node {
    ta: f64,
    a: Sigma,
    tb: f64,
    b: Sigma,
    depth: u32,
}

/// The search for the condition number's limit between samples.
pub(super) struct SingularitySearch {
    cond: ConditionTracker,
    pub tracker: Tracker,
    pub stats: LegKindStats,
    mid: KinematicsData,
    stack: Vec<Node>,
    /// Exact evaluations left to the whole search.
    evals_left: usize,
    /// (k, its bounds) of a block's last sample k: the next block's first. Computing them
    /// again would give the same bounds and leave the tracker's reference as it is.
    next_a: Option<(usize, Sigma)>,
    /// The block's first sample, each of its samples' bounds (taken once each, in sample
    /// order, as the tracker's reference moves), and whether one bound decided it.
    k0: usize,
    sigmas: Vec<Sigma>,
    decided: bool,
}

impl SingularitySearch {
    pub fn new(model: &Platform) -> Self {
        let mut info = MonitorInfo::new(
            ViolationKind::Singularity,
            None,
            model.singularity_limit,
            "1",
        );
        info.between_samples = true;
        Self {
            cond: ConditionTracker::new(model.actuated.len(), model.free_count()),
            tracker: Tracker::new(info),
            stats: LegKindStats::default(),
            mid: KinematicsData::new(model),
            stack: Vec::with_capacity(2 * MAX_DEPTH as usize + 2),
            evals_left: 0,
            next_a: None,
            k0: 0,
            sigmas: Vec::with_capacity(super::BLOCK_STEPS + 1),
            decided: false,
        }
    }

    /// Before the first step: the exact evaluations the search may spend.
    pub fn begin(&mut self, evals: usize) {
        self.evals_left = evals;
        self.next_a = None;
    }

    /// Before the steps of a block from sample `k0` between `states` (the longest step `h`,
    /// `mb` bounding the motion over all of them): each sample's singular-value bounds, and
    /// whether one bound decides the whole block (`on`: whether blocks decide at all). Each
    /// leg is at least (2 m - v_p h) / 2 long over the block (m its least sampled length),
    /// so the rows' rate and the tube's shift are at least each step's, and the largest
    /// bound from any sample is at least each step's `bound`: below the limit, so is theirs.
    /// Returns that bound.
    #[allow(clippy::too_many_arguments)]
    pub fn block(
        &mut self,
        model: &Platform,
        k0: usize,
        states: &[KinematicsData],
        (h, mb): (f64, &MotionBounds),
        arms: &[f64],
        tube: Option<&Tube>,
        on: bool,
    ) -> f64 {
        self.k0 = k0;
        self.sigmas.clear();
        for (j, s) in states.iter().enumerate() {
            let sigma = match self.next_a {
                Some((n, sigma)) if j == 0 && n == k0 => sigma,
                _ => self.cond.sigma_bounds(&s.rows),
            };
            self.sigmas.push(sigma);
        }
        let last = states.len() - 1;
        self.next_a = Some((k0 + last, self.sigmas[last]));
        let least = |i: usize, v: f64| {
            let m = states
                .iter()
                .map(|s| s.legs[i].length)
                .fold(
                    f64::INFINITY,
                    |m, l| {
                        if l < m || l.is_nan() { l } else { m }
                    },
                );
            0.5 * (m + m - v * h)
        };
        let (rate, shift) = rows_rate(model, mb, arms, least, tube);
        let reach = 0.5 * rate * h + shift;
        let worst = (self.sigmas.iter())
            .map(|s| conditioning::ratio(s.0 - reach, s.1 + reach))
            .fold(0.0, f64::max);
        self.decided = on && worst < model.singularity_limit;
        worst
    }

    /// One step between the states `a` and `b` (their `rows` filled), at times ta and tb.
    /// `block` bounds the motion over the step's whole block, `coarse` gives the step's
    /// own bounds: the block's decide most steps, and where they do not the step's own
    /// decide as they would alone (both bounds grow with the motion's bounds).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        model: &Platform,
        ip: &Interpolant,
        k: usize,
        ((ta, a), (tb, b)): ((f64, &KinematicsData), (f64, &KinematicsData)),
        block: &MotionBounds,
        coarse: &mut impl FnMut() -> MotionBounds,
        arms: &[f64],
        tube: Option<&Tube>,
        sink: &mut Sink,
    ) {
        let limit = model.singularity_limit;
        let h = tb - ta;
        let j = k - self.k0;
        if self.decided {
            if j == 0 {
                self.tracker.step(ta, 0.0, -1.0, sink);
            }
            return;
        }
        // The rows' rate and the tube's shift of them over the step.
        let (rate, d) = jacobian_rate(model, block, arms, (a, b, h), tube);
        let (sa, sb) = (self.sigmas[j], self.sigmas[j + 1]);
        let mut node = Node {
            ta,
            a: sa,
            tb,
            b: sb,
            depth: 0,
        };
        let (rate, d) = if bound(&node, rate, d) < limit {
            (rate, d)
        } else {
            jacobian_rate(model, &coarse(), arms, (a, b, h), tube)
        };
        let outcome = if bound(&node, rate, d) < limit {
            Outcome::Within
        } else {
            let exact = |rows: &[_]| conditioning::singular_extremes(rows, model.free_count());
            (node.a, node.b) = (exact(&a.rows), exact(&b.rows));
            // Each end widened by its own shift, as the samples saw it.
            let ends = [(node.a, a), (node.b, b)].map(|(s, at)| {
                let e = row_shift(model, tube, &|i| at.legs[i].length);
                conditioning::ratio(s.0 - e, s.1 + e)
            });
            // An end beyond the limit is the sampled check's violation.
            if ends.iter().any(|&e| e > limit) || bound(&node, rate, d) < limit {
                Outcome::Within
            } else {
                self.stats.refined_steps += 1;
                self.search(model, ip, k, node, (rate, d), tube)
            }
        };
        match outcome {
            Outcome::Violated(t, v, e) => self.tracker.step(t, v, e, sink),
            Outcome::Within => self.tracker.step(ta, 0.0, -1.0, sink),
            Outcome::Undecided(t, e) => {
                self.tracker.step(ta, 0.0, -1.0, sink);
                self.stats.undecided(0, t, e);
            }
        }
    }

    /// Branch and bound on kappa - limit over a part of step `k` (the rows' rate and the
    /// tube's shift over the step: `bound`), each midpoint's kappa over its own tube.
    fn search(
        &mut self,
        model: &Platform,
        ip: &Interpolant,
        k: usize,
        root: Node,
        (rate, d): (f64, f64),
        tube: Option<&Tube>,
    ) -> Outcome {
        let limit = model.singularity_limit;
        let mid = &mut self.mid;
        super::search::branch_and_bound(
            &mut self.stack,
            root,
            0.0,
            &mut self.evals_left,
            |n| bound(n, rate, d) - limit,
            |n, tm| {
                let [q, qd, qdd] = ip.state(k, tm);
                let m = model.motion(&q, &qd, &qdd);
                kinematics::inverse(model, &m, mid);
                kinematics::scaled_rows(model, &m, mid);
                let sm = conditioning::singular_extremes(&mid.rows, model.free_count());
                let e = row_shift(model, tube, &|i| mid.legs[i].length);
                let kappa = conditioning::ratio(sm.0 - e, sm.1 + e);
                let depth = n.depth + 1;
                let left = Node {
                    tb: tm,
                    b: sm,
                    depth,
                    ..*n
                };
                let right = Node {
                    ta: tm,
                    a: sm,
                    depth,
                    ..*n
                };
                ((kappa, kappa - limit), left, right)
            },
        )
    }
}

impl super::search::Part for Node {
    fn span(&self) -> (f64, f64) {
        (self.ta, self.tb)
    }

    fn depth(&self) -> u32 {
        self.depth
    }
}

/// The bound over a whole step from exact singular values at both ends.
#[cfg(test)]
pub(super) fn step_bound(
    model: &Platform,
    mb: &MotionBounds,
    arms: &[f64],
    a: &KinematicsData,
    b: &KinematicsData,
    h: f64,
) -> f64 {
    let exact = |d: &KinematicsData| conditioning::singular_extremes(&d.rows, model.free_count());
    let node = Node {
        ta: 0.0,
        a: exact(a),
        tb: h,
        b: exact(b),
        depth: 0,
    };
    bound(
        &node,
        jacobian_rate(model, mb, arms, (a, b, h), None).0,
        0.0,
    )
}

/// The largest condition number the interval may reach: from the nearer end, the rows move
/// by at most rate * (tb - ta) / 2, and a pose in the tube by `shift` more.
fn bound(n: &Node, rate: f64, shift: f64) -> f64 {
    let d = 0.5 * rate * (n.tb - n.ta) + shift;
    let at = |s: Sigma| conditioning::ratio(s.0 - d, s.1 + d);
    at(n.a).max(at(n.b))
}

/// The tube's shift of the rows while leg i is at least `least(i)` long (0 without a tube).
fn row_shift(model: &Platform, tube: Option<&Tube>, least: &dyn Fn(usize) -> f64) -> f64 {
    tube.map_or(0.0, |t| t.row_shift(&model.actuated, least))
}

/// An upper bound on |J'|_F over the step, and the tube's shift of the rows over it (0
/// without a tube). Free row i = [u; (r x u) / L_c] with |u'| <= v_p / l and
/// |(r x u)'| = |(w x r) x u + r x u'| <= (w + v_p / l) |r|, where |l'| <= v_p gives
/// l(t) >= max(l_a - v_p (t - ta), l_b - v_p (tb - t)) >= (l_a + l_b - v_p h) / 2. A
/// pivot's row E^T c, c = (r x u) / L_c with r from its centre: |(E^T c)'| <=
/// |c'| + |E'| |c|, each turning axis at most w fast and |c| <= |r| / L_c.
pub(super) fn jacobian_rate(
    model: &Platform,
    mb: &MotionBounds,
    arms: &[f64],
    (a, b, h): (&KinematicsData, &KinematicsData, f64),
    tube: Option<&Tube>,
) -> (f64, f64) {
    let least = |i: usize, v: f64| 0.5 * (a.legs[i].length + b.legs[i].length - v * h);
    rows_rate(model, mb, arms, least, tube)
}

/// `jacobian_rate` with leg i at least `least(i, v_p)` long over the interval.
#[inline]
fn rows_rate(
    model: &Platform,
    mb: &MotionBounds,
    arms: &[f64],
    least: impl Fn(usize, f64) -> f64,
    tube: Option<&Tube>,
) -> (f64, f64) {
    let inv_lc = 1.0 / model.characteristic_length_m;
    // A free row's unit-vector part; how many axes turn with a pivot's platform.
    let (free, turning) = match RowForm::of(&model.mobility) {
        RowForm::Free => (true, 0.0),
        RowForm::Pivot { turning_axes } => (false, turning_axes as f64),
    };
    let (mut rate2, mut shift2) = (0.0, 0.0);
    for &i in &model.actuated {
        let p = mb.point(arms[i]);
        let l_min = least(i, p.v);
        let turn = if l_min > 0.0 {
            p.v / l_min
        } else {
            f64::INFINITY
        };
        let arm = ((1.0 + turning) * p.w + turn) * arms[i] * inv_lc;
        rate2 += arm * arm + if free { turn * turn } else { 0.0 };
        if let Some(t) = tube {
            shift2 += t.row_term(i, l_min);
        }
    }
    (rate2.sqrt(), shift2.sqrt())
}
