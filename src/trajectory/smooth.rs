//! Derivatives of sampled data that respect its resolution: local polynomial least-squares
//! fits (Savitzky-Golay, on the actual, possibly uneven grid), the fit window chosen per
//! sample by the intersection-of-confidence-intervals rule.
//!
//! At sample i and window level j (half-width T_j = `CUTOFF_TIMES_HALF_WIDTH` / B_j, with
//! B_j = B / 2^j), the degree-4 polynomial p minimising sum_k (x_k - p(t_k))^2 over the
//! samples within T_j of t_i (the window shifted inwards at the ends) gives x'_i = p'(t_i)
//! and x''_i = p''(t_i) (Savitzky & Golay, Anal. Chem. 36, 1964). Both are linear in the
//! samples, x^(d)_i = sum_k w_k x_k, so an error e_k in the samples, at most half the
//! resolution plus white noise of deviation sigma, moves an estimate by at most
//!   E = (resolution / 2) sum |w_k| + 3 sigma sqrt(sum w_k^2).
//! The rule (Goldenshluger & Nemirovski 1997; Katkovnik, IEEE Trans. Signal Processing 47,
//! 1999): with intervals [a_j - E_j, a_j + E_j] from the narrowest window up, use the widest
//! window whose interval still meets every narrower one. Where the motion has content that
//! a wider window would flatten, the intervals part and the narrower window stays; where it
//! has none, the wider window's lower noise is taken. B itself is the narrowest window's
//! cutoff: content above it is attenuated (-3 dB at B).

use nalgebra::{SMatrix, SVector};

use crate::ground::budget::Budget;
use crate::ground::error::{Error, Result};
use crate::ground::pose::Coords;

/// Degree of the local polynomials: a quartic keeps 97 % of the acceleration at half the
/// cutoff, where a quadratic keeps 92 %.
const TERMS: usize = 5;
/// f_c T_j for the quartic fit's second derivative: its gain falls to 1/sqrt(2) at
/// f_c = 0.7046 / T_j (continuous limit; `cutoff_matches_the_bandwidth` checks it).
pub(crate) const CUTOFF_TIMES_HALF_WIDTH: f64 = 0.7046;
/// Windows tried at each sample: cutoffs B, B/2 and B/4.
pub(crate) const LEVELS: usize = 3;
/// Least samples on each side of a window's centre (a quartic needs five in all).
const MIN_SIDE: usize = 4;
/// Deviations of white noise inside a confidence interval.
const GAMMA: f64 = 3.0;
/// Samples between two polls of the budget.
const POLL_EVERY: usize = 4096;

/// The error a channel's samples may carry (SI): half its resolution, a bound, and the
/// deviation of white noise beyond it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct SampleError {
    pub half_step: f64,
    pub sigma: f64,
}

impl SampleError {
    /// The most this error moves an estimate whose weights have norms `l1` and `l2`.
    pub(crate) fn bound(&self, l1: f64, l2: f64) -> f64 {
        self.half_step * l1 + GAMMA * self.sigma * l2
    }
}

/// The half-width (s) of level `j`'s window for cutoff `bandwidth_hz`.
pub(crate) fn half_width_s(bandwidth_hz: f64, level: usize) -> f64 {
    CUTOFF_TIMES_HALF_WIDTH / bandwidth_hz * (1u32 << level) as f64
}

/// The estimator at one sample: weights on samples `start..start + d[0].len()` for the first
/// and second derivative, and their 1- and 2-norms.
#[derive(Debug, Clone, Default)]
struct Weights {
    start: usize,
    d: [Vec<f64>; 2],
    l1: [f64; 2],
    l2: [f64; 2],
    /// The fit's value p(t_c) as weights, and the weight it gives the sample at t_c itself
    /// (the leverage: the residual there has variance sigma^2 (1 - leverage)).
    value: Vec<f64>,
    leverage: f64,
    /// Centred on an even grid: the first-derivative weights are odd about the centre and
    /// the second's even, so `apply` folds the window in two.
    centred: bool,
}

impl Weights {
    /// The weights of p'(t_c) and p''(t_c) for the least-squares quartic through the samples
    /// `t[start..start + len]`. With tau = (t - mid) / half and p = sum_a c_a tau^a,
    /// c = G^-1 Phi^T x (G = Phi^T Phi), so p^(d)(t_c) = v_d^T G^-1 Phi^T x / half^d with
    /// v_d the d-th tau-derivative of phi(tau) at tau_c: the weights are Phi G^-1 v_d /
    /// half^d and their 2-norm is sqrt(v_d^T G^-1 v_d) / half^d.
    fn fit(&mut self, t: &[f64], start: usize, len: usize, tc: f64) -> bool {
        let times = &t[start..start + len];
        let (a, b) = (times[0], times[len - 1]);
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let phi = |x: f64| -> SVector<f64, TERMS> { SVector::from_fn(|r, _| x.powi(r as i32)) };
        let mut g = SMatrix::<f64, TERMS, TERMS>::zeros();
        for &tk in times {
            let p = phi((tk - mid) / half);
            g += p * p.transpose();
        }
        let Some(chol) = g.cholesky() else {
            return false;
        };
        let x = (tc - mid) / half;
        // d/dtau and d2/dtau2 of tau^r at x (0 where the power runs out, never 0 * inf).
        let v1 = SVector::<f64, TERMS>::from_fn(|r, _| match r {
            0 => 0.0,
            _ => r as f64 * x.powi(r as i32 - 1),
        });
        let v2 = SVector::<f64, TERMS>::from_fn(|r, _| match r {
            0 | 1 => 0.0,
            _ => (r * (r - 1)) as f64 * x.powi(r as i32 - 2),
        });
        self.start = start;
        let z0 = chol.solve(&phi(x));
        self.value.clear();
        self.value
            .extend(times.iter().map(|&tk| z0.dot(&phi((tk - mid) / half))));
        self.leverage = phi(x).dot(&z0);
        for (d, v) in [v1, v2].iter().enumerate() {
            let z = chol.solve(v);
            let scale = half.powi(d as i32 + 1).recip();
            let w = &mut self.d[d];
            w.clear();
            w.extend(
                times
                    .iter()
                    .map(|&tk| z.dot(&phi((tk - mid) / half)) * scale),
            );
            self.l1[d] = w.iter().map(|c| c.abs()).sum();
            self.l2[d] = v.dot(&z).max(0.0).sqrt() * scale;
        }
        true
    }

    /// The residuals x_i - p(t_i) of the six channels at the sample `i` the weights were
    /// made for, scaled to the deviation of the sample noise.
    fn residual(&self, x: &[Coords], i: usize) -> Coords {
        let s = &x[self.start..self.start + self.value.len()];
        let mut fit = [0.0; 6];
        for (w, c) in self.value.iter().zip(s) {
            for k in 0..6 {
                fit[k] += w * c[k];
            }
        }
        let scale = (1.0 - self.leverage).max(1e-6).sqrt().recip();
        std::array::from_fn(|k| (x[i][k] - fit[k]) * scale)
    }

    /// (x', x'') of all six channels at once: each weight is loaded once for the six
    /// coordinates of its sample, which lie side by side (and vectorise).
    #[inline]
    fn apply(&self, x: &[Coords]) -> (Coords, Coords) {
        let s = &x[self.start..self.start + self.d[0].len()];
        if self.centred {
            return self.apply_folded(s);
        }
        let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
        for ((w1, w2), c) in self.d[0].iter().zip(&self.d[1]).zip(s) {
            for k in 0..6 {
                a[k] += w1 * c[k];
                b[k] += w2 * c[k];
            }
        }
        (a, b)
    }

    /// `apply` for centred weights: x' = sum_j w1_j (x_{c+j} - x_{c-j}), x'' = w2_0 x_c +
    /// sum_j w2_j (x_{c+j} + x_{c-j}), j = 1..m: half the weights, the same sums.
    fn apply_folded(&self, s: &[Coords]) -> (Coords, Coords) {
        let m = s.len() / 2;
        let (w1, w2) = (&self.d[0][m + 1..], &self.d[1][m + 1..]);
        let (lo, hi) = (&s[..m], &s[m + 1..]);
        let (mut a, mut b) = ([0.0; 6], s[m].map(|v| v * self.d[1][m]));
        for (j, (p, q)) in hi.iter().zip(lo.iter().rev()).enumerate() {
            for k in 0..6 {
                a[k] += w1[j] * (p[k] - q[k]);
                b[k] += w2[j] * (p[k] + q[k]);
            }
        }
        (a, b)
    }
}

/// The samples level `half_s` uses at sample `i`: those within `half_s` of t_i, the window
/// shifted inwards at the ends and widened to `MIN_SIDE` samples a side.
fn window(t: &[f64], i: usize, half_s: f64) -> (usize, usize) {
    let n = t.len();
    let (first, last) = (t[0], t[n - 1]);
    let (mut lo_t, mut hi_t) = (t[i] - half_s, t[i] + half_s);
    if lo_t < first {
        (lo_t, hi_t) = (first, first + 2.0 * half_s);
    } else if hi_t > last {
        (lo_t, hi_t) = (last - 2.0 * half_s, last);
    }
    let mut lo = t.partition_point(|&x| x < lo_t);
    let mut hi = t.partition_point(|&x| x <= hi_t);
    let want = (2 * MIN_SIDE + 1).min(n);
    while hi - lo < want {
        if lo > 0 && (hi == n || i - lo <= hi - 1 - i) {
            lo -= 1;
        } else {
            hi += 1;
        }
    }
    (lo, hi - lo)
}

/// What the smoothing left, per channel (SI): the error bound of the estimates it used
/// (median and largest over the samples) for each derivative, and the mean window width.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct ChannelFloor {
    pub median: [f64; 2],
    pub max: [f64; 2],
    pub mean_window_s: f64,
}

/// The estimators of every level, with the interior one of an even grid computed once.
struct Levels<'a> {
    t: &'a [f64],
    half_s: [f64; LEVELS],
    /// On an even grid: the interior window's weights per level, and its half-width in samples.
    interior: Option<[(Weights, usize); LEVELS]>,
    scratch: [Weights; LEVELS],
}

impl<'a> Levels<'a> {
    fn new(t: &'a [f64], bandwidth_hz: f64) -> Self {
        let half_s = std::array::from_fn(|j| half_width_s(bandwidth_hz, j));
        let n = t.len();
        let step = (t[n - 1] - t[0]) / (n - 1) as f64;
        let even = t
            .windows(2)
            .all(|w| ((w[1] - w[0]) - step).abs() <= 1e-6 * step);
        let interior = even.then(|| {
            std::array::from_fn(|j| {
                let m = ((half_s[j] / step).round() as usize).max(MIN_SIDE);
                let mut w = Weights::default();
                if 2 * m < n {
                    let grid: Vec<f64> = (0..=2 * m).map(|k| k as f64 * step).collect();
                    w.fit(&grid, 0, 2 * m + 1, m as f64 * step);
                    w.centred = true;
                }
                (w, m)
            })
        });
        Self {
            t,
            half_s,
            interior,
            scratch: Default::default(),
        }
    }

    /// Level `j`'s estimator at sample `i`; None when its samples cannot be fitted (times
    /// too close for their magnitude).
    fn at(&mut self, i: usize, j: usize) -> Option<&Weights> {
        let n = self.t.len();
        if let Some(levels) = &mut self.interior {
            let (w, m) = &mut levels[j];
            if i >= *m && i + *m < n {
                w.start = i - *m;
                return Some(w);
            }
        }
        let (start, len) = window(self.t, i, self.half_s[j]);
        let w = &mut self.scratch[j];
        w.fit(self.t, start, len, self.t[i]).then_some(w)
    }
}

/// The deviation of the white noise in each channel: what the narrowest fit (cutoff
/// `bandwidth_hz`) leaves unexplained, r_i = x_i - p(t_i), each scaled by 1/sqrt(1 - h_ii)
/// (h_ii the fit's leverage at the sample), robustly as 1.4826 times the median |r| (a
/// normal's MAD). Motion within the bandwidth does not count; what lies above it does, as
/// it should: the estimates do not follow it either.
pub(crate) fn noise(t: &[f64], x: &[Coords], bandwidth_hz: f64) -> [f64; 6] {
    let n = t.len();
    let mut levels = Levels::new(t, bandwidth_hz);
    let mut r: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(n));
    for i in 0..n {
        let Some(w) = levels.at(i, 0) else { continue };
        let res = w.residual(x, i);
        for k in 0..6 {
            r[k].push(res[k].abs());
        }
    }
    std::array::from_fn(|k| 1.4826 * median(&mut r[k]))
}

/// The intersection-of-confidence-intervals rule over one channel's level estimates
/// (narrowest first): the estimate and bound of the widest level whose interval meets
/// every narrower one.
fn ici(est: &[(f64, f64); LEVELS]) -> (f64, f64, usize) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut chosen = (est[0].0, est[0].1, 0);
    for (j, &(a, e)) in est.iter().enumerate() {
        lo = lo.max(a - e);
        hi = hi.min(a + e);
        if lo > hi {
            break;
        }
        chosen = (a, e, j);
    }
    chosen
}

/// x' and x'' of six channels sampled at `t` (strictly increasing, at least 3 samples), by
/// adaptive local quartic fits with cutoff `bandwidth_hz`; `errors` bounds each channel's
/// sample error. The windows are chosen for x'' (and independently for x').
pub(crate) fn differentiate(
    t: &[f64],
    x: &[Coords],
    errors: &[SampleError; 6],
    bandwidth_hz: f64,
    out: (&mut Vec<Coords>, &mut Vec<Coords>),
    budget: &Budget,
) -> Result<[ChannelFloor; 6]> {
    let n = t.len();
    let (d1, d2) = out;
    d1.clear();
    d2.clear();
    d1.resize(n, [0.0; 6]);
    d2.resize(n, [0.0; 6]);
    let mut bounds: [[Vec<f64>; 2]; 6] = Default::default();
    let mut window_sum = [0.0; 6];
    let mut levels = Levels::new(t, bandwidth_hz);
    let mut est = [[[(0.0, 0.0); LEVELS]; 2]; 6];
    let mut width = [0.0; LEVELS];
    for i in 0..n {
        if i % POLL_EVERY == 0 {
            budget.check()?;
        }
        for j in 0..LEVELS {
            let w = levels.at(i, j).ok_or_else(|| {
                Error::invalid(
                    "",
                    format!(
                        "the samples around t = {} s cannot be fitted: their times are too \
                         close for their size",
                        t[i]
                    ),
                )
            })?;
            width[j] = t[w.start + w.d[0].len() - 1] - t[w.start];
            let (a1, a2) = w.apply(x);
            for k in 0..6 {
                est[k][0][j] = (a1[k], errors[k].bound(w.l1[0], w.l2[0]));
                est[k][1][j] = (a2[k], errors[k].bound(w.l1[1], w.l2[1]));
            }
        }
        for k in 0..6 {
            let (v, ev, _) = ici(&est[k][0]);
            let (a, ea, j) = ici(&est[k][1]);
            d1[i][k] = v;
            d2[i][k] = a;
            bounds[k][0].push(ev);
            bounds[k][1].push(ea);
            window_sum[k] += width[j];
        }
    }
    Ok(std::array::from_fn(|k| ChannelFloor {
        median: std::array::from_fn(|d| median(&mut bounds[k][d])),
        max: std::array::from_fn(|d| bounds[k][d].iter().copied().fold(0.0, f64::max)),
        mean_window_s: window_sum[k] / n as f64,
    }))
}

/// The median of `v` (reordered; 0 when empty).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampled(n: usize, h: f64, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<Coords>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
        let x = t.iter().map(|&s| [f(s), 0.0, 0.0, 0.0, 0.0, 0.0]).collect();
        (t, x)
    }

    fn run(t: &[f64], x: &[Coords], e: SampleError, b: f64) -> (Vec<Coords>, Vec<Coords>) {
        let (mut d1, mut d2) = (Vec::new(), Vec::new());
        differentiate(t, x, &[e; 6], b, (&mut d1, &mut d2), &Budget::unlimited()).unwrap();
        (d1, d2)
    }

    /// A quartic is fitted exactly, ends included, on an uneven grid.
    #[test]
    fn exact_for_quartics_on_an_uneven_grid() {
        let t: Vec<f64> = (0..300)
            .map(|i| i as f64 * 1e-3 + 3e-4 * ((i * 7919) % 13) as f64 / 13.0)
            .collect();
        let f = |s: f64| 2.0 - s + 3.0 * s * s - 4.0 * s.powi(3) + 5.0 * s.powi(4);
        let x: Vec<Coords> = t.iter().map(|&s| [f(s); 6]).collect();
        let (d1, d2) = run(&t, &x, SampleError::default(), 20.0);
        for (i, &s) in t.iter().enumerate() {
            let v = -1.0 + 6.0 * s - 12.0 * s * s + 20.0 * s.powi(3);
            let a = 6.0 - 24.0 * s + 60.0 * s * s;
            assert!((d1[i][0] - v).abs() < 1e-7, "{i}: {} vs {v}", d1[i][0]);
            assert!((d2[i][5] - a).abs() < 1e-5, "{i}: {} vs {a}", d2[i][5]);
        }
    }

    /// The narrowest window's second-derivative gain is 1/sqrt(2) at the bandwidth and
    /// above 97 % at half of it (a fine even grid, far from the ends).
    #[test]
    fn cutoff_matches_the_bandwidth() {
        let b = 10.0;
        for (f, lo, hi) in [(b, 0.69, 0.725), (b / 2.0, 0.97, 0.98)] {
            let w = 2.0 * std::f64::consts::PI * f;
            let (t, x) = sampled(20_001, 1e-4, |s| (w * (s - 1.0)).cos());
            let mut levels = Levels::new(&t, b);
            let wt = levels.at(10_000, 0).unwrap().clone();
            let a = wt.apply(&x).1[0];
            let gain = a / (-w * w);
            assert!((lo..hi).contains(&gain), "gain {gain} at {f} Hz");
        }
    }

    /// On an even grid the interior weights agree with the general fit.
    #[test]
    fn even_grid_shortcut_agrees_with_the_general_fit() {
        let (t, _) = sampled(1000, 1e-3, |s| s);
        let mut levels = Levels::new(&t, 20.0);
        assert!(levels.interior.is_some());
        let w = levels.at(500, 1).unwrap().clone();
        let (start, len) = window(&t, 500, half_width_s(20.0, 1));
        let mut general = Weights::default();
        assert!(general.fit(&t, start, len, t[500]));
        assert_eq!((w.start, w.d[0].len()), (start, len));
        for (a, b) in w.d[1].iter().zip(&general.d[1]) {
            assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }

    /// White noise is measured, motion within the bandwidth barely: a 12 Hz vibration sampled
    /// at 100 Hz (eight samples a period) leaves under 5 % of its amplitude (a fifth
    /// difference would leave 22 %), noise of deviation 1e-3 is found to 10 %.
    #[test]
    fn noise_is_what_the_narrow_fit_leaves() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt()
        };
        let w = 2.0 * std::f64::consts::PI * 12.0;
        let (t, mut x) = sampled(3000, 1e-2, |s| 0.001 * (w * s).sin());
        assert!(
            noise(&t, &x, 20.0)[0] < 0.05e-3,
            "{}",
            noise(&t, &x, 20.0)[0]
        );
        for q in x.iter_mut() {
            q[1] = 1e-3 * next();
        }
        let sigma = noise(&t, &x, 20.0)[1];
        assert!((sigma / 1e-3 - 1.0).abs() < 0.1, "{sigma}");
    }

    /// Folding the centred window gives the plain sums.
    #[test]
    fn folded_sums_equal_plain_ones() {
        let (t, x) = sampled(2000, 1e-3, |s| (7.0 * s).sin() + s * s);
        let mut levels = Levels::new(&t, 20.0);
        let w = levels.at(1000, 2).unwrap().clone();
        assert!(w.centred);
        let plain = Weights {
            centred: false,
            ..w.clone()
        };
        let (a, b) = (w.apply(&x), plain.apply(&x));
        assert!(
            (a.0[0] - b.0[0]).abs() < 1e-9 && (a.1[0] - b.1[0]).abs() < 1e-6,
            "{a:?} {b:?}"
        );
    }

    /// The 2-norm from v^T G^-1 v equals the weights' own.
    #[test]
    fn two_norm_from_the_gram_matrix() {
        let (t, _) = sampled(50, 1e-2, |s| s);
        let mut w = Weights::default();
        assert!(w.fit(&t, 3, 30, t[5]));
        for d in 0..2 {
            let direct = w.d[d].iter().map(|c| c * c).sum::<f64>().sqrt();
            assert!((direct - w.l2[d]).abs() < 1e-9 * direct);
        }
    }

    /// Rounded to 0.1 mm, a slow sinusoid keeps its acceleration to a few percent; the
    /// rule takes the widest window where nothing else moves.
    #[test]
    fn quantised_slow_motion_takes_the_wide_window() {
        let (t, x) = sampled(20_001, 1e-3, |s| ((0.3 * s.sin()) / 1e-4).round() * 1e-4);
        let e = SampleError {
            half_step: 0.5e-4,
            sigma: 0.0,
        };
        let (_, d2) = run(&t, &x, e, 20.0);
        let worst = (300..t.len() - 300)
            .map(|i| (d2[i][0] + 0.3 * t[i].sin()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.035, "worst error {worst} m/s^2");
    }

    /// A 5 Hz sinusoid keeps 97 % or more: the wide window would flatten it, the rule
    /// refuses it.
    #[test]
    fn fast_motion_keeps_its_acceleration() {
        let w = 2.0 * std::f64::consts::PI * 5.0;
        let (t, x) = sampled(4001, 1e-3, |s| {
            ((0.016 * (w * s).sin()) / 1e-4).round() * 1e-4
        });
        let e = SampleError {
            half_step: 0.5e-4,
            sigma: 0.0,
        };
        let (_, d2) = run(&t, &x, e, 20.0);
        let peak = d2[300..3700].iter().map(|q| q[0].abs()).fold(0.0, f64::max);
        let exact = 0.016 * w * w;
        assert!((peak / exact - 1.0).abs() < 0.04, "{peak} vs {exact}");
    }
}
