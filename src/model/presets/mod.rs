//! The five reference platforms of BRIEF section 9 (the wood-processing hexapod in both of its
//! stroke variants), each with its source and every assumption written beside its numbers.
//! They are built and validated once, on first use.

pub mod payloads;

use std::sync::OnceLock;

use crate::description::*;
use crate::ground::error::{Error, FieldError, Result};
use crate::model::Platform;
use crate::model::validate as layout;

/// Names of the built-in platforms, in listing order.
pub const NAMES: [&str; 7] = [
    "wood-pneumatic-0.4",
    "wood-pneumatic-0.8",
    "hydraulic-natural-frequency",
    "hexapod-6x3",
    "hexapod-6x3-driven-pneumatics",
    "two-dof-universal",
    "flight-simulator",
];

/// All presets, validated (built on first call).
pub fn all() -> &'static [Platform] {
    static ALL: OnceLock<Vec<Platform>> = OnceLock::new();
    ALL.get_or_init(|| {
        NAMES
            .iter()
            .map(|n| {
                Platform::from_description(&description(n).expect("listed preset"))
                    .unwrap_or_else(|e| panic!("preset {n} does not validate: {e}"))
            })
            .collect()
    })
}

/// The validated preset `name`, or a not-found error naming the known ones.
pub fn platform(name: &str) -> Result<Platform> {
    get(name).cloned()
}

/// A reference to the validated preset `name`.
pub fn get(name: &str) -> Result<&'static Platform> {
    all().iter().find(|p| p.name == name).ok_or_else(|| {
        Error::NotFound(FieldError::new(
            "platform",
            format!(
                "no preset named '{}'; the presets are: {}",
                crate::ground::error::truncate(name, crate::ground::ceilings::ECHO_CHARS),
                NAMES.join(", ")
            ),
        ))
    })
}

/// The description of preset `name` as written here (before expansion).
pub fn description(name: &str) -> Option<PlatformDescription> {
    Some(match name {
        "wood-pneumatic-0.4" => wood(0.4),
        "wood-pneumatic-0.8" => wood(0.8),
        "hydraulic-natural-frequency" => natural_frequency(),
        "hexapod-6x3" => hexapod_6x3(),
        "hexapod-6x3-driven-pneumatics" => hexapod_6x3_driven_pneumatics(),
        "two-dof-universal" => two_dof(),
        "flight-simulator" => flight_simulator(),
        _ => return None,
    })
}

/// Horizontal distance between the joints of leg 1 of a symmetric layout (m); with it the
/// height for a wanted leg length is sqrt(l^2 - d^2).
fn horizontal_span(layout: &SymmetricLayout) -> f64 {
    let legs = layout::expand(layout);
    let (b, p) = (
        legs[0].base_joint_m.unwrap(),
        legs[0].platform_joint_m.unwrap(),
    );
    ((b[0] - p[0]).powi(2) + (b[1] - p[1]).powi(2)).sqrt()
}

fn height_for_length(layout: &SymmetricLayout, length_m: f64) -> f64 {
    (length_m.powi(2) - horizontal_span(layout).powi(2)).sqrt()
}

fn length_at_height(layout: &SymmetricLayout, height_m: f64) -> f64 {
    (horizontal_span(layout).powi(2) + height_m.powi(2)).sqrt()
}

fn joint(kind: JointKind, max_angle_deg: f64) -> JointDescription {
    JointDescription {
        kind,
        max_angle_deg: Some(max_angle_deg),
        axis: None,
    }
}

fn part(mass_kg: f64, com_m: f64, axial: f64, transverse: f64) -> LegPartDescription {
    LegPartDescription {
        mass_kg,
        com_from_joint_m: com_m,
        inertia_axial_kg_m2: axial,
        inertia_transverse_kg_m2: transverse,
    }
}

/// A leg template with limits; joints and masses filled in by the caller.
fn leg(min_m: f64, max_m: f64, speed: f64, accel: f64) -> LegDescription {
    LegDescription {
        name: None,
        base_joint_m: None,
        platform_joint_m: None,
        min_length_m: min_m,
        max_length_m: max_m,
        stroke_margin_retracted_m: 0.0,
        stroke_margin_extended_m: 0.0,
        max_speed_m_s: speed,
        max_acceleration_m_s2: accel,
        base_joint: joint(JointKind::Universal, 45.0),
        platform_joint: joint(JointKind::Spherical, 45.0),
        actuator: None,
        mass: None,
        friction: None,
        stiffness: None,
    }
}

/// Pneumatic hexapod for wood processing (papers/pneumatic-stewart-wood-processing.md).
fn wood(stroke_m: f64) -> PlatformDescription {
    const DEAD_LENGTH_M: f64 = 0.2;
    let min = stroke_m + DEAD_LENGTH_M;
    let mut l = leg(min, min + stroke_m, 2.0, 40.0);
    l.actuator = Some(ActuatorDescription::Pneumatic {
        head_area_m2: 5e-3,
        rod_area_m2: 2.3e-3,
        supply_pressure_pa: 2.5e6,
        exhaust_pressure_pa: atmosphere_pa(),
    });
    l.mass = Some(LegMassDescription {
        cylinder: part(15.0, 0.5 * min, 0.0, 15.0 * min * min / 12.0),
        rod: part(2.0, 0.5 * min, 0.0, 2.0 * min * min / 12.0),
    });
    let mut layout = SymmetricLayout {
        base_radius_m: 0.8,
        platform_radius_m: 0.4,
        base_pair_separation_deg: 20.0,
        platform_pair_separation_deg: 20.0,
        base_pair_center_deg: 0.0,
        neutral_height_m: None,
        name_prefix: None,
        leg: l,
    };
    layout.neutral_height_m = Some(height_for_length(&layout, min + stroke_m / 2.0));
    PlatformDescription {
        name: format!("wood-pneumatic-{stroke_m}"),
        source: Some(
            "pneumatic-stewart-wood-processing: R_B = 0.8 m, R_P = 0.4 m, stroke L, \
             A_1 = 5e-3 m^2, A_2 = 2.3e-3 m^2, p_s = 2.5 MPa, platform 50 kg, piston 2 kg, \
             cylinder 15 kg"
                .into(),
        ),
        assumptions: vec![
            "joint pair separation 20 deg at base and platform (the paper gives none)".into(),
            format!(
                "retracted length = stroke + {DEAD_LENGTH_M} m dead length, so {min} m; neutral \
                 pose at mid-stroke, which sets the neutral height"
            ),
            "the paper's z = 0.5 m reference offset is its own neutral height; the shipped \
             reference motions are offsets from this preset's neutral pose"
                .into(),
            "leg limits 2 m/s and 40 m/s^2 (typical pneumatic cylinders; not in the paper)".into(),
            "universal joints at the base, spherical at the platform, 45 deg each".into(),
            "supply pressure read as absolute; leg part centres of mass at half the retracted \
             length, slender-rod transverse inertia"
                .into(),
        ],
        symmetric: Some(layout),
        legs: Vec::new(),
        neutral_pose: None,
        pivot: None,
        singularity_limit: default_singularity_limit(),
        characteristic_length_m: None,
        body: None,
        gas_groups: Vec::new(),
        base_supports: None,
        hydraulic_supply: None,
    }
}

/// Large hydraulic hexapod (papers/hydraulic-stewart-natural-frequency.md, Table 1).
fn natural_frequency() -> PlatformDescription {
    const STROKE_M: f64 = 1.8;
    let mut layout = SymmetricLayout {
        base_radius_m: 2.7,
        platform_radius_m: 1.05,
        base_pair_separation_deg: 21.0,
        platform_pair_separation_deg: 21.0,
        base_pair_center_deg: 0.0,
        neutral_height_m: Some(2.5),
        name_prefix: None,
        leg: leg(0.0, 0.0, 1.0, 10.0),
    };
    let mid = length_at_height(&layout, 2.5);
    layout.leg.min_length_m = mid - STROKE_M / 2.0;
    layout.leg.max_length_m = mid + STROKE_M / 2.0;
    layout.leg.mass = Some(LegMassDescription {
        cylinder: part(350.0, 1.1, 1.75, 350.0 * 2.2 * 2.2 / 12.0),
        rod: part(200.0, 1.15, 1.0, 200.0 * 2.3 * 2.3 / 12.0),
    });
    let bore = std::f64::consts::PI * (NF_BORE_M / 2.0).powi(2);
    let annulus = bore - std::f64::consts::PI * (NF_ROD_M / 2.0).powi(2);
    layout.leg.actuator = Some(ActuatorDescription::Hydraulic {
        bore_area_m2: bore,
        annulus_area_m2: annulus,
        supply_pressure_pa: 21e6,
        tank_pressure_pa: 0.0,
        no_load_flow_m3_s: None,
    });
    layout.leg.stiffness = Some(StiffnessDescription::Oil {
        bulk_modulus_pa: OIL_BULK_MODULUS_PA,
        dead_volume_bore_m3: bore * NF_DEAD_COLUMN_M,
        dead_volume_annulus_m3: annulus * NF_DEAD_COLUMN_M,
    });
    PlatformDescription {
        name: "hydraulic-natural-frequency".into(),
        source: Some(
            "hydraulic-stewart-natural-frequency, Table 1: upper diameter 2.1 m, base diameter \
             5.4 m, upper and base joint angles 21 deg, initial height 2.5 m, piston 2.3 m, \
             cylinder 2.2 m, platform 300 kg, piston 200 kg, cylinder 350 kg"
                .into(),
        ),
        assumptions: vec![
            "the 21 deg joint angle is the angle between the two joints of a pair".into(),
            format!(
                "the initial height 2.5 m is mid-stroke; stroke {STROKE_M} m (the paper gives \
                 none; a 2.2 m cylinder with a 2.3 m piston allows about this)"
            ),
            "leg limits 1 m/s and 10 m/s^2 (not in the paper)".into(),
            "joints: universal at the base, spherical at the platform, 45 deg each".into(),
            "cylinder centre of mass 1.1 m from its joint, piston 1.15 m (half their lengths), \
             slender-rod transverse inertia, axial inertia of a 0.1 m radius solid cylinder"
                .into(),
            "the moving platform (300 kg) as a uniform disc of the 2.1 m upper diameter".into(),
            format!(
                "hydraulic cylinders (the paper gives no areas): bore {NF_BORE_M} m, rod \
                 {NF_ROD_M} m, 21 MPa supply; the bore is chosen so that the lowest natural \
                 frequency at the initial pose is the paper's 19.85 Hz (its other five are then \
                 a comparison, not a fit)"
            ),
            format!(
                "oil: effective bulk modulus 1.4 GPa (the paper's 7.0e9 N/m^2 reads as a \
                 misprint of 7.0e8, the usual range is 0.7 to 1.7 GPa); dead volume on each side \
                 a {NF_DEAD_COLUMN_M} m column of its area (valve block and pipes)"
            ),
        ],
        symmetric: Some(layout),
        legs: Vec::new(),
        neutral_pose: None,
        pivot: None,
        singularity_limit: default_singularity_limit(),
        characteristic_length_m: None,
        body: Some(BodyDescription {
            mass_kg: Some(300.0),
            com_m: Some([0.0; 3]),
            inertia_kg_m2: Some(disc_inertia(300.0, 1.05)),
            parts: Vec::new(),
        }),
        gas_groups: Vec::new(),
        base_supports: None,
        hydraulic_supply: None,
    }
}

/// A uniform disc of `mass` and `radius` about its centre, axis z (kg m^2).
fn disc_inertia(mass: f64, radius: f64) -> [[f64; 3]; 3] {
    let (a, c) = (mass * radius * radius / 4.0, mass * radius * radius / 2.0);
    [[a, 0.0, 0.0], [0.0, a, 0.0], [0.0, 0.0, c]]
}

/// Effective bulk modulus of the presets' hydraulic oil (Pa).
const OIL_BULK_MODULUS_PA: f64 = 1.4e9;
/// The large hydraulic hexapod's cylinders (m): see its assumptions.
const NF_BORE_M: f64 = 0.11828;
const NF_ROD_M: f64 = 0.05914;
const NF_DEAD_COLUMN_M: f64 = 0.2;

/// 6 hydraulic + 3 pneumatic legs (papers/hydraulic-pneumatic-6x3-platform-control-report.md).
/// The 6x3 platform with its three pneumatic legs driven by valves instead of sharing a
/// passive reservoir: nine actuators for six DOF, a redundant force distribution.
fn hexapod_6x3_driven_pneumatics() -> PlatformDescription {
    const ROD_M: f64 = 0.1;
    const SUPPLY_PA: f64 = 13e5 + 101_325.0;
    let mut d = hexapod_6x3();
    d.name = "hexapod-6x3-driven-pneumatics".into();
    for l in &mut d.legs {
        if let Some(ActuatorDescription::GasSpring { area_m2, .. }) = l.actuator {
            l.actuator = Some(ActuatorDescription::Pneumatic {
                head_area_m2: area_m2,
                rod_area_m2: area_m2 - std::f64::consts::PI * (ROD_M / 2.0).powi(2),
                supply_pressure_pa: SUPPLY_PA,
                exhaust_pressure_pa: 101_325.0,
            });
        }
    }
    d.gas_groups.clear();
    d.assumptions.push(
        "this variant: the three pneumatic legs are driven (servo valves on a 13 bar gauge \
         supply, exhaust to atmosphere, an assumed 100 mm rod) instead of sharing the passive \
         reservoir, so nine actuators share six DOF: the force distribution is redundant"
            .into(),
    );
    d
}

fn hexapod_6x3() -> PlatformDescription {
    const SETTLED_HEIGHT_M: f64 = 5.5;
    const INITIAL_HEIGHT_M: f64 = 6.2;
    const STROKE_M: f64 = 1.4;
    const MARGIN_M: f64 = 0.1; // (1.4 m stroke - 1.2 m useful) / 2
    let mut hyd = leg(0.0, 0.0, 1.5, 12.0);
    hyd.base_joint = joint(JointKind::Universal, 30.0);
    hyd.platform_joint = joint(JointKind::Universal, 30.0);
    hyd.stroke_margin_retracted_m = MARGIN_M;
    hyd.stroke_margin_extended_m = MARGIN_M;
    hyd.actuator = Some(ActuatorDescription::Hydraulic {
        bore_area_m2: 0.015394,
        annulus_area_m2: 0.015394 - std::f64::consts::PI * 0.05 * 0.05,
        supply_pressure_pa: 80e5,
        tank_pressure_pa: 0.0,
        no_load_flow_m3_s: None,
    });
    hyd.mass = Some(LegMassDescription {
        cylinder: part(242.79, 3.5013, 1.7012, 799.4521),
        rod: part(107.2, 1.0, 0.1557, 25.34625),
    });
    hyd.stiffness = Some(StiffnessDescription::Oil {
        bulk_modulus_pa: OIL_BULK_MODULUS_PA,
        dead_volume_bore_m3: 0.015394 * 0.15,
        dead_volume_annulus_m3: 0.015394 * 0.15,
    });
    let mut layout = SymmetricLayout {
        base_radius_m: 4.3,
        platform_radius_m: 2.75,
        // "angular deviation between the adjacent legs is 1.67 at the bottom and 2.61 degrees
        // at the top": read as each joint's deviation from its pair's centre line.
        base_pair_separation_deg: 2.0 * 1.67,
        platform_pair_separation_deg: 2.0 * 2.61,
        // x passes between a platform pair, so platform pairs at 0/120/240, base at 60/180/300.
        base_pair_center_deg: 60.0,
        neutral_height_m: Some(INITIAL_HEIGHT_M),
        name_prefix: Some("H".into()),
        leg: hyd,
    };
    let settled = length_at_height(&layout, SETTLED_HEIGHT_M);
    layout.leg.min_length_m = settled;
    layout.leg.max_length_m = settled + STROKE_M;

    // Pneumatic legs: radial, base joints on 3.9 m and platform joints on 2.75 m, both at
    // 60/180/300 deg (between the hydraulic platform pairs).
    const PNEUMATIC_STROKE_M: f64 = 1.6;
    let pneu_base = |k: usize| layout::on_circle(3.9, 60.0 + 120.0 * k as f64);
    let pneu_top = |k: usize| layout::on_circle(2.75, 60.0 + 120.0 * k as f64);
    let b0 = pneu_base(0);
    let p0 = pneu_top(0);
    let span2 = (b0[0] - p0[0]).powi(2) + (b0[1] - p0[1]).powi(2);
    let pneu_min = (span2 + SETTLED_HEIGHT_M.powi(2)).sqrt();
    let pneumatic: Vec<LegDescription> = (0..3)
        .map(|k| {
            let mut l = leg(pneu_min, pneu_min + PNEUMATIC_STROKE_M, 1.5, 12.0);
            l.name = Some(format!("P{}", k + 1));
            l.base_joint_m = Some(pneu_base(k));
            l.platform_joint_m = Some(pneu_top(k));
            l.base_joint = joint(JointKind::Universal, 30.0);
            l.platform_joint = joint(JointKind::Universal, 30.0);
            l.actuator = Some(ActuatorDescription::GasSpring {
                area_m2: 0.0829,
                group: Some("reservoir".into()),
            });
            l.mass = Some(LegMassDescription {
                cylinder: part(436.58, 3.3302, 13.2, 1101.9),
                rod: part(297.38, 1.0, 1.5366034, 87.073447),
            });
            l
        })
        .collect();
    PlatformDescription {
        name: "hexapod-6x3".into(),
        source: Some(
            "hydraulic-pneumatic-6x3-platform-control-report: hydraulic base joints on 4.3 m, \
             pneumatic base joints on 3.9 m, platform joints on 2.75 m; settled height 5.5 m \
             (rods retracted, hydraulic leg 6.556 m), initial 6.2 m; stroke 1.4 m, useful \
             1.2 m, 1.5 m/s, 12 m/s^2; bore 0.015394 m^2, 80 bar; leg masses and inertias; \
             pneumatic piston 325 mm (829 cm^2)"
                .into(),
        ),
        assumptions: vec![
            "joint pair angles 1.67 deg (base) and 2.61 deg (top) are each joint's deviation \
             from its pair's centre line (separations 3.34 and 5.22 deg): this reading gives \
             the report's settled hydraulic length, 6.5561 m"
                .into(),
            "x passes between the joints of a platform pair (the report's Figure 1): platform \
             pairs at 0/120/240 deg, base pairs at 60/180/300 deg"
                .into(),
            "B and P origins in the joint planes; settled = all rods retracted = minimum length; \
             the neutral pose is the initial position, 6.2 m"
                .into(),
            "useful stroke 1.2 of 1.4 m: 0.1 m margin kept at each end".into(),
            "pneumatic legs radial, base joints on 3.9 m and platform joints on 2.75 m both at \
             60/180/300 deg: a radial leg adds no yaw moment, which the report's small static \
             hydraulic loads require; minimum length at the settled pose; stroke 1.6 m so that \
             they never bound the hydraulic workspace (they need 1.58 m at the top; the report's \
             100 l over 829 cm^2 would be 1.21 m, too short for its own TC2); the same speed and \
             acceleration limits as the hydraulic legs; passive (gas springs)"
                .into(),
            "all joints universal (clevis), 30 deg maximum angle (not in the report)".into(),
            "annulus area from an assumed 100 mm rod; tank pressure 0 (gauge)".into(),
            "oil stiffness (natural frequencies): effective bulk modulus 1.4 GPa (mineral oil \
             with a little air and hose compliance); dead volume on each side 15 cm of the \
             bore's column (valve block and pipes); not in the report"
                .into(),
            "upper leg (rod) centres of mass 1.0 m from the platform joint (not in the report)"
                .into(),
            "supply: the pumps' 5550 l/min taken as constant (the report gives it at 72 bar, \
             the corner of its curve); accumulators isothermal from 80 bar; the valves' no-load \
             flow is not in the report, so the valve envelope is not checked"
                .into(),
            "pneumatics: one reservoir of 1500 l at the settled pose (rods retracted) at 13 bar \
             read as gauge (14.01 bar absolute), adiabatic n = 1.4, 829 cm^2 pistons; the top \
             assembly is the payload preset 6x3-top-assembly"
                .into(),
        ],
        symmetric: Some(layout),
        legs: pneumatic,
        neutral_pose: None,
        pivot: None,
        singularity_limit: default_singularity_limit(),
        characteristic_length_m: None,
        body: None,
        gas_groups: vec![GasGroupDescription {
            name: "reservoir".into(),
            volume_m3: 1.5,
            // 13 bar read as gauge: 13e5 Pa + one atmosphere, absolute.
            pressure_pa: 13e5 + atmosphere_pa(),
            polytropic_exponent: 1.4,
            ambient_pressure_pa: atmosphere_pa(),
        }],
        // 15 pumps: 5550 l/min at 72 bar; 12 accumulators of 51 l pre-charged to 45 bar.
        base_supports: None,
        hydraulic_supply: Some(HydraulicSupplyDescription {
            pump_flow_m3_s: 5.55 / 60.0,
            supply_pressure_pa: 80e5,
            accumulator_volume_m3: 12.0 * 0.051,
            precharge_pa: 45e5,
            min_pressure_pa: None,
        }),
    }
}

/// Two-DOF universal-joint platform (papers/two-dof-universal-joint-manipulator.md, Table 1).
fn two_dof() -> PlatformDescription {
    // Table 1 gives the joints relative to the cross's centre O: base C2j in F, platform C3j
    // in S (mm). B's origin is put 30 mm below O (the base joint plane), P's 207.9 mm above O
    // (the platform joint plane); both joint pairs then lie on circles centred on the axis.
    const BASE_DROP_M: f64 = 0.030;
    const PLATFORM_RISE_M: f64 = 0.2079;
    const STROKE_M: f64 = 0.1;
    let base = [[-0.135, 0.0, 0.0], [0.0, -0.135, 0.0]];
    let top = [[-0.065, 0.0, 0.0], [0.0, -0.065, 0.0]];
    // Neutral leg length: from (-0.135, 0, 0) to (-0.065, 0, 0.2379) in B.
    let mid = (0.07f64.powi(2) + (BASE_DROP_M + PLATFORM_RISE_M).powi(2)).sqrt();
    let legs = (0..2)
        .map(|i| {
            let mut l = leg(mid - STROKE_M / 2.0, mid + STROKE_M / 2.0, 0.25, 2.5);
            l.name = Some(format!("A{}", i + 1));
            l.base_joint_m = Some(base[i]);
            l.platform_joint_m = Some(top[i]);
            l.base_joint = joint(JointKind::Universal, 30.0);
            l.platform_joint = joint(JointKind::Spherical, 30.0);
            l
        })
        .collect();
    PlatformDescription {
        name: "two-dof-universal".into(),
        source: Some(
            "two-dof-universal-joint-manipulator, Table 1: r_C31 = [-65, 0, 207.9] mm and \
             r_C32 = [0, -65, 207.9] mm in S, r_C21 = [-135, 0, -30] mm and r_C22 = \
             [0, -135, -30] mm in F; universal joint with first axis y of the base and second \
             axis x of the platform; platform 4.52 kg, load 17.32 kg"
                .into(),
        ),
        assumptions: vec![
            "B's origin 30 mm below the cross centre, P's 207.9 mm above it; the pivot is the \
             cross centre"
                .into(),
            format!(
                "actuator stroke {STROKE_M} m centred on the neutral length {mid:.4} m; limits \
                 0.25 m/s and 2.5 m/s^2 (the paper plots limits but gives no numbers)"
            ),
            "base joints universal, platform joints spherical (ball), 30 deg each".into(),
            "legs massless (the paper neglects actuator inertia)".into(),
        ],
        symmetric: None,
        legs,
        neutral_pose: None,
        pivot: Some(PivotDescription {
            kind: PivotKind::Universal,
            center_base_m: [0.0, 0.0, BASE_DROP_M],
            center_platform_m: [0.0, 0.0, -PLATFORM_RISE_M],
        }),
        singularity_limit: default_singularity_limit(),
        characteristic_length_m: None,
        // Table 1: m_P = 4.52 kg at l_P = 260 mm above the cross, I_1P, I_3P.
        body: Some(BodyDescription {
            mass_kg: Some(4.52),
            com_m: Some([0.0, 0.0, 0.260 - PLATFORM_RISE_M]),
            inertia_kg_m2: Some([
                [75.7e-3, 0.0, 0.0],
                [0.0, 75.7e-3, 0.0],
                [0.0, 0.0, 16.9e-3],
            ]),
            parts: Vec::new(),
        }),
        gas_groups: Vec::new(),
        base_supports: None,
        hydraulic_supply: None,
    }
}

/// Flight simulator with a hinged cabin (papers/flight-simulator-stable-equilibrium.md);
/// the paper gives no dimensions, so these are those of a typical full flight simulator
/// motion system (a 6-DOF synergistic hexapod with about 1.5 m actuator stroke).
fn flight_simulator() -> PlatformDescription {
    const MIN_M: f64 = 2.35;
    const STROKE_M: f64 = 1.5;
    let mut l = leg(MIN_M, MIN_M + STROKE_M, 0.8, 10.0);
    l.stroke_margin_retracted_m = 0.05;
    l.stroke_margin_extended_m = 0.05;
    l.base_joint = joint(JointKind::Universal, 40.0);
    l.platform_joint = joint(JointKind::Universal, 40.0);
    l.actuator = Some(ActuatorDescription::Hydraulic {
        bore_area_m2: 0.0113,
        annulus_area_m2: 0.0063,
        supply_pressure_pa: 207e5,
        tank_pressure_pa: 0.0,
        no_load_flow_m3_s: None,
    });
    l.mass = Some(LegMassDescription {
        cylinder: part(150.0, 1.0, 1.0, 100.0),
        rod: part(60.0, 1.0, 0.2, 30.0),
    });
    let mut layout = SymmetricLayout {
        base_radius_m: 2.4,
        platform_radius_m: 1.6,
        base_pair_separation_deg: 18.0,
        platform_pair_separation_deg: 12.0,
        base_pair_center_deg: 0.0,
        neutral_height_m: None,
        name_prefix: None,
        leg: l,
    };
    layout.neutral_height_m = Some(height_for_length(&layout, MIN_M + STROKE_M / 2.0));
    PlatformDescription {
        name: "flight-simulator".into(),
        source: Some(
            "flight-simulator-stable-equilibrium: three actuator pairs meeting near three \
             upper hinges, legs up to 70 deg from vertical; no dimensions given"
                .into(),
        ),
        assumptions: vec![
            "dimensions of a typical full flight simulator motion base: base radius 2.4 m, \
             platform radius 1.6 m, pair separations 18 deg (base) and 12 deg (platform, the \
             legs of a pair close to their upper hinge)"
                .into(),
            "actuators: retracted 2.35 m, stroke 1.5 m with 0.05 m cushions at each end, \
             0.8 m/s, 10 m/s^2; neutral pose at mid-stroke"
                .into(),
            "hydraulic 120 mm bore / 80 mm rod at 207 bar; leg masses 150 kg cylinder, 60 kg \
             rod"
            .into(),
            "universal joints at both ends, 40 deg maximum angle".into(),
        ],
        symmetric: Some(layout),
        legs: Vec::new(),
        neutral_pose: None,
        pivot: None,
        singularity_limit: default_singularity_limit(),
        characteristic_length_m: None,
        body: None,
        gas_groups: Vec::new(),
        base_supports: None,
        hydraulic_supply: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_validates() {
        assert_eq!(all().len(), NAMES.len());
        for p in all() {
            assert!(
                crate::model::kinematics::condition_number_at(p, &p.neutral) < p.singularity_limit,
                "{}",
                p.name
            );
        }
    }

    /// The report's settled hydraulic leg length is 6.556 m.
    #[test]
    fn hexapod_6x3_settled_length_is_the_reports() {
        let p = platform("hexapod-6x3").unwrap();
        assert_eq!(p.legs.len(), 9);
        assert_eq!(p.actuated.len(), 6);
        for leg in &p.legs[..6] {
            assert!(
                (leg.min_length_m - 6.556).abs() < 5e-4,
                "{}",
                leg.min_length_m
            );
        }
        // At the settled pose (5.5 m) every leg is at its minimum length.
        let mut q = p.neutral;
        q[2] = 5.5;
        let mut d = crate::model::kinematics::KinematicsData::new(&p);
        crate::model::kinematics::inverse(&p, &p.motion(&q, &[0.0; 6], &[0.0; 6]), &mut d);
        for (leg, s) in p.legs.iter().zip(&d.legs) {
            assert!((s.length - leg.min_length_m).abs() < 1e-9);
        }
    }

    #[test]
    fn unknown_preset_is_not_found() {
        assert!(matches!(platform("nope"), Err(Error::NotFound(_))));
    }
}
