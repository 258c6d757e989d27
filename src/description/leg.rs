//! One leg as a caller describes it: joint centres, length and rate limits, joints,
//! actuator, masses and friction.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// One leg: two joint centres, its length limits, rate limits, joints, actuator and masses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LegDescription {
    /// Name used in reports. Default `L<index+1>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Base joint centre in B (m).
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_joint_m: Option<[f64; 3]>,
    /// Platform joint centre in P (m).
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_joint_m: Option<[f64; 3]>,
    /// Length between joint centres with the actuator fully retracted (m).
    pub min_length_m: f64,
    /// Length between joint centres with the actuator fully extended (m).
    pub max_length_m: f64,
    /// Part of the stroke kept free at the retracted end (m); the usable stroke starts here.
    #[serde(default)]
    pub stroke_margin_retracted_m: f64,
    /// Part of the stroke kept free at the extended end (m).
    #[serde(default)]
    pub stroke_margin_extended_m: f64,
    /// Largest allowed |l'| (m/s).
    pub max_speed_m_s: f64,
    /// Largest allowed |l''| (m/s^2).
    pub max_acceleration_m_s2: f64,
    /// The joint at the base end.
    #[serde(default)]
    pub base_joint: JointDescription,
    /// The joint at the platform end.
    #[serde(default)]
    pub platform_joint: JointDescription,
    /// The actuator; absent means an actuated leg without force data. A `gas_spring` leg is
    /// passive: it is monitored but does not count as an actuator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<ActuatorDescription>,
    /// Mass properties of the two leg bodies; absent means a massless leg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<LegMassDescription>,
    /// Friction in the leg, added to the force it needs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionDescription>,
    /// Axial stiffness, for the natural frequencies: the oil columns of a hydraulic
    /// cylinder, or a given value. A gas-spring leg needs none (its reservoir sets it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<StiffnessDescription>,
}

/// A leg's axial stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StiffnessDescription {
    /// The oil in both chambers of the leg's hydraulic cylinder (its areas from the
    /// actuator): k = beta (A1^2 / V1 + A2^2 / V2), V1 = V1_0 + A1 s, V2 = V2_0 + A2 (S - s),
    /// s the stroke, S the full stroke; so k depends on the stroke.
    Oil {
        /// Effective bulk modulus of the oil (Pa), gas and hose compliance included.
        bulk_modulus_pa: f64,
        /// Oil volume on the bore side with the piston fully retracted: valve block,
        /// pipes, dead space (m^3).
        #[serde(default)]
        dead_volume_bore_m3: f64,
        /// The same on the rod side with the piston fully extended (m^3).
        #[serde(default)]
        dead_volume_annulus_m3: f64,
    },
    /// A constant stiffness (N/m): a ball screw, a measured value.
    Given { stiffness_n_m: f64 },
}

/// Coulomb plus viscous friction, smoothed: F = coulomb tanh(l' / smoothing) + viscous l'.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrictionDescription {
    /// Coulomb force (N).
    #[serde(default)]
    pub coulomb_n: f64,
    /// Viscous coefficient (N s/m).
    #[serde(default)]
    pub viscous_n_s_m: f64,
    /// Speed over which the Coulomb term builds up (m/s). Default 0.01.
    #[serde(default = "default_smoothing")]
    pub smoothing_m_s: f64,
}

fn default_smoothing() -> f64 {
    0.01
}

/// Kind of a leg-end joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    #[default]
    Universal,
    Spherical,
}

/// A leg-end joint and its angle limit.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JointDescription {
    #[serde(default)]
    pub kind: JointKind,
    /// Largest allowed angle between the leg axis and the joint's reference axis (deg);
    /// absent means not monitored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_deg: Option<f64>,
    /// Reference axis (in B for a base joint, in P for a platform joint), pointing along the
    /// leg from base to platform. Default: the leg's direction at the neutral pose.
    #[schema(min_items = 3, max_items = 3)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 3]>,
}

/// The actuator block of a leg (used for forces and capacity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActuatorDescription {
    /// Double-acting hydraulic cylinder.
    Hydraulic {
        /// Piston (bore side) area (m^2).
        bore_area_m2: f64,
        /// Annulus (rod side) area (m^2).
        annulus_area_m2: f64,
        /// Supply pressure (Pa).
        supply_pressure_pa: f64,
        /// Tank (return) pressure (Pa). Default 0.
        #[serde(default)]
        tank_pressure_pa: f64,
        /// Valve no-load flow at full opening (m^3/s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        no_load_flow_m3_s: Option<f64>,
    },
    /// Double-acting pneumatic cylinder.
    Pneumatic {
        /// Head-side area (m^2).
        head_area_m2: f64,
        /// Rod-side area (m^2).
        rod_area_m2: f64,
        /// Supply pressure, absolute (Pa).
        supply_pressure_pa: f64,
        /// Exhaust pressure, absolute (Pa). Default 101325.
        #[serde(default = "super::atmosphere_pa")]
        exhaust_pressure_pa: f64,
    },
    /// Electric actuator with force limits, optionally falling with speed.
    Electric {
        /// Largest push force (N).
        max_push_n: f64,
        /// Largest pull force (N).
        max_pull_n: f64,
        /// Force limit against speed, for both directions: points [|speed| (m/s), force
        /// (N)] with increasing speeds, linear between them and flat beyond the last (the
        /// motor's constant-power and voltage limits). Absent: the limits hold at any speed.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        force_speed_curve: Vec<[f64; 2]>,
    },
    /// Force limits given directly.
    Given {
        /// Largest push force (N).
        max_push_n: f64,
        /// Largest pull force (N).
        max_pull_n: f64,
    },
    /// Passive gas spring on a shared reservoir (its force follows from the pose).
    GasSpring {
        /// Piston area (m^2).
        area_m2: f64,
        /// Name of the reservoir group the leg shares.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        group: Option<String>,
    },
}

impl ActuatorDescription {
    /// Whether the leg is driven (a gas spring is passive).
    pub fn is_actuated(&self) -> bool {
        !matches!(self, ActuatorDescription::GasSpring { .. })
    }
}

/// The two bodies of a leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LegMassDescription {
    /// The cylinder, pivoting at the base joint.
    pub cylinder: LegPartDescription,
    /// Rod and piston, pivoting at the platform joint.
    pub rod: LegPartDescription,
}

/// Mass properties of one leg body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LegPartDescription {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Distance of the centre of mass from the body's own joint, along the leg (m).
    pub com_from_joint_m: f64,
    /// Moment of inertia about the leg axis through the centre of mass (kg m^2).
    #[serde(default)]
    pub inertia_axial_kg_m2: f64,
    /// Moment of inertia about a transverse axis through the centre of mass (kg m^2).
    #[serde(default)]
    pub inertia_transverse_kg_m2: f64,
}
