//! The two bodies of a leg (BRIEF section 4): the cylinder pivoting at the base joint and the
//! rod with piston pivoting at the platform joint, no spin about the leg axis. Their motion
//! follows from the platform joint's, which the inverse kinematics already computed.

use nalgebra::Vector3;

use crate::model::LegInertia;
use crate::model::kinematics::LegState;

/// A two-body leg's motion: its angular acceleration (no spin), u' and u''.
pub(super) struct LegMotion {
    pub alpha: Vector3<f64>,
    pub du: Vector3<f64>,
    pub ddu: Vector3<f64>,
}

/// omega_i = u x v_p / l, alpha_i = (u x a_p - 2 l' omega_i) / l, u' = omega_i x u,
/// u'' = alpha_i x u - |omega_i|^2 u.
pub(super) fn leg_motion(s: &LegState) -> LegMotion {
    let (u, rate) = (&s.unit, s.rate);
    let inv_l = 1.0 / s.length;
    let omega = u.cross(&s.joint_velocity) * inv_l;
    let alpha = (u.cross(&s.joint_acceleration) - omega * (2.0 * rate)) * inv_l;
    LegMotion {
        alpha,
        du: omega.cross(u),
        ddu: alpha.cross(u) - u * omega.norm_squared(),
    }
}

/// The leg bodies' centre-of-mass accelerations less gravity: A_1 (cylinder), A_2 (rod).
pub(super) fn leg_accelerations(
    li: &LegInertia,
    s: &LegState,
    lm: &LegMotion,
    g: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (d1, d2) = (li.cylinder_com_m, li.rod_com_m);
    let a1 = lm.ddu * d1 - g;
    let a2 = s.unit * s.acceleration + lm.du * (2.0 * s.rate) + lm.ddu * (s.length - d2) - g;
    (a1, a2)
}

/// The force at the platform joint whose power equals the leg bodies' inertial and gravity
/// power (the module doc of `dynamics`):
/// F = (1/l) (1 - u u^T) (d_1 m_1 A_1 + (l - d_2) m_2 A_2) + u (u . m_2 A_2) + (I_t / l) alpha x u.
pub(super) fn leg_force(li: &LegInertia, s: &LegState, g: &Vector3<f64>) -> Vector3<f64> {
    let (u, l) = (&s.unit, s.length);
    let inv_l = 1.0 / l;
    let lm = leg_motion(s);
    let (a1, a2) = leg_accelerations(li, s, &lm, g);
    let (d1, d2) = (li.cylinder_com_m, li.rod_com_m);
    let sum = a1 * (d1 * li.cylinder_mass_kg) + a2 * ((l - d2) * li.rod_mass_kg);
    let perp = sum - u * u.dot(&sum);
    perp * inv_l
        + u * (li.rod_mass_kg * u.dot(&a2))
        + lm.alpha.cross(u) * (li.transverse_kg_m2 * inv_l)
}
