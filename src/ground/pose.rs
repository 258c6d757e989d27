//! Poses, attitude and the platform's motion state (BRIEF section 2).
//!
//! Generalised coordinates `q = [x, y, z, roll, pitch, yaw]`: P's origin in B (m) and the
//! attitude R = Rz(yaw) Ry(pitch) Rx(roll) (rad). A point p of P is at t + R p in B.

use nalgebra::{Matrix3, Vector3};

/// Generalised coordinates, or their first or second time derivatives, in SI units
/// (m, rad; m/s, rad/s; m/s^2, rad/s^2). Order: surge x, sway y, heave z, roll, pitch, yaw.
pub type Coords = [f64; 6];

/// Names of the six generalised coordinates, in order.
pub(crate) const DOF_NAMES: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// One of the six generalised coordinates.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    utoipa::ToSchema,
    strum::IntoStaticStr,
    strum::VariantArray,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Dof {
    Surge,
    Sway,
    Heave,
    Roll,
    Pitch,
    Yaw,
}

impl Dof {
    /// In coordinate order.
    pub const ALL: [Dof; 6] = [
        Dof::Surge,
        Dof::Sway,
        Dof::Heave,
        Dof::Roll,
        Dof::Pitch,
        Dof::Yaw,
    ];
}

/// R = Rz(yaw) Ry(pitch) Rx(roll).
pub(crate) fn rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sp, cp) = yaw.sin_cos();
    Matrix3::new(
        cp * ct,
        cp * st * sf - sp * cf,
        cp * st * cf + sp * sf,
        sp * ct,
        sp * st * sf + cp * cf,
        sp * st * cf - cp * sf,
        -st,
        ct * sf,
        ct * cf,
    )
}

/// The full motion state of the platform at one instant, all in B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// t: P's origin in B (m).
    pub position: Vector3<f64>,
    /// R: P's axes in B.
    pub rotation: Matrix3<f64>,
    /// v = t' (m/s).
    pub velocity: Vector3<f64>,
    /// omega (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// a = t'' (m/s^2).
    pub acceleration: Vector3<f64>,
    /// alpha = omega' (rad/s^2).
    pub angular_acceleration: Vector3<f64>,
}

impl Motion {
    /// Motion state from coordinates and their derivatives.
    ///
    /// omega = psi' z + theta' (Rz(psi) y) + phi' (Rz(psi) Ry(theta) x)  (BRIEF section 2), i.e.
    /// omega = E(theta, psi) [phi', theta', psi']; its derivative alpha = E q'' + E' q'.
    pub(crate) fn from_coords(q: &Coords, qd: &Coords, qdd: &Coords) -> Self {
        let (st, ct) = q[4].sin_cos();
        let (sp, cp) = q[5].sin_cos();
        let rotation = rotation(q[3], q[4], q[5]);
        // Columns of E: the roll axis Rz Ry x, the pitch axis Rz y, the yaw axis z.
        let e_roll = Vector3::new(cp * ct, sp * ct, -st);
        let e_pitch = Vector3::new(-sp, cp, 0.0);
        let e_yaw = Vector3::z();
        let (dphi, dth, dpsi) = (qd[3], qd[4], qd[5]);
        let omega = e_roll * dphi + e_pitch * dth + e_yaw * dpsi;
        let de_roll = Vector3::new(
            -sp * ct * dpsi - cp * st * dth,
            cp * ct * dpsi - sp * st * dth,
            -ct * dth,
        );
        let de_pitch = Vector3::new(-cp * dpsi, -sp * dpsi, 0.0);
        let alpha =
            e_roll * qdd[3] + e_pitch * qdd[4] + e_yaw * qdd[5] + de_roll * dphi + de_pitch * dth;
        Motion {
            position: Vector3::new(q[0], q[1], q[2]),
            rotation,
            velocity: Vector3::new(qd[0], qd[1], qd[2]),
            angular_velocity: omega,
            acceleration: Vector3::new(qdd[0], qdd[1], qdd[2]),
            angular_acceleration: alpha,
        }
    }

    /// Replace the translation by the one a fixed pivot imposes: the platform point
    /// `c_p` (in P) stays at `c_b` (in B), so t = c_b - R c_p, v = -omega x (R c_p),
    /// a = -alpha x (R c_p) - omega x (omega x (R c_p)).
    pub(crate) fn pin(&mut self, c_b: &Vector3<f64>, c_p: &Vector3<f64>) {
        let rc = self.rotation * c_p;
        let w = self.angular_velocity;
        self.position = c_b - rc;
        self.velocity = -w.cross(&rc);
        self.acceleration = -self.angular_acceleration.cross(&rc) - w.cross(&w.cross(&rc));
    }
}

/// Roll, pitch, yaw (rad) of a rotation matrix R = Rz Ry Rx (pitch in [-pi/2, pi/2]).
pub(crate) fn euler_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    [roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx_eq::close;

    mod approx_eq {
        pub fn close(a: f64, b: f64, tol: f64) -> bool {
            (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
        }
    }

    #[test]
    fn rotation_is_rz_ry_rx() {
        let (f, t, p): (f64, f64, f64) = (0.3, -0.2, 1.1);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, f.cos(), -f.sin(), 0.0, f.sin(), f.cos());
        let ry = Matrix3::new(t.cos(), 0.0, t.sin(), 0.0, 1.0, 0.0, -t.sin(), 0.0, t.cos());
        let rz = Matrix3::new(p.cos(), -p.sin(), 0.0, p.sin(), p.cos(), 0.0, 0.0, 0.0, 1.0);
        assert!((rotation(f, t, p) - rz * ry * rx).norm() < 1e-14);
        let back = euler_angles(&rotation(f, t, p));
        assert!(close(back[0], f, 1e-12) && close(back[1], t, 1e-12) && close(back[2], p, 1e-12));
    }

    /// omega from Euler rates agrees with the skew part of R' R^T by central differences,
    /// and alpha with the central difference of omega.
    #[test]
    fn angular_velocity_and_acceleration_match_finite_differences() {
        let q = |t: f64| [0.0, 0.0, 0.0, 0.4 * t.sin(), 0.3 * (2.0 * t).cos(), 0.7 * t];
        let qd = |t: f64| [0.0, 0.0, 0.0, 0.4 * t.cos(), -0.6 * (2.0 * t).sin(), 0.7];
        let qdd = |t: f64| [0.0, 0.0, 0.0, -0.4 * t.sin(), -1.2 * (2.0 * t).cos(), 0.0];
        let t0 = 0.37;
        let h = 1e-5;
        let m = Motion::from_coords(&q(t0), &qd(t0), &qdd(t0));
        let rdot = (rotation(q(t0 + h)[3], q(t0 + h)[4], q(t0 + h)[5])
            - rotation(q(t0 - h)[3], q(t0 - h)[4], q(t0 - h)[5]))
            / (2.0 * h);
        let w = rdot * m.rotation.transpose();
        let omega_fd = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert!((omega_fd - m.angular_velocity).norm() < 1e-8);
        let wp = Motion::from_coords(&q(t0 + h), &qd(t0 + h), &qdd(t0 + h)).angular_velocity;
        let wm = Motion::from_coords(&q(t0 - h), &qd(t0 - h), &qdd(t0 - h)).angular_velocity;
        assert!(((wp - wm) / (2.0 * h) - m.angular_acceleration).norm() < 1e-7);
    }

    #[test]
    fn pin_keeps_the_pivot_fixed() {
        let mut m = Motion::from_coords(
            &[0.0, 0.0, 0.0, 0.2, -0.1, 0.0],
            &[0.0, 0.0, 0.0, 0.5, 0.3, 0.0],
            &[0.0; 6],
        );
        let cb = Vector3::new(0.0, 0.0, 0.03);
        let cp = Vector3::new(0.0, 0.0, -0.2);
        m.pin(&cb, &cp);
        assert!((m.position + m.rotation * cp - cb).norm() < 1e-15);
        // Velocity of the pivot point: v + omega x R c_p = 0.
        let rc = m.rotation * cp;
        assert!((m.velocity + m.angular_velocity.cross(&rc)).norm() < 1e-15);
    }
}
