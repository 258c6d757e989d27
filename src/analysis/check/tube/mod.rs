//! The tolerance tube: the platform may be off the commanded motion by a bounded tracking
//! error, and a pass must hold for every motion in the tube. Each leg quantity is widened by
//! a rigorous allowance computed from the commanded state (docs/certification.md, "The
//! tolerance tube"), at the samples and in the enclosures between them.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::intervals::ViolationKind;
use crate::ground::error::{Errors, Result};
use crate::model::kinematics::{LegExcess, LegState, RowForm};
use crate::model::{Leg, Platform};

/// How far the platform may be from the commanded motion (`options.tracking_error`). Every
/// field is optional (absent: 0).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackingError {
    /// Largest distance of the platform's reference point from its commanded position (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<f64>,
    /// Largest rotation angle between the platform's orientation and the commanded one (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// Largest distance of any platform joint's velocity from its commanded velocity (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_m_s: Option<f64>,
    /// Largest distance of any platform joint's acceleration from its commanded one (m/s^2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration_m_s2: Option<f64>,
}

/// A validated tracking error in SI units, with each leg's arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Tube {
    angle_rad: f64,
    /// e_theta as a `Turn`.
    angle_turn: Turn,
    velocity_m_s: f64,
    acceleration_m_s2: f64,
    /// Per leg, the platform joint's distance from the point the pose moves (m).
    arms_m: Vec<f64>,
    /// Per leg, delta_i = e_p + e_theta |r_i|: how far the platform joint may be from its
    /// commanded place (m), the leg length's allowance.
    deltas_m: Vec<f64>,
    /// Per leg, its floor: the usable stroke's retracted end plus delta_i (m). A leg whose
    /// widened retracted excess is at most 0 is at least that long.
    floors_m: Vec<f64>,
    /// `row_shift` with every actuated leg at its floor (0 for no tube).
    shift_at_floors: f64,
    /// The form of the scaled Jacobian's rows, for `row_term`.
    rows: RowForm,
    /// 1 / L_c, the scaled Jacobian's rotational scale (1/m).
    inv_lc: f64,
}

/// What the tube adds to one leg's quantities at one state (or over an interval).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Allowance {
    pub length_m: f64,
    pub rate_m_s: f64,
    pub acceleration_m_s2: f64,
    /// How far the leg axis may turn against the base joint's axis, and against the
    /// platform joint's (which turns with the platform too).
    pub base_turn: Turn,
    pub platform_turn: Turn,
}

/// An angle in [0, pi] by its sine and cosine: joint angles are widened without an arc
/// cosine, cos(phi + e) = cos phi cos e - sin phi sin e.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Turn {
    pub sin: f64,
    pub cos: f64,
}

impl Turn {
    pub const NONE: Turn = Turn { sin: 0.0, cos: 1.0 };
    /// Half a turn: every angle widened by it is pi.
    const HALF: Turn = Turn {
        sin: 0.0,
        cos: -1.0,
    };

    fn of(angle_rad: f64) -> Self {
        Turn {
            sin: angle_rad.sin(),
            cos: angle_rad.cos(),
        }
    }

    /// The sum of both angles.
    fn then(self, o: Turn) -> Self {
        Turn {
            sin: self.sin * o.cos + self.cos * o.sin,
            cos: self.cos * o.cos - self.sin * o.sin,
        }
    }

    /// The angle (rad).
    #[cfg(test)]
    pub fn angle_rad(self) -> f64 {
        self.sin.atan2(self.cos)
    }
}

impl TrackingError {
    /// Each field finite and >= 0, named under `field`.
    pub fn validate(&self, field: &str) -> Result<()> {
        let mut errors = Errors::default();
        for (name, v) in [
            ("position_m", self.position_m),
            ("angle_deg", self.angle_deg),
            ("velocity_m_s", self.velocity_m_s),
            ("acceleration_m_s2", self.acceleration_m_s2),
        ] {
            if let Some(v) = v {
                errors.non_negative(&format!("{field}.{name}"), v);
            }
        }
        if let Some(a) = self.angle_deg.filter(|a| *a >= 90.0) {
            errors.push(
                format!("{field}.angle_deg"),
                format!("must be below 90 deg (a tracking error, not a pose), got {a}"),
            );
        }
        errors.finish(())
    }
}

impl Tube {
    /// The tube of `te` (validated) on `model`.
    pub fn new(te: &TrackingError, model: &Platform) -> Result<Self> {
        te.validate("options.tracking_error")?;
        let angle_rad = te.angle_deg.unwrap_or(0.0).to_radians();
        let position_m = te.position_m.unwrap_or(0.0);
        let arms_m = arms(model);
        let deltas_m: Vec<f64> = arms_m.iter().map(|a| position_m + angle_rad * a).collect();
        let floors_m = (model.legs.iter().zip(&deltas_m))
            .map(|(l, d)| l.min_length_m + l.usable_stroke_m().0 + d)
            .collect();
        let mut tube = Self {
            angle_rad,
            angle_turn: if angle_rad == 0.0 {
                Turn::NONE
            } else {
                Turn::of(angle_rad)
            },
            velocity_m_s: te.velocity_m_s.unwrap_or(0.0),
            acceleration_m_s2: te.acceleration_m_s2.unwrap_or(0.0),
            deltas_m,
            floors_m,
            shift_at_floors: 0.0,
            arms_m,
            rows: RowForm::of(&model.mobility),
            inv_lc: 1.0 / model.characteristic_length_m,
        };
        tube.shift_at_floors = tube.row_shift(&model.actuated, |i| tube.floors_m[i]);
        Ok(tube)
    }

    /// `row_shift` at the floors' lengths where every actuated leg is at least as long as its
    /// floor (each leg's term falls as it lengthens, so that bounds the shift at
    /// `length(i)`), else None.
    #[inline]
    pub(super) fn floor_shift(
        &self,
        actuated: &[usize],
        length: impl Fn(usize) -> f64,
    ) -> Option<f64> {
        let mut reach = true;
        for &i in actuated {
            reach &= length(i) >= self.floors_m[i];
        }
        reach.then_some(self.shift_at_floors)
    }

    /// Per leg, the platform joint's distance from the point the pose moves (m): `arms`.
    pub(super) fn arms_m(&self) -> &[f64] {
        &self.arms_m
    }

    /// How far the scaled Jacobian of any pose in the tube may be from the commanded one
    /// (Frobenius norm) while each actuated leg `i` is at least `least_length(i)` long: the
    /// square root of the sum of `row_term`s. By Weyl's inequality no singular value moves
    /// farther than the result D, so every pose in the tube has
    /// kappa <= (sigma_max + D) / (sigma_min - D). A tube of no width gives exactly 0.
    pub(super) fn row_shift(&self, actuated: &[usize], least_length: impl Fn(usize) -> f64) -> f64 {
        let terms = actuated.iter().map(|&i| self.row_term(i, least_length(i)));
        terms.sum::<f64>().sqrt()
    }

    /// Leg `i`'s term of `row_shift`'s square at least length `l_m`: 0 for no width,
    /// infinite where the tube reaches the base joint. The joint moves by at most
    /// delta = e_p + e_theta |r| (r its arm, from the pivot's centre on a pivot), so the
    /// unit vector by |du| <= 2 delta / l (at most 2); r (or w) keeps its length and turns
    /// by at most e_theta, and (r + dr) x (u + du) - r x u = dr x (u + du) + r x du, so
    /// |d(r x u)| <= (e_theta + |du|) |r|. Free row [u; (r x u) / L_c]: du^2 plus that over
    /// L_c squared. Pivot row E^T c, c = (w x u) / L_c: E'^T c' - E^T c =
    /// E'^T (c' - c) + (E' - E)^T c, with |E'^T x| <= |x| and each turning axis moved by at
    /// most e_theta, |c| <= |w| / L_c: ((e_theta (1 + turning) + |du|) |w| / L_c)^2.
    #[inline]
    pub(super) fn row_term(&self, i: usize, l_m: f64) -> f64 {
        let (arm, delta) = (self.arms_m[i], self.deltas_m[i]);
        if delta == 0.0 {
            return 0.0;
        }
        if !(l_m > delta) {
            return f64::INFINITY;
        }
        let du = (2.0 * delta / l_m).min(2.0);
        match self.rows {
            RowForm::Free => {
                let turned = (self.angle_rad + du) * arm * self.inv_lc;
                du * du + turned * turned
            }
            RowForm::Pivot { turning_axes } => {
                let turns = self.angle_rad * (1 + turning_axes) as f64;
                let moved = (turns + du) * arm * self.inv_lc;
                moved * moved
            }
        }
    }

    /// The allowance of leg `i` with length at least `length_m`, joint speed and
    /// acceleration at most `speed` and `accel`, and the joint velocity's part normal to the
    /// leg at most `normal`. With delta = e_p + e_theta |r_i| the joint's displacement bound
    /// and du = 2 delta / l the unit vector's (|x/|x| - y/|y|| <= 2 |x - y| / |x|):
    /// |dl| <= delta; from l' = u . v_p, |dl'| <= du (v + e_v) + e_v; from
    /// l'' = u . a_p + |v_perp|^2 / l, |dl''| <= du (a + e_a) + e_a + the change of
    /// |v_perp|^2 / l with |dv_perp| <= e_v + 2 du v and l within delta; the leg axis turns
    /// by at most asin(delta / l), the platform joint's axis by e_theta more. Every term
    /// grows with speed, accel and normal and falls with length: bounds in give a bound out.
    #[inline]
    pub(super) fn allowance(
        &self,
        i: usize,
        length_m: f64,
        speed: f64,
        accel: f64,
        normal: f64,
    ) -> Allowance {
        let delta = self.deltas_m[i];
        if !(length_m > delta) {
            // The tube reaches the base joint: nothing is bounded (fail closed).
            return Allowance::UNBOUNDED;
        }
        let (ev, ea) = (self.velocity_m_s, self.acceleration_m_s2);
        // Two divisions: 1 / l, and 1 / ((l - delta)(l + delta)) for both ends of l's range.
        let inv_l = 1.0 / length_m;
        let (l_lo, l_hi) = (length_m - delta, length_m + delta);
        let inv_both = 1.0 / (l_lo * l_hi);
        let sin = delta * inv_l;
        let du = (2.0 * sin).min(2.0);
        let e = ev + 2.0 * du * speed;
        let c = normal * normal * inv_l;
        let c_hi = (normal + e) * (normal + e) * l_hi * inv_both;
        let lo = (normal - e).max(0.0);
        let c_lo = lo * lo * l_lo * inv_both;
        // No turning term without a tube for it (exactly: a tube of no width adds nothing).
        let turning = if e == 0.0 && delta == 0.0 {
            0.0
        } else {
            (c_hi - c).max(c - c_lo)
        };
        // asin(delta / l) by its sine and cosine.
        let turn = if sin == 0.0 {
            Turn::NONE
        } else {
            Turn {
                sin,
                cos: (1.0 - sin * sin).sqrt(),
            }
        };
        Allowance {
            length_m: delta,
            rate_m_s: du * (speed + ev) + ev,
            acceleration_m_s2: du * (accel + ea) + ea + turning,
            base_turn: turn,
            platform_turn: if self.angle_turn == Turn::NONE {
                turn
            } else {
                turn.then(self.angle_turn)
            },
        }
    }

    /// The allowance of leg `i` at state `s`.
    #[inline(always)]
    pub(super) fn at(&self, i: usize, s: &LegState) -> Allowance {
        let v2 = s.joint_velocity.norm_squared();
        let normal = (v2 - s.rate * s.rate).max(0.0).sqrt();
        self.allowance(i, s.length, v2.sqrt(), s.joint_acceleration.norm(), normal)
    }
}

impl Allowance {
    /// No tube.
    pub const ZERO: Allowance = Allowance {
        length_m: 0.0,
        rate_m_s: 0.0,
        acceleration_m_s2: 0.0,
        base_turn: Turn::NONE,
        platform_turn: Turn::NONE,
    };

    const UNBOUNDED: Allowance = Allowance {
        length_m: f64::INFINITY,
        rate_m_s: f64::INFINITY,
        acceleration_m_s2: f64::INFINITY,
        base_turn: Turn::HALF,
        platform_turn: Turn::HALF,
    };

    /// What the allowance adds to the excess of `kind` (a stroke, rate or acceleration).
    pub fn of(&self, kind: ViolationKind) -> f64 {
        match kind {
            ViolationKind::StrokeMin | ViolationKind::StrokeMax => self.length_m,
            ViolationKind::Speed => self.rate_m_s,
            _ => self.acceleration_m_s2,
        }
    }
}

/// Per leg, the platform joint's distance from the point the pose moves (the platform
/// origin, or a pivot's centre): the arm a rotation error turns it on.
pub(super) fn arms(model: &Platform) -> Vec<f64> {
    let pivot = model.mobility.pivot();
    model
        .legs
        .iter()
        .map(|l| pivot.map_or(l.platform.norm(), |(_, c)| (l.platform - c).norm()))
        .collect()
}

/// The excesses of the worst motion in the tube: `e` (the commanded state's) widened by `a`.
/// A joint angle is measured (one arc cosine) only where the widened one is beyond its
/// limit, as in the plain check.
pub(super) fn widen(leg: &Leg, s: &LegState, e: &LegExcess, a: &Allowance) -> LegExcess {
    widen_with(leg, e, a, widened_cosines(s, a))
}

/// The cosines of both joint angles widened by `a`'s turns.
#[inline]
pub(super) fn widened_cosines(s: &LegState, a: &Allowance) -> [f64; 2] {
    [
        widen_cos(s.cos_base, a.base_turn),
        widen_cos(s.cos_platform, a.platform_turn),
    ]
}

/// `widen` with the widened joint-angle cosines already known.
#[inline]
pub(super) fn widen_with(leg: &Leg, e: &LegExcess, a: &Allowance, cos: [f64; 2]) -> LegExcess {
    LegExcess {
        stroke_m: e.stroke_m,
        retracted_m: e.retracted_m + a.length_m,
        extended_m: e.extended_m + a.length_m,
        speed_m_s: e.speed_m_s + a.rate_m_s,
        acceleration_m_s2: e.acceleration_m_s2 + a.acceleration_m_s2,
        base_angle: leg.base_joint.angle_excess(cos[0]),
        platform_angle: leg.platform_joint.angle_excess(cos[1]),
    }
}

/// The worst value in the tube of limit `kind` from the commanded one (`kind_excess` of a
/// widened state: strokes and rates are the commanded, the joint angles already widened).
pub(super) fn worst_value(kind: ViolationKind, commanded: f64, a: &Allowance) -> f64 {
    match kind {
        ViolationKind::StrokeMin => commanded - a.length_m,
        ViolationKind::StrokeMax => commanded + a.length_m,
        ViolationKind::Speed => commanded + a.rate_m_s,
        ViolationKind::Acceleration => commanded + a.acceleration_m_s2,
        _ => commanded,
    }
}

/// The cosine of the angle `turn` beyond the one of cosine `cos`, at most pi:
/// cos(phi + e) = cos phi cos e - sin phi sin e with sin phi >= 0 on [0, pi]; past pi
/// (cos phi <= -cos e) it is -1. No turn gives `cos` itself, to the bit.
#[inline]
pub(super) fn widen_cos(cos: f64, turn: Turn) -> f64 {
    if turn == Turn::NONE {
        return cos;
    }
    if cos <= -turn.cos {
        return -1.0;
    }
    let c = cos.clamp(-1.0, 1.0);
    c * turn.cos - (1.0 - c * c).max(0.0).sqrt() * turn.sin
}

pub(in crate::analysis::check) mod forces;
mod report;
mod screen;

pub(in crate::analysis::check) use report::TubeCheck;
pub use report::{TubeCondition, TubeReport, TubeUse};
#[cfg(test)]
pub(in crate::analysis::check) use screen::{EXACT_ONLY, SWITCH};

#[cfg(test)]
mod tests;
