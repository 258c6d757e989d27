//! The report's `derivatives` section: how the rates and accelerations were obtained and
//! the error the samples' resolution and noise leave in them, per DOF and per leg, with the
//! warnings that follow (a limit within reach of the noise, a noise-dominated estimate).

use serde::Serialize;
use utoipa::ToSchema;

use super::summary::LegSummary;
use crate::description::{AngleUnit, DerivativeMethod};
use crate::ground::pose::{Coords, Dof};
use crate::ground::warning::{Warning, WarningKind};
use crate::model::Platform;
use crate::model::kinematics::{self, KinematicsData};
use crate::trajectory::{DerivativeEstimate, DerivativeSource, Trajectory};

/// A limit this many noise floors or fewer from a peak is warned about.
const NEAR_FLOORS: f64 = 2.0;
/// Step (m, rad) of the central differences that give dl/dq at the neutral pose.
const FD_STEP: f64 = 1e-6;

/// How the rates and accelerations were obtained, and what error they may carry.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DerivativesReport {
    pub source: DerivativeSource,
    /// For estimated derivatives: the method used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<DerivativeMethod>,
    /// The smooth method's cutoff (Hz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bandwidth_hz: Option<f64>,
    /// Median step between samples (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_s: Option<f64>,
    /// Per DOF, in the trajectory's units (m, and the angle unit).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub dofs: Vec<DofDerivatives>,
    /// Per leg: the DOF floors through the legs' lengths at the neutral pose.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub legs: Vec<LegDerivatives>,
    /// The legs whose three-point accelerations the samples' rounding swamps (their
    /// three-point floor above their peak): why the smooth method is needed here. When the
    /// request asked for three-point differences this is the `three_point_noise_dominated`
    /// warning instead.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub three_point_noise_dominated: Vec<String>,
    /// The request asked for three-point differences (`method` may be three-point for too
    /// few samples too).
    #[serde(skip)]
    three_point_requested: bool,
}

/// One DOF's estimate. Units: `unit` for positions (m or the angle unit), per s and per s^2
/// for the rates and accelerations.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DofDerivatives {
    pub dof: Dof,
    pub unit: String,
    /// Step the samples are rounded to (of the rates, in unit/s, when the rows carry
    /// rates); 0 when none was found.
    pub resolution: f64,
    /// Deviation of white noise beyond the rounding.
    pub noise: f64,
    /// Bound on the acceleration error the resolution and noise leave, median over the
    /// samples (unit/s^2).
    pub acceleration_noise_floor: f64,
    /// Its largest value, within half a window of either end (unit/s^2).
    pub acceleration_noise_floor_max: f64,
    /// The same bound for three-point differences (unit/s^2).
    pub three_point_acceleration_noise_floor: f64,
    /// Mean width of the windows used (s), for the smooth method.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_window_s: Option<f64>,
}

/// One leg's acceleration error bounds (m/s^2): sum_k |dl/dq_k| floor_k.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LegDerivatives {
    pub leg: usize,
    pub name: String,
    pub acceleration_noise_floor_m_s2: f64,
    pub three_point_acceleration_noise_floor_m_s2: f64,
}

impl DerivativesReport {
    /// The section for `tr` on `model`, angles per `unit`.
    pub(super) fn new(model: &Platform, tr: &Trajectory, unit: AngleUnit) -> Self {
        let source = tr.derivatives.unwrap_or(DerivativeSource::Given);
        let Some(e) = &tr.estimate else {
            return Self {
                source,
                method: None,
                bandwidth_hz: None,
                step_s: None,
                dofs: Vec::new(),
                legs: Vec::new(),
                three_point_noise_dominated: Vec::new(),
                three_point_requested: false,
            };
        };
        let jac = length_gradients(model);
        let legs = model
            .legs
            .iter()
            .zip(&jac)
            .enumerate()
            .map(|(i, (leg, g))| LegDerivatives {
                leg: i + 1,
                name: leg.name.clone(),
                acceleration_noise_floor_m_s2: through(g, e, |d| d.acceleration_floor),
                three_point_acceleration_noise_floor_m_s2: through(g, e, |d| d.three_point_floor),
            })
            .collect();
        Self {
            source,
            method: Some(e.method),
            bandwidth_hz: e.bandwidth_hz,
            step_s: Some(e.step_s),
            dofs: dof_rows(e, unit),
            legs,
            three_point_noise_dominated: Vec::new(),
            three_point_requested: e.requested == DerivativeMethod::ThreePoint,
        }
    }

    /// A limit within reach of the noise, and an estimate the noise swamped; the legs where
    /// a method not used would have been swamped go in `three_point_noise_dominated`.
    pub(super) fn warnings(&mut self, legs: &[LegSummary]) -> Vec<Warning> {
        let mut out = Vec::new();
        for (l, s) in self.legs.iter().zip(legs) {
            let a = &s.acceleration_m_s2;
            let floor = l.acceleration_noise_floor_m_s2;
            if let Some(limit) = a.limit
                && floor > 0.0
                && (a.value - limit).abs() <= NEAR_FLOORS * floor
            {
                out.push(Warning::new(
                    WarningKind::AccelerationNearNoiseFloor,
                    format!(
                        "{}: peak acceleration {:.3} m/s^2 is within {NEAR_FLOORS} noise floors \
                         ({floor:.3} m/s^2) of its limit {limit} m/s^2: the verdict on it rests \
                         on the samples' resolution; export more decimals",
                        s.name, a.value
                    ),
                ));
            }
        }
        self.three_point_noise_dominated = self
            .legs
            .iter()
            .zip(legs)
            .filter(|(l, s)| {
                l.three_point_acceleration_noise_floor_m_s2 > s.acceleration_m_s2.value
            })
            .map(|(_, s)| s.name.clone())
            .collect();
        if self.three_point_requested
            && let Some(w) = self.noise_dominated(legs)
        {
            out.push(w);
            self.three_point_noise_dominated.clear();
        }
        out
    }

    /// The leg whose three-point floor most exceeds its peak acceleration, if any does.
    fn noise_dominated(&self, legs: &[LegSummary]) -> Option<Warning> {
        let (l, s) = self
            .legs
            .iter()
            .zip(legs)
            .filter(|(l, s)| {
                l.three_point_acceleration_noise_floor_m_s2 > s.acceleration_m_s2.value
            })
            .max_by(|a, b| {
                let r = |(l, s): &(&LegDerivatives, &LegSummary)| {
                    l.three_point_acceleration_noise_floor_m_s2
                        / s.acceleration_m_s2.value.max(1e-12)
                };
                r(a).total_cmp(&r(b))
            })?;
        let floor = l.three_point_acceleration_noise_floor_m_s2;
        let peak = s.acceleration_m_s2.value;
        let message = format!(
            "{}: the three-point accelerations are noise: their noise floor {floor:.3} m/s^2 \
             exceeds the peak {peak:.3} m/s^2; use derivatives.method smooth",
            s.name
        );
        Some(Warning::new(WarningKind::ThreePointNoiseDominated, message))
    }
}

/// The per-DOF rows in the caller's units.
fn dof_rows(e: &DerivativeEstimate, unit: AngleUnit) -> Vec<DofDerivatives> {
    Dof::ALL
        .iter()
        .enumerate()
        .map(|(k, &dof)| {
            let d = &e.dofs[k];
            let (per, label) = if k >= 3 {
                (1.0 / unit.to_rad(), unit.label())
            } else {
                (1.0, "m")
            };
            DofDerivatives {
                dof,
                unit: label.to_string(),
                resolution: d.resolution * per,
                noise: d.noise * per,
                acceleration_noise_floor: d.acceleration_floor * per,
                acceleration_noise_floor_max: d.acceleration_floor_max * per,
                three_point_acceleration_noise_floor: d.three_point_floor * per,
                mean_window_s: (d.mean_window_s > 0.0).then_some(d.mean_window_s),
            }
        })
        .collect()
}

/// sum_k |g_k| f(dof k): a DOF bound carried to a leg length (triangle inequality).
fn through(
    g: &Coords,
    e: &DerivativeEstimate,
    f: impl Fn(&crate::trajectory::DofEstimate) -> f64,
) -> f64 {
    (0..6).map(|k| g[k].abs() * f(&e.dofs[k])).sum()
}

/// dl_i/dq_k at the neutral pose, by central differences of the inverse kinematics.
fn length_gradients(model: &Platform) -> Vec<Coords> {
    let mut data = KinematicsData::new(model);
    let zero = [0.0; 6];
    let mut lengths = |q: &Coords| -> Vec<f64> {
        kinematics::inverse(model, &model.motion(q, &zero, &zero), &mut data);
        data.legs.iter().map(|s| s.length).collect()
    };
    let mut g = vec![[0.0; 6]; model.legs.len()];
    for k in 0..6 {
        let (mut lo, mut hi) = (model.neutral, model.neutral);
        lo[k] -= FD_STEP;
        hi[k] += FD_STEP;
        let (a, b) = (lengths(&lo), lengths(&hi));
        for i in 0..g.len() {
            g[i][k] = (b[i] - a[i]) / (2.0 * FD_STEP);
        }
    }
    g
}
