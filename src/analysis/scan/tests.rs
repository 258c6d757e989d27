use super::*;
use crate::model::presets;
use crate::physics::dynamics::DynamicsModel;
use std::borrow::Cow;

fn machine(name: &str, payload: bool) -> Machine {
    let model = presets::get(name).unwrap();
    if !payload {
        return Machine::kinematic(Cow::Borrowed(model));
    }
    let body = crate::model::presets::payloads::get("6x3-top-assembly")
        .unwrap()
        .body;
    let body = crate::model::Body::from_description(&body, "payload").unwrap();
    let dm = DynamicsModel::new(model, Some(&body), 9.80665, Default::default()).unwrap();
    Machine::with_dynamics(Cow::Borrowed(model), dm, None).unwrap()
}

fn options(n: usize, refine: bool) -> ScanOptions {
    ScanOptions {
        points_per_dof: n,
        refine,
        ..ScanOptions::default()
    }
}

/// The 3-point grid written out as six nested loops (independent of the scan's indexing).
fn every_pose(bounds: &[[f64; 2]; 6], free: &[bool; 6]) -> Vec<[f64; 6]> {
    let axis = |j: usize| -> Vec<f64> {
        let [lo, hi] = bounds[j];
        if free[j] {
            vec![lo, 0.5 * (lo + hi), hi]
        } else {
            vec![0.0]
        }
    };
    let mut poses = Vec::new();
    for a in axis(0) {
        for b in axis(1) {
            for c in axis(2) {
                for d in axis(3) {
                    for e in axis(4) {
                        for f in axis(5) {
                            poses.push([a, b, c, d, e, f]);
                        }
                    }
                }
            }
        }
    }
    poses
}

/// The worst condition number is the largest over the grid, found again by brute force with
/// the kinematics alone; refining never makes it better; workers change nothing.
#[test]
fn the_worst_is_the_worst() {
    let m = machine("hexapod-6x3", true);
    let o = options(3, false);
    let r = scan(&m, &o, &Workers::fixed(1), &Budget::unlimited()).unwrap();
    assert_eq!(
        r,
        scan(&m, &o, &Workers::fixed(3), &Budget::unlimited()).unwrap()
    );
    let free = m.platform.free_dofs();
    let mut kin = KinematicsData::new(&m.platform);
    let mut brute = 0.0f64;
    let poses = every_pose(&r.bounds, &free);
    for p in poses {
        let q = absolute(&m, &p);
        let motion = m.platform.at_rest(&q);
        kinematics::inverse(&m.platform, &motion, &mut kin);
        if m.platform
            .legs
            .iter()
            .zip(&kin.legs)
            .all(|(l, s)| l.within_stroke(s.length))
        {
            brute = brute.max(kinematics::condition_number(&m.platform, &motion, &mut kin));
        }
    }
    let kappa = r
        .worst
        .iter()
        .find(|w| w.metric == Metric::ConditionNumber)
        .unwrap();
    assert_eq!(kappa.value, brute);
    let refined = scan(
        &m,
        &options(3, true),
        &Workers::fixed(2),
        &Budget::unlimited(),
    )
    .unwrap();
    for (a, b) in refined.worst.iter().zip(&r.worst) {
        assert_eq!(a.metric, b.metric);
        let better = if matches!(
            a.metric,
            Metric::ForceAngleStability | Metric::NaturalFrequency
        ) {
            a.value > b.value
        } else {
            a.value < b.value
        };
        assert!(
            !better,
            "{:?}: refined {} against grid {}",
            a.metric, a.value, b.value
        );
    }
    assert!(r.reachable_poses <= r.grid_poses && r.grid_poses == 729);
    assert!(
        refined
            .worst
            .iter()
            .any(|w| w.metric == Metric::NaturalFrequency)
    );
}

/// A box inside the single-DOF limits passes on strokes; one beyond them finds unreachable
/// poses, and the force ratio of the top assembly on the 6x3 stays below its capacity.
#[test]
fn boxes_and_limits() {
    let m = machine("hexapod-6x3", true);
    let small = ScanOptions {
        bounds: Some([
            [-0.05, 0.05],
            [-0.05, 0.05],
            [-0.05, 0.05],
            [-1.0, 1.0],
            [-1.0, 1.0],
            [-1.0, 1.0],
        ]),
        ..options(2, false)
    };
    let r = scan(&m, &small, &Workers::fixed(1), &Budget::unlimited()).unwrap();
    assert_eq!(r.reachable_poses, r.grid_poses);
    assert!(r.pass, "{:?}", r.worst);
    let big = ScanOptions {
        bounds: Some([
            [-3.0, 3.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
        ]),
        ..options(5, false)
    };
    let r = scan(&m, &big, &Workers::fixed(1), &Budget::unlimited()).unwrap();
    assert!(r.reachable_poses < r.grid_poses, "{r:?}");
}
