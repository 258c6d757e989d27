//! clarabel for the force program: the constrained optimum (QP) and the least-excess
//! program, each built once per workspace with M's full sparsity and updated per sample
//! (`update_A`, `update_b`; presolve off so that updates are allowed).

use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};
use nalgebra::Vector6;

use super::{Cone, ForceData, ForceProgram, Status};

/// clarabel's fixed settings as the reports state them (`settings` below).
pub(crate) const SOLVER_SETTINGS: &str = "clarabel 0.11, presolve off, at most 100 iterations and \
     50 ms per solve, default tolerances (1e-8); called only where the least-squares forces \
     break a bound of a redundant system";

/// clarabel's settings, fixed: quiet, no presolve (so data may be updated), at most 100
/// interior-point iterations and 50 ms per solve, default tolerances (1e-8).
fn settings() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        max_iter: 100,
        time_limit: 0.05,
        ..DefaultSettings::default()
    }
}

/// A clarabel solver with its constraint matrix values and right-hand side kept for updates.
pub(super) struct Solver {
    inner: DefaultSolver<f64>,
    /// Non-zero values of the constraint matrix in CSC order; the first six of each of the
    /// first n columns are M's column.
    values: Vec<f64>,
    colptr: Vec<usize>,
    b: Vec<f64>,
    layout: Layout,
}

impl Status {
    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => Status::Solved,
            SolverStatus::AlmostSolved => Status::AlmostSolved,
            SolverStatus::PrimalInfeasible => Status::Infeasible,
            SolverStatus::AlmostPrimalInfeasible => Status::AlmostInfeasible,
            SolverStatus::MaxIterations => Status::MaxIterations,
            SolverStatus::MaxTime => Status::MaxTime,
            // Dual infeasibility means an unbounded objective, impossible with P = I: a
            // numerical failure, as are the rest.
            _ => Status::NumericalError,
        }
    }
}

impl ForceData {
    /// Update and run the QP (`relaxed` false) or the least-excess program (true) for this
    /// sample: its status and iterations, and for the relaxed one t (N). Where it solved,
    /// `x` holds its forces.
    pub(super) fn run_solver(&mut self, p: &ForceProgram, relaxed: bool) -> (Status, u32, f64) {
        let ws = self.scaled_w(p, &self.w);
        let slot = if relaxed {
            &mut self.relaxed
        } else {
            &mut self.qp
        };
        let solver = slot.get_or_insert_with(|| Solver::build(p, relaxed));
        solver.update(p, &self.a, &ws, &self.lo, &self.hi);
        solver.inner.solve();
        let sol = &solver.inner.solution;
        let status = Status::from_clarabel(sol.status);
        let mut t = f64::NAN;
        if status.feasible() {
            for i in 0..self.n {
                self.x[i] = sol.x[i] * p.unknowns[i].weight;
            }
            if relaxed {
                t = sol.x[self.n] * p.force_scale();
            }
        }
        (status, sol.iterations, t)
    }
}

impl Solver {
    /// Rows: 6 equalities; then per unknown its finite upper and lower bounds; then (relaxed
    /// only) t >= 0; then the cones. Columns: y (and t when relaxed). Every entry of M is in
    /// the pattern, zero or not.
    pub(super) fn build(p: &ForceProgram, relaxed: bool) -> Self {
        let n = p.len();
        let cols = n + usize::from(relaxed);
        let layout = Layout::new(p, relaxed);
        let mut triplets = constraint_triplets(p, &layout, relaxed);
        triplets.sort_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0usize; cols + 1];
        let mut rowval = Vec::with_capacity(triplets.len());
        let mut values = Vec::with_capacity(triplets.len());
        for &(r, c, v) in &triplets {
            colptr[c + 1] += 1;
            rowval.push(r);
            values.push(v);
        }
        for c in 0..cols {
            colptr[c + 1] += colptr[c];
        }
        let a = CscMatrix::new(layout.rows, cols, colptr.clone(), rowval, values.clone());
        let (pm, q) = if relaxed {
            let mut q = vec![0.0; cols];
            q[n] = 1.0;
            (CscMatrix::zeros((cols, cols)), q)
        } else {
            (CscMatrix::identity(cols), vec![0.0; cols])
        };
        let lo: Vec<f64> = p.unknowns.iter().map(|u| u.lo).collect();
        let hi: Vec<f64> = p.unknowns.iter().map(|u| u.hi).collect();
        let mut b = vec![0.0; layout.rows];
        layout.fill_rhs(p, &[0.0; 6], &lo, &hi, &mut b);
        let inner = DefaultSolver::new(&pm, &q, &a, &b, &layout.cones, settings())
            .expect("a force program's dimensions are consistent by construction");
        Solver {
            inner,
            values,
            colptr,
            b,
            layout,
        }
    }

    /// Copy this sample's M and right-hand side into the solver.
    pub(super) fn update(
        &mut self,
        p: &ForceProgram,
        a: &[f64],
        ws: &Vector6<f64>,
        lo: &[f64],
        hi: &[f64],
    ) {
        let n = p.len();
        for i in 0..n {
            let start = self.colptr[i];
            let c = p.unknowns[i].weight;
            for r in 0..6 {
                self.values[start + r] = a[6 * i + r] * c / p.row_scale(r);
            }
        }
        self.layout.fill_rhs(p, ws.as_slice(), lo, hi, &mut self.b);
        self.inner
            .update_A(&self.values)
            .expect("pattern fixed at build");
        self.inner.update_b(&self.b).expect("length fixed at build");
    }
}

/// The constraint matrix as (row, column, value): M's full pattern (updated per sample), the
/// bound rows and the cones, with the relaxation column t when `relaxed`.
fn constraint_triplets(
    p: &ForceProgram,
    layout: &Layout,
    relaxed: bool,
) -> Vec<(usize, usize, f64)> {
    let n = p.len();
    let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
    for i in 0..n {
        for r in 0..6 {
            triplets.push((r, i, 1.0));
        }
    }
    let fs = p.force_scale();
    for (i, u) in p.unknowns.iter().enumerate() {
        let (up, low) = layout.bound_rows[i];
        // x_i = c_i y_i; bounds widened by t = fs tau when relaxed.
        for (row, sign) in [(up, 1.0), (low, -1.0)] {
            if let Some(r) = row {
                triplets.push((r, i, sign));
                if relaxed {
                    triplets.push((r, n, -fs / u.weight));
                }
            }
        }
    }
    if relaxed {
        triplets.push((layout.tau_row, n, -1.0));
    }
    for (k, cone) in p.cones.iter().enumerate() {
        let r0 = layout.cone_rows[k];
        match *cone {
            Cone::Friction {
                normal,
                tangents,
                mu,
            } => {
                // s = (mu (y_n + fs/c tau), y_t1, y_t2) in the second-order cone.
                triplets.push((r0, normal, -mu));
                if relaxed {
                    triplets.push((r0, n, -mu * fs / p.unknowns[normal].weight));
                }
                triplets.push((r0 + 1, tangents[0], -1.0));
                triplets.push((r0 + 2, tangents[1], -1.0));
            }
            Cone::Norm { first, len, .. } => {
                if relaxed {
                    triplets.push((r0, n, -fs / p.unknowns[first].weight));
                }
                for j in 0..len {
                    triplets.push((r0 + 1 + j, first + j, -1.0));
                }
            }
        }
    }
    triplets
}

/// Row layout of a program's constraint matrix.
struct Layout {
    rows: usize,
    bound_rows: Vec<(Option<usize>, Option<usize>)>,
    tau_row: usize,
    cone_rows: Vec<usize>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Layout {
    fn new(p: &ForceProgram, relaxed: bool) -> Self {
        let mut r = 6;
        let bound_rows = p
            .unknowns
            .iter()
            .map(|u| {
                let up = u.hi.is_finite().then(|| {
                    r += 1;
                    r - 1
                });
                let low = u.lo.is_finite().then(|| {
                    r += 1;
                    r - 1
                });
                (up, low)
            })
            .collect();
        let tau_row = r;
        if relaxed {
            r += 1;
        }
        let nonneg = r - 6;
        let mut cones = vec![ZeroConeT(6)];
        if nonneg > 0 {
            cones.push(NonnegativeConeT(nonneg));
        }
        let cone_rows = p
            .cones
            .iter()
            .map(|c| {
                let dim = match c {
                    Cone::Friction { .. } => 3,
                    Cone::Norm { len, .. } => len + 1,
                };
                cones.push(SecondOrderConeT(dim));
                r += dim;
                r - dim
            })
            .collect();
        Self {
            rows: r,
            bound_rows,
            tau_row,
            cone_rows,
            cones,
        }
    }

    /// b: the scaled wrench, the scaled bounds (y_i <= hi_i / c_i, -y_i <= -lo_i / c_i), and
    /// the caps of the norm cones.
    fn fill_rhs(&self, p: &ForceProgram, ws: &[f64], lo: &[f64], hi: &[f64], b: &mut [f64]) {
        b[..6].copy_from_slice(ws);
        for (i, u) in p.unknowns.iter().enumerate() {
            let (up, low) = self.bound_rows[i];
            if let Some(r) = up {
                b[r] = hi[i] / u.weight;
            }
            if let Some(r) = low {
                b[r] = -lo[i] / u.weight;
            }
        }
        for (k, cone) in p.cones.iter().enumerate() {
            if let Cone::Norm { first, cap, .. } = *cone {
                b[self.cone_rows[k]] = cap / p.unknowns[first].weight;
            }
        }
    }
}
