//! The equivalent mass matrix M_q of the moving parts at a pose (BRIEF section 8; Wang et
//! al. 2009, eq. 15): the kinetic energy is T = 1/2 xi^T M_q xi for the platform twist
//! xi = [v; omega] at P's origin in B.
//!
//! M_q xi' is the wrench a motion needs at zero velocity and without gravity, so M_q is built
//! from the same terms as the inverse dynamics (the legs' in closed form, `leg_mass`, which a
//! test holds to `leg_force` at rest):
//! - the body (platform and payload, mass m, centre of mass c = R c_P in B, inertia I_c in B):
//!   [[m 1, -m [c]x], [m [c]x, I_c - m [c]x [c]x]];
//! - each two-body leg: its platform-joint force F = M_3 a_p for a_p = a + alpha x r =
//!   [1, -[r]x] xi', carried to P's origin by [1; [r]x]: B M_3 B^T with B = [1; [r]x].

#[cfg(test)]
use nalgebra::Vector3;
use nalgebra::{Matrix3, Matrix6};

use crate::model::kinematics::{KinematicsData, LegState};
use crate::model::{Body, Platform};

/// M_q (kg, kg m, kg m^2) of `body` and the platform's two-body legs at the pose whose
/// kinematics `kin` holds, attitude `rotation`.
pub(crate) fn mass_matrix(
    model: &Platform,
    body: &Body,
    rotation: &Matrix3<f64>,
    kin: &KinematicsData,
) -> Matrix6<f64> {
    let mut m = body_mass(body, rotation);
    for (leg, s) in model.legs.iter().zip(&kin.legs) {
        if let Some(li) = &leg.inertia {
            // B M_3 B^T with B = [1; [r]x]: [[M_3, -M_3 [r]x], [[r]x M_3, -[r]x M_3 [r]x]].
            let m3 = leg_mass(li, s);
            let rx = s.r.cross_matrix();
            let rm = rx * m3;
            for (i, j, b) in [
                (0, 0, m3),
                (0, 3, -(m3 * rx)),
                (3, 0, rm),
                (3, 3, -(rm * rx)),
            ] {
                let mut block = m.fixed_view_mut::<3, 3>(i, j);
                block += b;
            }
        }
    }
    m
}

/// A two-body leg's force at its platform joint per unit joint acceleration at rest,
/// F = M_3 a_p: `leg_force` with no velocity and no gravity has alpha = u x a_p / l and
/// u'' = (1 - u u^T) a_p / l, so
///   M_3 = c (1 - u u^T) + m_2 u u^T,  c = (d_1^2 m_1 + (l - d_2)^2 m_2 + I_t) / l^2.
fn leg_mass(li: &crate::model::LegInertia, s: &LegState) -> Matrix3<f64> {
    let (u, l) = (&s.unit, s.length);
    let rod = l - li.rod_com_m;
    let c = (li.cylinder_com_m * li.cylinder_com_m * li.cylinder_mass_kg
        + rod * rod * li.rod_mass_kg
        + li.transverse_kg_m2)
        / (l * l);
    let uu = u * u.transpose();
    (Matrix3::identity() - uu) * c + uu * li.rod_mass_kg
}

/// The rigid body's spatial mass matrix at P's origin, in B.
fn body_mass(b: &Body, rotation: &Matrix3<f64>) -> Matrix6<f64> {
    let c = rotation * b.com * b.mass_kg;
    let cx = c.cross_matrix();
    let inertia = rotation * b.inertia * rotation.transpose();
    let com = rotation * b.com;
    let angular = inertia - com.cross_matrix() * com.cross_matrix() * b.mass_kg;
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * b.mass_kg));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&cx);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&angular);
    m
}

/// Leg state `s` at rest with its platform joint accelerating along axis `k` (1 m/s^2).
#[cfg(test)]
fn at_rest_accelerating(s: &LegState, k: usize) -> LegState {
    let a = Vector3::ith(k, 1.0);
    LegState {
        rate: 0.0,
        acceleration: s.unit.dot(&a),
        joint_velocity: Vector3::zeros(),
        joint_acceleration: a,
        ..*s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics;
    use crate::model::presets;
    use crate::physics::dynamics::legs::leg_force;
    use crate::physics::dynamics::{DynamicsModel, mechanical_energy};

    /// The closed-form M_3 is `leg_force` at rest, without gravity, along each axis: the
    /// inverse dynamics' own leg model, on every leg of a preset with leg bodies at poses
    /// off neutral.
    #[test]
    fn a_legs_mass_is_its_force_at_rest() {
        let model = presets::get("hexapod-6x3").unwrap();
        let mut kin = KinematicsData::new(model);
        for dz in [-0.3, 0.0, 0.2] {
            let mut q = model.neutral;
            q[2] += dz;
            q[3] += 0.05;
            let zero = [0.0; 6];
            kinematics::inverse(model, &model.motion(&q, &zero, &zero), &mut kin);
            for (leg, s) in model.legs.iter().zip(&kin.legs) {
                let li = leg.inertia.as_ref().unwrap();
                let m3 = leg_mass(li, s);
                for k in 0..3 {
                    let f = leg_force(li, &at_rest_accelerating(s, k), &Vector3::zeros());
                    let d = (f - m3.column(k)).norm();
                    assert!(
                        d <= 1e-12 * f.norm().max(1.0),
                        "{}: {f} vs {}",
                        leg.name,
                        m3.column(k)
                    );
                }
            }
        }
    }

    /// 1/2 xi^T M_q xi equals the kinetic energy summed body by body (platform, payload,
    /// both bodies of every leg, from their own velocities) at random poses and twists.
    #[test]
    fn mass_matrix_is_the_kinetic_energy() {
        let mut seed = 99u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for name in [
            "hexapod-6x3",
            "hydraulic-natural-frequency",
            "wood-pneumatic-0.4",
        ] {
            let model = presets::get(name).unwrap();
            let payload = Body {
                mass_kg: 500.0,
                com: Vector3::new(0.1, -0.05, 0.3),
                inertia: Matrix3::from_diagonal(&Vector3::new(80.0, 90.0, 120.0)),
            };
            let dm = DynamicsModel::new(model, Some(&payload), 0.0, Default::default()).unwrap();
            let mut kin = KinematicsData::new(model);
            for _ in 0..20 {
                let mut q = model.neutral;
                for (k, x) in q.iter_mut().enumerate() {
                    *x += next() * if k < 3 { 0.1 } else { 0.05 };
                }
                let twist: [f64; 6] = std::array::from_fn(|_| next());
                let zero = [0.0; 6];
                let mut m = model.motion(&q, &zero, &zero);
                m.velocity = Vector3::new(twist[0], twist[1], twist[2]);
                m.angular_velocity = Vector3::new(twist[3], twist[4], twist[5]);
                kinematics::inverse(model, &m, &mut kin);
                let mq = mass_matrix(model, &dm.body, &m.rotation, &kin);
                let xi = nalgebra::Vector6::from(twist);
                let t = 0.5 * xi.dot(&(mq * xi));
                let e = mechanical_energy(model, &dm, &m, &kin);
                assert!(
                    (t - e).abs() < 1e-9 * e.abs().max(1.0),
                    "{name}: {t} vs {e}"
                );
                assert!((mq - mq.transpose()).norm() < 1e-9 * mq.norm());
            }
        }
    }
}
