//! End-to-end latency of POST /v1/check over loopback for TC1 on the 6x3 preset, 60 s at
//! 1 kHz (60 001 sampled rows), sent as JSON rows and as CSV; prints median and p99.
//!
//! `cargo run --release --example load -- [--addr HOST:PORT] [--requests N]`
//! Without --addr it starts the service in this process (on its own runtime) on an ephemeral
//! loopback port. Requests are sequential: this measures latency, not throughput.

use std::time::{Duration, Instant};

use hexguard::api::{self, ServiceConfig};
use hexguard::presets;
use hexguard::trajectory::{Trajectory, TrajectoryInput, TrajectoryLimits};

fn tc1_rows() -> Vec<[f64; 7]> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tc1.json")).unwrap();
    let input: TrajectoryInput = serde_json::from_str(&text).unwrap();
    let model = presets::get("hexapod-6x3").unwrap();
    let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
    (0..tr.len())
        .map(|i| {
            let q = tr.q[i];
            let n = model.neutral;
            let mut r = [tr.time_s[i], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            for k in 0..6 {
                let off = q[k] - n[k];
                r[k + 1] = if k >= 3 { off.to_degrees() } else { off };
            }
            r
        })
        .collect()
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i]
}

async fn measure(
    client: &reqwest::Client,
    url: &str,
    body: &str,
    ct: &str,
    n: usize,
) -> (Duration, Duration, usize) {
    let mut times = Vec::with_capacity(n);
    let mut bytes = 0;
    for i in 0..n + 3 {
        let t0 = Instant::now();
        let res = client
            .post(url)
            .header("content-type", ct)
            .body(body.to_string())
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200, "{}", res.text().await.unwrap());
        bytes = res.bytes().await.unwrap().len();
        if i >= 3 {
            times.push(t0.elapsed()); // the first three warm up
        }
    }
    times.sort();
    (percentile(&times, 0.5), percentile(&times, 0.99), bytes)
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let n: usize = arg("--requests").map_or(40, |s| s.parse().expect("--requests N"));
    let addr = match arg("--addr") {
        Some(a) => a,
        None => {
            if std::env::var_os("RUST_LOG").is_some() {
                tracing_subscriber::fmt()
                    .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
                    .init();
            }
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let rt = tokio::runtime::Runtime::new().unwrap();
                rt.block_on(async move {
                    let l = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
                    tx.send(l.local_addr().unwrap().to_string()).unwrap();
                    api::serve_on(l, &ServiceConfig::default(), std::future::pending())
                        .await
                        .unwrap();
                });
            });
            rx.recv().unwrap()
        }
    };
    let rows = tc1_rows();
    let json =
        serde_json::json!({"platform": "hexapod-6x3", "trajectory": {"rows": rows}}).to_string();
    let mut csv = String::from("t,surge,sway,heave,roll,pitch,yaw\n");
    for r in &rows {
        csv.push_str(
            &r.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(","),
        );
        csv.push('\n');
    }
    let client = reqwest::Client::new();
    println!(
        "POST /v1/check, hexapod-6x3, TC1 60 s at 1 kHz ({} rows), {n} sequential requests each",
        rows.len()
    );
    let base = format!("http://{addr}/v1/check");
    let (m, p, b) = measure(&client, &base, &json, "application/json", n).await;
    println!(
        "json: body {:.2} MB, report {b} B: median {:.1} ms, p99 {:.1} ms",
        json.len() as f64 / 1e6,
        ms(m),
        ms(p)
    );
    let (m, p, b) = measure(
        &client,
        &format!("{base}?platform=hexapod-6x3"),
        &csv,
        "text/csv",
        n,
    )
    .await;
    println!(
        "csv:  body {:.2} MB, report {b} B: median {:.1} ms, p99 {:.1} ms",
        csv.len() as f64 / 1e6,
        ms(m),
        ms(p)
    );
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
