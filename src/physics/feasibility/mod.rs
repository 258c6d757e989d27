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

mod clarabel;
mod least_squares;

use nalgebra::Vector6;
use serde::Serialize;
use utoipa::ToSchema;

pub(crate) use self::clarabel::SOLVER_SETTINGS;
use self::clarabel::Solver;
use least_squares::Factor;

/// The wrench axes of the margins, with their units: forces at the balance point, moments
/// about it.
pub(crate) const AXES: [(&str, &str); 6] = [
    ("fx", "N"),
    ("fy", "N"),
    ("fz", "N"),
    ("mx", "N m"),
    ("my", "N m"),
    ("mz", "N m"),
];

/// Relative tolerance on bounds and cones for the least-squares point (times the force scale).
const TOL: f64 = 1e-9;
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
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    ToSchema,
    strum::IntoStaticStr,
    strum::VariantArray,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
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

    /// The name the API gives it (`least_squares`): serde's and strum's, one source.
    pub fn label(self) -> &'static str {
        self.into()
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
    pub(crate) fn describe(&self, c: Constraint) -> String {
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
    pub(crate) fn code_names(&self) -> Vec<String> {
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
    pub(crate) fn set_column(&mut self, i: usize, col: &Vector6<f64>) {
        self.a[6 * i..6 * i + 6].copy_from_slice(col.as_slice());
        self.factor_valid = false;
    }

    /// Column i of A.
    #[cfg(test)]
    #[inline]
    pub(crate) fn column(&self, i: usize) -> Vector6<f64> {
        Vector6::from_column_slice(&self.a[6 * i..6 * i + 6])
    }

    /// Set this sample's bounds of unknown i directly (N): finite where the program's are.
    pub(crate) fn set_bounds(&mut self, i: usize, lo: f64, hi: f64) {
        self.lo[i] = lo;
        self.hi[i] = hi;
    }

    /// Reset the bounds to the program's, less `shift` (a force already known to add to
    /// x_i, such as friction: lo - s <= x <= hi - s).
    pub(crate) fn shift_bounds(&mut self, p: &ForceProgram, i: usize, shift: f64) {
        self.lo[i] = p.unknowns[i].lo - shift;
        self.hi[i] = p.unknowns[i].hi - shift;
    }
}

impl ForceData {
    /// Whether a distribution within every limit exists, as cheaply as possible: the
    /// least-squares point; then, with friction cones, least squares reweighted by each
    /// contact's friction capacity mu n (spreading the tangential load where it fits; any
    /// point within the limits proves feasibility); then clarabel's verdict, without the
    /// least-excess program. `x` is a feasible point (not the optimum) when feasible.
    pub(crate) fn decide(&mut self, p: &ForceProgram) -> Status {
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
    pub(crate) fn enforce(&mut self, p: &ForceProgram) -> Outcome {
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
#[cfg(test)]
mod tests;
