//! What stops a state: the first limit broken, as a type (`Binding`), its sentence
//! (`Display`), and the object an answer carries (`BindingReport`: kind, leg or support,
//! bound, status, and the sentence beside them).

use serde::Serialize;
use utoipa::ToSchema;

use super::SupportState;
use crate::model::Platform;
use crate::model::kinematics::{self, KinematicsData, LegLimit};
use crate::physics::feasibility::{Cone, Constraint, ForceProgram, Outcome, Status};
use crate::physics::hinges::HingeModel;
use crate::physics::machine::Machine;

/// Which body's supports give way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Held {
    /// The payload on its hinges.
    Payload,
    /// The whole machine on its feet.
    Machine,
}

impl Held {
    fn prefix(self) -> &'static str {
        match self {
            Held::Payload => "",
            Held::Machine => "machine on its feet: ",
        }
    }
}

/// Which end of an unknown's range binds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// The upper bound: a leg's push capacity.
    Upper,
    /// The lower bound: a leg's pull capacity.
    Lower,
}

/// How a support gives way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupportBreak {
    /// Its normal reaction would have to pull.
    LiftsOff,
    /// Its reaction leaves the friction cone.
    Slides,
    /// Its reaction exceeds its capacity.
    OverCapacity,
}

/// What an actuator constraint belongs to.
#[derive(Debug, Clone, PartialEq)]
pub enum ActuatorBound {
    /// Actuated leg `leg` (0-based) at its push (upper) or pull (lower) capacity.
    Leg {
        leg: usize,
        name: String,
        bound: Bound,
    },
    /// A pivot reaction at one of its bounds.
    Reaction { name: String, bound: Bound },
}

/// The first limit a state breaks.
#[derive(Debug, Clone, PartialEq)]
pub enum Binding {
    /// Leg `leg` (0-based) leaves its usable stroke, or a joint its angle.
    Leg {
        leg: usize,
        name: String,
        limit: LegLimit,
    },
    /// The pose is too near a singularity.
    Singularity { condition_number: f64, limit: f64 },
    /// No finite actuator forces exist.
    SingularForces,
    /// The actuators cannot deliver it: the constraint with the largest excess (a full
    /// solve).
    Actuator(ActuatorBound),
    /// The actuators cannot deliver it (a yes/no decision, with its status).
    Actuators(Status),
    /// The force solver could not decide.
    ForceSolver(Status),
    /// A support gives way (a full solve).
    Support {
        held: Held,
        support: String,
        how: SupportBreak,
    },
    /// The supports cannot hold it (a yes/no decision, with its status).
    Supports { held: Held, status: Status },
    /// The support solver could not decide.
    SupportSolver { held: Held, status: Status },
}

impl Binding {
    /// A solver that stopped undecided, not a limit.
    pub(crate) fn is_solver(&self) -> bool {
        matches!(
            self,
            Binding::ForceSolver(_) | Binding::SupportSolver { .. }
        )
    }
}

fn leg_limit_words(limit: LegLimit) -> &'static str {
    match limit {
        LegLimit::StrokeRetracted => "stroke (retracted end)",
        LegLimit::StrokeExtended => "stroke (extended end)",
        LegLimit::Speed => "speed",
        LegLimit::Acceleration => "acceleration",
        LegLimit::BaseJointAngle => "base joint angle",
        LegLimit::PlatformJointAngle => "platform joint angle",
    }
}

impl std::fmt::Display for Binding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let bound = |b: &Bound| match b {
            Bound::Upper => "upper bound",
            Bound::Lower => "lower bound",
        };
        match self {
            Binding::Leg { name, limit, .. } => {
                write!(f, "leg {name} {}", leg_limit_words(*limit))
            }
            Binding::Singularity {
                condition_number,
                limit,
            } => write!(
                f,
                "singularity (condition number {} > {limit})",
                crate::ground::conditioning::format(*condition_number)
            ),
            Binding::SingularForces => f.write_str("singular force system"),
            Binding::Actuator(ActuatorBound::Leg {
                leg,
                name,
                bound: b,
            }) => {
                write!(f, "actuator force: leg {} ({name}) {}", leg + 1, bound(b))
            }
            Binding::Actuator(ActuatorBound::Reaction { name, bound: b }) => {
                write!(f, "actuator force: {name} {}", bound(b))
            }
            Binding::Actuators(s) => write!(f, "actuator force ({})", s.label()),
            Binding::ForceSolver(s) => write!(f, "force solver {}", s.label()),
            Binding::Support { held, support, how } => {
                let what = match how {
                    SupportBreak::LiftsOff => "lifts off",
                    SupportBreak::Slides => "slides (friction cone)",
                    SupportBreak::OverCapacity => "over its capacity",
                };
                write!(f, "{}{support} {what}", held.prefix())
            }
            Binding::Supports { held, status } => {
                write!(f, "{}supports ({})", held.prefix(), status.label())
            }
            Binding::SupportSolver { held, status } => {
                write!(f, "{}support solver {}", held.prefix(), status.label())
            }
        }
    }
}

/// What kind of limit binds, as an answer names it.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    ToSchema,
    strum::IntoStaticStr,
    strum::VariantArray,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum BindingKind {
    StrokeRetracted,
    StrokeExtended,
    Speed,
    Acceleration,
    BaseJointAngle,
    PlatformJointAngle,
    Singularity,
    /// No finite actuator forces exist.
    SingularForces,
    /// An actuated leg at its push or pull capacity (`bound`).
    ActuatorCapacity,
    /// A pivot reaction at its bound.
    PivotReaction,
    /// A yes/no decision found no distribution within the capacities.
    ActuatorsInfeasible,
    /// The force solver could not decide (`status`).
    ForceSolverUndecided,
    SupportLiftOff,
    SupportSlip,
    SupportCapacity,
    /// A yes/no decision found the supports cannot hold the load.
    SupportsInfeasible,
    /// The support solver could not decide (`status`).
    SupportSolverUndecided,
}

/// A binding as an answer carries it: its kind and what it belongs to, typed, and the
/// sentence beside them.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct BindingReport {
    pub kind: BindingKind,
    /// 1-based leg, when a leg binds (its stroke, rates, joints or actuator capacity).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg_name: Option<String>,
    /// The hinge (of the payload) or foot (of the machine) that gives way.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub support: Option<String>,
    /// Whose supports: the payload's or the machine's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held: Option<Held>,
    /// Which end of a capacity: upper (push) or lower (pull).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound: Option<Bound>,
    /// The solver's or the decision's status, for the undecided and yes/no kinds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub status: Option<Status>,
    /// The binding in words.
    pub text: String,
}

impl BindingReport {
    /// A leg's own kind of limit, with `text` for the words (a scan's worst joint, say).
    pub(crate) fn leg(kind: BindingKind, leg: usize, name: &str, text: String) -> Self {
        Self {
            leg: Some(leg + 1),
            leg_name: Some(name.to_string()),
            ..Self::kind(kind, text)
        }
    }

    fn kind(kind: BindingKind, text: String) -> Self {
        Self {
            kind,
            leg: None,
            leg_name: None,
            support: None,
            held: None,
            bound: None,
            status: None,
            text,
        }
    }
}

impl From<&Binding> for BindingReport {
    fn from(b: &Binding) -> Self {
        let base = |k| BindingReport::kind(k, b.to_string());
        match b {
            Binding::Leg { leg, name, limit } => BindingReport {
                leg: Some(leg + 1),
                leg_name: Some(name.clone()),
                ..base(leg_kind(*limit))
            },
            Binding::Singularity { .. } => base(BindingKind::Singularity),
            Binding::SingularForces => base(BindingKind::SingularForces),
            Binding::Actuator(ActuatorBound::Leg { leg, name, bound }) => BindingReport {
                leg: Some(leg + 1),
                leg_name: Some(name.clone()),
                bound: Some(*bound),
                ..base(BindingKind::ActuatorCapacity)
            },
            Binding::Actuator(ActuatorBound::Reaction { bound, .. }) => BindingReport {
                bound: Some(*bound),
                ..base(BindingKind::PivotReaction)
            },
            Binding::Actuators(s) => BindingReport {
                status: Some(*s),
                ..base(BindingKind::ActuatorsInfeasible)
            },
            Binding::ForceSolver(s) => BindingReport {
                status: Some(*s),
                ..base(BindingKind::ForceSolverUndecided)
            },
            Binding::Support { held, support, how } => BindingReport {
                support: Some(support.clone()),
                held: Some(*held),
                ..base(match how {
                    SupportBreak::LiftsOff => BindingKind::SupportLiftOff,
                    SupportBreak::Slides => BindingKind::SupportSlip,
                    SupportBreak::OverCapacity => BindingKind::SupportCapacity,
                })
            },
            Binding::Supports { held, status } => BindingReport {
                held: Some(*held),
                status: Some(*status),
                ..base(BindingKind::SupportsInfeasible)
            },
            Binding::SupportSolver { held, status } => BindingReport {
                held: Some(*held),
                status: Some(*status),
                ..base(BindingKind::SupportSolverUndecided)
            },
        }
    }
}

fn leg_kind(limit: LegLimit) -> BindingKind {
    match limit {
        LegLimit::StrokeRetracted => BindingKind::StrokeRetracted,
        LegLimit::StrokeExtended => BindingKind::StrokeExtended,
        LegLimit::Speed => BindingKind::Speed,
        LegLimit::Acceleration => BindingKind::Acceleration,
        LegLimit::BaseJointAngle => BindingKind::BaseJointAngle,
        LegLimit::PlatformJointAngle => BindingKind::PlatformJointAngle,
    }
}

/// The first leg outside its usable stroke or joint-angle limits.
pub(super) fn kinematic(model: &Platform, kin: &KinematicsData) -> Option<Binding> {
    model
        .legs
        .iter()
        .zip(&kin.legs)
        .enumerate()
        .find_map(|(i, (leg, s))| {
            kinematics::leg_excess(leg, s)
                .first_static()
                .map(|limit| Binding::Leg {
                    leg: i,
                    name: leg.name.clone(),
                    limit,
                })
        })
}

/// Leg `leg`'s limit `limit` as a binding (the envelope's rate limits at neutral).
pub(crate) fn leg_limit(model: &Platform, leg: usize, limit: LegLimit) -> Binding {
    Binding::Leg {
        leg,
        name: model.legs[leg].name.clone(),
        limit,
    }
}

/// The actuator constraint `c` of the machine's force program, by what it belongs to.
pub(crate) fn actuator_bound(model: &Platform, p: &ForceProgram, c: Constraint) -> ActuatorBound {
    let (k, bound) = match c {
        Constraint::Upper(k) => (k, Bound::Upper),
        Constraint::Lower(k) => (k, Bound::Lower),
        // The actuators' program has bounds only; a cone would be a pivot's capacity.
        Constraint::Cone(k) => {
            return ActuatorBound::Reaction {
                name: p.cone_names[k].clone(),
                bound: Bound::Upper,
            };
        }
    };
    match model.actuated.get(k) {
        Some(&leg) => ActuatorBound::Leg {
            leg,
            name: model.legs[leg].name.clone(),
            bound,
        },
        None => ActuatorBound::Reaction {
            name: p.unknowns[k].name.clone(),
            bound,
        },
    }
}

/// The actuators' verdict on a distribution: None when one within every capacity exists;
/// with `detail` (a full solve) the constraint that binds, else the decision's status.
pub(super) fn actuators(machine: &Machine, o: &Outcome, detail: bool) -> Option<Binding> {
    if o.status.feasible() {
        return None;
    }
    if !detail {
        return Some(Binding::Actuators(o.status));
    }
    Some(match (o.binding, machine.dynamics.as_ref()) {
        (Some(c), Some(dm)) if o.status.infeasible() => {
            Binding::Actuator(actuator_bound(&machine.platform, &dm.program, c))
        }
        _ => Binding::ForceSolver(o.status),
    })
}

/// How support constraint `c` gives way, at the reactions `x`.
pub(crate) fn support_break(hm: &HingeModel, c: Constraint, x: &[f64]) -> (String, SupportBreak) {
    match c {
        Constraint::Cone(k) => {
            let name = hm.program.cone_names[k].clone();
            match hm.program.cones[k] {
                Cone::Friction { normal, .. } if x[normal] <= 0.0 => (name, SupportBreak::LiftsOff),
                Cone::Friction { .. } => (name, SupportBreak::Slides),
                Cone::Norm { .. } => (name, SupportBreak::OverCapacity),
            }
        }
        // Support unknowns have no bounds of their own; name the unknown if one ever binds.
        Constraint::Upper(k) | Constraint::Lower(k) => (
            hm.program.unknowns[k].name.clone(),
            SupportBreak::OverCapacity,
        ),
    }
}

/// One set of supports' verdict.
pub(super) fn support(
    hm: &HingeModel,
    s: &SupportState,
    detail: bool,
    held: Held,
) -> Option<Binding> {
    let o = &s.outcome;
    if o.status.feasible() {
        return None;
    }
    if !detail {
        return Some(Binding::Supports {
            held,
            status: o.status,
        });
    }
    Some(match o.binding {
        Some(c) if o.status.infeasible() => {
            let (support, how) = support_break(hm, c, &s.data.program.x);
            Binding::Support { held, support, how }
        }
        _ => Binding::SupportSolver {
            held,
            status: o.status,
        },
    })
}
