//! Force-distribution feasibility (BRIEF section 6): does a set of forces exist that balances
//! a wrench within every bound and cone, and which one is least?
//!
//! One program for every use (actuator forces with pivot reactions, payload hinges, base
//! feet): unknowns x (N or N m), equations A x = w (six rows, a wrench at a point), box bounds
//! lo <= x <= hi, friction cones |x_t| <= mu x_n and norm caps |x_g| <= cap. The objective is
//! the capacity-weighted least squares sum (x_i / c_i)^2. It is solved in the scaled unknowns
//! y = C^-1 x with the moment rows divided by a length L, M = S^-1 A C, so all numbers are
//! near one:
//! - square (n = 6): y = M^-1 S^-1 w, the unique solution (LU);
//! - redundant (n > 6): the minimum-norm y = M^T (M M^T)^-1 S^-1 w (Cholesky), which is the
//!   optimum of the constrained program whenever it meets every bound and cone (the KKT
//!   conditions hold with zero multipliers);
//! - only when the least-squares point breaks a constraint of a redundant program is clarabel
//!   called: min 1/2 |y|^2 s.t. M y = S^-1 w, bounds and cones. If that is infeasible, a second
//!   program minimises the largest excess t (N) over every bound and cone, which is also what
//!   a square system's unique solution gives directly.
//!
//! The two clarabel solvers are built once per workspace, with the full sparsity of M, and
//! updated per sample with `update_A` and `update_b` (presolve off, so updates are allowed).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};
use nalgebra::{Matrix6, Vector6};
use serde::Serialize;
use utoipa::ToSchema;

/// The wrench axes of the margins, with their units: forces at the balance point, moments
/// about it.
pub const AXES: [(&str, &str); 6] = [
    ("fx", "N"),
    ("fy", "N"),
    ("fz", "N"),
    ("mx", "N m"),
    ("my", "N m"),
    ("mz", "N m"),
];

/// Relative tolerance on bounds and cones for the least-squares point (times the force scale).
const TOL: f64 = 1e-9;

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

/// One unknown force (or torque) of a program.
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    /// Shown when a bound of this unknown binds, e.g. `leg 3 (B1)`.
    pub name: String,
    /// Bounds (N or N m); infinite for none.
    pub lo: f64,
    pub hi: f64,
    /// Weight c of the objective (x / c)^2, > 0 (N or N m): its capacity, or a force scale.
    pub weight: f64,
}

/// A cone over some unknowns (all of one weight).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cone {
    /// Unilateral contact with Coulomb friction: |(x_t1, x_t2)| <= mu x_n.
    Friction {
        normal: usize,
        tangents: [usize; 2],
        mu: f64,
    },
    /// |(x_first, .., x_first+len-1)| <= cap.
    Norm { first: usize, len: usize, cap: f64 },
}

/// Which constraint binds or is broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    Upper(usize),
    Lower(usize),
    Cone(usize),
}

/// The immutable part of a force program (the Model).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceProgram {
    pub unknowns: Vec<Unknown>,
    pub cones: Vec<Cone>,
    /// Named cones, e.g. `hinge 2`, for messages.
    pub cone_names: Vec<String>,
    /// Length L (m) that turns the moment rows into forces for scaling.
    pub length_m: f64,
}

/// How a sample's program came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Square system: the unique solution meets every constraint.
    Direct,
    /// Redundant system: the unconstrained weighted least-squares optimum meets every
    /// constraint, so it is the program's optimum; no solver call was needed.
    LeastSquares,
    /// A point within every limit was found (reweighted least squares), not optimised: a
    /// yes/no answer (`decide`, used by the tip-over search).
    Feasible,
    /// clarabel found the constrained optimum.
    Solved,
    /// clarabel found it to reduced accuracy.
    AlmostSolved,
    /// No distribution meets the constraints (proved by clarabel's certificate or, for a
    /// square system, by its unique solution); `excess_n` says by how much.
    Infeasible,
    /// Infeasible to reduced accuracy.
    AlmostInfeasible,
    /// clarabel stopped at its iteration limit: undecided.
    MaxIterations,
    /// clarabel stopped at its time limit: undecided.
    MaxTime,
    /// clarabel stopped on a numerical error or without progress: undecided.
    NumericalError,
    /// The equations are singular (no unique or least-squares answer).
    Singular,
    /// The wrench to balance, or the forces that balance it, are not finite numbers: nothing
    /// can be said about this state.
    NonFinite,
}

impl Status {
    /// A distribution within every limit exists (to full or reduced accuracy).
    pub fn feasible(self) -> bool {
        matches!(
            self,
            Status::Direct
                | Status::LeastSquares
                | Status::Feasible
                | Status::Solved
                | Status::AlmostSolved
        )
    }

    /// The program is proved infeasible.
    pub fn infeasible(self) -> bool {
        matches!(self, Status::Infeasible | Status::AlmostInfeasible)
    }

    /// How many statuses there are.
    pub const COUNT: usize = 12;

    /// Position in the declaration order (for per-status counters).
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn label(self) -> &'static str {
        match self {
            Status::Direct => "direct",
            Status::LeastSquares => "least_squares",
            Status::Feasible => "feasible",
            Status::Solved => "solved",
            Status::AlmostSolved => "almost_solved",
            Status::Infeasible => "infeasible",
            Status::AlmostInfeasible => "almost_infeasible",
            Status::MaxIterations => "max_iterations",
            Status::MaxTime => "max_time",
            Status::NumericalError => "numerical_error",
            Status::Singular => "singular",
            Status::NonFinite => "non_finite",
        }
    }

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

/// The result of one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    pub status: Status,
    /// Least excess over the bounds and cones that would make the sample feasible (N or
    /// N m; 0 when feasible; NaN when undecided).
    pub excess: f64,
    /// The constraint with the largest excess (infeasible), if any.
    pub binding: Option<Constraint>,
    /// clarabel iterations (0 without a solver call).
    pub iterations: u32,
}

/// A clarabel solver with its constraint matrix values and right-hand side kept for updates.
struct Solver {
    inner: DefaultSolver<f64>,
    /// Non-zero values of the constraint matrix in CSC order; the first six of each of the
    /// first n columns are M's column.
    values: Vec<f64>,
    colptr: Vec<usize>,
    b: Vec<f64>,
    layout: Layout,
}

/// The per-call workspace of a program (the Data).
pub struct ForceData {
    n: usize,
    /// A, column-major, 6 x n: column i holds A[.., i].
    a: Vec<f64>,
    /// The wrench to balance (N, N m).
    pub w: Vector6<f64>,
    /// Bounds for this sample (N): the program's, moved by `shift_bounds`.
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// The solution (N or N m).
    pub x: Vec<f64>,
    /// LU (square) or Cholesky of M M^T (redundant) of the last least-squares solve.
    factor: Factor,
    /// Weights of the last least-squares solve, and its M (column-major).
    weights: Vec<f64>,
    mcols: Vec<f64>,
    /// `factor` and `mcols` are those of the current A with the program's weights: a
    /// program whose A does not change (supports in their own frame) factorises once.
    factor_valid: bool,
    qp: Option<Solver>,
    relaxed: Option<Solver>,
    /// Every constraint the last infeasible solve found at its relaxed bound.
    pub active: Vec<Constraint>,
}

impl std::fmt::Debug for ForceData {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ForceData")
            .field("w", &self.w)
            .field("x", &self.x)
            .field("lo", &self.lo)
            .field("hi", &self.hi)
            .finish_non_exhaustive()
    }
}

enum Factor {
    None,
    Lu(nalgebra::LU<f64, nalgebra::U6, nalgebra::U6>),
    Chol(Chol6),
}

/// Cholesky factor G = L L^T of a 6x6 symmetric positive-definite matrix, by hand: the
/// hot loop solves with it several times per sample, and fixed loops beat the generic solver.
#[derive(Debug, Clone, Copy)]
struct Chol6 {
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

impl ForceProgram {
    pub fn len(&self) -> usize {
        self.unknowns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.unknowns.is_empty()
    }

    /// Row scale: 1 for force rows, L for moment rows.
    fn row_scale(&self, r: usize) -> f64 {
        if r < 3 { 1.0 } else { self.length_m }
    }

    /// Largest weight: the force scale of the relaxation variable.
    fn force_scale(&self) -> f64 {
        self.unknowns.iter().map(|u| u.weight).fold(1.0, f64::max)
    }

    /// A message for a constraint.
    pub fn describe(&self, c: Constraint) -> String {
        match c {
            Constraint::Upper(i) => format!("{} upper bound", self.unknowns[i].name),
            Constraint::Lower(i) => format!("{} lower bound", self.unknowns[i].name),
            Constraint::Cone(k) => match self.cones[k] {
                Cone::Friction { .. } => format!("{} friction cone", self.cone_names[k]),
                Cone::Norm { .. } => format!("{} capacity", self.cone_names[k]),
            },
        }
    }

    /// How far `x` breaks constraint `c` (N; <= 0 when met). Friction: the normal force
    /// missing for the cone to hold, |x_t| / mu - x_n; norm: |x_g| - cap.
    pub fn violation(&self, c: Constraint, x: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
        match c {
            Constraint::Upper(i) => x[i] - hi[i],
            Constraint::Lower(i) => lo[i] - x[i],
            Constraint::Cone(k) => match self.cones[k] {
                Cone::Friction {
                    normal,
                    tangents,
                    mu,
                } => x[tangents[0]].hypot(x[tangents[1]]) / mu - x[normal],
                Cone::Norm { first, len, cap } => {
                    x[first..first + len]
                        .iter()
                        .map(|v| v * v)
                        .sum::<f64>()
                        .sqrt()
                        - cap
                }
            },
        }
    }

    /// A dense code of a constraint: upper bounds 2i, lower 2i + 1, cones 2n + k.
    pub fn code(&self, c: Constraint) -> usize {
        let n = self.len();
        match c {
            Constraint::Upper(i) => 2 * i,
            Constraint::Lower(i) => 2 * i + 1,
            Constraint::Cone(k) => 2 * n + k,
        }
    }

    /// `describe` of every code (codes of absent bounds name the bound anyway).
    pub fn code_names(&self) -> Vec<String> {
        let n = self.len();
        (0..n)
            .flat_map(|i| [Constraint::Upper(i), Constraint::Lower(i)])
            .chain((0..self.cones.len()).map(Constraint::Cone))
            .map(|c| self.describe(c))
            .collect()
    }

    /// Every constraint, in a fixed order.
    fn constraints(&self) -> impl Iterator<Item = Constraint> + '_ {
        let bounds = self.unknowns.iter().enumerate().flat_map(|(i, u)| {
            let up = u.hi.is_finite().then_some(Constraint::Upper(i));
            let low = u.lo.is_finite().then_some(Constraint::Lower(i));
            up.into_iter().chain(low)
        });
        bounds.chain((0..self.cones.len()).map(Constraint::Cone))
    }

    /// The largest violation of `x` and its constraint; infinite when `x` is not finite
    /// (NaN compares false with every bound, so it must not be left to the comparisons).
    fn worst(&self, x: &[f64], lo: &[f64], hi: &[f64]) -> (f64, Option<Constraint>) {
        if !x.iter().all(|v| v.is_finite()) {
            return (f64::INFINITY, None);
        }
        let mut worst = (0.0, None);
        for i in 0..x.len() {
            // Infinite bounds never win.
            if x[i] - hi[i] > worst.0 {
                worst = (x[i] - hi[i], Some(Constraint::Upper(i)));
            }
            if lo[i] - x[i] > worst.0 {
                worst = (lo[i] - x[i], Some(Constraint::Lower(i)));
            }
        }
        for k in 0..self.cones.len() {
            let v = self.violation(Constraint::Cone(k), x, lo, hi);
            if v > worst.0 {
                worst = (v, Some(Constraint::Cone(k)));
            }
        }
        worst
    }
}

impl ForceData {
    pub fn new(p: &ForceProgram) -> Self {
        let n = p.len();
        Self {
            n,
            a: vec![0.0; 6 * n],
            w: Vector6::zeros(),
            lo: p.unknowns.iter().map(|u| u.lo).collect(),
            hi: p.unknowns.iter().map(|u| u.hi).collect(),
            x: vec![0.0; n],
            factor: Factor::None,
            weights: p.unknowns.iter().map(|u| u.weight).collect(),
            mcols: vec![0.0; 6 * n],
            factor_valid: false,
            qp: None,
            relaxed: None,
            active: Vec::with_capacity(n + p.cones.len()),
        }
    }

    /// Set column i of A: the wrench (at the balance point, in its frame) of a unit x_i.
    #[inline]
    pub fn set_column(&mut self, i: usize, col: &Vector6<f64>) {
        self.a[6 * i..6 * i + 6].copy_from_slice(col.as_slice());
        self.factor_valid = false;
    }

    /// Column i of A.
    #[inline]
    pub fn column(&self, i: usize) -> Vector6<f64> {
        Vector6::from_column_slice(&self.a[6 * i..6 * i + 6])
    }

    /// Set this sample's bounds of unknown i directly (N): finite where the program's are.
    pub fn set_bounds(&mut self, i: usize, lo: f64, hi: f64) {
        self.lo[i] = lo;
        self.hi[i] = hi;
    }

    /// Reset the bounds to the program's, less `shift` (a force already known to add to
    /// x_i, such as friction: lo - s <= x <= hi - s).
    pub fn shift_bounds(&mut self, p: &ForceProgram, i: usize, shift: f64) {
        self.lo[i] = p.unknowns[i].lo - shift;
        self.hi[i] = p.unknowns[i].hi - shift;
    }

    fn scaled_w(&self, p: &ForceProgram, w: &Vector6<f64>) -> Vector6<f64> {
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
    fn solve_weighted(&mut self, p: &ForceProgram) -> Result<(), Status> {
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
    pub fn margins(&self, p: &ForceProgram, resp: &mut [f64], feasible: bool) -> [f64; 12] {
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

    /// Whether a distribution within every limit exists, as cheaply as possible: the
    /// least-squares point; then, with friction cones, least squares reweighted by each
    /// contact's friction capacity mu n (spreading the tangential load where it fits; any
    /// point within the limits proves feasibility); then clarabel's verdict, without the
    /// least-excess program. `x` is a feasible point (not the optimum) when feasible.
    pub fn decide(&mut self, p: &ForceProgram) -> Status {
        if let Err(s) = self.least_squares(p) {
            return s;
        }
        let tol = TOL * p.force_scale();
        if p.worst(&self.x, &self.lo, &self.hi).0 <= tol {
            return if self.n == 6 {
                Status::Direct
            } else {
                Status::LeastSquares
            };
        }
        if self.n == 6 {
            return Status::Infeasible;
        }
        if p.cones.iter().any(|c| matches!(c, Cone::Friction { .. })) {
            for _ in 0..3 {
                self.reweight(p);
                if self.solve_weighted(p).is_err() {
                    break;
                }
                if p.worst(&self.x, &self.lo, &self.hi).0 <= tol {
                    return Status::Feasible;
                }
            }
        }
        self.run_solver(p, false).0
    }

    /// Update and run the QP (`relaxed` false) or the least-excess program (true) for this
    /// sample: its status and iterations, and for the relaxed one t (N). Where it solved,
    /// `x` holds its forces.
    fn run_solver(&mut self, p: &ForceProgram, relaxed: bool) -> (Status, u32, f64) {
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

    /// Weights for the next reweighted pass, from the current point: least squares puts
    /// x_i in proportion to c_i^2, so c = sqrt(F mu n) on a contact's tangents (and
    /// sqrt(F n) on its normal) spreads the tangential load in proportion to each contact's
    /// friction capacity mu n, with F the program's force scale.
    fn reweight(&mut self, p: &ForceProgram) {
        let f = p.force_scale();
        let floor = 1e-6 * f;
        for c in &p.cones {
            if let Cone::Friction {
                normal,
                tangents,
                mu,
            } = *c
            {
                let n = self.x[normal].max(floor);
                self.weights[normal] = (f * n).sqrt();
                self.weights[tangents[0]] = (f * mu * n).sqrt();
                self.weights[tangents[1]] = (f * mu * n).sqrt();
            }
        }
    }

    /// Solve the program: the least-squares point when it meets every constraint, else (for
    /// a redundant system) clarabel's optimum, else the least excess.
    pub fn solve(&mut self, p: &ForceProgram) -> Outcome {
        if let Err(status) = self.least_squares(p) {
            self.active.clear();
            return Outcome {
                status,
                excess: f64::NAN,
                binding: None,
                iterations: 0,
            };
        }
        self.enforce(p)
    }

    /// `solve` after `least_squares` has run for this sample.
    pub fn enforce(&mut self, p: &ForceProgram) -> Outcome {
        self.active.clear();
        let tol = TOL * p.force_scale();
        let (worst, binding) = p.worst(&self.x, &self.lo, &self.hi);
        let square = self.n == 6;
        if worst <= tol {
            let status = if square {
                Status::Direct
            } else {
                Status::LeastSquares
            };
            return Outcome {
                status,
                excess: 0.0,
                binding: None,
                iterations: 0,
            };
        }
        if square {
            // Unique solution: its largest violation is the least excess.
            self.collect_active(p, worst, tol);
            return Outcome {
                status: Status::Infeasible,
                excess: worst,
                binding,
                iterations: 0,
            };
        }
        self.solve_constrained(p)
    }

    /// clarabel's constrained optimum, even where the least-squares point would do (tests
    /// compare the two paths).
    pub fn solve_constrained(&mut self, p: &ForceProgram) -> Outcome {
        self.active.clear();
        let (status, iterations, _) = self.run_solver(p, false);
        if status.feasible() {
            return Outcome {
                status,
                excess: 0.0,
                binding: None,
                iterations,
            };
        }
        if !status.infeasible() {
            return Outcome {
                status,
                excess: f64::NAN,
                binding: None,
                iterations,
            };
        }
        self.least_excess(p, status, iterations)
    }

    /// The relaxed program: min t over every bound and cone widened by t (N).
    fn least_excess(&mut self, p: &ForceProgram, status: Status, iterations: u32) -> Outcome {
        let (relaxed, more, excess) = self.run_solver(p, true);
        let iterations = iterations + more;
        if !relaxed.feasible() {
            return Outcome {
                status: relaxed,
                excess: f64::NAN,
                binding: None,
                iterations,
            };
        }
        let (_, binding) = p.worst(&self.x, &self.lo, &self.hi);
        let tol = 1e-6 * p.force_scale();
        self.collect_active(p, excess, tol);
        Outcome {
            status,
            excess: excess.max(0.0),
            binding,
            iterations,
        }
    }

    /// Constraints broken by `excess` (within `tol`).
    fn collect_active(&mut self, p: &ForceProgram, excess: f64, tol: f64) {
        self.active.clear();
        for c in p.constraints() {
            if p.violation(c, &self.x, &self.lo, &self.hi) >= excess - tol {
                self.active.push(c);
            }
        }
    }
}

impl Solver {
    /// Rows: 6 equalities; then per unknown its finite upper and lower bounds; then (relaxed
    /// only) t >= 0; then the cones. Columns: y (and t when relaxed). Every entry of M is in
    /// the pattern, zero or not.
    fn build(p: &ForceProgram, relaxed: bool) -> Self {
        let n = p.len();
        let cols = n + usize::from(relaxed);
        let layout = Layout::new(p, relaxed);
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
            if let Some(r) = up {
                triplets.push((r, i, 1.0));
                if relaxed {
                    triplets.push((r, n, -fs / u.weight));
                }
            }
            if let Some(r) = low {
                triplets.push((r, i, -1.0));
                if relaxed {
                    triplets.push((r, n, -fs / u.weight));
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
    fn update(&mut self, p: &ForceProgram, a: &[f64], ws: &Vector6<f64>, lo: &[f64], hi: &[f64]) {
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

#[cfg(test)]
mod tests;
