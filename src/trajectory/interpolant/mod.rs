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
}
