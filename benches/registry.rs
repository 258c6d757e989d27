//! What the database adds to a call (issue 12's goals): writing the record of a 60 001-sample
//! check on SQLite (under 2 ms), and resolving a registered platform by name, a fixed
//! revision from the cache and the latest through one indexed query (under 100 us cached).

use criterion::{Criterion, criterion_group, criterion_main};

use hexguard::service::requests::{self, CallContext, CheckRequest, Services};
use hexguard::service::store::{Kind, Store};
use hexguard::service::store_services::StoreServices;

fn bench(c: &mut Criterion) {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let dir = std::env::temp_dir().join(format!("hexguard-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let url = format!("sqlite://{}", dir.join("bench.db").display());
    let store = rt.block_on(Store::open(&url, 4)).unwrap();
    let services = StoreServices::new(store.clone(), rt.handle().clone());

    let tc1: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tc1.json"))
            .unwrap(),
    )
    .unwrap();
    let req: CheckRequest =
        serde_json::from_value(serde_json::json!({"platform": "hexapod-6x3", "trajectory": tc1}))
            .unwrap();
    let limits = CallContext::default();
    let report = requests::check(&req, &limits).unwrap();
    assert_eq!(report.check.samples, 60_001);
    let mut g = c.benchmark_group("registry");
    g.bench_function("record_of_a_60001_sample_check_sqlite", |b| {
        b.iter(|| {
            services
                .record(requests::record_of(&req, &report, &limits, None))
                .unwrap()
        })
    });

    let p = hexguard::model::presets::get("flight-simulator").unwrap();
    let mut d = p.description.clone();
    d.name = "bay-3".into();
    let text = serde_json::to_string(&d).unwrap();
    let sha = requests::description_sha256(&d);
    rt.block_on(store.put(Kind::Platform, "bay-3", &text, &sha, None))
        .unwrap();
    services
        .platform("bay-3", Some(1))
        .unwrap()
        .expect("registered");
    g.bench_function("platform_fixed_revision_cached", |b| {
        b.iter(|| services.platform("bay-3", Some(1)).unwrap().unwrap())
    });
    g.bench_function("platform_latest_one_query_then_cache", |b| {
        b.iter(|| services.platform("bay-3", None).unwrap().unwrap())
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
