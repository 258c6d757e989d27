//! Feasibility monitors of a check (BRIEF section 6): per sample the outcome of the force
//! program (how it was solved, or why no distribution exists), intervals where none exists,
//! and the capacity margin per wrench axis.

use std::sync::Arc;

use serde::Serialize;
use utoipa::ToSchema;

use super::intervals::{MonitorInfo, Sink, Tracker, ViolationKind};
use crate::description::HingeType;
use crate::model::HingeKind;
use crate::physics::dynamics::hydraulics::UNBOUNDED_RATIO;
use crate::physics::feasibility::{
    AXES, ForceData, ForceProgram, Outcome, SOLVER_SETTINGS, Status,
};
use crate::physics::hinges::HingeModel;
use crate::physics::state::{self, SupportState};
use strum::VariantArray;

/// Samples per outcome of the force program: one count per `Status`, named as the API
/// spells the status (`direct`, `least_squares`, ... `non_finite`), every one present. The
/// statuses are listed once, by `Status` itself.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StatusCounts([usize; STATUSES]);

const STATUSES: usize = Status::VARIANTS.len();

impl StatusCounts {
    /// Every status with its count, in declaration order.
    pub fn by_status(&self) -> impl Iterator<Item = (Status, usize)> + '_ {
        Status::VARIANTS.iter().map(|&s| (s, self.get(s)))
    }

    /// Samples of `status`.
    pub fn get(&self, status: Status) -> usize {
        self.0[status as usize]
    }

    /// Count one sample of `status`.
    #[inline]
    pub(crate) fn add(&mut self, status: Status) {
        self.0[status as usize] += 1;
    }

    /// (label, count) of every status with samples, in declaration order.
    pub(crate) fn nonzero(&self) -> Vec<(&'static str, usize)> {
        self.by_status()
            .filter(|(_, n)| *n > 0)
            .map(|(s, n)| (s.label(), n))
            .collect()
    }
}

impl Serialize for StatusCounts {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(STATUSES))?;
        for (status, n) in self.by_status() {
            map.serialize_entry(status.label(), &n)?;
        }
        map.end()
    }
}

impl utoipa::PartialSchema for StatusCounts {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ObjectBuilder, Type};
        let mut o = ObjectBuilder::new().description(Some(
            "Samples per outcome of the force program, one count for every status (see \
             `Status`): direct, least_squares, feasible (yes/no decisions only; 0 in a \
             check), solved, almost_solved, infeasible, almost_infeasible, max_iterations, \
             max_time, numerical_error, singular, non_finite.",
        ));
        for status in Status::VARIANTS {
            let count = ObjectBuilder::new()
                .schema_type(Type::Integer)
                .minimum(Some(0));
            o = o.property(status.label(), count).required(status.label());
        }
        utoipa::openapi::RefOr::T(o.into())
    }
}

impl ToSchema for StatusCounts {}

/// The least capacity margin along one wrench axis, and when.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct AxisMargin {
    /// `fx`, `fy`, `fz` (forces at P's origin, in B) or `mx`, `my`, `mz` (moments about it).
    pub axis: &'static str,
    /// +1: extra wrench along +axis; -1: along -axis.
    pub sign: i8,
    /// N for forces, N m for moments.
    pub unit: &'static str,
    /// Smallest extra wrench the actuators could still add along the trajectory; absent
    /// when no bound limits it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    pub time_s: f64,
}

/// The feasibility part of a report.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FeasibilitySummary {
    /// Unknowns of the force program: actuated legs and pivot reactions.
    pub unknowns: usize,
    pub samples: StatusCounts,
    /// Samples that needed clarabel.
    pub solver_calls: usize,
    /// Per axis and sign: the least extra wrench the actuators could still add.
    pub capacity_margin: Vec<AxisMargin>,
    /// How the margin is computed.
    pub margin_method: &'static str,
    pub solver: &'static str,
}

/// Feeds on every solved sample of a program.
pub(super) struct FeasibilityMonitor {
    counts: StatusCounts,
    solver_calls: usize,
    infeasible: Tracker,
    undecided: Tracker,
    /// Per axis k: (min, time) for +k at 2k, -k at 2k + 1.
    margins: [(f64, f64); 12],
    response: Vec<f64>,
}

impl FeasibilityMonitor {
    pub fn new(p: &ForceProgram, kind: ViolationKind) -> Self {
        let info = |kind| MonitorInfo {
            binding_names: Some(Arc::from(p.code_names())),
            ..MonitorInfo::new(kind, None, 0.0, "N")
        };
        Self {
            counts: StatusCounts::default(),
            solver_calls: 0,
            infeasible: Tracker::new(info(kind)),
            undecided: Tracker::new(info(ViolationKind::SolverUndecided)),
            margins: [(f64::INFINITY, 0.0); 12],
            response: vec![0.0; 6 * p.len()],
        }
    }

    /// Record one sample's outcome.
    #[inline]
    pub(crate) fn step(&mut self, p: &ForceProgram, o: &Outcome, t: f64, sink: &mut Sink) {
        self.counts.add(o.status);
        if o.iterations > 0 {
            self.solver_calls += 1;
        }
        let code = o.binding.map_or(usize::MAX, |c| p.code(c));
        let excess = if o.status.infeasible() {
            o.excess
        } else {
            -1.0
        };
        self.infeasible.step_with(t, excess, excess, code, sink);
        let undecided = !o.status.feasible()
            && !o.status.infeasible()
            && !matches!(o.status, Status::Singular | Status::NonFinite);
        let u = if undecided { 1.0 } else { -1.0 };
        self.undecided.step(t, u, u, sink);
    }

    /// Track the least capacity margin per axis and sign (`ForceData::margins`); zero on
    /// an infeasible sample. False when a margin is NaN (infinite is a margin no bound
    /// limits, NaN one that could not be computed).
    pub(crate) fn margins(
        &mut self,
        p: &ForceProgram,
        d: &ForceData,
        feasible: bool,
        t: f64,
    ) -> bool {
        let m = d.margins(p, &mut self.response, feasible);
        let mut computed = true;
        for (j, &v) in m.iter().enumerate() {
            computed &= !v.is_nan();
            if v < self.margins[j].0 {
                self.margins[j] = (v, t);
            }
        }
        computed
    }

    pub fn close(&mut self, sink: &mut Sink) {
        self.infeasible.close(sink);
        self.undecided.close(sink);
    }

    pub fn summary(&self, p: &ForceProgram) -> FeasibilitySummary {
        FeasibilitySummary {
            unknowns: p.len(),
            samples: self.counts.clone(),
            solver_calls: self.solver_calls,
            capacity_margin: (0..12)
                .map(|j| {
                    let (axis, unit) = AXES[j / 2];
                    let (min, time_s) = self.margins[j];
                    AxisMargin {
                        axis,
                        sign: if j % 2 == 0 { 1 } else { -1 },
                        unit,
                        min: min.is_finite().then_some(min),
                        time_s,
                    }
                })
                .collect(),
            margin_method: "largest extra wrench along each axis that the least-squares \
                            distribution keeps within every bound: exact for a square system, \
                            a lower bound for a redundant one",
            solver: SOLVER_SETTINGS,
        }
    }
}

/// One hinge along the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HingeUse {
    pub name: String,
    /// `bolted`, `resting` or `bipod`.
    #[schema(value_type = String)]
    pub kind: HingeType,
    /// Largest reaction magnitude (N), and when.
    pub max_reaction_n: f64,
    pub max_reaction_time_s: f64,
    /// Least normal reaction (N; < 0: the hinge pulls), and when.
    pub min_normal_n: f64,
    pub min_normal_time_s: f64,
    /// Resting hinges: largest |tangential| / (mu normal) (1 = on the friction cone).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_friction_use: Option<f64>,
}

/// The payload hinges along the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HingeSummary {
    pub hinges: Vec<HingeUse>,
    /// Least normal reaction over the resting hinges (N), and when: the lift-off margin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift_off_margin_n: Option<f64>,
    pub lift_off_margin_time_s: f64,
    /// Least force-angle stability measure (deg; Papadopoulos and Rey) over the resting
    /// hinges' support polygon, and when; <= 0 means tipping.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_force_angle_deg: Option<f64>,
    pub min_force_angle_time_s: f64,
    pub samples: StatusCounts,
    pub solver_calls: usize,
}

/// Hinge reactions at every sample.
pub(super) struct HingeMonitor<'a> {
    hm: &'a HingeModel,
    feasibility: FeasibilityMonitor,
    uses: Vec<HingeUse>,
    lift_off: (f64, f64),
    angle: (f64, f64),
    /// This sample's least resting normal reaction (N) and stability measure (rad); NaN
    /// where there is none (the series write them as null).
    sample: (f64, f64),
}

impl<'a> HingeMonitor<'a> {
    pub fn new(hm: &'a HingeModel, kind: ViolationKind) -> Self {
        let uses = hm
            .hinges
            .iter()
            .map(|h| HingeUse {
                name: h.name.clone(),
                kind: h.kind.typ(),
                max_reaction_n: 0.0,
                max_reaction_time_s: 0.0,
                min_normal_n: f64::INFINITY,
                min_normal_time_s: 0.0,
                max_friction_use: matches!(h.kind, HingeKind::Resting { .. }).then_some(0.0),
            })
            .collect();
        Self {
            hm,
            feasibility: FeasibilityMonitor::new(&hm.program, kind),
            uses,
            lift_off: (f64::INFINITY, 0.0),
            angle: (f64::INFINITY, 0.0),
            sample: (f64::NAN, f64::NAN),
        }
    }

    /// This sample's least resting normal reaction (N) and force-angle measure (deg), for
    /// the series; `None` where there is none.
    pub fn sample(&self) -> (Option<f64>, Option<f64>) {
        let some = |x: f64| x.is_finite().then_some(x);
        (some(self.sample.0), some(self.sample.1.to_degrees()))
    }

    /// Track the supports' reactions at this sample's evaluated state; false when a
    /// reaction is not finite.
    #[inline]
    pub(crate) fn step(&mut self, s: &SupportState, t: f64, sink: &mut Sink) -> bool {
        self.feasibility.step(&self.hm.program, &s.outcome, t, sink);
        let mut finite = true;
        self.sample = (f64::INFINITY, s.data.stability_rad.unwrap_or(f64::NAN));
        for (k, (r, u)) in s
            .data
            .reactions
            .iter()
            .zip(self.uses.iter_mut())
            .enumerate()
        {
            let mag = r.norm();
            finite &= mag.is_finite();
            if mag > u.max_reaction_n {
                u.max_reaction_n = mag;
                u.max_reaction_time_s = t;
            }
            let (n, _, friction) = state::support_use(self.hm, &s.data, k);
            if n < u.min_normal_n {
                u.min_normal_n = n;
                u.min_normal_time_s = t;
            }
            if let Some(use_) = friction {
                if n < self.lift_off.0 {
                    self.lift_off = (n, t);
                }
                self.sample.0 = self.sample.0.min(n);
                if let Some(f) = &mut u.max_friction_use {
                    *f = f.max(use_.min(UNBOUNDED_RATIO));
                }
            }
        }
        if let Some(a) = s.data.stability_rad
            && a < self.angle.0
        {
            self.angle = (a, t);
        }
        finite
    }

    pub fn close(&mut self, sink: &mut Sink) {
        self.feasibility.close(sink);
    }

    pub fn summary(&self) -> HingeSummary {
        let f = self.feasibility.summary(&self.hm.program);
        let mut hinges = self.uses.clone();
        for u in &mut hinges {
            // Never set when no sample had a finite reaction (those samples are non_finite
            // violations): report 0, not infinity.
            if !u.min_normal_n.is_finite() {
                u.min_normal_n = 0.0;
            }
        }
        HingeSummary {
            hinges,
            lift_off_margin_n: self.lift_off.0.is_finite().then_some(self.lift_off.0),
            lift_off_margin_time_s: self.lift_off.1,
            min_force_angle_deg: self.angle.0.is_finite().then(|| self.angle.0.to_degrees()),
            min_force_angle_time_s: self.angle.1,
            samples: f.samples,
            solver_calls: f.solver_calls,
        }
    }
}
