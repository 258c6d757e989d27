//! Condition number of the scaled Jacobian (BRIEF section 3, singularity), computed exactly
//! where it matters and bounded cheaply everywhere else.
//!
//! kappa_2(J_s) = sqrt(lambda_max / lambda_min) of the Gram matrix M = J_s^T J_s. An exact
//! eigen-decomposition per sample costs more than the rest of the kinematic check, so the
//! tracker keeps the eigenvalues of a reference Gram matrix M_r and bounds the current ones by
//! Weyl's inequality, |lambda_i(M) - lambda_i(M_r)| <= ||M - M_r||_2 <= ||M - M_r||_F.
//! The bound is rigorous: a sample skipped because its upper bound stays below a threshold
//! cannot exceed that threshold.

use nalgebra::Matrix6;

/// Condition numbers at or above this are reported as this value: numerically singular.
pub const SINGULAR: f64 = 1e12;

/// Exact kappa_2 from the (padded) Gram matrix; `k` is the number of free coordinates.
pub fn condition_number(gram: &Matrix6<f64>) -> f64 {
    let (lo, hi) = extremes(gram);
    ratio(lo, hi)
}

/// Smallest and largest eigenvalue of a symmetric 6x6 matrix.
fn extremes(gram: &Matrix6<f64>) -> (f64, f64) {
    let ev = gram.symmetric_eigenvalues();
    (ev.min(), ev.max())
}

/// sqrt(hi / lo), capped at `SINGULAR`.
fn ratio(lo: f64, hi: f64) -> f64 {
    if !(lo > 0.0) || !(hi > 0.0) || hi >= lo * SINGULAR * SINGULAR {
        SINGULAR
    } else {
        (hi / lo).sqrt()
    }
}

/// A condition number for messages ("singular" at the cap).
pub fn format(kappa: f64) -> String {
    if kappa >= SINGULAR {
        "numerically infinite (singular)".to_string()
    } else {
        format!("{kappa:.3}")
    }
}

/// Tracks kappa_2 along a trajectory with Weyl bounds around a reference sample.
#[derive(Debug, Clone)]
pub struct ConditionTracker {
    reference: Matrix6<f64>,
    lambda_min: f64,
    lambda_max: f64,
    has_reference: bool,
    /// Number of exact evaluations so far (for benchmarks and tests).
    pub exact_evaluations: usize,
}

impl Default for ConditionTracker {
    fn default() -> Self {
        Self {
            reference: Matrix6::zeros(),
            lambda_min: 0.0,
            lambda_max: 0.0,
            has_reference: false,
            exact_evaluations: 0,
        }
    }
}

impl ConditionTracker {
    /// Exact kappa_2 of `gram`, which becomes the new reference.
    pub fn exact(&mut self, gram: &Matrix6<f64>) -> f64 {
        let (lo, hi) = extremes(gram);
        self.reference = *gram;
        self.lambda_min = lo;
        self.lambda_max = hi;
        self.has_reference = true;
        self.exact_evaluations += 1;
        ratio(lo, hi)
    }

    /// A rigorous upper bound on kappa_2 of `gram`, or `None` when the reference is too far
    /// away for a useful bound (the caller then takes `exact`).
    pub fn upper_bound(&self, gram: &Matrix6<f64>) -> Option<f64> {
        if !self.has_reference {
            return None;
        }
        let delta = (gram - self.reference).norm();
        // Beyond a quarter of lambda_min the bound loosens quickly: refresh instead.
        if !(delta < 0.25 * self.lambda_min) {
            return None;
        }
        Some(ratio(self.lambda_min - delta, self.lambda_max + delta))
    }

    /// kappa_2 where it may reach `threshold`, else a bound below it: returns
    /// `(value, exact)`. With `exact == false` the true value is <= `value` < `threshold`.
    pub fn screen(&mut self, gram: &Matrix6<f64>, threshold: f64) -> (f64, bool) {
        match self.upper_bound(gram) {
            Some(ub) if ub < threshold => (ub, false),
            _ => (self.exact(gram), true),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn spd(seed: &[f64; 36], shift: f64) -> Matrix6<f64> {
        let a = Matrix6::from_column_slice(seed);
        a * a.transpose() + Matrix6::identity() * shift
    }

    #[test]
    fn exact_value_of_a_diagonal_matrix() {
        let m = Matrix6::from_diagonal(&nalgebra::Vector6::new(4.0, 1.0, 9.0, 2.0, 3.0, 16.0));
        assert!((condition_number(&m) - 4.0).abs() < 1e-12);
        assert_eq!(condition_number(&Matrix6::zeros()), SINGULAR);
    }

    proptest! {
        /// The Weyl bound never falls below the exact value of a nearby matrix.
        #[test]
        fn upper_bound_is_rigorous(
            seed in prop::array::uniform32(-1.0f64..1.0),
            extra in prop::array::uniform4(-1.0f64..1.0),
            pert in prop::array::uniform32(-1.0f64..1.0),
            eps in 1e-6f64..1e-2,
        ) {
            let mut s = [0.0; 36];
            s[..32].copy_from_slice(&seed);
            s[32..].copy_from_slice(&extra);
            let m0 = spd(&s, 0.5);
            let mut p = [0.0; 36];
            p[..32].copy_from_slice(&pert);
            let dm = Matrix6::from_column_slice(&p) * eps;
            let m1 = m0 + (dm + dm.transpose()) * 0.5;
            let mut t = ConditionTracker::default();
            t.exact(&m0);
            if let Some(ub) = t.upper_bound(&m1) {
                prop_assert!(ub >= condition_number(&m1) * (1.0 - 1e-12));
            }
        }
    }
}
