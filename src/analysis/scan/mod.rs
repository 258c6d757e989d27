//! The workspace safety scan: the flight-simulator paper's "kinematic safety" made concrete.
//! Over the stroke-reachable workspace (a grid over a box of offsets from neutral), the
//! worst condition number, the worst joint angle, the worst actuator force against its
//! capacity with the payload, the least force-angle stability of a hinged payload and the
//! lowest natural frequency, each with the pose where it occurs and pass or fail against
//! its limit; then each worst grid point refined by a pattern search (steps halved down to
//! 1/64 of the grid spacing).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::analysis::envelope::{self, EnvelopeOptions};
use crate::ground::budget::Budget;
use crate::ground::error::{Errors, Result};
use crate::ground::pose::Coords;
use crate::ground::workers::{self, Workers};
use crate::model::kinematics::{self, KinematicsData};
use crate::physics::frequencies::{Modal, ModalData};
use crate::physics::machine::Machine;
use crate::physics::state::{self, Ask, Distribution, StateData};

/// What the caller may choose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ScanOptions {
    /// Grid points per free DOF across the box (2 to 15). Default 11 (1.77 million poses for
    /// six free DOF, about half a second on two cores with forces).
    #[serde(default = "default_points")]
    pub points_per_dof: usize,
    /// The box: per DOF (surge ... yaw) the lowest and highest offset from neutral (m, deg).
    /// Default: each free DOF's single-DOF excursions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<[[f64; 2]; 6]>,
    /// The lowest natural frequency acceptable (Hz); absent: reported, never failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_natural_frequency_hz: Option<f64>,
    /// Refine the worst points by local search. Default true.
    #[serde(default = "yes")]
    pub refine: bool,
}

fn default_points() -> usize {
    11
}

fn yes() -> bool {
    true
}

impl Default for ScanOptions {
    fn default() -> Self {
        Self {
            points_per_dof: default_points(),
            bounds: None,
            min_natural_frequency_hz: None,
            refine: true,
        }
    }
}

/// What a worst case is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Metric {
    /// The scaled Jacobian's condition number (largest is worst).
    ConditionNumber,
    /// A joint's angle against its limit (deg; largest share of its limit is worst).
    JointAngle,
    /// An actuator's static force against its capacity (largest share is worst).
    ForceRatio,
    /// The hinged payload's force-angle stability (deg; least is worst).
    ForceAngleStability,
    /// The lowest natural frequency (Hz; least is worst).
    NaturalFrequency,
}

/// The worst value of one metric.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Worst {
    pub metric: Metric,
    pub value: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit: Option<f64>,
    pub pass: bool,
    /// Where: offsets from neutral, surge, sway, heave (m), roll, pitch, yaw (deg).
    pub pose: [f64; 6],
    /// Which leg or joint, when it is one: its kind of limit, the leg, and in words.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at: Option<crate::physics::state::BindingReport>,
}

/// The scan's answer.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ScanReport {
    /// Every metric within its limit everywhere the scan looked.
    pub pass: bool,
    pub worst: Vec<Worst>,
    /// Grid poses, those within every leg's stroke, and poses evaluated in all.
    pub grid_poses: usize,
    pub reachable_poses: usize,
    pub poses_evaluated: usize,
    /// The box scanned (m, deg per DOF).
    pub bounds: [[f64; 2]; 6],
}

/// One pose's values (SI; NaN where a metric does not apply), and who is worst.
#[derive(Debug, Clone, Copy)]
struct Values {
    v: [f64; 5],
    at: [Option<usize>; 5],
}

/// The workspace of one worker.
struct Probe<'a> {
    machine: &'a Machine,
    state: StateData,
    modal: Option<(Modal<'a>, ModalData)>,
    evaluations: usize,
}

impl<'a> Probe<'a> {
    fn new(machine: &'a Machine) -> Self {
        let model = &machine.platform;
        let dm = machine.dynamics.as_ref();
        Self {
            machine,
            state: StateData::new(machine),
            modal: dm.and_then(|d| Modal::new(model, d).ok()),
            evaluations: 0,
        }
    }

    /// The values at absolute pose `q`, at rest; None when a leg is outside its mechanical
    /// stroke.
    fn values(&mut self, q: &Coords) -> Option<Values> {
        self.evaluations += 1;
        let (machine, model) = (self.machine, &self.machine.platform);
        let m = model.at_rest(q);
        state::evaluate(machine, &m, Ask::KINEMATICS, &mut self.state).ok()?;
        let reachable = model
            .legs
            .iter()
            .zip(&self.state.kin.legs)
            .all(|(l, s)| l.within_stroke(s.length));
        if !reachable {
            return None;
        }
        let mut out = Values {
            v: [f64::NAN; 5],
            at: [None; 5],
        };
        out.v[0] = kinematics::condition_number(model, &m, &mut self.state.kin);
        (out.v[1], out.at[1]) = joint_ratio(machine, &self.state.kin);
        if machine.dynamics.is_some() {
            let ask = Ask::all(Distribution::Optimum);
            match state::extend(machine, &m, ask, &mut self.state) {
                Ok(()) => (out.v[2], out.at[2]) = force_ratio(machine, &self.state),
                Err(_) => out.v[2] = f64::INFINITY,
            }
            if let Some(h) = self.state.hinges.as_ref().filter(|_| out.v[2].is_finite()) {
                out.v[3] = h.data.stability_rad.map_or(f64::NAN, f64::to_degrees);
            }
        }
        if let Some((modal, md)) = self.modal.as_mut() {
            out.v[4] = modal.modes(q, md).map_or(f64::NAN, |m| m[0].frequency_hz);
        }
        Some(out)
    }
}

/// The largest share of its limit any monitored joint angle takes, and the joint (2 i for
/// leg i's base joint, 2 i + 1 its platform joint).
fn joint_ratio(machine: &Machine, kin: &KinematicsData) -> (f64, Option<usize>) {
    let mut best = (f64::NAN, None);
    for (i, (l, s)) in machine.platform.legs.iter().zip(&kin.legs).enumerate() {
        for (j, (joint, cos)) in [
            (&l.base_joint, s.cos_base),
            (&l.platform_joint, s.cos_platform),
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(max) = joint.max_angle_rad {
                let r = cos.clamp(-1.0, 1.0).acos() / max;
                if !(r <= best.0) {
                    best = (r, Some(2 * i + j));
                }
            }
        }
    }
    best
}

/// The largest share of its capacity (at its rate: at rest, the full one) any actuated
/// leg's force takes, and the leg: the state's own capacity ratio.
fn force_ratio(machine: &Machine, state: &StateData) -> (f64, Option<usize>) {
    let mut best = (f64::NAN, None);
    for &i in &machine.platform.actuated {
        let Some(r) = state.capacity_ratio(i) else {
            continue;
        };
        if !(r <= best.0) {
            best = (r, Some(i));
        }
    }
    best
}

/// Whether `a` is worse than `b` for metric `k` (NaN is never worse).
fn worse(k: usize, a: f64, b: f64) -> bool {
    if a.is_nan() {
        return false;
    }
    b.is_nan() || if k >= 3 { a < b } else { a > b }
}

/// SI per caller unit for DOF `j` (rotations in deg).
fn unit(j: usize) -> f64 {
    if j >= 3 { 1f64.to_radians() } else { 1.0 }
}

/// The default box: each free DOF's single-DOF excursions; blocked DOF stay at 0.
fn default_bounds(machine: &Machine, workers: &Workers, budget: &Budget) -> Result<[[f64; 2]; 6]> {
    let o = EnvelopeOptions {
        frequencies_hz: Vec::new(),
        pairs: Some(Vec::new()),
        ..EnvelopeOptions::default()
    };
    let table = envelope::envelope(machine, &o, workers, budget)?.dofs;
    let mut b = [[0.0; 2]; 6];
    for row in table {
        b[row.dof as usize] = [-row.negative.value, row.positive.value];
    }
    Ok(b)
}

/// The grid over the free DOF: `points` per DOF across the box, pose `i` by its digits in
/// base `points` (the first free DOF slowest).
struct Grid {
    lo: [f64; 6],
    step: [f64; 6],
    free: Vec<usize>,
    points: usize,
    len: usize,
}

impl Grid {
    fn new(bounds: &[[f64; 2]; 6], free: &[bool; 6], points: usize) -> Self {
        let free: Vec<usize> = (0..6).filter(|&j| free[j]).collect();
        Self {
            lo: std::array::from_fn(|j| if free.contains(&j) { bounds[j][0] } else { 0.0 }),
            step: std::array::from_fn(|j| (bounds[j][1] - bounds[j][0]) / (points - 1) as f64),
            len: points.pow(free.len() as u32),
            free,
            points,
        }
    }

    /// Pose `i` (offsets in caller units).
    fn pose(&self, mut i: usize) -> [f64; 6] {
        let mut q = self.lo;
        for &j in self.free.iter().rev() {
            q[j] += self.step[j] * (i % self.points) as f64;
            i /= self.points;
        }
        q
    }
}

fn absolute(machine: &Machine, offset: &[f64; 6]) -> Coords {
    let n = machine.platform.neutral;
    std::array::from_fn(|j| n[j] + offset[j] * unit(j))
}

fn validate(o: &ScanOptions) -> Result<()> {
    let mut e = Errors::default();
    if !(2..=15).contains(&o.points_per_dof) {
        e.push(
            "scan.points_per_dof",
            format!("must be 2 to 15, got {}", o.points_per_dof),
        );
    }
    if let Some(b) = &o.bounds {
        for (j, [lo, hi]) in b.iter().enumerate() {
            let f = format!("scan.bounds[{j}]");
            let c = if j >= 3 {
                360.0
            } else {
                crate::ground::ceilings::POSITION_M
            };
            if e.bounded(&f, *lo, c, "m or deg") & e.bounded(&f, *hi, c, "m or deg") && lo > hi {
                e.push(f, format!("lowest {lo} above highest {hi}"));
            }
        }
    }
    if let Some(f) = o.min_natural_frequency_hz {
        e.positive_bounded("scan.min_natural_frequency_hz", f, 1e4, "Hz");
    }
    e.finish(())
}

#[cfg(test)]
mod tests;

mod search;
pub use search::scan;
