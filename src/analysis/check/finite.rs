//! The non-finite monitor: a sample at which any monitored quantity (a leg's length, rate,
//! acceleration or joint angle, a force, a pressure, a reaction, a margin) is NaN or
//! infinite is a `non_finite` violation. A limit compared with NaN is neither met nor broken,
//! so without this monitor such a sample would pass unseen: the verdict is PASS only when
//! every monitored quantity was computed.

use super::intervals::{MonitorInfo, Quantity, Sink, Tracker, ViolationKind};
use crate::model::Platform;
use crate::model::kinematics::LegState;

pub(super) struct NonFiniteMonitor {
    legs: Vec<Tracker>,
    pose: Tracker,
    /// This sample's first non-finite quantity per leg, and for the pose.
    leg_flags: Vec<Option<Quantity>>,
    pose_flag: Option<Quantity>,
    /// Some tracker may hold an open interval (so a clean sample must close it).
    open: bool,
}

/// Peak, limit and excess of a non-finite interval are 0: there is no number to give.
fn info(leg: Option<(usize, &str)>) -> MonitorInfo {
    MonitorInfo {
        scale: 0.0,
        ..MonitorInfo::new(ViolationKind::NonFinite, leg, 0.0, "1")
    }
}

impl NonFiniteMonitor {
    pub fn new(model: &Platform) -> Self {
        Self {
            legs: model
                .legs
                .iter()
                .enumerate()
                .map(|(i, l)| Tracker::new(info(Some((i, &l.name)))))
                .collect(),
            pose: Tracker::new(info(None)),
            leg_flags: vec![None; model.legs.len()],
            pose_flag: None,
            open: false,
        }
    }

    /// Flag leg `i` for this sample (the first quantity named wins).
    #[inline]
    pub fn leg(&mut self, i: usize, q: Quantity) {
        self.leg_flags[i].get_or_insert(q);
        self.open = true;
    }

    /// Flag the pose (a quantity of no single leg) for this sample.
    #[inline]
    pub fn pose(&mut self, q: Quantity) {
        self.pose_flag.get_or_insert(q);
        self.open = true;
    }

    /// Check one leg's kinematic state: one sum per leg, which is non-finite exactly when
    /// one of its terms is (NaN and infinities propagate through sums).
    #[inline]
    pub fn kinematics(&mut self, i: usize, s: &LegState) {
        let sum = s.length + s.rate + s.acceleration + s.cos_base + s.cos_platform;
        if sum.is_finite() {
            return;
        }
        let q = if !s.length.is_finite() {
            Quantity::Length
        } else if !s.rate.is_finite() {
            Quantity::Rate
        } else if !s.acceleration.is_finite() {
            Quantity::Acceleration
        } else {
            Quantity::JointAngle
        };
        self.leg(i, q);
    }

    /// Feed this sample's flags to the trackers and clear them.
    #[inline]
    pub(crate) fn end_sample(&mut self, t: f64, sink: &mut Sink) {
        if !self.open {
            return;
        }
        let mut any = false;
        for (tr, flag) in self
            .legs
            .iter_mut()
            .chain(std::iter::once(&mut self.pose))
            .zip(
                self.leg_flags
                    .iter_mut()
                    .chain(std::iter::once(&mut self.pose_flag)),
            )
        {
            match flag.take() {
                Some(q) => {
                    any = true;
                    tr.step_with(t, 0.0, 1.0, q.code(), sink);
                }
                None => tr.step(t, 0.0, -1.0, sink),
            }
        }
        // Flagged now: intervals are open, so the next sample must be fed too.
        self.open = any;
    }

    /// After a later part's first sample: the intervals open began there.
    pub fn mark_heads(&mut self) {
        self.legs.iter_mut().for_each(Tracker::mark_head);
        self.pose.mark_head();
    }

    /// Join `later`, this monitor over the samples right after (`Tracker::join`).
    pub fn join(&mut self, later: NonFiniteMonitor, sink: &mut Sink, later_sink: &mut Sink) {
        let trackers = later.legs.into_iter().chain([later.pose]);
        for (a, b) in self.legs.iter_mut().chain([&mut self.pose]).zip(trackers) {
            a.join(b, sink, later_sink);
        }
        self.open = later.open;
    }

    pub fn close(&mut self, sink: &mut Sink) {
        for tr in self.legs.iter_mut().chain(std::iter::once(&mut self.pose)) {
            tr.close(sink);
        }
    }
}
