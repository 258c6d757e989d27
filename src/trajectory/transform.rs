//! New trajectories from old, for the advice: amplitude scaled about the neutral pose, time
//! stretched, or eased in with a soft start. Each keeps q, q', q'' consistent.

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

    /// Offsets from `neutral` eased in over `length_s` by the quintic r(tau) = 10 tau^3 -
    /// 15 tau^4 + 6 tau^5 (C2: starts at rest): o = r o0, o' = r' o0 + r o0',
    /// o'' = r'' o0 + 2 r' o0' + r o0''.
    pub(crate) fn soft_started(&self, neutral: &Coords, length_s: f64) -> Trajectory {
        let t0 = self.time_s.first().copied().unwrap_or(0.0);
        let mut out = self.clone();
        out.analytic = None;
        for i in 0..self.len() {
            let tau = ((self.time_s[i] - t0) / length_s).clamp(0.0, 1.0);
            if tau >= 1.0 {
                continue;
            }
            let r = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            let r1 = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / length_s;
            let r2 = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (length_s * length_s);
            for k in 0..6 {
                let o = self.q[i][k] - neutral[k];
                let (v, a) = (self.qd[i][k], self.qdd[i][k]);
                out.q[i][k] = neutral[k] + r * o;
                out.qd[i][k] = r1 * o + r * v;
                out.qdd[i][k] = r2 * o + 2.0 * r1 * v + r * a;
            }
        }
        out
    }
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
        for i in 1..t.len() - 1 {
            if (t.time_s[i] - kink).abs() < 1.5e-3 {
                continue;
            }
            let h = t.time_s[i + 1] - t.time_s[i - 1];
            for k in 0..6 {
                let dq = (t.q[i + 1][k] - t.q[i - 1][k]) / h;
                let dv = (t.qd[i + 1][k] - t.qd[i - 1][k]) / h;
                assert!(
                    (dq - t.qd[i][k]).abs() < 1e-5,
                    "q' at {i}: {dq} vs {}",
                    t.qd[i][k]
                );
                assert!(
                    (dv - t.qdd[i][k]).abs() < 1e-4,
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
        // Starts at rest at neutral, and is untouched after the ramp.
        assert_eq!(s.q[0], n);
        assert!(s.qd[0].iter().all(|v| v.abs() < 1e-12));
        assert_eq!(s.q[1800], t.q[1800]);
    }
}
