//! No caller starves another, and bounds hold before work starts, against the real server:
//! a job keeps to its share of the CPU workers in every phase, the queue of waiting
//! requests is counted back to zero however its requests end, a replica whose workers are
//! busy keeps the jobs it claimed, forms take `--max-body-bytes`, and a job is refused
//! before it is accepted when a synchronous check would be.

mod common;

use std::time::{Duration, Instant};

use common::{Http, Server};
use hexguard::service::api::ServiceConfig;
use serde_json::{Value, json};

fn http(base: &str) -> Http {
    Http {
        base: base.to_string(),
        token: None,
    }
}

/// A check that fails (stroke and speed) with forces, so its advice runs many whole
/// checks on every worker it may take: over 10 s of work at 120 s, in a release build too.
fn long_failing_check(duration_s: f64) -> Value {
    json!({
        "platform": "hexapod-6x3-driven-pneumatics",
        "dynamics": {"payload": "6x3-top-assembly"},
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": duration_s, "sample_rate_hz": 500,
            "heave": {"sinusoids": [{"amplitude": 0.5, "frequency_hz": 0.5}]},
            "pitch": {"sinusoids": [{"amplitude": 20, "frequency_hz": 0.3}]}}}
    })
}

/// Three rows: a check that takes microseconds once it has a worker.
fn tiny_check() -> Value {
    json!({"platform": "hexapod-6x3", "trajectory": {"rows": [
        [0.0, 0, 0, 0, 0, 0, 0], [0.01, 0, 0, 0.0001, 0, 0, 0], [0.02, 0, 0, 0.0002, 0, 0, 0]]}})
}

async fn job_state(h: &Http, id: &str) -> Value {
    h.get(&format!("/v1/checks/{id}")).await.1
}

async fn wait_final(h: &Http, id: &str, within: Duration) -> Value {
    let end = Instant::now() + within;
    loop {
        let j = job_state(h, id).await;
        if ["done", "failed", "cancelled"].contains(&j["state"].as_str().unwrap_or("")) {
            return j;
        }
        assert!(Instant::now() < end, "job {id} still {j}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_job_keeps_to_its_share_of_the_workers() {
    let s = Server::start(ServiceConfig {
        cpu_workers: 2,
        ..Default::default()
    })
    .await;
    let h = http(&s.base);
    let (status, job, _) = h.post("/v1/checks", long_failing_check(120.0)).await;
    assert_eq!(status, 202, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    let end = Instant::now() + Duration::from_secs(12);
    let (mut most_busy, mut slowest, mut rounds) = (0, Duration::ZERO, 0);
    while Instant::now() < end {
        let (_, ready) = h.get("/readyz").await;
        most_busy = most_busy.max(ready["cpu_busy"].as_u64().unwrap());
        let t = Instant::now();
        let (status, report, _) = h.post("/v1/check", tiny_check()).await;
        assert_eq!(status, 200, "{report}");
        slowest = slowest.max(t.elapsed());
        rounds += 1;
        if job_state(&h, &id).await["state"] != "running" && rounds > 5 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let (_, after) = h.delete(&format!("/v1/checks/{id}")).await;
    assert!(
        rounds > 20,
        "the job ran long enough to watch ({rounds} rounds): {after}"
    );
    assert!(most_busy <= 1, "the job held {most_busy} of 2 workers");
    // A worker was free for every synchronous check (the bound is the issue's; a check
    // that waited for the job would take seconds).
    assert!(
        slowest < Duration::from_secs(1),
        "a 3-row check took {slowest:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_waiting_count_returns_to_zero_however_requests_end() {
    let s = Server::start(ServiceConfig {
        cpu_workers: 1,
        request_timeout: Duration::from_secs(1),
        ..Default::default()
    })
    .await;
    // With forces: a good fraction of a second each, twenty of them for one worker.
    let mut heavy: Value =
        serde_json::from_str(&common::heave_request("flight-simulator", 0.1, 60.0)).unwrap();
    heavy["dynamics"] = json!({"payload": "flight-simulator-cabin"});
    let heavy = heavy.to_string();
    let mut calls = Vec::new();
    for i in 0..40u64 {
        let (url, body) = (s.url("/v1/check"), heavy.clone());
        calls.push(tokio::spawn(async move {
            // Half wait for their answer (most get 503); half hang up after 10 to 500 ms.
            let mut c = reqwest::Client::builder();
            if i % 2 == 1 {
                c = c.timeout(Duration::from_millis(10 + (i * 37) % 490));
            }
            let sent = c
                .build()
                .unwrap()
                .post(url)
                .header("content-type", "application/json")
                .body(body)
                .send()
                .await;
            sent.map(|r| r.status().as_u16()).ok()
        }));
    }
    let mut answered = Vec::new();
    for c in calls {
        answered.extend(c.await.unwrap());
    }
    assert!(answered.contains(&503), "an overload: {answered:?}");
    let h = http(&s.base);
    let end = Instant::now() + Duration::from_secs(10);
    loop {
        let (_, r) = h.get("/readyz").await;
        if r["waiting"] == 0 && r["cpu_busy"] == 0 {
            assert_eq!(r["status"], "ready", "{r}");
            break;
        }
        assert!(Instant::now() < end, "the queue is not counted back: {r}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_busy_replica_keeps_the_job_it_claimed() {
    let dir = std::env::temp_dir().join(format!("hexguard-busy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let replica = |name: &str| ServiceConfig {
        database: Some(format!("sqlite://{}/x.db", dir.display())),
        cpu_workers: 1,
        job_lease: Duration::from_secs(2),
        request_timeout: Duration::from_secs(8),
        replica: Some(name.to_string()),
        ..Default::default()
    };
    let a = Server::start(replica("busy")).await;
    let h = http(&a.base);
    // Its one worker busy for 8 s (the request's budget) with a check that does not end.
    let occupy = {
        let h = http(&a.base);
        tokio::spawn(async move {
            let (status, body, _) = h.post("/v1/check", long_failing_check(120.0)).await;
            (status, body["advice"]["status"].clone())
        })
    };
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (status, job, _) = h.post("/v1/checks", tiny_check()).await;
    assert_eq!(status, 202, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    let end = Instant::now() + Duration::from_secs(5);
    while job_state(&h, &id).await["state"] == "queued" {
        assert!(Instant::now() < end, "never claimed");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // An idle replica on the same database, ready to take back a lease that runs out.
    let b = Server::start(replica("idle")).await;
    let done = wait_final(&h, &id, Duration::from_secs(30)).await;
    // It ran into a deadline either way: the check's own (503), or, when the verdict was in
    // first, the advice's share of what was left (a FAIL with the advice incomplete).
    let (status, advice) = occupy.await.unwrap();
    assert!(
        status == 503 || (status == 200 && advice == "incomplete"),
        "the occupying check ran out of time: {status} {advice}"
    );
    assert_eq!(done["state"], "done", "{done}");
    assert_eq!(
        done["attempts"], 1,
        "run once, by the replica that claimed it: {done}"
    );
    assert!(
        done["replica"].as_str().unwrap().starts_with("busy-"),
        "{done}"
    );
    drop(b);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A console export of `rows` samples at 1 kHz as CSV (about 60 bytes a row).
fn export(rows: usize) -> String {
    let mut csv = String::from("t,surge,sway,heave,roll,pitch,yaw\n");
    for i in 0..rows {
        let t = i as f64 / 1000.0;
        // From rest: 1 - cos starts with zero rate.
        let z = 0.05 * (1.0 - (t * 0.5).cos());
        csv.push_str(&format!(
            "{t:.3},0.000000,0.000000,{z:.6},0.000000,0.000000,0.000000\n"
        ));
    }
    csv
}

async fn send_form(base: &str, csv: &str) -> (u16, Value) {
    use reqwest::multipart::{Form, Part};
    let form = Form::new().text("platform", "hexapod-6x3").part(
        "trajectory",
        Part::text(csv.to_string()).file_name("console.csv"),
    );
    let res = common::client()
        .post(format!("{base}/v1/check"))
        .multipart(form)
        .send()
        .await
        .unwrap();
    let status = res.status().as_u16();
    (
        status,
        serde_json::from_str(&res.text().await.unwrap()).unwrap_or_default(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn forms_take_the_body_limit() {
    let csv = export(170_000);
    assert!(csv.len() > 10_000_000, "{} bytes", csv.len());
    let s = Server::default().await;
    let (status, report) = send_form(&s.base, &csv).await;
    assert_eq!(status, 200, "{report}");
    assert_eq!(report["samples"], 170_000);
    let small = Server::start(ServiceConfig {
        max_body_bytes: 8 << 20,
        ..Default::default()
    })
    .await;
    let answer = declare_form(&small.base, csv.len() + 200).await;
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer}");
    assert!(answer.contains("problems/too-large"), "{answer}");
}

/// Send only the head (and the first bytes) of a form whose `Content-Length` says `length`,
/// and read the answer: a server that refuses the declared size answers before the body
/// (a client still sending 10 MB would see its pipe break, not the answer).
async fn declare_form(base: &str, length: usize) -> String {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let addr = base.trim_start_matches("http://");
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    let head = format!(
        "POST /v1/check HTTP/1.1\r\nHost: {addr}\r\nContent-Type: multipart/form-data; \
         boundary=x\r\nContent-Length: {length}\r\nConnection: close\r\n\r\n--x\r\n"
    );
    s.write_all(head.as_bytes()).await.unwrap();
    let mut answer = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(10), s.read_to_end(&mut answer)).await;
    String::from_utf8_lossy(&answer).into_owned()
}

#[tokio::test]
async fn a_job_is_refused_before_it_is_accepted() {
    let mut config = ServiceConfig::default();
    config.limits.trajectory.max_samples = 100;
    let s = Server::start(config).await;
    let h = http(&s.base);
    let mut unknown = tiny_check();
    unknown["platform"] = json!("no-such-platform");
    let (status, p, _) = h.post("/v1/checks", unknown).await;
    assert_eq!(status, 404, "{p}");
    let rows: Vec<Value> = (0..200)
        .map(|i| json!([i as f64 * 0.01, 0, 0, 0, 0, 0, 0]))
        .collect();
    let (status, p, _) = h
        .post(
            "/v1/checks",
            json!({"platform": "hexapod-6x3", "trajectory": {"rows": rows}}),
        )
        .await;
    assert_eq!(status, 413, "{p}");
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("200 samples is more than the limit of 100"),
        "{p}"
    );
    let mut bad = tiny_check();
    bad["options"] = json!({"soft_start_s": -1.0});
    let (status, p, _) = h.post("/v1/checks", bad).await;
    assert_eq!(status, 422, "{p}");
    let (status, p, _) = h.post("/v1/checks", json!({"platform": 3})).await;
    assert_eq!(status, 400, "{p}");
    let (status, job, _) = h.post("/v1/checks", tiny_check()).await;
    assert_eq!(status, 202, "a valid one is accepted: {job}");
}
