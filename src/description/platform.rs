//! The platform as a caller describes it: its legs (explicit or a symmetric layout), neutral
//! pose, pivot, masses, gas reservoirs, hydraulic supply and the feet it stands on.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::body::BodyDescription;
use super::hinge::HingeDescription;
use super::leg::LegDescription;

/// A parallel platform: its legs (explicit, generated from a symmetric layout, or both),
/// its neutral pose, an optional fixed pivot and its singularity limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlatformDescription {
    /// Short identifier, e.g. `hexapod-6x3`.
    pub name: String,
    /// Where the numbers come from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Every assumption made where the source is silent.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub assumptions: Vec<String>,
    /// The usual symmetric 6-leg layout; it expands to six explicit legs placed before `legs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetric: Option<SymmetricLayout>,
    /// Explicit legs (after the generated ones, if any).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub legs: Vec<LegDescription>,
    /// Neutral pose, absolute in B. Default: zero attitude at the symmetric layout's
    /// `neutral_height_m`, or else at the height where the legs are at mid-stroke on
    /// average (a platform with a pivot: at the pivot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neutral_pose: Option<PoseDescription>,
    /// A fixed pivot (universal or spherical joint) that removes degrees of freedom.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pivot: Option<PivotDescription>,
    /// A pose whose scaled-Jacobian 2-norm condition number exceeds this is a singularity
    /// violation (dimensionless, > 1). Default 100.
    #[serde(default = "default_singularity_limit")]
    pub singularity_limit: f64,
    /// Length (m) that scales the Jacobian's rotational columns so that its condition number
    /// is dimensionless. Default: the mean distance of the platform joints from P's origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub characteristic_length_m: Option<f64>,
    /// The moving platform's own mass properties (without payload); absent means massless.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<BodyDescription>,
    /// Gas reservoirs shared by `gas_spring` legs (by `group` name).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gas_groups: Vec<GasGroupDescription>,
    /// The hydraulic supply of the hydraulic legs: pumps and accumulators on a ring main.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hydraulic_supply: Option<HydraulicSupplyDescription>,
    /// The machine standing on the floor: the base's mass and its feet. With it (and
    /// dynamics), the check and the tip-over limits include the machine tipping or sliding
    /// on the floor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_supports: Option<BaseSupportsDescription>,
}

/// The base frame and the feet it stands on, in B.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseSupportsDescription {
    /// Mass properties of the fixed base (in B): frame, ballast, the pumps on it.
    pub base: BodyDescription,
    /// The feet (3 to 16), positions in B; usually `resting` with the floor's friction,
    /// or `bolted` to a foundation.
    pub feet: Vec<HingeDescription>,
}

/// Pumps and accumulators feeding the hydraulic legs on a ring main. The demand
/// is sum_i A_i |l'_i| (bore area when extending, annulus when retracting); what the pumps do
/// not deliver comes out of the accumulators, whose gas (isothermal, p V = p_0 V_0) sets the
/// supply pressure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HydraulicSupplyDescription {
    /// Pump delivery (m^3/s), taken as constant at the supply pressure.
    pub pump_flow_m3_s: f64,
    /// Pressure the accumulators are charged to, and start at (Pa).
    pub supply_pressure_pa: f64,
    /// Total accumulator volume (m^3).
    pub accumulator_volume_m3: f64,
    /// Accumulator gas pre-charge (Pa): below it they are empty.
    pub precharge_pa: f64,
    /// Lowest acceptable supply pressure (Pa); default the pre-charge (accumulators empty).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_pressure_pa: Option<f64>,
}

/// A gas reservoir shared by gas-spring legs: p = p_0 (V_0 / V)^n, V = V_0 + sum_k A_k s_k,
/// with the strokes s_k measured from the retracted ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GasGroupDescription {
    pub name: String,
    /// Gas volume with every leg of the group retracted, reservoir included (m^3).
    pub volume_m3: f64,
    /// Absolute pressure at that volume (Pa).
    pub pressure_pa: f64,
    /// Polytropic exponent n (1.4 adiabatic air, 1.0 isothermal). Default 1.4.
    #[serde(default = "adiabatic")]
    pub polytropic_exponent: f64,
    /// Ambient pressure on the other side of the pistons (Pa). Default 101325.
    #[serde(default = "super::atmosphere_pa")]
    pub ambient_pressure_pa: f64,
}

fn adiabatic() -> f64 {
    1.4
}

pub fn default_singularity_limit() -> f64 {
    100.0
}

/// A pose given in B: position (m) and roll, pitch, yaw (deg).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseDescription {
    #[serde(default)]
    pub x_m: f64,
    #[serde(default)]
    pub y_m: f64,
    #[serde(default)]
    pub z_m: f64,
    #[serde(default)]
    pub roll_deg: f64,
    #[serde(default)]
    pub pitch_deg: f64,
    #[serde(default)]
    pub yaw_deg: f64,
}

/// The usual description of a hexapod: joints in three pairs on a base circle and a platform
/// circle. Base pair k is centred at `base_pair_center_deg + 120 k`, its joints
/// `base_pair_separation_deg` apart; platform pairs are centred 60 deg further on. The legs of
/// a base pair go to the two neighbouring platform pairs (the classic 6-6 zig-zag).
/// Angles are measured in the joint planes from x towards y.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SymmetricLayout {
    /// Radius of the base joint circle (m).
    pub base_radius_m: f64,
    /// Radius of the platform joint circle (m).
    pub platform_radius_m: f64,
    /// Angle between the two joints of a base pair, seen from B's origin (deg).
    pub base_pair_separation_deg: f64,
    /// Angle between the two joints of a platform pair, seen from P's origin (deg).
    pub platform_pair_separation_deg: f64,
    /// Angle of the first base pair's centre line (deg). Default 0.
    #[serde(default)]
    pub base_pair_center_deg: f64,
    /// Height of P's origin above B's at the neutral pose (m). Default: the height at which
    /// the legs are at mid-stroke.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neutral_height_m: Option<f64>,
    /// Prefix of the generated leg names (`<prefix>1` ... `<prefix>6`). Default `L`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name_prefix: Option<String>,
    /// CallContext, joints, actuator and masses shared by the six legs; its joint positions must
    /// be absent (the layout places them).
    pub leg: LegDescription,
}

/// Kind of a fixed pivot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PivotKind {
    /// Universal joint: first axis B's y (pitch), second axis P's x (roll), so the attitude is
    /// Ry(pitch) Rx(roll); free DOF roll and pitch.
    Universal,
    /// Spherical joint: free DOF roll, pitch and yaw.
    Spherical,
}

/// A joint that fixes one point of the platform to the base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PivotDescription {
    pub kind: PivotKind,
    /// Joint centre in B (m).
    #[schema(min_items = 3, max_items = 3)]
    pub center_base_m: [f64; 3],
    /// The same point in P (m).
    #[schema(min_items = 3, max_items = 3)]
    pub center_platform_m: [f64; 3],
}
