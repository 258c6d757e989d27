//! Issue 4's performance targets, on one core:
//! - the full check with feasibility against the dynamic check alone (forces by the direct or
//!   least-squares path, no capacities enforced), TC1 60 s at 1 kHz, on the square 6x3 and on
//!   the redundant 6x3 with driven pneumatics (9 unknowns); target <= 1.5x;
//! - the same where a capacity is active at every sample (clarabel every sample); target
//!   <= 60 us per sample;
//! - a 72-direction tip-over sweep; target < 200 ms.
//!
//! The per-solve latency distribution (median, p99) is `benches/solver_latency.rs`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hexguard::analysis::check::{self, CheckOptions, RunLimits};
use hexguard::analysis::tipover::{self, TipoverOptions};
use hexguard::model::presets;
use hexguard::physics::dynamics::{DynamicsModel, STANDARD_GRAVITY};
use hexguard::physics::hinges::HingeModel;

#[path = "support/fixtures.rs"]
mod fixtures;

fn checks(c: &mut Criterion) {
    let plain = CheckOptions {
        feasibility: false,
        ..CheckOptions::default()
    };
    let full = CheckOptions::default();
    let square = presets::get("hexapod-6x3").unwrap();
    let redundant = presets::get("hexapod-6x3-driven-pneumatics").unwrap();
    let active = fixtures::pull_only_pneumatics();
    for (label, platform, cases) in [
        (
            "square_6x3",
            square,
            vec![("dynamic_only", &plain), ("with_feasibility", &full)],
        ),
        (
            "redundant_6x3_9_unknowns",
            redundant,
            vec![("dynamic_only", &plain), ("with_feasibility", &full)],
        ),
        (
            "active_every_sample_6x3_9_unknowns",
            &active,
            vec![("with_feasibility", &full)],
        ),
    ] {
        let machine = fixtures::loaded(platform, fixtures::top_assembly(platform));
        let (tr, unit) = fixtures::tc1_on(platform);
        let mut g = c.benchmark_group(format!("feasibility_check_tc1_60s_1khz/{label}"));
        g.throughput(Throughput::Elements(tr.len() as u64));
        g.sample_size(10);
        for (name, opts) in cases {
            g.bench_function(name, |b| {
                b.iter(|| {
                    let r = check::run(&machine, &tr, opts, unit, &RunLimits::default()).unwrap();
                    assert_eq!(r.samples, 60_001);
                    r
                })
            });
        }
        g.finish();
    }
}

fn sweeps(c: &mut Criterion) {
    let mut g = c.benchmark_group("tipover_sweep_72_directions");
    g.sample_size(10);
    let fs = presets::get("flight-simulator").unwrap();
    let cabin_body = fixtures::payload("flight-simulator-cabin");
    let cabin =
        DynamicsModel::new(fs, Some(&cabin_body), STANDARD_GRAVITY, Default::default()).unwrap();
    let hinges = HingeModel::new(
        &hexguard::model::presets::payloads::get("flight-simulator-cabin")
            .unwrap()
            .hinges,
        &cabin_body,
        "hinges",
    )
    .unwrap();
    let cabin = hexguard::physics::machine::Machine {
        hinges: Some(hinges),
        ..fixtures::loaded(fs, cabin)
    };
    let six = presets::get("hexapod-6x3").unwrap();
    let top = fixtures::loaded(six, fixtures::top_assembly(six));
    let options = TipoverOptions::default();
    let budget = hexguard::ground::budget::Budget::unlimited();
    g.bench_function("flight_simulator_cabin_on_3_resting_hinges", |b| {
        b.iter(|| tipover::limits(&cabin, &options, &budget).unwrap())
    });
    g.bench_function("hexapod_6x3_top_assembly", |b| {
        b.iter(|| tipover::limits(&top, &options, &budget).unwrap())
    });
    g.finish();
}

criterion_group!(benches, checks, sweeps);
criterion_main!(benches);
