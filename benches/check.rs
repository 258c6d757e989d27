//! Throughput of the kinematic check: the 6x3 preset (9 legs) over TC1, 60 s at 1 kHz
//! (60 001 samples), in samples per second on one core. The trajectory is sampled once
//! outside the timed loop; a second benchmark times sampling plus check, as a request does.
//! `check` includes the search between samples (the default); `samples_only` is the same
//! check without it, the baseline of the certification's cost; `check_in_tube` adds a
//! 3 mm / 0.05 deg tolerance tube to `check`; `check_with_forces_2_workers` runs the search
//! on a second worker beside the samples' forces, `check_2_workers` the second part of a
//! kinematic check's search beside the samples.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::borrow::Cow;

use hexguard::analysis::check::{self, CheckOptions, RunLimits};
use hexguard::model::presets;
use hexguard::physics::machine::Machine;
use hexguard::trajectory::{Trajectory, TrajectoryLimits};

#[path = "support/tc1.rs"]
mod tc1;

fn bench(c: &mut Criterion) {
    let model = presets::get("hexapod-6x3").unwrap();
    let input = tc1::input();
    let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
    let options = CheckOptions::default();
    let kinematic = Machine::kinematic(Cow::Borrowed(model));
    let mut g = c.benchmark_group("kinematic_check_6x3_tc1_60s_1khz");
    g.throughput(Throughput::Elements(tr.len() as u64));
    g.sample_size(30);
    g.bench_function("check", |b| {
        b.iter(|| {
            let r = check::run(
                &kinematic,
                &tr,
                &options,
                input.angle_unit,
                &RunLimits::default(),
            )
            .unwrap();
            assert_eq!(r.samples, 60_001);
            r
        })
    });
    // The same on two workers: the search's second part beside the samples.
    let two = RunLimits {
        workers: hexguard::ground::workers::Workers::fixed(2),
        ..RunLimits::default()
    };
    g.bench_function("check_2_workers", |b| {
        b.iter(|| check::run(&kinematic, &tr, &options, input.angle_unit, &two).unwrap())
    });
    let samples_only = CheckOptions {
        between_samples: false,
        ..CheckOptions::default()
    };
    g.bench_function("samples_only", |b| {
        b.iter(|| {
            let r = check::run(
                &kinematic,
                &tr,
                &samples_only,
                input.angle_unit,
                &RunLimits::default(),
            )
            .unwrap();
            assert_eq!(r.coverage.level, check::between::CoverageLevel::Samples);
            r
        })
    });
    // The tolerance tube of the README (3 mm, 0.05 deg): the same check, every leg quantity
    // widened at every sample and in every enclosure.
    let tube = CheckOptions {
        tracking_error: Some(check::tube::TrackingError {
            position_m: Some(0.003),
            angle_deg: Some(0.05),
            ..Default::default()
        }),
        ..CheckOptions::default()
    };
    g.bench_function("check_in_tube", |b| {
        b.iter(|| {
            let r = check::run(
                &kinematic,
                &tr,
                &tube,
                input.angle_unit,
                &RunLimits::default(),
            )
            .unwrap();
            assert!(r.tube.is_some());
            r
        })
    });
    g.bench_function("sample_and_check", |b| {
        b.iter(|| {
            let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
            check::run(
                &kinematic,
                &tr,
                &options,
                input.angle_unit,
                &RunLimits::default(),
            )
            .unwrap()
        })
    });
    g.finish();

    // The dynamic check: two-body legs, three gas springs on one reservoir, the 33 870 kg
    // top assembly; per sample the 6x6 force system is solved.
    let body = hexguard::model::Body::from_description(
        &hexguard::model::presets::payloads::get("6x3-top-assembly")
            .unwrap()
            .body,
        "payload",
    )
    .unwrap();
    let dm = hexguard::physics::dynamics::DynamicsModel::new(
        model,
        Some(&body),
        hexguard::physics::dynamics::STANDARD_GRAVITY,
        Default::default(),
    )
    .unwrap();
    let loaded = Machine::with_dynamics(Cow::Borrowed(model), dm, None).unwrap();
    let mut g = c.benchmark_group("dynamic_check_6x3_tc1_60s_1khz");
    g.throughput(Throughput::Elements(tr.len() as u64));
    g.sample_size(30);
    let forces_only = CheckOptions {
        feasibility: false,
        ..CheckOptions::default()
    };
    // Forces only; with capacities enforced it is `benches/feasibility.rs`.
    g.bench_function("check_with_forces", |b| {
        b.iter(|| {
            let r = check::run(
                &loaded,
                &tr,
                &forces_only,
                input.angle_unit,
                &RunLimits::default(),
            )
            .unwrap();
            assert!(r.dynamics.is_some());
            r
        })
    });
    // The same with the search between samples on a second worker beside the forces.
    let two = RunLimits {
        workers: hexguard::ground::workers::Workers::fixed(2),
        ..RunLimits::default()
    };
    g.bench_function("check_with_forces_2_workers", |b| {
        b.iter(|| check::run(&loaded, &tr, &forces_only, input.angle_unit, &two).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);

/// The request path: parsing the 60 001 TC1 rows as JSON and as CSV, turning them into a
/// trajectory (offsets to absolute, smooth or three-point derivatives), and checking it.
fn bench_parse(c: &mut Criterion) {
    use hexguard::service::requests::CheckRequest;
    let model = presets::get("hexapod-6x3").unwrap();
    let rows = tc1::rows();
    let (json, csv) = tc1::bodies(&rows);
    let mut g = c.benchmark_group("request_tc1_60001_rows");
    g.throughput(Throughput::Elements(rows.len() as u64));
    g.sample_size(20);
    g.bench_function("parse_json", |b| {
        b.iter(|| serde_json::from_str::<CheckRequest>(&json).unwrap())
    });
    g.bench_function("parse_csv", |b| {
        b.iter(|| {
            hexguard::trajectory::csv::parse(
                csv.as_bytes(),
                &TrajectoryLimits::default(),
                &Default::default(),
            )
            .unwrap()
        })
    });
    let req: CheckRequest = serde_json::from_str(&json).unwrap();
    // The default: smooth derivatives (adaptive local quartic fits, three windows a sample).
    g.bench_function("build_trajectory", |b| {
        b.iter(|| {
            Trajectory::from_input(&req.trajectory, model, &TrajectoryLimits::default()).unwrap()
        })
    });
    let mut three = req.trajectory.clone();
    three.derivatives.method = hexguard::description::DerivativeMethod::ThreePoint;
    g.bench_function("build_trajectory_three_point", |b| {
        b.iter(|| Trajectory::from_input(&three, model, &TrajectoryLimits::default()).unwrap())
    });
    // The check of the built rows: smooth derivatives, the search between samples over the
    // rate Hermite interpolant.
    let tr = Trajectory::from_input(&req.trajectory, model, &TrajectoryLimits::default()).unwrap();
    let kinematic = Machine::kinematic(Cow::Borrowed(model));
    g.bench_function("check_rows", |b| {
        b.iter(|| {
            let options = CheckOptions::default();
            check::run(
                &kinematic,
                &tr,
                &options,
                req.trajectory.angle_unit,
                &RunLimits::default(),
            )
            .unwrap()
        })
    });
    let two = RunLimits {
        workers: hexguard::ground::workers::Workers::fixed(2),
        ..RunLimits::default()
    };
    g.bench_function("check_rows_2_workers", |b| {
        b.iter(|| {
            let options = CheckOptions::default();
            check::run(&kinematic, &tr, &options, req.trajectory.angle_unit, &two).unwrap()
        })
    });
    g.finish();
}

criterion_group!(parse, bench_parse);
criterion_main!(benches, parse);
