//! What a trajectory is between its samples, for the check that covers every instant: the
//! analytic definition itself where there is one; for rows that give poses, rates and
//! accelerations the quintic Hermite interpolant through them; for rows whose derivatives
//! were estimated, the cubic Hermite through the estimated rates and accelerations, the
//! pose integrated from each sample (a rounded export's poses disagree with any smooth
//! derivative by their rounding, which a quintic through both would turn into wiggles of
//! 30 m/s^2). At the samples each is what the sampled check saw. Each answers the state at
//! any time of a step and rigorous bounds on |q'|, |q''| and |q'''| over any part of it
//! (docs/certification.md).

use serde::Serialize;
use utoipa::ToSchema;

pub use super::bounds::DofBounds;
use super::bounds::Poly;

use super::analytic::AnalyticMotion;
use super::{DerivativeSource, Trajectory};
use crate::ground::pose::Coords;

/// Which function of time the check assumes between samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum InterpolantKind {
    /// The analytic trajectory's own sinusoids and soft start.
    Analytic,
    /// Per step, the quintic polynomial matching pose, rate and acceleration at both samples.
    QuinticHermite,
    /// Per step, the cubic polynomial matching the (estimated) rate and acceleration at both
    /// samples; the pose is the sample's plus the rate's integral since it.
    RateHermite,
}

/// A trajectory's motion between its samples.
#[derive(Debug, Clone, Copy)]
pub enum Interpolant<'a> {
    Analytic(&'a AnalyticMotion),
    Hermite(&'a Trajectory),
    RateHermite(&'a Trajectory),
}

impl Trajectory {
    /// The motion between samples, or why there is none to certify.
    pub fn interpolant(&self) -> Result<Interpolant<'_>, &'static str> {
        match &self.analytic {
            Some(a) if a.is_smooth() => Ok(Interpolant::Analytic(a)),
            Some(_) => Err(
                "a linear soft start has kinks at both ends (the rate jumps there), which no \
                 bound on the acceleration covers; a quintic soft start is smooth",
            ),
            None => match self.derivatives {
                Some(DerivativeSource::Differenced)
                | Some(DerivativeSource::GivenRatesDifferencedAccelerations) => {
                    Ok(Interpolant::RateHermite(self))
                }
                _ => Ok(Interpolant::Hermite(self)),
            },
        }
    }
}

impl Interpolant<'_> {
    pub fn kind(&self) -> InterpolantKind {
        match self {
            Interpolant::Analytic(_) => InterpolantKind::Analytic,
            Interpolant::Hermite(_) => InterpolantKind::QuinticHermite,
            Interpolant::RateHermite(_) => InterpolantKind::RateHermite,
        }
    }

    /// (q, q', q'') at time t of step `k` (between samples k and k + 1).
    pub fn state(&self, k: usize, t: f64) -> [Coords; 3] {
        match self {
            Interpolant::Analytic(a) => a.at(t),
            Interpolant::Hermite(tr) => {
                let (t0, h) = (tr.time_s[k], tr.time_s[k + 1] - tr.time_s[k]);
                let x = (t - t0) / h;
                let mut out = [[0.0; 6]; 3];
                for d in 0..6 {
                    let p = hermite(tr, k, d);
                    let (p1, p2) = (p.derivative(), p.derivative().derivative());
                    out[0][d] = tr.q[k][d] + p.eval(x);
                    out[1][d] = p1.eval(x) / h;
                    out[2][d] = p2.eval(x) / (h * h);
                }
                out
            }
            Interpolant::RateHermite(tr) => {
                let (t0, h) = (tr.time_s[k], tr.time_s[k + 1] - tr.time_s[k]);
                let x = (t - t0) / h;
                let mut out = [[0.0; 6]; 3];
                for d in 0..6 {
                    let r = rate_hermite(tr, k, d);
                    out[0][d] = tr.q[k][d] + h * r.integral().eval(x);
                    out[1][d] = r.eval(x);
                    out[2][d] = r.derivative().eval(x) / h;
                }
                out
            }
        }
    }

    /// Bounds on the derivatives over the whole of step `k` (from ta to tb), cheaper and
    /// looser than `bounds` where that helps: an analytic motion's over all time.
    pub fn coarse_bounds(&self, k: usize, ta: f64, tb: f64) -> DofBounds {
        match self {
            Interpolant::Analytic(a) => a.coarse_bounds(),
            _ => self.bounds(k, ta, tb),
        }
    }

    /// Bounds on the derivatives over [ta, tb], a part of step `k`.
    pub fn bounds(&self, k: usize, ta: f64, tb: f64) -> DofBounds {
        match self {
            Interpolant::Analytic(a) => a.bounds(ta, tb),
            Interpolant::Hermite(tr) => {
                let (t0, h) = (tr.time_s[k], tr.time_s[k + 1] - tr.time_s[k]);
                let (xa, xb) = (((ta - t0) / h).max(0.0), ((tb - t0) / h).min(1.0));
                let mut b = DofBounds::default();
                for d in 0..6 {
                    let p1 = hermite(tr, k, d).derivative();
                    let p2 = p1.derivative();
                    b.rate[d] = p1.max_abs(xa, xb) / h;
                    b.acceleration[d] = p2.max_abs(xa, xb) / (h * h);
                    b.jerk[d] = p2.derivative().max_abs(xa, xb) / (h * h * h);
                }
                b
            }
            Interpolant::RateHermite(tr) => {
                let (t0, h) = (tr.time_s[k], tr.time_s[k + 1] - tr.time_s[k]);
                let (xa, xb) = (((ta - t0) / h).max(0.0), ((tb - t0) / h).min(1.0));
                let mut b = DofBounds::default();
                for d in 0..6 {
                    let r = rate_hermite(tr, k, d);
                    let r1 = r.derivative();
                    b.rate[d] = r.max_abs(xa, xb);
                    b.acceleration[d] = r1.max_abs(xa, xb) / h;
                    b.jerk[d] = r1.derivative().max_abs(xa, xb) / (h * h);
                }
                b
            }
        }
    }
}

impl Interpolant<'_> {
    /// Bounds on the derivatives over steps `k0..k1` together, each at least that step's
    /// `coarse_bounds` (so that a decision these bounds allow, a step's own allow too). An
    /// analytic motion's are its bounds over all time; a rate Hermite's come from the
    /// cubic's own Bernstein coefficients (`rate_hull`), cheaper than the elevated hull.
    pub fn block_bounds(&self, k0: usize, k1: usize) -> DofBounds {
        match self {
            Interpolant::Analytic(a) => a.coarse_bounds(),
            Interpolant::Hermite(tr) => (k0..k1).fold(DofBounds::default(), |acc, k| {
                upper(&acc, &self.bounds(k, tr.time_s[k], tr.time_s[k + 1]))
            }),
            Interpolant::RateHermite(tr) => (k0..k1).fold(DofBounds::default(), |acc, k| {
                upper(&acc, &rate_hull(tr, k))
            }),
        }
    }
}

/// The larger of both bounds, coordinate by coordinate (a NaN gives infinity).
fn upper(a: &DofBounds, b: &DofBounds) -> DofBounds {
    let m = |x: &Coords, y: &Coords| std::array::from_fn(|d| amax(x[d], y[d]));
    DofBounds {
        rate: m(&a.rate, &b.rate),
        acceleration: m(&a.acceleration, &b.acceleration),
        jerk: m(&a.jerk, &b.jerk),
    }
}

/// max(a, b) for a >= 0 that is never NaN: infinity when b is NaN (fail closed).
#[inline]
fn amax(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else if b <= a {
        a
    } else {
        f64::INFINITY
    }
}

/// Relative margin of `rate_hull` over the rounding of its few operations, and over the
/// elevated hull's (whose pad is 1e-12 of its largest coefficient).
const HULL_MARGIN: f64 = 1e-9;

/// An absolute floor of `rate_hull`'s coefficients, far below any physical quantity and
/// above the elevated hull's own (f64::MIN_POSITIVE, before its division by a step).
const HULL_FLOOR: f64 = 1e-200;

/// |t1 + t2 + t3| widened by the margin of the terms' magnitudes: at least the exact value
/// and at least what the elevated hull computes from the same data.
#[inline]
fn padded(t1: f64, t2: f64, t3: f64) -> f64 {
    (t1 + t2 + t3).abs() + HULL_MARGIN * (t1.abs() + t2.abs() + t3.abs()) + HULL_FLOOR
}

/// Bounds over step `k` of the rate Hermite from its Bernstein coefficients in its own
/// degree (the convex-hull property). The rate r(x) = sum_i b_i B_i^3(x) with
/// b = (v0, v0 + h a0 / 3, v1 - h a1 / 3, v1); q'' = r' / h has the coefficients
/// (a0, 3 s - a0 - a1, a1), s = (v1 - v0) / h; q''' = r'' / h^2 is linear with the end
/// values (6 s - 4 a0 - 2 a1) / h and (2 a0 + 4 a1 - 6 s) / h. The degree-3 hull contains
/// the degree-5 one `bounds` takes (degree elevation averages neighbouring coefficients).
fn rate_hull(tr: &Trajectory, k: usize) -> DofBounds {
    let h = tr.time_s[k + 1] - tr.time_s[k];
    let (qd, qdd) = ((&tr.qd[k], &tr.qd[k + 1]), (&tr.qdd[k], &tr.qdd[k + 1]));
    let mut b = DofBounds::default();
    for d in 0..6 {
        let (v0, v1, a0, a1) = (qd.0[d], qd.1[d], qdd.0[d], qdd.1[d]);
        let s = (v1 - v0) / h;
        let inner = amax(
            padded(v0, h * a0 / 3.0, 0.0),
            padded(v1, -h * a1 / 3.0, 0.0),
        );
        b.rate[d] = amax(amax(padded(v0, 0.0, 0.0), padded(v1, 0.0, 0.0)), inner);
        let middle = padded(3.0 * s, -a0, -a1);
        let ends = amax(padded(a0, 0.0, 0.0), padded(a1, 0.0, 0.0));
        b.acceleration[d] = amax(ends, middle);
        let ends = amax(
            padded(6.0 * s, -4.0 * a0, -2.0 * a1),
            padded(-6.0 * s, 2.0 * a0, 4.0 * a1),
        );
        b.jerk[d] = amax(0.0, ends / h);
    }
    b
}

/// The rate of coordinate `d` over step `k` as r(x), x = (t - t_k) / h: the cubic with
/// r = q' and r' = h q'' at both ends.
fn rate_hermite(tr: &Trajectory, k: usize, d: usize) -> Poly {
    let h = tr.time_s[k + 1] - tr.time_s[k];
    let (v0, v1) = (tr.qd[k][d], tr.qd[k + 1][d]);
    let (a0, a1) = (tr.qdd[k][d] * h, tr.qdd[k + 1][d] * h);
    Poly {
        c: [
            v0,
            a0,
            3.0 * (v1 - v0) - 2.0 * a0 - a1,
            2.0 * (v0 - v1) + a0 + a1,
            0.0,
            0.0,
        ],
    }
}

/// Coordinate `d` over step `k` as q_k + p(x), x = (t - t_k) / h in [0, 1]: the quintic with
/// p(0) = 0, p(1) = q_{k+1} - q_k, p' = h q', p'' = h^2 q'' at both ends.
fn hermite(tr: &Trajectory, k: usize, d: usize) -> Poly {
    let h = tr.time_s[k + 1] - tr.time_s[k];
    let (v0, a0) = (tr.qd[k][d] * h, tr.qdd[k][d] * h * h);
    let (v1, a1) = (tr.qd[k + 1][d] * h, tr.qdd[k + 1][d] * h * h);
    let (c1, c2) = (v0, 0.5 * a0);
    // The rest the cubic, quartic and quintic terms must make up at x = 1.
    let p = tr.q[k + 1][d] - tr.q[k][d] - c1 - c2;
    let v = v1 - c1 - 2.0 * c2;
    let a = a1 - 2.0 * c2;
    Poly {
        c: [
            0.0,
            c1,
            c2,
            10.0 * p - 4.0 * v + 0.5 * a,
            -15.0 * p + 7.0 * v - a,
            6.0 * p - 3.0 * v + 0.5 * a,
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two samples of q = sin t: the interpolant matches pose, rate and acceleration at both
    /// ends, and its bounds contain a dense sampling of its own derivatives.
    #[test]
    fn hermite_matches_both_ends_and_its_bounds_hold() {
        let ts = [0.3, 0.55];
        let tr = Trajectory {
            time_s: ts.to_vec(),
            q: ts.iter().map(|t| [t.sin(); 6]).collect(),
            qd: ts.iter().map(|t| [t.cos(); 6]).collect(),
            qdd: ts.iter().map(|t| [-t.sin(); 6]).collect(),
            ..Trajectory::default()
        };
        let ip = tr.interpolant().unwrap();
        for (j, &t) in ts.iter().enumerate() {
            let [q, qd, qdd] = ip.state(0, t);
            assert!((q[0] - tr.q[j][0]).abs() < 1e-14);
            assert!((qd[0] - tr.qd[j][0]).abs() < 1e-12);
            assert!((qdd[0] - tr.qdd[j][0]).abs() < 1e-10);
        }
        let b = ip.bounds(0, 0.35, 0.5);
        for i in 0..=100 {
            let t = 0.35 + 0.15 * i as f64 / 100.0;
            let [_, qd, qdd] = ip.state(0, t);
            assert!(qd[2].abs() <= b.rate[2] && qdd[2].abs() <= b.acceleration[2]);
        }
        // Close to sin: its jerk -cos t stays near 1.
        assert!(b.jerk[0] > 0.8 && b.jerk[0] < 1.1, "{}", b.jerk[0]);
    }

    /// Rows of uneven steps with rates and accelerations of `scale`, some with a constant
    /// acceleration (the jerk's terms cancel) and one coordinate at rest.
    fn rows(seed: u64, n: usize, scale: f64) -> Trajectory {
        let mut next = crate::test_support::noise(seed, 0.5);
        let mut t = 0.0;
        let mut tr = Trajectory::default();
        for k in 0..n {
            tr.time_s.push(t);
            t += 0.01 * (1.0 + 0.5 * next());
            let qd: Coords = std::array::from_fn(|d| scale * next() * (d > 0) as u8 as f64);
            let qdd: Coords = std::array::from_fn(|d| scale * 50.0 * next() * (d > 0) as u8 as f64);
            tr.q.push([0.0; 6]);
            tr.qd.push(qd);
            tr.qdd.push(if k % 3 == 0 { [scale; 6] } else { qdd });
        }
        tr
    }

    proptest::proptest! {
        /// The bounds over a block are at least each step's own, coordinate by coordinate,
        /// for the rate Hermite (its own hull) and the quintic (the steps' maximum); they
        /// contain a dense sampling of the rates and accelerations.
        #[test]
        fn block_bounds_hold_each_steps(seed in 0u64..1000, scale in 1e-6f64..10.0) {
            let mut tr = rows(seed, 40, scale);
            for source in [Some(DerivativeSource::Differenced), None] {
                tr.derivatives = source;
                let ip = tr.interpolant().unwrap();
                let (k0, k1) = (3, 37);
                let block = ip.block_bounds(k0, k1);
                for k in k0..k1 {
                    let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
                    let own = ip.bounds(k, ta, tb);
                    for d in 0..6 {
                        proptest::prop_assert!(own.rate[d] <= block.rate[d], "{k} {d}");
                        proptest::prop_assert!(own.acceleration[d] <= block.acceleration[d]);
                        proptest::prop_assert!(own.jerk[d] <= block.jerk[d], "{k} {d}");
                    }
                    for j in 0..=16 {
                        let [_, qd, qdd] = ip.state(k, ta + (tb - ta) * j as f64 / 16.0);
                        for d in 0..6 {
                            proptest::prop_assert!(qd[d].abs() <= block.rate[d]);
                            proptest::prop_assert!(qdd[d].abs() <= block.acceleration[d]);
                        }
                    }
                }
            }
        }
    }

    /// A rate that is not a number bounds nothing: the block's bound is infinite.
    #[test]
    fn a_nan_rate_gives_an_infinite_block_bound() {
        let mut tr = rows(1, 10, 1.0);
        tr.derivatives = Some(DerivativeSource::Differenced);
        tr.qd[4][2] = f64::NAN;
        let b = tr.interpolant().unwrap().block_bounds(0, 9);
        assert!(b.rate[2].is_infinite() && b.acceleration[2].is_infinite());
        assert!(b.jerk[2].is_infinite() && b.rate[1].is_finite());
    }
}
