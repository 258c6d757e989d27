//! Condition number of the scaled Jacobian (BRIEF section 3, singularity), computed exactly
//! where it matters and bounded cheaply everywhere else.
//!
//! kappa_2(J_s) = sigma_max / sigma_min, the squared singular values being the eigenvalues of
//! the Gram matrix J_s^T J_s. An eigen-decomposition per sample costs more than the rest of the
//! kinematic check, so the tracker keeps the singular values of a reference Jacobian J_r and
//! bounds the current ones by Weyl's inequality for singular values,
//! |sigma_i(J) - sigma_i(J_r)| <= ||J - J_r||_2 <= ||J - J_r||_F,
//! which costs one pass over the rows. The bound is rigorous: a sample skipped because its
//! upper bound stays below a threshold cannot exceed that threshold.

use nalgebra::{Matrix6, Vector6};

/// Condition numbers at or above this are reported as this value: numerically singular.
pub(crate) const SINGULAR: f64 = 1e12;

/// The trajectory maximum is computed exactly wherever a sample could exceed the running
/// maximum by more than this fraction; the reported maximum is thus at least
/// 1 / (1 + MAX_SLACK) of the true one.
pub(crate) const MAX_SLACK: f64 = 1e-3;

/// Exact kappa_2 of the Jacobian with these rows over its first `k` columns.
pub fn condition_number(rows: &[Vector6<f64>], k: usize) -> f64 {
    let (lo, hi) = singular_extremes(rows, k);
    ratio(lo, hi)
}

/// Smallest and largest singular value of the n x k matrix with these rows.
///
/// From the Gram matrix G = sum_i r_i r_i^T; for k < 6 its unused diagonal is padded with
/// trace/k, the mean eigenvalue of the k x k block, which lies between the block's extremes,
/// so the padded 6 x 6 matrix has the same smallest and largest eigenvalue.
pub(crate) fn singular_extremes(rows: &[Vector6<f64>], k: usize) -> (f64, f64) {
    let mut g = Matrix6::zeros();
    for r in rows {
        g.ger(1.0, r, r, 1.0);
    }
    if k < 6 {
        let mean = (0..k).map(|j| g[(j, j)]).sum::<f64>() / k.max(1) as f64;
        for j in k..6 {
            g[(j, j)] = mean;
        }
    }
    let ev = g.symmetric_eigenvalues();
    (ev.min().max(0.0).sqrt(), ev.max().max(0.0).sqrt())
}

/// hi / lo, capped at `SINGULAR`.
pub(crate) fn ratio(lo: f64, hi: f64) -> f64 {
    if !(lo > 0.0) || !(hi > 0.0) || hi >= lo * SINGULAR {
        SINGULAR
    } else {
        hi / lo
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
    k: usize,
    reference: Vec<Vector6<f64>>,
    sigma_min: f64,
    sigma_max: f64,
    has_reference: bool,
    /// Number of exact evaluations so far.
    pub exact_evaluations: usize,
}

impl ConditionTracker {
    /// A tracker for Jacobians of `rows` rows over `k` free coordinates.
    pub fn new(rows: usize, k: usize) -> Self {
        Self {
            k,
            reference: vec![Vector6::zeros(); rows],
            sigma_min: 0.0,
            sigma_max: 0.0,
            has_reference: false,
            exact_evaluations: 0,
        }
    }

    /// Exact kappa_2 of `rows`, which become the new reference.
    pub(crate) fn exact(&mut self, rows: &[Vector6<f64>]) -> f64 {
        let (lo, hi) = self.exact_extremes(rows);
        ratio(lo, hi)
    }

    /// Exact extreme singular values of `rows`, which become the new reference.
    pub(crate) fn exact_extremes(&mut self, rows: &[Vector6<f64>]) -> (f64, f64) {
        let (lo, hi) = singular_extremes(rows, self.k);
        self.reference.copy_from_slice(rows);
        self.sigma_min = lo;
        self.sigma_max = hi;
        self.has_reference = true;
        self.exact_evaluations += 1;
        (lo, hi)
    }

    /// A rigorous upper bound on kappa_2 of `rows`, or `None` when the reference is too far
    /// away for a useful bound (the caller then takes `exact`).
    pub(crate) fn upper_bound(&self, rows: &[Vector6<f64>]) -> Option<f64> {
        self.weyl_bounds(rows).map(|(lo, hi)| ratio(lo, hi))
    }

    /// Bounds [lo, hi] on the extreme singular values of `rows` from the reference (Weyl:
    /// each moves by at most the Frobenius distance), or `None` without a reference or when
    /// it is farther than a quarter of its sigma_min (beyond, the bound loosens quickly).
    pub(crate) fn weyl_bounds(&self, rows: &[Vector6<f64>]) -> Option<(f64, f64)> {
        if !self.has_reference {
            return None;
        }
        let delta2: f64 = rows
            .iter()
            .zip(&self.reference)
            .map(|(a, b)| (a - b).norm_squared())
            .sum();
        let delta = delta2.sqrt();
        (delta < 0.25 * self.sigma_min).then_some((self.sigma_min - delta, self.sigma_max + delta))
    }

    /// `weyl_bounds`, refreshed with an exact evaluation when the reference is too far away.
    pub(crate) fn sigma_bounds(&mut self, rows: &[Vector6<f64>]) -> (f64, f64) {
        match self.weyl_bounds(rows) {
            Some(bounds) => bounds,
            None => self.exact_extremes(rows),
        }
    }

    /// kappa_2 where it may reach `threshold`, else a bound below it: returns
    /// `(value, exact)`. With `exact == false` the true value is <= `value` < `threshold`.
    pub(crate) fn screen(&mut self, rows: &[Vector6<f64>], threshold: f64) -> (f64, bool) {
        match self.upper_bound(rows) {
            Some(ub) if ub < threshold => (ub, false),
            _ => (self.exact(rows), true),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn rows(v: &[f64]) -> Vec<Vector6<f64>> {
        v.chunks(6).map(Vector6::from_column_slice).collect()
    }

    #[test]
    fn exact_value_of_a_diagonal_matrix() {
        let mut v = vec![0.0; 36];
        for (i, d) in [2.0, 1.0, 3.0, 1.5, 4.0, 1.2].iter().enumerate() {
            v[i * 7] = *d;
        }
        assert!((condition_number(&rows(&v), 6) - 4.0).abs() < 1e-12);
        assert_eq!(condition_number(&rows(&[0.0; 36]), 6), SINGULAR);
        // Two columns used of six: the padding does not change the answer.
        let two = rows(&[3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((condition_number(&two, 2) - 3.0).abs() < 1e-12);
    }

    proptest! {
        /// The Weyl bound never falls below the exact value of a nearby Jacobian.
        #[test]
        fn upper_bound_is_rigorous(
            a in prop::collection::vec(-1.0f64..1.0, 36),
            p in prop::collection::vec(-1.0f64..1.0, 36),
            eps in 1e-6f64..1e-1,
        ) {
            let mut r0 = rows(&a);
            for (i, r) in r0.iter_mut().enumerate() {
                r[i] += 2.0; // keep it well conditioned
            }
            let r1: Vec<_> = r0.iter().zip(rows(&p)).map(|(a, b)| a + b * eps).collect();
            let mut t = ConditionTracker::new(6, 6);
            t.exact(&r0);
            if let Some(ub) = t.upper_bound(&r1) {
                prop_assert!(ub >= condition_number(&r1, 6) * (1.0 - 1e-12));
            }
        }
    }
}
