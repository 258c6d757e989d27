//! Advice for a failing trajectory: per event, the largest amplitude scale over its window
//! at which the window passes (`local`); then the largest amplitude scale in (0, 1] and
//! the smallest time stretch >= 1 at which the whole trajectory passes every check, and
//! whether a soft start removes the violations of its first seconds. Each answer comes from re-running the whole check
//! (kinematics, dynamics, feasibility, hinges) on the transformed trajectory, by bisection,
//! and the value reported is one that was checked and passed.

use serde::Serialize;
use utoipa::ToSchema;

use crate::analysis::check::{self, CheckOptions, CheckReport, RunLimits, Verdict};
use crate::description::AngleUnit;
use crate::ground::error::{Error, Result};
use crate::physics::machine::Machine;
use crate::trajectory::Trajectory;

mod local;
pub use local::{EventAdvice, NoLocalRemedy};

/// Bisection stops when the amplitude bracket is this narrow.
pub(crate) const AMPLITUDE_TOLERANCE: f64 = 1e-3;
/// Bisection stops when the time-stretch bracket is this narrow (relative).
pub(crate) const STRETCH_TOLERANCE: f64 = 1e-2;
/// Largest time stretch tried.
pub(crate) const MAX_STRETCH: f64 = 16.0;

/// What a soft start does to the first seconds.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SoftStartAdvice {
    /// Ramp length (s), quintic.
    pub length_s: f64,
    /// Violation intervals that begin within the ramp's span, without and with it.
    pub startup_violations_before: usize,
    pub startup_violations_after: usize,
    /// True when none begins there with the soft start.
    pub removes_startup_violations: bool,
    /// The whole check passes with the soft start.
    pub passes: bool,
}

/// Whether the advice finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum AdviceStatus {
    /// Every search finished: the figures are checked answers.
    Complete,
    /// Its share of the time budget ran out first: no figures, the verdict stands.
    Incomplete,
}

/// Advice for a failing trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Advice {
    pub status: AdviceStatus,
    /// Per event of the report (`events`, in order): a local remedy, re-checked.
    pub events: Vec<EventAdvice>,
    /// The whole check passes with every local remedy applied together; absent when no
    /// event has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub local_remedies_pass: Option<bool>,
    /// Largest scale of the offsets from neutral (to 0.001) at which the check passes;
    /// absent when even the neutral pose at rest fails.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude_scale: Option<f64>,
    /// Smallest time stretch (to 1 %) at which it passes; absent when 16x does not, or when
    /// a violation depends on the pose alone (stroke, joint angle, singularity: the same
    /// poses at any speed; none is tried then).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_stretch: Option<f64>,
    /// What a soft start does (absent when the advice is incomplete).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub soft_start: Option<SoftStartAdvice>,
    /// Whole checks that decided this advice (the same on any number of workers; a second
    /// worker may run a few more ahead whose answers go unused).
    pub checks_run: usize,
    /// One sentence for the operator.
    pub summary: String,
}

struct Runner<'a> {
    machine: &'a Machine,
    options: CheckOptions,
    unit: AngleUnit,
    limits: RunLimits,
    runs: usize,
    /// The transformed trajectory, its buffers reused from check to check.
    buf: Trajectory,
}

/// Fills a runner's buffer with the trajectory at a search's point.
type Fill<'t> = &'t (dyn Fn(f64, &mut Trajectory) + Sync);

impl Runner<'_> {
    fn run(&mut self, tr: &Trajectory) -> Result<CheckReport> {
        self.runs += 1;
        check::run(self.machine, tr, &self.options, self.unit, &self.limits)
    }

    /// It passes, start steps apart: a jump from rest stays at any scale or stretch, and
    /// the soft start is the remedy the advice gives for it.
    fn passes(&mut self, tr: &Trajectory) -> Result<bool> {
        let r = self.run(tr)?;
        Ok(r.verdict == Verdict::Pass || only_start_steps(&r))
    }

    /// Whether the trajectory `fill` makes at `x` passes.
    fn passes_at(&mut self, fill: Fill, x: f64) -> Result<bool> {
        let mut tr = std::mem::take(&mut self.buf);
        fill(x, &mut tr);
        let passed = self.passes(&tr);
        self.buf = tr;
        passed
    }
}

/// Every violation of `r` is a start step (and nothing else keeps it from passing).
fn only_start_steps(r: &CheckReport) -> bool {
    let short = r.require == check::Require::Certified
        && r.coverage.level != check::between::CoverageLevel::Certified;
    r.violation_count > 0
        && r.violation_count == r.violations.len()
        && r.violations
            .iter()
            .all(|v| v.kind == check::ViolationKind::StartStep)
        && !short
}

/// Advice for `tr`, which failed the check with `failed`.
pub(crate) fn advise(
    machine: &Machine,
    tr: &Trajectory,
    failed: &CheckReport,
    options: &CheckOptions,
    unit: AngleUnit,
    limits: &RunLimits,
) -> Result<Advice> {
    // A second worker, when one is free, checks ahead in each search: the same points are
    // decided as one after the other, so the answer does not change. With it, each check
    // runs on its one worker; without, a check may still take a free worker of its own.
    let share = limits.workers.take(2);
    let inner = if share.count >= 2 {
        crate::ground::workers::Workers::default()
    } else {
        limits.workers.clone()
    };
    let r = Runner {
        machine,
        options: CheckOptions {
            series_every: None,
            max_violations: usize::MAX,
            tipover: false,
            advice: false,
            ..options.clone()
        },
        unit,
        limits: RunLimits {
            max_series_rows: 0,
            workers: inner,
            ..limits.clone()
        },
        runs: 0,
        buf: Trajectory::default(),
    };
    let other = Runner {
        options: r.options.clone(),
        limits: r.limits.clone(),
        buf: Trajectory::default(),
        ..r
    };
    let mut pair = Pair {
        a: r,
        b: (share.count >= 2).then_some(other),
        unused: 0,
    };
    if only_start_steps(failed) {
        let advice = start_only(&mut pair, tr, failed, options.soft_start_s);
        drop(share);
        return advice;
    }
    // A time stretch visits the same poses: it cannot cure a pose-only violation.
    let mut pose_kinds: Vec<&str> = failed
        .violations
        .iter()
        .filter(|v| v.kind.pose_only())
        .map(|v| v.kind.label())
        .collect();
    pose_kinds.sort_unstable();
    pose_kinds.dedup();
    let mut found = Found::default();
    let stopped = match search(
        &mut pair,
        tr,
        failed,
        options.soft_start_s,
        &pose_kinds,
        &mut found,
    ) {
        Ok(()) => None,
        Err(Error::DeadlineExceeded { budget_s }) => Some(budget_s),
        Err(e) => return Err(e),
    };
    drop(share);
    let checks_run = pair.a.runs + pair.b.as_ref().map_or(0, |b| b.runs) - pair.unused;
    Ok(found.advice(failed, &pose_kinds, stopped, checks_run))
}

/// What the searches found, each in its turn; those the budget stopped are absent.
#[derive(Default)]
struct Found {
    local: Option<local::Local>,
    amplitude_scale: Option<Option<f64>>,
    time_stretch: Option<Option<f64>>,
    soft_start: Option<SoftStartAdvice>,
}

/// The searches in order of use to an operator: per event, then the global scale, stretch
/// and soft start. What each finds is kept in `found` as it finishes.
fn search(
    pair: &mut Pair,
    tr: &Trajectory,
    failed: &CheckReport,
    soft_start_s: f64,
    pose_kinds: &[&str],
    found: &mut Found,
) -> Result<()> {
    found.local = Some(local::remedies(pair, tr, failed)?);
    found.amplitude_scale = Some(amplitude(pair, tr)?);
    found.time_stretch = Some(if pose_kinds.is_empty() {
        stretch(pair, tr)?
    } else {
        None
    });
    found.soft_start = Some(soft(pair, tr, failed, soft_start_s)?);
    Ok(())
}

impl Found {
    /// The advice: complete, or `stopped` at its share of the budget (s) with what
    /// finished before.
    fn advice(
        self,
        failed: &CheckReport,
        pose_kinds: &[&str],
        stopped: Option<f64>,
        checks_run: usize,
    ) -> Advice {
        let local = self
            .local
            .as_ref()
            .map_or_else(String::new, |l| local_summary(failed, l));
        let summary = match (stopped, &self.soft_start) {
            (None, Some(soft)) => {
                let global = global_summary(
                    self.amplitude_scale.flatten(),
                    self.time_stretch.flatten(),
                    pose_kinds,
                    soft,
                );
                match local.is_empty() {
                    true => capitalised(global),
                    false => capitalised(local + ". Globally: " + &global),
                }
            }
            (stopped, _) => incomplete_summary(&local, self.amplitude_scale, stopped),
        };
        let (events, local_remedies_pass) = self
            .local
            .map_or((Vec::new(), None), |l| (l.events, l.together_pass));
        Advice {
            status: match stopped {
                None => AdviceStatus::Complete,
                Some(_) => AdviceStatus::Incomplete,
            },
            events,
            local_remedies_pass,
            amplitude_scale: self.amplitude_scale.flatten(),
            time_stretch: self.time_stretch.flatten(),
            soft_start: self.soft_start,
            checks_run,
            summary,
        }
    }
}

/// What an advice stopped at its share of the budget (`share_s`) says: what it found
/// before, and that the verdict is whole.
fn incomplete_summary(local: &str, scale: Option<Option<f64>>, share_s: Option<f64>) -> String {
    let mut found = Vec::new();
    if !local.is_empty() {
        found.push(capitalised(local.to_string()) + ".");
    }
    if let Some(Some(a)) = scale {
        found.push(format!(
            "Globally: scale the motion to {:.1} % of its amplitude.",
            100.0 * a
        ));
    }
    found.push(format!(
        "The advice did not finish within its share of the time budget ({:.1} s) and was \
         stopped there; the verdict above is complete. Send `advice: false` to skip it, or \
         submit the check as a job (POST /v1/checks) for a longer budget.",
        share_s.unwrap_or(0.0)
    ));
    found.join(" ")
}

/// The motion passes at full scale and speed: only its start needs the remedy.
fn start_only(
    pair: &mut Pair,
    tr: &Trajectory,
    failed: &CheckReport,
    soft_s: f64,
) -> Result<Advice> {
    let soft_start = soft(pair, tr, failed, soft_s)?;
    let local = local::remedies(pair, tr, failed)?;
    let summary = format!(
        "Only the start fails: the first sample moves, a velocity step from rest; {}.",
        soft_sentence(&soft_start)
    );
    Ok(Advice {
        status: AdviceStatus::Complete,
        events: local.events,
        local_remedies_pass: local.together_pass,
        amplitude_scale: Some(1.0),
        time_stretch: Some(1.0),
        soft_start: Some(soft_start),
        checks_run: pair.a.runs + pair.b.as_ref().map_or(0, |b| b.runs) - pair.unused,
        summary,
    })
}

/// One runner, or two that check side by side.
struct Pair<'a> {
    a: Runner<'a>,
    b: Option<Runner<'a>>,
    /// Checks run ahead whose answer the search did not need.
    unused: usize,
}

impl Pair<'_> {
    /// Check `x` and, when there is a second runner, `y` at the same time.
    fn both<T: Send>(
        &mut self,
        x: impl FnOnce(&mut Runner) -> Result<T> + Send,
        y: Option<impl FnOnce(&mut Runner) -> Result<T> + Send>,
    ) -> Result<(T, Option<T>)> {
        match (self.b.as_mut(), y) {
            (Some(b), Some(y)) => std::thread::scope(|s| {
                let other = s.spawn(|| y(b));
                let first = x(&mut self.a);
                let second = other
                    .join()
                    .unwrap_or_else(|p| std::panic::resume_unwind(p));
                Ok((first?, Some(second?)))
            }),
            _ => Ok((x(&mut self.a)?, None)),
        }
    }

    fn parallel(&self) -> bool {
        self.b.is_some()
    }
}

/// A bisection on a pass/fail question: `pass_up` says which end a pass moves (the lower
/// end for the amplitude, the upper for the stretch); `mid` and `done` shape the bracket.
struct Bisection<'t> {
    lo: f64,
    hi: f64,
    pass_up: bool,
    mid: fn(f64, f64) -> f64,
    done: fn(f64, f64) -> bool,
    trajectory: Fill<'t>,
}

impl Bisection<'_> {
    fn narrow(&mut self, m: f64, passed: bool) {
        if passed == self.pass_up {
            self.lo = m;
        } else {
            self.hi = m;
        }
    }

    /// The bracket's next point if `m` goes the way of `passed`.
    fn next_if(&self, m: f64, passed: bool) -> Option<f64> {
        let (lo, hi) = if passed == self.pass_up {
            (m, self.hi)
        } else {
            (self.lo, m)
        };
        (!(self.done)(lo, hi)).then(|| (self.mid)(lo, hi))
    }

    /// Bisect until `done`. With two runners the midpoint and the next midpoint on its
    /// passing side are checked together; the second is used when the first passes (on
    /// average 1.5 steps a round), so the points decided are those of the plain bisection.
    fn run(mut self, pair: &mut Pair) -> Result<(f64, f64)> {
        while !(self.done)(self.lo, self.hi) {
            let m = (self.mid)(self.lo, self.hi);
            let ahead = if pair.parallel() {
                self.next_if(m, true)
            } else {
                None
            };
            let fill = self.trajectory;
            let (passed, ahead_passed) = pair.both(
                |r| r.passes_at(fill, m),
                ahead.map(|x| move |r: &mut Runner| r.passes_at(fill, x)),
            )?;
            self.narrow(m, passed);
            match (passed, ahead, ahead_passed) {
                (true, Some(x), Some(p)) => self.narrow(x, p),
                (false, Some(_), Some(_)) => pair.unused += 1,
                _ => {}
            }
        }
        Ok((self.lo, self.hi))
    }
}

/// The largest amplitude scale that passes (to `AMPLITUDE_TOLERANCE`), by bisection; None
/// when even the neutral pose at rest fails.
fn amplitude(pair: &mut Pair, tr: &Trajectory) -> Result<Option<f64>> {
    let neutral = pair.a.machine.platform.neutral;
    let scaled = |a: f64, out: &mut Trajectory| tr.scaled_into(&neutral, a, out);
    largest_scale(pair, &scaled)
}

/// The largest `x` in [0, 1] (to `AMPLITUDE_TOLERANCE`) at which `fill(x)` passes, by
/// bisection, given that 1 fails; None when 0 fails too.
fn largest_scale(pair: &mut Pair, fill: Fill) -> Result<Option<f64>> {
    let search = Bisection {
        lo: 0.0,
        hi: 1.0,
        pass_up: true,
        mid: |lo, hi| 0.5 * (lo + hi),
        done: |lo, hi| hi - lo <= AMPLITUDE_TOLERANCE,
        trajectory: fill,
    };
    // Scale 0, and the first midpoint beside it.
    let (rest, half) = pair.both(
        |r| r.passes_at(fill, 0.0),
        pair.parallel()
            .then_some(|r: &mut Runner| r.passes_at(fill, 0.5)),
    )?;
    if !rest {
        pair.unused += usize::from(half.is_some());
        return Ok(None);
    }
    let mut search = search;
    if let Some(p) = half {
        search.narrow(0.5, p);
    }
    Ok(Some(search.run(pair)?.0))
}

/// Double the duration until the check passes (up to MAX_STRETCH; two doublings at a time
/// on two runners), then bisect geometrically.
fn stretch(pair: &mut Pair, tr: &Trajectory) -> Result<Option<f64>> {
    let stretched = |k: f64, out: &mut Trajectory| tr.stretched_into(k, out);
    let (mut lo, mut hi) = (1.0_f64, 2.0_f64);
    loop {
        let next = (hi * 2.0).min(MAX_STRETCH);
        let ahead = (pair.parallel() && hi < MAX_STRETCH).then_some(next);
        let (passed, ahead_passed) = pair.both(
            |r| r.passes_at(&stretched, hi),
            ahead.map(|k| move |r: &mut Runner| r.passes_at(&stretched, k)),
        )?;
        if passed {
            pair.unused += usize::from(ahead_passed.is_some());
            break;
        }
        if hi >= MAX_STRETCH {
            return Ok(None);
        }
        lo = hi;
        hi = next;
        match ahead_passed {
            Some(true) => break,
            Some(false) if hi >= MAX_STRETCH => return Ok(None),
            Some(false) => {
                lo = hi;
                hi = (hi * 2.0).min(MAX_STRETCH);
            }
            None => {}
        }
    }
    let search = Bisection {
        lo,
        hi,
        pass_up: false,
        mid: |lo, hi| (lo * hi).sqrt(),
        done: |lo, hi| hi / lo - 1.0 <= STRETCH_TOLERANCE,
        trajectory: &stretched,
    };
    Ok(Some(search.run(pair)?.1))
}

/// Violations that begin within `span` of the start.
fn startup(report: &CheckReport, t0: f64, span: f64) -> usize {
    report
        .violations
        .iter()
        .filter(|v| v.start_s <= t0 + span)
        .count()
}

/// The soft start's effect; the full run (when `failed` lists only some intervals) and the
/// eased run side by side on two runners.
fn soft(
    pair: &mut Pair,
    tr: &Trajectory,
    failed: &CheckReport,
    length_s: f64,
) -> Result<SoftStartAdvice> {
    let t0 = tr.time_s.first().copied().unwrap_or(0.0);
    let length = length_s.min(tr.duration_s()).max(0.0);
    let eased = if length > 0.0 {
        tr.soft_started(&pair.a.machine.platform.neutral, length)
    } else {
        tr.clone()
    };
    // `failed` may list only some intervals; count on a full run.
    let full = failed
        .violations_truncated
        .then_some(|r: &mut Runner| r.run(tr));
    let (after_report, full_report) = if pair.parallel() {
        pair.both(|r| r.run(&eased), full)?
    } else {
        let full = full.map(|f| f(&mut pair.a)).transpose()?;
        (pair.a.run(&eased)?, full)
    };
    let before =
        full_report.map_or_else(|| startup(failed, t0, length), |f| startup(&f, t0, length));
    let after = startup(&after_report, t0, length);
    Ok(SoftStartAdvice {
        length_s: length,
        startup_violations_before: before,
        startup_violations_after: after,
        removes_startup_violations: after == 0,
        passes: after_report.verdict == Verdict::Pass,
    })
}

/// "easing the motion in over its first 5.0 s (a soft start) removes the 9 violations there".
fn soft_sentence(s: &SoftStartAdvice) -> String {
    let n = s.startup_violations_before;
    format!(
        "easing the motion in over its first {:.1} s (a soft start) {} the {n} {} there",
        s.length_s,
        if s.removes_startup_violations {
            "removes"
        } else {
            "does not remove"
        },
        if n == 1 { "violation" } else { "violations" },
    )
}

/// "at 400.00 to 400.20 s (speed, driven by heave 92 %): scale ...; with these local
/// remedies the whole check passes", or nothing when there are no events.
fn local_summary(failed: &CheckReport, local: &local::Local) -> String {
    const LISTED: usize = 3;
    // The events a local remedy was tried for; the others are the soft start's or the
    // global scale's, which follow.
    let tried: Vec<&EventAdvice> = local
        .events
        .iter()
        .filter(|a| a.remedy.is_some() || a.no_remedy == Some(NoLocalRemedy::NoScalePasses))
        .collect();
    let mut parts: Vec<String> = tried
        .iter()
        .take(LISTED)
        .map(|a| local::sentence(&failed.events[a.event], a))
        .collect();
    if parts.is_empty() {
        return String::new();
    }
    if tried.len() > LISTED {
        parts.push(format!("{} more events", tried.len() - LISTED));
    }
    let mut out = parts.join("; ");
    match local.together_pass {
        Some(true) => out += "; with these local remedies the whole check passes",
        Some(false) => out += "; with these local remedies it still fails",
        None => {}
    }
    out
}

fn capitalised(s: String) -> String {
    match s.chars().next() {
        Some(c) => c.to_uppercase().collect::<String>() + &s[c.len_utf8()..],
        None => s,
    }
}

/// The global remedies; `pose_kinds` the violated kinds that depend on the pose alone (no
/// stretch was tried for them).
fn global_summary(
    scale: Option<f64>,
    stretch: Option<f64>,
    pose_kinds: &[&str],
    s: &SoftStartAdvice,
) -> String {
    let mut parts = Vec::new();
    match scale {
        Some(a) => parts.push(format!(
            "scale the motion to {:.1} % of its amplitude",
            100.0 * a
        )),
        None => parts.push("no amplitude scale passes (the neutral pose at rest fails)".into()),
    }
    match (stretch, pose_kinds.is_empty()) {
        (Some(k), _) => parts.push(format!("or run it {k:.2} times slower")),
        (None, true) => parts.push(format!("no slow-down up to {MAX_STRETCH}x passes")),
        (None, false) => parts.push(format!(
            "no slow-down helps: its {} violations are the same poses at any speed",
            pose_kinds.join(", ")
        )),
    }
    if s.startup_violations_before > 0 {
        parts.push(soft_sentence(s));
    }
    let mut out = parts.join("; ");
    out.push('.');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::TrajectoryInput;
    use crate::model::presets;
    use crate::trajectory::TrajectoryLimits;

    fn heave(amplitude_m: f64, hz: f64) -> Trajectory {
        let input: TrajectoryInput = serde_json::from_value(serde_json::json!({
            "continues_motion": true,
            "analytic": {"duration_s": 2.0, "sample_rate_hz": 200.0,
                "heave": {"sinusoids": [{"amplitude": amplitude_m, "frequency_hz": hz}]}}
        }))
        .unwrap();
        let model = presets::get("flight-simulator").unwrap();
        Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap()
    }

    #[test]
    fn amplitude_and_stretch_are_the_limits_the_check_itself_finds() {
        let model = presets::get("flight-simulator").unwrap();
        let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
        // 0.5 m heave at 1 Hz: speed 3.1 m/s per DOF, far over the legs' 0.8 m/s.
        let tr = heave(0.5, 1.0);
        let opts = CheckOptions::default();
        let lim = RunLimits::default();
        let failed = check::run(&machine, &tr, &opts, AngleUnit::Deg, &lim).unwrap();
        assert_eq!(failed.verdict, Verdict::Fail);
        let a = advise(&machine, &tr, &failed, &opts, AngleUnit::Deg, &lim).unwrap();
        let s = a.amplitude_scale.unwrap();
        let k = a.time_stretch.unwrap();
        let passes = |t: &Trajectory| {
            check::run(&machine, t, &opts, AngleUnit::Deg, &lim)
                .unwrap()
                .verdict
                == Verdict::Pass
        };
        let n = model.neutral;
        // The reported values pass; a little more amplitude, a little less stretch fails.
        assert!(passes(&tr.scaled(&n, s)));
        assert!(!passes(&tr.scaled(&n, s + 2.0 * AMPLITUDE_TOLERANCE)));
        assert!(passes(&tr.stretched(k)));
        assert!(!passes(&tr.stretched(k / (1.0 + 2.0 * STRETCH_TOLERANCE))));
        assert!(a.summary.contains("slower"), "{}", a.summary);
        assert!(a.checks_run > 10);
    }

    #[test]
    fn position_violations_cannot_be_slowed_away() {
        let model = presets::get("flight-simulator").unwrap();
        let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
        // 1.2 m heave: past the strokes whatever the speed.
        let tr = heave(1.2, 0.25);
        let opts = CheckOptions::default();
        let lim = RunLimits::default();
        let failed = check::run(&machine, &tr, &opts, AngleUnit::Deg, &lim).unwrap();
        assert_eq!(failed.verdict, Verdict::Fail);
        let a = advise(&machine, &tr, &failed, &opts, AngleUnit::Deg, &lim).unwrap();
        assert_eq!(a.time_stretch, None);
        assert!(a.amplitude_scale.unwrap() < 1.0);
        // No stretch was checked (the same poses break the strokes at any speed); the
        // slowest one would indeed fail.
        let slowest = check::run(
            &machine,
            &tr.stretched(MAX_STRETCH),
            &opts,
            AngleUnit::Deg,
            &lim,
        );
        assert_eq!(slowest.unwrap().verdict, Verdict::Fail);
        assert_eq!(
            a.checks_run, 12,
            "scale 0, ten bisection steps, the soft start"
        );
    }

    /// A motion that starts at full speed from rest: the start step is the only violation;
    /// the motion passes at full scale and speed, and the soft start removes the step.
    #[test]
    fn a_start_step_is_what_the_soft_start_removes() {
        let model = presets::get("flight-simulator").unwrap();
        let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
        let mut tr = heave(0.05, 0.5);
        tr.continues_motion = false;
        let (opts, lim) = (CheckOptions::default(), RunLimits::default());
        let failed = check::run(&machine, &tr, &opts, AngleUnit::Deg, &lim).unwrap();
        assert!(failed.violation_count > 0);
        assert!(
            failed
                .violations
                .iter()
                .all(|v| v.kind == check::ViolationKind::StartStep)
        );
        let a = advise(&machine, &tr, &failed, &opts, AngleUnit::Deg, &lim).unwrap();
        assert_eq!((a.amplitude_scale, a.time_stretch), (Some(1.0), Some(1.0)));
        assert_eq!(a.checks_run, 1, "the soft start's check alone");
        assert!(
            a.summary.starts_with("Only the start fails"),
            "{}",
            a.summary
        );
        assert!(
            a.soft_start
                .as_ref()
                .is_some_and(|s| s.removes_startup_violations && s.passes),
            "{a:?}"
        );
        assert!(a.summary.contains("removes the"), "{}", a.summary);
    }

    /// Gentle heave and pitch for `duration_s` at 100 Hz, with a 0.2 s raised-cosine heave
    /// bump of 6 cm at `bump_s`: about 24 m/s^2 on the legs against their 10.
    fn bumped(duration_s: f64, bump_s: f64) -> Trajectory {
        let model = presets::get("flight-simulator").unwrap();
        let n = model.neutral;
        let (len, amp) = (0.2, 0.06);
        let w = std::f64::consts::TAU / len;
        let motion = |t: f64| {
            let (wh, wp) = (std::f64::consts::TAU * 0.05, std::f64::consts::TAU * 0.1);
            let (hp, pp) = (0.1, 3f64.to_radians());
            let mut q = n;
            let (mut v, mut a) = ([0.0; 6], [0.0; 6]);
            q[2] += hp * (wh * t).sin();
            v[2] = hp * wh * (wh * t).cos();
            a[2] = -hp * wh * wh * (wh * t).sin();
            q[4] += pp * (wp * t).sin();
            v[4] = pp * wp * (wp * t).cos();
            a[4] = -pp * wp * wp * (wp * t).sin();
            let tb = t - bump_s;
            if (0.0..=len).contains(&tb) {
                q[2] += 0.5 * amp * (1.0 - (w * tb).cos());
                v[2] += 0.5 * amp * w * (w * tb).sin();
                a[2] += 0.5 * amp * w * w * (w * tb).cos();
            }
            (q, v, a)
        };
        let time_s: Vec<f64> = (0..=(duration_s * 100.0) as usize)
            .map(|i| i as f64 / 100.0)
            .collect();
        let states: Vec<_> = time_s.iter().map(|&t| motion(t)).collect();
        Trajectory {
            q: states.iter().map(|s| s.0).collect(),
            qd: states.iter().map(|s| s.1).collect(),
            qdd: states.iter().map(|s| s.2).collect(),
            time_s,
            derivatives: Some(crate::trajectory::DerivativeSource::Given),
            continues_motion: true,
            ..Trajectory::default()
        }
    }

    /// One bump in a minute of gentle motion: one event at the bump, heave drives it, and
    /// the local remedy passes when the whole trajectory is checked again with it, while a
    /// little more amplitude in the window fails.
    #[test]
    fn one_bump_is_one_event_with_a_local_remedy_that_passes() {
        let model = presets::get("flight-simulator").unwrap();
        let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
        let tr = bumped(60.0, 40.0);
        let (opts, lim) = (CheckOptions::default(), RunLimits::default());
        let run = |t: &Trajectory| check::run(&machine, t, &opts, AngleUnit::Deg, &lim).unwrap();
        let failed = run(&tr);
        assert_eq!(failed.verdict, Verdict::Fail);
        assert_eq!(failed.events.len(), 1, "{:?}", failed.events);
        let e = &failed.events[0];
        assert!(
            (e.start_s - 40.0).abs() < 0.011 && (e.end_s - 40.2).abs() < 0.011,
            "{e:?}"
        );
        assert_eq!(e.binding_kind, check::ViolationKind::Acceleration);
        assert_eq!(e.legs.len(), 6);
        assert_eq!(
            e.driven_by.as_ref().map(|d| d.dof),
            Some(crate::ground::pose::Dof::Heave)
        );
        let a = advise(&machine, &tr, &failed, &opts, AngleUnit::Deg, &lim).unwrap();
        let remedy = a.events[0].remedy.expect("a local scale passes");
        assert!(remedy.scale > 0.2 && remedy.scale < 0.6, "{remedy:?}");
        assert_eq!(a.local_remedies_pass, Some(true));
        assert!(
            a.summary.starts_with("At 40.00 to 40.")
                && a.summary.contains("(acceleration, driven by heave"),
            "{}",
            a.summary
        );
        let n = model.neutral;
        let with = |s: f64| {
            let mut out = Trajectory::default();
            tr.scaled_locally_into(
                &n,
                &[crate::trajectory::LocalScale { scale: s, ..remedy }],
                &mut out,
            );
            run(&out).verdict
        };
        assert_eq!(with(remedy.scale), Verdict::Pass);
        assert_eq!(
            with(remedy.scale + 2.0 * AMPLITUDE_TOLERANCE),
            Verdict::Fail
        );
        // The global remedies stay, after the events; the bump sets both scales.
        assert!(
            a.amplitude_scale
                .is_some_and(|s| s <= remedy.scale + AMPLITUDE_TOLERANCE)
        );
        assert!(
            a.summary.contains(". Globally: scale the motion to"),
            "{}",
            a.summary
        );
    }

    /// A slow heave past the strokes every half cycle for a minute: more events than local
    /// remedies are tried for, so none is (the global scale is the answer), and no
    /// together-check runs.
    #[test]
    fn a_motion_that_fails_throughout_gets_the_global_scale() {
        let input: TrajectoryInput = serde_json::from_value(serde_json::json!({
            "continues_motion": true,
            "analytic": {"duration_s": 60.0, "sample_rate_hz": 50.0,
                "heave": {"sinusoids": [{"amplitude": 1.0, "frequency_hz": 0.1}]}}
        }))
        .unwrap();
        let model = presets::get("flight-simulator").unwrap();
        let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
        let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
        let (opts, lim) = (CheckOptions::default(), RunLimits::default());
        let failed = check::run(&machine, &tr, &opts, AngleUnit::Deg, &lim).unwrap();
        assert!(
            failed.events.len() > local::MAX_EVENT_REMEDIES,
            "{}",
            failed.events.len()
        );
        let a = advise(&machine, &tr, &failed, &opts, AngleUnit::Deg, &lim).unwrap();
        assert_eq!(a.events.len(), failed.events.len());
        assert!(
            a.events
                .iter()
                .all(|e| e.no_remedy == Some(NoLocalRemedy::TooManyEvents))
        );
        assert_eq!(a.local_remedies_pass, None);
        assert!(
            a.summary.starts_with("Scale the motion to"),
            "{}",
            a.summary
        );
    }

    #[test]
    fn two_workers_give_the_same_advice() {
        let model = presets::get("flight-simulator").unwrap();
        let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
        let opts = CheckOptions::default();
        for tr in [heave(0.5, 1.0), heave(1.2, 0.25), heave(0.3, 2.0)] {
            let lim = RunLimits::default();
            let failed = check::run(&machine, &tr, &opts, AngleUnit::Deg, &lim).unwrap();
            let one = advise(&machine, &tr, &failed, &opts, AngleUnit::Deg, &lim).unwrap();
            let two_workers = RunLimits {
                workers: crate::ground::workers::Workers::fixed(2),
                ..RunLimits::default()
            };
            let two = advise(&machine, &tr, &failed, &opts, AngleUnit::Deg, &two_workers);
            assert_eq!(one, two.unwrap());
        }
    }
}
