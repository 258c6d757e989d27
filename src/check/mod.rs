//! The envelope check: every leg's stroke, speed, acceleration and joint angles and the
//! pose's singularity, sample by sample, with violations merged into intervals.
//!
//! `run` is the hot loop. It allocates only per call (the workspace) and when a violation
//! interval closes; per sample it reuses the workspace.

mod feasible;
mod finite;
mod forces;
pub mod intervals;
mod report;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::budget::Budget;
use crate::conditioning::{self, ConditionTracker};
use crate::dynamics::DynamicsModel;
use crate::error::Result;
use crate::hinges::HingeModel;
use crate::kinematics::{self, KinematicsData};
use crate::model::Platform;
use crate::trajectory::{AngleUnit, Trajectory};

pub use feasible::{
    AxisMargin, FeasibilitySummary, HingeSummary, HingeUse, SOLVER_SETTINGS, StatusCounts,
};
pub use forces::{DynamicsSummary, GasRange, LegForces, SupplyUse, ValveUse};
pub use intervals::{Quantity, Violation, ViolationKind};
pub use report::{LegSummary, Peak, Report, Series, SingularitySummary, StrokeUse, Verdict};

use intervals::{MonitorInfo, Sink, Tracker};

/// Options of one check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckOptions {
    /// Return per-sample series, every `series_every`-th sample (1 = all). Absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series_every: Option<usize>,
    /// At most this many violation intervals are listed (all are counted). Default 1000.
    #[serde(default = "default_max_violations")]
    pub max_violations: usize,
    /// With dynamics: enforce the actuator capacities on the force distribution at every
    /// sample (BRIEF section 6) and report its outcome and capacity margins. Default true;
    /// false gives the least-squares forces alone.
    #[serde(default = "default_true")]
    pub feasibility: bool,
    /// With dynamics: add the tip-over limit angles at the neutral pose (72 directions).
    /// Default true.
    #[serde(default = "default_true")]
    pub tipover: bool,
    /// For a failing trajectory: the largest amplitude scale and the smallest time stretch
    /// that pass, and whether a soft start removes the start-up violations (re-runs the
    /// whole check by bisection, about 20 times). Default true.
    #[serde(default = "default_true")]
    pub advice: bool,
    /// Soft-start length the advice tries (s). Default 5, the 6x3 report's.
    #[serde(default = "default_soft_start")]
    pub soft_start_s: f64,
}

fn default_soft_start() -> f64 {
    5.0
}

fn default_true() -> bool {
    true
}

fn default_max_violations() -> usize {
    1000
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            series_every: None,
            max_violations: default_max_violations(),
            feasibility: true,
            tipover: true,
            advice: true,
            soft_start_s: default_soft_start(),
        }
    }
}

/// Limits a service puts on one check, besides the trajectory's own.
#[derive(Debug, Clone)]
pub struct RunLimits {
    /// Abandon the check when this runs out.
    pub budget: Budget,
    /// Most per-sample series rows.
    pub max_series_rows: usize,
}

impl Default for RunLimits {
    fn default() -> Self {
        Self {
            budget: Budget::unlimited(),
            max_series_rows: 100_000,
        }
    }
}

/// Per-leg running extremes.
#[derive(Debug, Clone, Copy)]
struct LegStats {
    stroke_min: (f64, f64),
    stroke_max: (f64, f64),
    speed: (f64, f64),
    accel: (f64, f64),
    /// Smallest cosine = largest joint angle.
    cos_base: (f64, f64),
    cos_platform: (f64, f64),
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

/// The monitors of one leg.
struct LegMonitors {
    stroke_min: Tracker,
    stroke_max: Tracker,
    speed: Tracker,
    accel: Tracker,
    base_angle: Option<(f64, Tracker)>,
    platform_angle: Option<(f64, Tracker)>,
}

/// The per-call workspace of a check (Pinocchio's Data).
pub struct CheckWorkspace {
    kin: KinematicsData,
    cond: ConditionTracker,
    legs: Vec<LegMonitors>,
    stats: Vec<LegStats>,
    singularity: Tracker,
    finite: finite::NonFiniteMonitor,
    sink: Sink,
}

impl CheckWorkspace {
    pub fn new(model: &Platform, options: &CheckOptions, unit: AngleUnit) -> Self {
        let angle_scale = 1.0 / unit.to_rad();
        let legs = model
            .legs
            .iter()
            .enumerate()
            .map(|(i, leg)| {
                let info = |kind, limit, unit, scale, hard| MonitorInfo {
                    kind,
                    leg: Some(i + 1),
                    leg_name: Some(leg.name.clone()),
                    limit,
                    unit,
                    scale,
                    hard_excess: hard,
                    binding_names: None,
                    limit_varies: false,
                };
                let stroke = leg.stroke_m();
                let (usable_min, usable_max) = leg.usable_stroke_m();
                let angle = |max: Option<f64>, kind| {
                    max.map(|a| {
                        (
                            a.cos(),
                            Tracker::new(info(kind, a, unit.label(), angle_scale, None)),
                        )
                    })
                };
                LegMonitors {
                    stroke_min: Tracker::new(info(
                        ViolationKind::StrokeMin,
                        usable_min,
                        "m",
                        1.0,
                        Some(usable_min),
                    )),
                    stroke_max: Tracker::new(info(
                        ViolationKind::StrokeMax,
                        usable_max,
                        "m",
                        1.0,
                        Some(stroke - usable_max),
                    )),
                    speed: Tracker::new(info(
                        ViolationKind::Speed,
                        leg.max_speed_m_s,
                        "m/s",
                        1.0,
                        None,
                    )),
                    accel: Tracker::new(info(
                        ViolationKind::Acceleration,
                        leg.max_acceleration_m_s2,
                        "m/s^2",
                        1.0,
                        None,
                    )),
                    base_angle: angle(leg.base_joint.max_angle_rad, ViolationKind::BaseJointAngle),
                    platform_angle: angle(
                        leg.platform_joint.max_angle_rad,
                        ViolationKind::PlatformJointAngle,
                    ),
                }
            })
            .collect();
        Self {
            kin: KinematicsData::new(model),
            cond: ConditionTracker::new(model.actuated.len(), model.free_count()),
            legs,
            stats: vec![LegStats::default(); model.legs.len()],
            singularity: Tracker::new(MonitorInfo::new(
                ViolationKind::Singularity,
                None,
                model.singularity_limit,
                "1",
            )),
            finite: finite::NonFiniteMonitor::new(model),
            sink: Sink::new(options.max_violations),
        }
    }
}

/// Samples between two looks at the budget: at most about 3 ms of work with every monitor
/// and the force solver (under 40 us a sample), so an abandoned check stops promptly.
const BUDGET_STRIDE: usize = 64;

/// What a check with dynamics needs besides the platform: the dynamics model, and the
/// payload's hinges and the base's feet when there are any.
#[derive(Debug, Clone, Copy)]
pub struct Dynamics<'a> {
    pub model: &'a DynamicsModel,
    pub hinges: Option<&'a HingeModel>,
    pub feet: Option<&'a HingeModel>,
}

impl<'a> Dynamics<'a> {
    /// Dynamics alone, without hinges or feet.
    pub fn of(model: &'a DynamicsModel) -> Self {
        Self {
            model,
            hinges: None,
            feet: None,
        }
    }
}

/// Check `tr` against every limit of `model`.
pub fn run(
    model: &Platform,
    tr: &Trajectory,
    options: &CheckOptions,
    unit: AngleUnit,
    limits: &RunLimits,
) -> Result<Report> {
    run_with(model, None, tr, options, unit, limits)
}

/// `run`, plus the inverse dynamics at every sample when `dynamics` is given: force peaks,
/// capacity violations, gas pressures.
pub fn run_with(
    model: &Platform,
    dynamics: Option<Dynamics>,
    tr: &Trajectory,
    options: &CheckOptions,
    unit: AngleUnit,
    limits: &RunLimits,
) -> Result<Report> {
    let mut series = report::Series::plan(tr, options, limits)?;
    let mut ws = CheckWorkspace::new(model, options, unit);
    let mut forces = dynamics.map(|d| forces::ForceMonitors::new(model, d, options.feasibility));
    let mut kappa_max = (0.0f64, 0.0f64);
    for i in 0..tr.len() {
        if i % BUDGET_STRIDE == 0 {
            limits.budget.check()?;
        }
        let t = tr.time_s[i];
        let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
        kinematics::inverse(model, &m, &mut ws.kin);
        step_legs(model, &mut ws, t);
        kinematics::scaled_rows(model, &m, &mut ws.kin);
        let wants_series = series.as_ref().is_some_and(|s| s.wants(i));
        // Exact where the value may break the limit or raise the maximum; a bound elsewhere.
        let threshold = if wants_series {
            0.0
        } else {
            (kappa_max.0 * (1.0 + conditioning::MAX_SLACK)).min(model.singularity_limit)
        };
        let (kappa, exact) = ws.cond.screen(&ws.kin.rows, threshold);
        if exact && kappa > kappa_max.0 {
            kappa_max = (kappa, t);
        }
        ws.singularity
            .step(t, kappa, kappa - model.singularity_limit, &mut ws.sink);
        let solved = match forces.as_mut() {
            Some(f) => f.step(model, &m, &ws.kin, t, &mut ws.sink, &mut ws.finite),
            None => false,
        };
        ws.finite.end_sample(t, &mut ws.sink);
        if wants_series {
            let f = forces
                .as_ref()
                .filter(|_| solved)
                .map(|f| f.data.forces.as_slice());
            series.as_mut().expect("planned").push(t, &ws.kin, kappa, f);
        }
    }
    for lm in &mut ws.legs {
        for tr in [
            &mut lm.stroke_min,
            &mut lm.stroke_max,
            &mut lm.speed,
            &mut lm.accel,
        ] {
            tr.close(&mut ws.sink);
        }
        for (_, tr) in [&mut lm.base_angle, &mut lm.platform_angle]
            .into_iter()
            .flatten()
        {
            tr.close(&mut ws.sink);
        }
    }
    ws.singularity.close(&mut ws.sink);
    ws.finite.close(&mut ws.sink);
    let dynamics = forces.as_mut().map(|f| {
        f.close(&mut ws.sink);
        f.summary(model)
    });
    Ok(report::build(
        model, tr, unit, ws, kappa_max, series, dynamics,
    ))
}

/// Feed every leg's monitors and extremes with the current kinematic state.
#[inline]
fn step_legs(model: &Platform, ws: &mut CheckWorkspace, t: f64) {
    for (i, ((leg, s), (lm, st))) in model
        .legs
        .iter()
        .zip(&ws.kin.legs)
        .zip(ws.legs.iter_mut().zip(ws.stats.iter_mut()))
        .enumerate()
    {
        ws.finite.kinematics(i, s);
        let stroke = s.length - leg.min_length_m;
        let speed = s.rate.abs();
        let accel = s.acceleration.abs();
        if stroke < st.stroke_min.0 {
            st.stroke_min = (stroke, t);
        }
        if stroke > st.stroke_max.0 {
            st.stroke_max = (stroke, t);
        }
        if speed > st.speed.0 {
            st.speed = (speed, t);
        }
        if accel > st.accel.0 {
            st.accel = (accel, t);
        }
        if s.cos_base < st.cos_base.0 {
            st.cos_base = (s.cos_base, t);
        }
        if s.cos_platform < st.cos_platform.0 {
            st.cos_platform = (s.cos_platform, t);
        }
        let sink = &mut ws.sink;
        let usable_min = lm.stroke_min.info.limit;
        let usable_max = lm.stroke_max.info.limit;
        lm.stroke_min.step(t, stroke, usable_min - stroke, sink);
        lm.stroke_max.step(t, stroke, stroke - usable_max, sink);
        lm.speed.step(t, speed, speed - leg.max_speed_m_s, sink);
        lm.accel
            .step(t, accel, accel - leg.max_acceleration_m_s2, sink);
        step_angle(&mut lm.base_angle, s.cos_base, t, sink);
        step_angle(&mut lm.platform_angle, s.cos_platform, t, sink);
    }
}

/// Joint-angle monitor: compares cosines, so only violating samples pay for the arc cosine.
#[inline]
fn step_angle(monitor: &mut Option<(f64, Tracker)>, cos: f64, t: f64, sink: &mut Sink) {
    if let Some((cos_max, tr)) = monitor {
        if cos < *cos_max {
            let angle = cos.clamp(-1.0, 1.0).acos();
            tr.step(t, angle, angle - tr.info.limit, sink);
        } else {
            tr.step(t, 0.0, -1.0, sink);
        }
    }
}

#[cfg(test)]
mod tests;
