//! The quasi-static balance of one pose: every leg's stroke and joint angles, the distance
//! from a singularity, and with the machine's dynamics the actuators' force distribution
//! and the supports (the payload's hinges, the machine's feet). The tip-over search, the
//! motion envelope and the workspace scan all ask it the same question: does this pose
//! hold, and if not, what binds first?

use crate::dynamics::{self, DynamicsData, DynamicsModel};
use crate::feasibility::Status;
use crate::hinges::{self, HingeData, HingeModel, Load};
use crate::kinematics::{self, KinematicsData, LegLimit};
use crate::machine::Machine;
use crate::model::Platform;
use crate::pose::{Coords, Motion};

/// Which body's supports give way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// What stops the balance at a tilt: the first limit broken. Its `Display` is the text the
/// report gives in `binding`.
#[derive(Debug, Clone, PartialEq)]
pub enum Binding {
    /// A leg leaves its usable stroke, or a joint its angle.
    Leg { leg: String, limit: LegLimit },
    /// The pose is too near a singularity.
    Singularity { condition_number: f64, limit: f64 },
    /// No finite actuator forces exist.
    SingularForces,
    /// The actuators cannot balance it: the force program's constraint with the largest
    /// excess (a full solve).
    Actuator { constraint: String },
    /// The actuators cannot balance it (a yes/no decision, with its status).
    Actuators(Status),
    /// The force solver could not decide.
    ForceSolver(Status),
    /// A support gives way: lift-off, slip or overload (a full solve).
    Support { held: Held, what: String },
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

impl std::fmt::Display for Binding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Binding::Leg { leg, limit } => {
                let what = match limit {
                    LegLimit::StrokeRetracted => "stroke (retracted end)",
                    LegLimit::StrokeExtended => "stroke (extended end)",
                    LegLimit::Speed => "speed",
                    LegLimit::Acceleration => "acceleration",
                    LegLimit::BaseJointAngle => "base joint angle",
                    LegLimit::PlatformJointAngle => "platform joint angle",
                };
                write!(f, "leg {leg} {what}")
            }
            Binding::Singularity {
                condition_number,
                limit,
            } => write!(
                f,
                "singularity (condition number {} > {limit})",
                crate::conditioning::format(*condition_number)
            ),
            Binding::SingularForces => f.write_str("singular force system"),
            Binding::Actuator { constraint } => write!(f, "actuator force: {constraint}"),
            Binding::Actuators(s) => write!(f, "actuator force ({})", s.label()),
            Binding::ForceSolver(s) => write!(f, "force solver {}", s.label()),
            Binding::Support { held, what } => write!(f, "{}{what}", held.prefix()),
            Binding::Supports { held, status } => {
                write!(f, "{}supports ({})", held.prefix(), status.label())
            }
            Binding::SupportSolver { held, status } => {
                write!(f, "{}support solver {}", held.prefix(), status.label())
            }
        }
    }
}

/// Everything one balance evaluation needs, with its workspaces (the Data).
pub struct Statics<'a> {
    model: &'a Platform,
    dm: Option<&'a DynamicsModel>,
    hinges: Option<&'a HingeModel>,
    feet: Option<&'a HingeModel>,
    kin: KinematicsData,
    dyn_data: Option<DynamicsData>,
    hinge_data: Option<HingeData>,
    feet_data: Option<HingeData>,
    /// Poses evaluated so far.
    pub evaluations: usize,
}

impl<'a> Statics<'a> {
    /// The balance of `machine`'s poses: kinematic limits only when it has no dynamics.
    pub fn new(machine: &'a Machine) -> Self {
        let model: &'a Platform = &machine.platform;
        let dm = machine.dynamics.as_ref();
        Self {
            model,
            dm,
            hinges: machine.hinges.as_ref(),
            feet: machine.feet.as_ref(),
            kin: KinematicsData::new(model),
            dyn_data: dm.map(|d| DynamicsData::new(model, d)),
            hinge_data: machine.hinges.as_ref().map(HingeData::new),
            feet_data: machine.feet.as_ref().map(HingeData::new),
            evaluations: 0,
        }
    }

    /// The pose `q` (absolute, SI) at zero velocity with accelerations `qdd` (a steady
    /// translation, or the start of a motion): None when every limit holds, else the first
    /// broken one; with `detail`, an infeasible force program is solved in full to name its
    /// binding constraint.
    pub fn evaluate(&mut self, q: &Coords, qdd: &Coords, detail: bool) -> Option<Binding> {
        self.evaluations += 1;
        let model = self.model;
        let m: Motion = model.motion(q, &[0.0; 6], qdd);
        kinematics::inverse(model, &m, &mut self.kin);
        if let Some(b) = self.kinematic_limit() {
            return Some(b);
        }
        let kappa = kinematics::condition_number(model, &m, &mut self.kin);
        if !(kappa <= model.singularity_limit) {
            return Some(Binding::Singularity {
                condition_number: kappa,
                limit: model.singularity_limit,
            });
        }
        let (Some(dm), Some(dd)) = (self.dm, self.dyn_data.as_mut()) else {
            return None;
        };
        if dynamics::inverse(model, dm, &m, &self.kin, dd).is_err() {
            return Some(Binding::SingularForces);
        }
        self.actuators(detail).or_else(|| self.supports(&m, detail))
    }

    /// The kinematics of the last pose evaluated.
    pub(crate) fn kinematics(&self) -> &KinematicsData {
        &self.kin
    }

    /// The leg forces of the last pose evaluated (N; empty without dynamics).
    pub(crate) fn forces(&self) -> &[f64] {
        self.dyn_data.as_ref().map_or(&[], |d| &d.forces)
    }

    /// The actuators' force distribution at the state `evaluate` set up.
    fn actuators(&mut self, detail: bool) -> Option<Binding> {
        let (model, dm, dd) = (self.model, self.dm?, self.dyn_data.as_mut()?);
        if !detail {
            let s = dynamics::decide(model, dm, &self.kin, dd);
            return (!s.feasible()).then_some(Binding::Actuators(s));
        }
        let o = dynamics::distribute(model, dm, &self.kin, dd);
        if o.status.feasible() {
            return None;
        }
        Some(match o.binding {
            Some(c) if o.status.infeasible() => Binding::Actuator {
                constraint: dm.program.describe(c),
            },
            _ => Binding::ForceSolver(o.status),
        })
    }

    /// The payload's hinges, then the machine's feet.
    fn supports(&mut self, m: &Motion, detail: bool) -> Option<Binding> {
        let (model, dm) = (self.model, self.dm?);
        if let (Some(hm), Some(hd)) = (self.hinges, self.hinge_data.as_mut()) {
            let load = Load::payload(hm, &dm.gravity, &dm.external, m);
            if let Some(b) = support(hm, &load, hd, detail, Held::Payload) {
                return Some(b);
            }
        }
        if let (Some(feet), Some(fd)) = (self.feet, self.feet_data.as_mut()) {
            let load = Load::machine(model, dm, &dm.external, m, &self.kin);
            return support(feet, &load, fd, detail, Held::Machine);
        }
        None
    }

    /// The first leg outside its usable stroke or joint-angle limits.
    fn kinematic_limit(&self) -> Option<Binding> {
        self.model
            .legs
            .iter()
            .zip(&self.kin.legs)
            .find_map(|(leg, s)| {
                kinematics::leg_excess(leg, s)
                    .first_static()
                    .map(|limit| Binding::Leg {
                        leg: leg.name.clone(),
                        limit,
                    })
            })
    }
}

/// The supports' balance: None when they hold, else what gives way.
fn support(
    hm: &HingeModel,
    load: &Load,
    d: &mut HingeData,
    detail: bool,
    held: Held,
) -> Option<Binding> {
    if !detail {
        let status = hinges::decide(hm, load, d);
        return (!status.feasible()).then_some(Binding::Supports { held, status });
    }
    let o = hinges::balance(hm, load, d);
    if o.status.feasible() {
        return None;
    }
    Some(match o.binding {
        Some(c) if o.status.infeasible() => Binding::Support {
            held,
            what: hinges::describe(hm, c, &d.program.x),
        },
        _ => Binding::SupportSolver {
            held,
            status: o.status,
        },
    })
}
