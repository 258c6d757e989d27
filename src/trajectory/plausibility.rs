//! Input that is valid but probably not what its author meant: angles in radians declared as
//! degrees, translations in millimetres given as metres. Warned about, never silently
//! accepted or "corrected".

use super::Trajectory;
use crate::description::{AngleUnit, TrajectoryInput};
use crate::ground::warning::{Warning, WarningKind};
use crate::model::Platform;

/// Degrees whose whole range stays below this while the platform translates are probably
/// radians: 0.2 rad is 11.5 deg, a 0.2 deg range is below any cue a person feels.
const RADIANS_RANGE_DEG: f64 = 0.2;
/// Translation range (m) that counts as "the translations move".
const MOVING_M: f64 = 0.005;
/// Translations this many times the longest stroke are probably millimetres.
const STROKE_FACTOR: f64 = 10.0;

/// The warnings for `tr` (absolute, SI) as `input` declared it, on `model`.
pub(super) fn warnings(tr: &Trajectory, model: &Platform, input: &TrajectoryInput) -> Vec<Warning> {
    let mut out = Vec::new();
    let (lo, hi) = ranges(tr);
    let span = |k: usize| hi[k] - lo[k];
    let translation = (0..3).map(span).fold(0.0, f64::max);
    let angle_deg = (3..6).map(span).fold(0.0, f64::max).to_degrees();
    if input.angle_unit == AngleUnit::Deg
        && angle_deg > 0.0
        && angle_deg < RADIANS_RANGE_DEG
        && translation > MOVING_M
    {
        out.push(Warning::new(
            WarningKind::AnglesProbablyRadians,
            format!(
                "roll, pitch and yaw stay within {angle_deg:.4} deg while the translations \
                 move {translation:.3} m: the angles are probably in radians (say angle_unit \
                 rad)"
            ),
        ));
    }
    let stroke = model.legs.iter().map(|l| l.stroke_m()).fold(0.0, f64::max);
    let n = model.neutral;
    let reach = (0..3)
        .map(|k| (lo[k] - n[k]).abs().max((hi[k] - n[k]).abs()))
        .fold(0.0, f64::max);
    if stroke > 0.0 && reach > STROKE_FACTOR * stroke {
        out.push(Warning::new(
            WarningKind::TranslationsProbablyMillimetres,
            format!(
                "the translations reach {reach:.3} m from the neutral pose, more than {} \
                 times the longest stroke ({stroke:.3} m): they are probably in millimetres \
                 (CSV columns take a unit suffix, e.g. heave_mm)",
                STROKE_FACTOR
            ),
        ));
    }
    out
}

/// Smallest and largest value of each coordinate.
fn ranges(tr: &Trajectory) -> ([f64; 6], [f64; 6]) {
    let mut lo = [f64::INFINITY; 6];
    let mut hi = [f64::NEG_INFINITY; 6];
    for q in &tr.q {
        for k in 0..6 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::FlatRows;
    use crate::model::presets;
    use crate::trajectory::TrajectoryLimits;

    fn build(rows: Vec<[f64; 7]>, unit: AngleUnit) -> Trajectory {
        let mut input = TrajectoryInput::from_rows(FlatRows {
            width: 7,
            data: rows.concat(),
        });
        input.angle_unit = unit;
        Trajectory::from_input(
            &input,
            presets::get("hexapod-6x3").unwrap(),
            &TrajectoryLimits::default(),
        )
        .unwrap()
    }

    fn heave_and_pitch(heave_m: f64, pitch: f64) -> Vec<[f64; 7]> {
        (0..200)
            .map(|i| {
                let s = (i as f64 * 0.05).sin();
                [i as f64 * 0.01, 0.0, 0.0, heave_m * s, 0.0, pitch * s, 0.0]
            })
            .collect()
    }

    #[test]
    fn radians_declared_as_degrees_are_warned_about() {
        let kinds = |t: &Trajectory| t.warnings.iter().map(|w| w.kind).collect::<Vec<_>>();
        let rad = build(heave_and_pitch(0.1, 0.05), AngleUnit::Deg);
        assert!(kinds(&rad).contains(&WarningKind::AnglesProbablyRadians));
        let deg = build(heave_and_pitch(0.1, 3.0), AngleUnit::Deg);
        assert!(!kinds(&deg).contains(&WarningKind::AnglesProbablyRadians));
        let said = build(heave_and_pitch(0.1, 0.05), AngleUnit::Rad);
        assert!(!kinds(&said).contains(&WarningKind::AnglesProbablyRadians));
        let still = build(heave_and_pitch(0.0, 0.05), AngleUnit::Deg);
        assert!(!kinds(&still).contains(&WarningKind::AnglesProbablyRadians));
    }

    #[test]
    fn millimetres_given_as_metres_are_warned_about() {
        let mm = build(heave_and_pitch(300.0, 1.0), AngleUnit::Deg);
        let w = mm
            .warnings
            .iter()
            .find(|w| w.kind == WarningKind::TranslationsProbablyMillimetres)
            .expect("warned");
        assert!(w.message.contains("reach 299.99"), "{}", w.message);
        let m = build(heave_and_pitch(0.3, 1.0), AngleUnit::Deg);
        assert!(
            m.warnings
                .iter()
                .all(|w| w.kind != WarningKind::TranslationsProbablyMillimetres)
        );
    }
}
