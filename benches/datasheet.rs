//! The datasheet calls and the advice on one and two workers (issue 11's goals):
//! - the envelope table of the 6x3 preset with its payload (excursions, rates and force
//!   accelerations per DOF), and the whole default envelope (with the 12-point chart and
//!   three polygons), under 100 ms;
//! - the natural frequencies of one pose, under 5 us;
//! - the workspace scan at its default resolution on 2 workers, under 5 s;
//! - the advice on TC2 with the 6x3 top assembly, and on a faster heave that only rate
//!   limits stop, 1 worker against 2 (the answers are compared before timing).

use criterion::{Criterion, criterion_group, criterion_main};

use hexguard::ground::workers::Workers;
use hexguard::model::presets;
use hexguard::physics::dynamics::DynamicsModel;
use hexguard::physics::frequencies::Modal;
use hexguard::service::requests::{self, CallContext, CheckRequest, EnvelopeRequest, ScanRequest};

fn limits(workers: usize) -> CallContext {
    CallContext {
        workers: Workers::fixed(workers),
        ..CallContext::default()
    }
}

fn envelope(c: &mut Criterion) {
    let mut g = c.benchmark_group("envelope_6x3_payload");
    g.sample_size(20);
    let table: EnvelopeRequest = serde_json::from_value(serde_json::json!({
        "platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "envelope": {"frequencies_hz": [], "pairs": []}
    }))
    .unwrap();
    let full: EnvelopeRequest = serde_json::from_value(serde_json::json!({
        "platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}
    }))
    .unwrap();
    for workers in [1, 2] {
        let l = limits(workers);
        g.bench_function(format!("table_{workers}_workers"), |b| {
            b.iter(|| requests::envelope(&table, &l).unwrap())
        });
        g.bench_function(format!("full_default_{workers}_workers"), |b| {
            b.iter(|| requests::envelope(&full, &l).unwrap())
        });
    }
    g.finish();
}

fn frequencies(c: &mut Criterion) {
    let mut g = c.benchmark_group("frequencies_per_pose");
    for name in ["hydraulic-natural-frequency", "hexapod-6x3"] {
        let model = presets::get(name).unwrap();
        let payload = (name == "hexapod-6x3").then(|| {
            let d = &presets::payloads::get("6x3-top-assembly").unwrap().body;
            hexguard::model::Body::from_description(d, "payload").unwrap()
        });
        let dm = DynamicsModel::new(model, payload.as_ref(), 9.80665, Default::default()).unwrap();
        let (modal, mut data) = Modal::new(model, &dm).unwrap();
        let mut q = model.neutral;
        q[2] += 0.05;
        g.bench_function(name, |b| b.iter(|| modal.modes(&q, &mut data).unwrap()));
    }
    g.finish();
}

fn scan(c: &mut Criterion) {
    let mut g = c.benchmark_group("scan_6x3_payload_default");
    g.sample_size(10);
    let req: ScanRequest = serde_json::from_value(serde_json::json!({
        "platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}
    }))
    .unwrap();
    for workers in [1, 2] {
        let l = limits(workers);
        g.bench_function(format!("{workers}_workers"), |b| {
            b.iter(|| requests::workspace_scan(&req, &l).unwrap())
        });
    }
    g.finish();
}

fn advice(c: &mut Criterion) {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tc2.json")).unwrap();
    let tc2: serde_json::Value = serde_json::from_str(&text).unwrap();
    // TC2 breaks a stroke margin (no time stretch can help, so none is checked); a faster,
    // smaller heave breaks only rate limits, so the stretch search runs too.
    let fast = serde_json::json!({"analytic": {"duration_s": 60, "sample_rate_hz": 1000,
        "soft_start": {"duration_s": 5, "shape": "linear"},
        "heave": {"sinusoids": [{"amplitude": 0.3, "omega_rad_s": 6.0, "phase": 0}]}}});
    let mut g = c.benchmark_group("advice_6x3_payload");
    g.sample_size(10);
    for (name, trajectory) in [("tc2", tc2), ("fast_heave", fast)] {
        let req: CheckRequest = serde_json::from_value(serde_json::json!({
            "platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
            "trajectory": trajectory
        }))
        .unwrap();
        let one = requests::check(&req, &limits(1)).unwrap();
        let two = requests::check(&req, &limits(2)).unwrap();
        let advice = one.advice.as_ref().expect("it fails and gets advice");
        eprintln!("{name}: {} checks; {}", advice.checks_run, advice.summary);
        assert_eq!(
            one.advice, two.advice,
            "the advice does not depend on the workers"
        );
        for workers in [1, 2] {
            let l = limits(workers);
            g.bench_function(format!("{name}_{workers}_workers"), |b| {
                b.iter(|| requests::check(&req, &l).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, envelope, frequencies, scan, advice);
criterion_main!(benches);
