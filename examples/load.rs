//! End-to-end latency of POST /v1/check over loopback for TC1 on the 6x3 preset, 60 s at
//! 1 kHz (60 001 sampled rows), sent as JSON rows and as CSV; prints median and p99.
//!
//! `cargo run --release --example load -- [--addr HOST:PORT] [--requests N]`
//! Without --addr it starts the service in this process (on its own runtime) on an ephemeral
//! loopback port. Requests are sequential: this measures latency, not throughput.

use std::time::{Duration, Instant};

use hexguard::service::api::{self, ServiceConfig};

#[path = "../benches/support/tc1.rs"]
mod tc1;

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
    let rows = tc1::rows();
    let (json, csv) = tc1::bodies(&rows);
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
        &format!("{base}?platform=hexapod-6x3&continues_motion=true"),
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
