//! Start from rest: unless the trajectory continues a motion in progress, the platform is
//! at rest before its first sample, so a first sample that moves is a step in velocity, an
//! unbounded acceleration no sample shows (`start_step`).

use super::intervals::{MonitorInfo, Sink, Tracker, ViolationKind};
use crate::model::Platform;
use crate::model::kinematics::LegState;
use crate::trajectory::Trajectory;

/// Floor under every leg's rest tolerance (m/s): rounding of exact zeros.
const REST_FLOOR_M_S: f64 = 1e-9;

/// A `start_step` violation for each leg whose rate at the first sample is beyond what the
/// data's velocity error allows at rest: 2 (|e_v| + |e_w| |r x u|), with e_v and e_w the
/// translational and angular velocity error bounds at the ends of the samples (estimated
/// derivatives; 0 for analytic or given ones), since l' = u . v + (r x u) . omega.
pub(super) fn check(model: &Platform, tr: &Trajectory, legs: &[LegState], sink: &mut Sink) {
    if tr.continues_motion || tr.is_empty() {
        return;
    }
    let floor = |k: usize| {
        tr.estimate
            .as_ref()
            .map_or(0.0, |e| e.dofs[k].velocity_floor_max)
    };
    let e_v = (floor(0).powi(2) + floor(1).powi(2) + floor(2).powi(2)).sqrt();
    let e_w = floor(3) + floor(4) + floor(5);
    let t0 = tr.time_s[0];
    for (i, (leg, s)) in model.legs.iter().zip(legs).enumerate() {
        let rest = 2.0 * (e_v + e_w * s.r.cross(&s.unit).norm()) + REST_FLOOR_M_S;
        let mut tracker = Tracker::new(MonitorInfo {
            limit_varies: true,
            ..MonitorInfo::new(ViolationKind::StartStep, Some((i, &leg.name)), 0.0, "m/s")
        });
        tracker.step(t0, s.rate.abs(), s.rate.abs() - rest, sink);
        tracker.close(sink);
    }
}
