//! Tip-over limit angles (BRIEF section 7, flight-simulator-stable-equilibrium): for a payload
//! at a yaw and a steady acceleration, the largest tilt in each direction at which the
//! quasi-static balance stays feasible with every leg stroke, joint angle, singularity,
//! actuator force and hinge limit met.
//!
//! A tilt of theta about the horizontal axis u(phi) = (cos phi, sin phi, 0) of the yawed
//! platform is R = Rz(yaw) Rot(u, theta): phi = 0 is roll, 90 deg pitch, 180 deg negative
//! roll, 270 deg negative pitch. Along each direction the first infeasible tilt is bracketed
//! by steps of `STEP_DEG` and then bisected to `TOLERANCE_DEG`, so the limit is exact to that
//! tolerance wherever feasibility is lost once along the ray (not a grid answer).
//!
//! At each limit the paper's alpha, beta, gamma are given for a six-legged platform: the
//! angle between each leg pair's resultant force on the platform and the height of the
//! joint triangle through that pair, measured out of the platform plane (90 deg: the
//! resultant is normal to the platform).

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::ground::budget::Budget;
use crate::ground::error::{Error, Errors, Result};
use crate::ground::pose::euler_angles;
use crate::model::{Mobility, Platform};
use crate::physics::machine::Machine;
pub use crate::physics::state::{Binding, BindingReport, Held};
use crate::physics::statics::Statics;

/// Bracketing step along a direction (deg).
pub(crate) const STEP_DEG: f64 = 2.0;
/// Bisection width at which a limit is reported (deg).
pub(crate) const TOLERANCE_DEG: f64 = 1e-6;

/// What the caller may choose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TipoverOptions {
    /// Yaw of the platform (deg), about which the tilt directions turn. Default 0.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Steady acceleration of the platform in B (m/s^2), e.g. a sustained onset cue.
    /// Default none.
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default)]
    pub acceleration_m_s2: [f64; 3],
    /// Number of tilt directions in the sweep, evenly spread (4 to 360). Default 72.
    #[serde(default = "default_directions")]
    pub directions: usize,
    /// Largest tilt searched (deg, up to 89). Default 60.
    #[serde(default = "default_max_tilt")]
    pub max_tilt_deg: f64,
}

fn default_directions() -> usize {
    72
}

fn default_max_tilt() -> f64 {
    60.0
}

impl Default for TipoverOptions {
    fn default() -> Self {
        Self {
            yaw_deg: 0.0,
            acceleration_m_s2: [0.0; 3],
            directions: default_directions(),
            max_tilt_deg: default_max_tilt(),
        }
    }
}

/// How the search along one direction ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LimitStatus {
    /// Feasibility is lost at `limit_deg`, for the reason in `binding`.
    Limited,
    /// Feasible all the way to `max_tilt_deg`: no limit in the searched range.
    NotReached,
    /// Infeasible already at zero tilt.
    InfeasibleLevel,
}

/// The limit along one tilt direction.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DirectionLimit {
    /// Direction of the tilt axis from the yawed platform's x axis (deg): 0 roll, 90 pitch.
    pub direction_deg: f64,
    pub status: LimitStatus,
    /// Largest feasible tilt (deg), for `limited`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit_deg: Option<f64>,
    /// The constraint that is lost first past the limit (or at zero tilt).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<BindingReport>,
    /// The pair reaction angles alpha, beta, gamma at the limit (deg): per leg pair, the
    /// angle of its resultant force out of the platform plane along the triangle height
    /// (six legs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pair_reaction_angles_deg: Option<Vec<f64>>,
}

/// The tip-over limits of a payload.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TipoverReport {
    pub yaw_deg: f64,
    pub acceleration_m_s2: [f64; 3],
    pub max_tilt_deg: f64,
    pub roll_positive: DirectionLimit,
    pub roll_negative: DirectionLimit,
    pub pitch_positive: DirectionLimit,
    pub pitch_negative: DirectionLimit,
    /// Every direction of the sweep.
    pub sweep: Vec<DirectionLimit>,
    /// The smallest limit over the sweep (deg) and its direction; absent when none limited.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub least_limit_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub least_limit_direction_deg: Option<f64>,
    /// For the operator, when the level attitude itself is infeasible.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operator_message: Option<String>,
    /// Balance evaluations made.
    pub evaluations: usize,
}

/// The tilt search: the static balance of a pose, turned by a yaw and tilted per direction.
pub struct Tipover<'a> {
    statics: Statics<'a>,
    model: &'a Platform,
    yaw: f64,
    accel: Vector3<f64>,
}

/// The options checked (the caller's fields under `tipover`).
fn validate(model: &Platform, options: &TipoverOptions) -> Result<()> {
    let mut e = Errors::default();
    e.bounded("tipover.yaw_deg", options.yaw_deg, 360.0, "deg");
    e.bounded3(
        "tipover.acceleration_m_s2",
        options.acceleration_m_s2,
        crate::ground::ceilings::ACCELERATION_M_S2,
        "m/s^2",
    );
    if !(4..=360).contains(&options.directions) {
        e.push(
            "tipover.directions",
            format!("must be 4 to 360, got {}", options.directions),
        );
    }
    if !(options.max_tilt_deg > 0.0 && options.max_tilt_deg <= 89.0) {
        e.push(
            "tipover.max_tilt_deg",
            format!("must be in (0, 89], got {}", options.max_tilt_deg),
        );
    }
    if !matches!(model.mobility, Mobility::Free)
        && Vector3::from(options.acceleration_m_s2).norm() > 0.0
    {
        e.push(
            "tipover.acceleration_m_s2",
            "a pivoted platform cannot accelerate steadily: leave it zero",
        );
    }
    e.finish(())
}

impl<'a> Tipover<'a> {
    /// The search for `machine` (which must have dynamics) with `options`.
    pub fn new(machine: &'a Machine, options: &TipoverOptions) -> Result<Self> {
        let model: &'a Platform = &machine.platform;
        if machine.dynamics.is_none() {
            return Err(Error::invalid(
                "dynamics.payload",
                "tip-over limits need a payload (or a platform body) with mass",
            ));
        }
        validate(model, options)?;
        Ok(Self {
            statics: Statics::new(machine),
            model,
            yaw: options.yaw_deg.to_radians(),
            accel: Vector3::from(options.acceleration_m_s2),
        })
    }

    /// The attitude of tilt `theta` about direction `phi` (rad).
    fn rotation(&self, phi: f64, theta: f64) -> Matrix3<f64> {
        let axis = Unit::new_normalize(Vector3::new(phi.cos(), phi.sin(), 0.0));
        *(Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw)
            * Rotation3::from_axis_angle(&axis, theta))
        .matrix()
    }

    /// The balance at one tilt: None when every limit holds, else the first broken one,
    /// named in detail (a full solve of an infeasible program, with its least excess).
    pub(crate) fn evaluate(&mut self, phi: f64, theta: f64) -> Option<Binding> {
        self.evaluate_with(phi, theta, true)
    }

    /// `evaluate`; without `detail` a yes/no decision names only the program.
    fn evaluate_with(&mut self, phi: f64, theta: f64, detail: bool) -> Option<Binding> {
        let [roll, pitch, yaw] = euler_angles(&self.rotation(phi, theta));
        let mut q = self.model.neutral;
        q[3] = roll;
        q[4] = pitch;
        q[5] = yaw;
        let a = [self.accel.x, self.accel.y, self.accel.z, 0.0, 0.0, 0.0];
        self.statics.evaluate(&q, &a, detail)
    }

    /// The limit along direction `phi` (rad), given the level answer.
    fn direction(&mut self, phi: f64, level: &Option<Binding>, max_tilt: f64) -> DirectionLimit {
        let mut out = DirectionLimit {
            direction_deg: phi.to_degrees(),
            status: LimitStatus::InfeasibleLevel,
            limit_deg: None,
            binding: level.as_ref().map(BindingReport::from),
            pair_reaction_angles_deg: None,
        };
        if level.is_some() {
            return out;
        }
        let Some((lo, hi, coarse)) = self.bracket(phi, max_tilt) else {
            out.status = LimitStatus::NotReached;
            out.binding = None;
            return out;
        };
        let bracket_end = hi;
        let (lo, hi) = self.bisect(phi, lo, hi);
        // Name what binds just past the limit. Right at the boundary a solver may stop
        // undecided (counted as lost): then the reason found at the bracket's end stands.
        let binding = match self.evaluate(phi, hi) {
            Some(b) if !b.is_solver() => Some(b),
            _ => self.evaluate(phi, bracket_end).or(Some(coarse)),
        };
        // Leave the workspaces at the feasible side for the pair angles.
        self.evaluate(phi, lo);
        out.status = LimitStatus::Limited;
        out.limit_deg = Some(lo.to_degrees());
        out.binding = binding.as_ref().map(BindingReport::from);
        out.pair_reaction_angles_deg = self.pair_angles(phi, lo);
        out
    }

    /// The first infeasible tilt along `phi` by steps of `STEP_DEG`: (last feasible, first
    /// infeasible, why), or None when feasible up to `max_tilt`.
    fn bracket(&mut self, phi: f64, max_tilt: f64) -> Option<(f64, f64, Binding)> {
        let step = STEP_DEG.to_radians();
        let mut lo = 0.0;
        while lo < max_tilt {
            let next = (lo + step).min(max_tilt);
            match self.evaluate_with(phi, next, false) {
                None => lo = next,
                Some(b) => return Some((lo, next, b)),
            }
        }
        None
    }

    /// Bisection of [lo, hi] (feasible, infeasible) to `TOLERANCE_DEG`.
    fn bisect(&mut self, phi: f64, mut lo: f64, mut hi: f64) -> (f64, f64) {
        while (hi - lo).to_degrees() > TOLERANCE_DEG {
            let mid = 0.5 * (lo + hi);
            match self.evaluate_with(phi, mid, false) {
                None => lo = mid,
                Some(_) => hi = mid,
            }
        }
        (lo, hi)
    }

    /// The paper's alpha, beta, gamma at the last evaluated pose (module doc).
    fn pair_angles(&self, phi: f64, theta: f64) -> Option<Vec<f64>> {
        let model = self.model;
        if model.actuated.len() != 6 {
            return None;
        }
        let r = self.rotation(phi, theta);
        let n = r * Vector3::z();
        let centroid = model
            .actuated
            .iter()
            .map(|&i| model.legs[i].platform)
            .sum::<Vector3<f64>>()
            / 6.0;
        let mut angles = Vec::with_capacity(3);
        for (a, b) in pairs(model) {
            let (kin, forces) = (self.statics.kinematics(), self.statics.forces());
            let f = kin.legs[a].unit * forces[a] + kin.legs[b].unit * forces[b];
            let vertex = (model.legs[a].platform + model.legs[b].platform) / 2.0;
            let h = r * (centroid - vertex);
            let h = (h - n * n.dot(&h)).try_normalize(1e-12)?;
            angles.push(f.dot(&n).atan2(f.dot(&h)).to_degrees());
        }
        Some(angles)
    }

    /// The whole report; stops when `budget` runs out (checked per direction: about half a
    /// millisecond of work).
    pub fn run(&mut self, options: &TipoverOptions, budget: &Budget) -> Result<TipoverReport> {
        let level = self.evaluate(0.0, 0.0);
        let max_tilt = options.max_tilt_deg.to_radians();
        let mut sweep = Vec::with_capacity(options.directions);
        for k in 0..options.directions {
            budget.check()?;
            let phi = std::f64::consts::TAU * k as f64 / options.directions as f64;
            sweep.push(self.direction(phi, &level, max_tilt));
        }
        let mut axis = |deg: f64| {
            let phi = deg.to_radians();
            sweep
                .iter()
                .find(|d| (d.direction_deg - deg).abs() < 1e-9)
                .cloned()
                .unwrap_or_else(|| self.direction(phi, &level, max_tilt))
        };
        let (rp, pp, rn, pn) = (axis(0.0), axis(90.0), axis(180.0), axis(270.0));
        let least = sweep
            .iter()
            .filter_map(|d| d.limit_deg.map(|l| (l, d.direction_deg)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let operator_message = level.as_ref().map(|b| {
            format!(
                "The parameters you have given bring the dynamic system out of the state of \
                 stable equilibrium ({b} at zero tilt). Please specify a different range of \
                 control parameters."
            )
        });
        Ok(TipoverReport {
            yaw_deg: options.yaw_deg,
            acceleration_m_s2: options.acceleration_m_s2,
            max_tilt_deg: options.max_tilt_deg,
            roll_positive: rp,
            roll_negative: rn,
            pitch_positive: pp,
            pitch_negative: pn,
            sweep,
            least_limit_deg: least.map(|l| l.0),
            least_limit_direction_deg: least.map(|l| l.1),
            operator_message,
            evaluations: self.statics.evaluations,
        })
    }
}

/// Six actuated legs paired by nearest platform joints (the legs that meet at one upper hinge).
fn pairs(model: &Platform) -> Vec<(usize, usize)> {
    let mut left: Vec<usize> = model.actuated.clone();
    let mut out = Vec::new();
    while let Some(a) = left.pop() {
        let pa = model.legs[a].platform;
        let (k, _) = left
            .iter()
            .enumerate()
            .map(|(k, &b)| (k, (model.legs[b].platform - pa).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .expect("six legs pair up");
        let b = left.remove(k);
        out.push((a.min(b), a.max(b)));
    }
    out.sort();
    out
}

/// Tip-over limits of a machine with its dynamics and optional payload hinges and feet.
pub fn limits(
    machine: &Machine,
    options: &TipoverOptions,
    budget: &Budget,
) -> Result<TipoverReport> {
    if machine
        .dynamics
        .as_ref()
        .is_none_or(|d| d.body.mass_kg <= 0.0)
    {
        return Err(Error::invalid(
            "dynamics.payload",
            "tip-over limits need a payload (or a platform body) with mass",
        ));
    }
    Tipover::new(machine, options)?.run(options, budget)
}

#[cfg(test)]
mod tests;
