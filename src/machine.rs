//! The machine a request is about, resolved once: the validated platform, and when forces
//! are asked for its dynamics, the payload's hinges and the base's feet. The one place the
//! check, the tip-over search and the advice meet: each reads a `&Machine`, none rebuilds it.

use std::borrow::Cow;

use crate::dynamics::{self, DynamicsModel};
use crate::error::Result;
use crate::hinges::HingeModel;
use crate::model::Platform;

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
