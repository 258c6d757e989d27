//! The monitors of each leg: stroke at both ends, speed, acceleration and both joint angles,
//! with the running extremes the report gives.

use super::finite::NonFiniteMonitor;
use super::intervals::{MonitorInfo, Sink, Tracker, ViolationKind};
use super::tube::{self, Allowance, TubeCheck};
use crate::model::kinematics::{self, LegExcess, LegState};
use crate::model::{Leg, Platform};

/// The leg limits certified between samples, in the order the coverage lists them.
pub(super) const LEG_KINDS: [ViolationKind; 6] = [
    ViolationKind::StrokeMin,
    ViolationKind::StrokeMax,
    ViolationKind::Speed,
    ViolationKind::Acceleration,
    ViolationKind::BaseJointAngle,
    ViolationKind::PlatformJointAngle,
];

/// The check watches this limit of this leg (joint angles only where a limit is given).
pub(super) fn monitored(leg: &Leg, kind: ViolationKind) -> bool {
    match kind {
        ViolationKind::BaseJointAngle => leg.base_joint.max_angle_rad.is_some(),
        ViolationKind::PlatformJointAngle => leg.platform_joint.max_angle_rad.is_some(),
        _ => true,
    }
}

/// (value, excess) of limit `kind` from a state's excesses, computed once for every kind.
pub(super) fn kind_excess(kind: ViolationKind, e: &LegExcess, s: &LegState) -> (f64, f64) {
    match kind {
        ViolationKind::StrokeMin => (e.stroke_m, e.retracted_m),
        ViolationKind::StrokeMax => (e.stroke_m, e.extended_m),
        ViolationKind::Speed => (s.rate.abs(), e.speed_m_s),
        ViolationKind::Acceleration => (s.acceleration.abs(), e.acceleration_m_s2),
        ViolationKind::BaseJointAngle => (e.base_angle.angle_rad, e.base_angle.excess_rad),
        _ => (e.platform_angle.angle_rad, e.platform_angle.excess_rad),
    }
}

/// Per-leg running extremes: (value, time).
#[derive(Debug, Clone, Copy)]
pub(super) struct LegStats {
    pub stroke_min: (f64, f64),
    pub stroke_max: (f64, f64),
    pub speed: (f64, f64),
    pub accel: (f64, f64),
    /// Smallest cosine = largest joint angle.
    pub cos_base: (f64, f64),
    pub cos_platform: (f64, f64),
}

impl Default for LegStats {
    fn default() -> Self {
        Self {
            stroke_min: (f64::INFINITY, 0.0),
            stroke_max: (f64::NEG_INFINITY, 0.0),
            speed: (-1.0, 0.0),
            accel: (-1.0, 0.0),
            cos_base: (2.0, 0.0),
            cos_platform: (2.0, 0.0),
        }
    }
}

impl LegStats {
    /// These extremes followed by `later`'s, of the samples right after: what `update`
    /// over both would keep (the earlier on a tie).
    pub fn then(&mut self, later: &LegStats) {
        let lower = |a: &mut (f64, f64), b: (f64, f64)| {
            if b.0 < a.0 {
                *a = b;
            }
        };
        let higher = |a: &mut (f64, f64), b: (f64, f64)| {
            if b.0 > a.0 {
                *a = b;
            }
        };
        lower(&mut self.stroke_min, later.stroke_min);
        higher(&mut self.stroke_max, later.stroke_max);
        higher(&mut self.speed, later.speed);
        higher(&mut self.accel, later.accel);
        lower(&mut self.cos_base, later.cos_base);
        lower(&mut self.cos_platform, later.cos_platform);
    }

    #[inline]
    fn update(&mut self, s: &LegState, stroke: f64, t: f64) {
        let (speed, accel) = (s.rate.abs(), s.acceleration.abs());
        if stroke < self.stroke_min.0 {
            self.stroke_min = (stroke, t);
        }
        if stroke > self.stroke_max.0 {
            self.stroke_max = (stroke, t);
        }
        if speed > self.speed.0 {
            self.speed = (speed, t);
        }
        if accel > self.accel.0 {
            self.accel = (accel, t);
        }
        if s.cos_base < self.cos_base.0 {
            self.cos_base = (s.cos_base, t);
        }
        if s.cos_platform < self.cos_platform.0 {
            self.cos_platform = (s.cos_platform, t);
        }
    }
}

/// The monitors of one leg.
pub(super) struct LegMonitors {
    pub stroke_min: Tracker,
    pub stroke_max: Tracker,
    pub speed: Tracker,
    pub accel: Tracker,
    pub base_angle: Option<Tracker>,
    pub platform_angle: Option<Tracker>,
}

impl LegMonitors {
    /// Leg `i`'s monitors; joint angles reported in the unit of `angle_scale` (per rad).
    pub fn new(i: usize, leg: &Leg, angle_unit: &'static str, angle_scale: f64) -> Self {
        let info = |kind, limit, unit| MonitorInfo::new(kind, Some((i, &leg.name)), limit, unit);
        let (usable_min, usable_max) = leg.usable_stroke_m();
        let angle = |max: Option<f64>, kind| {
            max.map(|a| {
                Tracker::new(MonitorInfo {
                    scale: angle_scale,
                    ..info(kind, a, angle_unit)
                })
            })
        };
        // The mechanical end stop as an excess over the usable end.
        let hard = |limit: f64, end: f64, kind| {
            Tracker::new(MonitorInfo {
                hard_excess: Some(end),
                ..info(kind, limit, "m")
            })
        };
        Self {
            stroke_min: hard(usable_min, usable_min, ViolationKind::StrokeMin),
            stroke_max: hard(
                usable_max,
                leg.stroke_m() - usable_max,
                ViolationKind::StrokeMax,
            ),
            speed: Tracker::new(info(ViolationKind::Speed, leg.max_speed_m_s, "m/s")),
            accel: Tracker::new(info(
                ViolationKind::Acceleration,
                leg.max_acceleration_m_s2,
                "m/s^2",
            )),
            base_angle: angle(leg.base_joint.max_angle_rad, ViolationKind::BaseJointAngle),
            platform_angle: angle(
                leg.platform_joint.max_angle_rad,
                ViolationKind::PlatformJointAngle,
            ),
        }
    }

    pub(super) fn trackers(&mut self) -> impl Iterator<Item = &mut Tracker> {
        [
            Some(&mut self.stroke_min),
            Some(&mut self.stroke_max),
            Some(&mut self.speed),
            Some(&mut self.accel),
            self.base_angle.as_mut(),
            self.platform_angle.as_mut(),
        ]
        .into_iter()
        .flatten()
    }

    /// After a later part's first step: the intervals open began there (`Tracker::mark_head`).
    pub(super) fn mark_heads(&mut self) {
        self.trackers().for_each(|t| t.mark_head());
    }

    /// Join `later`, this leg's monitors over the steps right after (`Tracker::join`).
    pub(super) fn join(&mut self, later: LegMonitors, sink: &mut Sink, later_sink: &mut Sink) {
        for (a, b) in self.trackers().zip(later.into_trackers()) {
            a.join(b, sink, later_sink);
        }
    }

    /// Its trackers, in the order of `trackers`.
    pub(super) fn into_trackers(self) -> impl Iterator<Item = Tracker> {
        [
            Some(self.stroke_min),
            Some(self.stroke_max),
            Some(self.speed),
            Some(self.accel),
            self.base_angle,
            self.platform_angle,
        ]
        .into_iter()
        .flatten()
    }

    /// This leg's monitor of `kind`, if it watches that limit.
    pub(super) fn tracker(&mut self, kind: ViolationKind) -> Option<&mut Tracker> {
        match kind {
            ViolationKind::StrokeMin => Some(&mut self.stroke_min),
            ViolationKind::StrokeMax => Some(&mut self.stroke_max),
            ViolationKind::Speed => Some(&mut self.speed),
            ViolationKind::Acceleration => Some(&mut self.accel),
            ViolationKind::BaseJointAngle => self.base_angle.as_mut(),
            ViolationKind::PlatformJointAngle => self.platform_angle.as_mut(),
            _ => None,
        }
    }

    /// `tracker`, to read.
    pub(super) fn get(&self, kind: ViolationKind) -> Option<&Tracker> {
        match kind {
            ViolationKind::StrokeMin => Some(&self.stroke_min),
            ViolationKind::StrokeMax => Some(&self.stroke_max),
            ViolationKind::Speed => Some(&self.speed),
            ViolationKind::Acceleration => Some(&self.accel),
            ViolationKind::BaseJointAngle => self.base_angle.as_ref(),
            ViolationKind::PlatformJointAngle => self.platform_angle.as_ref(),
            _ => None,
        }
    }

    /// Close every open interval (at the end of the trajectory, or at a sample within every
    /// limit), in the order `feed` steps them; written out, as the tube's screen calls it at
    /// most samples.
    #[inline(always)]
    pub fn close(&mut self, sink: &mut Sink) {
        self.stroke_min.close(sink);
        self.stroke_max.close(sink);
        self.speed.close(sink);
        self.accel.close(sink);
        for tr in [&mut self.base_angle, &mut self.platform_angle]
            .into_iter()
            .flatten()
        {
            tr.close(sink);
        }
    }
}

/// Feed every leg's monitors and extremes with the current kinematic state; with a tube,
/// the monitors see the worst motion in it (the extremes stay the commanded motion's).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn step(
    model: &Platform,
    states: &[LegState],
    monitors: &mut [LegMonitors],
    stats: &mut [LegStats],
    finite: &mut NonFiniteMonitor,
    t: f64,
    sink: &mut Sink,
    mut tube: Option<&mut TubeCheck>,
) {
    for (i, ((leg, s), (lm, st))) in model
        .legs
        .iter()
        .zip(states)
        .zip(monitors.iter_mut().zip(stats.iter_mut()))
        .enumerate()
    {
        finite.kinematics(i, s);
        let e = kinematics::leg_excess(leg, s);
        st.update(s, e.stroke_m, t);
        match tube.as_deref_mut() {
            None => feed(lm, s, &e, &Allowance::ZERO, t, sink),
            Some(tc) if tc.settles(i, s, &e) => lm.close(sink),
            Some(tc) => step_in_tube(tc, i, leg, s, &e, lm, t, sink),
        }
    }
}

/// Leg `i`'s monitors fed the worst motion in the tube, and the tube's notes of the least
/// margins, where the screen did not settle the leg.
#[inline]
#[allow(clippy::too_many_arguments)]
fn step_in_tube(
    tc: &mut TubeCheck,
    i: usize,
    leg: &Leg,
    s: &LegState,
    e: &LegExcess,
    lm: &mut LegMonitors,
    t: f64,
    sink: &mut Sink,
) {
    let a = tc.tube.at(i, s);
    let cos = tube::widened_cosines(s, &a);
    let w = tube::widen_with(leg, e, &a, cos);
    feed(lm, s, &w, &a, t, sink);
    for (j, &kind) in LEG_KINDS[..4].iter().enumerate() {
        let excess = kind_excess(kind, &w, s).1;
        tc.note(i, j, -excess, a.of(kind), t);
    }
    let angles = [
        (4, &leg.base_joint, s.cos_base, cos[0]),
        (5, &leg.platform_joint, s.cos_platform, cos[1]),
    ];
    for (j, joint, commanded, widened) in angles {
        if joint.max_angle_rad.is_some() {
            tc.note(i, j, widened, commanded, t);
        }
    }
}

/// One leg's monitors with its (widened) excesses `e` and the allowance `a` in them.
#[inline(always)]
fn feed(lm: &mut LegMonitors, s: &LegState, e: &LegExcess, a: &Allowance, t: f64, sink: &mut Sink) {
    lm.stroke_min
        .step(t, e.stroke_m - a.length_m, e.retracted_m, sink);
    lm.stroke_max
        .step(t, e.stroke_m + a.length_m, e.extended_m, sink);
    lm.speed
        .step(t, s.rate.abs() + a.rate_m_s, e.speed_m_s, sink);
    lm.accel.step(
        t,
        s.acceleration.abs() + a.acceleration_m_s2,
        e.acceleration_m_s2,
        sink,
    );
    if let Some(tr) = &mut lm.base_angle {
        tr.step(t, e.base_angle.angle_rad, e.base_angle.excess_rad, sink);
    }
    if let Some(tr) = &mut lm.platform_angle {
        tr.step(
            t,
            e.platform_angle.angle_rad,
            e.platform_angle.excess_rad,
            sink,
        );
    }
}
