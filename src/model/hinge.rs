//! A payload hinge's validated kind: how it holds the payload. Resolved from the caller's
//! `HingeType` (input) into `HingeKind` (validated), with its numbers, once.

use crate::description::{HingeDescription, HingeType};
use crate::ground::error::Errors;

/// How a hinge holds the payload (validated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HingeKind {
    /// Takes a force in any direction.
    Bolted,
    /// Pushes only, along its normal, with Coulomb friction mu across it.
    Resting { friction_coefficient: f64 },
    /// Takes a force in the plane of its two struts only (plane normal in P).
    Bipod { plane_normal_p: [f64; 3] },
}

impl HingeKind {
    /// The kind as a caller names it.
    pub(crate) fn typ(self) -> HingeType {
        match self {
            HingeKind::Bolted => HingeType::Bolted,
            HingeKind::Resting { .. } => HingeType::Resting,
            HingeKind::Bipod { .. } => HingeType::Bipod,
        }
    }
}

impl HingeDescription {
    /// A hinge of a validated kind at `position_m` (for presets and tests).
    pub fn new(position_m: [f64; 3], kind: HingeKind) -> Self {
        let (mu, plane) = match kind {
            HingeKind::Bolted => (None, None),
            HingeKind::Resting {
                friction_coefficient,
            } => (Some(friction_coefficient), None),
            HingeKind::Bipod { plane_normal_p } => (None, Some(plane_normal_p)),
        };
        Self {
            name: None,
            position_m,
            kind: kind.typ(),
            friction_coefficient: mu,
            plane_normal_p: plane,
            normal_p: crate::description::up(),
            capacity_n: None,
        }
    }

    pub(crate) fn kind(&self, f: &str, e: &mut Errors) -> HingeKind {
        let mut forbid = |present: bool, name: &str, kind: &str| {
            if present {
                e.push(
                    format!("{f}.{name}"),
                    format!("a {kind} hinge takes no {name}"),
                );
            }
        };
        match self.kind {
            HingeType::Bolted => {
                forbid(
                    self.friction_coefficient.is_some(),
                    "friction_coefficient",
                    "bolted",
                );
                forbid(self.plane_normal_p.is_some(), "plane_normal_p", "bolted");
                HingeKind::Bolted
            }
            HingeType::Resting => {
                forbid(self.plane_normal_p.is_some(), "plane_normal_p", "resting");
                let mu = self.friction_coefficient.unwrap_or(f64::NAN);
                HingeKind::Resting {
                    friction_coefficient: mu,
                }
            }
            HingeType::Bipod => {
                forbid(
                    self.friction_coefficient.is_some(),
                    "friction_coefficient",
                    "bipod",
                );
                let Some(plane_normal_p) = self.plane_normal_p else {
                    e.push(
                        format!("{f}.plane_normal_p"),
                        "a bipod hinge needs the normal of its strut plane",
                    );
                    return HingeKind::Bipod {
                        plane_normal_p: [0.0, 0.0, 0.0],
                    };
                };
                HingeKind::Bipod { plane_normal_p }
            }
        }
    }
}
