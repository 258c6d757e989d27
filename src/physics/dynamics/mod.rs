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

mod gas;
pub mod hydraulics;
mod legs;
mod mass;
mod whole;
mod wrench;

use nalgebra::{Vector3, Vector6};

pub(crate) use gas::pressures as gas_pressures;
pub use gas::{Precharge, precharge};
pub(crate) use mass::mass_matrix;
#[cfg(test)]
pub(crate) use whole::mechanical_energy;
pub(crate) use whole::{machine_body, machine_wrench};
pub(crate) use wrench::body_wrench;
pub(crate) use wrench::stack;

use crate::description::{WrenchDescription, WrenchSeries};
use crate::ground::error::{Error, Errors, Result};
use crate::ground::pose::Motion;
use crate::model::kinematics::KinematicsData;
use crate::model::{Body, GasGroup, Platform, REACTION_NAMES};
use crate::physics::feasibility::{ForceData, ForceProgram, Outcome, Status, Unknown};

/// Standard gravity (m/s^2), along -z of B.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// What the dynamics needs besides the validated platform: immutable, built once per call.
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
    /// The platform's gas groups (a copy the pre-charge search may re-pressurise).
    pub gas: Vec<GasGroup>,
    /// Unknowns: actuated legs (capacity boxes), then pivot reactions (free).
    pub program: ForceProgram,
}

impl DynamicsModel {
    /// Build from the validated platform, an optional payload, the gravity (m/s^2) and a
    /// constant external wrench (both checked here, under `dynamics`).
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
            crate::ground::ceilings::GRAVITY_M_S2,
            "m/s^2",
        );
        external.validate("dynamics.external_wrench", &mut e);
        check_gas_groups(model, &mut e);
        let reactions = model.mobility.reaction_count();
        let unknowns = model.actuated.len() + reactions;
        if unknowns < 6 {
            e.push(
                "platform.legs",
                format!(
                    "{} actuated legs and {reactions} joint reactions make {unknowns} unknowns \
                     for 6 equations: too few to balance an arbitrary wrench",
                    model.actuated.len()
                ),
            );
        }
        let payload = payload.copied().unwrap_or(Body::NONE);
        e.finish(DynamicsModel {
            body: Body::combine(&[model.body, payload]),
            payload,
            base: model.base.unwrap_or(Body::NONE),
            gravity: Vector3::new(0.0, 0.0, -gravity_m_s2),
            external,
            external_series: None,
            gas: model.gas_groups.clone(),
            program: actuator_program(model),
        })
    }

    /// The same dynamics with another payload (the pre-charge curve's scaled payloads).
    pub fn with_payload(&self, model: &Platform, payload: &Body) -> Self {
        Self {
            body: Body::combine(&[model.body, *payload]),
            payload: *payload,
            ..self.clone()
        }
    }

    /// Legs without mass data (named in reports).
    pub fn massless_legs(model: &Platform) -> Vec<usize> {
        (0..model.legs.len())
            .filter(|&i| model.legs[i].inertia.is_none())
            .collect()
    }
}

/// Every gas-spring leg must name one of the platform's gas groups once forces are asked for.
fn check_gas_groups(model: &Platform, e: &mut Errors) {
    for (i, leg) in model.legs.iter().enumerate() {
        if let Some(g) = &leg.actuator.gas_spring
            && g.group.is_none()
        {
            let names: Vec<&str> = model.gas_groups.iter().map(|g| g.name.as_str()).collect();
            e.push(
                format!("platform.legs[{i}].actuator.group"),
                format!(
                    "gas-spring leg {} needs the name of one of the platform's gas_groups ({})",
                    leg.name,
                    names.join(", ")
                ),
            );
        }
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
    pub(crate) fn set_time(&mut self, dm: &DynamicsModel, t: f64) {
        if let Some(s) = &dm.external_series {
            self.external = s.at(t, &mut self.series_cursor);
        }
    }
}

/// The actuator program: per actuated leg its force with the capacity box (weight: the
/// larger capacity), then the pivot's reactions (free; weight: a force scale, and for the
/// torque that scale times the characteristic length).
fn actuator_program(model: &Platform) -> ForceProgram {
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
    for (j, axis) in REACTION_NAMES
        .iter()
        .take(model.mobility.reaction_count())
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
        if let Some(li) = &leg.inertia {
            let f = legs::leg_force(li, s, &dm.gravity);
            w += stack(&f, &s.r.cross(&f));
        }
        if !leg.actuated {
            let gas = leg.actuator.gas_spring.map_or(0.0, |g| {
                g.group
                    .map_or(0.0, |k| dm.gas[k].force(out.gas_pressure[k], g.area_m2))
            });
            let fric = leg.friction.map_or(0.0, |f| f.force(s.rate));
            out.forces[i] = gas - fric;
            w -= stack(&s.unit, &s.r.cross(&s.unit)) * out.forces[i];
        }
    }
    out.wrench = w;
    set_columns(model, m, kin, &mut out.program);
    out.program.w = w;
    for (k, &i) in model.actuated.iter().enumerate() {
        let leg = &model.legs[i];
        let rate = kin.legs[i].rate;
        let fric = leg.friction.map_or(0.0, |f| f.force(rate));
        match leg.derated_capacity(rate) {
            Some((push, pull)) => out.program.set_bounds(k, -pull - fric, push - fric),
            None => out.program.shift_bounds(&dm.program, k, fric),
        }
    }
    out.program.least_squares(&dm.program).map_err(no_forces)?;
    read_forces(model, kin, out);
    Ok(())
}

/// Why `inverse` found no forces.
fn no_forces(status: Status) -> Error {
    match status {
        Status::NonFinite => Error::invalid(
            "",
            "the forces at this state are not finite numbers: the motion, payload or wrench is \
             beyond what the computation can represent",
        ),
        _ => Error::invalid(
            "",
            "the force system is singular at this pose: no finite actuator forces exist",
        ),
    }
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
    read_forces(model, kin, out);
    o
}

/// `distribute` as a yes/no answer (`ForceData::decide`): cheaper, and the forces left are a
/// feasible distribution, not the optimum.
pub(crate) fn decide(
    model: &Platform,
    dm: &DynamicsModel,
    kin: &KinematicsData,
    out: &mut DynamicsData,
) -> Status {
    let s = out.program.decide(&dm.program);
    if s.feasible() {
        read_forces(model, kin, out);
    }
    s
}

/// Leg forces (program unknowns plus friction) and pivot reactions from the program's x.
fn read_forces(model: &Platform, kin: &KinematicsData, out: &mut DynamicsData) {
    let x = &out.program.x;
    for (k, &i) in model.actuated.iter().enumerate() {
        let fric = model.legs[i]
            .friction
            .map_or(0.0, |f| f.force(kin.legs[i].rate));
        out.forces[i] = x[k] + fric;
    }
    let n = model.actuated.len();
    let r = |j: usize| x.get(n + j).copied().unwrap_or(0.0);
    out.reaction_force = Vector3::new(r(0), r(1), r(2));
    out.reaction_torque = r(3);
}

/// Columns: the actuated legs' unit wrenches [u_i; r_i x u_i], then the pivot's reactions.
fn set_columns(model: &Platform, m: &Motion, kin: &KinematicsData, a: &mut ForceData) {
    for (k, &i) in model.actuated.iter().enumerate() {
        let s = &kin.legs[i];
        a.set_column(k, &stack(&s.unit, &s.r.cross(&s.unit)));
    }
    let mut cols = [Vector6::zeros(); 4];
    let n = model.mobility.reaction_columns(m, &mut cols);
    for (j, col) in cols[..n].iter().enumerate() {
        a.set_column(model.actuated.len() + j, col);
    }
}

#[cfg(test)]
mod tests;
