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

mod sliding;

use std::ops::Range;
use std::sync::{Mutex, PoisonError};

use nalgebra::{SMatrix, SVector};

use self::sliding::{Output, Sliding};
use crate::ground::budget::Budget;
use crate::ground::error::{Error, Result};
use crate::ground::pose::Coords;
use crate::ground::workers::{self, Workers};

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
/// Samples in one piece of work. Pieces start at fixed multiples of it and each sample's
/// estimate depends on the data alone (the sliding fits' anchors are fixed on the grid),
/// so the answer is the same, bit for bit, on any number of workers.
const PIECE: usize = 8192;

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
    /// The window's basis, kept while consecutive samples share the window (at the ends,
    /// where it is shifted inwards).
    basis: Basis,
}

/// phi(tau) = [1, tau, tau^2, tau^3, tau^4].
fn monomials(x: f64) -> SVector<f64, TERMS> {
    SVector::from_fn(|r, _| x.powi(r as i32))
}

/// One window's monomials phi(tau_k) at its samples and the factored Gram matrix
/// G = Phi^T Phi, tau = (t - mid) / half. Keyed by the window's samples alone: its
/// `Weights` serve one grid (a `Levels`' own).
#[derive(Debug, Clone, Default)]
struct Basis {
    window: Option<(usize, usize)>,
    mid: f64,
    half: f64,
    phis: Vec<SVector<f64, TERMS>>,
    /// None when G cannot be factored (times too close for their magnitude).
    chol: Option<nalgebra::Cholesky<f64, nalgebra::Const<TERMS>>>,
}

impl Basis {
    fn build(&mut self, t: &[f64], start: usize, len: usize) {
        let times = &t[start..start + len];
        let (a, b) = (times[0], times[len - 1]);
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        self.phis.clear();
        self.phis
            .extend(times.iter().map(|&tk| monomials((tk - mid) / half)));
        let mut g = SMatrix::<f64, TERMS, TERMS>::zeros();
        for p in &self.phis {
            g += p * p.transpose();
        }
        (self.window, self.mid, self.half) = (Some((start, len)), mid, half);
        self.chol = g.cholesky();
    }
}

impl Weights {
    /// The weights of p'(t_c) and p''(t_c) for the least-squares quartic through the samples
    /// `t[start..start + len]`. With tau = (t - mid) / half and p = sum_a c_a tau^a,
    /// c = G^-1 Phi^T x (G = Phi^T Phi), so p^(d)(t_c) = v_d^T G^-1 Phi^T x / half^d with
    /// v_d the d-th tau-derivative of phi(tau) at tau_c: the weights are Phi G^-1 v_d /
    /// half^d and their 2-norm is sqrt(v_d^T G^-1 v_d) / half^d.
    fn fit(&mut self, t: &[f64], start: usize, len: usize, tc: f64) -> bool {
        if self.basis.window != Some((start, len)) {
            self.basis.build(t, start, len);
        }
        let basis = &self.basis;
        let Some(chol) = &basis.chol else {
            return false;
        };
        let (mid, half, phis) = (basis.mid, basis.half, &basis.phis);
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
        let z0 = chol.solve(&monomials(x));
        self.value.clear();
        self.value.extend(phis.iter().map(|p| z0.dot(p)));
        self.leverage = monomials(x).dot(&z0);
        for (d, v) in [v1, v2].iter().enumerate() {
            let z = chol.solve(v);
            let scale = half.powi(d as i32 + 1).recip();
            let w = &mut self.d[d];
            w.clear();
            w.extend(phis.iter().map(|p| z.dot(p) * scale));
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
        let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
        for ((w1, w2), c) in self.d[0].iter().zip(&self.d[1]).zip(s) {
            for k in 0..6 {
                a[k] += w1 * c[k];
                b[k] += w2 * c[k];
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

/// One level's estimate at a sample: (x', x'') of the six channels, the 1- and 2-norms of
/// the weights of each, and the width of the window (s).
#[derive(Debug, Clone, Copy)]
struct Estimate {
    d: [Coords; 2],
    l1: [f64; 2],
    l2: [f64; 2],
    width_s: f64,
}

/// The estimators of every level: on an even grid the interior by sliding moments, O(1) a
/// sample; the ends, and every sample of an uneven grid, by a fit of their own window.
struct Levels<'a> {
    t: &'a [f64],
    half_s: [f64; LEVELS],
    interior: [Option<Sliding>; LEVELS],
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
        let interior = std::array::from_fn(|j| {
            let m = ((half_s[j] / step).round() as usize).max(MIN_SIDE);
            (even && 2 * m < n).then(|| Sliding::new(m, step)).flatten()
        });
        Self {
            t,
            half_s,
            interior,
            scratch: Default::default(),
        }
    }

    /// Level `j`'s sliding fit when it covers sample `i`, moved there.
    fn sliding(&mut self, x: &[Coords], i: usize, j: usize) -> Option<&Sliding> {
        let n = self.t.len();
        let s = self.interior[j].as_mut().filter(|s| s.covers(i, n))?;
        s.seek(x, i);
        Some(s)
    }

    /// Level `j`'s own fit of sample `i`'s window; None when its samples cannot be fitted
    /// (times too close for their magnitude).
    fn fitted(&mut self, i: usize, j: usize) -> Option<&Weights> {
        let (start, len) = window(self.t, i, self.half_s[j]);
        let w = &mut self.scratch[j];
        w.fit(self.t, start, len, self.t[i]).then_some(w)
    }

    /// Level `j`'s estimate at sample `i`; None when it cannot be fitted.
    fn estimate(&mut self, x: &[Coords], i: usize, j: usize) -> Option<Estimate> {
        let t = self.t;
        if let Some(s) = self.sliding(x, i, j) {
            let (first, second) = (Output::First as usize, Output::Second as usize);
            return Some(Estimate {
                d: s.derivatives(),
                l1: [s.l1[first], s.l1[second]],
                l2: [s.l2[first], s.l2[second]],
                width_s: t[i + s.m] - t[i - s.m],
            });
        }
        let w = self.fitted(i, j)?;
        let (a, b) = w.apply(x);
        Some(Estimate {
            d: [a, b],
            l1: w.l1,
            l2: w.l2,
            width_s: t[w.start + w.d[0].len() - 1] - t[w.start],
        })
    }

    /// The narrowest fit's residuals at sample `i`, scaled to the deviation of the noise.
    fn residual(&mut self, x: &[Coords], i: usize) -> Option<Coords> {
        if let Some(s) = self.sliding(x, i, 0) {
            let fit = s.get(Output::Value);
            let scale = (1.0 - s.leverage).max(1e-6).sqrt().recip();
            return Some(std::array::from_fn(|k| (x[i][k] - fit[k]) * scale));
        }
        Some(self.fitted(i, 0)?.residual(x, i))
    }
}

/// The deviation of the white noise in each channel: what the narrowest fit (cutoff
/// `bandwidth_hz`) leaves unexplained, r_i = x_i - p(t_i), each scaled by 1/sqrt(1 - h_ii)
/// (h_ii the fit's leverage at the sample), robustly as 1.4826 times the median |r| (a
/// normal's MAD). Motion within the bandwidth does not count; what lies above it does, as
/// it should: the estimates do not follow it either.
pub(crate) fn noise(
    t: &[f64],
    x: &[Coords],
    bandwidth_hz: f64,
    budget: &Budget,
    workers: &Workers,
) -> Result<[f64; 6]> {
    let pieces: Vec<Range<usize>> = (0..t.len())
        .step_by(PIECE)
        .map(|s| s..(s + PIECE).min(t.len()))
        .collect();
    let parts = workers::map(
        &pieces,
        workers,
        budget,
        || Levels::new(t, bandwidth_hz),
        |levels, range| Ok(residuals(levels, x, range.clone())),
    )?;
    let mut r: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(t.len()));
    for part in parts {
        for k in 0..6 {
            r[k].extend_from_slice(&part[k]);
        }
    }
    Ok(std::array::from_fn(|k| 1.4826 * median(&mut r[k])))
}

/// |residual| of each channel at the samples of `range` (those that can be fitted).
fn residuals(levels: &mut Levels, x: &[Coords], range: Range<usize>) -> [Vec<f64>; 6] {
    let mut r: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(range.len()));
    for i in range {
        let Some(res) = levels.residual(x, i) else {
            continue;
        };
        for k in 0..6 {
            r[k].push(res[k].abs());
        }
    }
    r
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

/// What a piece of samples leaves for the floors: each channel's bounds of both
/// derivatives and the sum of its chosen windows' widths.
#[derive(Debug, Default)]
struct PieceFloor {
    bounds: [[Runs; 2]; 6],
    window_sum: [f64; 6],
}

/// x' and x'' of six channels sampled at `t` (strictly increasing, at least 3 samples), by
/// adaptive local quartic fits with cutoff `bandwidth_hz`; `errors` bounds each channel's
/// sample error. The windows are chosen for x'' (and independently for x'). Pieces of
/// `PIECE` samples go to the workers free; the answer is the same on any number of them.
pub(crate) fn differentiate(
    t: &[f64],
    x: &[Coords],
    errors: &[SampleError; 6],
    bandwidth_hz: f64,
    out: (&mut Vec<Coords>, &mut Vec<Coords>),
    budget: &Budget,
    workers: &Workers,
) -> Result<[ChannelFloor; 6]> {
    let n = t.len();
    let (d1, d2) = out;
    d1.clear();
    d2.clear();
    d1.resize(n, [0.0; 6]);
    d2.resize(n, [0.0; 6]);
    let pieces: Vec<_> = d1
        .chunks_mut(PIECE)
        .zip(d2.chunks_mut(PIECE))
        .enumerate()
        .map(|(p, (a, b))| Mutex::new((p * PIECE, a, b)))
        .collect();
    let floors = workers::map(
        &pieces,
        workers,
        budget,
        || Levels::new(t, bandwidth_hz),
        |levels, piece| {
            let mut piece = piece.lock().unwrap_or_else(PoisonError::into_inner);
            let (start, a, b) = &mut *piece;
            differentiate_piece(levels, x, errors, *start, (a, b), budget)
        },
    )?;
    let mut all = PieceFloor::default();
    for piece in floors {
        for k in 0..6 {
            for d in 0..2 {
                all.bounds[k][d].append(&piece.bounds[k][d]);
            }
            all.window_sum[k] += piece.window_sum[k];
        }
    }
    Ok(std::array::from_fn(|k| ChannelFloor {
        median: std::array::from_fn(|d| all.bounds[k][d].median()),
        max: std::array::from_fn(|d| all.bounds[k][d].max()),
        mean_window_s: all.window_sum[k] / n as f64,
    }))
}

/// `differentiate` of the samples from `start` on, as many as `out` holds.
fn differentiate_piece(
    levels: &mut Levels,
    x: &[Coords],
    errors: &[SampleError; 6],
    start: usize,
    out: (&mut [Coords], &mut [Coords]),
    budget: &Budget,
) -> Result<PieceFloor> {
    let (d1, d2) = out;
    let mut floor = PieceFloor::default();
    let mut est = [[[(0.0, 0.0); LEVELS]; 2]; 6];
    let mut width = [0.0; LEVELS];
    for (s, (v1, v2)) in d1.iter_mut().zip(d2.iter_mut()).enumerate() {
        let i = start + s;
        if s % POLL_EVERY == 0 {
            budget.check()?;
        }
        for j in 0..LEVELS {
            let e = levels.estimate(x, i, j).ok_or_else(|| {
                Error::invalid(
                    "",
                    format!(
                        "the samples around t = {} s cannot be fitted: their times are too \
                         close for their size",
                        levels.t[i]
                    ),
                )
            })?;
            width[j] = e.width_s;
            for d in 0..2 {
                let bound = |k: usize| errors[k].bound(e.l1[d], e.l2[d]);
                for (k, channel) in est.iter_mut().enumerate() {
                    channel[d][j] = (e.d[d][k], bound(k));
                }
            }
        }
        for k in 0..6 {
            let (v, ev, _) = ici(&est[k][0]);
            let (a, ea, j) = ici(&est[k][1]);
            v1[k] = v;
            v2[k] = a;
            floor.bounds[k][0].push(ev);
            floor.bounds[k][1].push(ea);
            floor.window_sum[k] += width[j];
        }
    }
    Ok(floor)
}

/// A sequence of values kept as runs of equal ones: the interior of an even grid gives one
/// bound per level, so 60 000 samples make a few dozen runs.
#[derive(Debug, Default)]
struct Runs {
    runs: Vec<(f64, usize)>,
}

impl Runs {
    fn push(&mut self, v: f64) {
        self.push_many(v, 1);
    }

    fn push_many(&mut self, v: f64, n: usize) {
        match self.runs.last_mut() {
            Some((last, count)) if *last == v => *count += n,
            _ => self.runs.push((v, n)),
        }
    }

    /// `other`'s values after these.
    fn append(&mut self, other: &Runs) {
        for &(v, n) in &other.runs {
            self.push_many(v, n);
        }
    }

    /// The value `median` would pick from the whole sequence (the one at index len / 2 in
    /// order; 0 when empty).
    fn median(&mut self) -> f64 {
        let len: usize = self.runs.iter().map(|r| r.1).sum();
        self.runs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut seen = 0;
        for &(v, count) in &self.runs {
            seen += count;
            if seen > len / 2 {
                return v;
            }
        }
        0.0
    }

    fn max(&self) -> f64 {
        self.runs.iter().map(|r| r.0).fold(0.0, f64::max)
    }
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

    fn noise(t: &[f64], x: &[Coords], b: f64) -> [f64; 6] {
        super::noise(t, x, b, &Budget::unlimited(), &Workers::default()).unwrap()
    }

    fn run(t: &[f64], x: &[Coords], e: SampleError, b: f64) -> (Vec<Coords>, Vec<Coords>) {
        let (mut d1, mut d2) = (Vec::new(), Vec::new());
        differentiate(
            t,
            x,
            &[e; 6],
            b,
            (&mut d1, &mut d2),
            &Budget::unlimited(),
            &Workers::default(),
        )
        .unwrap();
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
            let a = levels.estimate(&x, 10_000, 0).unwrap().d[1][0];
            let gain = a / (-w * w);
            assert!((lo..hi).contains(&gain), "gain {gain} at {f} Hz");
        }
    }

    /// A console export's shape: six channels at 1 kHz, rounded to 0.1 mm and 0.001 rad,
    /// one on a 6.2 m offset, with noise and a bump.
    fn console_like(n: usize) -> (Vec<f64>, Vec<Coords>) {
        let mut seed = 99u64;
        let mut noise = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let x = t
            .iter()
            .map(|&s| {
                let bump = (-((s - 7.0) / 0.05).powi(2)).exp();
                let q = [
                    0.3 * (0.4 * s).sin() + 0.02 * bump,
                    0.1 * (1.3 * s).cos() + 2e-4 * noise(),
                    6.2 + 0.2 * (0.7 * s).sin(),
                    0.05 * (2.1 * s).sin(),
                    0.1 * bump + 1e-3 * noise(),
                    0.2 * (0.2 * s).cos(),
                ];
                std::array::from_fn(|k| {
                    let step = if k < 3 { 1e-4 } else { 1e-3 };
                    (q[k] / step).round() * step
                })
            })
            .collect();
        (t, x)
    }

    /// On an even grid the sliding moments give the direct fit's value, rates and
    /// accelerations to 1e-11 of each channel's peak, with the same weight norms, at every
    /// interior sample of every level.
    #[test]
    fn sliding_moments_agree_with_the_direct_fit() {
        let (t, x) = console_like(16_001);
        let mut levels = Levels::new(&t, 20.0);
        for j in 0..LEVELS {
            let s = levels.interior[j].clone().unwrap();
            let mut direct = Vec::new();
            let mut slid = Vec::new();
            for i in (s.m..t.len() - s.m).step_by(3) {
                // The interior's window: m rounded from the half-width, where the time
                // window's end may fall a sample short.
                let mut w = Weights::default();
                assert!(w.fit(&t, i - s.m, 2 * s.m + 1, t[i]));
                let (l1, l2, lev) = (w.l1, w.l2, w.leverage);
                // The direct sums about the centre sample, as exact as they get: on the
                // raw samples they would lose the 6.2 m offset's digits.
                let window = &x[w.start..w.start + w.value.len()];
                let about = |weights: &[f64], k: usize| -> f64 {
                    weights
                        .iter()
                        .zip(window)
                        .map(|(c, q)| c * (q[k] - x[i][k]))
                        .sum()
                };
                let scale = (1.0 - lev).max(1e-6).sqrt().recip();
                let [a, b, value] = [&w.d[0], &w.d[1], &w.value]
                    .map(|weights| std::array::from_fn(|k| about(weights, k)));
                let value: Coords = std::array::from_fn(|k| -value[k] * scale);
                direct.push([a, b, value]);
                let e = levels.estimate(&x, i, j).unwrap();
                assert!((e.l1[1] - l1[1]).abs() < 1e-9 * l1[1], "{:?} {l1:?}", e.l1);
                assert!((e.l2[0] - l2[0]).abs() < 1e-9 * l2[0], "{:?} {l2:?}", e.l2);
                assert!((s.leverage - lev).abs() < 1e-9, "{} {lev}", s.leverage);
                slid.push([e.d[0], e.d[1], levels.residual(&x, i).unwrap()]);
            }
            // The residual is the narrowest level's alone.
            for o in 0..if j == 0 { 3 } else { 2 } {
                for k in 0..6 {
                    let peak = direct.iter().map(|d| d[o][k].abs()).fold(0.0, f64::max);
                    for (d, e) in direct.iter().zip(&slid) {
                        let diff = (d[o][k] - e[o][k]).abs();
                        assert!(
                            diff <= 1e-9 * peak,
                            "level {j} output {o} channel {k}: {diff} of {peak}"
                        );
                    }
                }
            }
        }
    }

    /// The estimate at a sample is the same, bit for bit, whether the moments slid there
    /// from the sample before or were summed afresh for it, and whether an end's window
    /// basis was kept from the sample before or built for it: where a caller starts does
    /// not change the answer.
    #[test]
    fn sliding_estimates_do_not_depend_on_where_they_start() {
        let (t, x) = console_like(3001);
        for j in 0..LEVELS {
            let mut sequential = Levels::new(&t, 20.0);
            let m = sequential.interior[j].as_ref().unwrap().m;
            let all: Vec<Estimate> = (0..t.len())
                .map(|i| sequential.estimate(&x, i, j).unwrap())
                .collect();
            // The anchors (m, then every 2m) and the samples either side of them, and the
            // ends' own fits (one window for each end's first m samples, its basis kept).
            let near = [m, 2 * m, 4 * m]
                .into_iter()
                .flat_map(|a| [a - 1, a, a + 1]);
            let n = t.len();
            let ends = [0, 1, m / 2, n - m, n - 2, n - 1];
            for i in near.chain(ends).chain([300, 1000, 1799, 2719]) {
                let e = Levels::new(&t, 20.0).estimate(&x, i, j).unwrap();
                assert_eq!(e.d, all[i].d, "level {j} sample {i}");
            }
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

    /// Two workers give the one-worker answer bit for bit: rates, accelerations, the
    /// floors and the noise, on an export of five pieces and a bit.
    #[test]
    fn two_workers_give_the_same_bits() {
        let (t, x) = console_like(5 * PIECE + 1234);
        let e = [SampleError {
            half_step: 0.5e-4,
            sigma: 1e-4,
        }; 6];
        let on = |n: usize| {
            let workers = Workers::fixed(n);
            let (mut d1, mut d2) = (Vec::new(), Vec::new());
            let budget = Budget::unlimited();
            let floors =
                differentiate(&t, &x, &e, 20.0, (&mut d1, &mut d2), &budget, &workers).unwrap();
            let sigma = super::noise(&t, &x, 20.0, &budget, &workers).unwrap();
            (d1, d2, floors, sigma)
        };
        let (one, two) = (on(1), on(2));
        assert!(one.0 == two.0 && one.1 == two.1, "derivatives differ");
        assert_eq!(one.2, two.2);
        assert_eq!(one.3, two.3);
    }

    /// Runs give the median and largest of the values they hold.
    #[test]
    fn runs_give_the_plain_median() {
        let values = [3.0, 3.0, 1.0, 1.0, 1.0, 7.0, 2.0, 2.0, 3.0, 0.5];
        for len in 0..=values.len() {
            let mut runs = Runs::default();
            values[..len].iter().for_each(|&v| runs.push(v));
            let mut plain = values[..len].to_vec();
            assert_eq!(runs.median(), median(&mut plain), "{len}");
            assert_eq!(runs.max(), plain.iter().copied().fold(0.0, f64::max));
        }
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
