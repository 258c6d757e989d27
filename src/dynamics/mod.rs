//! Inverse dynamics (BRIEF section 4): the actuator forces that realise a motion, with the
//! platform and payload as one rigid body, each leg as two bodies (cylinder about the base
//! joint, rod about the platform joint, no spin about the leg axis), gas-spring legs whose
//! force follows from the pose, friction, gravity and an external wrench.
//!
//! Virtual power (Tsai 2000, BRIEF section 4): for every platform twist xi = [v; omega],
//! sum_i f_i l'_i = W . xi, so J^T f = W with W the wrench the motion needs at P's origin:
//! the platform body's Newton-Euler wrench plus, per leg, the force F_i at its platform joint
//! whose power F_i . v_pi equals the leg bodies' inertial and gravity power. With
//! omega_i = u x v_pi / l and u' = omega_i x u (no spin):
//!   F_i = (1/l) (1 - u u^T) (d_1 m_1 A_1 + (l - d_2) m_2 A_2) + u (u . m_2 A_2) + (I_t / l) alpha_i x u
//! where A_k = a_k - g are the bodies' centre-of-mass accelerations less gravity and I_t the
//! two transverse inertias summed. Passive legs move to the right-hand side; a pivot's
//! reactions join the unknowns (three forces, and for a universal joint the torque about
//! its cross axis). The unknowns (actuated legs and reactions, n >= 6) form a
//! `feasibility::ForceProgram`: a square system is solved directly, a redundant one by the
//! capacity-weighted least squares, and `distribute` enforces the capacities (BRIEF section 6).

pub mod body;
mod gas;
pub mod payloads;

use nalgebra::{Matrix3, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

pub use body::{Body, BodyDescription};
pub use gas::{GasGroup, Precharge, precharge};

use crate::description::{ActuatorDescription, PivotKind};
use crate::error::{Error, Errors, Result};
use crate::feasibility::{ForceData, ForceProgram, Outcome, Unknown};
use crate::kinematics::KinematicsData;
use crate::model::{Mobility, Platform};
use crate::pose::Motion;

/// Standard gravity (m/s^2), along -z of B.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// A constant wrench on the payload.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchDescription {
    /// Force in B (N).
    #[serde(default)]
    pub force_n: [f64; 3],
    /// Moment in B (N m), besides the force's own moment.
    #[serde(default)]
    pub moment_n_m: [f64; 3],
    /// Point of application in P (m).
    #[serde(default)]
    pub point_m: [f64; 3],
}

/// A wrench on the payload that changes along the trajectory (e.g. measured machining
/// forces): linear between its samples, held beyond its ends. In B, applied at `point_m`
/// in P.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchSeries {
    /// Strictly increasing times (s), on the trajectory's clock.
    pub time_s: Vec<f64>,
    /// Force per time (N).
    pub force_n: Vec<[f64; 3]>,
    /// Moment per time (N m), besides the force's own; empty for none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub moment_n_m: Vec<[f64; 3]>,
    /// Point of application in P (m).
    #[serde(default)]
    pub point_m: [f64; 3],
}

impl WrenchDescription {
    /// Every component finite and within the ceilings (force, moment, position).
    pub fn validate(&self, field: &str, e: &mut Errors) {
        use crate::ceilings as c;
        e.bounded3(&format!("{field}.force_n"), self.force_n, c::FORCE_N, "N");
        e.bounded3(
            &format!("{field}.moment_n_m"),
            self.moment_n_m,
            c::MOMENT_N_M,
            "N m",
        );
        e.bounded3(
            &format!("{field}.point_m"),
            self.point_m,
            c::POSITION_M,
            "m",
        );
    }
}

impl WrenchSeries {
    /// Check lengths, order and values; at most `max` samples.
    pub fn validate(&self, field: &str, max: usize) -> Result<()> {
        let n = self.time_s.len();
        if n > max {
            return Err(Error::TooLarge(crate::FieldError::new(
                format!("{field}.time_s"),
                format!("{n} samples is more than the limit of {max}"),
            )));
        }
        let mut e = Errors::default();
        if n == 0 {
            e.push(format!("{field}.time_s"), "needs at least one sample");
        }
        if self.force_n.len() != n {
            e.push(
                format!("{field}.force_n"),
                format!("needs one force per time: {} for {n}", self.force_n.len()),
            );
        }
        if !self.moment_n_m.is_empty() && self.moment_n_m.len() != n {
            e.push(
                format!("{field}.moment_n_m"),
                format!(
                    "needs one moment per time, or none: {} for {n}",
                    self.moment_n_m.len()
                ),
            );
        }
        use crate::ceilings as c;
        e.bounded3(
            &format!("{field}.point_m"),
            self.point_m,
            c::POSITION_M,
            "m",
        );
        for (i, t) in self.time_s.iter().enumerate() {
            let f = format!("{field}.time_s[{i}]");
            if !e.bounded(&f, *t, c::TIME_S, "s") {
                break;
            }
            if i > 0 && !(*t > self.time_s[i - 1]) {
                e.push(f, format!("times must strictly increase, got {t}"));
                break;
            }
        }
        for (name, v, ceiling, unit) in [
            ("force_n", &self.force_n, c::FORCE_N, "N"),
            ("moment_n_m", &self.moment_n_m, c::MOMENT_N_M, "N m"),
        ] {
            // The first bad sample is enough to name.
            let before = e.len();
            for (i, x) in v.iter().enumerate() {
                if !e.bounded3(&format!("{field}.{name}[{i}]"), *x, ceiling, unit)
                    || e.len() > before
                {
                    break;
                }
            }
        }
        e.finish(())
    }

    /// The wrench at time `t`; `cursor` remembers the last interval (times come in order).
    #[inline]
    pub fn at(&self, t: f64, cursor: &mut usize) -> WrenchDescription {
        let n = self.time_s.len();
        if *cursor >= n || self.time_s[*cursor] > t {
            *cursor = 0;
        }
        while *cursor + 1 < n && self.time_s[*cursor + 1] <= t {
            *cursor += 1;
        }
        let k = *cursor;
        let (wt, k1) = if k + 1 < n && t > self.time_s[k] {
            (
                (t - self.time_s[k]) / (self.time_s[k + 1] - self.time_s[k]),
                k + 1,
            )
        } else {
            (0.0, k)
        };
        let lerp = |v: &[[f64; 3]]| -> [f64; 3] {
            if v.is_empty() {
                return [0.0; 3];
            }
            std::array::from_fn(|j| v[k][j] + wt * (v[k1][j] - v[k][j]))
        };
        WrenchDescription {
            force_n: lerp(&self.force_n),
            moment_n_m: lerp(&self.moment_n_m),
            point_m: self.point_m,
        }
    }
}

/// Mass properties of a leg, ready for the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegInertia {
    pub cylinder_mass_kg: f64,
    /// Cylinder centre of mass from the base joint (m).
    pub cylinder_com_m: f64,
    pub rod_mass_kg: f64,
    /// Rod centre of mass from the platform joint (m).
    pub rod_com_m: f64,
    /// Sum of the two transverse inertias about their centres of mass (kg m^2).
    pub transverse_kg_m2: f64,
}

/// F = coulomb tanh(l'/smoothing) + viscous l'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    pub coulomb_n: f64,
    pub viscous_n_s_m: f64,
    pub smoothing_m_s: f64,
}

impl Friction {
    /// Friction force opposing the rate `rate` (N, positive for an extending leg).
    pub fn force(&self, rate: f64) -> f64 {
        self.coulomb_n * (rate / self.smoothing_m_s).tanh() + self.viscous_n_s_m * rate
    }
}

/// What the dynamics needs besides the kinematic model: immutable, built once per call.
#[derive(Debug, Clone)]
pub struct DynamicsModel {
    /// Platform and payload as one body, in P.
    pub body: Body,
    /// The payload alone (what its hinges hold), in P.
    pub payload: Body,
    /// The fixed base (in B), when the platform describes its supports.
    pub base: Body,
    /// Gravity in B (m/s^2).
    pub gravity: Vector3<f64>,
    pub external: WrenchDescription,
    /// A wrench that changes along the trajectory, instead of `external` (checks only).
    pub external_series: Option<WrenchSeries>,
    /// Per leg; `None` for a massless leg.
    pub legs: Vec<Option<LegInertia>>,
    pub friction: Vec<Option<Friction>>,
    /// Gas groups and, per leg, its group (passive legs only).
    pub gas: Vec<GasGroup>,
    pub gas_of_leg: Vec<Option<usize>>,
    /// Unknowns: actuated legs (capacity boxes), then pivot reactions (free).
    pub program: ForceProgram,
}

impl DynamicsModel {
    /// Build from the validated platform, an optional payload and the gravity (m/s^2).
    pub fn new(
        model: &Platform,
        payload: Option<&Body>,
        gravity_m_s2: f64,
        external: WrenchDescription,
    ) -> Result<Self> {
        let mut e = Errors::default();
        e.non_negative_bounded(
            "dynamics.gravity_m_s2",
            gravity_m_s2,
            crate::ceilings::GRAVITY_M_S2,
            "m/s^2",
        );
        external.validate("dynamics.external_wrench", &mut e);
        let own = match &model.description.body {
            Some(d) => Body::from_description(d, "platform.body")?,
            None => Body::NONE,
        };
        let body = Body::combine(&[own, payload.copied().unwrap_or(Body::NONE)]);
        let base = match &model.description.base_supports {
            Some(b) => Body::from_description(&b.base, "platform.base_supports.base")?,
            None => Body::NONE,
        };
        let gas = model
            .description
            .gas_groups
            .iter()
            .enumerate()
            .map(|(i, g)| {
                GasGroup::from_description(g, &format!("platform.gas_groups[{i}]"), &mut e)
            })
            .collect::<Vec<_>>();
        let mut gas_of_leg = vec![None; model.legs.len()];
        for (i, leg) in model.legs.iter().enumerate() {
            if let Some(ActuatorDescription::GasSpring { group, .. }) = &leg.actuator {
                let found = group
                    .as_ref()
                    .and_then(|g| gas.iter().position(|x| &x.name == g));
                match found {
                    Some(k) => gas_of_leg[i] = Some(k),
                    None => e.push(
                        format!("platform.legs[{i}].actuator.group"),
                        format!(
                            "gas-spring leg {} needs the name of one of the platform's gas_groups ({})",
                            leg.name,
                            gas.iter().map(|g| g.name.as_str()).collect::<Vec<_>>().join(", ")
                        ),
                    ),
                }
            }
        }
        let legs = model
            .legs
            .iter()
            .map(|l| {
                l.mass.as_ref().map(|m| LegInertia {
                    cylinder_mass_kg: m.cylinder.mass_kg,
                    cylinder_com_m: m.cylinder.com_from_joint_m,
                    rod_mass_kg: m.rod.mass_kg,
                    rod_com_m: m.rod.com_from_joint_m,
                    transverse_kg_m2: m.cylinder.inertia_transverse_kg_m2
                        + m.rod.inertia_transverse_kg_m2,
                })
            })
            .collect();
        // Validated with the platform.
        let friction = model
            .legs
            .iter()
            .map(|l| {
                l.friction.as_ref().map(|f| Friction {
                    coulomb_n: f.coulomb_n,
                    viscous_n_s_m: f.viscous_n_s_m,
                    smoothing_m_s: f.smoothing_m_s,
                })
            })
            .collect();
        let reactions = match &model.mobility {
            Mobility::Free => 0,
            Mobility::Pivot {
                kind: PivotKind::Universal,
                ..
            } => 4,
            Mobility::Pivot {
                kind: PivotKind::Spherical,
                ..
            } => 3,
        };
        let unknowns = model.actuated.len() + reactions;
        if unknowns < 6 {
            e.push(
                "platform.legs",
                format!(
                    "{} actuated legs and {reactions} joint reactions make {unknowns} unknowns for 6 \
                     equations: too few to balance an arbitrary wrench",
                    model.actuated.len()
                ),
            );
        }
        let program = actuator_program(model, reactions);
        e.finish(DynamicsModel {
            body,
            payload: payload.copied().unwrap_or(Body::NONE),
            base,
            gravity: Vector3::new(0.0, 0.0, -gravity_m_s2),
            external,
            external_series: None,
            legs,
            friction,
            gas,
            gas_of_leg,
            program,
        })
    }

    /// Legs without mass data (named in reports).
    pub fn massless_legs(&self) -> Vec<usize> {
        (0..self.legs.len())
            .filter(|&i| self.legs[i].is_none())
            .collect()
    }
}

/// Per-call workspace and per-sample result of the inverse dynamics.
#[derive(Debug)]
pub struct DynamicsData {
    /// Axial force per leg (N, > 0 pushes the joints apart): required of actuated legs,
    /// produced by passive ones.
    pub forces: Vec<f64>,
    /// Pivot reactions on the platform: force in B (N), and for a universal joint the torque
    /// about its cross axis (N m).
    pub reaction_force: Vector3<f64>,
    pub reaction_torque: f64,
    /// Absolute pressure per gas group (Pa).
    pub gas_pressure: Vec<f64>,
    /// The wrench the motion needs at P's origin (N, N m), before the legs' forces.
    pub wrench: Vector6<f64>,
    /// The force program's workspace: A, w, bounds less friction, solution.
    pub program: ForceData,
    /// The external wrench on the payload at this sample (`dm.external`, or the series').
    pub external: WrenchDescription,
    /// Position in `dm.external_series` (samples come in time order).
    series_cursor: usize,
}

impl DynamicsData {
    pub fn new(model: &Platform, dm: &DynamicsModel) -> Self {
        Self {
            forces: vec![0.0; model.legs.len()],
            reaction_force: Vector3::zeros(),
            reaction_torque: 0.0,
            gas_pressure: vec![0.0; dm.gas.len()],
            wrench: Vector6::zeros(),
            program: ForceData::new(&dm.program),
            external: dm.external,
            series_cursor: 0,
        }
    }

    /// Set the external wrench for time `t` from the model's series, if it has one.
    #[inline]
    pub fn set_time(&mut self, dm: &DynamicsModel, t: f64) {
        if let Some(s) = &dm.external_series {
            self.external = s.at(t, &mut self.series_cursor);
        }
    }
}

/// The actuator program: per actuated leg its force with the capacity box (weight: the
/// larger capacity), then the pivot's reactions (free; weight: a force scale, and for the
/// torque that scale times the characteristic length).
fn actuator_program(model: &Platform, reactions: usize) -> ForceProgram {
    let caps: Vec<Option<(f64, f64)>> = model
        .actuated
        .iter()
        .map(|&i| model.legs[i].capacity_n())
        .collect();
    let scale = caps
        .iter()
        .flatten()
        .map(|c| c.0.max(c.1))
        .fold(0.0, f64::max);
    let scale = if scale > 0.0 { scale } else { 1e4 };
    let l = model.characteristic_length_m;
    let mut unknowns: Vec<Unknown> = model
        .actuated
        .iter()
        .zip(&caps)
        .map(|(&i, cap)| {
            let (hi, lo) = cap.map_or((f64::INFINITY, f64::NEG_INFINITY), |c| (c.0, -c.1));
            Unknown {
                name: format!("leg {} ({})", i + 1, model.legs[i].name),
                lo,
                hi,
                weight: cap.map_or(scale, |c| c.0.max(c.1)).max(1e-9 * scale),
            }
        })
        .collect();
    for (j, axis) in ["x", "y", "z", "cross-axis torque"]
        .iter()
        .take(reactions)
        .enumerate()
    {
        unknowns.push(Unknown {
            name: format!("pivot reaction {axis}"),
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
            weight: if j == 3 { scale * l } else { scale },
        });
    }
    ForceProgram {
        unknowns,
        cones: Vec::new(),
        cone_names: Vec::new(),
        length_m: l,
    }
}

/// The inverse dynamics at one motion state, with `kin` already solved for it.
pub fn inverse(
    model: &Platform,
    dm: &DynamicsModel,
    m: &Motion,
    kin: &KinematicsData,
    out: &mut DynamicsData,
) -> Result<()> {
    let mut w = body_wrench(&dm.body, &dm.gravity, &out.external, m);
    // Passive legs push with a force the pose fixes.
    gas::pressures(model, dm, kin, &mut out.gas_pressure);
    for (i, (leg, s)) in model.legs.iter().zip(&kin.legs).enumerate() {
        let v_p = m.velocity + m.angular_velocity.cross(&s.r);
        let a_p = m.acceleration
            + m.angular_acceleration.cross(&s.r)
            + m.angular_velocity.cross(&m.angular_velocity.cross(&s.r));
        if let Some(li) = &dm.legs[i] {
            let f = leg_force(
                li,
                s.length,
                &s.unit,
                s.rate,
                s.acceleration,
                &v_p,
                &a_p,
                &dm.gravity,
            );
            w += stack(&f, &s.r.cross(&f));
        }
        if !leg.actuated {
            let gas = dm.gas_of_leg[i].map_or(0.0, |k| dm.gas[k].force(out.gas_pressure[k], leg));
            let fric = dm.friction[i].map_or(0.0, |f| f.force(s.rate));
            out.forces[i] = gas - fric;
            w -= stack(&s.unit, &s.r.cross(&s.unit)) * out.forces[i];
        }
    }
    out.wrench = w;
    set_columns(model, m, kin, &mut out.program);
    out.program.w = w;
    for (k, &i) in model.actuated.iter().enumerate() {
        let rate = kin.legs[i].rate;
        let fric = dm.friction[i].map_or(0.0, |f| f.force(rate));
        match model.legs[i].derated_capacity(rate) {
            Some((push, pull)) => out.program.set_bounds(k, -pull - fric, push - fric),
            None => out.program.shift_bounds(&dm.program, k, fric),
        }
    }
    out.program
        .least_squares(&dm.program)
        .map_err(|status| match status {
            crate::feasibility::Status::NonFinite => Error::invalid(
                "",
                "the forces at this state are not finite numbers: the motion, payload or \
                 wrench is beyond what the computation can represent",
            ),
            _ => Error::invalid(
                "",
                "the force system is singular at this pose: no finite actuator forces exist",
            ),
        })?;
    read_forces(model, dm, kin, out);
    Ok(())
}

/// Enforce the capacities on the forces `inverse` found (call it after `inverse`): where
/// the least-squares forces break a bound, the constrained optimum (redundant actuation) or
/// the least excess.
pub fn distribute(
    model: &Platform,
    dm: &DynamicsModel,
    kin: &KinematicsData,
    out: &mut DynamicsData,
) -> Outcome {
    let o = out.program.enforce(&dm.program);
    if !o.status.feasible() && !o.status.infeasible() {
        return o;
    }
    read_forces(model, dm, kin, out);
    o
}

/// `distribute` as a yes/no answer (`ForceData::decide`): cheaper, and the forces left are a
/// feasible distribution, not the optimum.
pub fn decide(
    model: &Platform,
    dm: &DynamicsModel,
    kin: &KinematicsData,
    out: &mut DynamicsData,
) -> crate::feasibility::Status {
    let s = out.program.decide(&dm.program);
    if s.feasible() {
        read_forces(model, dm, kin, out);
    }
    s
}

/// Leg forces (program unknowns plus friction) and pivot reactions from the program's x.
fn read_forces(model: &Platform, dm: &DynamicsModel, kin: &KinematicsData, out: &mut DynamicsData) {
    let x = &out.program.x;
    for (k, &i) in model.actuated.iter().enumerate() {
        let fric = dm.friction[i].map_or(0.0, |f| f.force(kin.legs[i].rate));
        out.forces[i] = x[k] + fric;
    }
    let n = model.actuated.len();
    let r = |j: usize| x.get(n + j).copied().unwrap_or(0.0);
    out.reaction_force = Vector3::new(r(0), r(1), r(2));
    out.reaction_torque = r(3);
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// The wrench (at P's origin, in B) a rigid body fixed to P needs to follow motion `m` under
/// gravity `g` and the external wrench `ext` on it (Newton-Euler): F = m (a_c - g) - F_ext,
/// M = I alpha + omega x I omega + (R c) x m (a_c - g) - (R p_ext) x F_ext - M_ext.
pub fn body_wrench(
    b: &Body,
    gravity: &Vector3<f64>,
    ext: &WrenchDescription,
    m: &Motion,
) -> Vector6<f64> {
    let c = m.rotation * b.com;
    let w = m.angular_velocity;
    let a_c = m.acceleration + m.angular_acceleration.cross(&c) + w.cross(&w.cross(&c));
    let inertia: Matrix3<f64> = m.rotation * b.inertia * m.rotation.transpose();
    let force = (a_c - gravity) * b.mass_kg;
    let moment = inertia * m.angular_acceleration + w.cross(&(inertia * w)) + c.cross(&force);
    let fe = Vector3::from(ext.force_n);
    let pe = m.rotation * Vector3::from(ext.point_m);
    stack(
        &(force - fe),
        &(moment - pe.cross(&fe) - Vector3::from(ext.moment_n_m)),
    )
}

/// A two-body leg's motion from its platform joint's: the leg's angular velocity and
/// acceleration (no spin), u' and u''.
struct LegMotion {
    alpha: Vector3<f64>,
    du: Vector3<f64>,
    ddu: Vector3<f64>,
}

fn leg_motion(
    l: f64,
    u: &Vector3<f64>,
    rate: f64,
    v_p: &Vector3<f64>,
    a_p: &Vector3<f64>,
) -> LegMotion {
    let inv_l = 1.0 / l;
    let omega = u.cross(v_p) * inv_l;
    let alpha = (u.cross(a_p) - omega * (2.0 * rate)) * inv_l;
    LegMotion {
        alpha,
        du: omega.cross(u),
        ddu: alpha.cross(u) - u * omega.norm_squared(),
    }
}

/// The leg bodies' centre-of-mass accelerations less gravity: A_1 (cylinder), A_2 (rod).
fn leg_accelerations(
    li: &LegInertia,
    l: f64,
    u: &Vector3<f64>,
    rate: f64,
    acc: f64,
    lm: &LegMotion,
    g: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (d1, d2) = (li.cylinder_com_m, li.rod_com_m);
    let a1 = lm.ddu * d1 - g;
    let a2 = u * acc + lm.du * (2.0 * rate) + lm.ddu * (l - d2) - g;
    (a1, a2)
}

/// The force at the platform joint whose power equals the leg bodies' inertial and gravity
/// power (module doc).
#[allow(clippy::too_many_arguments)]
fn leg_force(
    li: &LegInertia,
    l: f64,
    u: &Vector3<f64>,
    rate: f64,
    acc: f64,
    v_p: &Vector3<f64>,
    a_p: &Vector3<f64>,
    g: &Vector3<f64>,
) -> Vector3<f64> {
    let inv_l = 1.0 / l;
    let lm = leg_motion(l, u, rate, v_p, a_p);
    let (a1, a2) = leg_accelerations(li, l, u, rate, acc, &lm, g);
    let (d1, d2) = (li.cylinder_com_m, li.rod_com_m);
    let s = a1 * (d1 * li.cylinder_mass_kg) + a2 * ((l - d2) * li.rod_mass_kg);
    let perp = s - u * u.dot(&s);
    perp * inv_l
        + u * (li.rod_mass_kg * u.dot(&a2))
        + lm.alpha.cross(u) * (li.transverse_kg_m2 * inv_l)
}

/// The whole machine at rest at the neutral pose as one body (mass and centre of mass in B;
/// no inertia): the scale of its feet's reactions.
pub fn machine_body(model: &Platform, dm: &DynamicsModel) -> Body {
    let m = model.motion(&model.neutral, &[0.0; 6], &[0.0; 6]);
    let mut kin = KinematicsData::new(model);
    crate::kinematics::inverse(model, &m, &mut kin);
    let (_, mass_kg, com) = machine_wrench(model, dm, &dm.external, &m, &kin);
    Body {
        mass_kg,
        com,
        inertia: Matrix3::zeros(),
    }
}

/// What the floor must supply to the whole machine, at B's origin in B: the sum over every
/// body (platform and payload, leg cylinders and rods, the fixed base) of m (a_c - g) and of
/// c x m (a_c - g) + dH_c/dt, less the external wrench on the payload; with the machine's
/// mass (kg) and centre of mass (m, in B).
pub fn machine_wrench(
    model: &Platform,
    dm: &DynamicsModel,
    ext: &WrenchDescription,
    m: &Motion,
    kin: &KinematicsData,
) -> (Vector6<f64>, f64, Vector3<f64>) {
    let mut w = body_wrench(&dm.body, &dm.gravity, ext, m);
    let f = Vector3::new(w[0], w[1], w[2]);
    let shift = m.position.cross(&f);
    w[3] += shift.x;
    w[4] += shift.y;
    w[5] += shift.z;
    let mut mass = dm.body.mass_kg + dm.base.mass_kg;
    let mut moment_of_mass =
        (m.position + m.rotation * dm.body.com) * dm.body.mass_kg + dm.base.com * dm.base.mass_kg;
    let base_f = -dm.gravity * dm.base.mass_kg;
    w += stack(&base_f, &dm.base.com.cross(&base_f));
    for (i, (leg, s)) in model.legs.iter().zip(&kin.legs).enumerate() {
        let Some(li) = &dm.legs[i] else { continue };
        let v_p = m.velocity + m.angular_velocity.cross(&s.r);
        let a_p = m.acceleration
            + m.angular_acceleration.cross(&s.r)
            + m.angular_velocity.cross(&m.angular_velocity.cross(&s.r));
        let lm = leg_motion(s.length, &s.unit, s.rate, &v_p, &a_p);
        let (a1, a2) = leg_accelerations(
            li,
            s.length,
            &s.unit,
            s.rate,
            s.acceleration,
            &lm,
            &dm.gravity,
        );
        let x1 = leg.base + s.unit * li.cylinder_com_m;
        let x2 = leg.base + s.unit * (s.length - li.rod_com_m);
        let (f1, f2) = (a1 * li.cylinder_mass_kg, a2 * li.rod_mass_kg);
        // Transverse inertia about each centre of mass, omega across the leg: dH/dt = I_t alpha.
        let spin = lm.alpha * li.transverse_kg_m2;
        w += stack(&(f1 + f2), &(x1.cross(&f1) + x2.cross(&f2) + spin));
        mass += li.cylinder_mass_kg + li.rod_mass_kg;
        moment_of_mass += x1 * li.cylinder_mass_kg + x2 * li.rod_mass_kg;
    }
    let com = if mass > 0.0 {
        moment_of_mass / mass
    } else {
        Vector3::zeros()
    };
    (w, mass, com)
}

/// Columns: the actuated legs' unit wrenches [u_i; r_i x u_i], then a pivot's reactions:
/// unit forces at the pivot point and, for a universal joint, the unit torque about the cross
/// axis (perpendicular to both of its axes).
fn set_columns(model: &Platform, m: &Motion, kin: &KinematicsData, a: &mut ForceData) {
    for (k, &i) in model.actuated.iter().enumerate() {
        let s = &kin.legs[i];
        a.set_column(k, &stack(&s.unit, &s.r.cross(&s.unit)));
    }
    if let Mobility::Pivot {
        kind,
        center_platform,
        ..
    } = &model.mobility
    {
        let n = model.actuated.len();
        let rc = m.rotation * center_platform;
        for (j, e) in [Vector3::x(), Vector3::y(), Vector3::z()]
            .iter()
            .enumerate()
        {
            a.set_column(n + j, &stack(e, &rc.cross(e)));
        }
        if *kind == PivotKind::Universal {
            let (axes, _) = model.pivot_axes(m);
            let cross = axes[0].cross(&axes[1]).normalize();
            a.set_column(n + 3, &stack(&Vector3::zeros(), &cross));
        }
    }
}

/// Kinetic and potential energy of every body (J), for the power-balance check: platform body
/// and leg bodies from their own velocities; gas energy not included.
pub fn mechanical_energy(
    model: &Platform,
    dm: &DynamicsModel,
    m: &Motion,
    kin: &KinematicsData,
) -> f64 {
    let b = &dm.body;
    let c = m.rotation * b.com;
    let w = m.angular_velocity;
    let v_c = m.velocity + w.cross(&c);
    let inertia = m.rotation * b.inertia * m.rotation.transpose();
    let x_c = m.position + c;
    let mut e = 0.5 * b.mass_kg * v_c.norm_squared() + 0.5 * w.dot(&(inertia * w))
        - b.mass_kg * dm.gravity.dot(&x_c);
    for (i, (leg, s)) in model.legs.iter().zip(&kin.legs).enumerate() {
        let Some(li) = &dm.legs[i] else { continue };
        let v_p = m.velocity + w.cross(&s.r);
        let du = (v_p - s.unit * s.rate) / s.length;
        let omega = s.unit.cross(&du);
        let (d1, d2) = (li.cylinder_com_m, li.rod_com_m);
        let v1 = du * d1;
        let v2 = s.unit * s.rate + du * (s.length - d2);
        let x1 = leg.base + s.unit * d1;
        let x2 = leg.base + s.unit * (s.length - d2);
        e += 0.5 * li.cylinder_mass_kg * v1.norm_squared()
            + 0.5 * li.rod_mass_kg * v2.norm_squared()
            + 0.5 * li.transverse_kg_m2 * omega.norm_squared()
            - li.cylinder_mass_kg * dm.gravity.dot(&x1)
            - li.rod_mass_kg * dm.gravity.dot(&x2);
    }
    e
}

#[cfg(test)]
mod tests;
