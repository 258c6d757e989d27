//! Rigorous bounds on a leg's length, rate, acceleration and joint angles over a time
//! interval, from its states at both ends and bounds on the platform's motion in between
//! (docs/certification.md gives the derivation).

use crate::model::Leg;
use crate::model::kinematics::{KinematicsData, LegExcess, LegState};
use crate::trajectory::interpolant::DofBounds;

use super::super::ViolationKind;
use super::super::legs::kind_excess;
use super::super::tube::{self, Tube};

/// Upper bounds on the platform's motion over an interval: |p'|, |p''|, |p'''| of its
/// reference point (m/s, m/s^2, m/s^3) and |omega|, |alpha|, |alpha'| (rad/s, rad/s^2,
/// rad/s^3).
#[derive(Debug, Clone, Copy)]
pub(super) struct MotionBounds {
    v: f64,
    a: f64,
    j: f64,
    w: f64,
    alpha: f64,
    alpha_rate: f64,
}

impl MotionBounds {
    /// From per-coordinate bounds. With R = Rz(psi) Ry(theta) Rx(phi),
    /// omega = phi' e_r + theta' e_p + psi' z with unit e_r = Rz Ry x, e_p = Rz y, and
    /// |e_p'| <= |psi'|, |e_r'| <= |psi'| + |theta'|; differentiating twice more and taking
    /// norms term by term gives the bounds below. `pinned`: a pivot holds the reference point.
    pub fn new(b: &DofBounds, pinned: bool) -> Self {
        let norm3 = |c: &[f64; 6]| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let (r1, r2, r3) = (&b.rate, &b.acceleration, &b.jerk);
        let (p1, t1, y1) = (r1[3], r1[4], r1[5]);
        let (p2, t2, y2) = (r2[3], r2[4], r2[5]);
        let (p3, t3, y3) = (r3[3], r3[4], r3[5]);
        let e_r1 = y1 + t1; // |e_r'|
        let e_r2 = y2 + t2 + t1 * y1 + e_r1 * e_r1; // |e_r''|
        let e_p2 = y2 + y1 * y1; // |e_p''|
        let translation = if pinned { 0.0 } else { 1.0 };
        Self {
            v: translation * norm3(r1),
            a: translation * norm3(r2),
            j: translation * norm3(r3),
            w: p1 + t1 + y1,
            alpha: p2 + t2 + y2 + p1 * e_r1 + t1 * y1,
            alpha_rate: p3 + t3 + y3 + 2.0 * p2 * e_r1 + 2.0 * t2 * y1 + p1 * e_r2 + t1 * e_p2,
        }
    }

    /// Bounds on the motion of a platform joint `arm_m` from the reference point:
    /// v_p = v + w x r, a_p = a + alpha x r + w x (w x r), and
    /// j_p = j + alpha' x r + 2 alpha x (w x r) + w x (alpha x r) + w x (w x (w x r)).
    pub fn point(&self, arm_m: f64) -> PointBounds {
        let w = self.w;
        PointBounds {
            v: self.v + w * arm_m,
            a: self.a + (self.alpha + w * w) * arm_m,
            j: self.j + (self.alpha_rate + 3.0 * self.alpha * w + w * w * w) * arm_m,
            w,
        }
    }
}

/// Upper bounds on one platform joint's speed, acceleration and jerk, and on |omega|.
#[derive(Debug, Clone, Copy)]
pub(super) struct PointBounds {
    pub v: f64,
    pub a: f64,
    j: f64,
    pub w: f64,
}

/// Enclosures of one leg's quantities over an interval.
#[derive(Debug, Clone, Copy)]
pub(super) struct LegEnclosure {
    length: (f64, f64),
    rate: (f64, f64),
    acceleration: (f64, f64),
    cos_base_min: f64,
    cos_platform_min: f64,
}

impl LegEnclosure {
    /// Widened by leg `i`'s tube allowance over the interval, from the least length and the
    /// joint's speed and acceleration bounds (the allowance grows with each: bounds in give
    /// a bound out; the normal part of the speed is at most the speed).
    pub fn widened(self, tube: &Tube, i: usize, p: &PointBounds) -> Self {
        let a = tube.allowance(i, self.length.0, p.v, p.a, p.v);
        let wide = |(lo, hi): (f64, f64), d: f64| (lo - d, hi + d);
        Self {
            length: wide(self.length, a.length_m),
            rate: wide(self.rate, a.rate_m_s),
            acceleration: wide(self.acceleration, a.acceleration_m_s2),
            cos_base_min: tube::widen_cos(self.cos_base_min, a.base_turn),
            cos_platform_min: tube::widen_cos(self.cos_platform_min, a.platform_turn),
        }
    }
}

#[cfg(test)]
impl LegEnclosure {
    /// `inner` lies inside, every quantity.
    pub fn holds(&self, inner: &LegEnclosure) -> bool {
        let inside = |(lo, hi): (f64, f64), (a, b): (f64, f64)| lo <= a && b <= hi;
        inside(self.length, inner.length)
            && inside(self.rate, inner.rate)
            && inside(self.acceleration, inner.acceleration)
            && self.cos_base_min <= inner.cos_base_min
            && self.cos_platform_min <= inner.cos_platform_min
    }

    /// The state's quantities lie inside (to rounding).
    pub fn contains(&self, s: &LegState) -> bool {
        let inside = |(lo, hi): (f64, f64), x: f64| lo - 1e-12 <= x && x <= hi + 1e-12;
        inside(self.length, s.length)
            && inside(self.rate, s.rate)
            && inside(self.acceleration, s.acceleration)
            && s.cos_base >= self.cos_base_min - 1e-12
            && s.cos_platform >= self.cos_platform_min - 1e-12
    }
}

/// [lo, hi] of f over an interval of length h with end values fa, fb, |f'| <= d1 and,
/// when known, |f''| <= d2: f <= fa + d1 (t - a) and f <= fb + d1 (b - t) meet at
/// (fa + fb + d1 h) / 2; and f - (its chord) <= d2 (t - a)(b - t) / 2 <= d2 h^2 / 8.
fn between(fa: f64, fb: f64, h: f64, d1: f64, d2: Option<f64>) -> (f64, f64) {
    let mid = 0.5 * (fa + fb);
    let (mut lo, mut hi) = (mid - 0.5 * d1 * h, mid + 0.5 * d1 * h);
    if let Some(d2) = d2 {
        let bow = d2 * h * h / 8.0;
        lo = lo.max(fa.min(fb) - bow);
        hi = hi.min(fa.max(fb) + bow);
    }
    (lo, hi)
}

/// The leg's quantities over [a, b] (h = b - a) from its states there. With u the leg's
/// unit vector, |u'| <= |v_p| / l, and from l'' = u . a_p + (|v_p|^2 - l'^2) / l:
/// |l''| <= a_p + v_p^2 / l and |l'''| <= j_p + 5 v_p a_p / l + 3 v_p^3 / l^2.
/// None when the bounds let the leg's length reach zero.
pub(super) fn enclose(
    sa: &LegState,
    sb: &LegState,
    p: &PointBounds,
    h: f64,
) -> Option<LegEnclosure> {
    let l_min = between(sa.length, sb.length, h, p.v, None).0;
    if !(l_min > 0.0) {
        return None;
    }
    // One division: v / l, and each term from it (the quotients' latency was a quarter
    // of the search's time).
    let turn = p.v / l_min;
    let accel = p.a + p.v * turn;
    let jerk = p.j + 5.0 * p.a * turn + 3.0 * p.v * turn * turn;
    Some(LegEnclosure {
        length: between(sa.length, sb.length, h, p.v, Some(accel)),
        rate: between(sa.rate, sb.rate, h, accel, Some(jerk)),
        acceleration: between(sa.acceleration, sb.acceleration, h, jerk, None),
        cos_base_min: between(sa.cos_base, sb.cos_base, h, turn, None).0,
        // The platform joint's axis turns with the platform.
        cos_platform_min: between(sa.cos_platform, sb.cos_platform, h, turn + p.w, None).0,
    })
}

/// One leg's quantities over the samples of a block of steps: their least and largest
/// values, and `poison` (0, or NaN when any is not finite: a min or max would drop it).
#[derive(Debug, Clone, Copy)]
pub(super) struct SampleRange {
    length: (f64, f64),
    rate: (f64, f64),
    acceleration: (f64, f64),
    cos_base_min: f64,
    cos_platform_min: f64,
    poison: f64,
}

impl SampleRange {
    /// Over the states of leg `i` in `states`.
    pub fn of(states: &[KinematicsData], i: usize) -> Self {
        let s = &states[0].legs[i];
        let mut r = Self {
            length: (s.length, s.length),
            rate: (s.rate, s.rate),
            acceleration: (s.acceleration, s.acceleration),
            cos_base_min: s.cos_base,
            cos_platform_min: s.cos_platform,
            poison: 0.0,
        };
        let widen = |r: &mut (f64, f64), x: f64| *r = (r.0.min(x), r.1.max(x));
        for k in states {
            let s = &k.legs[i];
            widen(&mut r.length, s.length);
            widen(&mut r.rate, s.rate);
            widen(&mut r.acceleration, s.acceleration);
            r.cos_base_min = r.cos_base_min.min(s.cos_base);
            r.cos_platform_min = r.cos_platform_min.min(s.cos_platform);
            r.poison += (s.length + s.rate + s.acceleration + s.cos_base + s.cos_platform) * 0.0;
        }
        r
    }
}

/// [lo, hi] over a block whose samples' values lie in `r`, whose steps are at most `h`
/// long, with |f'| <= d1 and, when known, |f''| <= d2 over every step: on each step
/// `between` gives at most max + min(d1 h / 2, d2 h^2 / 8) (and the same below the least),
/// so this contains every step's enclosure as well as the function.
fn over_block((lo, hi): (f64, f64), h: f64, d1: f64, d2: Option<f64>) -> (f64, f64) {
    let mut reach = 0.5 * d1 * h;
    if let Some(d2) = d2 {
        reach = reach.min(d2 * h * h / 8.0);
    }
    (lo - reach, hi + reach)
}

/// `enclose` over a block of steps at once: `p` bounds the joint over all of them, `h` is
/// the longest step. Each term is `enclose`'s with every input as large (or, for the
/// least length, as small) as any step's, so each step's enclosure lies inside this one:
/// where this one keeps every limit, each step's would have. None when the samples are
/// not all finite or the length may reach zero.
pub(super) fn enclose_block(r: &SampleRange, p: &PointBounds, h: f64) -> Option<LegEnclosure> {
    let l_min = r.length.0 - 0.5 * p.v * h;
    if !(l_min > 0.0 && r.poison == 0.0) {
        return None;
    }
    let turn = p.v / l_min;
    let accel = p.a + p.v * turn;
    let jerk = p.j + 5.0 * p.a * turn + 3.0 * p.v * turn * turn;
    Some(LegEnclosure {
        length: over_block(r.length, h, p.v, Some(accel)),
        rate: over_block(r.rate, h, accel, Some(jerk)),
        acceleration: over_block(r.acceleration, h, jerk, None),
        cos_base_min: r.cos_base_min - 0.5 * turn * h,
        cos_platform_min: r.cos_platform_min - 0.5 * (turn + p.w) * h,
    })
}

/// (value, excess) of limit `kind` of `leg` at a state, as the sampled check measures it.
pub(super) fn excess_at(kind: ViolationKind, leg: &Leg, s: &LegState) -> (f64, f64) {
    kind_excess(kind, &crate::model::kinematics::leg_excess(leg, s), s)
}

/// Every watched limit of `leg` holds over the enclosure (no bound above zero), and both
/// ends are within: the step needs no more thought.
pub(super) fn within_all(leg: &Leg, e: &LegEnclosure, ends: &[LegExcess; 2]) -> bool {
    limits_hold(leg, e)
        && ends.iter().all(|x| {
            x.retracted_m <= 0.0
                && x.extended_m <= 0.0
                && x.speed_m_s <= 0.0
                && x.acceleration_m_s2 <= 0.0
        })
}

/// Every watched limit of `leg` holds over the enclosure.
pub(super) fn limits_hold(leg: &Leg, e: &LegEnclosure) -> bool {
    let (usable_min, usable_max) = leg.usable_stroke_m();
    let stroke = (e.length.0 - leg.min_length_m, e.length.1 - leg.min_length_m);
    let abs_max = |(lo, hi): (f64, f64)| lo.abs().max(hi.abs());
    let angles = |cos_min: f64, joint: &crate::model::Joint| {
        joint.max_angle_rad.is_none() || cos_min >= joint.max_angle_cos
    };
    stroke.0 >= usable_min
        && stroke.1 <= usable_max
        && abs_max(e.rate) <= leg.max_speed_m_s
        && abs_max(e.acceleration) <= leg.max_acceleration_m_s2
        && angles(e.cos_base_min, &leg.base_joint)
        && angles(e.cos_platform_min, &leg.platform_joint)
}

/// An upper bound on the excess of limit `kind` of `leg` anywhere in an enclosure.
pub(super) fn excess_bound(kind: ViolationKind, leg: &Leg, e: &LegEnclosure) -> f64 {
    let (usable_min, usable_max) = leg.usable_stroke_m();
    let abs_max = |(lo, hi): (f64, f64)| lo.abs().max(hi.abs());
    match kind {
        ViolationKind::StrokeMin => usable_min - (e.length.0 - leg.min_length_m),
        ViolationKind::StrokeMax => e.length.1 - leg.min_length_m - usable_max,
        ViolationKind::Speed => abs_max(e.rate) - leg.max_speed_m_s,
        ViolationKind::Acceleration => abs_max(e.acceleration) - leg.max_acceleration_m_s2,
        ViolationKind::BaseJointAngle => leg.base_joint.angle_excess(e.cos_base_min).excess_rad,
        _ => {
            leg.platform_joint
                .angle_excess(e.cos_platform_min)
                .excess_rad
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn between_takes_the_tighter_of_both_bounds() {
        // f = t^2 on [0, 1]: |f'| <= 2, |f''| <= 2: chord bound 1 + 0.25, slope bound 1.5.
        let (lo, hi) = between(0.0, 1.0, 1.0, 2.0, Some(2.0));
        assert_eq!((lo, hi), (-0.25, 1.25));
        let (lo, hi) = between(0.0, 1.0, 1.0, 2.0, None);
        assert_eq!((lo, hi), (-0.5, 1.5));
    }
}
