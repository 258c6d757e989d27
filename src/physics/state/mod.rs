//! One evaluation of a machine state, read by every analysis. "What does the machine need
//! in this state, and can it deliver it?" is answered here and nowhere else: the check's
//! monitors, the quasi-static balance (tip-over, envelope), the workspace scan and the
//! dynamics and feasibility calls all fill a `StateData` with `evaluate` (or ask it for
//! the first limit broken with `first_binding`) and read what they report from it.
//!
//! The `Machine` is the model; `StateData` the per-call workspace, reused state after state:
//! the leg states (inverse kinematics), the leg forces (inverse dynamics by virtual power,
//! then the force distribution within the capacities), each actuated leg's capacity at its
//! present rate (the electric force-speed curve applied; friction is in the program's
//! bounds, BRIEF section 5), and the reactions of the payload's hinges and the machine's
//! feet with lift-off and friction use.

mod binding;

use crate::ground::error::Result;
use crate::ground::pose::Motion;
use crate::model::HingeKind;
use crate::model::Platform;
use crate::model::kinematics::{self, KinematicsData};
use crate::physics::dynamics::{self, DynamicsData};
use crate::physics::feasibility::{Outcome, Status};
use crate::physics::hinges::{self, HingeData, HingeModel, Load};
use crate::physics::machine::Machine;

#[cfg(test)]
pub(crate) use binding::support_break;
pub use binding::{ActuatorBound, Binding, BindingKind, BindingReport, Bound, Held, SupportBreak};
pub(crate) use binding::{actuator_bound, leg_limit};

/// How far the force distribution is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distribution {
    /// The weighted least-squares forces alone (a check with `feasibility: false`, the
    /// inverse-dynamics call).
    LeastSquares,
    /// A yes/no answer: a distribution within every capacity exists or not (cheaper; the
    /// forces left are feasible, not the optimum). Bisections use it.
    Decide,
    /// The constrained optimum, or where none exists the least-excess forces and the
    /// constraint that binds.
    Optimum,
}

/// What one evaluation is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ask {
    /// The forces, and how far their distribution is taken; None: kinematics only.
    pub forces: Option<Distribution>,
    /// With forces: the payload's hinges and the machine's feet too.
    pub supports: bool,
}

impl Ask {
    pub const KINEMATICS: Ask = Ask {
        forces: None,
        supports: false,
    };

    /// Everything, the distribution taken `d` far.
    pub const fn all(d: Distribution) -> Ask {
        Ask {
            forces: Some(d),
            supports: true,
        }
    }
}

/// The reactions of one set of supports (the payload's hinges or the machine's feet) at
/// the state, and how their balance came out.
pub struct SupportState {
    pub data: HingeData,
    pub outcome: Outcome,
}

/// One state of a machine, evaluated (the Data).
pub struct StateData {
    /// Every leg's length, direction, rate, acceleration and joint cosines.
    pub kin: KinematicsData,
    /// The leg forces (after the distribution), pivot reactions, gas pressures and the
    /// force program's workspace; None without dynamics.
    pub dynamics: Option<DynamicsData>,
    /// Per leg: the push and pull capacity (N) at its present rate, the force-speed curve
    /// applied; None for passive legs and actuators without a capacity.
    pub capacity: Vec<Option<(f64, f64)>>,
    /// How the force distribution came out (None: not asked, or singular forces).
    pub distribution: Option<Outcome>,
    /// The forces were asked and no finite ones exist (a singular force system).
    pub singular: bool,
    pub hinges: Option<SupportState>,
    pub feet: Option<SupportState>,
}

impl StateData {
    pub fn new(machine: &Machine) -> Self {
        let model: &Platform = &machine.platform;
        let dm = machine.dynamics.as_ref();
        let support = |hm: &HingeModel| SupportState {
            data: HingeData::new(hm),
            outcome: undecided(Status::Direct),
        };
        Self {
            kin: KinematicsData::new(model),
            dynamics: dm.map(|d| DynamicsData::new(model, d)),
            capacity: vec![None; model.legs.len()],
            distribution: None,
            singular: false,
            hinges: machine
                .hinges
                .as_ref()
                .filter(|_| dm.is_some())
                .map(support),
            feet: machine.feet.as_ref().filter(|_| dm.is_some()).map(support),
        }
    }

    /// Samples of a trajectory come in time order: the external wrench series at `t`.
    pub(crate) fn set_time(&mut self, machine: &Machine, t: f64) {
        if let (Some(dm), Some(dd)) = (machine.dynamics.as_ref(), self.dynamics.as_mut()) {
            dd.set_time(dm, t);
        }
    }

    /// Leg `i`'s force (N; 0 without forces).
    pub fn force(&self, i: usize) -> f64 {
        self.dynamics.as_ref().map_or(0.0, |d| d.forces[i])
    }

    /// Leg `i`'s capacity margins (N): push capacity - force, pull capacity + force;
    /// negative beyond. None without a capacity or forces.
    pub fn margins(&self, i: usize) -> Option<(f64, f64)> {
        let (push, pull) = self.capacity[i]?;
        let f = self.dynamics.as_ref()?.forces[i];
        Some((push - f, pull + f))
    }

    /// Leg `i`'s force within its capacity at its rate (None without a capacity): the
    /// check's own test (its push and pull monitors flag an excess f - push > 0 or
    /// -f - pull > 0); a force that is not a number is never within.
    pub fn within_capacity(&self, i: usize) -> Option<bool> {
        let (push, pull) = self.capacity[i]?;
        let f = self.dynamics.as_ref()?.forces[i];
        Some(f - push <= 0.0 && -f - pull <= 0.0)
    }

    /// Leg `i`'s share of its capacity in the force's direction (1 at the capacity).
    pub fn capacity_ratio(&self, i: usize) -> Option<f64> {
        let (push, pull) = self.capacity[i]?;
        let f = self.dynamics.as_ref()?.forces[i];
        Some(if f >= 0.0 { f / push } else { -f / pull })
    }
}

/// The outcome of a decision that gives only a status.
fn undecided(status: Status) -> Outcome {
    Outcome {
        status,
        excess: f64::NAN,
        binding: None,
        iterations: 0,
    }
}

/// Evaluate `machine` in the motion state `m`: what `ask` asks, all of it. `Err` when the
/// forces were asked and none exist (a singular or non-finite force system: the supports
/// are then not evaluated); the kinematics are filled either way.
pub fn evaluate(machine: &Machine, m: &Motion, ask: Ask, d: &mut StateData) -> Result<()> {
    kinematics::inverse(&machine.platform, m, &mut d.kin);
    extend(machine, m, ask, d)
}

/// More of the state `evaluate` filled for `m`, its kinematics kept: the forces and supports
/// `ask` adds (a scan asks for them only at poses its kinematics admit).
pub fn extend(machine: &Machine, m: &Motion, ask: Ask, d: &mut StateData) -> Result<()> {
    let Some(how) = ask.forces else {
        return Ok(());
    };
    forces(machine, m, how, d)?;
    if ask.supports {
        supports(machine, m, d);
    }
    Ok(())
}

/// The leg forces, the capacities at the legs' rates and the distribution.
fn forces(machine: &Machine, m: &Motion, how: Distribution, d: &mut StateData) -> Result<()> {
    let model: &Platform = &machine.platform;
    d.distribution = None;
    let (Some(dm), Some(dd)) = (machine.dynamics.as_ref(), d.dynamics.as_mut()) else {
        return Ok(());
    };
    for (i, (leg, s)) in model.legs.iter().zip(&d.kin.legs).enumerate() {
        d.capacity[i] = leg.capacity_at(s.rate).filter(|_| leg.actuated);
    }
    if let Err(e) = dynamics::inverse(model, dm, m, &d.kin, dd) {
        d.singular = true;
        return Err(e);
    }
    d.singular = false;
    d.distribution = match how {
        Distribution::LeastSquares => None,
        Distribution::Decide => Some(undecided(dynamics::decide(model, dm, &d.kin, dd))),
        Distribution::Optimum => Some(dynamics::distribute(model, dm, &d.kin, dd)),
    };
    Ok(())
}

/// The payload on its hinges, then the machine on its feet, solved in full.
fn supports(machine: &Machine, m: &Motion, d: &mut StateData) {
    for held in [Held::Payload, Held::Machine] {
        support(machine, m, held, Distribution::Optimum, d);
    }
}

/// One set of supports balanced (`Decide`: a yes/no answer); false when it has none.
fn support(
    machine: &Machine,
    m: &Motion,
    held: Held,
    how: Distribution,
    d: &mut StateData,
) -> bool {
    let (Some(dm), Some(dd)) = (machine.dynamics.as_ref(), d.dynamics.as_ref()) else {
        return false;
    };
    let ext = &dd.external;
    let (hm, s, load) = match held {
        Held::Payload => match (machine.hinges.as_ref(), d.hinges.as_mut()) {
            (Some(hm), Some(s)) => (hm, s, Load::payload(hm, &dm.gravity, ext, m)),
            _ => return false,
        },
        Held::Machine => match (machine.feet.as_ref(), d.feet.as_mut()) {
            (Some(hm), Some(s)) => {
                let load = Load::machine(&machine.platform, dm, ext, m, &d.kin);
                (hm, s, load)
            }
            _ => return false,
        },
    };
    s.outcome = match how {
        Distribution::Decide => undecided(hinges::decide(hm, &load, &mut s.data)),
        _ => hinges::balance(hm, &load, &mut s.data),
    };
    true
}

/// The binding of a set of supports solved in full (None while they hold).
pub fn support_binding(hm: &HingeModel, s: &SupportState, held: Held) -> Option<Binding> {
    binding::support(hm, s, true, held)
}

/// One support's reaction split along its normal (N; < 0 pulls) and across it, and for a
/// resting one its friction use |tangential| / (mu normal) (1 on the cone, infinite once
/// it lifts off).
pub fn support_use(hm: &HingeModel, data: &HingeData, k: usize) -> (f64, f64, Option<f64>) {
    let h = &hm.hinges[k];
    let (n, t) = hinges::split(h, &data.reactions[k]);
    let friction = match h.kind {
        HingeKind::Resting {
            friction_coefficient: mu,
        } => Some(if n > 0.0 { t / (mu * n) } else { f64::INFINITY }),
        _ => None,
    };
    (n, t, friction)
}

/// The first limit the motion state `m` breaks (None: every one holds), in the order a quasi-static question asks them: the legs'
/// stroke and joint angles, the distance from a singularity, the actuators' forces, the
/// payload's hinges, the machine's feet. With `detail`, an infeasible program is solved in
/// full to name its binding constraint; without, a yes/no decision answers.
pub fn first_binding(
    machine: &Machine,
    m: &Motion,
    detail: bool,
    d: &mut StateData,
) -> Option<Binding> {
    let model: &Platform = &machine.platform;
    kinematics::inverse(model, m, &mut d.kin);
    if let Some(b) = binding::kinematic(model, &d.kin) {
        return Some(b);
    }
    let kappa = kinematics::condition_number(model, m, &mut d.kin);
    if !(kappa <= model.singularity_limit) {
        return Some(Binding::Singularity {
            condition_number: kappa,
            limit: model.singularity_limit,
        });
    }
    machine.dynamics.as_ref()?;
    let how = if detail {
        Distribution::Optimum
    } else {
        Distribution::Decide
    };
    if forces(machine, m, how, d).is_err() {
        return Some(Binding::SingularForces);
    }
    if let Some(b) = d
        .distribution
        .as_ref()
        .and_then(|o| binding::actuators(machine, o, detail))
    {
        return Some(b);
    }
    // The hinges first; the feet only when the hinges hold.
    for held in [Held::Payload, Held::Machine] {
        if support(machine, m, held, how, d) {
            let (hm, s) = match held {
                Held::Payload => (machine.hinges.as_ref()?, d.hinges.as_ref()?),
                Held::Machine => (machine.feet.as_ref()?, d.feet.as_ref()?),
            };
            if let Some(b) = binding::support(hm, s, detail, held) {
                return Some(b);
            }
        }
    }
    None
}
