//! Mass properties from their description (BRIEF section 4): a mass, its centre of mass and
//! its inertia about the centre of mass, given directly or as parts combined by the
//! parallel-axis theorem (`Body::combine`).

use nalgebra::{Matrix3, Vector3};

use crate::description::BodyDescription;
use crate::ground::ceilings;
use crate::ground::error::{Errors, Result};
use crate::model::Body;

impl Body {
    /// Validate a description; errors name fields under `path`.
    pub fn from_description(d: &BodyDescription, path: &str) -> Result<Body> {
        let mut e = Errors::default();
        let body = validate(d, path, &mut e);
        e.finish(body)
    }
}

fn validate(d: &BodyDescription, path: &str, e: &mut Errors) -> Body {
    let f = |x: &str| {
        if path.is_empty() {
            x.to_string()
        } else {
            format!("{path}.{x}")
        }
    };
    if !d.parts.is_empty() {
        if d.mass_kg.is_some() || d.com_m.is_some() || d.inertia_kg_m2.is_some() {
            e.push(
                f("parts"),
                "give either parts or mass_kg/com_m/inertia_kg_m2, not both",
            );
        }
        let parts: Vec<Body> = d
            .parts
            .iter()
            .enumerate()
            .map(|(i, p)| validate(p, &f(&format!("parts[{i}]")), e))
            .collect();
        return Body::combine(&parts);
    }
    let Some(mass) = d.mass_kg else {
        e.push(f("mass_kg"), "required (or give parts)");
        return Body::NONE;
    };
    e.non_negative_bounded(&f("mass_kg"), mass, ceilings::MASS_KG, "kg");
    let com = d.com_m.unwrap_or([0.0; 3]);
    e.bounded3(&f("com_m"), com, ceilings::POSITION_M, "m");
    let rows = d.inertia_kg_m2.unwrap_or([[0.0; 3]; 3]);
    let inertia = Matrix3::from_fn(|i, j| rows[i][j]);
    check_inertia(&inertia, d.inertia_kg_m2.is_some(), &f("inertia_kg_m2"), e);
    Body {
        mass_kg: mass,
        com: Vector3::from(com),
        inertia,
    }
}

/// Symmetric, positive definite, and physically realisable (each principal moment at most the
/// sum of the other two).
fn check_inertia(i: &Matrix3<f64>, given: bool, field: &str, e: &mut Errors) {
    let ceiling = ceilings::INERTIA_KG_M2;
    if !i.iter().all(|x| x.is_finite() && x.abs() <= ceiling) {
        e.push(
            field,
            format!("every entry must be finite and within +-{ceiling:e} kg m^2"),
        );
        return;
    }
    if !given {
        return;
    }
    let scale = i.abs().max().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).abs().max() > 1e-9 * scale {
        e.push(field, "must be symmetric");
        return;
    }
    let ev = i.symmetric_eigen().eigenvalues;
    if ev.min() <= 0.0 {
        e.push(
            field,
            format!(
                "must be positive definite; its principal moments are {:?} kg m^2",
                ev.as_slice()
            ),
        );
        return;
    }
    let (a, b, c) = (ev[0], ev[1], ev[2]);
    if a > b + c + 1e-9 * scale || b > a + c + 1e-9 * scale || c > a + b + 1e-9 * scale {
        e.push(
            field,
            format!("principal moments {:?} kg m^2 break the triangle inequality: no rigid body has them", ev.as_slice()),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(m: f64, c: [f64; 3]) -> BodyDescription {
        BodyDescription {
            mass_kg: Some(m),
            com_m: Some(c),
            ..Default::default()
        }
    }

    /// Two point masses 2 m apart: I = m_1 m_2 / (m_1 + m_2) d^2 about transverse axes.
    #[test]
    fn parallel_axis_of_two_point_masses() {
        let d = BodyDescription {
            parts: vec![point(1.0, [0.0, 0.0, 1.0]), point(3.0, [0.0, 0.0, -1.0])],
            ..Default::default()
        };
        let b = Body::from_description(&d, "payload").unwrap();
        assert_eq!(b.mass_kg, 4.0);
        assert!((b.com.z + 0.5).abs() < 1e-15);
        let expected = 1.0 * 3.0 / 4.0 * 4.0;
        assert!(
            (b.inertia[(0, 0)] - expected).abs() < 1e-12
                && (b.inertia[(1, 1)] - expected).abs() < 1e-12
        );
        assert!(b.inertia[(2, 2)].abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_inertia() {
        let mut d = point(1.0, [0.0; 3]);
        d.inertia_kg_m2 = Some([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(
            Body::from_description(&d, "payload")
                .unwrap_err()
                .to_string()
                .contains("payload.inertia_kg_m2: must be symmetric")
        );
        d.inertia_kg_m2 = Some([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(
            Body::from_description(&d, "payload")
                .unwrap_err()
                .to_string()
                .contains("positive definite")
        );
        d.inertia_kg_m2 = Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 5.0]]);
        assert!(
            Body::from_description(&d, "payload")
                .unwrap_err()
                .to_string()
                .contains("triangle inequality")
        );
        let bad = BodyDescription {
            mass_kg: Some(f64::NAN),
            ..Default::default()
        };
        assert!(
            Body::from_description(&bad, "payload")
                .unwrap_err()
                .to_string()
                .contains("payload.mass_kg")
        );
    }
}
