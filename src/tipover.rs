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

use crate::budget::Budget;
use crate::check::Dynamics;
use crate::dynamics::{self, DynamicsData, DynamicsModel};
use crate::error::{Error, Errors, Result};
use crate::hinges::{self, HingeData, HingeModel};
use crate::kinematics::{self, KinematicsData};
use crate::model::{Mobility, Platform};
use crate::pose::{Motion, euler_angles};

/// Bracketing step along a direction (deg).
pub const STEP_DEG: f64 = 2.0;
/// Bisection width at which a limit is reported (deg).
pub const TOLERANCE_DEG: f64 = 1e-6;

/// What the caller may choose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TipoverOptions {
    /// Yaw of the platform (deg), about which the tilt directions turn. Default 0.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Steady acceleration of the platform in B (m/s^2), e.g. a sustained onset cue.
    /// Default none.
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
    pub binding: Option<String>,
    /// The paper's alpha, beta, gamma at the limit (deg): per leg pair, the angle of its
    /// resultant force out of the platform plane along the triangle height (six legs only).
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
    /// For the operator, when the level attitude itself is infeasible (the paper's message).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operator_message: Option<String>,
    /// Balance evaluations made.
    pub evaluations: usize,
}

/// Everything one balance evaluation needs, with its workspaces (the Data).
pub struct Tipover<'a> {
    model: &'a Platform,
    dm: &'a DynamicsModel,
    hinges: Option<&'a HingeModel>,
    feet: Option<&'a HingeModel>,
    yaw: f64,
    accel: Vector3<f64>,
    kin: KinematicsData,
    dyn_data: DynamicsData,
    hinge_data: Option<HingeData>,
    feet_data: Option<HingeData>,
    evaluations: usize,
}

impl<'a> Tipover<'a> {
    pub fn new(model: &'a Platform, d: Dynamics<'a>, options: &TipoverOptions) -> Result<Self> {
        let dm = d.model;
        let mut e = Errors::default();
        e.bounded("tipover.yaw_deg", options.yaw_deg, 360.0, "deg");
        e.bounded3(
            "tipover.acceleration_m_s2",
            options.acceleration_m_s2,
            crate::ceilings::ACCELERATION_M_S2,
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
        let accel = Vector3::from(options.acceleration_m_s2);
        if !matches!(model.mobility, Mobility::Free) && accel.norm() > 0.0 {
            e.push(
                "tipover.acceleration_m_s2",
                "a pivoted platform cannot accelerate steadily: leave it zero",
            );
        }
        e.finish(())?;
        Ok(Self {
            model,
            dm,
            hinges: d.hinges,
            feet: d.feet,
            yaw: options.yaw_deg.to_radians(),
            accel,
            kin: KinematicsData::new(model),
            dyn_data: DynamicsData::new(model, dm),
            hinge_data: d.hinges.map(HingeData::new),
            feet_data: d.feet.map(HingeData::new),
            evaluations: 0,
        })
    }

    /// The attitude of tilt `theta` about direction `phi` (rad).
    fn rotation(&self, phi: f64, theta: f64) -> Matrix3<f64> {
        let axis = Unit::new_normalize(Vector3::new(phi.cos(), phi.sin(), 0.0));
        *(Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw)
            * Rotation3::from_axis_angle(&axis, theta))
        .matrix()
    }

    /// The balance at one tilt: None when every limit holds, else the first broken one.
    /// `detail`: name the binding constraint of an infeasible force program (a full solve
    /// with its least excess); otherwise a yes/no decision names only the program.
    pub fn evaluate(&mut self, phi: f64, theta: f64) -> Option<String> {
        self.evaluate_with(phi, theta, true)
    }

    fn evaluate_with(&mut self, phi: f64, theta: f64, detail: bool) -> Option<String> {
        self.evaluations += 1;
        let model = self.model;
        let r = self.rotation(phi, theta);
        let [roll, pitch, yaw] = euler_angles(&r);
        let mut q = model.neutral;
        q[3] = roll;
        q[4] = pitch;
        q[5] = yaw;
        let mut m: Motion = model.motion(&q, &[0.0; 6], &[0.0; 6]);
        m.acceleration += self.accel;
        kinematics::inverse(model, &m, &mut self.kin);
        if let Some(b) = self.kinematic_limit() {
            return Some(b);
        }
        let kappa = kinematics::condition_number(model, &m, &mut self.kin);
        if !(kappa <= model.singularity_limit) {
            return Some(format!(
                "singularity (condition number {} > {})",
                crate::conditioning::format(kappa),
                model.singularity_limit
            ));
        }
        if dynamics::inverse(model, self.dm, &m, &self.kin, &mut self.dyn_data).is_err() {
            return Some("singular force system".into());
        }
        if detail {
            let o = dynamics::distribute(model, self.dm, &self.kin, &mut self.dyn_data);
            if !o.status.feasible() {
                return Some(match o.binding {
                    Some(c) if o.status.infeasible() => {
                        format!("actuator force: {}", self.dm.program.describe(c))
                    }
                    _ => format!("force solver {}", o.status.label()),
                });
            }
        } else {
            let s = dynamics::decide(model, self.dm, &self.kin, &mut self.dyn_data);
            if !s.feasible() {
                return Some(format!("actuator force ({})", s.label()));
            }
        }
        if let (Some(hm), Some(hd)) = (self.hinges, self.hinge_data.as_mut()) {
            let w = dynamics::body_wrench(&hm.payload, &self.dm.gravity, &self.dm.external, &m);
            if let Some(b) = support(hm, &w, &m.rotation, &hm.payload.com, hd, detail, "") {
                return Some(b);
            }
        }
        if let (Some(feet), Some(fd)) = (self.feet, self.feet_data.as_mut()) {
            let (w, _, com) =
                dynamics::machine_wrench(model, self.dm, &self.dm.external, &m, &self.kin);
            let b = support(
                feet,
                &w,
                &Matrix3::identity(),
                &com,
                fd,
                detail,
                "machine on its feet: ",
            );
            if let Some(b) = b {
                return Some(b);
            }
        }
        None
    }

    /// The first leg outside its usable stroke or joint-angle limits.
    fn kinematic_limit(&self) -> Option<String> {
        for (leg, s) in self.model.legs.iter().zip(&self.kin.legs) {
            let stroke = s.length - leg.min_length_m;
            let (lo, hi) = leg.usable_stroke_m();
            if stroke < lo {
                return Some(format!("leg {} stroke (retracted end)", leg.name));
            }
            if stroke > hi {
                return Some(format!("leg {} stroke (extended end)", leg.name));
            }
            for (joint, cos, what) in [
                (&leg.base_joint, s.cos_base, "base"),
                (&leg.platform_joint, s.cos_platform, "platform"),
            ] {
                if let Some(max) = joint.max_angle_rad {
                    if cos < max.cos() {
                        return Some(format!("leg {} {what} joint angle", leg.name));
                    }
                }
            }
        }
        None
    }

    /// The limit along direction `phi` (rad), given the level answer.
    fn direction(&mut self, phi: f64, level: &Option<String>, max_tilt: f64) -> DirectionLimit {
        let mut out = DirectionLimit {
            direction_deg: phi.to_degrees(),
            status: LimitStatus::InfeasibleLevel,
            limit_deg: None,
            binding: level.clone(),
            pair_reaction_angles_deg: None,
        };
        if level.is_some() {
            return out;
        }
        let step = STEP_DEG.to_radians();
        let (mut lo, mut hi) = (0.0, None);
        let mut binding = None;
        while hi.is_none() && lo < max_tilt {
            let next = (lo + step).min(max_tilt);
            match self.evaluate_with(phi, next, false) {
                None => lo = next,
                Some(b) => {
                    hi = Some(next);
                    binding = Some(b);
                }
            }
        }
        let Some(mut hi) = hi else {
            out.status = LimitStatus::NotReached;
            out.binding = None;
            return out;
        };
        let bracket_end = hi;
        while (hi - lo).to_degrees() > TOLERANCE_DEG {
            let mid = 0.5 * (lo + hi);
            match self.evaluate_with(phi, mid, false) {
                None => lo = mid,
                Some(_) => hi = mid,
            }
        }
        // Name what binds just past the limit. Right at the boundary a solver may stop
        // undecided (counted as lost): then the reason found at the bracket's end stands.
        let coarse = binding.take();
        let named = self.evaluate_with(phi, hi, true);
        binding = match named {
            Some(b) if !b.contains("solver") => Some(b),
            _ => match self.evaluate_with(phi, bracket_end, true) {
                Some(b) => Some(b),
                None => coarse,
            },
        };
        // Leave the workspaces at the feasible side for the pair angles.
        self.evaluate(phi, lo);
        out.status = LimitStatus::Limited;
        out.limit_deg = Some(lo.to_degrees());
        out.binding = binding;
        out.pair_reaction_angles_deg = self.pair_angles(phi, lo);
        out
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
            let f = self.kin.legs[a].unit * self.dyn_data.forces[a]
                + self.kin.legs[b].unit * self.dyn_data.forces[b];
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
            evaluations: self.evaluations,
        })
    }
}

/// The supports' balance: None when they hold, else what gives way (`prefix` names the
/// body: the payload's hinges or the machine's feet).
fn support(
    hm: &HingeModel,
    w: &nalgebra::Vector6<f64>,
    r: &Matrix3<f64>,
    com: &Vector3<f64>,
    d: &mut HingeData,
    detail: bool,
    prefix: &str,
) -> Option<String> {
    if !detail {
        let s = hinges::decide(hm, w, r, d);
        return (!s.feasible()).then(|| format!("{prefix}supports ({})", s.label()));
    }
    let o = hinges::balance(hm, w, r, com, d);
    if o.status.feasible() {
        return None;
    }
    Some(match o.binding {
        Some(c) if o.status.infeasible() => {
            format!("{prefix}{}", hinges::describe(hm, c, &d.program.x))
        }
        _ => format!("{prefix}support solver {}", o.status.label()),
    })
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

/// Tip-over limits of a platform with its dynamics and optional payload hinges and feet.
pub fn limits(
    model: &Platform,
    d: Dynamics,
    options: &TipoverOptions,
    budget: &Budget,
) -> Result<TipoverReport> {
    if d.model.body.mass_kg <= 0.0 {
        return Err(Error::invalid(
            "dynamics.payload",
            "tip-over limits need a payload (or a platform body) with mass",
        ));
    }
    let mut t = Tipover::new(model, d, options)?;
    t.run(options, budget)
}

#[cfg(test)]
mod tests;
