//! New trajectories from old, for the advice: amplitude scaled about the neutral pose, time
//! stretched, eased in with a soft start, scaled over a window, or cut to a window. Each
//! keeps q, q', q'' consistent.

use super::Trajectory;
use crate::ground::pose::Coords;

impl Trajectory {
    /// Offsets from `neutral` scaled by `s`: q = n + s (q0 - n), q' = s q0', q'' = s q0''.
    pub fn scaled(&self, neutral: &Coords, s: f64) -> Trajectory {
        let mut out = Trajectory::default();
        self.scaled_into(neutral, s, &mut out);
        out
    }

    /// `scaled` into `out`, reusing its buffers (the advice's bisections allocate once).
    pub(crate) fn scaled_into(&self, neutral: &Coords, s: f64, out: &mut Trajectory) {
        out.clone_metadata(self);
        out.time_s.extend_from_slice(&self.time_s);
        out.q.extend(
            self.q
                .iter()
                .map(|q| std::array::from_fn(|k| neutral[k] + s * (q[k] - neutral[k]))),
        );
        out.qd.extend(self.qd.iter().map(|v| v.map(|x| s * x)));
        out.qdd.extend(self.qdd.iter().map(|v| v.map(|x| s * x)));
    }

    /// The same path `k` times slower: t = t0 + k (t_0 - t0), q' = q0' / k, q'' = q0'' / k^2.
    #[cfg(test)]
    pub(crate) fn stretched(&self, k: f64) -> Trajectory {
        let mut out = Trajectory::default();
        self.stretched_into(k, &mut out);
        out
    }

    /// `stretched` into `out`, reusing its buffers.
    pub(crate) fn stretched_into(&self, k: f64, out: &mut Trajectory) {
        let t0 = self.time_s.first().copied().unwrap_or(0.0);
        out.clone_metadata(self);
        out.time_s
            .extend(self.time_s.iter().map(|t| t0 + k * (t - t0)));
        out.q.extend_from_slice(&self.q);
        out.qd.extend(self.qd.iter().map(|v| v.map(|x| x / k)));
        out.qdd
            .extend(self.qdd.iter().map(|v| v.map(|x| x / (k * k))));
    }

    /// Empty samples (capacity kept) and this one's description: derivative source,
    /// estimate, warnings and axes.
    fn clone_metadata(&mut self, from: &Trajectory) {
        self.time_s.clear();
        self.q.clear();
        self.qd.clear();
        self.qdd.clear();
        self.derivatives = from.derivatives;
        self.estimate.clone_from(&from.estimate);
        self.warnings.clone_from(&from.warnings);
        self.axes = from.axes;
        self.continues_motion = from.continues_motion;
        self.content_hz = from.content_hz;
        // A changed copy is no longer the analytic motion: its samples stand alone.
        self.analytic = None;
    }

    /// Offsets from `neutral` eased in over `length_s` by the quintic ramp (`quintic`): C2,
    /// so it starts at rest.
    pub(crate) fn soft_started(&self, neutral: &Coords, length_s: f64) -> Trajectory {
        let t0 = self.time_s.first().copied().unwrap_or(0.0);
        let mut out = Trajectory::default();
        self.profiled_into(
            neutral,
            |t| quintic(((t - t0) / length_s).clamp(0.0, 1.0), length_s),
            &mut out,
        );
        out
    }

    /// Offsets from `neutral` scaled by every window of `scales` (their product where they
    /// overlap), into `out`.
    pub(crate) fn scaled_locally_into(
        &self,
        neutral: &Coords,
        scales: &[LocalScale],
        out: &mut Trajectory,
    ) {
        self.profiled_into(
            neutral,
            |t| {
                scales
                    .iter()
                    .fold((1.0, 0.0, 0.0), |acc, w| product(acc, w.profile(t)))
            },
            out,
        );
    }

    /// Offsets from `neutral` times a profile r(t) with its derivatives (r, r', r''):
    /// o = r o0, o' = r' o0 + r o0', o'' = r'' o0 + 2 r' o0' + r o0''.
    fn profiled_into(
        &self,
        neutral: &Coords,
        profile: impl Fn(f64) -> (f64, f64, f64),
        out: &mut Trajectory,
    ) {
        out.clone_metadata(self);
        out.time_s.extend_from_slice(&self.time_s);
        for i in 0..self.len() {
            let (r, r1, r2) = profile(self.time_s[i]);
            let (q, v, a) = (&self.q[i], &self.qd[i], &self.qdd[i]);
            if (r, r1, r2) == (1.0, 0.0, 0.0) {
                // Untouched to the bit, not n + (q - n).
                out.q.push(*q);
                out.qd.push(*v);
                out.qdd.push(*a);
                continue;
            }
            let o = |k: usize| q[k] - neutral[k];
            out.q.push(std::array::from_fn(|k| neutral[k] + r * o(k)));
            out.qd.push(std::array::from_fn(|k| r1 * o(k) + r * v[k]));
            out.qdd.push(std::array::from_fn(|k| {
                r2 * o(k) + 2.0 * r1 * v[k] + r * a[k]
            }));
        }
    }

    /// The samples at times in [`from_s`, `to_s`], a motion in progress at the first.
    pub(crate) fn window_into(&self, from_s: f64, to_s: f64, out: &mut Trajectory) {
        let lo = self.time_s.partition_point(|&t| t < from_s);
        let hi = self.time_s.partition_point(|&t| t <= to_s).max(lo);
        out.clone_metadata(self);
        out.continues_motion = true;
        out.time_s.extend_from_slice(&self.time_s[lo..hi]);
        out.q.extend_from_slice(&self.q[lo..hi]);
        out.qd.extend_from_slice(&self.qd[lo..hi]);
        out.qdd.extend_from_slice(&self.qdd[lo..hi]);
    }
}

/// An amplitude scale over a window: s(t) = 1 - (1 - scale) w(t), with w rising by the
/// quintic ramp from 0 at `start_s - ramp_s` to 1 at `start_s`, 1 until `end_s`, and
/// falling back to 0 at `end_s + ramp_s` (C2: no velocity or acceleration step).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, utoipa::ToSchema)]
pub struct LocalScale {
    /// Where the full scale begins and ends (s).
    pub start_s: f64,
    pub end_s: f64,
    /// The blend on either side (s).
    pub ramp_s: f64,
    /// The scale of the offsets from neutral between `start_s` and `end_s`.
    pub scale: f64,
}

impl LocalScale {
    /// s(t), s'(t), s''(t).
    fn profile(&self, t: f64) -> (f64, f64, f64) {
        let (w, w1, w2) = if t < self.start_s {
            quintic(1.0 - (self.start_s - t) / self.ramp_s, self.ramp_s)
        } else if t > self.end_s {
            let (w, w1, w2) = quintic(1.0 - (t - self.end_s) / self.ramp_s, self.ramp_s);
            (w, -w1, w2)
        } else {
            (1.0, 0.0, 0.0)
        };
        let d = 1.0 - self.scale;
        (1.0 - d * w, -d * w1, -d * w2)
    }
}

/// The quintic ramp r(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 over a length `len` (s), with
/// its time derivatives; 0 below tau = 0, 1 above tau = 1.
fn quintic(tau: f64, len: f64) -> (f64, f64, f64) {
    if tau <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if tau >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let r = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let r1 = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / len;
    let r2 = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (len * len);
    (r, r1, r2)
}

/// (a b, (a b)', (a b)'') from (a, a', a'') and (b, b', b'').
fn product(a: (f64, f64, f64), b: (f64, f64, f64)) -> (f64, f64, f64) {
    (
        a.0 * b.0,
        a.1 * b.0 + a.0 * b.1,
        a.2 * b.0 + 2.0 * a.1 * b.1 + a.0 * b.2,
    )
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::DerivativeSource;

    /// q = n + sin t on every DOF, sampled at 1 kHz over 2 s.
    fn sine(neutral: &Coords) -> Trajectory {
        let time_s: Vec<f64> = (0..2001).map(|i| i as f64 * 1e-3).collect();
        Trajectory {
            q: time_s
                .iter()
                .map(|t| neutral.map(|n| n + t.sin()))
                .collect(),
            qd: time_s.iter().map(|t| [t.cos(); 6]).collect(),
            qdd: time_s.iter().map(|t| [-t.sin(); 6]).collect(),
            time_s,
            derivatives: Some(DerivativeSource::Analytic),
            ..Trajectory::default()
        }
    }

    /// Central differences of q and q' match the transformed q' and q'' (except at `kink`,
    /// where the soft start's jerk steps).
    fn consistent(t: &Trajectory, kink: f64) {
        consistent_within(t, kink, 1e-5, 1e-4);
    }

    /// `consistent` to `tol_v` on q' and `tol_a` on q''.
    fn consistent_within(t: &Trajectory, kink: f64, tol_v: f64, tol_a: f64) {
        for i in 1..t.len() - 1 {
            if (t.time_s[i] - kink).abs() < 1.5e-3 {
                continue;
            }
            let h = t.time_s[i + 1] - t.time_s[i - 1];
            for k in 0..6 {
                let dq = (t.q[i + 1][k] - t.q[i - 1][k]) / h;
                let dv = (t.qd[i + 1][k] - t.qd[i - 1][k]) / h;
                assert!(
                    (dq - t.qd[i][k]).abs() < tol_v,
                    "q' at {i}: {dq} vs {}",
                    t.qd[i][k]
                );
                assert!(
                    (dv - t.qdd[i][k]).abs() < tol_a,
                    "q'' at {i}: {dv} vs {}",
                    t.qdd[i][k]
                );
            }
        }
    }

    #[test]
    fn transforms_keep_derivatives_consistent() {
        let n = [0.0, 0.0, 2.0, 0.0, 0.0, 0.0];
        let t = sine(&n);
        consistent(&t.scaled(&n, 0.3), -1.0);
        consistent(&t.stretched(2.5), -1.0);
        let s = t.soft_started(&n, 1.5);
        consistent(&s, 1.5);
        // Two overlapping windows: the product of their profiles is C2 too, so the
        // differences match everywhere but at the quintic's jerk steps (to their truncation
        // error h^2 q'''/6 on the short ramps; a wrong product-rule term would be off by
        // more than 1).
        let windows = [
            LocalScale {
                start_s: 0.6,
                end_s: 0.8,
                ramp_s: 0.3,
                scale: 0.4,
            },
            LocalScale {
                start_s: 1.2,
                end_s: 1.3,
                ramp_s: 0.5,
                scale: 0.0,
            },
        ];
        let mut w = Trajectory::default();
        t.scaled_locally_into(&n, &windows, &mut w);
        for kink in [0.3, 0.6, 0.8, 1.1, 0.7, 1.2, 1.3, 1.8] {
            let mut cut = Trajectory::default();
            // Each window's ramp ends are where the jerk steps; check between them.
            w.window_into(kink + 0.002, kink + 0.098, &mut cut);
            consistent_within(&cut, -1.0, 1e-3, 1e-2);
        }
        assert_eq!(w.q[200], t.q[200], "untouched before the first ramp");
        let mid = 700;
        for k in 0..6 {
            let o = t.q[mid][k] - n[k];
            assert!((w.q[mid][k] - n[k] - 0.4 * o).abs() < 1e-12);
        }
        assert_eq!(w.q[1250], n, "scale 0: at neutral");
        // Starts at rest at neutral, and is untouched after the ramp.
        assert_eq!(s.q[0], n);
        assert!(s.qd[0].iter().all(|v| v.abs() < 1e-12));
        assert_eq!(s.q[1800], t.q[1800]);
    }
}
