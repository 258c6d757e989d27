//! clarabel's cost per sample, as a distribution: the constrained force program solved with
//! clarabel (forced, even where the least-squares path would do) at every 10th sample of
//! TC1 for the 9-unknown 6x3 (driven pneumatics, top assembly), and along the reference circle
//! of the two-DOF platform (2 actuators with 1 kN boxes + 4 joint reactions). Prints median, p99 and max per
//! solve, and the same for the least-squares path, over several rounds.
//!
//! Then the cost of feasibility in the whole check (TC1, 60 s at 1 kHz): the check with
//! feasibility and the dynamic check alone, run alternately 15 times each so that both see
//! the same machine state; prints min and median of each and their ratio. And the same for the
//! payload hinges (the README's cabin example, without and with its hinges).

use std::time::Instant;

use hexguard::analysis::check::{self, CheckOptions};
use hexguard::description::TrajectoryInput;
use hexguard::model::Platform;
use hexguard::model::kinematics::{self, KinematicsData};
use hexguard::model::presets;
use hexguard::physics::dynamics::{self, DynamicsData, DynamicsModel, STANDARD_GRAVITY};
use hexguard::trajectory::{Trajectory, TrajectoryLimits};

#[path = "support/fixtures.rs"]
mod fixtures;

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn report(label: &str, mut us: Vec<f64>) {
    us.sort_by(f64::total_cmp);
    println!(
        "{label:<58} n = {:>6}  median {:>7.2} us  p99 {:>7.2} us  max {:>8.2} us",
        us.len(),
        quantile(&us, 0.5),
        quantile(&us, 0.99),
        us[us.len() - 1]
    );
}

fn run(label: &str, platform: &Platform, dm: &DynamicsModel, tr: &Trajectory, stride: usize) {
    let mut kin = KinematicsData::new(platform);
    let mut out = DynamicsData::new(platform, dm);
    let (mut solver, mut direct, mut iters) = (Vec::new(), Vec::new(), 0u64);
    for round in 0..3 {
        for i in (0..tr.len()).step_by(stride) {
            let m = platform.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
            kinematics::inverse(platform, &m, &mut kin);
            let t = Instant::now();
            dynamics::inverse(platform, dm, &m, &kin, &mut out).unwrap();
            let o = dynamics::distribute(platform, dm, &kin, &mut out);
            let ls = t.elapsed().as_secs_f64() * 1e6;
            let t = Instant::now();
            let c = out.program.solve_constrained(&dm.program);
            let cl = t.elapsed().as_secs_f64() * 1e6;
            assert!(c.status.feasible(), "{label}: {c:?} (least squares {o:?})");
            if round > 0 {
                direct.push(ls);
                solver.push(cl);
                iters += u64::from(c.iterations);
            }
        }
    }
    report(&format!("{label}: clarabel"), solver.clone());
    report(
        &format!("{label}: inverse dynamics + direct/least squares"),
        direct,
    );
    println!(
        "{label:<58} mean clarabel iterations {:.1}",
        iters as f64 / solver.len() as f64
    );
}

/// Times `runs[0]` and `runs[1]` alternately, `rounds` times each, so both see the same
/// machine state; sorted times (ms) of each.
fn alternate(rounds: usize, runs: [&dyn Fn(); 2]) -> [Vec<f64>; 2] {
    let mut t = [Vec::new(), Vec::new()];
    for _ in 0..rounds {
        for (k, run) in runs.iter().enumerate() {
            let s = Instant::now();
            run();
            t[k].push(s.elapsed().as_secs_f64() * 1e3);
        }
    }
    for v in &mut t {
        v.sort_by(f64::total_cmp);
    }
    t
}

fn ratio(name: &str, rounds: usize) {
    let p = presets::get(name).unwrap();
    let machine = fixtures::loaded(p, fixtures::top_assembly(p));
    let (tr, unit) = fixtures::tc1_on(p);
    let run = |feasibility: bool| {
        let o = CheckOptions {
            feasibility,
            ..CheckOptions::default()
        };
        let r = check::run(&machine, &tr, &o, unit, &Default::default()).unwrap();
        std::hint::black_box(r);
    };
    let t = alternate(rounds, [&|| run(false), &|| run(true)]);
    let mid = rounds / 2;
    println!(
        "{name:<32} dynamic only / with feasibility: min {:.1} / {:.1} ms (x{:.2}), median {:.1} / {:.1} ms (x{:.2})",
        t[0][0],
        t[1][0],
        t[1][0] / t[0][0],
        t[0][mid],
        t[1][mid],
        t[1][mid] / t[0][mid]
    );
}

/// The payload hinges in the check: the cabin example (20 s at 1 kHz) on the flight
/// simulator with feasibility, without and with its three resting hinges, alternately.
fn hinges_ratio(rounds: usize) {
    let p = presets::get("flight-simulator").unwrap();
    let body = fixtures::payload("flight-simulator-cabin");
    let dm = DynamicsModel::new(p, Some(&body), STANDARD_GRAVITY, Default::default()).unwrap();
    let hinges = hexguard::physics::hinges::HingeModel::new(
        &hexguard::model::presets::payloads::get("flight-simulator-cabin")
            .unwrap()
            .hinges,
        &body,
        "hinges",
    )
    .unwrap();
    let input: TrajectoryInput = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/cabin-heave-pitch.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let tr = Trajectory::from_input(&input, p, &TrajectoryLimits::default()).unwrap();
    let bare = fixtures::loaded(p, dm);
    let hinged = hexguard::physics::machine::Machine {
        hinges: Some(hinges),
        ..bare.clone()
    };
    let run = |machine: &hexguard::physics::machine::Machine| {
        let r = check::run(
            machine,
            &tr,
            &CheckOptions::default(),
            input.angle_unit,
            &Default::default(),
        )
        .unwrap();
        std::hint::black_box(r);
    };
    let t = alternate(rounds, [&|| run(&bare), &|| run(&hinged)]);
    println!(
        "{:<32} without / with 3 resting hinges: min {:.1} / {:.1} ms (x{:.2}) for {} samples",
        "flight-simulator cabin",
        t[0][0],
        t[1][0],
        t[1][0] / t[0][0],
        tr.len()
    );
}

fn main() {
    // `cargo test --benches` runs this with `--bench` absent: keep it quick then.
    let quick = !std::env::args().any(|a| a == "--bench");
    let stride = if quick { 1000 } else { 10 };
    let six = presets::get("hexapod-6x3-driven-pneumatics").unwrap();
    let dm = fixtures::top_assembly(six);
    let (tr, _) = fixtures::tc1_on(six);
    run(
        "6x3 driven pneumatics, 9 unknowns, TC1",
        six,
        &dm,
        &tr,
        stride,
    );

    // The paper gives no actuator force limits; 1 kN each makes the program's boxes real.
    let mut d = presets::description("two-dof-universal").unwrap();
    for l in &mut d.legs {
        l.actuator = Some(hexguard::description::ActuatorDescription::Given {
            max_push_n: 1000.0,
            max_pull_n: 1000.0,
        });
    }
    let two = &Platform::from_description(&d).unwrap();
    let load = fixtures::payload("two-dof-load");
    let dm = DynamicsModel::new(two, Some(&load), STANDARD_GRAVITY, Default::default()).unwrap();
    let input: TrajectoryInput = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/two-dof-circle.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let tr = Trajectory::from_input(&input, two, &TrajectoryLimits::default()).unwrap();
    run(
        "two-DOF, 2 actuators + 4 reactions, circle",
        two,
        &dm,
        &tr,
        stride.min(10),
    );

    let rounds = if quick { 1 } else { 15 };
    ratio("hexapod-6x3", rounds);
    ratio("hexapod-6x3-driven-pneumatics", rounds);
    hinges_ratio(rounds);
}
