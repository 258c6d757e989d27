//! POST /v1/dynamics/inverse and /v1/feasibility: the leg forces for motion states, the
//! force distribution within the capacities, and the pre-charge of the gas springs.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::kinematics::{Convention, batch, item_field, motion_of};
use super::{CallContext, DynamicsInput, Forces, PlatformRef, machine};
use crate::description::{AngleUnit, Axes, PoseInput};
use crate::ground::error::{Error, Result};
use crate::model::{Body, Platform};
use crate::physics::dynamics::{self, DynamicsModel};
use crate::physics::feasibility::{AXES, ForceData, ForceProgram, SOLVER_SETTINGS, Status};
use crate::physics::hinges::HingeModel;
use crate::physics::machine::Machine;
use crate::physics::state::{
    self, Ask, Binding, BindingReport, Distribution, Held, StateData, SupportState,
};

/// POST /v1/dynamics/inverse: the forces for one motion state (`state`) or a batch (`states`).
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "platform": "hexapod-6x3",
    "dynamics": {"payload": "6x3-top-assembly"},
    "state": {"pose": {"heave": 0.1}, "acceleration": {"heave": 1.0}}
}))]
pub struct DynamicsRequest {
    pub platform: PlatformRef,
    #[serde(default)]
    pub dynamics: DynamicsInput,
    /// Poses are absolute in B rather than offsets from neutral.
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub angle_unit: AngleUnit,
    /// The axes the poses are written in.
    #[serde(default)]
    pub axes: Axes,
    #[serde(default)]
    pub state: Option<PoseInput>,
    #[serde(default)]
    pub states: Option<Vec<PoseInput>>,
    /// /v1/dynamics/inverse: payload masses (kg) for a pre-charge curve (the gas pressure
    /// that best balances each payload): the payload scaled to each mass, centre of mass
    /// kept, inertia in proportion. At most 1000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precharge_masses_kg: Option<Vec<f64>>,
}

/// The pre-charge for one payload mass.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PrechargePoint {
    pub payload_mass_kg: f64,
    /// Per gas group.
    pub precharge: Vec<dynamics::Precharge>,
}

/// The axial force of one leg.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LegForce {
    pub leg: usize,
    pub name: String,
    /// Driven (force required) or passive (gas spring, force produced).
    pub actuated: bool,
    /// Axial force (N), > 0 pushes the joints apart.
    pub force_n: f64,
    /// Push and pull capacity (N) at the leg's rate in this state (an electric actuator's
    /// force-speed curve applied), when the actuator has one: the numbers a check compares.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity_push_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity_pull_n: Option<f64>,
    /// -capacity_pull <= force <= capacity_push, when the capacity is known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub within_capacity: Option<bool>,
}

/// The inverse dynamics at one state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StateForces {
    pub legs: Vec<LegForce>,
    /// Pivot reaction force on the platform, in B (N); zero without a pivot.
    pub reaction_force_n: [f64; 3],
    /// Universal pivot's torque about its cross axis (N m).
    pub reaction_torque_n_m: f64,
    /// Absolute pressure of each gas group (Pa), in the platform's order.
    pub gas_pressure_pa: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DynamicsResponse {
    pub platform: String,
    /// Mass of platform and payload together (kg).
    pub moving_mass_kg: f64,
    /// Legs without mass data, treated as massless.
    pub massless_legs: Vec<String>,
    /// Per gas group, the reservoir pressure that leaves the least static load on the
    /// actuated legs at the neutral pose, for this payload.
    pub precharge: Vec<dynamics::Precharge>,
    /// The pre-charge against payload mass, when `precharge_masses_kg` is given.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub precharge_curve: Vec<PrechargePoint>,
    pub results: Vec<StateForces>,
}

/// Pre-charge per gas group for the request's payload scaled to each mass.
fn precharge_curve(
    req: &DynamicsRequest,
    model: &Platform,
    dm: &DynamicsModel,
) -> Result<Vec<PrechargePoint>> {
    let Some(masses) = &req.precharge_masses_kg else {
        return Ok(Vec::new());
    };
    const MAX: usize = 1000;
    if masses.len() > MAX {
        return Err(Error::TooLarge(crate::FieldError::new(
            "precharge_masses_kg",
            format!("at most {MAX} masses, got {}", masses.len()),
        )));
    }
    let base = match &req.dynamics.payload {
        Some(_) => dm.payload,
        None => {
            return Err(Error::invalid(
                "dynamics.payload",
                "a pre-charge curve scales a payload: give one",
            ));
        }
    };
    let mut out = Vec::with_capacity(masses.len());
    for (i, &m) in masses.iter().enumerate() {
        let mut e = crate::ground::error::Errors::default();
        e.non_negative_bounded(
            &format!("precharge_masses_kg[{i}]"),
            m,
            crate::ground::ceilings::MASS_KG,
            "kg",
        );
        e.finish(())?;
        let ratio = if base.mass_kg > 0.0 {
            m / base.mass_kg
        } else {
            0.0
        };
        let body = Body {
            mass_kg: m,
            com: base.com,
            inertia: base.inertia * ratio,
        };
        let dm = dm.with_payload(model, &body);
        out.push(PrechargePoint {
            payload_mass_kg: m,
            precharge: (0..dm.gas.len())
                .filter_map(|k| dynamics::precharge(model, &dm, k))
                .collect(),
        });
    }
    Ok(out)
}

/// Answer an inverse-dynamics request.
pub fn inverse_dynamics(req: &DynamicsRequest, limits: &CallContext) -> Result<DynamicsResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::Always)?;
    let (model, dm) = forces_of(&machine);
    // A pre-charge curve alone needs no state.
    let curve_only =
        req.state.is_none() && req.states.is_none() && req.precharge_masses_kg.is_some();
    let items = if curve_only {
        Vec::new()
    } else {
        batch(
            &req.state,
            &req.states,
            ("state", "states"),
            limits.max_batch,
        )?
    };
    let mut data = StateData::new(&machine);
    let mut results = Vec::with_capacity(items.len());
    for (i, p) in items.iter().enumerate() {
        limits.budget.check()?;
        let field = item_field(req.state.is_some(), "state", "states", i);
        let convention = Convention::new(req.angle_unit, req.axes);
        let (_, m) = motion_of(model, p, req.absolute, convention, &field)?;
        let ask = Ask {
            forces: Some(Distribution::LeastSquares),
            supports: false,
        };
        state::evaluate(&machine, &m, ask, &mut data).map_err(|e| e.within(&field))?;
        results.push(state_forces(model, &data));
    }
    Ok(DynamicsResponse {
        platform: model.name.clone(),
        moving_mass_kg: dm.body.mass_kg,
        massless_legs: DynamicsModel::massless_legs(model)
            .iter()
            .map(|&i| model.legs[i].name.clone())
            .collect(),
        precharge: (0..dm.gas.len())
            .filter_map(|k| dynamics::precharge(model, dm, k))
            .collect(),
        precharge_curve: precharge_curve(req, model, dm)?,
        results,
    })
}

/// The capacity margin of one state along one wrench axis.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StateMargin {
    /// `fx`..`mz`, with `sign` +1 or -1.
    pub axis: &'static str,
    pub sign: i8,
    pub unit: &'static str,
    /// Extra wrench the actuators could still add (least-squares direction); absent when
    /// unbounded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

/// One hinge's reaction at a state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HingeReaction {
    pub name: String,
    /// Force of the platform on the payload, in P axes (N).
    pub force_p_n: [f64; 3],
    /// Along the hinge normal (N; < 0 pulls) and across it.
    pub normal_n: f64,
    pub tangential_n: f64,
}

/// The payload hinges at one state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HingeState {
    pub status: Status,
    pub feasible: bool,
    /// Least widening of the hinge limits that would make the balance feasible (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub excess_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<BindingReport>,
    pub reactions: Vec<HingeReaction>,
    /// Least normal reaction over the resting hinges (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift_off_margin_n: Option<f64>,
    /// Force-angle stability measure (deg), with a support polygon.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_angle_deg: Option<f64>,
}

/// The force distribution at one state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StateFeasibility {
    /// How the program came out (direct, least_squares, solved, infeasible, ...).
    pub status: Status,
    /// A distribution within every capacity exists.
    pub feasible: bool,
    /// For infeasible states: the least widening of every capacity that would make one
    /// exist (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub excess_n: Option<f64>,
    /// The constraint with the largest excess.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<BindingReport>,
    /// Every constraint at its widened bound (infeasible states).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub active: Vec<BindingReport>,
    pub solver_iterations: u32,
    /// The distributed forces (the constrained optimum where one exists, else the least-excess
    /// forces).
    pub forces: StateForces,
    pub capacity_margin: Vec<StateMargin>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hinges: Option<HingeState>,
}

/// POST /v1/feasibility.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FeasibilityResponse {
    pub platform: String,
    /// Unknowns of the actuator program (actuated legs and pivot reactions).
    pub unknowns: usize,
    pub solver: &'static str,
    pub results: Vec<StateFeasibility>,
}

/// The platform and dynamics of a machine resolved with `Forces::Always`.
fn forces_of(machine: &Machine) -> (&Platform, &DynamicsModel) {
    let dm = machine
        .dynamics
        .as_ref()
        .expect("resolved with Forces::Always");
    (&machine.platform, dm)
}

/// The forces of a state as an answer gives them, with every capacity and verdict read
/// from the state's own evaluation (the numbers the check's monitors compare).
fn state_forces(model: &Platform, data: &StateData) -> StateForces {
    let out = data.dynamics.as_ref().expect("evaluated with forces");
    let legs = model
        .legs
        .iter()
        .enumerate()
        .map(|(j, leg)| LegForce {
            leg: j + 1,
            name: leg.name.clone(),
            actuated: leg.actuated,
            force_n: out.forces[j],
            capacity_push_n: data.capacity[j].map(|c| c.0),
            capacity_pull_n: data.capacity[j].map(|c| c.1),
            within_capacity: data.within_capacity(j),
        })
        .collect();
    let r = out.reaction_force;
    StateForces {
        legs,
        reaction_force_n: [r.x, r.y, r.z],
        reaction_torque_n_m: out.reaction_torque,
        gas_pressure_pa: out.gas_pressure.clone(),
    }
}

/// Answer a feasibility request: per state the force distribution within the capacities,
/// its margins and, with hinges, the hinge balance.
pub fn feasibility(req: &DynamicsRequest, limits: &CallContext) -> Result<FeasibilityResponse> {
    let machine = machine(&req.platform, &req.dynamics, limits, Forces::Always)?;
    let (model, dm) = forces_of(&machine);
    let items = batch(
        &req.state,
        &req.states,
        ("state", "states"),
        limits.max_batch,
    )?;
    let mut data = StateData::new(&machine);
    let mut resp = vec![0.0; 6 * dm.program.len()];
    let mut results = Vec::with_capacity(items.len());
    for (i, p) in items.iter().enumerate() {
        limits.budget.check()?;
        let field = item_field(req.state.is_some(), "state", "states", i);
        let convention = Convention::new(req.angle_unit, req.axes);
        let (_, m) = motion_of(model, p, req.absolute, convention, &field)?;
        let ask = Ask::all(Distribution::Optimum);
        state::evaluate(&machine, &m, ask, &mut data).map_err(|e| e.within(&field))?;
        results.push(state_feasibility(&machine, &data, &mut resp));
    }
    Ok(FeasibilityResponse {
        platform: model.name.clone(),
        unknowns: dm.program.len(),
        solver: SOLVER_SETTINGS,
        results,
    })
}

/// One evaluated state's distribution, margins and hinges.
fn state_feasibility(machine: &Machine, data: &StateData, resp: &mut [f64]) -> StateFeasibility {
    let (model, dm) = forces_of(machine);
    let o = data.distribution.expect("evaluated with the optimum");
    let program = &data.dynamics.as_ref().expect("with forces").program;
    let named = |c| {
        BindingReport::from(&Binding::Actuator(state::actuator_bound(
            model,
            &dm.program,
            c,
        )))
    };
    StateFeasibility {
        status: o.status,
        feasible: o.status.feasible(),
        excess_n: o.status.infeasible().then_some(o.excess),
        binding: o.binding.map(named),
        active: program.active.iter().map(|&c| named(c)).collect(),
        solver_iterations: o.iterations,
        forces: state_forces(model, data),
        capacity_margin: margins(&dm.program, program, resp, o.status.feasible()),
        hinges: match (machine.hinges.as_ref(), data.hinges.as_ref()) {
            (Some(hm), Some(h)) => Some(hinge_state(hm, h)),
            _ => None,
        },
    }
}

/// Per axis and sign, the largest extra wrench the least-squares response keeps in bounds.
fn margins(p: &ForceProgram, d: &ForceData, resp: &mut [f64], feasible: bool) -> Vec<StateMargin> {
    let m = d.margins(p, resp, feasible);
    (0..12)
        .map(|j| {
            let (axis, unit) = AXES[j / 2];
            let v = m[j];
            StateMargin {
                axis,
                sign: if j % 2 == 0 { 1 } else { -1 },
                unit,
                margin: v.is_finite().then_some(v),
            }
        })
        .collect()
}

fn hinge_state(hm: &HingeModel, h: &SupportState) -> HingeState {
    let o = h.outcome;
    let mut lift_off: Option<f64> = None;
    let reactions = hm
        .hinges
        .iter()
        .zip(&h.data.reactions)
        .enumerate()
        .map(|(k, (hinge, r))| {
            let (normal_n, tangential_n, friction) = state::support_use(hm, &h.data, k);
            if friction.is_some() {
                lift_off = Some(lift_off.map_or(normal_n, |l| l.min(normal_n)));
            }
            HingeReaction {
                name: hinge.name.clone(),
                force_p_n: [r.x, r.y, r.z],
                normal_n,
                tangential_n,
            }
        })
        .collect();
    HingeState {
        status: o.status,
        feasible: o.status.feasible(),
        excess_n: o.status.infeasible().then_some(o.excess),
        binding: state::support_binding(hm, h, Held::Payload).map(|b| BindingReport::from(&b)),
        reactions,
        lift_off_margin_n: lift_off,
        force_angle_deg: h.data.stability_rad.map(f64::to_degrees),
    }
}
