//! Violation intervals: consecutive violating samples of one monitor merge into one interval
//! that keeps its start, end, peak and excess.

use serde::Serialize;
use strum::VariantArray;
use utoipa::ToSchema;

/// What a monitor watches.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Serialize,
    ToSchema,
    strum::IntoStaticStr,
    strum::VariantArray,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum ViolationKind {
    /// Stroke below the usable retracted end.
    StrokeMin,
    /// Stroke above the usable extended end.
    StrokeMax,
    /// |l'| above the speed limit.
    Speed,
    /// |l''| above the acceleration limit.
    Acceleration,
    /// The first sample moves while the platform is at rest before it (the trajectory does
    /// not say `continues_motion`): a step in velocity, an unbounded acceleration. `peak` is
    /// the leg's rate step |l'| (m/s), `limit` what the data's velocity error allows.
    StartStep,
    /// Base joint angle above its maximum.
    BaseJointAngle,
    /// Platform joint angle above its maximum.
    PlatformJointAngle,
    /// Scaled-Jacobian condition number above the platform's singularity limit.
    Singularity,
    /// Required push force above the actuator's push capacity.
    ForcePush,
    /// Required pull force above the actuator's pull capacity.
    ForcePull,
    /// Flow the leg needs over what its valve passes at that load (ratio > 1): the load
    /// locus outside the valve parabola Q = K_q sqrt(1 - P_L / P_s).
    ValveFlow,
    /// Hydraulic supply pressure below its minimum: pumps and accumulators cannot keep up.
    SupplyPressure,
    /// No actuator force distribution within the capacities exists (BRIEF section 6); the
    /// excess is the least widening of every bound that would make one exist (N).
    ForceDistribution,
    /// No payload hinge reactions within their sign, friction and capacity limits exist: the
    /// payload lifts off, slides or overloads a hinge; excess in N.
    PayloadHinges,
    /// No floor reactions under the machine's feet within their limits: the whole machine
    /// lifts a foot, slides, or overloads one; excess in N.
    BaseSupports,
    /// The force solver could not decide (iteration or time limit, numerical trouble).
    SolverUndecided,
    /// A monitored quantity could not be computed as a finite number (`quantity` says
    /// which): the check cannot vouch for these samples, so they fail. Peak, limit and
    /// excess are 0: there is no number to give.
    NonFinite,
}

/// A quantity the check monitors, named when it comes out non-finite.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    ToSchema,
    strum::IntoStaticStr,
    strum::VariantArray,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Quantity {
    /// Leg length (and so stroke and direction).
    Length,
    /// Leg rate l'.
    Rate,
    /// Leg acceleration l''.
    Acceleration,
    /// Base or platform joint angle.
    JointAngle,
    /// Axial leg force, or the whole force system (no finite forces exist).
    Force,
    /// Gas-spring group pressure.
    GasPressure,
    /// Payload hinge reaction.
    HingeReaction,
    /// Floor reaction under the machine's feet.
    SupportReaction,
    /// Capacity margin of the force distribution.
    CapacityMargin,
    /// Valve flow ratio.
    ValveFlow,
    /// Hydraulic supply pressure.
    SupplyPressure,
}

impl Quantity {
    /// Its position in `VARIANTS` (declaration order).
    pub fn code(self) -> usize {
        self as usize
    }

    /// The name the API gives it (`gas_pressure`).
    pub fn label(self) -> &'static str {
        self.into()
    }
}

impl ViolationKind {
    /// The name the API gives it (`stroke_min`): serde's and strum's, one source.
    pub fn label(self) -> &'static str {
        self.into()
    }

    /// It depends on the pose alone (stroke, joint angles, conditioning), so the same poses
    /// break it at any speed.
    pub fn pose_only(self) -> bool {
        use ViolationKind::*;
        matches!(
            self,
            StrokeMin | StrokeMax | BaseJointAngle | PlatformJointAngle | Singularity
        )
    }
}

/// One interval during which a limit was exceeded.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Violation {
    pub kind: ViolationKind,
    /// 1-based leg number; absent for pose-level monitors (singularity).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg_name: Option<String>,
    /// Time of the first violating sample (s).
    pub start_s: f64,
    /// Time of the last violating sample (s).
    pub end_s: f64,
    /// Number of violating samples.
    pub samples: usize,
    /// The watched value at its worst (in `unit`): stroke, |rate|, |acceleration|, joint
    /// angle or condition number.
    pub peak: f64,
    /// When the peak occurred (s).
    pub peak_time_s: f64,
    /// The limit that was exceeded (in `unit`).
    pub limit: f64,
    /// How far beyond the limit the peak went (in `unit`, > 0).
    pub excess: f64,
    /// Unit of peak, limit and excess: m, m/s, m/s^2, deg, rad, N, Pa or 1.
    pub unit: &'static str,
    /// For stroke violations: the peak went past the mechanical end stop as well, not only
    /// the usable-stroke margin: the pose cannot be reached at all.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beyond_mechanical_end: Option<bool>,
    /// For force-distribution and hinge violations: the constraint with the largest excess
    /// at the peak, e.g. `leg 3 (B1) upper bound` or `hinge 2 friction cone`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<String>,
    /// For `non_finite`: the quantity that could not be computed at the first such sample.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantity: Option<Quantity>,
    /// The peak lies between samples, found on the motion the check assumes there
    /// (`coverage.interpolant`). With `samples` 0 no sample breaks the limit: `start_s` and
    /// `end_s` are the first and last times found between samples.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub between_samples: bool,
}

/// An interval being built.
#[derive(Debug, Clone, Copy)]
struct Open {
    start: f64,
    last: f64,
    samples: usize,
    peak_value: f64,
    peak_excess: f64,
    peak_time: f64,
    peak_code: usize,
    /// Opened at the first step of a part of the steps that follows another
    /// (`Tracker::mark_head`): it may continue the earlier part's open interval.
    head: bool,
}

impl Open {
    /// This interval continued by `later` (opened where this one was left open): what one
    /// tracker fed both parts' steps would hold, its peak the earlier on a tie.
    fn then(self, later: Open) -> Open {
        let peak = if later.peak_excess > self.peak_excess {
            later
        } else {
            self
        };
        Open {
            start: self.start,
            last: later.last,
            samples: self.samples + later.samples,
            peak_value: peak.peak_value,
            peak_excess: peak.peak_excess,
            peak_time: peak.peak_time,
            peak_code: peak.peak_code,
            head: self.head,
        }
    }
}

/// Collects closed intervals, up to a cap, and counts all of them.
#[derive(Debug, Default)]
pub struct Sink {
    pub kept: Vec<Violation>,
    pub total: usize,
    pub cap: usize,
}

impl Sink {
    pub fn new(cap: usize) -> Self {
        Self {
            kept: Vec::new(),
            total: 0,
            cap,
        }
    }

    /// `later`'s intervals after these, as if they had been closed into this sink: kept
    /// while there is room, every one counted.
    pub fn take_in(&mut self, later: Sink) {
        self.total += later.total;
        let room = self.cap.saturating_sub(self.kept.len());
        self.kept.extend(later.kept.into_iter().take(room));
    }
}

/// The static description of a monitor's violations.
#[derive(Debug, Clone)]
pub struct MonitorInfo {
    pub kind: ViolationKind,
    pub leg: Option<usize>,
    pub leg_name: Option<String>,
    pub limit: f64,
    pub unit: &'static str,
    /// Scale from the internal value (SI, rad) to the reported unit.
    pub scale: f64,
    /// The mechanical end stop for stroke monitors, as an excess over `limit`.
    pub hard_excess: Option<f64>,
    /// Names of the constraints a `step_with` code refers to.
    pub binding_names: Option<std::sync::Arc<[String]>>,
    /// The limit changes along the trajectory (a speed-dependent force limit): the interval
    /// reports the limit at its peak, value - excess.
    pub limit_varies: bool,
    /// Its violations are found between samples.
    pub between_samples: bool,
}

impl MonitorInfo {
    /// A monitor of `kind` with a constant `limit` in `unit` (scale 1), for leg `leg`
    /// (0-based, with its name) or the whole pose.
    pub fn new(
        kind: ViolationKind,
        leg: Option<(usize, &str)>,
        limit: f64,
        unit: &'static str,
    ) -> Self {
        Self {
            kind,
            leg: leg.map(|l| l.0 + 1),
            leg_name: leg.map(|l| l.1.to_string()),
            limit,
            unit,
            scale: 1.0,
            hard_excess: None,
            binding_names: None,
            limit_varies: false,
            between_samples: false,
        }
    }
}

/// One monitor's interval state.
#[derive(Debug, Clone)]
pub struct Tracker {
    pub info: MonitorInfo,
    open: Option<Open>,
    /// Intervals closed so far.
    closed: usize,
    /// The closed interval that was open at this part's first step, with its place in the
    /// sink (none when the sink was full): `join` completes it with the earlier part's.
    head: Option<(Open, Option<usize>)>,
}

impl Tracker {
    pub fn new(info: MonitorInfo) -> Self {
        Self {
            info,
            open: None,
            closed: 0,
            head: None,
        }
    }

    /// The intervals this monitor has closed.
    pub fn count(&self) -> usize {
        self.closed
    }

    /// Feed one sample: `excess` > 0 means the limit is exceeded by that much.
    #[inline(always)]
    pub(crate) fn step(&mut self, t: f64, value: f64, excess: f64, sink: &mut Sink) {
        self.step_with(t, value, excess, usize::MAX, sink);
    }

    /// `step`, remembering `code` (an index into `info.binding_names`) at the peak.
    #[inline(always)]
    pub(crate) fn step_with(
        &mut self,
        t: f64,
        value: f64,
        excess: f64,
        code: usize,
        sink: &mut Sink,
    ) {
        // A non-finite value or excess is no number to report: the non-finite monitor
        // fails that sample, and here it counts as a gap.
        if excess > 0.0 && (value + excess).is_finite() {
            match &mut self.open {
                Some(o) => {
                    o.last = t;
                    o.samples += 1;
                    if excess > o.peak_excess {
                        o.peak_excess = excess;
                        o.peak_value = value;
                        o.peak_time = t;
                        o.peak_code = code;
                    }
                }
                None => {
                    self.open = Some(Open {
                        start: t,
                        last: t,
                        samples: 1,
                        peak_value: value,
                        peak_excess: excess,
                        peak_time: t,
                        peak_code: code,
                        head: false,
                    })
                }
            }
        } else if self.open.is_some() {
            self.close(sink);
        }
    }

    /// Close the open interval, if any (at a gap or at the end of the trajectory).
    #[inline(always)]
    pub fn close(&mut self, sink: &mut Sink) {
        // Most calls find nothing open: test before moving the interval out.
        if self.open.is_some() {
            self.close_open(sink);
        }
    }

    #[inline(never)]
    fn close_open(&mut self, sink: &mut Sink) {
        let Some(o) = self.open.take() else { return };
        sink.total += 1;
        self.closed += 1;
        let room = sink.kept.len() < sink.cap;
        if o.head {
            self.head = Some((o, room.then_some(sink.kept.len())));
        }
        if room {
            sink.kept.push(self.violation(&o));
        }
    }

    /// After the first step of a part of the steps that follows another part: the interval
    /// open now began at that step, and may continue one the earlier part left open.
    pub fn mark_head(&mut self) {
        if let Some(o) = self.open.as_mut() {
            o.head = true;
        }
    }

    /// Join `later`, the same monitor fed the steps right after this one's (from its own
    /// first step, `mark_head` called after it), whose intervals went to `later_sink`: this
    /// interval left open is closed into `sink` (where one tracker fed every step would
    /// have closed it, at `later`'s first step, before anything `later` closed), or
    /// completes `later`'s head where that continued it. Then `sink.take_in(later_sink)`
    /// gives what one tracker and one sink would hold, the cap included.
    pub fn join(&mut self, later: Tracker, sink: &mut Sink, later_sink: &mut Sink) {
        let earlier = self.open.take();
        let continued = later
            .head
            .or(later.open.filter(|o| o.head).map(|o| (o, None)));
        self.closed += later.closed;
        self.open = later.open;
        match (earlier, continued) {
            (Some(a), Some((b, slot))) => {
                let joined = a.then(b);
                match self.open.as_mut() {
                    // Still open after `later`'s last step: it goes on as the joined one.
                    Some(o) if o.head => *o = joined,
                    _ => {
                        if let Some(v) = slot.and_then(|s| later_sink.kept.get_mut(s)) {
                            *v = self.violation(&joined);
                        }
                    }
                }
                // One interval: `later` counted it when it closed, `self` never did.
            }
            (Some(a), None) => {
                let open = self.open.replace(a);
                self.close(sink);
                self.open = open;
            }
            // Nothing open before: what `later` left open began after this tracker's start.
            (None, _) => {
                if let Some(o) = self.open.as_mut() {
                    o.head = false;
                }
            }
        }
    }

    /// The violation an interval reports.
    fn violation(&self, o: &Open) -> Violation {
        let i = &self.info;
        Violation {
            kind: i.kind,
            leg: i.leg,
            leg_name: i.leg_name.clone(),
            start_s: o.start,
            end_s: o.last,
            samples: o.samples,
            peak: o.peak_value * i.scale,
            peak_time_s: o.peak_time,
            limit: if i.limit_varies {
                (o.peak_value - o.peak_excess) * i.scale
            } else {
                i.limit * i.scale
            },
            excess: o.peak_excess * i.scale,
            unit: i.unit,
            beyond_mechanical_end: i.hard_excess.map(|h| o.peak_excess > h),
            binding: i
                .binding_names
                .as_ref()
                .and_then(|n| n.get(o.peak_code))
                .cloned(),
            quantity: (i.kind == ViolationKind::NonFinite)
                .then(|| {
                    <Quantity as VariantArray>::VARIANTS
                        .get(o.peak_code)
                        .copied()
                })
                .flatten(),
            between_samples: i.between_samples,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracker() -> Tracker {
        Tracker::new(MonitorInfo {
            kind: ViolationKind::Speed,
            leg: Some(1),
            leg_name: Some("L1".into()),
            limit: 1.0,
            unit: "m/s",
            scale: 1.0,
            hard_excess: None,
            binding_names: None,
            limit_varies: false,
            between_samples: false,
        })
    }

    #[test]
    fn consecutive_samples_merge_and_gaps_split() {
        let mut t = tracker();
        let mut sink = Sink::new(10);
        let values = [0.5, 1.2, 1.5, 1.1, 0.9, 1.3, 0.2];
        for (i, v) in values.iter().enumerate() {
            t.step(i as f64 * 0.1, *v, v - 1.0, &mut sink);
        }
        t.close(&mut sink);
        assert_eq!(sink.total, 2);
        let a = &sink.kept[0];
        assert_eq!(
            (a.samples, a.start_s, a.end_s, a.peak, a.peak_time_s),
            (3, 0.1, 0.30000000000000004, 1.5, 0.2)
        );
        assert!((a.excess - 0.5).abs() < 1e-15);
        assert_eq!(sink.kept[1].samples, 1);
    }

    /// Every label is the API's own name (one source: serde and strum agree).
    #[test]
    fn labels_are_the_serde_names() {
        for &q in Quantity::VARIANTS {
            assert_eq!(serde_json::to_value(q).unwrap(), q.label());
            assert_eq!(Quantity::VARIANTS[q.code()], q);
        }
        for &k in ViolationKind::VARIANTS {
            assert_eq!(serde_json::to_value(k).unwrap(), k.label());
        }
        for &s in crate::physics::feasibility::Status::VARIANTS {
            assert_eq!(serde_json::to_value(s).unwrap(), s.label());
        }
    }

    /// Steps of `excess[step][tracker]` fed to fresh trackers from `first`, every tracker
    /// each step in order (as the check does); the first step marks heads when `first > 0`;
    /// closed at the end only when `close`.
    fn feed(excess: &[Vec<f64>], first: usize, close: bool, sink: &mut Sink) -> Vec<Tracker> {
        let mut ts: Vec<Tracker> = (0..excess[0].len()).map(|_| tracker()).collect();
        for (k, row) in excess.iter().enumerate() {
            for (t, &e) in ts.iter_mut().zip(row) {
                t.step_with((first + k) as f64, 1.0 + e, e, first + k, sink);
            }
            if k == 0 && first > 0 {
                ts.iter_mut().for_each(Tracker::mark_head);
            }
        }
        if close {
            ts.iter_mut().for_each(|t| t.close(sink));
        }
        ts
    }

    proptest::proptest! {
        /// Trackers fed the steps in two parts, each into its own sink, and joined, hold
        /// what one pass over every step holds: the same intervals (an interval across the
        /// split is one, with the earlier peak on a tie), in the same order under the same
        /// cap, the same counts.
        #[test]
        fn parts_joined_are_one_pass(
            excess in proptest::collection::vec(
                proptest::collection::vec(proptest::sample::select(vec![-1.0, 0.5, 1.0, 2.0, f64::NAN]), 3),
                2..40,
            ),
            split in 1usize..39,
            cap in 0usize..12,
        ) {
            let split = split.min(excess.len() - 1);
            let mut whole = Sink::new(cap);
            let one = feed(&excess, 0, true, &mut whole);
            let mut sink = Sink::new(cap);
            let mut later_sink = Sink::new(cap);
            let mut earlier = feed(&excess[..split], 0, false, &mut sink);
            let later = feed(&excess[split..], split, true, &mut later_sink);
            for (a, b) in earlier.iter_mut().zip(later) {
                a.join(b, &mut sink, &mut later_sink);
            }
            sink.take_in(later_sink);
            proptest::prop_assert_eq!(format!("{:?}", sink.kept), format!("{:?}", whole.kept));
            proptest::prop_assert_eq!(sink.total, whole.total);
            let counts = |ts: &[Tracker]| ts.iter().map(Tracker::count).collect::<Vec<_>>();
            proptest::prop_assert_eq!(counts(&earlier), counts(&one));
        }
    }

    #[test]
    fn cap_keeps_count() {
        let mut t = tracker();
        let mut sink = Sink::new(1);
        for i in 0..10 {
            t.step(
                i as f64,
                if i % 2 == 0 { 2.0 } else { 0.0 },
                if i % 2 == 0 { 1.0 } else { -1.0 },
                &mut sink,
            );
        }
        t.close(&mut sink);
        assert_eq!((sink.total, sink.kept.len()), (5, 1));
    }
}
