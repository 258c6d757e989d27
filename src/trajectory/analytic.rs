//! Analytic trajectories: per DOF an offset plus a sum of sinusoids, with an optional soft
//! start, sampled at a fixed rate with exact derivatives.

use crate::description::{AnalyticTrajectory, DofMotion, RampShape, SoftStart};
use crate::ground::budget::Budget;
use crate::ground::ceilings;
use crate::ground::error::{Error, Errors, FieldError, Result};
use crate::ground::pose::{Coords, DOF_NAMES};

use super::bounds::{DofBounds, Poly};
use super::{Trajectory, TrajectoryLimits};

/// Most sinusoids over all six DOF of one trajectory.
pub(crate) const MAX_SINUSOIDS: usize = 64;

impl SoftStart {
    /// Upper bounds on |m|, |m'|, |m''|, |m'''| over [ta, tb]: the quintic's Bernstein hull
    /// on the part inside the ramp, (1, 0, 0, 0) after it. Only the quintic ramp is smooth.
    fn bounds(&self, ta: f64, tb: f64) -> [f64; 4] {
        let d = self.duration_s;
        let (xa, xb) = ((ta / d).max(0.0), (tb / d).min(1.0));
        if xa >= 1.0 {
            return [1.0, 0.0, 0.0, 0.0];
        }
        let mut p = Poly {
            c: [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
        };
        let mut out = [0.0; 4];
        let mut scale = 1.0;
        for o in &mut out {
            *o = p.max_abs(xa, xb) * scale;
            p = p.derivative();
            scale /= d;
        }
        // Past the ramp m = 1.
        if tb >= d {
            out[0] = out[0].max(1.0);
        }
        out
    }

    /// (m, m', m'') at time t.
    fn multiplier(&self, t: f64) -> (f64, f64, f64) {
        let d = self.duration_s;
        if t >= d {
            return (1.0, 0.0, 0.0);
        }
        let x = (t / d).max(0.0);
        match self.shape {
            RampShape::Linear => (x, 1.0 / d, 0.0),
            RampShape::Quintic => (
                x * x * x * (10.0 - 15.0 * x + 6.0 * x * x),
                30.0 * x * x * (1.0 - x) * (1.0 - x) / d,
                60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (d * d),
            ),
        }
    }
}

/// A sinusoid in SI: amplitude (m or rad), w (rad/s), phase (rad).
#[derive(Debug, Clone, Copy)]
struct Wave {
    amplitude: f64,
    omega: f64,
    phase: f64,
}

/// A validated analytic trajectory in SI: per coordinate q = offset + m(t) sum A sin(w t +
/// phase), kept beside its samples so that the check can bound it between them.
#[derive(Debug, Clone)]
pub struct AnalyticMotion {
    waves: [Vec<Wave>; 6],
    offset: Coords,
    soft_start: Option<SoftStart>,
    /// `bounds` over the whole trajectory (signs and offsets do not change them).
    coarse: DofBounds,
}

impl AnalyticMotion {
    /// (q, q', q'') at time t: s = sum A sin(w t + p); (m s)' = m' s + m s';
    /// (m s)'' = m'' s + 2 m' s' + m s''.
    pub fn at(&self, t: f64) -> [Coords; 3] {
        let (m, md, mdd) = self.soft_start.map_or((1.0, 0.0, 0.0), |s| s.multiplier(t));
        let (mut x, mut xd, mut xdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        for k in 0..6 {
            let (mut s, mut sd, mut sdd) = (0.0, 0.0, 0.0);
            for w in &self.waves[k] {
                let (sn, cs) = (w.omega * t + w.phase).sin_cos();
                s += w.amplitude * sn;
                sd += w.amplitude * w.omega * cs;
                sdd -= w.amplitude * w.omega * w.omega * sn;
            }
            x[k] = self.offset[k] + m * s;
            xd[k] = md * s + m * sd;
            xdd[k] = mdd * s + 2.0 * md * sd + m * sdd;
        }
        [x, xd, xdd]
    }

    /// Smooth everywhere (no linear ramp, whose rate jumps at both of its ends).
    pub fn is_smooth(&self) -> bool {
        self.soft_start
            .is_none_or(|s| matches!(s.shape, RampShape::Quintic))
    }

    /// The same motion written in other axes: coordinate k times `signs[k]`, then `add[k]`
    /// added (the offset from neutral made absolute).
    pub(crate) fn transform(&mut self, signs: &Coords, add: &Coords) {
        for k in 0..6 {
            for w in &mut self.waves[k] {
                w.amplitude *= signs[k];
            }
            self.offset[k] = self.offset[k] * signs[k] + add[k];
        }
    }

    /// Upper bounds on |q'|, |q''|, |q'''| over [ta, tb]: per sinusoid the largest |sin| of
    /// its phase over the interval, and the soft start's multiplier by the Leibniz rule with
    /// |m^(j)| bounded by its polynomial's Bernstein hull.
    pub(crate) fn bounds(&self, ta: f64, tb: f64) -> DofBounds {
        let m = self
            .soft_start
            .map_or([1.0, 0.0, 0.0, 0.0], |s| s.bounds(ta, tb));
        let mut b = DofBounds::default();
        for k in 0..6 {
            let s: [f64; 4] = std::array::from_fn(|n| self.sinusoid_bound(k, n, ta, tb));
            // (m s)^(n) = sum_j C(n, j) m^(j) s^(n - j).
            b.rate[k] = m[1] * s[0] + m[0] * s[1];
            b.acceleration[k] = m[2] * s[0] + 2.0 * m[1] * s[1] + m[0] * s[2];
            b.jerk[k] = m[3] * s[0] + 3.0 * m[2] * s[1] + 3.0 * m[1] * s[2] + m[0] * s[3];
        }
        b
    }

    /// `bounds` over any interval, computed once: |s^(n)| <= sum |A| w^n, and the quintic
    /// soft start's largest |m^(j)|: 1, 1.875 / d, (10 / sqrt 3) / d^2, 60 / d^3.
    pub(crate) fn coarse_bounds(&self) -> DofBounds {
        self.coarse
    }

    fn global_bounds(&self) -> DofBounds {
        let m = self.soft_start.map_or([1.0, 0.0, 0.0, 0.0], |s| {
            let d = s.duration_s;
            [1.0, 1.875 / d, 5.7736 / (d * d), 60.0 / (d * d * d)].map(|x| x * (1.0 + 1e-12))
        });
        let mut b = DofBounds::default();
        for k in 0..6 {
            let s: [f64; 4] = std::array::from_fn(|n| {
                let sum: f64 = self.waves[k]
                    .iter()
                    .map(|w| w.amplitude.abs() * w.omega.powi(n as i32))
                    .sum();
                sum * (1.0 + 1e-12)
            });
            b.rate[k] = m[1] * s[0] + m[0] * s[1];
            b.acceleration[k] = m[2] * s[0] + 2.0 * m[1] * s[1] + m[0] * s[2];
            b.jerk[k] = m[3] * s[0] + 3.0 * m[2] * s[1] + 3.0 * m[1] * s[2] + m[0] * s[3];
        }
        b
    }

    /// An upper bound on |s^(n)| over [ta, tb] for coordinate k, with
    /// s^(n) = sum A w^n sin(w t + p + n pi / 2).
    fn sinusoid_bound(&self, k: usize, n: usize, ta: f64, tb: f64) -> f64 {
        let shift = n as f64 * std::f64::consts::FRAC_PI_2;
        let sum: f64 = self.waves[k]
            .iter()
            .map(|w| {
                let (xa, xb) = (
                    w.omega * ta + w.phase + shift,
                    w.omega * tb + w.phase + shift,
                );
                w.amplitude.abs() * w.omega.powi(n as i32) * max_abs_sin(xa, xb)
            })
            .sum();
        sum * (1.0 + 1e-12)
    }
}

/// The largest |sin x| for x in [xa, xb] (xa <= xb), slightly widened for rounding.
fn max_abs_sin(xa: f64, xb: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    // A crest pi/2 + j pi inside the interval gives 1.
    let j = ((xa - FRAC_PI_2) / PI).ceil();
    if xb - xa >= PI || FRAC_PI_2 + j * PI <= xb {
        return 1.0;
    }
    (xa.sin().abs().max(xb.sin().abs()) + 1e-15).min(1.0)
}

impl AnalyticTrajectory {
    fn dofs(&self) -> [Option<&DofMotion>; 6] {
        [
            self.surge.as_ref(),
            self.sway.as_ref(),
            self.heave.as_ref(),
            self.roll.as_ref(),
            self.pitch.as_ref(),
            self.yaw.as_ref(),
        ]
    }

    /// Number of samples this trajectory makes: floor(duration * rate) + 1, where a product
    /// within 1e-9 below a whole number counts as that number (0.3 s at 10 Hz is 3 steps even
    /// though 0.3 * 10 rounds to 2.9999999999999996).
    pub(crate) fn sample_count(&self) -> f64 {
        let steps = self.duration_s * self.sample_rate_hz;
        (steps + 1e-9).floor() + 1.0
    }

    /// Validate against the limits and sample it: offsets from neutral or absolute, SI.
    pub fn sample(
        &self,
        angle_scale: f64,
        limits: &TrajectoryLimits,
        budget: &Budget,
        out: &mut Trajectory,
    ) -> Result<()> {
        let waves = self.validate(angle_scale, limits)?;
        let offset: Coords = std::array::from_fn(|k| {
            self.dofs()[k].map_or(0.0, |d| d.offset) * if k >= 3 { angle_scale } else { 1.0 }
        });
        let mut motion = AnalyticMotion {
            waves,
            offset,
            soft_start: self.soft_start,
            coarse: DofBounds::default(),
        };
        motion.coarse = motion.global_bounds();
        let n = self.sample_count() as usize;
        let rate = self.sample_rate_hz;
        let Trajectory {
            time_s: time,
            q,
            qd,
            qdd,
            ..
        } = out;
        for v in [&mut *q, &mut *qd, &mut *qdd] {
            v.clear();
            v.reserve(n);
        }
        time.clear();
        time.reserve(n);
        for i in 0..n {
            if i % 4096 == 0 {
                budget.check()?;
            }
            // i / rate, not i * (1 / rate): the last sample lands on duration_s exactly.
            let t = i as f64 / rate;
            let [x, xd, xdd] = motion.at(t);
            time.push(t);
            q.push(x);
            qd.push(xd);
            qdd.push(xdd);
        }
        out.content_hz = motion
            .waves
            .iter()
            .flatten()
            .filter(|w| w.amplitude != 0.0)
            .map(|w| w.omega.abs() / std::f64::consts::TAU)
            .reduce(f64::max);
        out.analytic = Some(std::sync::Arc::new(motion));
        Ok(())
    }

    /// Every field and the sample count checked, nothing sampled.
    pub(crate) fn check(&self, angle_scale: f64, limits: &TrajectoryLimits) -> Result<()> {
        self.validate(angle_scale, limits).map(drop)
    }

    fn validate(&self, angle_scale: f64, limits: &TrajectoryLimits) -> Result<[Vec<Wave>; 6]> {
        let mut e = Errors::default();
        self.validate_timing(limits, &mut e);
        let total: usize = self
            .dofs()
            .iter()
            .flatten()
            .map(|d| d.sinusoids.len())
            .sum();
        if total > MAX_SINUSOIDS {
            // Sampling costs samples x sinusoids: bound it before it starts.
            e.push(
                "sinusoids",
                format!("{total} sinusoids in all is more than the limit of {MAX_SINUSOIDS}"),
            );
            return Err(e.into_error().expect("pushed"));
        }
        let mut waves: [Vec<Wave>; 6] = Default::default();
        for (k, dof) in self.dofs().iter().enumerate() {
            if let Some(dof) = dof {
                waves[k] = dof_waves(dof, k, angle_scale, &mut e);
            }
        }
        if let Some(err) = e.into_error() {
            return Err(err);
        }
        self.check_count(limits)?;
        Ok(waves)
    }

    /// Duration, rate and soft start within their limits.
    fn validate_timing(&self, limits: &TrajectoryLimits, e: &mut Errors) {
        let dur_ok = e.positive("duration_s", self.duration_s);
        let rate_ok = e.positive("sample_rate_hz", self.sample_rate_hz);
        if dur_ok && self.duration_s > limits.max_duration_s {
            e.push(
                "duration_s",
                format!(
                    "{} s is longer than the limit of {} s",
                    self.duration_s, limits.max_duration_s
                ),
            );
        }
        if rate_ok && self.sample_rate_hz > limits.max_sample_rate_hz {
            e.push(
                "sample_rate_hz",
                format!(
                    "{} Hz is above the limit of {} Hz",
                    self.sample_rate_hz, limits.max_sample_rate_hz
                ),
            );
        }
        if let Some(s) = &self.soft_start {
            e.positive_bounded("soft_start.duration_s", s.duration_s, ceilings::TIME_S, "s");
        }
    }

    /// At least two samples, at most the limit.
    fn check_count(&self, limits: &TrajectoryLimits) -> Result<()> {
        let n = self.sample_count();
        if n < 2.0 {
            return Err(Error::invalid(
                "sample_rate_hz",
                format!(
                    "{} s at {} Hz is a single sample at t = 0: a check needs at least two \
                     samples, so duration_s * sample_rate_hz must be at least 1",
                    self.duration_s, self.sample_rate_hz
                ),
            ));
        }
        if n > limits.max_samples as f64 {
            return Err(Error::TooLarge(FieldError::new(
                "duration_s",
                format!(
                    "{} s at {} Hz makes {n} samples, more than the limit of {}",
                    self.duration_s, self.sample_rate_hz, limits.max_samples
                ),
            )));
        }
        Ok(())
    }
}

/// DOF `k`'s offset and sinusoids checked (lengths in m, angles in the angle unit, checked
/// in SI) and its waves in SI.
fn dof_waves(dof: &DofMotion, k: usize, angle_scale: f64, e: &mut Errors) -> Vec<Wave> {
    let name = DOF_NAMES[k];
    let scale = if k >= 3 { angle_scale } else { 1.0 };
    let (ceiling, unit) = if k >= 3 {
        (ceilings::ANGLE_RAD, "rad")
    } else {
        (ceilings::POSITION_M, "m")
    };
    e.bounded(&format!("{name}.offset"), dof.offset * scale, ceiling, unit);
    let mut waves = Vec::with_capacity(dof.sinusoids.len());
    for (j, s) in dof.sinusoids.iter().enumerate() {
        let f = |x: &str| format!("{name}.sinusoids[{j}].{x}");
        e.bounded(&f("amplitude"), s.amplitude * scale, ceiling, unit);
        e.bounded(
            &f("phase"),
            s.phase * angle_scale,
            ceilings::ANGLE_RAD,
            "rad",
        );
        let omega_max = ceilings::OMEGA_RAD_S;
        let omega = match (s.frequency_hz, s.omega_rad_s) {
            (Some(hz), None) => e
                .non_negative_bounded(
                    &f("frequency_hz"),
                    hz,
                    omega_max / std::f64::consts::TAU,
                    "Hz",
                )
                .then_some(std::f64::consts::TAU * hz),
            (None, Some(w)) => e
                .non_negative_bounded(&f("omega_rad_s"), w, omega_max, "rad/s")
                .then_some(w),
            _ => {
                e.push(
                    f("frequency_hz"),
                    "give exactly one of frequency_hz and omega_rad_s",
                );
                None
            }
        };
        if let Some(omega) = omega {
            waves.push(Wave {
                amplitude: s.amplitude * scale,
                omega,
                phase: s.phase * angle_scale,
            });
        }
    }
    waves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::Sinusoid;

    fn one_dof(soft: Option<SoftStart>) -> AnalyticTrajectory {
        AnalyticTrajectory {
            duration_s: 4.0,
            sample_rate_hz: 1000.0,
            soft_start: soft,
            surge: None,
            sway: None,
            heave: Some(DofMotion {
                offset: 0.1,
                sinusoids: vec![
                    Sinusoid {
                        amplitude: 0.3,
                        frequency_hz: None,
                        omega_rad_s: Some(1.0),
                        phase: 30.0,
                    },
                    Sinusoid {
                        amplitude: 0.05,
                        frequency_hz: Some(1.5),
                        omega_rad_s: None,
                        phase: 0.0,
                    },
                ],
            }),
            roll: None,
            pitch: None,
            yaw: None,
        }
    }

    /// The exact derivatives agree with central differences of the samples.
    #[test]
    fn derivatives_match_finite_differences() {
        for shape in [RampShape::Quintic, RampShape::Linear] {
            let tr = one_dof(Some(SoftStart {
                duration_s: 2.0,
                shape,
            }));
            let mut out = Trajectory::default();
            tr.sample(
                1f64.to_radians(),
                &TrajectoryLimits::default(),
                &Budget::unlimited(),
                &mut out,
            )
            .unwrap();
            let Trajectory {
                time_s: t,
                q,
                qd,
                qdd,
                ..
            } = out;
            assert_eq!(t.len(), 4001);
            let h = 1e-3;
            for i in (1..t.len() - 1).filter(|&i| i != 2000) {
                let v = (q[i + 1][2] - q[i - 1][2]) / (2.0 * h);
                assert!(
                    (v - qd[i][2]).abs() < 1e-5,
                    "{shape:?} {i}: {v} vs {}",
                    qd[i][2]
                );
                let a = (qd[i + 1][2] - qd[i - 1][2]) / (2.0 * h);
                if shape == RampShape::Quintic {
                    assert!((a - qdd[i][2]).abs() < 1e-4, "{i}: {a} vs {}", qdd[i][2]);
                }
            }
            assert!(
                (q[0][2] - 0.1).abs() < 1e-15,
                "soft start begins at the offset"
            );
        }
    }

    #[test]
    fn too_many_samples_is_too_large() {
        let mut tr = one_dof(None);
        tr.duration_s = 3000.0;
        tr.sample_rate_hz = 5000.0;
        let err = tr
            .sample(
                1.0,
                &TrajectoryLimits::default(),
                &Budget::unlimited(),
                &mut Trajectory::default(),
            )
            .unwrap_err();
        assert!(matches!(err, Error::TooLarge(_)), "{err}");
        assert!(err.to_string().contains("15000001"), "{err}");
    }
}
