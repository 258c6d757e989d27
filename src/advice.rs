//! Advice for a failing trajectory: the largest amplitude scale in (0, 1] and the smallest
//! time stretch >= 1 at which it passes every check, and whether a soft start removes the
//! violations of its first seconds. Each answer comes from re-running the whole check
//! (kinematics, dynamics, feasibility, hinges) on the transformed trajectory, by bisection,
//! and the value reported is one that was checked and passed.

use serde::Serialize;
use utoipa::ToSchema;

use crate::check::{self, CheckOptions, CheckReport, RunLimits, Verdict};
use crate::description::AngleUnit;
use crate::error::Result;
use crate::machine::Machine;
use crate::trajectory::Trajectory;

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

/// Advice for a failing trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Advice {
    /// Largest scale of the offsets from neutral (to 0.001) at which the check passes;
    /// absent when even the neutral pose at rest fails.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude_scale: Option<f64>,
    /// Smallest time stretch (to 1 %) at which it passes; absent when 16x does not (the
    /// violations do not depend on speed: stroke, joint angle, singularity, static load).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_stretch: Option<f64>,
    pub soft_start: SoftStartAdvice,
    /// Whole checks run for this advice.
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
}

impl Runner<'_> {
    fn run(&mut self, tr: &Trajectory) -> Result<CheckReport> {
        self.runs += 1;
        check::run(self.machine, tr, &self.options, self.unit, &self.limits)
    }

    fn passes(&mut self, tr: &Trajectory) -> Result<bool> {
        Ok(self.run(tr)?.verdict == Verdict::Pass)
    }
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
    let mut r = Runner {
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
            ..limits.clone()
        },
        runs: 0,
    };
    let neutral = machine.platform.neutral;
    let amplitude_scale = if r.passes(&tr.scaled(&neutral, 0.0))? {
        let (mut lo, mut hi) = (0.0, 1.0);
        while hi - lo > AMPLITUDE_TOLERANCE {
            let mid = 0.5 * (lo + hi);
            if r.passes(&tr.scaled(&neutral, mid))? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(lo)
    } else {
        None
    };
    let time_stretch = stretch(&mut r, tr)?;
    let soft_start = soft(&mut r, tr, failed, options.soft_start_s)?;
    let summary = summary(amplitude_scale, time_stretch, &soft_start);
    Ok(Advice {
        amplitude_scale,
        time_stretch,
        soft_start,
        checks_run: r.runs,
        summary,
    })
}

/// Double the duration until the check passes (up to MAX_STRETCH), then bisect.
fn stretch(r: &mut Runner, tr: &Trajectory) -> Result<Option<f64>> {
    let (mut lo, mut hi) = (1.0, 2.0);
    loop {
        if r.passes(&tr.stretched(hi))? {
            break;
        }
        if hi >= MAX_STRETCH {
            return Ok(None);
        }
        lo = hi;
        hi = (hi * 2.0).min(MAX_STRETCH);
    }
    while hi / lo - 1.0 > STRETCH_TOLERANCE {
        let mid = (lo * hi).sqrt();
        if r.passes(&tr.stretched(mid))? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(hi))
}

/// Violations that begin within `span` of the start.
fn startup(report: &CheckReport, t0: f64, span: f64) -> usize {
    report
        .violations
        .iter()
        .filter(|v| v.start_s <= t0 + span)
        .count()
}

fn soft(
    r: &mut Runner,
    tr: &Trajectory,
    failed: &CheckReport,
    length_s: f64,
) -> Result<SoftStartAdvice> {
    let t0 = tr.time_s.first().copied().unwrap_or(0.0);
    let length = length_s.min(tr.duration_s()).max(0.0);
    // `failed` may list only some intervals; count on a full run.
    let before = if failed.violations_truncated {
        startup(&r.run(tr)?, t0, length)
    } else {
        startup(failed, t0, length)
    };
    let eased = if length > 0.0 {
        tr.soft_started(&r.machine.platform.neutral, length)
    } else {
        tr.clone()
    };
    let after_report = r.run(&eased)?;
    let after = startup(&after_report, t0, length);
    Ok(SoftStartAdvice {
        length_s: length,
        startup_violations_before: before,
        startup_violations_after: after,
        removes_startup_violations: after == 0,
        passes: after_report.verdict == Verdict::Pass,
    })
}

fn summary(scale: Option<f64>, stretch: Option<f64>, s: &SoftStartAdvice) -> String {
    let mut parts = Vec::new();
    match scale {
        Some(a) => parts.push(format!(
            "scale the motion to {:.1} % of its amplitude",
            100.0 * a
        )),
        None => parts.push("no amplitude scale passes (the neutral pose at rest fails)".into()),
    }
    match stretch {
        Some(k) => parts.push(format!("or run it {k:.2} times slower")),
        None => parts.push(format!(
            "no slow-down up to {MAX_STRETCH}x passes (its violations do not depend on speed)"
        )),
    }
    if s.startup_violations_before > 0 {
        parts.push(format!(
            "a {:.1} s soft start {} the {} violation(s) of the first {:.1} s",
            s.length_s,
            if s.removes_startup_violations {
                "removes"
            } else {
                "does not remove"
            },
            s.startup_violations_before,
            s.length_s
        ));
    }
    let mut out = parts.join("; ");
    out.push('.');
    out[..1].to_uppercase() + &out[1..]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::TrajectoryInput;
    use crate::presets;
    use crate::trajectory::TrajectoryLimits;

    fn heave(amplitude_m: f64, hz: f64) -> Trajectory {
        let input: TrajectoryInput = serde_json::from_value(serde_json::json!({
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
    }
}
