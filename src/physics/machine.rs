//! The machine a request is about, resolved once: the validated platform, and when forces
//! are asked for its dynamics, the payload's hinges and the base's feet. The one place the
//! check, the tip-over search and the advice meet: each reads a `&Machine`, none rebuilds it.

use std::borrow::Cow;

use crate::ground::error::Result;
use crate::model::Platform;
use crate::physics::dynamics::{self, DynamicsModel};
use crate::physics::hinges::HingeModel;

/// A platform with what its forces need.
#[derive(Debug, Clone)]
pub struct Machine {
    /// A preset (borrowed, validated once per process) or a caller's own platform.
    pub platform: Cow<'static, Platform>,
    /// The dynamics, when there is something to move (a payload or a platform body).
    pub dynamics: Option<DynamicsModel>,
    /// The payload's hinges, when described.
    pub hinges: Option<HingeModel>,
    /// The base's feet under the whole machine, when the platform describes them (and there
    /// are dynamics).
    pub feet: Option<HingeModel>,
}

impl Machine {
    /// The platform alone: kinematics only.
    pub fn kinematic(platform: Cow<'static, Platform>) -> Self {
        Self {
            platform,
            dynamics: None,
            hinges: None,
            feet: None,
        }
    }

    /// The platform with its dynamics and the payload's hinges; the feet, when the platform
    /// describes them, are resolved here (their force scale is the whole machine's weight).
    pub fn with_dynamics(
        platform: Cow<'static, Platform>,
        dynamics: DynamicsModel,
        hinges: Option<HingeModel>,
    ) -> Result<Self> {
        let feet = match &platform.description.base_supports {
            Some(b) => {
                let body = dynamics::machine_body(&platform, &dynamics);
                Some(HingeModel::with_noun(
                    &b.feet,
                    &body,
                    "platform.base_supports.feet",
                    "foot",
                )?)
            }
            None => None,
        };
        Ok(Self {
            platform,
            dynamics: Some(dynamics),
            hinges,
            feet,
        })
    }

    /// A preset or any platform with dynamics alone (tests, benchmarks).
    pub fn of(platform: &Platform, dynamics: DynamicsModel) -> Result<Self> {
        Self::with_dynamics(Cow::Owned(platform.clone()), dynamics, None)
    }
}

/// What the service shares between threads (presets are `&'static`, a request's machine
/// moves to the CPU pool) must be `Send + Sync`: checked when the crate compiles.
const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<Machine>();
    shared::<Platform>();
    shared::<DynamicsModel>();
    shared::<HingeModel>();
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::description::ActuatorDescription;
    use crate::model::Body;
    use crate::model::kinematics::{self, KinematicsData};
    use crate::model::presets::{self, payloads};
    use crate::physics::dynamics::{DynamicsData, STANDARD_GRAVITY};
    use crate::physics::hinges::{self, HingeData, Load};

    /// The Pinocchio habit: the per-call workspaces (kinematics, dynamics with its force
    /// program and clarabel solvers, hinges) give the same answer, to the bit, when called
    /// again on the same state, also after another state in between.
    #[test]
    fn a_second_call_on_the_same_workspace_gives_the_same_answer() {
        // The pneumatic legs may only pull: their least-squares share pushes, so a bound is
        // active and clarabel solves (its two solvers kept in the workspace).
        let mut d = presets::description("hexapod-6x3-driven-pneumatics").unwrap();
        for l in &mut d.legs {
            if matches!(l.actuator, Some(ActuatorDescription::Pneumatic { .. })) {
                l.actuator = Some(ActuatorDescription::Given {
                    max_push_n: 0.0,
                    max_pull_n: 1e5,
                });
            }
        }
        let p = &Platform::from_description(&d).unwrap();
        let cabin = payloads::get("flight-simulator-cabin").unwrap();
        let body = Body::from_description(&cabin.body, "payload").unwrap();
        let dm = DynamicsModel::new(p, Some(&body), STANDARD_GRAVITY, Default::default()).unwrap();
        let hm = HingeModel::new(&cabin.hinges, &body, "hinges").unwrap();
        let (mut kin, mut out, mut hd) = (
            KinematicsData::new(p),
            DynamicsData::new(p, &dm),
            HingeData::new(&hm),
        );
        let state = |k: f64| {
            let mut q = p.neutral;
            q[2] += 0.2 * k;
            q[4] += 0.05 * k;
            (q, [0.1 * k; 6], [0.5 * k, 0.0, -2.0 * k, 0.1, 0.2 * k, 0.0])
        };
        let mut answer = |k: f64| {
            let (q, qd, qdd) = state(k);
            let m = p.motion(&q, &qd, &qdd);
            kinematics::inverse(p, &m, &mut kin);
            dynamics::inverse(p, &dm, &m, &kin, &mut out).unwrap();
            let o = dynamics::distribute(p, &dm, &kin, &mut out);
            let h = hinges::balance(
                &hm,
                &Load::payload(&hm, &dm.gravity, &dm.external, &m),
                &mut hd,
            );
            let lengths: Vec<f64> = kin.legs.iter().map(|s| s.length + s.acceleration).collect();
            (lengths, out.forces.clone(), o, hd.reactions.clone(), h)
        };
        let first = answer(1.0);
        assert!(first.2.iterations > 0, "clarabel ran: {:?}", first.2);
        assert_eq!(answer(1.0), first, "the same state twice");
        let other = answer(-0.7);
        assert_ne!(other.1, first.1);
        assert_eq!(answer(1.0), first, "after another state");
    }
}
