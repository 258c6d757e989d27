//! Rigid-body mass properties: a mass, its centre of mass and its inertia about the centre of
//! mass, given directly or as parts combined by the parallel-axis theorem (Steiner):
//! m = sum m_k, c = sum m_k c_k / m, I_c = sum [I_k + m_k (|d_k|^2 1 - d_k d_k^T)], d_k = c_k - c.

use nalgebra::{Matrix3, Vector3};

/// Validated mass properties in P.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub mass_kg: f64,
    /// Centre of mass in P (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass in P axes (kg m^2).
    pub inertia: Matrix3<f64>,
}

impl Body {
    pub(crate) const NONE: Body = Body {
        mass_kg: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// Two bodies as one (parallel-axis theorem).
    pub(crate) fn combine(bodies: &[Body]) -> Body {
        let mass: f64 = bodies.iter().map(|b| b.mass_kg).sum();
        if mass <= 0.0 {
            return Body::NONE;
        }
        let com = bodies
            .iter()
            .map(|b| b.com * b.mass_kg)
            .sum::<Vector3<f64>>()
            / mass;
        let inertia = bodies
            .iter()
            .map(|b| {
                let d = b.com - com;
                b.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass_kg
            })
            .sum();
        Body {
            mass_kg: mass,
            com,
            inertia,
        }
    }
}
