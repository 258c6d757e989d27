//! The tube's screen at the samples: one bound on every leg's allowance per sample, from the
//! platform's twist, so that a leg whose commanded excesses leave room for it is settled
//! without its exact allowance (two divisions and six square roots). A settled leg is one
//! where the exact allowance could change nothing: no monitor opens (an open one closes, as
//! any excess at most 0 closes it) and no least margin of `TubeCheck` falls. So the report
//! is the same to the bit with the screen or without it (a test).

use super::Tube;
use crate::ground::pose::Motion;
use crate::model::Platform;
use crate::model::kinematics::{LegExcess, LegState};

/// The constants of the bound, for legs at least their floors long (`Tube::floors_m`: the
/// usable stroke's retracted end plus delta_i; a leg whose widened retracted excess is at
/// most 0 reaches it). Over the legs: sin = max delta_i / floor_i bounds delta_i / l, the leg axis's turn,
/// and du = 2 sin the unit vector's move (`Tube::allowance`).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Screen {
    du: f64,
    sin: f64,
    /// The squares of sin and of the bound on the sine of the platform joint's turn,
    /// asin(delta_i / l) + e_theta (< 90 deg), and 1 minus them, for `cos_stays_above`.
    sin2: [f64; 2],
    keep: [f64; 2],
    /// max (1 + 2 sin_i) / floor_i: above 1 / (l - delta_i) for sin_i <= 1/2 (1/m).
    k: f64,
    /// max |p_i|: the platform joints' farthest distance from P's origin (m).
    reach_m: f64,
    velocity_m_s: f64,
    acceleration_m_s2: f64,
}

/// Upper bounds, for every leg of one sample, on the rate and acceleration allowances and on
/// the sines of both joints' turns (base, platform).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SampleBound {
    pub rate_m_s: f64,
    pub acceleration_m_s2: f64,
    /// The squares of the turns' sines (base, platform), and 1 minus them.
    pub turn_sin2: [f64; 2],
    pub keep: [f64; 2],
}

/// Slack over the exact allowance's own rounding of the same sums.
const ROUNDING: f64 = 1.0 + 1e-12;

impl Screen {
    /// None where the bound's premises fail for some leg: sin_i above 1/2, or the platform
    /// joint's turn possibly past 90 deg (sin a + sin b >= 1 for a + b >= 90 deg, and
    /// sin(a + b) <= sin a + sin b), or no room for a leg (floor_i <= 0).
    pub fn new(tube: &Tube, model: &Platform) -> Option<Self> {
        let (mut sin, mut k, mut reach_m) = (0.0f64, 0.0f64, 0.0f64);
        for ((leg, &delta), &floor_m) in model.legs.iter().zip(&tube.deltas_m).zip(&tube.floors_m) {
            if !(floor_m > 0.0) {
                return None;
            }
            // The retracted end's test, rounded, may let l fall short of floor by some ulps.
            let sin_i = delta / floor_m * ROUNDING;
            sin = sin.max(sin_i);
            k = k.max((1.0 + 2.0 * sin_i) / floor_m * ROUNDING);
            reach_m = reach_m.max(leg.platform.norm());
        }
        let sin_platform = sin + tube.angle_turn.sin;
        (sin <= 0.5 && sin_platform < 1.0).then_some(Screen {
            du: 2.0 * sin,
            sin,
            sin2: [sin * sin, sin_platform * sin_platform],
            keep: [1.0 - sin * sin, 1.0 - sin_platform * sin_platform],
            k,
            reach_m,
            velocity_m_s: tube.velocity_m_s,
            acceleration_m_s2: tube.acceleration_m_s2,
        })
    }

    /// The bound at motion `m`. A platform joint p_i moves at v + omega x r and accelerates
    /// at a + alpha x r + omega x (omega x r) (r = R p_i, |r| = |p_i|), so its speed is at
    /// most V = |v| + |omega| |p|max and its acceleration at most
    /// A = |a| + (|alpha| + |omega|^2) |p|max. With the normal speed n <= V and
    /// e = e_v + 2 du V, the turning term of `Tube::allowance` is at most
    ///   (1 + 2 sin) / l ((2 V + e) e + V^2 sin)
    /// (c_hi - c = ((2n + e) e + n^2 sin) / (l - delta), c - c_lo <= (2 n e + n^2 sin) / l),
    /// every term growing with V, A, sin and 1 / l: bounds in give a bound out.
    pub fn at(&self, m: &Motion) -> SampleBound {
        let w = m.angular_velocity;
        let speed = m.velocity.norm() + w.norm() * self.reach_m;
        let accel = m.acceleration.norm()
            + (m.angular_acceleration.norm() + w.norm_squared()) * self.reach_m;
        let (ev, ea) = (self.velocity_m_s, self.acceleration_m_s2);
        let e = ev + 2.0 * self.du * speed;
        // The slack covers the exact term's difference of two near terms, each rounded.
        let turning = self.k * ((2.0 * speed + e) * e + speed * speed * self.sin) * (1.0 + 1e-9)
            + 1e-12 * self.k * (speed + e) * (speed + e);
        SampleBound {
            rate_m_s: (self.du * (speed + ev) + ev) * ROUNDING,
            acceleration_m_s2: (self.du * (accel + ea) + ea + turning) * ROUNDING,
            turn_sin2: self.sin2,
            keep: self.keep,
        }
    }
}

/// One leg's floors for `settles`, from the least scores noted (`TubeCheck::floor`): per
/// stroke end, rate and acceleration, the largest widened excess that changes nothing (0,
/// or minus the least margin when that is less); per joint, the least widened cosine that
/// changes nothing (`cos_stays_above`). With the leg's stroke allowance delta_i, so that a
/// sample reads one leg's screen data in one place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LegFloors {
    pub excess: [f64; 4],
    pub cos: [f64; 2],
    pub delta_m: f64,
}

/// Whether a leg at state `s` (commanded excesses `e`) is settled by bound `b` against its
/// floors `f`: every widened excess at most its floor, every widened joint-angle cosine at
/// least its floor. The bound holds only for a leg that reaches past the retracted end's
/// floor, which the first test asks. All six tests are made, without branches between
/// them.
#[inline]
pub(super) fn settles(b: &SampleBound, s: &LegState, e: &LegExcess, f: &LegFloors) -> bool {
    (e.retracted_m + f.delta_m <= f.excess[0])
        & (e.extended_m + f.delta_m <= f.excess[1])
        & (e.speed_m_s + b.rate_m_s <= f.excess[2])
        & (e.acceleration_m_s2 + b.acceleration_m_s2 <= f.excess[3])
        & cos_stays_above(s.cos_base, b.turn_sin2[0], b.keep[0], f.cos[0])
        & cos_stays_above(s.cos_platform, b.turn_sin2[1], b.keep[1], f.cos[1])
}

/// Whether `widen_cos(cos, T)` is at least `floor` for every turn T of sine at most s
/// (T < 90 deg; `sin2` = s^2, `keep` = 1 - s^2), without a square root, for an angle below
/// 90 deg (c >= 0; beyond, never, and the exact path decides). As
/// cos(phi + T) = c cos T - sin phi sin T and cos T >= 1 - sin^2 T, the widened cosine is at
/// least c (1 - s^2) - sin phi s, so it holds where r = c (1 - s^2) - floor >= 0 and
/// r^2 >= (1 - c^2) s^2 (sin phi = sqrt(1 - c^2); a cosine rounded past 1 only makes that
/// side smaller, as `widen_cos` clamps it to 1). The floors hold 1e-12 more than the least
/// or the limit, for `widen_cos`'s rounding; a joint without a limit has a floor of minus
/// infinity, so every cosine passes.
#[inline]
pub(super) fn cos_stays_above(c: f64, sin2: f64, keep: f64, floor: f64) -> bool {
    let room = c * keep - floor;
    (c >= 0.0) & (room >= 0.0) & (room * room >= (1.0 - c * c) * sin2)
}

/// Whether the screen is used: always, but a test turns it off to show that it changes no
/// report.
#[inline]
pub(super) fn screening() -> bool {
    #[cfg(test)]
    return !EXACT_ONLY.load(std::sync::atomic::Ordering::Relaxed);
    #[cfg(not(test))]
    true
}

/// Set by a test: every leg takes the exact allowance. The screen changes no report, so
/// other tests running meanwhile are not affected; a test of the screen itself holds
/// `SWITCH` meanwhile, as the test that sets this does.
#[cfg(test)]
pub(in crate::analysis::check) static EXACT_ONLY: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

#[cfg(test)]
pub(in crate::analysis::check) static SWITCH: std::sync::Mutex<()> = std::sync::Mutex::new(());
