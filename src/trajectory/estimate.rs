//! The rates and accelerations sampled rows do not carry: estimated by the method the caller
//! chose, with the error the samples' resolution and noise leave in them.

use super::smooth::{self, ChannelFloor, SampleError};
use super::{DerivativeSource, Trajectory, differentiate, resolution};
use crate::description::{DerivativeMethod, FlatRows, TrajectoryInput};
use crate::ground::budget::Budget;
use crate::ground::error::{Error, Result};
use crate::ground::warning::{Warning, WarningKind};
use crate::ground::workers::Workers;

/// Fewest samples the smooth method fits (two windows' worth of a quartic).
const SMOOTH_MIN_SAMPLES: usize = 9;

/// How estimated derivatives were obtained, and the error they may carry.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeEstimate {
    pub method: DerivativeMethod,
    /// The method the request asked for (smooth falls back to three-point on too few
    /// samples).
    pub requested: DerivativeMethod,
    /// The smooth method's cutoff (Hz).
    pub bandwidth_hz: Option<f64>,
    /// Median step between samples (s).
    pub step_s: f64,
    /// The accelerations are the first derivative of given rates, not the second of poses.
    pub from_rates: bool,
    /// Per DOF, in SI (m, rad).
    pub dofs: [DofEstimate; 6],
}

/// One DOF's estimate (SI: m, rad and their rates).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DofEstimate {
    /// Step the differentiated samples are rounded to (poses, or rates when given); 0 when
    /// none was found.
    pub resolution: f64,
    /// Deviation of the white noise beyond the rounding.
    pub noise: f64,
    /// Bound on the acceleration error from resolution and noise, median over the samples.
    pub acceleration_floor: f64,
    /// Its largest value (near the ends, where windows are one-sided).
    pub acceleration_floor_max: f64,
    /// The same bound for three-point differences at the median step.
    pub three_point_floor: f64,
    /// Bound on the velocity error, median over the samples.
    pub velocity_floor: f64,
    /// Its largest value (at the ends, where windows are one-sided): what a first sample's
    /// velocity may be at rest.
    pub velocity_floor_max: f64,
    /// Mean width of the smooth method's windows (s); 0 for three-point differences.
    pub mean_window_s: f64,
}

impl Trajectory {
    /// The derivatives the rows lack, by `input.derivatives`, and what error they carry.
    pub(super) fn estimate_derivatives(
        &mut self,
        rows: &FlatRows,
        input: &TrajectoryInput,
        budget: &Budget,
        workers: &Workers,
    ) -> Result<()> {
        if rows.width == 19 {
            self.derivatives = Some(DerivativeSource::Given);
            return Ok(());
        }
        let opt = input.derivatives;
        let b = opt.bandwidth_hz;
        if !(0.001..=1e4).contains(&b) {
            return Err(Error::invalid(
                "derivatives.bandwidth_hz",
                format!("must be a finite frequency from 0.001 to 10000 Hz, got {b}"),
            ));
        }
        let from_rates = rows.width == 13;
        let x = if from_rates { &self.qd } else { &self.q };
        let (offset, scale) = (if from_rates { 7 } else { 1 }, input.angle_unit.to_rad());
        let errors = sample_errors(rows, offset, scale, (&self.time_s, x), b, budget, workers)?;
        let step = median_step(&self.time_s);
        let mut method = opt.method;
        if method == DerivativeMethod::Smooth && self.len() < SMOOTH_MIN_SAMPLES {
            method = DerivativeMethod::ThreePoint;
            self.warnings.push(Warning::new(
                WarningKind::TooFewSamplesToSmooth,
                format!(
                    "{} samples are too few to fit (at least {SMOOTH_MIN_SAMPLES}): rates and \
                     accelerations are three-point differences",
                    self.len()
                ),
            ));
        }
        let floors = match method {
            DerivativeMethod::Smooth => self.smooth(&errors, b, from_rates, budget, workers)?,
            DerivativeMethod::ThreePoint => self.three_point(&errors, step, from_rates),
        };
        let dofs = std::array::from_fn(|k| {
            let e = errors[k];
            let tp = three_point_bounds(e, step, from_rates);
            let given_rate = e.half_step + 3.0 * e.sigma;
            DofEstimate {
                resolution: 2.0 * e.half_step,
                noise: e.sigma,
                acceleration_floor: floors[k].median[1],
                acceleration_floor_max: floors[k].max[1],
                three_point_floor: tp.1,
                velocity_floor: if from_rates {
                    given_rate
                } else {
                    floors[k].median[0]
                },
                velocity_floor_max: if from_rates {
                    given_rate
                } else {
                    floors[k].max[0]
                },
                mean_window_s: floors[k].mean_window_s,
            }
        });
        self.derivatives = Some(if from_rates {
            DerivativeSource::GivenRatesDifferencedAccelerations
        } else {
            DerivativeSource::Differenced
        });
        self.estimate = Some(DerivativeEstimate {
            method,
            requested: opt.method,
            bandwidth_hz: (method == DerivativeMethod::Smooth).then_some(b),
            step_s: step,
            from_rates,
            dofs,
        });
        self.rate_warning(step, method, b);
        Ok(())
    }

    /// Local fits: of the poses for rates and accelerations, or of the given rates for
    /// accelerations. Floors come back as [velocity, acceleration].
    fn smooth(
        &mut self,
        errors: &[SampleError; 6],
        bandwidth_hz: f64,
        from_rates: bool,
        budget: &Budget,
        workers: &Workers,
    ) -> Result<[ChannelFloor; 6]> {
        let t = &self.time_s;
        let failed = |e: Error| e.within("rows");
        if from_rates {
            let mut unused = Vec::new();
            let f = smooth::differentiate(
                t,
                &self.qd,
                errors,
                bandwidth_hz,
                (&mut self.qdd, &mut unused),
                budget,
                workers,
            )
            .map_err(failed)?;
            // The fit of the rates: its first derivative is the acceleration.
            Ok(f.map(|c| ChannelFloor {
                median: [0.0, c.median[0]],
                max: [0.0, c.max[0]],
                mean_window_s: c.mean_window_s,
            }))
        } else {
            smooth::differentiate(
                t,
                &self.q,
                errors,
                bandwidth_hz,
                (&mut self.qd, &mut self.qdd),
                budget,
                workers,
            )
            .map_err(failed)
        }
    }

    /// Three-point differences (the interior bound at the median step; the ends of the
    /// first derivative weigh four times more).
    fn three_point(
        &mut self,
        errors: &[SampleError; 6],
        step: f64,
        from_rates: bool,
    ) -> [ChannelFloor; 6] {
        if from_rates {
            let mut tmp = Vec::new();
            differentiate::first(&self.time_s, &self.qd, &mut tmp);
            self.qdd = tmp;
        } else {
            differentiate::first(&self.time_s, &self.q, &mut self.qd);
            differentiate::second(&self.time_s, &self.q, &mut self.qdd);
        }
        std::array::from_fn(|k| {
            let (v, a) = three_point_bounds(errors[k], step, from_rates);
            let end = if from_rates { 4.0 } else { 1.0 };
            ChannelFloor {
                median: [v, a],
                max: [4.0 * v, end * a],
                mean_window_s: 0.0,
            }
        })
    }

    /// Motion between samples up to the bandwidth is not in the samples.
    fn rate_warning(&mut self, step: f64, method: DerivativeMethod, bandwidth_hz: f64) {
        let rate = 1.0 / step;
        if method == DerivativeMethod::Smooth && rate < 2.0 * bandwidth_hz {
            self.warnings.push(Warning::new(
                WarningKind::SampleRateBelowBandwidth,
                format!(
                    "the samples come at {rate:.4} Hz, below twice the derivative bandwidth \
                     ({bandwidth_hz} Hz): motion faster than {:.4} Hz is not in them",
                    rate / 2.0
                ),
            ));
        }
    }
}

/// Three-point bounds (velocity, acceleration) of one channel at step h: the central first
/// difference has weights (-1, 1)/(2h), norms 1/h and 1/(sqrt(2) h); the second difference
/// (1, -2, 1)/h^2, norms 4/h^2 and sqrt(6)/h^2. From rates, the acceleration is a first
/// difference.
fn three_point_bounds(e: SampleError, h: f64, from_rates: bool) -> (f64, f64) {
    let first = e.bound(1.0 / h, 1.0 / (2f64.sqrt() * h));
    let second = e.bound(4.0 / (h * h), 6f64.sqrt() / (h * h));
    if from_rates {
        (0.0, first)
    } else {
        (first, second)
    }
}

/// Each DOF column's resolution, found in the caller's units (where the rounding happened),
/// and the noise beyond it of the differentiated channel `x` (SI); `offset` is the first
/// column of the six, `angle_scale` radians per angle unit.
fn sample_errors(
    rows: &FlatRows,
    offset: usize,
    angle_scale: f64,
    (t, x): (&[f64], &[crate::ground::pose::Coords]),
    bandwidth_hz: f64,
    budget: &Budget,
    workers: &Workers,
) -> Result<[SampleError; 6]> {
    let sigma = smooth::noise(t, x, bandwidth_hz, budget, workers).map_err(|e| e.within("rows"))?;
    let mut column = Vec::with_capacity(rows.len());
    Ok(std::array::from_fn(|k| {
        column.clear();
        column.extend((0..rows.len()).map(|i| rows.row(i)[offset + k]));
        let si = if k >= 3 { angle_scale } else { 1.0 };
        let step = resolution::resolution(&column) * si;
        // Rounding that the motion dithers looks like white noise too: uniform on a step,
        // its median |error| is step/4, which the normal-scaled median (1.4826 of it) reads
        // as a deviation of 0.37 steps. Only what exceeds that is noise beyond the rounding,
        // which the bound already covers.
        let rounding = 1.4826 * step / 4.0;
        let beyond = (sigma[k] * sigma[k] - rounding * rounding).max(0.0).sqrt();
        SampleError {
            half_step: 0.5 * step,
            sigma: beyond,
        }
    }))
}

/// The median step between samples (s).
fn median_step(t: &[f64]) -> f64 {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    smooth::median(&mut steps)
}
