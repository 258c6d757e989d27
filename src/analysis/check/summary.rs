//! Per-leg and pose-level summaries of a check: the peak of every watched value and its
//! margin to the limit.

use serde::Serialize;
use utoipa::ToSchema;

/// A peak of a watched value, and its distance to the limit.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Peak {
    /// Largest value along the trajectory.
    pub value: f64,
    /// When it occurred (s).
    pub time_s: f64,
    /// The limit, when the value is limited.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit: Option<f64>,
    /// limit - value: negative when the limit is exceeded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

impl Peak {
    pub(super) fn new(value: f64, time_s: f64, limit: Option<f64>) -> Self {
        Self {
            value,
            time_s,
            limit,
            margin: limit.map(|l| l - value),
        }
    }
}

/// The part of the stroke a leg used (stroke = length - min_length, m).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StrokeUse {
    pub min_m: f64,
    pub min_time_s: f64,
    pub max_m: f64,
    pub max_time_s: f64,
    /// The usable range: [stroke_margin_retracted, stroke - stroke_margin_extended] (m).
    pub usable_min_m: f64,
    pub usable_max_m: f64,
    /// min_m - usable_min_m: negative when the leg went into the retracted margin.
    pub margin_retracted_m: f64,
    /// usable_max_m - max_m: negative when the leg went into the extended margin.
    pub margin_extended_m: f64,
}

/// Extremes and margins of one leg.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LegSummary {
    /// 1-based leg number.
    pub leg: usize,
    pub name: String,
    /// Driven (true) or passive (gas spring).
    pub actuated: bool,
    pub stroke: StrokeUse,
    /// |l'| (m/s).
    pub speed_m_s: Peak,
    /// |l''| (m/s^2).
    pub acceleration_m_s2: Peak,
    /// Angle between the leg and the base joint's reference axis (angle unit).
    pub base_joint_angle: Peak,
    /// Angle between the leg and the platform joint's reference axis (angle unit).
    pub platform_joint_angle: Peak,
}

/// The condition number along the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SingularitySummary {
    /// Largest 2-norm condition number of the scaled Jacobian found (an exact value; 1e12
    /// means numerically singular). Every other sample is proven, by a rigorous bound, to
    /// be below 1.001 times it (or below the limit).
    pub max_condition_number: f64,
    pub max_time_s: f64,
    pub limit: f64,
    /// Samples at which the exact value was computed; elsewhere a rigorous bound proved it
    /// below the limit and below 1.001 times the running maximum.
    pub exact_evaluations: usize,
}
