//! The platform-wide parts of a description: the pivot, the neutral pose, the gas groups,
//! the hydraulic supply and the base the machine stands on.

use nalgebra::Vector3;

use super::validate_name;
use crate::description::{
    BaseSupportsDescription, GasGroupDescription, HydraulicSupplyDescription, LegDescription,
    PivotDescription, PivotKind, PlatformDescription, PoseDescription,
};
use crate::ground::ceilings as c;
use crate::ground::error::Errors;
use crate::ground::pose::{Coords, rotation};
use crate::model::{Body, GasGroup, Mobility, Supply};

pub(super) fn pivot(p: &PivotDescription, errs: &mut Errors) -> Option<Mobility> {
    let ok = errs.bounded3("pivot.center_base_m", p.center_base_m, c::POSITION_M, "m")
        & errs.bounded3(
            "pivot.center_platform_m",
            p.center_platform_m,
            c::POSITION_M,
            "m",
        );
    let (center_base, center_platform) = (
        Vector3::from(p.center_base_m),
        Vector3::from(p.center_platform_m),
    );
    ok.then_some(match p.kind {
        PivotKind::Universal => Mobility::Universal {
            center_base,
            center_platform,
        },
        PivotKind::Spherical => Mobility::Spherical {
            center_base,
            center_platform,
        },
    })
}

/// The pose the description gives (or implies) for neutral, its fields checked.
fn given_neutral(
    desc: &PlatformDescription,
    legs: &[LegDescription],
    errs: &mut Errors,
) -> PoseDescription {
    let height = desc.symmetric.as_ref().and_then(|l| l.neutral_height_m);
    let p = match (desc.neutral_pose, height) {
        (Some(p), _) => p,
        (None, Some(z)) => PoseDescription {
            z_m: z,
            ..Default::default()
        },
        (None, None) if desc.pivot.is_some() => PoseDescription::default(),
        (None, None) => match mid_stroke_height(legs) {
            Some(z) => PoseDescription {
                z_m: z,
                ..Default::default()
            },
            None => {
                errs.push(
                    "neutral_pose",
                    "no height puts the legs at mid-stroke on average: give neutral_pose \
                     (or the layout's neutral_height_m)",
                );
                PoseDescription::default()
            }
        },
    };
    for (f, v) in [
        ("neutral_pose.x_m", p.x_m),
        ("neutral_pose.y_m", p.y_m),
        ("neutral_pose.z_m", p.z_m),
    ] {
        errs.bounded(f, v, c::POSITION_M, "m");
    }
    for (f, v) in [
        ("neutral_pose.roll_deg", p.roll_deg),
        ("neutral_pose.pitch_deg", p.pitch_deg),
        ("neutral_pose.yaw_deg", p.yaw_deg),
    ] {
        errs.bounded(f, v, 360.0, "deg");
    }
    p
}

/// The neutral pose in absolute coordinates (m, rad); a pivot fixes its translation.
pub(super) fn neutral_pose(
    desc: &PlatformDescription,
    legs: &[LegDescription],
    pivot: Option<&Mobility>,
    errs: &mut Errors,
) -> Coords {
    let p = given_neutral(desc, legs, errs);
    let mut q = [
        p.x_m,
        p.y_m,
        p.z_m,
        p.roll_deg.to_radians(),
        p.pitch_deg.to_radians(),
        p.yaw_deg.to_radians(),
    ];
    let Some(m) = pivot else { return q };
    let Some((center_base, center_platform)) = m.pivot() else {
        return q;
    };
    if matches!(m, Mobility::Universal { .. }) && q[5] != 0.0 {
        errs.push(
            "neutral_pose.yaw_deg",
            "a universal pivot allows no yaw: must be 0",
        );
    }
    // The pivot fixes the translation; a given one must agree with it.
    let t = center_base - rotation(q[3], q[4], q[5]) * center_platform;
    if desc.neutral_pose.is_some() {
        let dt = (t - Vector3::new(q[0], q[1], q[2])).norm();
        if (p.x_m, p.y_m, p.z_m) != (0.0, 0.0, 0.0) && dt > 1e-9 {
            errs.push(
                "neutral_pose",
                format!(
                    "the pivot places P's origin at [{:.6}, {:.6}, {:.6}] m; the given \
                     position is {dt:.3e} m away (omit x_m, y_m, z_m to take the pivot's)",
                    t.x, t.y, t.z
                ),
            );
        }
    }
    q[0] = t.x;
    q[1] = t.y;
    q[2] = t.z;
    q
}

/// The gas groups, each checked under `gas_groups[i]`.
pub(super) fn gas_groups(groups: &[GasGroupDescription], errs: &mut Errors) -> Vec<GasGroup> {
    groups
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let f = |x: &str| format!("gas_groups[{i}].{x}");
            validate_name(&d.name, &f("name"), errs);
            errs.positive_bounded(&f("volume_m3"), d.volume_m3, c::VOLUME_M3, "m^3");
            errs.positive_bounded(&f("pressure_pa"), d.pressure_pa, c::PRESSURE_PA, "Pa");
            // 1 (isothermal) to 5/3 (monatomic adiabatic) for real gases; 3 leaves room.
            errs.positive_bounded(&f("polytropic_exponent"), d.polytropic_exponent, 3.0, "");
            errs.non_negative_bounded(
                &f("ambient_pressure_pa"),
                d.ambient_pressure_pa,
                c::PRESSURE_PA,
                "Pa",
            );
            GasGroup {
                name: d.name.clone(),
                volume_m3: d.volume_m3,
                pressure_pa: d.pressure_pa,
                exponent: d.polytropic_exponent,
                ambient_pa: d.ambient_pressure_pa,
            }
        })
        .collect()
}

/// Pumps and accumulators: positive volumes and pressures within the ceilings, and a
/// pre-charge below the supply pressure (else the accumulators hold no oil).
pub(super) fn supply(h: &HydraulicSupplyDescription, errs: &mut Errors) -> Supply {
    let f = |x: &str| format!("hydraulic_supply.{x}");
    errs.non_negative_bounded(
        &f("pump_flow_m3_s"),
        h.pump_flow_m3_s,
        c::FLOW_M3_S,
        "m^3/s",
    );
    let supply_ok = errs.positive_bounded(
        &f("supply_pressure_pa"),
        h.supply_pressure_pa,
        c::PRESSURE_PA,
        "Pa",
    );
    errs.positive_bounded(
        &f("accumulator_volume_m3"),
        h.accumulator_volume_m3,
        c::VOLUME_M3,
        "m^3",
    );
    let pre_ok = errs.positive_bounded(&f("precharge_pa"), h.precharge_pa, c::PRESSURE_PA, "Pa");
    if supply_ok && pre_ok && h.precharge_pa >= h.supply_pressure_pa {
        errs.push(
            f("precharge_pa"),
            format!(
                "must be below the supply pressure ({} Pa), got {} Pa: the accumulators would \
                 hold no oil",
                h.supply_pressure_pa, h.precharge_pa
            ),
        );
    }
    if let Some(p) = h.min_pressure_pa {
        errs.non_negative_bounded(&f("min_pressure_pa"), p, c::PRESSURE_PA, "Pa");
    }
    Supply {
        pump_flow_m3_s: h.pump_flow_m3_s,
        supply_pressure_pa: h.supply_pressure_pa,
        accumulator_volume_m3: h.accumulator_volume_m3,
        precharge_pa: h.precharge_pa,
        min_pressure_pa: h.min_pressure_pa.unwrap_or(h.precharge_pa),
    }
}

/// The platform's own body and the fixed base's (its feet are resolved with the dynamics:
/// their force scale is the whole machine's weight).
pub(super) fn bodies(desc: &PlatformDescription, errs: &mut Errors) -> (Body, Option<Body>) {
    let mut take = |r: crate::ground::error::Result<Body>| {
        r.map_err(|e| {
            for fe in e.field_errors() {
                errs.push(fe.field, fe.reason);
            }
        })
        .unwrap_or(Body::NONE)
    };
    let body = desc
        .body
        .as_ref()
        .map_or(Body::NONE, |d| take(Body::from_description(d, "body")));
    let base = desc
        .base_supports
        .as_ref()
        .map(|b: &BaseSupportsDescription| {
            take(Body::from_description(&b.base, "base_supports.base"))
        });
    (body, base)
}

/// The height z of P's origin (zero attitude, no sway or surge) at which the legs' strokes
/// are at their middle on average: the root of sum_i (|p_i + z e_z - b_i| - mid_i) / stroke_i,
/// increasing in z once every platform joint is above its base joint, found by bisection.
/// None when the joints are missing or invalid, or no such height exists.
pub(super) fn mid_stroke_height(legs: &[LegDescription]) -> Option<f64> {
    let joints: Vec<([f64; 3], [f64; 3], f64, f64)> = legs
        .iter()
        .map(|l| {
            let (b, p) = (l.base_joint_m?, l.platform_joint_m?);
            let stroke = l.max_length_m - l.min_length_m;
            (stroke.is_finite() && stroke > 0.0).then_some((
                b,
                p,
                0.5 * (l.min_length_m + l.max_length_m),
                stroke,
            ))
        })
        .collect::<Option<_>>()?;
    let f = |z: f64| -> f64 {
        joints
            .iter()
            .map(|(b, p, mid, stroke)| {
                let d = [p[0] - b[0], p[1] - b[1], p[2] + z - b[2]];
                ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - mid) / stroke
            })
            .sum()
    };
    let lo = joints
        .iter()
        .map(|(b, p, ..)| b[2] - p[2])
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = lo + 2.0 * joints.iter().map(|j| j.2).fold(0.0, f64::max);
    let (mut a, mut b) = (lo, hi);
    if joints.is_empty() || !(f(a) < 0.0 && f(b) > 0.0) {
        return None;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m) < 0.0 { a = m } else { b = m }
    }
    Some(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use crate::model::Platform;
    use crate::model::kinematics::{self, KinematicsData};

    fn platform(desc: serde_json::Value) -> crate::Result<Platform> {
        Platform::from_description(&serde_json::from_value(desc).unwrap())
    }

    /// Without `neutral_height_m` a symmetric layout stands at mid-stroke: every leg (they
    /// are equal) is at the middle of its length range, to the bisection's precision.
    #[test]
    fn the_neutral_height_defaults_to_mid_stroke() {
        let p = platform(serde_json::json!({
            "name": "mid",
            "symmetric": {
                "base_radius_m": 1.0, "platform_radius_m": 0.6,
                "base_pair_separation_deg": 20, "platform_pair_separation_deg": 20,
                "leg": {"min_length_m": 0.7, "max_length_m": 1.3, "max_speed_m_s": 1,
                        "max_acceleration_m_s2": 10}
            }
        }))
        .unwrap();
        let mut data = KinematicsData::new(&p);
        kinematics::inverse(&p, &p.at_rest(&p.neutral), &mut data);
        for s in &data.legs {
            assert!((s.length - 1.0).abs() < 1e-9, "{}", s.length);
        }
        // Legs too short to reach any height: a clear error, not a guess.
        let e = platform(serde_json::json!({
            "name": "short",
            "symmetric": {
                "base_radius_m": 3.0, "platform_radius_m": 0.5,
                "base_pair_separation_deg": 20, "platform_pair_separation_deg": 20,
                "leg": {"min_length_m": 0.5, "max_length_m": 0.7, "max_speed_m_s": 1,
                        "max_acceleration_m_s2": 10}
            }
        }))
        .unwrap_err();
        assert!(e.to_string().contains("mid-stroke"), "{e}");
    }
}
