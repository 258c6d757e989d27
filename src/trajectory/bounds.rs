//! Rigorous bounds on a motion between samples: `DofBounds` (what every interpolant
//! answers), and polynomials of degree at most five with enclosures of their range over an
//! interval, from the Bernstein coefficients (the convex-hull property: on [a, b] the
//! polynomial lies between the least and the largest of its Bernstein coefficients there).

use crate::ground::pose::Coords;

/// Per coordinate, upper bounds on |q'| (m/s, rad/s), |q''| and |q'''| over an interval.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DofBounds {
    pub rate: Coords,
    pub acceleration: Coords,
    pub jerk: Coords,
}

/// Degree bound plus one.
const N: usize = 6;

/// p(x) = sum_j c_j x^j, j = 0..=5.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Poly {
    pub c: [f64; N],
}

/// C(i, j) / C(5, j): the weight of power coefficient j in Bernstein coefficient i.
const BERNSTEIN: [[f64; N]; N] = {
    let binom = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 3.0, 3.0, 1.0, 0.0, 0.0],
        [1.0, 4.0, 6.0, 4.0, 1.0, 0.0],
        [1.0, 5.0, 10.0, 10.0, 5.0, 1.0],
    ];
    let mut w = [[0.0; N]; N];
    let mut i = 0;
    while i < N {
        let mut j = 0;
        while j <= i {
            w[i][j] = binom[i][j] / binom[N - 1][j];
            j += 1;
        }
        i += 1;
    }
    w
};

/// Relative widening of every enclosure, far above the rounding of the few operations
/// behind it (about 1e-15 relative to the largest coefficient).
const PAD: f64 = 1e-12;

impl Poly {
    /// Horner's rule.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// p'(x).
    pub fn derivative(&self) -> Poly {
        let mut d = [0.0; N];
        for j in 1..N {
            d[j - 1] = j as f64 * self.c[j];
        }
        Poly { c: d }
    }

    /// The antiderivative that is 0 at 0 (of a polynomial of degree at most 4).
    pub fn integral(&self) -> Poly {
        let mut c = [0.0; N];
        for j in 0..N - 1 {
            c[j + 1] = self.c[j] / (j + 1) as f64;
        }
        Poly { c }
    }

    /// The index of the last non-zero coefficient (0 for a constant).
    #[inline]
    fn degree(&self) -> usize {
        self.c.iter().rposition(|&c| c != 0.0).unwrap_or(0)
    }

    /// Coefficients of q(s) = p(a + (b - a) s): the Taylor shift to a (repeated synthetic
    /// division gives p^(j)(a) / j!), then the scaling by (b - a)^j. Only the first
    /// `degree + 1` coefficients change: the rest stay 0.
    fn restricted(&self, a: f64, b: f64, degree: usize) -> [f64; N] {
        let mut c = self.c;
        for i in 0..degree {
            for j in (i..degree).rev() {
                c[j] += a * c[j + 1];
            }
        }
        let mut scale = 1.0;
        for cj in &mut c[..=degree] {
            *cj *= scale;
            scale *= b - a;
        }
        c
    }

    /// [lo, hi] containing p(x) for every x in [a, b] (a <= b); the whole line when a
    /// coefficient is not finite (fail closed: a NaN is never dropped by a min or max).
    pub fn range(&self, a: f64, b: f64) -> (f64, f64) {
        let degree = self.degree();
        // The whole unit interval (a step's first bound) needs no shift.
        let e = if a == 0.0 && b == 1.0 {
            self.c
        } else {
            self.restricted(a, b, degree)
        };
        if !e.iter().all(|x| x.is_finite()) {
            return (f64::NEG_INFINITY, f64::INFINITY);
        }
        // The products with the zero weights and zero coefficients are left out: the sums
        // are those of the whole table, term for term (adding 0 changes no sum).
        let (lo, hi, size) = match degree {
            0 | 1 => hull::<1>(&e),
            2 => hull::<2>(&e),
            3 => hull::<3>(&e),
            4 => hull::<4>(&e),
            _ => hull::<5>(&e),
        };
        let pad = PAD * size + f64::MIN_POSITIVE;
        (lo - pad, hi + pad)
    }

    /// The largest |p(x)| over [a, b], rigorously bounded from above.
    pub fn max_abs(&self, a: f64, b: f64) -> f64 {
        let (lo, hi) = self.range(a, b);
        lo.abs().max(hi.abs())
    }
}

/// (least, largest, largest magnitude) of the Bernstein coefficients of a polynomial of
/// degree at most `D` given by its power coefficients `e` on [0, 1].
#[inline]
fn hull<const D: usize>(e: &[f64; N]) -> (f64, f64, f64) {
    let (mut lo, mut hi, mut size) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for (i, w) in BERNSTEIN.iter().enumerate() {
        let mut beta = -0.0;
        for j in 0..=i.min(D) {
            beta += w[j] * e[j];
        }
        lo = lo.min(beta);
        hi = hi.max(beta);
        size = size.max(beta.abs());
    }
    (lo, hi, size)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn range_of_a_parabola_is_tight_at_its_ends() {
        // p = x^2 on [-1, 2]: range [0, 4], enclosed (Bernstein hull [-2, 4]).
        let p = Poly {
            c: [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        };
        let (lo, hi) = p.range(-1.0, 2.0);
        assert!(lo <= 0.0 && (4.0..4.0 + 1e-9).contains(&hi), "{lo} {hi}");
        // On [1, 2], monotone: the hull is the exact range.
        let (lo, hi) = p.range(1.0, 2.0);
        assert!((lo - 1.0).abs() < 1e-9 && (hi - 4.0).abs() < 1e-9);
    }

    /// The enclosure as it was computed before the degree was used: the whole Taylor shift
    /// and all 36 products of the table.
    fn range_full_table(p: &Poly, a: f64, b: f64) -> (f64, f64) {
        let mut e = p.c;
        if !(a == 0.0 && b == 1.0) {
            for i in 0..N {
                for j in (i..N - 1).rev() {
                    e[j] += a * e[j + 1];
                }
            }
            let mut scale = 1.0;
            for ej in &mut e {
                *ej *= scale;
                scale *= b - a;
            }
        }
        let (mut lo, mut hi, mut size) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for w in &BERNSTEIN {
            let beta: f64 = w.iter().zip(&e).map(|(w, e)| w * e).sum();
            lo = lo.min(beta);
            hi = hi.max(beta);
            size = size.max(beta.abs());
        }
        let pad = PAD * size + f64::MIN_POSITIVE;
        (lo - pad, hi + pad)
    }

    #[test]
    fn a_coefficient_that_is_not_finite_bounds_nothing() {
        for bad in [f64::NAN, f64::INFINITY] {
            let p = Poly {
                c: [1.0, 2.0, 0.0, bad, 0.0, 0.0],
            };
            assert_eq!(p.max_abs(0.0, 1.0), f64::INFINITY);
            assert_eq!(p.max_abs(0.25, 0.5), f64::INFINITY);
        }
    }

    proptest! {
        /// Leaving out the zero products changes no bit of the enclosure, for every degree
        /// and on the unit interval as on a part of it.
        #[test]
        fn the_degree_leaves_the_enclosure_as_it_was(
            c in prop::array::uniform6(-10.0f64..10.0),
            degree in 0usize..6,
            a in 0.0f64..1.0,
            w in 0.0f64..1.0,
            whole in any::<bool>(),
        ) {
            let mut p = Poly { c };
            p.c[degree + 1..].iter_mut().for_each(|x| *x = 0.0);
            let (a, b) = if whole { (0.0, 1.0) } else { (a, (a + w).min(1.0)) };
            let (new, old) = (p.range(a, b), range_full_table(&p, a, b));
            prop_assert_eq!(new.0.to_bits(), old.0.to_bits());
            prop_assert_eq!(new.1.to_bits(), old.1.to_bits());
        }

        /// The enclosure contains a dense sampling of the polynomial and its derivative.
        #[test]
        fn range_contains_every_value(
            c in prop::array::uniform6(-10.0f64..10.0),
            a in -2.0f64..2.0,
            w in 1e-6f64..3.0,
        ) {
            let p = Poly { c };
            let b = a + w;
            for q in [p, p.derivative(), p.derivative().derivative()] {
                let (lo, hi) = q.range(a, b);
                for i in 0..=200 {
                    let x = a + w * i as f64 / 200.0;
                    let v = q.eval(x);
                    prop_assert!(lo <= v && v <= hi, "{v} outside [{lo}, {hi}] at {x}");
                }
            }
        }
    }
}
