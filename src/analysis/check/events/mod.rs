//! Events: violation intervals of any legs and kinds that overlap or lie within
//! `EVENT_GAP_S` of each other, grouped into one thing that happened, with the limit that
//! binds it and the degree of freedom whose motion drives it.
//!
//! The driving DOF comes from the Jacobian in coordinates, g_k = dl/dq_k (the leg's rate
//! for a unit rate of DOF k alone, `model.motion(q, e_k, 0)`), at the binding violation's
//! peak (between samples on the motion the check assumes there). Each DOF's share of the watched quantity (docs/advice.md):
//! - stroke: g_k (q_k - n_k), the first-order share of the offset from neutral n;
//! - speed and start step: g_k q'_k, exact (l' = sum_k g_k q'_k);
//! - acceleration: g_k q''_k; the rest of l'' (velocity products) is `remainder`;
//! - joint angle: (d phi / d q_k) (q_k - n_k), the derivative by central differences.
//!
//! Signed towards the excess (a negative share pulls back from the limit).

use serde::Serialize;
use utoipa::ToSchema;

use super::intervals::{Violation, ViolationKind};
use crate::ground::pose::{Coords, Dof};
use crate::model::Platform;
use crate::model::kinematics::{self, LegState};
use crate::trajectory::Trajectory;

/// Intervals this close (s) belong to one event: the blend of a local remedy
/// (`advice::LOCAL_RAMP_S`) never reaches the next event.
pub const EVENT_GAP_S: f64 = 1.0;

/// Step of the central differences of a joint angle (m or rad).
const ANGLE_STEP: f64 = 1e-6;

/// Violations that overlap or come within `EVENT_GAP_S` of each other.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Event {
    /// First and last violating time of its intervals (s).
    pub start_s: f64,
    pub end_s: f64,
    /// Violation intervals in it (indices into `violations`, in order).
    pub violations: Vec<usize>,
    /// Legs in it (names, in leg order); none for pose-level kinds alone.
    pub legs: Vec<String>,
    /// Kinds in it, in declaration order.
    pub kinds: Vec<ViolationKind>,
    /// Index into `violations` of the binding one: the largest excess relative to its limit
    /// (a quantity not computable first, a start step last: the soft start removes it).
    pub binding: usize,
    /// The binding limit's kind, leg and excess, repeated from that violation.
    pub binding_kind: ViolationKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding_leg: Option<String>,
    pub worst_excess: f64,
    pub unit: &'static str,
    /// The DOF whose motion contributes most to the binding leg's quantity; absent for
    /// pose-level and force kinds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub driven_by: Option<Driver>,
}

/// How each DOF's motion makes up the binding leg's quantity at its peak.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Driver {
    pub dof: Dof,
    /// Its share of the sum of the contributions towards the excess, in (0, 1].
    pub share: f64,
    /// When the contributions were taken (s): the binding violation's peak.
    pub at_s: f64,
    /// Per DOF (surge, sway, heave, roll, pitch, yaw), in the violation's unit.
    pub contributions: [f64; 6],
    /// What no single DOF makes (acceleration: the velocity products), in that unit.
    pub remainder: f64,
}

/// The events of `violations` (in order of start time), each with its driver.
pub(super) fn group(
    model: &Platform,
    tr: &Trajectory,
    violations: &[Violation],
    angle_scale: f64,
) -> Vec<Event> {
    let mut events: Vec<Event> = Vec::new();
    for (i, v) in violations.iter().enumerate() {
        match events.last_mut() {
            Some(e) if v.start_s <= e.end_s + EVENT_GAP_S => {
                e.end_s = e.end_s.max(v.end_s);
                e.violations.push(i);
            }
            _ => events.push(Event::open(i, v)),
        }
    }
    for e in &mut events {
        e.finish(model, tr, violations, angle_scale);
    }
    events
}

impl Event {
    fn open(i: usize, v: &Violation) -> Self {
        Event {
            start_s: v.start_s,
            end_s: v.end_s,
            violations: vec![i],
            legs: Vec::new(),
            kinds: Vec::new(),
            binding: i,
            binding_kind: v.kind,
            binding_leg: None,
            worst_excess: 0.0,
            unit: v.unit,
            driven_by: None,
        }
    }

    fn finish(&mut self, model: &Platform, tr: &Trajectory, all: &[Violation], angle_scale: f64) {
        let mine = || self.violations.iter().map(|&i| &all[i]);
        let mut legs: Vec<usize> = mine().filter_map(|v| v.leg).collect();
        legs.sort_unstable();
        legs.dedup();
        let mut kinds: Vec<ViolationKind> = mine().map(|v| v.kind).collect();
        kinds.sort_unstable();
        kinds.dedup();
        let binding = self
            .violations
            .iter()
            .copied()
            .max_by(|&a, &b| severity(&all[a]).total_cmp(&severity(&all[b])))
            .unwrap_or(self.binding);
        let v = &all[binding];
        self.legs = legs
            .iter()
            .map(|&l| model.legs[l - 1].name.clone())
            .collect();
        self.kinds = kinds;
        self.binding = binding;
        self.binding_kind = v.kind;
        self.binding_leg = v.leg_name.clone();
        self.worst_excess = v.excess;
        self.unit = v.unit;
        self.driven_by = driver(model, tr, v, angle_scale);
    }
}

/// How bad a violation is, for choosing an event's binding one.
fn severity(v: &Violation) -> f64 {
    match v.kind {
        ViolationKind::NonFinite => f64::INFINITY,
        ViolationKind::StartStep => -1.0 / (1.0 + v.excess.abs()),
        _ if v.limit.abs() > 0.0 => v.excess / v.limit.abs(),
        _ => v.excess,
    }
}

/// The DOF shares of `v`'s leg quantity at the sample nearest its peak.
fn driver(model: &Platform, tr: &Trajectory, v: &Violation, angle_scale: f64) -> Option<Driver> {
    use ViolationKind::*;
    let leg = &model.legs[v.leg? - 1];
    if tr.is_empty() {
        return None;
    }
    let [q, qd, qdd] = state_at(tr, v.peak_time_s);
    let (q, qd, qdd) = (&q, &qd, &qdd);
    let n = &model.neutral;
    let g = coordinate_jacobian(model, leg, q);
    let state = kinematics::leg_state(leg, &model.motion(q, qd, qdd));
    let offset = |k: usize| q[k] - n[k];
    let (raw, total, scale): ([f64; 6], f64, f64) = match v.kind {
        StrokeMin | StrokeMax => {
            let c = std::array::from_fn(|k| g[k] * offset(k));
            (c, c.iter().sum(), 1.0)
        }
        Speed | StartStep => (std::array::from_fn(|k| g[k] * qd[k]), state.rate, 1.0),
        Acceleration => (
            std::array::from_fn(|k| g[k] * qdd[k]),
            state.acceleration,
            1.0,
        ),
        BaseJointAngle | PlatformJointAngle => {
            let base = v.kind == BaseJointAngle;
            let d = angle_gradient(model, leg, q, base);
            let c = std::array::from_fn(|k| d[k] * offset(k));
            (c, c.iter().sum(), angle_scale)
        }
        _ => return None,
    };
    // Towards the excess: below the retracted end, or a negative rate, is the other way.
    let sign = match v.kind {
        StrokeMin => -1.0,
        Speed | StartStep | Acceleration if total < 0.0 => -1.0,
        _ => 1.0,
    };
    let contributions = raw.map(|c| sign * c * scale);
    let remainder = sign * (total - raw.iter().sum::<f64>()) * scale;
    let (k, top) = contributions
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let toward: f64 = contributions.iter().filter(|c| **c > 0.0).sum();
    (top > 0.0 && toward.is_finite()).then(|| Driver {
        dof: Dof::ALL[k],
        share: top / toward,
        at_s: v.peak_time_s,
        contributions,
        remainder,
    })
}

/// g_k = dl/dq_k: the leg's rate when DOF k alone moves at unit rate.
fn coordinate_jacobian(model: &Platform, leg: &crate::model::Leg, q: &Coords) -> [f64; 6] {
    std::array::from_fn(|k| {
        let mut e = [0.0; 6];
        e[k] = 1.0;
        kinematics::leg_state(leg, &model.motion(q, &e, &[0.0; 6])).rate
    })
}

/// d phi / d q_k of the base or platform joint angle (rad per m or rad), central differences.
fn angle_gradient(model: &Platform, leg: &crate::model::Leg, q: &Coords, base: bool) -> [f64; 6] {
    let angle = |s: LegState| {
        let c = if base { s.cos_base } else { s.cos_platform };
        c.clamp(-1.0, 1.0).acos()
    };
    std::array::from_fn(|k| {
        let at = |h: f64| {
            let mut p = *q;
            p[k] += h;
            angle(kinematics::leg_state(leg, &model.at_rest(&p)))
        };
        (at(ANGLE_STEP) - at(-ANGLE_STEP)) / (2.0 * ANGLE_STEP)
    })
}

/// (q, q', q'') at `t` on the motion the check assumes between samples (a peak may lie
/// there), or at the nearest sample when there is none.
fn state_at(tr: &Trajectory, t: f64) -> [Coords; 3] {
    let j = nearest(&tr.time_s, t);
    match tr.interpolant() {
        Ok(ip) if tr.len() >= 2 => {
            let k = tr
                .time_s
                .partition_point(|&x| x <= t)
                .clamp(1, tr.len() - 1)
                - 1;
            ip.state(k, t.clamp(tr.time_s[k], tr.time_s[k + 1]))
        }
        _ => [tr.q[j], tr.qd[j], tr.qdd[j]],
    }
}

/// Index of the time nearest `t` in the increasing `times` (not empty).
fn nearest(times: &[f64], t: f64) -> usize {
    let i = times.partition_point(|&x| x < t);
    match i {
        0 => 0,
        _ if i == times.len() => i - 1,
        _ if t - times[i - 1] <= times[i] - t => i - 1,
        _ => i,
    }
}

#[cfg(test)]
mod tests;
