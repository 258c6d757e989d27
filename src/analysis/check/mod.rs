//! The envelope check: every leg's stroke, speed, acceleration and joint angles and the
//! pose's singularity, sample by sample, with violations merged into intervals.
//!
//! `run` is the hot loop. It allocates only per call (the workspace) and when a violation
//! interval closes; per sample it reuses the workspace.

pub mod between;
mod derivatives;
pub mod events;
mod feasible;
mod finite;
mod forces;
pub mod intervals;
mod legs;
mod report;
mod start;
mod summary;
pub mod tube;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::description::AngleUnit;
use crate::ground::budget::Budget;
use crate::ground::conditioning::{self, ConditionTracker};
use crate::ground::error::Result;
use crate::model::Platform;
use crate::model::kinematics;
use crate::physics::machine::Machine;
use crate::physics::state::{self, Ask, Distribution, StateData};
use crate::trajectory::Trajectory;

pub use derivatives::{DerivativesReport, DofDerivatives, LegDerivatives};
pub use feasible::{AxisMargin, FeasibilitySummary, HingeSummary, HingeUse, StatusCounts};
pub use forces::{DynamicsSummary, GasRange, LegForces, SupplyUse, ValveUse};
pub use intervals::{Quantity, Violation, ViolationKind};
pub use report::{
    CheckReport, LegSummary, Peak, Rows, Series, SingularitySummary, StrokeUse, SupportSeries,
    Verdict,
};

use intervals::{MonitorInfo, Sink, Tracker};
use legs::{LegMonitors, LegStats};

/// Options of one check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckOptions {
    /// Return per-sample series, every `series_every`-th sample (1 = all). Absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1)]
    pub series_every: Option<usize>,
    /// At most this many violation intervals are listed (all are counted). Default 1000.
    #[serde(default = "default_max_violations")]
    pub max_violations: usize,
    /// With dynamics: enforce the actuator capacities on the force distribution at every
    /// sample and report its outcome and capacity margins. Default true;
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
    /// Check every leg limit between the samples too, on the motion assumed there (the
    /// analytic definition, or the quintic Hermite interpolant of the samples), and say in
    /// `coverage` what the verdict covers. Default true; false checks the samples alone.
    #[serde(default = "default_true")]
    pub between_samples: bool,
    /// What a pass needs: `samples` (default) passes on every limit kept at every sample
    /// and between them where checked; `certified` passes only when `coverage.level` is
    /// `certified` too (every quantity proven at every instant).
    #[serde(default)]
    pub require: Require,
    /// The tolerance tube: how far the platform may be off the commanded motion. A pass then
    /// needs every motion in the tube within every leg limit (`tube` in the report says how
    /// much of each margin it took). Absent: the commanded motion alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking_error: Option<tube::TrackingError>,
    /// Request-level derating of the platform's limits, for a what-if without editing its
    /// description. Absent: the described limits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derate: Option<crate::model::derate::Derate>,
    /// Soft-start length the advice tries (s). Default 5.
    #[serde(default = "default_soft_start")]
    pub soft_start_s: f64,
    /// Not an API option: false lets a series (kept only for drawing charts, never sent)
    /// carry the rigorous condition-number bound where the exact value is not needed,
    /// instead of an exact evaluation at every sample.
    #[serde(skip, default = "default_true")]
    pub series_exact_condition: bool,
}

/// What a pass needs.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    ToSchema,
    strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Require {
    /// No limit exceeded where it was checked.
    #[default]
    Samples,
    /// No limit exceeded, and every quantity certified at every instant.
    Certified,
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
            between_samples: true,
            require: Require::Samples,
            tracking_error: None,
            derate: None,
            soft_start_s: default_soft_start(),
            series_exact_condition: true,
        }
    }
}

/// CallContext a service puts on one check, besides the trajectory's own.
#[derive(Debug, Clone)]
pub struct RunLimits {
    /// Abandon the check when this runs out.
    pub budget: Budget,
    /// Most per-sample series rows.
    pub max_series_rows: usize,
    /// The workers the advice may share its searches with.
    pub workers: crate::ground::workers::Workers,
}

impl Default for RunLimits {
    fn default() -> Self {
        Self {
            budget: Budget::unlimited(),
            max_series_rows: 100_000,
            workers: Default::default(),
        }
    }
}

/// The per-call workspace of a check (Pinocchio's Data): created once per check, reused at
/// every sample.
pub struct CheckWorkspace {
    /// The state of this sample: kinematics, forces, capacities, supports.
    state: StateData,
    cond: ConditionTracker,
    legs: Vec<LegMonitors>,
    stats: Vec<LegStats>,
    singularity: Tracker,
    finite: finite::NonFiniteMonitor,
    sink: Sink,
    /// The largest exact condition number so far, and when.
    kappa_max: (f64, f64),
    /// The tolerance tube, when asked.
    tube: Option<tube::TubeCheck>,
}

impl CheckWorkspace {
    pub fn new(machine: &Machine, options: &CheckOptions, unit: AngleUnit) -> Result<Self> {
        let model: &Platform = &machine.platform;
        let angle_scale = 1.0 / unit.to_rad();
        let tube = options
            .tracking_error
            .as_ref()
            .map(|te| tube::TubeCheck::new(te, model))
            .transpose()?;
        Ok(Self {
            state: StateData::new(machine),
            cond: ConditionTracker::new(model.actuated.len(), model.free_count()),
            legs: model
                .legs
                .iter()
                .enumerate()
                .map(|(i, leg)| LegMonitors::new(i, leg, unit.label(), angle_scale))
                .collect(),
            stats: vec![LegStats::default(); model.legs.len()],
            singularity: Tracker::new(MonitorInfo::new(
                ViolationKind::Singularity,
                None,
                model.singularity_limit,
                "1",
            )),
            finite: finite::NonFiniteMonitor::new(model),
            sink: Sink::new(options.max_violations),
            kappa_max: (0.0, 0.0),
            tube,
        })
    }

    /// The condition number of this sample: exact where it may break the limit or raise the
    /// maximum (or a series wants it), a rigorous bound elsewhere.
    #[inline]
    fn condition(&mut self, model: &Platform, t: f64, exact: bool) -> f64 {
        if self.tube.is_some() {
            return self.condition_in_tube(model, t, exact);
        }
        let threshold = if exact {
            0.0
        } else {
            (self.kappa_max.0 * (1.0 + conditioning::MAX_SLACK)).min(model.singularity_limit)
        };
        let (kappa, was_exact) = self.cond.screen(&self.state.kin.rows, threshold);
        if was_exact && kappa > self.kappa_max.0 {
            self.kappa_max = (kappa, t);
        }
        self.singularity
            .step(t, kappa, kappa - model.singularity_limit, &mut self.sink);
        kappa
    }

    /// `condition` in a tube whose poses' Jacobians lie within a shift D of this sample's:
    /// the singularity limit watched on their bound, (sigma_max + D) / (sigma_min - D) (see
    /// `Tube::row_shift`), the commanded value returned and its maximum kept as without a
    /// tube. Exact where either may reach its threshold, a Weyl bound elsewhere. The bound
    /// grows with D, so a Weyl bound that passes with the shift at the legs' floors
    /// (`Tube::floor_shift`) passes with this sample's own, which is then not computed: the
    /// watched bound is below the limit either way, and a monitor fed a value below its
    /// limit only closes what is open.
    fn condition_in_tube(&mut self, model: &Platform, t: f64, exact: bool) -> f64 {
        let limit = model.singularity_limit;
        let slack = 1.0 + conditioning::MAX_SLACK;
        let tube = self.tube.as_ref();
        let widest = (tube.map_or(0.0, |tc| tc.widest_condition()) * slack).min(limit);
        let commanded_threshold = if exact {
            0.0
        } else {
            (self.kappa_max.0 * slack).min(limit)
        };
        let legs = &self.state.kin.legs;
        let floor_shift =
            tube.and_then(|tc| tc.tube.floor_shift(&model.actuated, |i| legs[i].length));
        let rows = &self.state.kin.rows;
        let weyl = self.cond.weyl_bounds(rows);
        let passes = |s: (f64, f64), shift: f64| {
            conditioning::ratio(s.0 - shift, s.1 + shift) < widest
                && conditioning::ratio(s.0, s.1) < commanded_threshold
        };
        if let (Some(s), Some(d)) = (weyl, floor_shift)
            && passes(s, d)
        {
            let in_tube = conditioning::ratio(s.0 - d, s.1 + d);
            self.singularity
                .step(t, in_tube, in_tube - limit, &mut self.sink);
            return conditioning::ratio(s.0, s.1);
        }
        let shift = tube.map_or(0.0, |tc| {
            tc.tube.row_shift(&model.actuated, |i| legs[i].length)
        });
        let wide = |s: (f64, f64)| conditioning::ratio(s.0 - shift, s.1 + shift);
        let sigma = match weyl.filter(|&s| passes(s, shift)) {
            Some(s) => s,
            None => {
                let s = self.cond.exact_extremes(rows);
                let kappa = conditioning::ratio(s.0, s.1);
                if kappa > self.kappa_max.0 {
                    self.kappa_max = (kappa, t);
                }
                if let Some(tc) = self.tube.as_mut() {
                    tc.note_condition(wide(s), kappa, t);
                }
                s
            }
        };
        let in_tube = wide(sigma);
        self.singularity
            .step(t, in_tube, in_tube - limit, &mut self.sink);
        conditioning::ratio(sigma.0, sigma.1)
    }

    /// After a later part's first sample: the intervals open began there
    /// (`Tracker::mark_head`).
    fn mark_heads(&mut self) {
        self.legs.iter_mut().for_each(LegMonitors::mark_heads);
        self.singularity.mark_head();
        self.finite.mark_heads();
    }

    /// This workspace, its part of the samples checked, followed by `later`'s, the part
    /// right after it: what one pass over both would hold. The intervals join as one
    /// tracker's (`Tracker::join`, in the order a sample steps them: legs, condition number,
    /// non-finite), the extremes as one pass keeps them (the earlier on a tie), the
    /// condition number's exact evaluations add up. Each part screened its condition
    /// numbers against its own running maximum, so a joined check may evaluate more of them
    /// exactly than one pass; the maximum is exact either way.
    fn join(&mut self, later: CheckWorkspace) {
        let CheckWorkspace {
            cond,
            legs,
            stats,
            singularity,
            finite,
            mut sink,
            kappa_max,
            tube,
            ..
        } = later;
        for (a, b) in self.legs.iter_mut().zip(legs) {
            a.join(b, &mut self.sink, &mut sink);
        }
        self.singularity
            .join(singularity, &mut self.sink, &mut sink);
        self.finite.join(finite, &mut self.sink, &mut sink);
        self.sink.take_in(sink);
        for (a, b) in self.stats.iter_mut().zip(&stats) {
            a.then(b);
        }
        if kappa_max.0 > self.kappa_max.0 {
            self.kappa_max = kappa_max;
        }
        self.cond.exact_evaluations += cond.exact_evaluations;
        if let (Some(a), Some(b)) = (self.tube.as_mut(), tube.as_ref()) {
            a.then(b);
        }
    }

    /// Close every open interval.
    fn close(&mut self) {
        for lm in &mut self.legs {
            lm.close(&mut self.sink);
        }
        self.singularity.close(&mut self.sink);
        self.finite.close(&mut self.sink);
    }
}

/// Samples between two looks at the budget: at most about 3 ms of work with every monitor
/// and the force solver (under 40 us a sample), so an abandoned check stops promptly.
const BUDGET_STRIDE: usize = 64;

/// Check `tr` against every limit of `machine`: the kinematic monitors always, and with its
/// dynamics the inverse dynamics at every sample (force peaks, capacities, gas pressures,
/// the force distribution, hinges and feet).
/// The samples and the search between them: `passes`.
pub fn run(
    machine: &Machine,
    tr: &Trajectory,
    options: &CheckOptions,
    unit: AngleUnit,
    limits: &RunLimits,
) -> Result<CheckReport> {
    let model: &Platform = &machine.platform;
    let mut series = plan_series(machine, tr, options, limits)?;
    let mut ws = CheckWorkspace::new(machine, options, unit)?;
    let mut forces = machine.dynamics.as_ref().map(|dm| {
        let tube = ws.tube.as_ref().map(|t| &t.tube);
        forces::ForceMonitors::new(model, machine, dm, options.feasibility, tube)
    });
    // The search between samples counts as a second pass over the samples.
    let pass_count = 1 + u64::from(options.between_samples);
    limits.budget.announce(pass_count * tr.len() as u64);
    let inputs = Inputs {
        machine,
        tr,
        options,
        limits,
    };
    let findings = passes(inputs, unit, &mut ws, forces.as_mut(), &mut series)?;
    let dynamics = forces.as_mut().map(|f| {
        f.close(&mut ws.sink);
        f.summary(model)
    });
    let coverage = coverage(machine, options, &ws, findings);
    let force_uses = forces.as_ref().and_then(|f| f.tube_uses(model));
    let tube = tube_report(machine, options, &mut ws, force_uses);
    Ok(report::build(
        model,
        tr,
        unit,
        ws,
        series,
        dynamics,
        (coverage, options.require, tube),
    ))
}

/// Both passes over the samples, the check at each and the search between them, into `ws`
/// (the search's findings returned). The search is fed each sample's kinematics by the
/// samples' pass, so one worker evaluates every sample once. A kinematic check of many
/// samples runs in two parts of its samples (`part_starts`), each its own workspace and
/// search, the second on a second CPU worker when one is free; with a series, only the
/// search is in parts, the second evaluating its own kinematics beside the samples; with
/// forces, the whole search does so. The parts are joined in time order
/// (`CheckWorkspace::join`, `Between::join`: what one pass would hold) and the search's
/// intervals taken in after the samples': the report is the same, bit for bit, on one
/// worker or two.
fn passes(
    inputs: Inputs,
    unit: AngleUnit,
    ws: &mut CheckWorkspace,
    forces: Option<&mut forces::ForceMonitors>,
    series: &mut Option<Series>,
) -> Result<between::Findings> {
    let Inputs {
        machine,
        tr,
        options,
        limits,
    } = inputs;
    let tube = ws.tube.as_ref().map(|t| t.tube.clone());
    let starts = part_starts(machine, tr, series.is_some());
    let (mut search, not_searched) =
        match search_parts(machine, tr, options, unit, limits, tube.as_ref(), &starts) {
            Ok(parts) => (parts, None),
            Err(why) => (Vec::new(), Some(why)),
        };
    let (first, mut lanes) = later_parts(inputs, unit, series.is_some(), &starts, &mut search)?;
    // With forces the samples' pass is the longer (119 ms against the search's 35 on TC1),
    // and the whole search on a second worker takes 0.76x the time. Held until both end.
    let forces_beside = machine.dynamics.is_some() && !search.is_empty();
    let wanted = if forces_beside || !lanes.is_empty() || search.len() > 1 {
        2
    } else {
        1
    };
    let share = limits.workers.take(wanted);
    let two = share.count >= 2;
    let beside_search = if two && lanes.is_empty() {
        search.pop()
    } else {
        None
    };
    let beside_lane = if two { lanes.pop() } else { None };
    let (done, beside_lane, beside_search) = std::thread::scope(|s| {
        let lane = beside_lane.map(|(samples, mut lws, mut parts)| {
            s.spawn(move || {
                sample_part(inputs, &mut lws, None, &mut None, &mut parts, samples)
                    .map(|()| (lws, parts))
            })
        });
        let alone = beside_search.map(|(b, mut sink)| {
            s.spawn(move || b.run(tr, &limits.budget, &mut sink).map(|b| (b, sink)))
        });
        let sampled = sample_part(inputs, ws, forces, series, &mut search, first);
        // On one worker, the later parts of the samples one after the other.
        let done: Result<Vec<_>> = lanes
            .into_iter()
            .map(|(samples, mut lws, mut parts)| {
                sample_part(inputs, &mut lws, None, &mut None, &mut parts, samples)
                    .map(|()| (lws, parts))
            })
            .collect();
        fn joined<T>(h: std::thread::ScopedJoinHandle<'_, T>) -> T {
            h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
        }
        let lane: Option<Result<_>> = lane.map(joined);
        let alone: Option<Result<_>> = alone.map(joined);
        sampled?;
        Ok::<_, crate::ground::error::Error>((done?, lane.transpose()?, alone.transpose()?))
    })?;
    drop(share);
    for (lws, parts) in done.into_iter().chain(beside_lane) {
        ws.join(lws);
        search.extend(parts);
    }
    search.extend(beside_search);
    Ok(join_search(ws, search).unwrap_or_else(|| not_searched.expect("not searched")))
}

/// A later part of the samples: its samples, its workspace and its search's part.
type Lane<'a> = (
    std::ops::Range<usize>,
    CheckWorkspace,
    Vec<(between::Between<'a>, Sink)>,
);

/// The first part's samples, and the later parts (`part_starts`) where a kinematic check
/// without a series splits its samples, each taking its own part of the `search`.
fn later_parts<'a>(
    Inputs {
        machine,
        tr,
        options,
        ..
    }: Inputs,
    unit: AngleUnit,
    series: bool,
    starts: &[usize],
    search: &mut Vec<(between::Between<'a>, Sink)>,
) -> Result<(std::ops::Range<usize>, Vec<Lane<'a>>)> {
    if machine.dynamics.is_some() || series || starts.len() < 2 {
        return Ok((0..tr.len(), Vec::new()));
    }
    let mut later = search.split_off(search.len().min(1)).into_iter();
    let mut lanes = Vec::new();
    for (j, &s) in starts.iter().enumerate().skip(1) {
        let samples = s..starts.get(j + 1).copied().unwrap_or(tr.len());
        let ws = CheckWorkspace::new(machine, options, unit)?;
        lanes.push((samples, ws, later.next().into_iter().collect()));
    }
    Ok((0..starts[1], lanes))
}

/// The search's parts joined in time order (`Between::join`) and their intervals taken
/// into `ws` after the samples' (None without a search).
fn join_search(
    ws: &mut CheckWorkspace,
    search: Vec<(between::Between, Sink)>,
) -> Option<between::Findings> {
    let mut parts = search.into_iter();
    let (mut whole, mut found) = parts.next()?;
    for (b, sink) in parts {
        whole = whole.join(b, &mut found, sink);
    }
    ws.sink.take_in(found);
    Some(whole.finish())
}

/// Below this many samples a kinematic check searches in one part: a second worker's start
/// would cost more than it saves.
const SPLIT_MIN_SAMPLES: usize = 2048;

/// With a series, the share of the steps in the first part of a kinematic check's search,
/// the one the samples' pass feeds: the other part on a second worker evaluates its own
/// kinematics too.
const FED_SHARE: f64 = 1.0 / 3.0;

/// A kinematic check's search is always split; tests turn it off (on their thread) to
/// compare with one part.
#[cfg(not(test))]
mod split {
    pub fn on() -> bool {
        true
    }
}

#[cfg(test)]
mod split {
    use std::cell::Cell;

    thread_local! {
        static SPLIT: Cell<bool> = const { Cell::new(true) };
    }

    pub fn on() -> bool {
        SPLIT.with(Cell::get)
    }

    /// Split or not the searches of checks started on this thread.
    pub fn set(on: bool) {
        SPLIT.with(|s| s.set(on));
    }
}

/// Where the parts of a check begin (the first at 0): two halves for a kinematic check of
/// `SPLIT_MIN_SAMPLES` or more, its samples and its search each in two; with a series, kept
/// in sample order, only the search in two, its first `FED_SHARE` fed by the samples. One
/// part otherwise. They depend on the check alone, never on the workers free, so that the
/// report does not either.
fn part_starts(machine: &Machine, tr: &Trajectory, series: bool) -> Vec<usize> {
    let kinematic = machine.dynamics.is_none();
    let fractions: &[f64] = match (
        split::on() && kinematic && tr.len() >= SPLIT_MIN_SAMPLES,
        series,
    ) {
        (false, _) => &[],
        (true, false) => &[0.5],
        (true, true) => &[FED_SHARE],
    };
    between::Between::part_starts(tr.len(), fractions)
}

/// The search between samples in parts of the steps from each of `starts`, each with its
/// own sink (or why there is no search).
fn search_parts<'a>(
    machine: &'a Machine,
    tr: &'a Trajectory,
    options: &CheckOptions,
    unit: AngleUnit,
    limits: &RunLimits,
    tube: Option<&'a tube::Tube>,
    starts: &[usize],
) -> std::result::Result<Vec<(between::Between<'a>, Sink)>, between::Findings> {
    let ends = starts.iter().skip(1).copied().chain([usize::MAX]);
    starts
        .iter()
        .zip(ends)
        .map(|(&first, last)| {
            let b = searcher(machine, tr, options, unit, limits, tube)?;
            Ok((b.part(first, last), Sink::new(options.max_violations)))
        })
        .collect()
}

/// What one check reads.
#[derive(Clone, Copy)]
struct Inputs<'a> {
    machine: &'a Machine,
    tr: &'a Trajectory,
    options: &'a CheckOptions,
    limits: &'a RunLimits,
}

/// The check at every sample of `samples`: the state, the leg monitors, the start, the
/// condition number and the forces, into `ws`, each sample's kinematics fed to the `search`
/// parts that cover it (begun and ended here), and the next part's first sample to them as
/// well. Its intervals are closed where `samples` ends the trajectory (an earlier part's
/// are left open for `CheckWorkspace::join`), the forces' left open.
fn sample_part(
    inputs: Inputs,
    ws: &mut CheckWorkspace,
    mut forces: Option<&mut forces::ForceMonitors>,
    series: &mut Option<Series>,
    search: &mut [(between::Between, Sink)],
    samples: std::ops::Range<usize>,
) -> Result<()> {
    let Inputs {
        machine,
        tr,
        options,
        limits,
    } = inputs;
    let model: &Platform = &machine.platform;
    let ask = Ask::all(if options.feasibility {
        Distribution::Optimum
    } else {
        Distribution::LeastSquares
    });
    search.iter_mut().for_each(|(b, _)| b.begin(tr));
    let first = samples.start;
    for i in samples.clone() {
        if (i - first).is_multiple_of(BUDGET_STRIDE) {
            limits.budget.check()?;
            if i > first {
                limits.budget.advance(BUDGET_STRIDE as u64);
            }
        }
        let t = tr.time_s[i];
        let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
        ws.state.set_time(machine, t);
        let solved = state::evaluate(machine, &m, ask, &mut ws.state).is_ok();
        if let Some(tc) = ws.tube.as_mut() {
            tc.set_motion(&m);
        }
        legs::step(
            model,
            &ws.state.kin.legs,
            &mut ws.legs,
            &mut ws.stats,
            &mut ws.finite,
            t,
            &mut ws.sink,
            ws.tube.as_mut(),
        );
        if i == 0 {
            start::check(model, tr, &ws.state.kin.legs, &mut ws.sink);
        }
        kinematics::scaled_rows(model, &m, &mut ws.state.kin);
        let wants_series = series.as_ref().is_some_and(|s| s.wants(i));
        let kappa = ws.condition(model, t, wants_series && options.series_exact_condition);
        let solved = match forces.as_deref_mut() {
            Some(f) => {
                f.widen(model, &m, &ws.state, solved);
                f.step(model, &ws.state, solved, t, &mut ws.sink, &mut ws.finite)
            }
            None => false,
        };
        ws.finite.end_sample(t, &mut ws.sink);
        if i == first && first > 0 {
            ws.mark_heads();
        }
        if let Some(s) = series.as_mut().filter(|_| wants_series) {
            push_series(s, t, ws, forces.as_deref(), solved, kappa);
        }
        // Last: the search keeps this sample's kinematics and leaves an earlier one's.
        for (b, found) in search.iter_mut() {
            b.visit(tr, i, &mut ws.state.kin, &limits.budget, found)?;
        }
    }
    end_part(inputs, ws, search, samples)
}

/// The end of a part of the samples: the budget's count for the samples since the last
/// stride (so that done reaches what was announced), the next part's first sample to the
/// search (its kinematics, for the search alone, where the part's steps end), the search
/// ended, and the intervals closed where `samples` ends the trajectory.
fn end_part(
    Inputs {
        machine,
        tr,
        limits,
        ..
    }: Inputs,
    ws: &mut CheckWorkspace,
    search: &mut [(between::Between, Sink)],
    samples: std::ops::Range<usize>,
) -> Result<()> {
    let model: &Platform = &machine.platform;
    let n = samples.len();
    let counted = n.saturating_sub(1) / BUDGET_STRIDE * BUDGET_STRIDE;
    limits.budget.advance((n - counted) as u64);
    if samples.end < tr.len() && !search.is_empty() {
        let i = samples.end;
        let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
        kinematics::inverse(model, &m, &mut ws.state.kin);
        kinematics::scaled_rows(model, &m, &mut ws.state.kin);
        for (b, found) in search.iter_mut() {
            b.visit(tr, i, &mut ws.state.kin, &limits.budget, found)?;
        }
    }
    for (b, found) in search.iter_mut() {
        b.end(tr, found);
    }
    if samples.end == tr.len() {
        ws.close();
    }
    Ok(())
}

/// The series the options ask for, with the columns this machine has.
fn plan_series(
    machine: &Machine,
    tr: &Trajectory,
    options: &CheckOptions,
    limits: &RunLimits,
) -> Result<Option<Series>> {
    let dynamics = machine.dynamics.is_some();
    let shape = report::SeriesShape {
        legs: machine.platform.legs.len(),
        forces: dynamics,
        hinges: dynamics && machine.hinges.is_some(),
        feet: dynamics && machine.feet.is_some(),
    };
    report::Series::plan(tr, options, limits, shape)
}

/// One row of the series: the kinematics, and the forces and supports where solved.
fn push_series(
    s: &mut Series,
    t: f64,
    ws: &CheckWorkspace,
    forces: Option<&forces::ForceMonitors>,
    solved: bool,
    kappa: f64,
) {
    let f = forces.map(|_| {
        solved
            .then_some(ws.state.dynamics.as_ref())
            .flatten()
            .map(|d| d.forces.as_slice())
    });
    // A singular force system skipped the supports this sample: none, not the last.
    let supports = forces
        .filter(|_| solved)
        .map_or([None, None], |f| f.supports_sample());
    s.push(t, &ws.state.kin, kappa, f, supports);
}

/// The search between samples, when asked and possible; else why there is none.
fn searcher<'a>(
    machine: &'a Machine,
    tr: &'a Trajectory,
    options: &CheckOptions,
    unit: AngleUnit,
    limits: &RunLimits,
    tube: Option<&'a tube::Tube>,
) -> std::result::Result<between::Between<'a>, between::Findings> {
    if !options.between_samples {
        return Err(between::Findings::NotSearched(
            "not looked between samples (options.between_samples is false)".into(),
        ));
    }
    let ip = tr.interpolant().map_err(|why| {
        limits.budget.advance(tr.len() as u64);
        between::Findings::NotSearched(why.into())
    })?;
    Ok(between::Between::new(
        &machine.platform,
        ip,
        tube,
        unit.label(),
        1.0 / unit.to_rad(),
    ))
}

/// What the verdict covers: the leg limits from the search, the rest at samples only.
fn coverage(
    machine: &Machine,
    options: &CheckOptions,
    ws: &CheckWorkspace,
    findings: between::Findings,
) -> between::Coverage {
    let violated = |k: ViolationKind| ws.sink.kept.iter().any(|v| v.kind == k);
    let mut only = Vec::new();
    if !findings.searched_singularity() {
        only.push((ViolationKind::Singularity, ws.singularity.count() > 0));
    }
    only.extend(force_kinds(machine, options).map(|k| (k, violated(k))));
    between::Coverage::assemble(&ws.legs, ws.singularity.count() > 0, findings, &only)
}

/// What the tube took of each margin (the force limits' `force_uses` among them, when the
/// check has forces); the quantities it widens in part, and those it does not widen.
fn tube_report(
    machine: &Machine,
    options: &CheckOptions,
    ws: &mut CheckWorkspace,
    force_uses: Option<Vec<tube::TubeUse>>,
) -> Option<tube::TubeReport> {
    let t = ws.tube.take()?;
    let mut commanded_only = Vec::new();
    if t.condition.is_none() {
        commanded_only.push(ViolationKind::Singularity);
    }
    let (partly, rest): (Vec<_>, Vec<_>) =
        force_kinds(machine, options).partition(|k| tube::forces::FORCE_KINDS.contains(k));
    commanded_only.extend(rest);
    let mut report = t.report(&ws.legs, commanded_only, partly);
    report.limits.extend(force_uses.unwrap_or_default());
    Some(report)
}

/// The force limits a check of `machine` watches (none without dynamics).
fn force_kinds(machine: &Machine, options: &CheckOptions) -> impl Iterator<Item = ViolationKind> {
    let dynamics = machine.dynamics.is_some();
    [
        (ViolationKind::ForcePush, true),
        (ViolationKind::ForcePull, true),
        (ViolationKind::ForceDistribution, options.feasibility),
        (ViolationKind::PayloadHinges, machine.hinges.is_some()),
        (ViolationKind::BaseSupports, machine.feet.is_some()),
    ]
    .into_iter()
    .filter(move |&(_, on)| dynamics && on)
    .map(|(k, _)| k)
}

#[cfg(test)]
mod tests;
