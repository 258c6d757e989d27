//! The equivalent mass matrix M_q of the moving parts at a pose (BRIEF section 8; Wang et
//! al. 2009, eq. 15): the kinetic energy is T = 1/2 xi^T M_q xi for the platform twist
//! xi = [v; omega] at P's origin in B.
//!
//! M_q xi' is the wrench a motion needs at zero velocity and without gravity, so M_q is built
//! from the same terms as the inverse dynamics, once per unit acceleration:
//! - the body (platform and payload, mass m, centre of mass c = R c_P in B, inertia I_c in B):
//!   [[m 1, -m [c]x], [m [c]x, I_c - m [c]x [c]x]];
//! - each two-body leg: its platform-joint force F = M_3 a_p for a_p = a + alpha x r =
//!   [1, -[r]x] xi', carried to P's origin by [1; [r]x]: B M_3 B^T with B = [1; [r]x].

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::legs::leg_force;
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
            let m3 = Matrix3::from_columns(&std::array::from_fn::<_, 3, _>(|k| {
                leg_force(li, &at_rest_accelerating(s, k), &Vector3::zeros())
            }));
            let rx = s.r.cross_matrix();
            let b = |i: usize, j: usize| -> f64 {
                // B (6 x 3) = [1; [r]x].
                if i < 3 {
                    (i == j) as u8 as f64
                } else {
                    rx[(i - 3, j)]
                }
            };
            let bm = Matrix6x3::from_fn(|i, j| (0..3).map(|k| b(i, k) * m3[(k, j)]).sum());
            m += Matrix6::from_fn(|i, j| (0..3).map(|k| bm[(i, k)] * b(j, k)).sum());
        }
    }
    m
}

type Matrix6x3 = nalgebra::SMatrix<f64, 6, 3>;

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
    use crate::physics::dynamics::{DynamicsModel, mechanical_energy};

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
