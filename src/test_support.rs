//! Helpers shared by the unit tests.

use crate::ground::pose::Coords;

/// A smooth trajectory q(t) = q0 + a sin(w t + p), with exact first and second derivatives.
pub fn smooth(q0: &Coords, a: &Coords, w: &Coords, p: &Coords, t: f64) -> (Coords, Coords, Coords) {
    let mut q = [0.0; 6];
    let mut qd = [0.0; 6];
    let mut qdd = [0.0; 6];
    for i in 0..6 {
        let x = w[i] * t + p[i];
        q[i] = q0[i] + a[i] * x.sin();
        qd[i] = a[i] * w[i] * x.cos();
        qdd[i] = -a[i] * w[i] * w[i] * x.sin();
    }
    (q, qd, qdd)
}

/// Three hinges on an equilateral triangle of inradius `r_in` (circumradius 2 r_in) around
/// the origin, vertices at 0, 120 and 240 deg: one edge is parallel to y at x = -r_in.
pub fn triangle(
    r_in: f64,
    kind: crate::model::HingeKind,
) -> Vec<crate::description::HingeDescription> {
    (0..3)
        .map(|k| {
            let a = (k as f64 * 120.0f64).to_radians();
            crate::description::HingeDescription::new(
                [2.0 * r_in * a.cos(), 2.0 * r_in * a.sin(), 0.0],
                kind,
            )
        })
        .collect()
}

/// Uniform noise in [-amplitude, amplitude) from a linear congruential generator: the same
/// sequence for the same seed, on every machine.
pub fn noise(seed: u64, amplitude: f64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * amplitude
    }
}

/// A spherical pivot: the two-DOF universal-joint preset with its pivot made a ball joint
/// and a third leg beside the two (a copy of the first, moved round), so that roll, pitch
/// and yaw are free and driven.
pub fn spherical_pivot() -> crate::model::Platform {
    use crate::description::PivotKind;
    let mut d = crate::model::presets::description("two-dof-universal").expect("a preset");
    d.name = "spherical-pivot".into();
    if let Some(p) = d.pivot.as_mut() {
        p.kind = PivotKind::Spherical;
    }
    let mut third = d.legs[0].clone();
    third.name = Some("A3".into());
    // Leaning across its radius, so that it turns the platform about z.
    third.base_joint_m = Some([0.135, 0.0, 0.0]);
    third.platform_joint_m = Some([0.0325, 0.0563, 0.0]);
    d.legs.push(third);
    crate::model::Platform::from_description(&d).expect("a spherical pivot validates")
}
