//! The check's report: verdict, summary line, violation intervals, per-leg extremes and
//! margins, the singularity summary, and per-sample series when asked for.

use serde::Serialize;
use utoipa::ToSchema;

use super::derivatives::DerivativesReport;
pub use super::summary::{LegSummary, Peak, SingularitySummary, StrokeUse};
use super::{CheckOptions, CheckWorkspace, RunLimits, Violation};
use crate::description::{AngleUnit, Axes};
use crate::ground::conditioning;
use crate::ground::error::{Error, FieldError, Result};
use crate::ground::warning::Warning;
use crate::model::Platform;
use crate::model::kinematics::KinematicsData;
use crate::trajectory::Trajectory;

/// Rows of equal width in one buffer (no allocation per row), written as an array of arrays;
/// a row of NaN (a sample without that quantity) is written as an empty array.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Rows {
    width: usize,
    data: Vec<f64>,
}

impl Rows {
    fn with_capacity(width: usize, rows: usize) -> Self {
        Self {
            width,
            data: Vec::with_capacity(width * rows),
        }
    }

    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.width).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Row `i` (empty when that sample has none).
    pub fn row(&self, i: usize) -> &[f64] {
        let r = &self.data[i * self.width..(i + 1) * self.width];
        if r.first().is_some_and(|x| x.is_nan()) {
            &[]
        } else {
            r
        }
    }

    fn push(&mut self, row: impl Iterator<Item = f64>) {
        self.data.extend(row);
    }
}

impl std::ops::Index<usize> for Rows {
    type Output = [f64];

    fn index(&self, i: usize) -> &[f64] {
        self.row(i)
    }
}

impl Serialize for Rows {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut seq = s.serialize_seq(Some(self.len()))?;
        for i in 0..self.len() {
            seq.serialize_element(self.row(i))?;
        }
        seq.end()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Verdict {
    Pass,
    Fail,
}

impl Verdict {
    /// `pass` or `fail`, as the API spells it.
    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// Per-sample values, every `every`-th sample.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Series {
    pub every: usize,
    pub time_s: Vec<f64>,
    /// Per row, the leg lengths (m).
    #[schema(value_type = Vec<Vec<f64>>)]
    pub length_m: Rows,
    /// Per row, the leg rates l' (m/s).
    #[schema(value_type = Vec<Vec<f64>>)]
    pub rate_m_s: Rows,
    /// Per row, the leg accelerations l'' (m/s^2).
    #[schema(value_type = Vec<Vec<f64>>)]
    pub acceleration_m_s2: Rows,
    /// Per row, the exact condition number.
    pub condition_number: Vec<f64>,
    /// Per row, the leg forces (N) when the check has dynamics (empty rows where the force
    /// system was singular).
    #[serde(skip_serializing_if = "Rows::is_empty")]
    #[schema(value_type = Vec<Vec<f64>>)]
    pub force_n: Rows,
    /// Per row, the payload hinges' state, when hinges are described.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hinges: Option<SupportSeries>,
    /// Per row, the base feet's state, when the platform describes them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_supports: Option<SupportSeries>,
}

/// Per row, how firmly the supports hold: null where a sample has no such value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, ToSchema)]
pub struct SupportSeries {
    /// Least normal reaction over the resting supports (N): the lift-off margin.
    pub lift_off_margin_n: Vec<Option<f64>>,
    /// Force-angle stability measure over their support polygon (deg; <= 0 tips).
    pub force_angle_deg: Vec<Option<f64>>,
}

impl SupportSeries {
    fn with_capacity(rows: usize) -> Self {
        Self {
            lift_off_margin_n: Vec::with_capacity(rows),
            force_angle_deg: Vec::with_capacity(rows),
        }
    }

    fn push(&mut self, (lift_off, angle): (Option<f64>, Option<f64>)) {
        self.lift_off_margin_n.push(lift_off);
        self.force_angle_deg.push(angle);
    }
}

/// The payload hinges' and the feet's (lift-off margin, force angle) of one sample.
pub(super) type SupportsSample = [Option<(Option<f64>, Option<f64>)>; 2];

/// Which optional columns a series has.
pub(super) struct SeriesShape {
    pub legs: usize,
    pub forces: bool,
    pub hinges: bool,
    pub feet: bool,
}

impl Series {
    /// A series as the options ask, or none; refuses one longer than the limit.
    pub(super) fn plan(
        tr: &Trajectory,
        options: &CheckOptions,
        limits: &RunLimits,
        shape: SeriesShape,
    ) -> Result<Option<Series>> {
        let SeriesShape {
            legs,
            forces,
            hinges,
            feet,
        } = shape;
        let Some(every) = options.series_every else {
            return Ok(None);
        };
        if every == 0 {
            return Err(Error::invalid("options.series_every", "must be at least 1"));
        }
        let rows = tr.len().div_ceil(every);
        if rows > limits.max_series_rows {
            return Err(Error::TooLarge(FieldError::new(
                "options.series_every",
                format!(
                    "every {every} of {} samples makes {rows} series rows, more than the limit \
                     of {}; use series_every >= {}",
                    tr.len(),
                    limits.max_series_rows,
                    tr.len().div_ceil(limits.max_series_rows)
                ),
            )));
        }
        // Every row reserved now: pushing a row never allocates.
        Ok(Some(Series {
            every,
            time_s: Vec::with_capacity(rows),
            length_m: Rows::with_capacity(legs, rows),
            rate_m_s: Rows::with_capacity(legs, rows),
            acceleration_m_s2: Rows::with_capacity(legs, rows),
            condition_number: Vec::with_capacity(rows),
            force_n: Rows::with_capacity(legs, if forces { rows } else { 0 }),
            hinges: hinges.then(|| SupportSeries::with_capacity(rows)),
            base_supports: feet.then(|| SupportSeries::with_capacity(rows)),
        }))
    }

    pub(super) fn wants(&self, i: usize) -> bool {
        i.is_multiple_of(self.every)
    }

    /// One row; `forces` is `Some(None)` for a sample of a check with dynamics whose force
    /// system was singular (an empty row), `None` for a check without dynamics; `supports`
    /// the payload hinges' and the feet's values of this sample.
    pub(super) fn push(
        &mut self,
        t: f64,
        kin: &KinematicsData,
        kappa: f64,
        forces: Option<Option<&[f64]>>,
        supports: SupportsSample,
    ) {
        let none = (None, None);
        if let Some(h) = &mut self.hinges {
            h.push(supports[0].unwrap_or(none));
        }
        if let Some(f) = &mut self.base_supports {
            f.push(supports[1].unwrap_or(none));
        }
        let n = kin.legs.len();
        match forces {
            Some(Some(f)) => self.force_n.push(f.iter().copied()),
            Some(None) => self.force_n.push(std::iter::repeat_n(f64::NAN, n)),
            None => {}
        }
        self.time_s.push(t);
        self.length_m.push(kin.legs.iter().map(|s| s.length));
        self.rate_m_s.push(kin.legs.iter().map(|s| s.rate));
        self.acceleration_m_s2
            .push(kin.legs.iter().map(|s| s.acceleration));
        self.condition_number.push(kappa);
    }
}

/// The answer of a check: the verdict, the violations, and the extremes of every monitored
/// quantity. The HTTP and CLI answer (`requests::Report`) adds the tip-over limits and the
/// advice, which are not the check's business.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct CheckReport {
    pub verdict: Verdict,
    /// What the verdict covers: every instant (`certified`) or the samples, per quantity.
    pub coverage: super::between::Coverage,
    /// What a pass needed (`options.require`).
    pub require: super::Require,
    /// One line for a console or a log.
    pub summary: String,
    pub platform: String,
    pub samples: usize,
    pub start_s: f64,
    pub duration_s: f64,
    /// How the rates and accelerations were obtained, and the error they may carry.
    pub derivatives: DerivativesReport,
    /// Unit of every joint angle in this report.
    pub angle_unit: AngleUnit,
    /// The axes the trajectory was written in (and this report's poses and directions).
    pub axes: Axes,
    /// Number of violation intervals found (all of them).
    pub violation_count: usize,
    /// The intervals, in order of start time; at most `options.max_violations`.
    pub violations: Vec<Violation>,
    /// True when `violations` lists fewer intervals than `violation_count`.
    pub violations_truncated: bool,
    /// The listed violations grouped into events (overlapping or within 1 s of each other),
    /// each with its binding limit and the DOF that drives it.
    pub events: Vec<super::events::Event>,
    pub legs: Vec<LegSummary>,
    pub singularity: SingularitySummary,
    /// Things to know that are not limit violations (e.g. an acceleration within reach of
    /// the data's noise; a start from rest is a `start_step` violation, not a warning).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<Warning>,
    /// Forces, capacities and gas pressures, when a payload (or platform body) was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<super::DynamicsSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
    /// What the tolerance tube (`options.tracking_error`) took of each margin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tube: Option<super::tube::TubeReport>,
}

impl CheckReport {
    /// The verdict with what it covers, as the `hexguard-verdict` header and the text
    /// answer give it: `fail`, `pass; certified` (every instant) or `pass; at samples`.
    pub fn verdict_text(&self) -> &'static str {
        use super::between::CoverageLevel;
        match (self.verdict, self.coverage.level) {
            (Verdict::Fail, _) => "fail",
            (Verdict::Pass, CoverageLevel::Certified) => "pass; certified",
            (Verdict::Pass, CoverageLevel::Samples) => "pass; at samples",
        }
    }
}

pub(super) fn build(
    model: &Platform,
    tr: &Trajectory,
    unit: AngleUnit,
    ws: CheckWorkspace,
    series: Option<Series>,
    dynamics: Option<super::DynamicsSummary>,
    (coverage, require, tube): (
        super::between::Coverage,
        super::Require,
        Option<super::tube::TubeReport>,
    ),
) -> CheckReport {
    let angle_scale = 1.0 / unit.to_rad();
    let mut violations = ws.sink.kept;
    let mut count = ws.sink.total;
    let longest_step = tr
        .time_s
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(0.0, f64::max);
    super::between::merge(&mut violations, &mut count, longest_step);
    violations.sort_by(|a, b| {
        a.start_s
            .total_cmp(&b.start_s)
            .then(a.leg.cmp(&b.leg))
            .then(a.kind.cmp(&b.kind))
    });
    let legs = model
        .legs
        .iter()
        .zip(&ws.stats)
        .enumerate()
        .map(|(i, (leg, st))| leg_summary(i, leg, st, angle_scale))
        .collect();
    let singularity = SingularitySummary {
        max_condition_number: ws.kappa_max.0,
        max_time_s: ws.kappa_max.1,
        limit: model.singularity_limit,
        exact_evaluations: ws.cond.exact_evaluations,
    };
    let short = require == super::Require::Certified
        && coverage.level != super::between::CoverageLevel::Certified;
    let mut report = CheckReport {
        verdict: if count == 0 && !short {
            Verdict::Pass
        } else {
            Verdict::Fail
        },
        coverage,
        require,
        summary: String::new(),
        platform: model.name.clone(),
        samples: tr.len(),
        start_s: tr.time_s.first().copied().unwrap_or(0.0),
        duration_s: tr.duration_s(),
        derivatives: DerivativesReport::new(model, tr, unit),
        angle_unit: unit,
        axes: tr.axes,
        violation_count: count,
        violations_truncated: violations.len() < count,
        violations,
        events: Vec::new(),
        legs,
        singularity,
        warnings: tr.warnings.clone(),
        dynamics,
        series,
        tube,
    };
    let noise = report.derivatives.warnings(&report.legs);
    report.warnings.extend(noise);
    report.events = super::events::group(model, tr, &report.violations, angle_scale);
    report.summary = summary_line(&report);
    report
}

/// One leg's extremes and margins (joint angles in the report's unit, per rad `angle_scale`).
fn leg_summary(
    i: usize,
    leg: &crate::model::Leg,
    st: &super::LegStats,
    angle_scale: f64,
) -> LegSummary {
    let (usable_min, usable_max) = leg.usable_stroke_m();
    let angle = |c: (f64, f64), max: Option<f64>| {
        Peak::new(
            c.0.clamp(-1.0, 1.0).acos() * angle_scale,
            c.1,
            max.map(|a| a * angle_scale),
        )
    };
    // Extremes never set (no sample of this leg was finite: non_finite violations) are
    // reported as 0, never as an infinity the JSON cannot carry.
    let (stroke_min, stroke_max) = (or_zero(st.stroke_min.0), or_zero(st.stroke_max.0));
    LegSummary {
        leg: i + 1,
        name: leg.name.clone(),
        actuated: leg.actuated,
        stroke: StrokeUse {
            min_m: stroke_min,
            min_time_s: st.stroke_min.1,
            max_m: stroke_max,
            max_time_s: st.stroke_max.1,
            usable_min_m: usable_min,
            usable_max_m: usable_max,
            margin_retracted_m: stroke_min - usable_min,
            margin_extended_m: usable_max - stroke_max,
        },
        speed_m_s: Peak::new(st.speed.0.max(0.0), st.speed.1, Some(leg.max_speed_m_s)),
        acceleration_m_s2: Peak::new(
            st.accel.0.max(0.0),
            st.accel.1,
            Some(leg.max_acceleration_m_s2),
        ),
        base_joint_angle: angle(st.cos_base, leg.base_joint.max_angle_rad),
        platform_joint_angle: angle(st.cos_platform, leg.platform_joint.max_angle_rad),
    }
}

fn or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

impl CheckReport {
    /// The one finding a list of checks shows per row: the tightest margin of a pass, the
    /// first violation of a fail (kind, leg, time and excess), or why a certification
    /// that was required is missing.
    pub fn headline(&self) -> String {
        if self.verdict == Verdict::Pass {
            return tightest_margin(self);
        }
        match self.violations.first() {
            Some(v) => format!(
                "{} on {} from t = {:.3} s: peak {} against {} {}",
                v.kind.label(),
                v.leg_name.as_deref().unwrap_or("pose"),
                v.start_s,
                significant(v.peak),
                significant(v.limit),
                v.unit
            ),
            None => format!(
                "not certified: {}",
                self.coverage.reason.as_deref().unwrap_or_default()
            ),
        }
    }
}

/// Four significant digits, as the text answer writes an excess and its limit.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{x:.digits$}")
}

/// "PASS: ..." or "FAIL: ...", with the tightest margin or the worst violations.
fn summary_line(r: &CheckReport) -> String {
    let head = format!(
        "{} samples over {:.3} s on {}{}",
        r.samples,
        r.duration_s,
        r.platform,
        if r.tube.is_some() {
            " in the tracking tube"
        } else {
            ""
        }
    );
    if r.verdict == Verdict::Pass {
        let covers = match r.coverage.level {
            super::between::CoverageLevel::Certified => "at any instant (certified)",
            super::between::CoverageLevel::Samples => "at the samples",
        };
        let tight = tightest_margin(r);
        let tube = r.tube.as_ref().map_or(String::new(), |t| t.summary());
        return format!("PASS: {head}: no limit exceeded {covers}; tightest margin {tight}{tube}");
    }
    if r.violation_count == 0 {
        let why = r.coverage.reason.as_deref().unwrap_or_default();
        return format!("FAIL: {head}: certification required, but not certified: {why}");
    }
    let mut kinds: Vec<String> = Vec::new();
    for v in &r.violations {
        let who = v.leg_name.clone().unwrap_or_else(|| "pose".into());
        let s = format!("{} on {who}", v.kind.label());
        if !kinds.contains(&s) {
            kinds.push(s);
        }
    }
    let shown = kinds.len().min(6);
    let more = if kinds.len() > shown {
        format!(" and {} more", kinds.len() - shown)
    } else {
        String::new()
    };
    let first = r
        .violations
        .first()
        .map(|v| format!("; first at t = {:.3} s", v.start_s))
        .unwrap_or_default();
    let between = r
        .violations
        .iter()
        .filter(|v| v.between_samples && v.samples == 0)
        .count();
    let first = if between > 0 {
        format!("{first}; {between} only between samples")
    } else {
        first
    };
    // Events group the listed intervals: with some left out, there may be more.
    let events = format!(
        " in {} event{}{}",
        r.events.len(),
        if r.events.len() == 1 { "" } else { "s" },
        if r.violations_truncated {
            " or more"
        } else {
            ""
        }
    );
    format!(
        "FAIL: {head}: {} violation interval{}{events} ({}{more}){first}",
        r.violation_count,
        if r.violation_count == 1 { "" } else { "s" },
        kinds[..shown].join(", ")
    )
}

/// The smallest margin relative to its limit, over every monitored quantity.
fn tightest_margin(r: &CheckReport) -> String {
    let mut best: Option<(f64, String)> = None;
    let mut consider = |frac: f64, text: String| {
        if best.as_ref().is_none_or(|(b, _)| frac < *b) {
            best = Some((frac, text));
        }
    };
    let u = r.angle_unit.label();
    for l in &r.legs {
        let span = (l.stroke.usable_max_m - l.stroke.usable_min_m).max(f64::MIN_POSITIVE);
        consider(
            l.stroke.margin_retracted_m / span,
            format!(
                "{}: {:.4} m from the retracted end of the usable stroke",
                l.name, l.stroke.margin_retracted_m
            ),
        );
        consider(
            l.stroke.margin_extended_m / span,
            format!(
                "{}: {:.4} m from the extended end of the usable stroke",
                l.name, l.stroke.margin_extended_m
            ),
        );
        for (p, what, unit) in [
            (&l.speed_m_s, "speed", "m/s"),
            (&l.acceleration_m_s2, "acceleration", "m/s^2"),
            (&l.base_joint_angle, "base joint angle", u),
            (&l.platform_joint_angle, "platform joint angle", u),
        ] {
            if let (Some(lim), Some(m)) = (p.limit, p.margin) {
                consider(
                    m / lim,
                    format!("{}: {what} {:.3} of {:.3} {unit}", l.name, p.value, lim),
                );
            }
        }
    }
    let s = &r.singularity;
    consider(
        1.0 - s.max_condition_number / s.limit,
        format!(
            "condition number {} of {}",
            conditioning::format(s.max_condition_number),
            s.limit
        ),
    );
    best.map(|b| b.1).unwrap_or_default()
}
