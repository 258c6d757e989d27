//! The weighted least-squares path of the force program: the unique solution of a square
//! system (LU) or the minimum-norm one of a redundant system (Cholesky of M M^T, by hand),
//! the responses to unit wrenches, and the capacity margins they give.

use nalgebra::{Matrix6, Vector6};

use super::{ForceData, ForceProgram, Status};

pub(super) enum Factor {
    None,
    Lu(nalgebra::LU<f64, nalgebra::U6, nalgebra::U6>),
    Chol(Chol6),
}

/// Cholesky factor G = L L^T of a 6x6 symmetric positive-definite matrix, by hand: the
/// hot loop solves with it several times per sample, and fixed loops beat the generic solver.
#[derive(Debug, Clone, Copy)]
pub(super) struct Chol6 {
    /// Row-major lower triangle.
    l: [[f64; 6]; 6],
}

impl Chol6 {
    fn new(g: &Matrix6<f64>) -> Option<Self> {
        let mut l = [[0.0; 6]; 6];
        for j in 0..6 {
            let mut d = g[(j, j)];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if !(d > 0.0) {
                return None;
            }
            let ljj = d.sqrt();
            l[j][j] = ljj;
            for i in j + 1..6 {
                let mut v = g[(i, j)];
                for k in 0..j {
                    v -= l[i][k] * l[j][k];
                }
                l[i][j] = v / ljj;
            }
        }
        Some(Self { l })
    }

    /// L^-1 b.
    #[inline]
    fn forward(&self, b: &[f64; 6]) -> [f64; 6] {
        let mut x = [0.0; 6];
        for i in 0..6 {
            let mut v = b[i];
            for k in 0..i {
                v -= self.l[i][k] * x[k];
            }
            x[i] = v / self.l[i][i];
        }
        x
    }

    /// L^-T b.
    #[inline]
    fn backward(&self, b: &[f64; 6]) -> [f64; 6] {
        let mut x = [0.0; 6];
        for i in (0..6).rev() {
            let mut v = b[i];
            for k in i + 1..6 {
                v -= self.l[k][i] * x[k];
            }
            x[i] = v / self.l[i][i];
        }
        x
    }

    /// G^-1 b.
    #[inline]
    fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        self.backward(&self.forward(b))
    }
}

impl ForceData {
    pub(super) fn scaled_w(&self, p: &ForceProgram, w: &Vector6<f64>) -> Vector6<f64> {
        Vector6::from_fn(|r, _| w[r] / p.row_scale(r))
    }

    /// The weighted least-squares forces into `x` (unique for a square system). Err when
    /// the equations are singular, or when the wrench or the forces are not finite (a
    /// status is never feasible without finite forces).
    pub fn least_squares(&mut self, p: &ForceProgram) -> Result<(), Status> {
        if !self.w.iter().all(|v| v.is_finite()) {
            return Err(Status::NonFinite);
        }
        if self.factor_valid {
            self.solve_factored(p)?;
        } else {
            for (c, u) in self.weights.iter_mut().zip(&p.unknowns) {
                *c = u.weight;
            }
            self.solve_weighted(p)?;
            self.factor_valid = true;
        }
        if !self.x.iter().all(|v| v.is_finite()) {
            return Err(Status::NonFinite);
        }
        Ok(())
    }

    /// x from the current factorisation and w.
    fn solve_factored(&mut self, p: &ForceProgram) -> Result<(), Status> {
        let ws = self.scaled_w(p, &self.w);
        match &self.factor {
            Factor::Lu(lu) => {
                let y = lu.solve(&ws).ok_or(Status::Singular)?;
                for i in 0..6 {
                    self.x[i] = y[i] * self.weights[i];
                }
            }
            Factor::Chol(chol) => {
                let z = Vector6::from(chol.solve(&ws.into()));
                for i in 0..self.n {
                    let col = Vector6::from_column_slice(&self.mcols[6 * i..6 * i + 6]);
                    self.x[i] = col.dot(&z) * self.weights[i];
                }
            }
            Factor::None => return Err(Status::Singular),
        }
        Ok(())
    }

    /// Least squares with the weights in `self.weights`: M = S^-1 A C is cached in `mcols`
    /// (column i at 6 i) for `responses`.
    pub(super) fn solve_weighted(&mut self, p: &ForceProgram) -> Result<(), Status> {
        self.factor_valid = false;
        let n = self.n;
        let ws = self.scaled_w(p, &self.w);
        let s_inv = Vector6::from_fn(|r, _| 1.0 / p.row_scale(r));
        for i in 0..n {
            let c = self.weights[i];
            for r in 0..6 {
                self.mcols[6 * i + r] = self.a[6 * i + r] * c * s_inv[r];
            }
        }
        if n == 6 {
            let m = Matrix6::from_column_slice(&self.mcols);
            let lu = m.lu();
            let y = lu.solve(&ws).ok_or(Status::Singular)?;
            for i in 0..6 {
                self.x[i] = y[i] * self.weights[i];
            }
            self.factor = Factor::Lu(lu);
        } else if n > 6 {
            let mut g = Matrix6::zeros();
            for i in 0..n {
                let col = Vector6::from_column_slice(&self.mcols[6 * i..6 * i + 6]);
                g.ger(1.0, &col, &col, 1.0);
            }
            let chol = Chol6::new(&g).ok_or(Status::Singular)?;
            let z = Vector6::from(chol.solve(&ws.into()));
            if !z.iter().all(|v| v.is_finite()) {
                return Err(Status::Singular);
            }
            for i in 0..n {
                let col = Vector6::from_column_slice(&self.mcols[6 * i..6 * i + 6]);
                self.x[i] = col.dot(&z) * self.weights[i];
            }
            self.factor = Factor::Chol(chol);
        } else {
            return Err(Status::Singular);
        }
        Ok(())
    }

    /// The least-squares response of the unknowns to unit wrenches, after `least_squares`:
    /// the weighted pseudo-inverse, row i in `out[6 i..6 i + 6]` (column k: unit wrench
    /// along axis k, N or N m).
    pub fn responses(&self, p: &ForceProgram, out: &mut [f64]) {
        let s_inv = Matrix6::from_diagonal(&Vector6::from_fn(|r, _| 1.0 / p.row_scale(r)));
        match &self.factor {
            Factor::Lu(lu) => {
                let y = lu.solve(&s_inv).unwrap_or_else(Matrix6::zeros);
                for i in 0..6 {
                    let c = self.weights[i];
                    for k in 0..6 {
                        out[6 * i + k] = y[(i, k)] * c;
                    }
                }
            }
            Factor::Chol(chol) => {
                // Row i of C M^T G^-1 S^-1 = c_i (L^-1 m_i)^T (L^-1 S^-1): with B = L^-1 S^-1
                // lower triangular, row_k = sum_{j >= k} q_j B[j][k].
                let mut b = [[0.0; 6]; 6];
                for k in 0..6 {
                    let mut e = [0.0; 6];
                    e[k] = s_inv[(k, k)];
                    let col = chol.forward(&e);
                    for j in 0..6 {
                        b[j][k] = col[j];
                    }
                }
                for i in 0..self.n {
                    let c = self.weights[i];
                    let mut mi = [0.0; 6];
                    mi.copy_from_slice(&self.mcols[6 * i..6 * i + 6]);
                    let q = chol.forward(&mi);
                    for k in 0..6 {
                        let mut v = 0.0;
                        for j in k..6 {
                            v += q[j] * b[j][k];
                        }
                        out[6 * i + k] = v * c;
                    }
                }
            }
            Factor::None => out.iter_mut().for_each(|o| *o = 0.0),
        }
    }

    /// The capacity margin along each wrench axis after `least_squares`: per axis k (`AXES`)
    /// and sign (+ at 2k, - at 2k + 1) the largest s with lo <= x + s d_k <= hi, d_k the
    /// least-squares response to a unit wrench. Exact for a square system; for a redundant
    /// one a lower bound (the optimum may redistribute). Infinite where no bound limits it,
    /// at most 0 on an infeasible sample; `resp` is scratch of 6 n.
    pub(crate) fn margins(&self, p: &ForceProgram, resp: &mut [f64], feasible: bool) -> [f64; 12] {
        self.responses(p, resp);
        // min_i room_i / |d_ki| as 1 / max_i |d_ki| / room_i: two divisions per unknown and
        // one per axis instead of one per pair (no room: 1/0 = inf, so the margin is 0).
        let mut worst = [0.0f64; 12];
        for i in 0..self.n {
            let inv_hi = 1.0 / (self.hi[i] - self.x[i]).max(0.0);
            let inv_lo = 1.0 / (self.x[i] - self.lo[i]).max(0.0);
            if inv_hi == 0.0 && inv_lo == 0.0 {
                continue;
            }
            for k in 0..6 {
                let r = resp[6 * i + k];
                let (up, down) = if r > 0.0 {
                    (r * inv_hi, r * inv_lo)
                } else if r < 0.0 {
                    (-r * inv_lo, -r * inv_hi)
                } else {
                    continue;
                };
                worst[2 * k] = worst[2 * k].max(up);
                worst[2 * k + 1] = worst[2 * k + 1].max(down);
            }
        }
        worst.map(|w| {
            if feasible {
                1.0 / w
            } else {
                (1.0 / w).min(0.0)
            }
        })
    }
}
