//! The grid, spread over the workers, and the refinement of each worst point.

use super::*;
use crate::physics::state::{BindingKind, BindingReport};

/// Per metric: the worst value, its pose (offsets, caller units) and who.
type Best = [(f64, [f64; 6], Option<usize>); 5];

fn merge(best: &mut Best, v: &Values, pose: &[f64; 6]) {
    for k in 0..5 {
        if worse(k, v.v[k], best[k].0) {
            best[k] = (v.v[k], *pose, v.at[k]);
        }
    }
}

/// Pattern search from `start` for metric `k`: try a step each way along each free DOF,
/// keep what is worse, halve the step when nothing is, down to 1/64 of `spacing`; stays in
/// the box and in the reachable set.
fn refine(
    probe: &mut Probe,
    k: usize,
    start: (f64, [f64; 6], Option<usize>),
    spacing: &[f64; 6],
    bounds: &[[f64; 2]; 6],
    free: &[bool; 6],
) -> (f64, [f64; 6], Option<usize>) {
    let mut best = start;
    let mut scale = 0.5;
    while scale >= 1.0 / 64.0 {
        let mut moved = false;
        for j in (0..6).filter(|&j| free[j]) {
            for sign in [1.0, -1.0] {
                let mut p = best.1;
                p[j] = (p[j] + sign * scale * spacing[j]).clamp(bounds[j][0], bounds[j][1]);
                if let Some(v) = probe.values(&absolute(probe.machine, &p))
                    && worse(k, v.v[k], best.0)
                {
                    best = (v.v[k], p, v.at[k]);
                    moved = true;
                }
            }
        }
        if !moved {
            scale /= 2.0;
        }
    }
    best
}

/// Grid poses per work item (about a millisecond of work with forces).
const CHUNK: usize = 1024;

/// The whole scan of `machine`.
pub fn scan(
    machine: &Machine,
    o: &ScanOptions,
    workers: &Workers,
    budget: &Budget,
) -> Result<ScanReport> {
    validate(o)?;
    let free = machine.platform.free_dofs();
    let bounds = match o.bounds {
        Some(b) => b,
        None => default_bounds(machine, workers, budget)?,
    };
    let grid = Grid::new(&bounds, &free, o.points_per_dof);
    budget.announce(grid.len as u64);
    // Index ranges, not poses: the grid is never held in memory (15^6 poses would be 0.5 GB).
    let chunks: Vec<std::ops::Range<usize>> = (0..grid.len)
        .step_by(CHUNK)
        .map(|s| s..(s + CHUNK).min(grid.len))
        .collect();
    let parts = workers::map(
        &chunks,
        workers,
        budget,
        || Probe::new(machine),
        |probe, chunk| {
            let mut best: Best = [(f64::NAN, [0.0; 6], None); 5];
            let mut reachable = 0;
            for i in chunk.clone() {
                let p = grid.pose(i);
                if let Some(v) = probe.values(&absolute(machine, &p)) {
                    reachable += 1;
                    merge(&mut best, &v, &p);
                }
            }
            budget.advance(chunk.len() as u64);
            Ok((best, reachable, probe_count(probe)))
        },
    )?;
    let mut best: Best = [(f64::NAN, [0.0; 6], None); 5];
    let (mut reachable, mut evaluated) = (0, 0);
    for (b, r, e) in &parts {
        for k in 0..5 {
            if worse(k, b[k].0, best[k].0) {
                best[k] = b[k];
            }
        }
        reachable += r;
        evaluated += e;
    }
    let spacing: [f64; 6] =
        std::array::from_fn(|j| (bounds[j][1] - bounds[j][0]) / (o.points_per_dof - 1) as f64);
    if o.refine {
        let ks: Vec<usize> = (0..5).filter(|&k| !best[k].0.is_nan()).collect();
        let refined = workers::map(
            &ks,
            workers,
            budget,
            || Probe::new(machine),
            |probe, &k| {
                let before = probe.evaluations;
                let r = refine(probe, k, best[k], &spacing, &bounds, &free);
                Ok((k, r, probe.evaluations - before))
            },
        )?;
        for (k, r, e) in refined {
            best[k] = r;
            evaluated += e;
        }
    }
    Ok(report(
        machine, o, &best, bounds, grid.len, reachable, evaluated,
    ))
}

fn probe_count(p: &mut Probe) -> usize {
    std::mem::take(&mut p.evaluations)
}

/// The report from the worst values.
fn report(
    machine: &Machine,
    o: &ScanOptions,
    best: &Best,
    bounds: [[f64; 2]; 6],
    grid_poses: usize,
    reachable_poses: usize,
    poses_evaluated: usize,
) -> ScanReport {
    let model = &machine.platform;
    let leg = |i: Option<usize>| {
        i.map(|i| {
            let name = &model.legs[i].name;
            BindingReport::leg(BindingKind::ActuatorCapacity, i, name, name.clone())
        })
    };
    let mut worst = Vec::new();
    let metrics = [
        Metric::ConditionNumber,
        Metric::JointAngle,
        Metric::ForceRatio,
        Metric::ForceAngleStability,
        Metric::NaturalFrequency,
    ];
    for (k, m) in metrics.into_iter().enumerate() {
        let (v, pose, at) = best[k];
        if v.is_nan() {
            continue;
        }
        let (value, limit, at) = match m {
            Metric::ConditionNumber => (v, Some(model.singularity_limit), None),
            Metric::JointAngle => {
                let i = at.unwrap_or(0);
                let l = &model.legs[i / 2];
                let joint = if i % 2 == 0 {
                    &l.base_joint
                } else {
                    &l.platform_joint
                };
                let max = joint.max_angle_rad.unwrap_or(0.0).to_degrees();
                let (end, kind) = if i % 2 == 0 {
                    ("base", BindingKind::BaseJointAngle)
                } else {
                    ("platform", BindingKind::PlatformJointAngle)
                };
                let text = format!("{} {end} joint", l.name);
                let at = BindingReport::leg(kind, i / 2, &l.name, text);
                (v * max, Some(max), Some(at))
            }
            Metric::ForceRatio => (v, Some(1.0), leg(at)),
            Metric::ForceAngleStability => (v, Some(0.0), None),
            Metric::NaturalFrequency => (v, o.min_natural_frequency_hz, None),
        };
        let pass = match (m, limit) {
            (Metric::ForceAngleStability, Some(l)) => value > l,
            (Metric::NaturalFrequency, Some(l)) => value >= l,
            (_, Some(l)) => value <= l,
            (_, None) => true,
        };
        worst.push(Worst {
            metric: m,
            value,
            limit,
            pass,
            pose,
            at,
        });
    }
    ScanReport {
        pass: worst.iter().all(|w| w.pass),
        worst,
        grid_poses,
        reachable_poses,
        poses_evaluated,
        bounds,
    }
}
