//! POST /v1/check and `hexguard check`: the check report with the tip-over limits and the
//! advice beside it.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{
    CallContext, DynamicsInput, Forces, PayloadRef, PlatformRef, Sources, machine_with_sources,
};
use crate::analysis::advice::{self, Advice};
use crate::analysis::check::{self, CheckOptions, CheckReport, RunLimits, Verdict};
use crate::analysis::tipover::{self, TipoverOptions, TipoverReport};
use crate::description::TrajectoryInput;
use crate::ground::budget::Work;
use crate::ground::error::{Error, Result};
use crate::ground::warning::{Warning, WarningKind};
use crate::trajectory::Trajectory;

/// POST /v1/check.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "hexapod-6x3",
    "trajectory": {"analytic": {"duration_s": 10, "sample_rate_hz": 100,
        "soft_start": {"duration_s": 2},
        "heave": {"sinusoids": [{"amplitude": 0.1, "frequency_hz": 0.5}]},
        "pitch": {"sinusoids": [{"amplitude": 2.0, "frequency_hz": 0.5}]}}},
    "dynamics": {"payload": "6x3-top-assembly"}
}))]
pub struct CheckRequest {
    pub platform: PlatformRef,
    pub trajectory: TrajectoryInput,
    #[serde(default)]
    pub options: CheckOptions,
    /// Payload, gravity and external wrench: with a payload the report has forces.
    #[serde(default)]
    pub dynamics: DynamicsInput,
    /// Keep a screening record of this check (`GET /v1/checks`); the server may record
    /// every check anyway.
    #[serde(default)]
    pub record: bool,
    /// A name for this check in its record (at most 128 characters; a form's and the CLI's
    /// default is the trajectory's file name).
    #[serde(default)]
    pub label: Option<String>,
    /// The file the trajectory was read from, for the record (set by a form's trajectory
    /// part and the CLI's `--trajectory`; at most 255 characters).
    #[serde(default)]
    pub file_name: Option<String>,
    /// What reading the request's files noticed (CSV columns ignored or missing).
    #[serde(skip)]
    pub notes: Vec<Warning>,
    /// A CSV's translation columns carried no unit: translations that look like
    /// millimetres are refused rather than warned of.
    #[serde(skip)]
    pub unitless_translations: bool,
}

impl CheckRequest {
    /// A check of `trajectory` on `platform` with the default options and no payload (the
    /// CSV body of the HTTP service and the CLI start here).
    pub fn new(platform: PlatformRef, trajectory: TrajectoryInput) -> Self {
        Self {
            platform,
            trajectory,
            options: CheckOptions::default(),
            dynamics: DynamicsInput::default(),
            record: false,
            label: None,
            file_name: None,
            notes: Vec::new(),
            unitless_translations: false,
        }
    }

    /// The same request read from the file `name`: its record keeps the name, and the name
    /// is the label unless the caller gave one.
    pub fn from_file(mut self, name: Option<String>) -> Self {
        if self.label.is_none() {
            self.label.clone_from(&name);
        }
        self.file_name = name;
        self
    }

    /// The same request with a payload and a gravity (m/s^2; `None` for the standard one).
    pub fn with_payload(mut self, payload: Option<PayloadRef>, gravity_m_s2: Option<f64>) -> Self {
        self.dynamics.payload = payload;
        self.dynamics.gravity_m_s2 = gravity_m_s2;
        self
    }

    /// The same request listing at most `max_violations` intervals and a series every
    /// `series_every` samples.
    pub fn with_listing(mut self, max_violations: usize, series_every: Option<usize>) -> Self {
        self.options.max_violations = max_violations;
        self.options.series_every = series_every;
        self
    }
}

/// The answer of a check: the check's own report, and beside it what a request adds (the
/// tip-over limits, the advice, the lowest natural frequency, where it ran, the record).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Report {
    #[serde(flatten)]
    pub check: CheckReport,
    /// Tip-over limit angles at the neutral pose with this payload (with dynamics, unless
    /// `options.tipover` is false).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tipover: Option<TipoverReport>,
    /// How to make a failing trajectory pass (unless `options.advice` is false).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub advice: Option<Advice>,
    /// The lowest natural frequency along the trajectory, when the platform gives every
    /// leg's stiffness and there is something to move.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub natural_frequency: Option<NaturalFrequencySummary>,
    /// What it ran against: names, revisions and the SHA-256 of their descriptions.
    pub sources: Sources,
    /// The trajectory as sent, canonical, hashed (SHA-256, hex; its options as JSON, its rows
    /// as IEEE 754 bytes): the same motion sent again, as JSON or CSV, gives the same hash.
    pub trajectory_sha256: String,
    /// The request's `label` (a form's and the CLI's default: the file name).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// The file the trajectory was read from (a form's part, the CLI's path).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file_name: Option<String>,
    /// The screening record written for this check, when one was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub record_id: Option<String>,
    /// The derating the check ran with (`options.derate`): every limit in this report is
    /// the derated one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub derated: Option<crate::model::derate::Derate>,
}

impl Report {
    fn of(
        check: CheckReport,
        tipover: Option<TipoverReport>,
        advice: Option<Advice>,
        sources: Sources,
    ) -> Self {
        Self {
            check,
            tipover,
            advice,
            natural_frequency: None,
            sources,
            trajectory_sha256: String::new(),
            label: None,
            file_name: None,
            record_id: None,
            derated: None,
        }
    }
}

/// Run a check; `limits.budget` stops it early.
pub fn check(req: &CheckRequest, limits: &CallContext) -> Result<Report> {
    Ok(check_with(req, limits, false)?.report)
}

/// A check with what its charts are drawn from.
pub struct Checked {
    /// The report; with `charts`, its series holds every sample (every k-th of a trajectory
    /// longer than the series limit) whatever the request asked.
    pub report: Report,
    pub machine: crate::physics::machine::Machine,
    pub trajectory: Trajectory,
}

impl Checked {
    /// The six natural frequencies (Hz) at the pose of the lowest one along the trajectory.
    pub fn natural_hz(&self) -> Option<[f64; 6]> {
        let nf = self.report.natural_frequency.as_ref()?;
        let dm = self.machine.dynamics.as_ref()?;
        let (modal, mut data) =
            crate::physics::frequencies::Modal::new(&self.machine.platform, dm).ok()?;
        let tr = &self.trajectory;
        let i = tr.time_s.iter().position(|&t| t >= nf.time_s).unwrap_or(0);
        let modes = modal.modes(&tr.q[i], &mut data).ok()?;
        Some(modes.map(|m| m.frequency_hz))
    }
}

/// The series stride that keeps every sample of `tr` the limit allows.
fn chart_stride(req: &CheckRequest, tr: &Trajectory, limits: &CallContext) -> usize {
    let least = tr.len().div_ceil(limits.max_series_rows.max(1)).max(1);
    req.options.series_every.unwrap_or(1).max(least)
}

/// Run a check and keep its machine and trajectory; with `charts` the series the charts
/// need is kept too.
/// A CSV whose translations carry no unit and reach far beyond the stroke is refused: a
/// check of millimetres read as metres fails on every sample and says nothing useful.
fn refuse_millimetres(req: &CheckRequest, tr: &Trajectory) -> Result<()> {
    let looks = tr
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::TranslationsProbablyMillimetres);
    match looks {
        Some(w) if req.unitless_translations => Err(Error::invalid(
            "trajectory.csv.header",
            format!(
                "{}; the CSV's surge, sway and heave columns carry no unit, so they were read \
                 as metres: name the unit in the header (heave_mm, Heave [mm]) or map the \
                 column (columns=heave:heave_mm)",
                w.message
            ),
        )),
        _ => Ok(()),
    }
}

pub fn check_with(req: &CheckRequest, limits: &CallContext, charts: bool) -> Result<Checked> {
    let (machine, sources) = prepare(req, limits)?;
    let model = &machine.platform;
    // Refused now if the recent pace says it cannot finish in time (a busy service).
    let samples = req.trajectory.sample_count();
    let work = if machine.dynamics.is_some() {
        Work::SamplesWithForces
    } else {
        Work::Samples
    };
    limits.budget.afford(work, samples)?;
    let started = std::time::Instant::now();
    let tr = Trajectory::from_input_within(
        &req.trajectory,
        model,
        &limits.trajectory,
        &limits.budget,
        &limits.workers,
    )
    .map_err(|e| e.within("trajectory"))?;
    refuse_millimetres(req, &tr)?;
    let run = RunLimits {
        budget: limits.budget.clone(),
        max_series_rows: limits.max_series_rows,
        workers: limits.workers.clone(),
    };
    let unit = req.trajectory.angle_unit;
    let mut options = req.options.clone();
    if charts {
        options.series_every = Some(chart_stride(req, &tr, limits));
        // No chart draws the condition number: unless the caller asked for the series too,
        // the per-sample exact evaluation (an SVD) is skipped.
        options.series_exact_condition = req.options.series_every.is_some();
    }
    let report = check::run(&machine, &tr, &options, unit, &run)?;
    limits.budget.learn(work, samples, started.elapsed());
    let advice = (report.verdict == Verdict::Fail && req.options.advice)
        .then(|| advise(&machine, &tr, &report, &req.options, unit, &run))
        .transpose()?;
    let tipover = (machine.dynamics.is_some() && req.options.tipover)
        .then(|| {
            let options = TipoverOptions {
                yaw_deg: model.neutral[5].to_degrees(),
                ..TipoverOptions::default()
            };
            tipover::limits(&machine, &options, &limits.budget)
                .map(|r| super::tipover::in_axes(r, req.trajectory.axes))
        })
        .transpose()?;
    let mut out = Report::of(report, tipover, advice, sources);
    if let Some(d) = req.options.derate {
        out.derated = Some(d);
        out.check
            .summary
            .push_str("; limits derated (options.derate)");
    }
    out.check.warnings.splice(0..0, req.notes.iter().cloned());
    if let Some((nf, warning)) = natural_frequency(&machine, &tr, &limits.budget)? {
        out.natural_frequency = Some(nf);
        out.check.warnings.extend(warning);
    }
    out.trajectory_sha256 = super::trajectory_sha256(&req.trajectory);
    out.label.clone_from(&req.label);
    out.file_name.clone_from(&req.file_name);
    observe(&out);
    Ok(Checked {
        report: out,
        machine,
        trajectory: tr,
    })
}

/// The share of what is left of the budget, after the check, that the advice may use: the
/// verdict is never lost to its searches.
const ADVICE_SHARE: f64 = 0.5;

/// The advice of a failed check within `ADVICE_SHARE` of the budget left; when that share
/// runs out first, an `incomplete` advice beside the full verdict.
fn advise(
    machine: &crate::physics::machine::Machine,
    tr: &Trajectory,
    report: &CheckReport,
    options: &CheckOptions,
    unit: crate::description::AngleUnit,
    run: &RunLimits,
) -> Result<Advice> {
    let share = RunLimits {
        budget: run.budget.share(ADVICE_SHARE),
        ..run.clone()
    };
    let a = advice::advise(machine, tr, report, options, unit, &share)?;
    if a.status == advice::AdviceStatus::Incomplete {
        // The share's own deadline, not the request's: the answer still has time, or else
        // the request's deadline is the error.
        run.budget.check()?;
        tracing::info!(
            checks_run = a.checks_run,
            "advice stopped at its share of the budget"
        );
    }
    Ok(a)
}

/// What can be known of a check without running it: its options, its machine (platform
/// and payload resolved and validated) and its trajectory's form, sizes and rows. A job is
/// refused on this before it is accepted, as a synchronous check would be. The sources are
/// those the check will report.
pub fn validate(req: &CheckRequest, limits: &CallContext) -> Result<Sources> {
    let (_, sources) = prepare(req, limits)?;
    crate::trajectory::check_input(&req.trajectory, &limits.trajectory)
        .map_err(|e| e.within("trajectory"))?;
    Ok(sources)
}

/// The options checked and the machine resolved.
fn prepare(
    req: &CheckRequest,
    limits: &CallContext,
) -> Result<(crate::physics::machine::Machine, Sources)> {
    let s = req.options.soft_start_s;
    if !(s.is_finite() && s >= 0.0) {
        return Err(Error::invalid(
            "options.soft_start_s",
            format!("must be a finite number of seconds >= 0, got {s}"),
        ));
    }
    if let Some(te) = &req.options.tracking_error {
        te.validate("options.tracking_error")?;
    }
    check_text(
        "label",
        req.label.as_deref(),
        crate::ground::ceilings::NAME_CHARS,
    )?;
    check_text("file_name", req.file_name.as_deref(), FILE_NAME_CHARS)?;
    machine_with_sources(
        &req.platform,
        &req.dynamics,
        limits,
        Forces::IfMoving,
        req.options.derate.as_ref(),
    )
}

/// Most characters of a file name kept in a record (a common file system's limit).
const FILE_NAME_CHARS: usize = 255;

/// A caller's text kept in a record: at most `max` characters, no control characters (a
/// record's listing is read on terminals and in CSV).
fn check_text(field: &str, text: Option<&str>, max: usize) -> Result<()> {
    let Some(t) = text else { return Ok(()) };
    let n = t.chars().count();
    if n == 0 || n > max {
        return Err(Error::invalid(
            field,
            format!("must be 1 to {max} characters, got {n}"),
        ));
    }
    if t.chars().any(char::is_control) {
        return Err(Error::invalid(field, "must not hold control characters"));
    }
    Ok(())
}

/// A finished check in the log (one line, the verdict as the API spells it) and in the
/// service's metrics (a no-op where no recorder is installed, as in the CLI).
fn observe(r: &Report) {
    tracing::info!(
        verdict = r.check.verdict.label(),
        platform = %r.check.platform,
        samples = r.check.samples,
        violations = r.check.violation_count,
        trajectory_sha256 = %r.trajectory_sha256,
        "check finished"
    );
    metrics::counter!("hexguard_checks_total", "verdict" => r.check.verdict.label()).increment(1);
    metrics::counter!("hexguard_check_samples_total").increment(r.check.samples as u64);
    let Some(d) = &r.check.dynamics else { return };
    let programs = [
        (
            "legs",
            d.feasibility.as_ref().map(|f| (&f.samples, f.solver_calls)),
        ),
        (
            "hinges",
            d.hinges.as_ref().map(|h| (&h.samples, h.solver_calls)),
        ),
        (
            "feet",
            d.base_supports
                .as_ref()
                .map(|h| (&h.samples, h.solver_calls)),
        ),
    ];
    for (program, summary) in programs {
        let Some((counts, calls)) = summary else {
            continue;
        };
        metrics::counter!("hexguard_solver_calls_total", "program" => program)
            .increment(calls as u64);
        for (status, n) in counts.by_status().filter(|s| s.1 > 0) {
            let status = status.label();
            metrics::counter!("hexguard_force_samples_total", "program" => program, "status" => status)
                .increment(n as u64);
        }
    }
}

impl CheckRequest {
    /// The same request naming the registered revisions `sources` found when it ran, so
    /// that running it again checks against those revisions, not the latest ones.
    pub fn pinned(mut self, sources: &Sources) -> Self {
        let pin = |name: &str, rev: Option<i64>| match rev {
            Some(r) if r > 0 => format!("{}@{r}", super::split_revision(name).0),
            _ => name.to_string(),
        };
        if let PlatformRef::Preset(n) = &self.platform {
            self.platform = PlatformRef::Preset(pin(n, sources.platform.revision));
        }
        if let (Some(PayloadRef::Preset(n)), Some(src)) = (&self.dynamics.payload, &sources.payload)
        {
            self.dynamics.payload = Some(PayloadRef::Preset(pin(n, src.revision)));
        }
        self
    }
}

/// The check, and its record when the request or the server asks for one (`record_all`).
pub fn check_and_record(
    req: &CheckRequest,
    limits: &CallContext,
    record_all: bool,
) -> Result<Report> {
    let mut report = check(req, limits)?;
    record(req, &mut report, limits, record_all)?;
    Ok(report)
}

/// Write the record of `report` when the request or the server asks for one.
pub fn record(
    req: &CheckRequest,
    report: &mut Report,
    limits: &CallContext,
    record_all: bool,
) -> Result<()> {
    if !(req.record || record_all) {
        return Ok(());
    }
    let Some(services) = &limits.catalog.services else {
        return Err(Error::invalid(
            "record",
            "no database to record into: start the service (or the CLI) with --database",
        ));
    };
    let written = services.record(record_of(req, report, limits, None))?;
    report.record_id = Some(written.id);
    Ok(())
}

/// The record of a finished check (id and time set by the store unless given).
pub fn record_of(
    req: &CheckRequest,
    report: &Report,
    limits: &CallContext,
    job_id: Option<String>,
) -> crate::service::store::Record {
    let s = &report.sources;
    crate::service::store::Record {
        summary: crate::service::store::RecordSummary {
            id: String::new(),
            created_at: String::new(),
            requester: limits.catalog.requester.clone(),
            platform: s.platform.name.clone(),
            platform_revision: s.platform.revision,
            platform_sha256: s.platform.sha256.clone(),
            payload: s.payload.as_ref().map(|p| p.name.clone()),
            payload_revision: s.payload.as_ref().and_then(|p| p.revision),
            payload_sha256: s.payload.as_ref().map(|p| p.sha256.clone()),
            trajectory_sha256: report.trajectory_sha256.clone(),
            label: req.label.clone(),
            file_name: req.file_name.clone(),
            duration_s: report.check.duration_s,
            verdict: <&str>::from(report.check.verdict).to_string(),
            coverage: Some(<&str>::from(report.check.coverage.level).to_string()),
            summary: report.check.summary.clone(),
            violation_count: report.check.violation_count as i64,
            job_id,
        },
        options: serde_json::to_value(&req.options).unwrap_or_default(),
        report: serde_json::to_value(report).unwrap_or_default(),
    }
}

/// The platform's lowest natural frequency along a check's trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct NaturalFrequencySummary {
    /// The lowest of the six generalised natural frequencies along the trajectory (Hz).
    pub lowest_hz: f64,
    pub time_s: f64,
    /// The DOF that mode mostly moves.
    pub dominant: crate::ground::pose::Dof,
    /// The highest frequency of the trajectory's content (Hz): its fastest sinusoid, or where
    /// 99 % of its acceleration energy lies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub content_hz: Option<f64>,
    /// True when the content reaches half the lowest natural frequency or more (above the
    /// usual bound of a servo-hydraulic control bandwidth: the `near_natural_frequency`
    /// warning); absent when the content is not known (too few samples for a spectrum).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub content_above_half_frequency: Option<bool>,
}

/// The natural-frequency section and its warning, when the machine has masses and every leg
/// a stiffness (skipped quietly otherwise: the platform says nothing about them).
fn natural_frequency(
    machine: &crate::physics::machine::Machine,
    tr: &Trajectory,
    budget: &crate::ground::budget::Budget,
) -> Result<Option<(NaturalFrequencySummary, Option<Warning>)>> {
    use crate::physics::frequencies::{self, Modal};
    let Some(dm) = machine.dynamics.as_ref() else {
        return Ok(None);
    };
    let Ok((modal, mut data)) = Modal::new(&machine.platform, dm) else {
        return Ok(None);
    };
    let (mode, time_s) = frequencies::lowest_along(&modal, &mut data, tr, budget)?;
    let content_hz = tr.content_hz.or_else(|| {
        crate::trajectory::spectrum::spectrum(tr)
            .as_ref()
            .and_then(crate::trajectory::spectrum::content_hz)
    });
    let half = mode.frequency_hz / 2.0;
    let above_half = content_hz.map(|c| !(c < half));
    let warning = (above_half == Some(true)).then(|| {
        Warning::new(
            crate::ground::warning::WarningKind::NearNaturalFrequency,
            format!(
                "the trajectory's content reaches {:.2} Hz, above half the lowest natural \
                 frequency ({} at t = {time_s:.3} s): a servo loop follows little there and the \
                 motion may excite the structure",
                content_hz.unwrap_or(0.0),
                frequencies::describe(&mode)
            ),
        )
    });
    Ok(Some((
        NaturalFrequencySummary {
            lowest_hz: mode.frequency_hz,
            time_s,
            dominant: mode.dominant,
            content_hz,
            content_above_half_frequency: above_half,
        },
        warning,
    )))
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    use super::*;
    use crate::ground::budget::Budget;

    /// Heave 0.8 m on the 6x3 for 20 s at 1 kHz: the stroke fails at every crest.
    fn failing() -> CheckRequest {
        let body = serde_json::json!({
            "platform": "hexapod-6x3",
            "trajectory": {"continues_motion": true, "analytic": {"duration_s": 20, "sample_rate_hz": 1000,
                "heave": {"sinusoids": [{"amplitude": 0.8, "omega_rad_s": 1.0}]}}}
        });
        serde_json::from_value(body).unwrap()
    }

    /// The advice may use half of what the check left of the budget: with a budget of six
    /// checks, the check's verdict comes back whole, and its advice (a dozen checks) says it
    /// is incomplete, well before the budget ends; what it found before it stopped is what
    /// the whole advice finds (how far it got depends on the machine's speed of the moment).
    #[test]
    fn the_verdict_is_not_lost_to_the_advice() {
        let mut req = failing();
        req.options.advice = false;
        // The fastest of three: a first run's warm-up would make the budget generous.
        let mut one = Duration::MAX;
        let mut alone = None;
        for _ in 0..3 {
            let started = Instant::now();
            alone = Some(check(&req, &CallContext::default()).unwrap());
            one = one.min(started.elapsed());
        }
        let (alone, one) = (alone.unwrap(), one.max(Duration::from_millis(20)));
        assert_eq!(alone.check.verdict, Verdict::Fail);

        req.options.advice = true;
        let limits = CallContext {
            budget: Budget::from(Instant::now(), 6 * one),
            ..CallContext::default()
        };
        let started = Instant::now();
        let r = check(&req, &limits).unwrap();
        assert!(
            started.elapsed() < 6 * one,
            "{:?} of {:?}",
            started.elapsed(),
            6 * one
        );
        assert_eq!(r.check.violations, alone.check.violations);
        let a = r.advice.unwrap();
        assert_eq!(a.status, advice::AdviceStatus::Incomplete, "{a:?}");
        assert!(
            a.soft_start.is_none(),
            "the last search did not finish: {a:?}"
        );
        assert!(
            a.summary.contains("share of the time budget"),
            "{}",
            a.summary
        );

        // Unlimited, the same advice completes; a search that finished before the stop
        // found what it finds here (the searches are deterministic).
        let full = check(&req, &CallContext::default())
            .unwrap()
            .advice
            .unwrap();
        assert_eq!(full.status, advice::AdviceStatus::Complete);
        assert!(full.amplitude_scale.is_some());
        for (stopped, whole) in [
            (a.amplitude_scale, full.amplitude_scale),
            (a.time_stretch, full.time_stretch),
        ] {
            assert!(stopped.is_none() || stopped == whole, "{a:?}");
        }
    }
}
