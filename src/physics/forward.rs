//! Forward kinematics (BRIEF section 3): leg lengths to pose, by Newton-Raphson (Gauss-Newton
//! when there are more legs than free coordinates) from the neutral pose or a hint.
//!
//! The Jacobian column of free coordinate j is the vector of leg rates for the unit rate
//! q'_j = 1, taken from the inverse kinematics itself: one mechanism for free and pivoted
//! platforms alike.

use nalgebra::{DMatrix, DVector};

use crate::ground::error::{Error, Result};
use crate::ground::pose::Coords;
use crate::model::Platform;
use crate::model::kinematics::{self, KinematicsData};

/// Convergence tolerance on the largest length residual (m).
pub(crate) const TOLERANCE_M: f64 = 1e-9;
/// Iterations before giving up.
pub(crate) const MAX_ITERATIONS: usize = 50;

/// A converged forward-kinematics solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardSolution {
    /// Absolute coordinates (m, rad).
    pub q: Coords,
    pub iterations: usize,
    /// Largest |l_i(q) - l_i,target| at the solution (m).
    pub residual_m: f64,
}

/// The legs `lengths` are for (every leg, or the actuated ones), each length checked to lie
/// in its leg's range.
fn target_legs(model: &Platform, lengths: &[f64]) -> Result<Vec<usize>> {
    let legs: Vec<usize> = if lengths.len() == model.legs.len() {
        (0..model.legs.len()).collect()
    } else if lengths.len() == model.actuated.len() {
        model.actuated.clone()
    } else {
        return Err(Error::invalid(
            "lengths_m",
            format!(
                "{} lengths given; platform '{}' needs {} (every leg) or {} (the actuated legs)",
                lengths.len(),
                model.name,
                model.legs.len(),
                model.actuated.len()
            ),
        ));
    };
    for (k, (&i, &l)) in legs.iter().zip(lengths).enumerate() {
        let leg = &model.legs[i];
        if !(l.is_finite() && leg.within_stroke(l)) {
            return Err(Error::invalid(
                format!("lengths_m[{k}]"),
                format!(
                    "{l} m is outside leg {} ({})'s length range [{}, {}] m",
                    i + 1,
                    leg.name,
                    leg.min_length_m,
                    leg.max_length_m
                ),
            ));
        }
    }
    Ok(legs)
}

/// Solve for the pose whose leg lengths are `lengths`: one per leg, or one per actuated leg
/// (then only those are matched). `start` is an absolute starting pose (default neutral).
pub fn solve(model: &Platform, lengths: &[f64], start: Option<Coords>) -> Result<ForwardSolution> {
    let legs = target_legs(model, lengths)?;
    let free: Vec<usize> = (0..6).filter(|&j| model.free_dofs()[j]).collect();
    let mut q = start.unwrap_or(model.neutral);
    let mut data = KinematicsData::new(model);
    let residual = |q: &Coords, data: &mut KinematicsData| -> DVector<f64> {
        kinematics::inverse(model, &model.motion(q, &[0.0; 6], &[0.0; 6]), data);
        DVector::from_iterator(
            legs.len(),
            legs.iter()
                .zip(lengths)
                .map(|(&i, &l)| data.legs[i].length - l),
        )
    };
    let mut r = residual(&q, &mut data);
    for iteration in 0..=MAX_ITERATIONS {
        let worst = r.amax();
        if worst <= TOLERANCE_M {
            return Ok(ForwardSolution {
                q,
                iterations: iteration,
                residual_m: worst,
            });
        }
        if iteration == MAX_ITERATIONS || !worst.is_finite() {
            break;
        }
        let jac = jacobian(model, &q, &legs, &free, &mut data);
        let svd = jac.svd(true, true);
        if svd.singular_values.min() <= 1e-12 * svd.singular_values.max() {
            return Err(Error::invalid(
                "lengths_m",
                format!("the Jacobian is singular at iteration {iteration}: no unique pose"),
            ));
        }
        let step = svd
            .solve(&(-&r), 1e-14)
            .map_err(|e| Error::invalid("lengths_m", e))?;
        // Halve the step until the residual falls (keeps Newton from overshooting far away).
        let mut scale = 1.0;
        loop {
            let mut trial = q;
            for (k, &j) in free.iter().enumerate() {
                trial[j] += scale * step[k];
            }
            let rt = residual(&trial, &mut data);
            if rt.norm() < r.norm() || scale < 1e-6 {
                q = trial;
                r = rt;
                break;
            }
            scale *= 0.5;
        }
    }
    Err(Error::invalid(
        "lengths_m",
        format!(
            "forward kinematics did not converge: residual {:.3e} m after {MAX_ITERATIONS} \
             iterations (tolerance {TOLERANCE_M:e} m); the lengths may not belong to one pose, \
             or the start pose is too far away",
            r.amax()
        ),
    ))
}

/// d l_i / d q_j for the chosen legs and free coordinates.
fn jacobian(
    model: &Platform,
    q: &Coords,
    legs: &[usize],
    free: &[usize],
    data: &mut KinematicsData,
) -> DMatrix<f64> {
    let mut jac = DMatrix::zeros(legs.len(), free.len());
    for (k, &j) in free.iter().enumerate() {
        let mut qd = [0.0; 6];
        qd[j] = 1.0;
        kinematics::inverse(model, &model.motion(q, &qd, &[0.0; 6]), data);
        for (row, &i) in legs.iter().enumerate() {
            jac[(row, k)] = data.legs[i].rate;
        }
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets;
    use proptest::prelude::*;

    fn lengths(model: &Platform, q: &Coords) -> Vec<f64> {
        let mut d = KinematicsData::new(model);
        kinematics::inverse(model, &model.motion(q, &[0.0; 6], &[0.0; 6]), &mut d);
        d.legs.iter().map(|s| s.length).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// FK(IK(pose)) returns the pose to 1e-9.
        #[test]
        fn forward_inverts_inverse(
            preset in prop::sample::select(vec!["hexapod-6x3", "flight-simulator", "wood-pneumatic-0.8", "hydraulic-natural-frequency"]),
            dx in prop::array::uniform3(-0.1f64..0.1),
            da in prop::array::uniform3(-4.0f64..4.0),
        ) {
            let model = presets::platform(preset).unwrap();
            let stroke = model.legs[0].stroke_m();
            let mut q = model.neutral;
            for k in 0..3 {
                q[k] += dx[k] * stroke;
                q[3 + k] += da[k].to_radians();
            }
            let l = lengths(&model, &q);
            let sol = solve(&model, &l, None).unwrap();
            for k in 0..6 {
                prop_assert!((sol.q[k] - q[k]).abs() < 1e-9, "coordinate {k}: {} vs {}", sol.q[k], q[k]);
            }
            prop_assert!(sol.residual_m <= TOLERANCE_M);
        }
    }

    #[test]
    fn pivot_platform_forward() {
        let model = presets::platform("two-dof-universal").unwrap();
        let mut q = model.neutral;
        q[3] = 6f64.to_radians();
        q[4] = -4f64.to_radians();
        let l = lengths(&model, &q);
        let sol = solve(&model, &l, None).unwrap();
        assert!((sol.q[3] - q[3]).abs() < 1e-9 && (sol.q[4] - q[4]).abs() < 1e-9);
    }

    #[test]
    fn actuated_legs_only_and_bad_counts() {
        let model = presets::platform("hexapod-6x3").unwrap();
        let mut q = model.neutral;
        q[2] += 0.2;
        let l = lengths(&model, &q);
        let sol = solve(&model, &l[..6], None).unwrap();
        assert!((sol.q[2] - q[2]).abs() < 1e-9);
        let e = solve(&model, &l[..5], None).unwrap_err();
        assert!(e.to_string().contains("needs 9 (every leg) or 6"), "{e}");
        let mut bad = l.clone();
        bad[0] = 100.0;
        assert!(
            solve(&model, &bad, None)
                .unwrap_err()
                .to_string()
                .contains("lengths_m[0]")
        );
    }

    /// Lengths that belong to no pose (one leg too long for the others) do not converge.
    #[test]
    fn inconsistent_lengths_fail_clearly() {
        let model = presets::platform("hexapod-6x3").unwrap();
        let mut l = lengths(&model, &model.neutral);
        l[6] += 0.3; // a pneumatic leg that disagrees with the six hydraulic ones
        let e = solve(&model, &l, None).unwrap_err();
        assert!(e.to_string().contains("did not converge"), "{e}");
    }
}
