//! Trajectories: sampled rows (JSON or CSV) or analytic sinusoids, validated and turned into
//! absolute coordinates with their first and second time derivatives (SI, rad).

pub mod analytic;
mod bounds;
pub mod csv;
pub mod differentiate;
mod estimate;
pub mod interpolant;
mod plausibility;
mod resolution;
mod smooth;
pub mod spectrum;
mod transform;

use serde::Serialize;
use utoipa::ToSchema;

use crate::ground::budget::Budget;
use crate::ground::ceilings;
use crate::ground::error::{Error, FieldError, Result};
use crate::ground::pose::{Coords, DOF_NAMES};
use crate::ground::workers::Workers;
use crate::model::Platform;

use crate::description::{AngleUnit, Axes, FlatRows, TrajectoryInput};
use crate::ground::warning::Warning;

pub use estimate::{DerivativeEstimate, DofEstimate};
pub use transform::LocalScale;

/// Size limits on one trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryLimits {
    pub max_samples: usize,
    pub max_duration_s: f64,
    pub max_sample_rate_hz: f64,
}

impl TrajectoryLimits {
    /// The bounds rows are held to while they are parsed.
    pub fn row_bounds(&self) -> crate::description::RowBounds {
        crate::description::RowBounds {
            max_rows: self.max_samples,
            max_duration_s: self.max_duration_s,
        }
    }
}

impl Default for TrajectoryLimits {
    fn default() -> Self {
        Self {
            max_samples: 600_000,
            max_duration_s: 3600.0,
            max_sample_rate_hz: 10_000.0,
        }
    }
}

/// How the derivatives of a trajectory were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum DerivativeSource {
    /// Exact, from the analytic definition.
    Analytic,
    /// Rates and accelerations were given.
    Given,
    /// Rates given, accelerations estimated from them (see the estimate's method).
    GivenRatesDifferencedAccelerations,
    /// Both estimated from the poses (see the estimate's method).
    Differenced,
}

/// A validated trajectory: absolute coordinates and derivatives at strictly increasing times.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub time_s: Vec<f64>,
    pub q: Vec<Coords>,
    pub qd: Vec<Coords>,
    pub qdd: Vec<Coords>,
    pub derivatives: Option<DerivativeSource>,
    /// How estimated derivatives were obtained and the error they may carry.
    pub estimate: Option<DerivativeEstimate>,
    /// What the input looked like it meant, where that may not be what it said.
    pub warnings: Vec<Warning>,
    /// The axes the caller wrote the poses in (the coordinates here are z-up).
    pub axes: Axes,
    /// The highest frequency of the motion's content (Hz): the fastest sinusoid of an
    /// analytic trajectory; for samples, see `spectrum::content_hz`.
    pub content_hz: Option<f64>,
    /// The analytic definition the samples were taken from, in the same coordinates
    /// (absolute, z-up), for what lies between the samples; none for rows and for the
    /// scaled or eased copies the advice makes.
    pub analytic: Option<std::sync::Arc<analytic::AnalyticMotion>>,
    /// A motion in progress at the first sample (`TrajectoryInput::continues_motion`): its
    /// velocity there is no step from rest.
    pub continues_motion: bool,
}

/// What can be known of `input` without estimating derivatives or sampling: its form, its
/// sizes, every row's numbers and times, an analytic definition's fields and sample count.
/// Errors name fields as `Trajectory::from_input` does.
pub(crate) fn check_input(input: &TrajectoryInput, limits: &TrajectoryLimits) -> Result<()> {
    let scale = input.angle_unit.to_rad();
    match (&input.rows, &input.analytic) {
        (Some(rows), None) => Trajectory::default().fill_from_rows(rows, scale, limits),
        (None, Some(a)) => a.check(scale, limits).map_err(|e| e.within("analytic")),
        _ => Err(one_form()),
    }
}

impl TrajectoryInput {
    /// How many samples it makes (its rows, or what an analytic definition samples; 0 for
    /// neither, saturating for nonsense), known before anything is sampled.
    pub(crate) fn sample_count(&self) -> u64 {
        match (&self.rows, &self.analytic) {
            (Some(rows), _) => rows.len() as u64,
            (None, Some(a)) if a.sample_count().is_finite() => a.sample_count().max(0.0) as u64,
            _ => 0,
        }
    }
}

fn one_form() -> Error {
    Error::invalid(
        "",
        "give exactly one of `rows` (sampled) and `analytic` (sinusoids)",
    )
}

impl Trajectory {
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Build from a caller's input for `model`; errors name fields under `trajectory`.
    pub fn from_input(
        input: &TrajectoryInput,
        model: &Platform,
        limits: &TrajectoryLimits,
    ) -> Result<Self> {
        Self::from_input_within(
            input,
            model,
            limits,
            &Budget::unlimited(),
            &Workers::default(),
        )
    }

    /// `from_input`, giving up when `budget` runs out (sampling 600 000 samples of 64
    /// sinusoids takes most of a second), the derivatives estimated on the `workers` free.
    pub(crate) fn from_input_within(
        input: &TrajectoryInput,
        model: &Platform,
        limits: &TrajectoryLimits,
        budget: &Budget,
        workers: &Workers,
    ) -> Result<Self> {
        let scale = input.angle_unit.to_rad();
        let mut tr = Trajectory::default();
        match (&input.rows, &input.analytic) {
            (Some(rows), None) => {
                tr.fill_from_rows(rows, scale, limits)?;
                tr.estimate_derivatives(rows, input, budget, workers)?;
            }
            (None, Some(a)) => {
                a.sample(scale, limits, budget, &mut tr)
                    .map_err(|e| e.within("analytic"))?;
                tr.derivatives = Some(DerivativeSource::Analytic);
            }
            _ => return Err(one_form()),
        }
        tr.axes = input.axes;
        tr.continues_motion = input.continues_motion;
        tr.convert_to_z_up(input.axes.signs());
        tr.make_absolute(model, input.absolute, input.angle_unit)?;
        let plausible = plausibility::warnings(&tr, model, input);
        tr.warnings.extend(plausible);
        Ok(tr)
    }

    /// Coordinates from the caller's axes to z-up (each sign is its own inverse).
    fn convert_to_z_up(&mut self, signs: [f64; 6]) {
        if signs == [1.0; 6] {
            return;
        }
        if let Some(a) = &mut self.analytic {
            std::sync::Arc::make_mut(a).transform(&signs, &[0.0; 6]);
        }
        for v in [&mut self.q, &mut self.qd, &mut self.qdd] {
            for c in v.iter_mut() {
                for k in 0..6 {
                    c[k] *= signs[k];
                }
            }
        }
    }

    fn fill_from_rows(
        &mut self,
        rows: &FlatRows,
        scale: f64,
        limits: &TrajectoryLimits,
    ) -> Result<()> {
        check_size(rows, limits)?;
        self.push_rows(rows, scale)?;
        self.check_span(limits)?;
        self.check_angle_jumps()?;
        Ok(())
    }

    /// Every row checked (finite, within the ceilings, strictly increasing times, steps of
    /// at least `MIN_TIME_STEP_S`) and converted to SI.
    fn push_rows(&mut self, rows: &FlatRows, scale: f64) -> Result<()> {
        let (n, w) = (rows.len(), rows.width);
        let conv = |r: &[f64], off: usize| -> Coords {
            std::array::from_fn(|k| r[off + k] * if k >= 3 { scale } else { 1.0 })
        };
        let bounds = row_ceilings(w, scale);
        self.time_s.reserve(n);
        self.q.reserve(n);
        self.qd.reserve(n);
        self.qdd.reserve(n);
        for i in 0..n {
            let r = rows.row(i);
            check_row(r, i, &bounds)?;
            let t = r[0];
            if let Some(&prev) = self.time_s.last() {
                check_step(prev, t, i)?;
            }
            self.time_s.push(t);
            self.q.push(conv(r, 1));
            if w >= 13 {
                self.qd.push(conv(r, 7));
            }
            if w == 19 {
                self.qdd.push(conv(r, 13));
            }
        }
        Ok(())
    }

    /// The samples' span and mean rate within the limits.
    fn check_span(&self, limits: &TrajectoryLimits) -> Result<()> {
        let n = self.len();
        let duration = self.duration_s();
        if duration > limits.max_duration_s {
            return Err(Error::TooLarge(FieldError::new(
                "rows",
                format!(
                    "the samples span {duration} s, longer than the limit of {} s",
                    limits.max_duration_s
                ),
            )));
        }
        let rate = (n as f64 - 1.0) / duration;
        if n > 1 && rate > limits.max_sample_rate_hz {
            return Err(Error::TooLarge(FieldError::new(
                "rows",
                format!(
                    "{n} samples over {duration} s is a mean rate of {rate:.1} Hz, above the \
                     limit of {} Hz",
                    limits.max_sample_rate_hz
                ),
            )));
        }
        Ok(())
    }

    /// A jump of more than half a turn between samples is a wrapped angle, not a motion.
    fn check_angle_jumps(&self) -> Result<()> {
        for i in 1..self.len() {
            let angles = |q: &Coords| [q[3], q[4], q[5]];
            check_angle_step(angles(&self.q[i - 1]), angles(&self.q[i]), i)?;
        }
        Ok(())
    }

    /// Offsets to absolute coordinates; a pivot's blocked DOF must not move.
    fn make_absolute(&mut self, model: &Platform, absolute: bool, unit: AngleUnit) -> Result<()> {
        let neutral = model.neutral;
        let free = model.free_dofs();
        let field = |i: usize, k: usize| match self.derivatives {
            Some(DerivativeSource::Analytic) => format!("analytic.{}", DOF_NAMES[k]),
            _ => format!("rows[{i}][{}]", k + 1),
        };
        for i in 0..self.len() {
            for k in 0..6 {
                let base = if absolute { 0.0 } else { neutral[k] };
                let x = self.q[i][k] + base;
                if !free[k] {
                    let moved = (x - neutral[k]).abs();
                    let rate = self.qd[i][k].abs().max(self.qdd[i][k].abs());
                    if moved > 1e-9 || rate > 1e-9 {
                        let (amount, u) = if k >= 3 {
                            (
                                (moved / unit.to_rad()).max(rate / unit.to_rad()),
                                unit.label(),
                            )
                        } else {
                            (moved.max(rate), "m")
                        };
                        return Err(Error::invalid(
                            field(i, k),
                            format!(
                                "{} moves (by {amount:.3e} {u}) at t = {} s, but platform '{}' \
                                 has a pivot: its free DOF are {}",
                                DOF_NAMES[k],
                                self.time_s[i],
                                model.name,
                                free_names(&free)
                            ),
                        ));
                    }
                }
                self.q[i][k] = x;
            }
        }
        if let Some(a) = self.analytic.as_mut().filter(|_| !absolute) {
            std::sync::Arc::make_mut(a).transform(&[1.0; 6], &neutral);
        }
        Ok(())
    }
}

/// At least two samples (three to differentiate), at most the limit.
fn check_size(rows: &FlatRows, limits: &TrajectoryLimits) -> Result<()> {
    let (n, w) = (rows.len(), rows.width);
    if n == 0 {
        return Err(Error::invalid("rows", "the trajectory has no samples"));
    }
    if n == 1 {
        return Err(Error::invalid(
            "rows",
            "one sample is a pose, not a trajectory: give at least two",
        ));
    }
    if n > limits.max_samples {
        return Err(Error::TooLarge(FieldError::new(
            "rows",
            format!(
                "{n} samples is more than the limit of {}",
                limits.max_samples
            ),
        )));
    }
    if w < 19 && n < 3 {
        return Err(Error::invalid(
            "rows",
            format!(
                "{n} samples without {} columns: at least 3 samples are needed to \
                 differentiate",
                if w == 7 { "rate" } else { "acceleration" }
            ),
        ));
    }
    Ok(())
}

/// Time `t` of row `i` comes after `prev`, by at least `MIN_TIME_STEP_S`.
fn check_step(prev: f64, t: f64, i: usize) -> Result<()> {
    if !(t > prev) {
        return Err(Error::invalid(
            format!("rows[{i}][0]"),
            format!(
                "time {t} s does not come after the previous sample's {prev} s; times must \
                 strictly increase"
            ),
        ));
    }
    if t - prev < ceilings::MIN_TIME_STEP_S {
        return Err(Error::invalid(
            format!("rows[{i}][0]"),
            format!(
                "time {t} s is {:e} s after the previous sample: samples closer than {:e} s \
                 cannot be differentiated",
                t - prev,
                ceilings::MIN_TIME_STEP_S
            ),
        ));
    }
    Ok(())
}

/// The ceiling of column `j` of a row (SI, rad) and its unit: time, the six coordinates,
/// then the six rates and the six accelerations.
fn column_ceiling(j: usize) -> (f64, &'static str) {
    use ceilings as c;
    let angle = |k: usize| k >= 3;
    match j {
        0 => (c::TIME_S, "s"),
        1..=6 if angle(j - 1) => (c::ANGLE_RAD, "rad"),
        1..=6 => (c::POSITION_M, "m"),
        7..=12 if angle(j - 7) => (c::ANGULAR_RATE_RAD_S, "rad/s"),
        7..=12 => (c::SPEED_M_S, "m/s"),
        _ if angle(j - 13) => (c::ANGULAR_ACCELERATION_RAD_S2, "rad/s^2"),
        _ => (c::ACCELERATION_M_S2, "m/s^2"),
    }
}

/// Each column's ceiling in the caller's units (`scale`: radians per angle unit), and the
/// SI ceiling and unit for the message.
fn row_ceilings(width: usize, scale: f64) -> Vec<(f64, f64, &'static str)> {
    (0..width)
        .map(|j| {
            let (ceiling, unit) = column_ceiling(j);
            let per = if unit.starts_with("rad") { scale } else { 1.0 };
            (ceiling / per, ceiling, unit)
        })
        .collect()
}

/// Roll, pitch and yaw (rad) of row `i` against the row before: a jump of more than half a
/// turn is a wrapped angle, not a motion (the error names `rows[i][4..=6]`).
fn check_angle_step(before: [f64; 3], now: [f64; 3], i: usize) -> Result<()> {
    for (k, (a, b)) in before.iter().zip(now).enumerate() {
        let d = b - a;
        if d.abs() > std::f64::consts::PI {
            return Err(Error::invalid(
                format!("rows[{i}][{}]", k + 4),
                format!(
                    "{} jumps by {:.1} deg between samples: angles must be unwrapped \
                     (continuous)",
                    DOF_NAMES[k + 3],
                    d.to_degrees()
                ),
            ));
        }
    }
    Ok(())
}

/// Every number of row `i` finite and within its column's ceiling.
#[inline]
fn check_row(r: &[f64], i: usize, ceilings: &[(f64, f64, &'static str)]) -> Result<()> {
    for (j, (&x, &(limit, si, unit))) in r.iter().zip(ceilings).enumerate() {
        // `!(a <= b)` is true for NaN as well.
        if !(x.abs() <= limit) {
            let mut e = crate::ground::error::Errors::default();
            let field = format!("rows[{i}][{j}]");
            if e.finite(&field, x) {
                e.push(
                    field,
                    crate::ground::error::beyond(x * si / limit, si, unit),
                );
            }
            return Err(e.into_error().expect("pushed"));
        }
    }
    Ok(())
}

/// "roll, pitch" for a universal pivot, and so on.
pub(crate) fn free_names(free: &[bool; 6]) -> String {
    (0..6)
        .filter(|&k| free[k])
        .map(|k| DOF_NAMES[k])
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets;

    fn rows(data: Vec<[f64; 7]>) -> TrajectoryInput {
        TrajectoryInput::from_rows(FlatRows {
            width: 7,
            data: data.concat(),
        })
    }

    fn build(input: &TrajectoryInput, preset: &str) -> Result<Trajectory> {
        Trajectory::from_input(
            input,
            presets::get(preset).unwrap(),
            &TrajectoryLimits::default(),
        )
    }

    #[test]
    fn rejects_empty_non_monotonic_and_wrapped() {
        let p = "hexapod-6x3";
        assert!(
            build(&rows(vec![]), p)
                .unwrap_err()
                .to_string()
                .contains("no samples")
        );
        let z = [0.0; 6];
        let row = |t: f64, yaw: f64| [t, z[0], z[1], z[2], z[3], z[4], yaw];
        let e = build(&rows(vec![row(0.0, 0.0), row(0.1, 0.0), row(0.1, 0.0)]), p).unwrap_err();
        assert!(
            e.to_string().contains("rows[2][0]") && e.to_string().contains("strictly increase"),
            "{e}"
        );
        let e = build(
            &rows(vec![row(0.0, 179.0), row(0.1, -179.0), row(0.2, -178.0)]),
            p,
        )
        .unwrap_err();
        assert!(e.to_string().contains("unwrapped"), "{e}");
        let e = build(&rows(vec![row(0.0, 0.0), row(0.1, 0.0)]), p).unwrap_err();
        assert!(e.to_string().contains("at least 3"), "{e}");
        let mut bad = rows(vec![row(0.0, 0.0), row(0.1, 0.0), row(0.2, 0.0)]);
        bad.rows.as_mut().unwrap().data[9] = f64::INFINITY;
        let e = build(&bad, p).unwrap_err();
        assert!(
            e.to_string().contains("rows[1][2]") && e.to_string().contains("finite"),
            "{e}"
        );
    }

    #[test]
    fn pivot_platform_rejects_a_moving_blocked_dof() {
        let r = |t: f64, surge: f64| [t, surge, 0.0, 0.0, 1.0, 0.0, 0.0];
        let ok = build(
            &rows(vec![r(0.0, 0.0), r(0.1, 0.0), r(0.2, 0.0)]),
            "two-dof-universal",
        );
        assert!(ok.is_ok());
        let e = build(
            &rows(vec![r(0.0, 0.0), r(0.1, 0.01), r(0.2, 0.0)]),
            "two-dof-universal",
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("surge moves") && e.to_string().contains("roll, pitch"),
            "{e}"
        );
    }

    #[test]
    fn offsets_are_added_to_neutral_and_degrees_converted() {
        let tr = build(
            &rows(vec![
                [0.0, 0.1, 0.0, 0.0, 90.0, 0.0, 0.0],
                [1.0; 7],
                [2.0; 7],
            ]),
            "hexapod-6x3",
        )
        .unwrap();
        let n = presets::get("hexapod-6x3").unwrap().neutral;
        assert!((tr.q[0][0] - (n[0] + 0.1)).abs() < 1e-15);
        assert!((tr.q[0][3] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(tr.derivatives, Some(DerivativeSource::Differenced));
    }
}
