//! The validated, immutable platform model (Pinocchio's Model). `validate` builds it once
//! from a `PlatformDescription`; every computation reads it and none changes it. Everything
//! the hot loops need is resolved here, so per-sample code never looks at an input type:
//! actuators as capacities, valve and gas-spring data, leg masses and friction as numbers,
//! gas groups as indices, the pivot as a `Mobility`.

mod body;
pub mod derate;
mod hinge;
pub mod kinematics;
pub mod presets;
pub(crate) mod validate;

use nalgebra::{Vector3, Vector6};

use crate::description::{JointKind, PlatformDescription};
use crate::ground::pose::{Coords, Motion};

pub use body::Body;
pub use hinge::HingeKind;

/// Most legs a platform may have (a 6x3 hexapod has 9; redundant machines a few more).
pub(crate) const MAX_LEGS: usize = 64;
/// Most points of a force-speed curve.
pub(crate) const MAX_CURVE_POINTS: usize = 64;

/// A leg-end joint, ready for the hot loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub kind: JointKind,
    /// Unit reference axis (in B for a base joint, in P for a platform joint).
    pub axis: Vector3<f64>,
    /// Largest allowed angle to the reference axis (rad), if monitored.
    pub max_angle_rad: Option<f64>,
    /// Its cosine (-inf when not monitored, so that no angle is beyond it): angles compare
    /// as cosines.
    pub max_angle_cos: f64,
}

/// A joint angle against its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleExcess {
    /// Past the limit (cos angle < cos max).
    pub beyond: bool,
    /// The angle (rad) and how far past the limit it is (rad); computed only when `beyond`
    /// (0 and -1 otherwise), so that a sample within pays for no arc cosine.
    pub angle_rad: f64,
    pub excess_rad: f64,
}

impl Joint {
    /// The angle whose cosine is `cos` against this joint's limit (never beyond when the
    /// angle is not monitored).
    #[inline(always)]
    pub(crate) fn angle_excess(&self, cos: f64) -> AngleExcess {
        if cos < self.max_angle_cos {
            let angle = cos.clamp(-1.0, 1.0).acos();
            AngleExcess {
                beyond: true,
                angle_rad: angle,
                excess_rad: angle - self.max_angle_rad.unwrap_or(std::f64::consts::PI),
            }
        } else {
            AngleExcess {
                beyond: false,
                angle_rad: 0.0,
                excess_rad: -1.0,
            }
        }
    }
}

/// What drives (or springs) a leg, resolved from its actuator block (BRIEF section 5).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Actuator {
    /// Push and pull capacity (N), when the data give one: hydraulic
    /// F_push = p_s A_bore - p_t A_annulus, F_pull = p_s A_annulus - p_t A_bore; pneumatic
    /// likewise with head and rod areas and the exhaust pressure; electric and given directly.
    pub capacity: Option<(f64, f64)>,
    /// An electric actuator's force limit against |speed|: [m/s, N] points, increasing
    /// speeds, linear between them and flat beyond; empty when the limit holds at any speed.
    pub speed_curve: Vec<[f64; 2]>,
    /// A hydraulic cylinder's areas and supply, for the valve envelope and the supply demand.
    pub hydraulic: Option<Hydraulic>,
    /// A passive gas spring: its piston area and its reservoir.
    pub gas_spring: Option<GasSpring>,
}

/// A hydraulic cylinder's data beyond its capacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydraulic {
    pub bore_m2: f64,
    pub annulus_m2: f64,
    pub supply_pa: f64,
    /// Valve no-load flow at full opening (m^3/s), when known.
    pub no_load_flow_m3_s: Option<f64>,
}

/// A gas-spring leg: f = (p - p_amb) A, with p its group's pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GasSpring {
    pub area_m2: f64,
    /// Index into `Platform::gas_groups`; `None` when the leg names no group of the
    /// platform (refused once forces are asked for).
    pub group: Option<usize>,
}

/// Mass properties of a leg's two bodies, ready for the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegInertia {
    pub cylinder_mass_kg: f64,
    /// Cylinder centre of mass from the base joint (m).
    pub cylinder_com_m: f64,
    pub rod_mass_kg: f64,
    /// Rod centre of mass from the platform joint (m).
    pub rod_com_m: f64,
    /// Sum of the two transverse inertias about their centres of mass (kg m^2).
    pub transverse_kg_m2: f64,
}

/// A leg's axial stiffness, resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LegStiffness {
    /// Oil columns: k = beta (A1^2 / (V1_0 + A1 s) + A2^2 / (V2_0 + A2 (S - s))).
    Oil {
        bulk_pa: f64,
        bore_m2: f64,
        annulus_m2: f64,
        dead_bore_m3: f64,
        dead_annulus_m3: f64,
    },
    /// A constant (N/m).
    Given(f64),
}

impl LegStiffness {
    /// The stiffness (N/m) at stroke `s` of a full stroke `full` (m).
    #[inline]
    pub fn at(&self, s: f64, full: f64) -> f64 {
        match *self {
            LegStiffness::Oil {
                bulk_pa,
                bore_m2,
                annulus_m2,
                dead_bore_m3,
                dead_annulus_m3,
            } => {
                let v1 = dead_bore_m3 + bore_m2 * s.clamp(0.0, full);
                let v2 = dead_annulus_m3 + annulus_m2 * (full - s).clamp(0.0, full);
                bulk_pa * (bore_m2 * bore_m2 / v1 + annulus_m2 * annulus_m2 / v2)
            }
            LegStiffness::Given(k) => k,
        }
    }
}

/// F = coulomb tanh(l'/smoothing) + viscous l'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    pub coulomb_n: f64,
    pub viscous_n_s_m: f64,
    pub smoothing_m_s: f64,
}

impl Friction {
    /// Friction force opposing the rate `rate` (N, positive for an extending leg).
    #[inline]
    pub fn force(&self, rate: f64) -> f64 {
        self.coulomb_n * (rate / self.smoothing_m_s).tanh() + self.viscous_n_s_m * rate
    }

    /// How far the force may rise above `force(rate)` and fall below it for rates within
    /// `by` (m/s, >= 0) of `rate` (N, both >= 0): the force rises with the rate (both
    /// coefficients >= 0), so the range's ends bound it. Exactly 0 for `by` = 0; an
    /// unbounded `by` gives the Coulomb term's reach and, with a viscous term, infinity.
    pub fn spread(&self, rate: f64, by: f64) -> (f64, f64) {
        if by == 0.0 {
            return (0.0, 0.0);
        }
        let coulomb = |r: f64| self.coulomb_n * (r / self.smoothing_m_s).tanh();
        let viscous = if self.viscous_n_s_m == 0.0 {
            0.0
        } else {
            self.viscous_n_s_m * by
        };
        let c = coulomb(rate);
        // Slack for the rounding of the forces these differences stand for.
        let slack = 4.0 * f64::EPSILON * (self.coulomb_n + self.viscous_n_s_m * (rate.abs() + by));
        (
            coulomb(rate + by) - c + viscous + slack,
            c - coulomb(rate - by) + viscous + slack,
        )
    }
}

/// One validated leg. Lengths are between joint centres.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    pub name: String,
    /// b_i in B (m).
    pub base: Vector3<f64>,
    /// p_i in P (m).
    pub platform: Vector3<f64>,
    pub min_length_m: f64,
    pub max_length_m: f64,
    /// Stroke kept free at the retracted end (m).
    pub stroke_margin_retracted_m: f64,
    /// Stroke kept free at the extended end (m).
    pub stroke_margin_extended_m: f64,
    /// The usable stroke [margin_retracted, stroke - margin_extended] (m), resolved once:
    /// the hot loop compares against it every sample.
    pub usable_stroke_m: (f64, f64),
    pub max_speed_m_s: f64,
    pub max_acceleration_m_s2: f64,
    pub base_joint: Joint,
    pub platform_joint: Joint,
    /// Driven (counts towards the DOF and the singularity check) or passive (gas spring).
    pub actuated: bool,
    pub actuator: Actuator,
    /// `None` for a massless leg.
    pub inertia: Option<LegInertia>,
    pub friction: Option<Friction>,
    /// Axial stiffness, when described (natural frequencies).
    pub stiffness: Option<LegStiffness>,
}

impl Leg {
    /// Full mechanical stroke (m).
    pub(crate) fn stroke_m(&self) -> f64 {
        self.max_length_m - self.min_length_m
    }

    /// Push and pull capacity (N) of the actuator, when it has one (a gas spring has none:
    /// its force follows from the pose).
    pub(crate) fn capacity_n(&self) -> Option<(f64, f64)> {
        self.actuator.capacity
    }

    /// Push and pull capacity (N) at leg rate `rate` (m/s): `capacity_n` capped by an
    /// electric actuator's force-speed curve.
    #[inline]
    pub(crate) fn capacity_at(&self, rate: f64) -> Option<(f64, f64)> {
        let (push, pull) = self.capacity_n()?;
        if self.speed_dependent() {
            let cap = curve_at(&self.actuator.speed_curve, rate.abs());
            Some((push.min(cap), pull.min(cap)))
        } else {
            Some((push, pull))
        }
    }

    /// The least push and pull capacity (N) at any rate within `by` (m/s, >= 0) of `rate`:
    /// `capacity_at`'s least over |rate| in [|rate| - by, |rate| + by] (at least 0), the
    /// piecewise-linear curve's least at the range's ends or a corner inside. The same as
    /// `capacity_at(rate)` for `by` = 0.
    pub(crate) fn least_capacity(&self, rate: f64, by: f64) -> Option<(f64, f64)> {
        let (push, pull) = self.capacity_n()?;
        if !self.speed_dependent() {
            return Some((push, pull));
        }
        let curve = &self.actuator.speed_curve;
        let (lo, hi) = ((rate.abs() - by).max(0.0), rate.abs() + by);
        let corners = curve.iter().filter(|p| p[0] > lo && p[0] < hi);
        let cap = corners.fold(curve_at(curve, lo).min(curve_at(curve, hi)), |c, p| {
            c.min(p[1])
        });
        Some((push.min(cap), pull.min(cap)))
    }

    /// Whether the capacity depends on speed.
    #[inline]
    pub(crate) fn speed_dependent(&self) -> bool {
        !self.actuator.speed_curve.is_empty()
    }

    /// `capacity_at(rate)` for a leg whose capacity depends on speed; None for the others,
    /// whose constant `capacity_n` holds.
    #[inline]
    pub(crate) fn derated_capacity(&self, rate: f64) -> Option<(f64, f64)> {
        if self.speed_dependent() {
            self.capacity_at(rate)
        } else {
            None
        }
    }

    /// Usable stroke range [margin_retracted, stroke - margin_extended] (m).
    #[inline(always)]
    pub(crate) fn usable_stroke_m(&self) -> (f64, f64) {
        self.usable_stroke_m
    }

    /// Inside the mechanical length range [min_length, max_length].
    pub(crate) fn within_stroke(&self, length_m: f64) -> bool {
        length_m >= self.min_length_m && length_m <= self.max_length_m
    }
}

/// Piecewise-linear value of `curve` ([x, y] with increasing x) at `x`, flat outside.
fn curve_at(curve: &[[f64; 2]], x: f64) -> f64 {
    let k = curve.partition_point(|p| p[0] <= x);
    if k == 0 {
        return curve[0][1];
    }
    if k == curve.len() {
        return curve[k - 1][1];
    }
    let (a, b) = (curve[k - 1], curve[k]);
    a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
}

/// How the platform may move. A pivot fixes one platform point to the base: the platform
/// point `center_platform` (in P) stays at `center_base` (in B).
#[derive(Debug, Clone, PartialEq)]
pub enum Mobility {
    /// Six degrees of freedom.
    Free,
    /// Universal joint: first axis B's y (pitch), second P's x (roll); free DOF roll and
    /// pitch. Its reactions: three forces and the torque about its cross axis.
    Universal {
        center_base: Vector3<f64>,
        center_platform: Vector3<f64>,
    },
    /// Spherical joint: free DOF roll, pitch and yaw. Its reactions: three forces.
    Spherical {
        center_base: Vector3<f64>,
        center_platform: Vector3<f64>,
    },
}

/// Names of a pivot's reaction unknowns, in order (a spherical joint has the first three).
pub(crate) const REACTION_NAMES: [&str; 4] = ["x", "y", "z", "cross-axis torque"];

impl Mobility {
    /// Which of the six coordinates a trajectory may move.
    pub fn free_dofs(&self) -> [bool; 6] {
        match self {
            Mobility::Free => [true; 6],
            Mobility::Universal { .. } => [false, false, false, true, true, false],
            Mobility::Spherical { .. } => [false, false, false, true, true, true],
        }
    }

    /// The pivot's centre in B and in P, when there is one.
    pub fn pivot(&self) -> Option<(&Vector3<f64>, &Vector3<f64>)> {
        match self {
            Mobility::Free => None,
            Mobility::Universal {
                center_base,
                center_platform,
            }
            | Mobility::Spherical {
                center_base,
                center_platform,
            } => Some((center_base, center_platform)),
        }
    }

    /// Unit axes (in B) spanning the pivot's angular velocities, and how many there are (none
    /// for a free platform). An array, not a vector: the hot loop calls this per sample.
    #[inline]
    pub(crate) fn axes(&self, m: &Motion) -> ([Vector3<f64>; 3], usize) {
        match self {
            Mobility::Free => ([Vector3::zeros(); 3], 0),
            // omega = pitch' y + roll' Ry(pitch) x: the second column of R is not it, but
            // R x with yaw = 0 is Ry(pitch) x (Rx leaves x alone).
            Mobility::Universal { .. } => (
                [m.rotation * Vector3::x(), Vector3::y(), Vector3::zeros()],
                2,
            ),
            Mobility::Spherical { .. } => ([Vector3::x(), Vector3::y(), Vector3::z()], 3),
        }
    }

    /// Number of reaction unknowns the pivot adds to the force program.
    pub(crate) fn reaction_count(&self) -> usize {
        match self {
            Mobility::Free => 0,
            Mobility::Universal { .. } => 4,
            Mobility::Spherical { .. } => 3,
        }
    }

    /// The wrench columns (at P's origin, in B) of the reaction unknowns at motion `m`: unit
    /// forces at the pivot point and, for a universal joint, the unit torque about the cross
    /// axis (perpendicular to both of its axes). Written into `out`; returns how many.
    #[inline]
    pub(crate) fn reaction_columns(&self, m: &Motion, out: &mut [Vector6<f64>; 4]) -> usize {
        let Some((_, center_platform)) = self.pivot() else {
            return 0;
        };
        let rc = m.rotation * center_platform;
        for (j, e) in [Vector3::x(), Vector3::y(), Vector3::z()]
            .iter()
            .enumerate()
        {
            let c = rc.cross(e);
            out[j] = Vector6::new(e.x, e.y, e.z, c.x, c.y, c.z);
        }
        if let Mobility::Universal { .. } = self {
            let (axes, _) = self.axes(m);
            let cross = axes[0].cross(&axes[1]).normalize();
            out[3] = Vector6::new(0.0, 0.0, 0.0, cross.x, cross.y, cross.z);
        }
        self.reaction_count()
    }
}

/// A validated gas group: p = p_0 (V_0 / V)^n, V = V_0 + sum_k A_k s_k over its legs.
#[derive(Debug, Clone, PartialEq)]
pub struct GasGroup {
    pub name: String,
    pub volume_m3: f64,
    pub pressure_pa: f64,
    pub exponent: f64,
    pub ambient_pa: f64,
}

/// Pumps and accumulators feeding the hydraulic legs, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supply {
    pub pump_flow_m3_s: f64,
    pub supply_pressure_pa: f64,
    pub accumulator_volume_m3: f64,
    pub precharge_pa: f64,
    /// Lowest acceptable supply pressure (Pa): the given one, or the pre-charge.
    pub min_pressure_pa: f64,
}

/// The validated platform.
#[derive(Debug, Clone)]
pub struct Platform {
    pub name: String,
    pub legs: Vec<Leg>,
    /// Indices of the actuated legs.
    pub actuated: Vec<usize>,
    /// Neutral pose, absolute generalised coordinates (m, rad).
    pub neutral: Coords,
    pub mobility: Mobility,
    pub singularity_limit: f64,
    pub characteristic_length_m: f64,
    /// The moving platform's own mass properties in P (zero when it has none).
    pub body: Body,
    /// Gas reservoirs of the gas-spring legs.
    pub gas_groups: Vec<GasGroup>,
    pub supply: Option<Supply>,
    /// The fixed base's mass properties in B, when the platform describes its feet.
    pub base: Option<Body>,
    /// The description with every generated leg written out (and the feet, as given).
    pub description: PlatformDescription,
}

impl Platform {
    /// Which of the six coordinates the caller may move.
    pub fn free_dofs(&self) -> [bool; 6] {
        self.mobility.free_dofs()
    }

    /// Number of free coordinates.
    pub(crate) fn free_count(&self) -> usize {
        self.free_dofs().iter().filter(|f| **f).count()
    }

    /// The motion state of coordinates and derivatives; a pivot imposes the translation.
    #[inline]
    pub fn motion(&self, q: &Coords, qd: &Coords, qdd: &Coords) -> Motion {
        let mut m = Motion::from_coords(q, qd, qdd);
        if let Some((center_base, center_platform)) = self.mobility.pivot() {
            m.pin(center_base, center_platform);
        }
        m
    }

    /// The motion state at rest at `q`.
    pub(crate) fn at_rest(&self, q: &Coords) -> Motion {
        self.motion(q, &[0.0; 6], &[0.0; 6])
    }
}
