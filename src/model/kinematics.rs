//! Inverse kinematics of a parallel platform (BRIEF section 3): leg vectors, lengths, unit
//! vectors, rates, accelerations, joint angles, and the scaled Jacobian's Gram matrix.
//!
//! `KinematicsData` is the per-call workspace (Pinocchio's Data); `Platform` the model.

use nalgebra::{Vector3, Vector6};

use crate::ground::conditioning;
use crate::ground::pose::{Coords, Motion};
use crate::model::{AngleExcess, Leg, Mobility, Platform};

/// The kinematic state of one leg.
#[derive(Debug, Clone, Copy, Default)]
pub struct LegState {
    /// r_i = R p_i: the platform joint relative to P's origin, in B (m).
    pub r: Vector3<f64>,
    /// l_i = |t + r_i - b_i| (m).
    pub length: f64,
    /// u_i = L_i / l_i, from base joint to platform joint.
    pub unit: Vector3<f64>,
    /// l'_i = u_i . (v + omega x r_i) (m/s).
    pub rate: f64,
    /// l''_i = u_i . (a + alpha x r_i + omega x (omega x r_i)) + (|v_pi|^2 - l'_i^2) / l_i (m/s^2).
    pub acceleration: f64,
    /// v_pi = v + omega x r_i: the platform joint's velocity in B (m/s).
    pub joint_velocity: Vector3<f64>,
    /// a_pi = a + alpha x r_i + omega x (omega x r_i): the platform joint's acceleration in B
    /// (m/s^2). With `joint_velocity` what the leg bodies' dynamics need.
    pub joint_acceleration: Vector3<f64>,
    /// Cosine of the angle between the leg axis and the base joint's reference axis.
    pub cos_base: f64,
    /// Cosine of the angle between the leg axis and the platform joint's reference axis.
    pub cos_platform: f64,
}

/// Per-call workspace of the kinematics: one `LegState` per leg, reused sample after sample.
#[derive(Debug, Clone)]
pub struct KinematicsData {
    pub legs: Vec<LegState>,
    /// Scaled Jacobian rows of the actuated legs (see `scaled_rows`).
    pub rows: Vec<Vector6<f64>>,
}

impl KinematicsData {
    pub fn new(model: &Platform) -> Self {
        Self {
            legs: vec![LegState::default(); model.legs.len()],
            rows: vec![Vector6::zeros(); model.actuated.len()],
        }
    }

    /// No legs: a placeholder that allocates nothing.
    pub fn empty() -> Self {
        Self {
            legs: Vec::new(),
            rows: Vec::new(),
        }
    }
}

/// Solve the inverse kinematics of every leg for one motion state.
pub fn inverse(model: &Platform, m: &Motion, data: &mut KinematicsData) {
    for (leg, s) in model.legs.iter().zip(data.legs.iter_mut()) {
        *s = leg_state(leg, m);
    }
}

/// The kinematic state of one leg for one motion state (BRIEF section 3).
#[inline(always)]
pub fn leg_state(leg: &Leg, m: &Motion) -> LegState {
    let w = m.angular_velocity;
    let r = m.rotation * leg.platform;
    let big_l = m.position + r - leg.base;
    let length = big_l.norm();
    let inv_length = 1.0 / length; // one division instead of four
    let u = big_l * inv_length;
    let v_p = m.velocity + w.cross(&r);
    let rate = u.dot(&v_p);
    let a_p = m.acceleration + m.angular_acceleration.cross(&r) + w.cross(&w.cross(&r));
    let acceleration = u.dot(&a_p) + (v_p.norm_squared() - rate * rate) * inv_length;
    LegState {
        r,
        length,
        unit: u,
        rate,
        acceleration,
        joint_velocity: v_p,
        joint_acceleration: a_p,
        cos_base: u.dot(&leg.base_joint.axis),
        cos_platform: u.dot(&(m.rotation * leg.platform_joint.axis)),
    }
}

/// A leg limit: its stroke at either end, its rates, its joint angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegLimit {
    StrokeRetracted,
    StrokeExtended,
    Speed,
    Acceleration,
    BaseJointAngle,
    PlatformJointAngle,
}

/// How far one leg's state is past each of its limits (> 0 beyond): the one answer to "is
/// this leg within its limits" for the check, the tip-over search and the kinematics calls.
#[derive(Debug, Clone, Copy)]
pub struct LegExcess {
    /// l - min_length (m).
    pub stroke_m: f64,
    /// usable_min - stroke and stroke - usable_max (m).
    pub retracted_m: f64,
    pub extended_m: f64,
    /// |l'| - max speed (m/s) and |l''| - max acceleration (m/s^2).
    pub speed_m_s: f64,
    pub acceleration_m_s2: f64,
    /// The base and platform joint angles against their limits (never beyond an angle that
    /// is not monitored).
    pub base_angle: AngleExcess,
    pub platform_angle: AngleExcess,
}

impl LegExcess {
    /// The first quasi-static limit broken (stroke, joint angles), if any: what a pose at
    /// rest must respect.
    pub(crate) fn first_static(&self) -> Option<LegLimit> {
        if self.retracted_m > 0.0 {
            Some(LegLimit::StrokeRetracted)
        } else if self.extended_m > 0.0 {
            Some(LegLimit::StrokeExtended)
        } else if self.base_angle.beyond {
            Some(LegLimit::BaseJointAngle)
        } else if self.platform_angle.beyond {
            Some(LegLimit::PlatformJointAngle)
        } else {
            None
        }
    }

    /// Inside the usable stroke (margins kept).
    pub(crate) fn within_usable_stroke(&self) -> bool {
        self.retracted_m <= 0.0 && self.extended_m <= 0.0
    }
}

/// `leg`'s excesses at state `s`.
#[inline(always)]
pub(crate) fn leg_excess(leg: &Leg, s: &LegState) -> LegExcess {
    let stroke = s.length - leg.min_length_m;
    let (lo, hi) = leg.usable_stroke_m();
    LegExcess {
        stroke_m: stroke,
        retracted_m: lo - stroke,
        extended_m: stroke - hi,
        speed_m_s: s.rate.abs() - leg.max_speed_m_s,
        acceleration_m_s2: s.acceleration.abs() - leg.max_acceleration_m_s2,
        base_angle: leg.base_joint.angle_excess(s.cos_base),
        platform_angle: leg.platform_joint.angle_excess(s.cos_platform),
    }
}

/// Row i of the Jacobian J (n x 6): [u_i^T, (r_i x u_i)^T], so that l' = J [v; omega].
pub(crate) fn jacobian_row(s: &LegState) -> [f64; 6] {
    let c = s.r.cross(&s.unit);
    [s.unit.x, s.unit.y, s.unit.z, c.x, c.y, c.z]
}

/// The form of `scaled_rows`' rows, which bounds on how they move depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RowForm {
    /// A free platform's [u; (r x u) / L_c].
    Free,
    /// A pivot's E^T (w x u) / L_c over its free axes E (orthonormal), w = R (p - c_p);
    /// `turning_axes` of them turn with the platform (the universal joint's R x; none of the
    /// spherical joint's, B's). A pose error of angle e turns each by at most
    /// 2 sin(e / 2) <= e.
    Pivot { turning_axes: usize },
}

impl RowForm {
    pub(crate) fn of(mobility: &Mobility) -> Self {
        match mobility {
            Mobility::Free => RowForm::Free,
            Mobility::Universal { .. } => RowForm::Pivot { turning_axes: 1 },
            Mobility::Spherical { .. } => RowForm::Pivot { turning_axes: 0 },
        }
    }
}

/// The actuated legs' rows of the Jacobian over the platform's free coordinates, made
/// dimensionless, written into `data.rows` (one `Vector6` per actuated leg; only the first
/// `model.free_count()` entries are used).
///
/// Free platform: the twist [v; omega] with the rotational columns divided by the
/// characteristic length L_c. Pivot: l' = ((R (p_i - c_p)) x u_i) . omega, with omega spanned
/// by the joint's free axes e_j (universal: Ry(pitch) x and y; spherical: x, y, z of B), also
/// divided by L_c.
pub(crate) fn scaled_rows(model: &Platform, m: &Motion, data: &mut KinematicsData) {
    let inv_lc = 1.0 / model.characteristic_length_m;
    let legs = &data.legs;
    match model.mobility.pivot() {
        None => {
            for (row, &i) in data.rows.iter_mut().zip(&model.actuated) {
                let s = &legs[i];
                let c = s.r.cross(&s.unit) * inv_lc;
                *row = Vector6::new(s.unit.x, s.unit.y, s.unit.z, c.x, c.y, c.z);
            }
        }
        Some((_, center_platform)) => {
            let rc = m.rotation * center_platform;
            let (axes, n) = model.mobility.axes(m);
            for (row, &i) in data.rows.iter_mut().zip(&model.actuated) {
                let s = &legs[i];
                let c = (s.r - rc).cross(&s.unit) * inv_lc;
                *row = Vector6::zeros();
                for (j, axis) in axes[..n].iter().enumerate() {
                    row[j] = c.dot(axis);
                }
            }
        }
    }
}

/// The scaled-Jacobian condition number at the state `data` holds (fills `data.rows`).
pub fn condition_number(model: &Platform, m: &Motion, data: &mut KinematicsData) -> f64 {
    scaled_rows(model, m, data);
    conditioning::condition_number(&data.rows, model.free_count())
}

/// The scaled-Jacobian condition number at a pose at rest (absolute coordinates).
pub(crate) fn condition_number_at(model: &Platform, q: &Coords) -> f64 {
    let m = model.at_rest(q);
    let mut d = KinematicsData::new(model);
    inverse(model, &m, &mut d);
    condition_number(model, &m, &mut d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets;
    use crate::test_support::smooth;
    use proptest::prelude::*;

    fn lengths(model: &Platform, q: &Coords, qd: &Coords, qdd: &Coords) -> KinematicsData {
        let mut d = KinematicsData::new(model);
        inverse(model, &model.motion(q, qd, qdd), &mut d);
        d
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Analytic leg rates and accelerations agree with central finite differences of the
        /// lengths, to 1e-6 relative, on random smooth trajectories of two presets.
        #[test]
        fn rates_and_accelerations_match_finite_differences(
            preset in prop::sample::select(vec!["hexapod-6x3", "wood-pneumatic-0.8", "flight-simulator"]),
            amp in prop::array::uniform6(-1.0f64..1.0),
            w in prop::array::uniform6(0.2f64..3.0),
            ph in prop::array::uniform6(0.0f64..std::f64::consts::TAU),
            t in 0.0f64..5.0,
        ) {
            let model = presets::platform(preset).unwrap();
            // Keep the motion inside the workspace: 5 % of a stroke in translation, 3 deg in attitude.
            let stroke = model.legs[0].max_length_m - model.legs[0].min_length_m;
            let scale = [0.05 * stroke, 0.05 * stroke, 0.05 * stroke, 0.05, 0.05, 0.05];
            let a: Coords = std::array::from_fn(|i| amp[i] * scale[i]);
            let q0 = model.neutral;
            let h = 1e-4;
            let (q, qd, qdd) = smooth(&q0, &a, &w, &ph, t);
            let d = lengths(&model, &q, &qd, &qdd);
            let (qp, qdp, qddp) = smooth(&q0, &a, &w, &ph, t + h);
            let (qm, qdm, qddm) = smooth(&q0, &a, &w, &ph, t - h);
            let dp = lengths(&model, &qp, &qdp, &qddp);
            let dm = lengths(&model, &qm, &qdm, &qddm);
            for i in 0..model.legs.len() {
                let rate_fd = (dp.legs[i].length - dm.legs[i].length) / (2.0 * h);
                let acc_fd = (dp.legs[i].length - 2.0 * d.legs[i].length + dm.legs[i].length) / (h * h);
                let rate_fd2 = (dp.legs[i].rate - dm.legs[i].rate) / (2.0 * h);
                let s = d.legs[i];
                // Floor 1e-2 m/s: the difference's own truncation error (h^2/6 times the
                // third derivative) reaches a few 1e-9 m/s here, above 1e-6 of a slow rate.
                let rate_scale = 1e-2 + s.rate.abs();
                prop_assert!((s.rate - rate_fd).abs() <= 1e-6 * rate_scale, "leg {i} rate {} fd {}", s.rate, rate_fd);
                // The second difference of lengths carries rounding of order eps*l/h^2 ~ 1e-8;
                // the central difference of the analytic rate is the sharper check.
                let acc_scale = 1e-2 + s.acceleration.abs();
                prop_assert!((s.acceleration - rate_fd2).abs() <= 1e-6 * acc_scale, "leg {i} acc {} fd {}", s.acceleration, rate_fd2);
                prop_assert!((s.acceleration - acc_fd).abs() <= 1e-4 * acc_scale, "leg {i} acc {} fd2 {}", s.acceleration, acc_fd);
            }
        }

        /// The Jacobian maps the twist to the leg rates: l' = J [v; omega].
        #[test]
        fn jacobian_maps_twist_to_rates(qd in prop::array::uniform6(-1.0f64..1.0)) {
            let model = presets::platform("hexapod-6x3").unwrap();
            let d = lengths(&model, &model.neutral, &qd, &[0.0; 6]);
            let m = model.motion(&model.neutral, &qd, &[0.0; 6]);
            for s in &d.legs {
                let row = jacobian_row(s);
                let twist = [m.velocity.x, m.velocity.y, m.velocity.z, m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z];
                let rate: f64 = row.iter().zip(twist).map(|(a, b)| a * b).sum();
                prop_assert!((rate - s.rate).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn pure_heave_gives_equal_strokes_on_a_symmetric_platform() {
        let model = presets::platform("hydraulic-natural-frequency").unwrap();
        let mut q = model.neutral;
        q[2] += 0.3;
        let d = lengths(&model, &q, &[0.0; 6], &[0.0; 6]);
        let l0 = d.legs[0].length;
        for s in &d.legs {
            assert!((s.length - l0).abs() < 1e-12, "{} vs {}", s.length, l0);
        }
        assert!(l0 > lengths(&model, &model.neutral, &[0.0; 6], &[0.0; 6]).legs[0].length);
    }

    /// A positive yaw lengthens one leg of each base pair and shortens the other by the same
    /// amount: the pattern alternates leg by leg, and the three pairs agree.
    #[test]
    fn yaw_gives_the_alternating_pair_pattern() {
        let model = presets::platform("hydraulic-natural-frequency").unwrap();
        let l0 = lengths(&model, &model.neutral, &[0.0; 6], &[0.0; 6]).legs[0].length;
        let mut q = model.neutral;
        q[5] = 5f64.to_radians();
        let d = lengths(&model, &q, &[0.0; 6], &[0.0; 6]);
        let dl: Vec<f64> = d.legs.iter().map(|s| s.length - l0).collect();
        for k in 0..3 {
            assert!(dl[2 * k] < -1e-3 && dl[2 * k + 1] > 1e-3, "{dl:?}");
            assert!((dl[2 * k] - dl[0]).abs() < 1e-12 && (dl[2 * k + 1] - dl[1]).abs() < 1e-12);
        }
        // To first order in the angle the two legs of a pair change by equal and opposite
        // amounts; what is left is second order.
        q[5] = 0.05f64.to_radians();
        let d = lengths(&model, &q, &[0.0; 6], &[0.0; 6]);
        let (a, b) = (d.legs[0].length - l0, d.legs[1].length - l0);
        assert!((a + b).abs() < 1e-2 * a.abs(), "{a} {b}");
    }
}
