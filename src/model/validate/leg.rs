//! One leg from its description: joint centres, lengths, limits, joints, and its actuator,
//! masses and friction resolved into the numbers the loops read.

use nalgebra::Vector3;

use super::validate_name;
use crate::description::{
    ActuatorDescription, FrictionDescription, JointDescription, LegDescription, LegMassDescription,
    StiffnessDescription,
};
use crate::ground::ceilings as c;
use crate::ground::error::Errors;
use crate::model::{
    Actuator, Friction, GasGroup, GasSpring, Hydraulic, Joint, Leg, LegInertia, LegStiffness,
    MAX_CURVE_POINTS,
};

/// Validate leg `index` (field path `path`); `None` when any of its fields is wrong (all are
/// reported). Gas-spring legs find their group among `gas`.
pub(super) fn leg(
    d: &LegDescription,
    index: usize,
    path: &str,
    gas: &[GasGroup],
    errs: &mut Errors,
) -> Option<Leg> {
    let f = |name: &str| format!("{path}.{name}");
    let before = errs.len();
    if let Some(name) = &d.name {
        validate_name(name, &f("name"), errs);
    }
    let base = joint_centre(d.base_joint_m, &f("base_joint_m"), errs);
    let platform = joint_centre(d.platform_joint_m, &f("platform_joint_m"), errs);
    lengths(d, path, errs);
    errs.positive_bounded(&f("max_speed_m_s"), d.max_speed_m_s, c::SPEED_M_S, "m/s");
    errs.positive_bounded(
        &f("max_acceleration_m_s2"),
        d.max_acceleration_m_s2,
        c::ACCELERATION_M_S2,
        "m/s^2",
    );
    let base_joint = joint(&d.base_joint, &f("base_joint"), errs);
    let platform_joint = joint(&d.platform_joint, &f("platform_joint"), errs);
    let actuator = d
        .actuator
        .as_ref()
        .map(|a| actuator(a, &f("actuator"), gas, errs))
        .unwrap_or_default();
    let inertia = d.mass.as_ref().map(|m| mass(m, &f("mass"), errs));
    let friction = d
        .friction
        .as_ref()
        .map(|fr| friction(fr, &f("friction"), errs));
    let stiffness = d
        .stiffness
        .as_ref()
        .and_then(|st| stiffness(st, &actuator, &f("stiffness"), errs));
    if errs.len() != before {
        return None;
    }
    Some(Leg {
        name: d.name.clone().unwrap_or_else(|| format!("L{}", index + 1)),
        base,
        platform,
        min_length_m: d.min_length_m,
        max_length_m: d.max_length_m,
        stroke_margin_retracted_m: d.stroke_margin_retracted_m,
        stroke_margin_extended_m: d.stroke_margin_extended_m,
        usable_stroke_m: (
            d.stroke_margin_retracted_m,
            d.max_length_m - d.min_length_m - d.stroke_margin_extended_m,
        ),
        max_speed_m_s: d.max_speed_m_s,
        max_acceleration_m_s2: d.max_acceleration_m_s2,
        base_joint,
        platform_joint,
        actuated: d
            .actuator
            .as_ref()
            .is_none_or(ActuatorDescription::is_actuated),
        actuator,
        inertia,
        friction,
        stiffness,
    })
}

/// A leg's stiffness; oil columns take their areas from the leg's hydraulic actuator.
fn stiffness(
    d: &StiffnessDescription,
    actuator: &Actuator,
    path: &str,
    errs: &mut Errors,
) -> Option<LegStiffness> {
    let f = |name: &str| format!("{path}.{name}");
    match *d {
        StiffnessDescription::Oil {
            bulk_modulus_pa,
            dead_volume_bore_m3,
            dead_volume_annulus_m3,
        } => {
            let ok = errs.positive_bounded(
                &f("bulk_modulus_pa"),
                bulk_modulus_pa,
                c::BULK_MODULUS_PA,
                "Pa",
            ) & errs.non_negative_bounded(
                &f("dead_volume_bore_m3"),
                dead_volume_bore_m3,
                c::VOLUME_M3,
                "m^3",
            ) & errs.non_negative_bounded(
                &f("dead_volume_annulus_m3"),
                dead_volume_annulus_m3,
                c::VOLUME_M3,
                "m^3",
            );
            let Some(h) = actuator.hydraulic else {
                errs.push(
                    path,
                    "oil stiffness needs the leg's actuator to be hydraulic (its areas)",
                );
                return None;
            };
            if dead_volume_bore_m3 <= 0.0 || dead_volume_annulus_m3 <= 0.0 {
                errs.push(
                    path,
                    "give both dead volumes (> 0): with none, a chamber at its end holds no \
                     oil and the stiffness is infinite",
                );
                return None;
            }
            ok.then_some(LegStiffness::Oil {
                bulk_pa: bulk_modulus_pa,
                bore_m2: h.bore_m2,
                annulus_m2: h.annulus_m2,
                dead_bore_m3: dead_volume_bore_m3,
                dead_annulus_m3: dead_volume_annulus_m3,
            })
        }
        StiffnessDescription::Given { stiffness_n_m } => errs
            .positive_bounded(&f("stiffness_n_m"), stiffness_n_m, c::STIFFNESS_N_M, "N/m")
            .then_some(LegStiffness::Given(stiffness_n_m)),
    }
}

fn joint_centre(p: Option<[f64; 3]>, field: &str, errs: &mut Errors) -> Vector3<f64> {
    match p {
        Some(p) => {
            errs.bounded3(field, p, c::POSITION_M, "m");
            Vector3::from(p)
        }
        None => {
            errs.push(field, "required");
            Vector3::zeros()
        }
    }
}

/// Lengths positive and ordered; margins that leave some usable stroke.
fn lengths(d: &LegDescription, path: &str, errs: &mut Errors) {
    let f = |name: &str| format!("{path}.{name}");
    let lengths_ok = errs.positive_bounded(&f("min_length_m"), d.min_length_m, c::POSITION_M, "m")
        & errs.positive_bounded(&f("max_length_m"), d.max_length_m, c::POSITION_M, "m");
    if lengths_ok && d.min_length_m >= d.max_length_m {
        errs.push(
            f("min_length_m"),
            format!(
                "must be less than max_length_m ({} m), got {} m",
                d.max_length_m, d.min_length_m
            ),
        );
    }
    let margins_ok = errs.non_negative_bounded(
        &f("stroke_margin_retracted_m"),
        d.stroke_margin_retracted_m,
        c::POSITION_M,
        "m",
    ) & errs.non_negative_bounded(
        &f("stroke_margin_extended_m"),
        d.stroke_margin_extended_m,
        c::POSITION_M,
        "m",
    );
    let stroke = d.max_length_m - d.min_length_m;
    if lengths_ok && margins_ok && stroke > 0.0 {
        let margins = d.stroke_margin_retracted_m + d.stroke_margin_extended_m;
        if margins >= stroke {
            errs.push(
                f("stroke_margin_retracted_m"),
                format!("the two margins ({margins} m) leave no usable stroke of the {stroke} m"),
            );
        }
    }
}

fn joint(d: &JointDescription, field: &str, errs: &mut Errors) -> Joint {
    let max_angle_rad = d.max_angle_deg.map(|a| {
        let f = format!("{field}.max_angle_deg");
        if errs.positive(&f, a) && a >= 180.0 {
            errs.push(f, format!("must be below 180 deg, got {a}"));
        }
        a.to_radians()
    });
    let axis = match d.axis {
        Some(a) => {
            let f = format!("{field}.axis");
            let v = Vector3::from(a);
            if errs.bounded3(&f, a, c::POSITION_M, "") && v.norm() < 1e-12 {
                errs.push(f, "must not be the zero vector");
            }
            v.normalize()
        }
        None => Vector3::z(),
    };
    Joint {
        kind: d.kind,
        axis,
        max_angle_rad,
        max_angle_cos: max_angle_rad.map_or(f64::NEG_INFINITY, f64::cos),
    }
}

fn mass(m: &LegMassDescription, path: &str, errs: &mut Errors) -> LegInertia {
    for (part, p) in [("cylinder", &m.cylinder), ("rod", &m.rod)] {
        let pf = format!("{path}.{part}");
        errs.non_negative_bounded(&format!("{pf}.mass_kg"), p.mass_kg, c::MASS_KG, "kg");
        errs.non_negative_bounded(
            &format!("{pf}.com_from_joint_m"),
            p.com_from_joint_m,
            c::POSITION_M,
            "m",
        );
        for (name, v) in [
            ("inertia_axial_kg_m2", p.inertia_axial_kg_m2),
            ("inertia_transverse_kg_m2", p.inertia_transverse_kg_m2),
        ] {
            errs.non_negative_bounded(&format!("{pf}.{name}"), v, c::INERTIA_KG_M2, "kg m^2");
        }
    }
    LegInertia {
        cylinder_mass_kg: m.cylinder.mass_kg,
        cylinder_com_m: m.cylinder.com_from_joint_m,
        rod_mass_kg: m.rod.mass_kg,
        rod_com_m: m.rod.com_from_joint_m,
        transverse_kg_m2: m.cylinder.inertia_transverse_kg_m2 + m.rod.inertia_transverse_kg_m2,
    }
}

fn friction(fr: &FrictionDescription, path: &str, errs: &mut Errors) -> Friction {
    let f = |x: &str| format!("{path}.{x}");
    errs.non_negative_bounded(&f("coulomb_n"), fr.coulomb_n, c::FORCE_N, "N");
    errs.non_negative_bounded(
        &f("viscous_n_s_m"),
        fr.viscous_n_s_m,
        c::VISCOUS_N_S_M,
        "N s/m",
    );
    if errs.positive_bounded(&f("smoothing_m_s"), fr.smoothing_m_s, c::SPEED_M_S, "m/s")
        && fr.smoothing_m_s < c::MIN_SCALE
    {
        errs.push(
            f("smoothing_m_s"),
            format!("must be at least {} m/s", c::MIN_SCALE),
        );
    }
    Friction {
        coulomb_n: fr.coulomb_n,
        viscous_n_s_m: fr.viscous_n_s_m,
        smoothing_m_s: fr.smoothing_m_s,
    }
}

fn validate_curve(curve: &[[f64; 2]], path: &str, errs: &mut Errors) {
    if curve.len() > MAX_CURVE_POINTS {
        errs.push(
            path,
            format!("at most {MAX_CURVE_POINTS} points, got {}", curve.len()),
        );
        return;
    }
    for (i, p) in curve.iter().enumerate() {
        let f = format!("{path}[{i}]");
        if !(errs.non_negative_bounded(&f, p[0], c::SPEED_M_S, "m/s")
            && errs.non_negative_bounded(&f, p[1], c::FORCE_N, "N"))
        {
            continue;
        }
        if i > 0 && !(p[0] > curve[i - 1][0]) {
            errs.push(
                f,
                format!(
                    "speeds must increase: {} m/s after {} m/s",
                    p[0],
                    curve[i - 1][0]
                ),
            );
        }
    }
}

/// Supply on the push (pull) side, return on the other: p_s A_1 - p_r A_2 and back.
fn two_chamber(p_s: f64, a_push: f64, p_r: f64, a_pull: f64) -> (f64, f64) {
    (p_s * a_push - p_r * a_pull, p_s * a_pull - p_r * a_push)
}

/// An actuator block checked and resolved (BRIEF section 5).
fn actuator(a: &ActuatorDescription, path: &str, gas: &[GasGroup], errs: &mut Errors) -> Actuator {
    match a {
        ActuatorDescription::Hydraulic {
            bore_area_m2,
            annulus_area_m2,
            supply_pressure_pa,
            tank_pressure_pa,
            no_load_flow_m3_s,
        } => hydraulic(
            Hydraulic {
                bore_m2: *bore_area_m2,
                annulus_m2: *annulus_area_m2,
                supply_pa: *supply_pressure_pa,
                no_load_flow_m3_s: *no_load_flow_m3_s,
            },
            *tank_pressure_pa,
            path,
            errs,
        ),
        ActuatorDescription::Pneumatic {
            head_area_m2,
            rod_area_m2,
            supply_pressure_pa,
            exhaust_pressure_pa,
        } => {
            area(errs, path, "head_area_m2", *head_area_m2);
            area(errs, path, "rod_area_m2", *rod_area_m2);
            pressure(errs, path, "supply_pressure_pa", *supply_pressure_pa, true);
            let (exhaust, p_e) = ("exhaust_pressure_pa", *exhaust_pressure_pa);
            pressure(errs, path, exhaust, p_e, false);
            let (p_s, a_head, a_rod) = (*supply_pressure_pa, *head_area_m2, *rod_area_m2);
            Actuator {
                capacity: Some(two_chamber(p_s, a_head, p_e, a_rod)),
                ..Actuator::default()
            }
        }
        ActuatorDescription::Electric {
            max_push_n,
            max_pull_n,
            force_speed_curve,
        } => {
            let given = forces(errs, path, *max_push_n, *max_pull_n);
            let field = format!("{path}.force_speed_curve");
            validate_curve(force_speed_curve, &field, errs);
            Actuator {
                speed_curve: force_speed_curve.clone(),
                ..given
            }
        }
        ActuatorDescription::Given {
            max_push_n,
            max_pull_n,
        } => forces(errs, path, *max_push_n, *max_pull_n),
        ActuatorDescription::GasSpring { area_m2, group } => {
            gas_spring(errs, path, *area_m2, group.as_deref(), gas)
        }
    }
}

/// A hydraulic cylinder checked: supply on the bore side pushes, on the annulus pulls.
fn hydraulic(h: Hydraulic, tank_pa: f64, path: &str, errs: &mut Errors) -> Actuator {
    area(errs, path, "bore_area_m2", h.bore_m2);
    area(errs, path, "annulus_area_m2", h.annulus_m2);
    pressure(errs, path, "supply_pressure_pa", h.supply_pa, true);
    pressure(errs, path, "tank_pressure_pa", tank_pa, false);
    if let Some(q) = h.no_load_flow_m3_s {
        let f = format!("{path}.no_load_flow_m3_s");
        errs.positive_bounded(&f, q, c::FLOW_M3_S, "m^3/s");
    }
    Actuator {
        capacity: Some(two_chamber(h.supply_pa, h.bore_m2, tank_pa, h.annulus_m2)),
        hydraulic: Some(h),
        ..Actuator::default()
    }
}

fn area(errs: &mut Errors, path: &str, name: &str, v: f64) {
    errs.positive_bounded(&format!("{path}.{name}"), v, c::AREA_M2, "m^2");
}

fn pressure(errs: &mut Errors, path: &str, name: &str, v: f64, positive: bool) {
    let f = format!("{path}.{name}");
    if positive {
        errs.positive_bounded(&f, v, c::PRESSURE_PA, "Pa");
    } else {
        errs.non_negative_bounded(&f, v, c::PRESSURE_PA, "Pa");
    }
}

/// Force limits given directly (given or electric).
fn forces(errs: &mut Errors, path: &str, push: f64, pull: f64) -> Actuator {
    for (name, v) in [("max_push_n", push), ("max_pull_n", pull)] {
        errs.non_negative_bounded(&format!("{path}.{name}"), v, c::FORCE_N, "N");
    }
    Actuator {
        capacity: Some((push, pull)),
        ..Actuator::default()
    }
}

/// A gas spring, with the index of the group it names (validated with the platform).
fn gas_spring(
    errs: &mut Errors,
    path: &str,
    area_m2: f64,
    group: Option<&str>,
    gas: &[GasGroup],
) -> Actuator {
    area(errs, path, "area_m2", area_m2);
    if let Some(g) = group {
        validate_name(g, &format!("{path}.group"), errs);
    }
    Actuator {
        gas_spring: Some(GasSpring {
            area_m2,
            group: group.and_then(|g| gas.iter().position(|x| x.name == g)),
        }),
        ..Actuator::default()
    }
}
