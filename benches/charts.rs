//! Drawing the charts of a 60 001-sample check (TC2 on the 6x3 with its top assembly: 60 s at
//! 1 kHz, nine legs; issue 13's goal: the stroke chart under 20 ms). The check runs once; only
//! the drawing (decimation, plotting, SVG text) is timed.

use criterion::{Criterion, criterion_group, criterion_main};

use hexguard::service::chart::{self, ChartKind, CheckInput};
use hexguard::service::requests::{self, CallContext, CheckRequest};

fn charts(c: &mut Criterion) {
    let trajectory: serde_json::Value =
        serde_json::from_str(include_str!("../examples/tc2.json")).unwrap();
    let req: CheckRequest = serde_json::from_value(serde_json::json!({
        "platform": "hexapod-6x3", "trajectory": trajectory,
        "dynamics": {"payload": "6x3-top-assembly"}
    }))
    .unwrap();
    let checked = requests::check_with(&req, &CallContext::default(), true).unwrap();
    assert_eq!(
        checked.report.check.series.as_ref().unwrap().time_s.len(),
        60_001
    );
    let spectrum = hexguard::trajectory::spectrum::spectrum(&checked.trajectory);
    let input = CheckInput::of(&checked, spectrum.as_ref());
    let mut g = c.benchmark_group("charts_tc2_60001_samples");
    g.sample_size(20);
    for kind in [
        ChartKind::Strokes,
        ChartKind::Speeds,
        ChartKind::Forces,
        ChartKind::Tipover,
        ChartKind::Frequencies,
    ] {
        let bytes = chart::for_check(&input, kind, "chart").unwrap().svg.len();
        println!("{}: {bytes} bytes of SVG", kind.label());
        g.bench_function(kind.label(), |b| {
            b.iter(|| chart::for_check(&input, kind, "chart").unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, charts);
criterion_main!(benches);
