//! The centred quartic fit of an even grid's interior in O(1) a sample, whatever the
//! window's width. The fit is linear in the window's centred moments
//!   M_p(i) = sum_{j=-m..m} j^p y_{i+j},  y = x - r,  p = 0..4
//! (c = G^-1 (M_p / m^p), G the Gram matrix of tau^p at tau = j/m, so p(t_i) = c_0,
//! p'(t_i) = c_1 / (m h) and p''(t_i) = 2 c_2 / (m h)^2, as in `Weights::fit`). The window
//! slides over moments about a fixed anchor a,
//!   W_p = sum_l (l - a)^p y_l over the window's samples l,
//! one sample entering and one leaving at each step, and with s = i - a the binomial
//! theorem gives M_p(i) = sum_{q<=p} C(p, q) (-s)^(p-q) W_q: each output is a fixed
//! combination of W_0..W_4 per offset s, tabulated once. The moments are summed afresh at
//! every anchor, the first interior sample and each multiple of 2m on the whole grid, so
//! rounding does not accumulate past 2m steps and the estimate at a sample does not depend
//! on where a caller's range starts. The reference r is the anchor's sample: the sums then
//! scale with how far the motion moves within a window, not with its offset.

use nalgebra::SMatrix;

use super::{TERMS, monomials};
use crate::ground::pose::Coords;

/// C(p, q).
const BINOMIAL: [[f64; TERMS]; TERMS] = [
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 2.0, 1.0, 0.0, 0.0],
    [1.0, 3.0, 3.0, 1.0, 0.0],
    [1.0, 4.0, 6.0, 4.0, 1.0],
];

/// Anchors every this many half-widths: rounding then grows over at most that many steps,
/// and the sums at the anchors cost about one step a sample in all.
const ANCHOR_EVERY: usize = 2;

/// Which linear functional of the fit: its value, first or second derivative at the centre.
#[derive(Debug, Clone, Copy)]
pub(super) enum Output {
    Value = 0,
    First = 1,
    Second = 2,
}

/// One window width's sliding fit over the interior of an even grid.
#[derive(Debug, Clone)]
pub(super) struct Sliding {
    /// Half-width in samples, and the spacing of the anchors.
    pub m: usize,
    /// For each offset s from the anchor (0..`ANCHOR_EVERY` m) and output: the coefficients
    /// on W_0..W_4.
    table: Vec<[[f64; TERMS]; 3]>,
    /// The norms of each output's weights on the samples: 1-norm, 2-norm.
    pub l1: [f64; 3],
    pub l2: [f64; 3],
    /// G^-1_00: the weight the fit gives its centre sample (the leverage).
    pub leverage: f64,
    /// The sample the moments are for, their anchor and the next one, their reference, the
    /// moments.
    at: Option<usize>,
    anchor: usize,
    next_anchor: usize,
    reference: Coords,
    moments: [Coords; TERMS],
}

impl Sliding {
    /// The fit of half-width `m` samples on a grid of step `step_s`; None when its Gram
    /// matrix cannot be factored.
    pub(super) fn new(m: usize, step_s: f64) -> Option<Self> {
        let mf = m as f64;
        let mut g = SMatrix::<f64, TERMS, TERMS>::zeros();
        for j in -(m as i64)..=m as i64 {
            let p = monomials(j as f64 / mf);
            g += p * p.transpose();
        }
        let ginv = g.cholesky()?.inverse();
        let half = mf * step_s;
        let scale = [1.0, half.recip(), 2.0 / (half * half)];
        let rows: [[f64; TERMS]; 3] = std::array::from_fn(|o| {
            std::array::from_fn(|p| ginv[(o, p)] * scale[o] / mf.powi(p as i32))
        });
        let table = (0..ANCHOR_EVERY * m)
            .map(|s| {
                let minus_s = -(s as f64);
                rows.map(|row| {
                    std::array::from_fn(|q| {
                        (q..TERMS)
                            .map(|p| row[p] * BINOMIAL[p][q] * minus_s.powi((p - q) as i32))
                            .sum()
                    })
                })
            })
            .collect();
        let (mut l1, mut l2) = ([0.0; 3], [0.0; 3]);
        for j in -(m as i64)..=m as i64 {
            for o in 0..3 {
                let w: f64 = (0..TERMS)
                    .map(|p| rows[o][p] * (j as f64).powi(p as i32))
                    .sum();
                l1[o] += w.abs();
                l2[o] += w * w;
            }
        }
        Some(Self {
            m,
            table,
            l1,
            l2: l2.map(f64::sqrt),
            leverage: ginv[(0, 0)],
            at: None,
            anchor: 0,
            next_anchor: 0,
            reference: [0.0; 6],
            moments: [[0.0; 6]; TERMS],
        })
    }

    /// Whether sample `i` of `n` has a whole window.
    pub(super) fn covers(&self, i: usize, n: usize) -> bool {
        i >= self.m && i + self.m < n
    }

    /// Moves the window to sample `i` (which `covers`): one step from the sample before,
    /// else summed afresh at i's anchor and stepped from there.
    pub(super) fn seek(&mut self, x: &[Coords], i: usize) {
        if self.at == Some(i) {
            return;
        }
        // One step on from the sample before, unless i is an anchor (`next_anchor`, the one
        // after the moments' own: the sequential path takes no division).
        if self.at == Some(i - 1) && i != self.next_anchor {
            self.step(x, i);
            return;
        }
        let anchor = (i - i % (ANCHOR_EVERY * self.m)).max(self.m);
        self.sum(x, anchor);
        for s in anchor + 1..=i {
            self.step(x, s);
        }
    }

    /// The moments of the window centred on the anchor `a`, summed directly, folded.
    fn sum(&mut self, x: &[Coords], a: usize) {
        let r = x[a];
        self.reference = r;
        self.moments = [[0.0; 6]; TERMS];
        for j in 1..=self.m {
            let (p, q) = (x[a + j], x[a - j]);
            let jf = j as f64;
            let jj = jf * jf;
            for k in 0..6 {
                let (u, v) = (p[k] - r[k], q[k] - r[k]);
                let (even, odd) = (u + v, u - v);
                self.moments[0][k] += even;
                self.moments[1][k] += jf * odd;
                self.moments[2][k] += jj * even;
                self.moments[3][k] += jj * jf * odd;
                self.moments[4][k] += jj * jj * even;
            }
        }
        (self.at, self.anchor) = (Some(a), a);
        let every = ANCHOR_EVERY * self.m;
        self.next_anchor = (a / every + 1) * every;
    }

    /// The window at `i` from the one at `i - 1`: sample i + m enters, i - 1 - m leaves.
    fn step(&mut self, x: &[Coords], i: usize) {
        let (m, r) = (self.m, self.reference);
        let (inn, out) = (x[i + m], x[i - 1 - m]);
        // Offsets from the anchor of the sample entering and of the one leaving.
        let e = (i + m - self.anchor) as f64;
        let l = e - (2 * m + 1) as f64;
        let din: Coords = std::array::from_fn(|k| inn[k] - r[k]);
        let dout: Coords = std::array::from_fn(|k| out[k] - r[k]);
        let (mut pe, mut pl) = (1.0, 1.0);
        for moment in &mut self.moments {
            for k in 0..6 {
                moment[k] += pe * din[k] - pl * dout[k];
            }
            (pe, pl) = (pe * e, pl * l);
        }
        self.at = Some(i);
    }

    /// `get` of the first and second derivatives at once: each moment loaded once.
    #[inline]
    pub(super) fn derivatives(&self) -> [Coords; 2] {
        let s = self.at.map_or(0, |i| i - self.anchor);
        let rows = &self.table[s];
        let (r1, r2) = (
            &rows[Output::First as usize],
            &rows[Output::Second as usize],
        );
        let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
        for ((c1, c2), moment) in r1.iter().zip(r2).zip(&self.moments) {
            for k in 0..6 {
                a[k] += c1 * moment[k];
                b[k] += c2 * moment[k];
            }
        }
        [a, b]
    }

    /// The fit's `output` of the six channels at the sample the window is at.
    pub(super) fn get(&self, output: Output) -> Coords {
        let s = self.at.map_or(0, |i| i - self.anchor);
        let row = &self.table[s][output as usize];
        let mut v = match output {
            Output::Value => self.reference,
            _ => [0.0; 6],
        };
        for (c, moment) in row.iter().zip(&self.moments) {
            for k in 0..6 {
                v[k] += c * moment[k];
            }
        }
        v
    }
}
