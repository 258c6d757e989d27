//! The symmetric hexapod layout: checked, then expanded into six explicit legs.

use super::validate_name;
use crate::description::{LegDescription, SymmetricLayout};
use crate::ground::ceilings as c;
use crate::ground::error::Errors;

/// The six legs of a symmetric layout, in order: leg 2k and 2k+1 share base pair k.
///
/// Base joint of leg i (pair k = i/2, side s = -1 for even i, +1 for odd):
/// angle a_k + s * sep_b / 2 on the base circle, with a_k = center + 120 k;
/// platform joint: angle a_k + s * (60 - sep_p / 2) on the platform circle, so that the legs
/// of neighbouring base pairs meet in platform pairs centred at a_k + 60.
pub(crate) fn expand(layout: &SymmetricLayout) -> Vec<LegDescription> {
    let prefix = layout.name_prefix.as_deref().unwrap_or("L");
    (0..6)
        .map(|i| {
            let pair_center = layout.base_pair_center_deg + 120.0 * (i / 2) as f64;
            let side = if i % 2 == 0 { -1.0 } else { 1.0 };
            let base_deg = pair_center + side * layout.base_pair_separation_deg / 2.0;
            let platform_deg =
                pair_center + side * (60.0 - layout.platform_pair_separation_deg / 2.0);
            let mut leg = layout.leg.clone();
            leg.name = Some(format!("{prefix}{}", i + 1));
            leg.base_joint_m = Some(on_circle(layout.base_radius_m, base_deg));
            leg.platform_joint_m = Some(on_circle(layout.platform_radius_m, platform_deg));
            leg
        })
        .collect()
}

/// The point at `angle_deg` on a circle of radius `r` in the z = 0 plane.
pub(crate) fn on_circle(r: f64, angle_deg: f64) -> [f64; 3] {
    let (s, c) = angle_deg.to_radians().sin_cos();
    [r * c, r * s, 0.0]
}

/// Radii, height and angles within their ranges; true when the layout can be expanded.
pub(super) fn validate_layout(l: &SymmetricLayout, errs: &mut Errors) -> bool {
    let mut ok = true;
    for (f, v) in [
        ("symmetric.base_radius_m", Some(l.base_radius_m)),
        ("symmetric.platform_radius_m", Some(l.platform_radius_m)),
        ("symmetric.neutral_height_m", l.neutral_height_m),
    ] {
        if let Some(v) = v {
            ok &= errs.positive_bounded(f, v, c::POSITION_M, "m");
        }
    }
    ok &= errs.bounded(
        "symmetric.base_pair_center_deg",
        l.base_pair_center_deg,
        360.0,
        "deg",
    );
    if let Some(p) = &l.name_prefix
        && p.chars().count() > c::NAME_CHARS
    {
        validate_name(p, "symmetric.name_prefix", errs);
        ok = false;
    }
    for (f, v) in [
        (
            "symmetric.base_pair_separation_deg",
            l.base_pair_separation_deg,
        ),
        (
            "symmetric.platform_pair_separation_deg",
            l.platform_pair_separation_deg,
        ),
    ] {
        if errs.non_negative(f, v) && v >= 120.0 {
            errs.push(f, format!("must be below 120 deg, got {v}"));
            ok = false;
        }
    }
    if l.leg.base_joint_m.is_some() || l.leg.platform_joint_m.is_some() {
        errs.push(
            "symmetric.leg",
            "the layout places the joints: remove base_joint_m and platform_joint_m",
        );
        ok = false;
    }
    ok
}
