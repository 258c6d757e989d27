//! What a site sees of a running service: `/metrics` and the JSON log.

mod common;

use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// The value of one sample line `name{labels} value` of a Prometheus page (0 when absent).
fn sample(page: &str, series: &str) -> f64 {
    page.lines()
        .find_map(|l| l.strip_prefix(series)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or(0.0)
}

async fn metrics(base: &str) -> String {
    let res = common::client()
        .get(format!("{base}/metrics"))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    let ct = res.headers()["content-type"].to_str().unwrap().to_string();
    assert!(ct.starts_with("text/plain; version=0.0.4"), "{ct}");
    res.text().await.unwrap()
}

const PASSING: &str = r#"{"platform": "flight-simulator", "dynamics": {"payload": "flight-simulator-cabin"},
    "options": {"tipover": false},
    "trajectory": {"continues_motion": true, "analytic": {"duration_s": 2, "sample_rate_hz": 100,
        "heave": {"sinusoids": [{"amplitude": 0.05, "omega_rad_s": 1.0}]}}}}"#;
const FAILING: &str = r#"{"platform": "flight-simulator",
    "trajectory": {"continues_motion": true, "analytic": {"duration_s": 1, "sample_rate_hz": 100,
        "heave": {"sinusoids": [{"amplitude": 5.0, "omega_rad_s": 1.0}]}}}}"#;

/// Requests by route template and status, checks by verdict, samples, force-program
/// samples, pool and database gauges, jobs by state; counted by exactly what was sent.
#[tokio::test]
async fn metrics_count_what_was_done() {
    let s = common::Server::default().await;
    let before = metrics(&s.base).await;
    assert_eq!(common::post(&s, "/v1/check", PASSING).await.0, 200);
    assert_eq!(common::post(&s, "/v1/check", PASSING).await.0, 200);
    let (st, _, fail) = common::post(&s, "/v1/check", FAILING).await;
    assert_eq!(st, 200);
    assert_eq!(common::post(&s, "/v1/check", "{").await.0, 400);
    let unknown = "0f0f0f0f-dead-beef-0000-123456789abc";
    let res = common::client()
        .get(s.url(&format!("/v1/checks/{unknown}")))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 404);
    let after = metrics(&s.base).await;
    let delta = |series: &str| sample(&after, series) - sample(&before, series);
    let check = r#"hexguard_http_requests_total{route="/v1/check",method="POST","#;
    assert_eq!(delta(&format!(r#"{check}status="200"}}"#)), 3.0, "{after}");
    assert_eq!(delta(&format!(r#"{check}status="400"}}"#)), 1.0);
    let job = r#"hexguard_http_requests_total{route="/v1/checks/{id}",method="GET",status="404"}"#;
    assert_eq!(delta(job), 1.0);
    assert!(!after.contains(unknown), "a raw path in a label");
    assert_eq!(delta(r#"hexguard_checks_total{verdict="pass"}"#), 2.0);
    assert_eq!(delta(r#"hexguard_checks_total{verdict="fail"}"#), 1.0);
    assert_eq!(fail["verdict"], "fail");
    // 2 x 201 samples and 101.
    assert_eq!(delta("hexguard_check_samples_total"), 503.0);
    let legs = r#"hexguard_force_samples_total{program="legs",status="direct"}"#;
    assert_eq!(
        delta(legs),
        402.0,
        "only the checks with a payload have forces"
    );
    let lat = r#"hexguard_http_request_duration_seconds_count{route="/v1/check",method="POST"}"#;
    assert_eq!(delta(lat), 4.0);
    assert!(delta("hexguard_cpu_pool_wait_seconds_count") >= 3.0);
    assert!(sample(&after, "hexguard_cpu_pool_workers") >= 1.0);
    assert!(sample(&after, "hexguard_db_connections_max") >= 1.0);
    assert!(
        after.contains(r#"hexguard_jobs{state="queued"} 0"#),
        "{after}"
    );
    assert!(after.contains("# TYPE hexguard_http_request_duration_seconds histogram"));
    // Each histogram's buckets are cumulative and end at its count.
    let inf = r#"hexguard_http_request_duration_seconds_bucket{route="/v1/check",method="POST",le="+Inf"}"#;
    assert_eq!(sample(&after, inf), sample(&after, lat));
}

fn lines(p: &common::Process) -> Vec<Value> {
    let log = p.log.lock().unwrap();
    log.iter()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect()
}

fn message(v: &Value) -> &str {
    v["fields"]["message"].as_str().unwrap_or("")
}

/// Wait until a log line says `what` (the log is written as the work ends).
async fn logged(p: &common::Process, what: &str, n: usize) -> Vec<Value> {
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let found: Vec<Value> = lines(p)
            .into_iter()
            .filter(|v| message(v) == what)
            .collect();
        if found.len() >= n {
            return found;
        }
        assert!(
            Instant::now() < end,
            "no {n} '{what}' lines in {:?}",
            lines(p)
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// One JSON object per line; the request id on the lines written on the CPU pool; the
/// verdict as the API spells it; the token's name, never the token; a line per recorded
/// check with the platform revision, trajectory hash and verdict, for a job too.
#[tokio::test]
async fn the_log_follows_a_request_onto_the_pool() {
    let token = "operations-test-token-1";
    let dir = std::env::temp_dir().join(format!("hexguard-ops-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tokens = dir.join("tokens.json");
    let hash = hexguard::service::store::sha256_hex(token.as_bytes());
    let entry = json!([{"name": "console-bay-3", "sha256": hash, "scopes": ["admin"]}]);
    std::fs::write(&tokens, entry.to_string()).unwrap();
    let p = common::Process::start(&["--tokens", tokens.to_str().unwrap()]);
    let c = common::client();
    let mut body: Value = serde_json::from_str(PASSING).unwrap();
    body["record"] = json!(true);
    let res = c
        .post(p.url("/v1/check"))
        .bearer_auth(token)
        .header("x-request-id", "console-7.run-42")
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    let report: Value = res.json().await.unwrap();
    let finished = logged(&p, "check finished", 1).await;
    let f = &finished[0];
    assert_eq!(f["span"]["request_id"], "console-7.run-42", "{f}");
    assert_eq!(f["span"]["caller"], "console-bay-3");
    assert_eq!(f["fields"]["verdict"], "pass");
    assert_eq!(f["fields"]["samples"], 201);
    let rec = &logged(&p, "check recorded", 1).await[0];
    assert_eq!(rec["span"]["request_id"], "console-7.run-42", "{rec}");
    assert_eq!(rec["fields"]["record"], report["record_id"]);
    assert_eq!(rec["fields"]["verdict"], "pass");
    assert_eq!(
        rec["fields"]["platform_revision"], 0,
        "the preset's revision"
    );
    assert_eq!(
        rec["fields"]["trajectory_sha256"],
        report["trajectory_sha256"]
    );

    let res = c
        .post(p.url("/v1/checks"))
        .bearer_auth(token)
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 202);
    let job: Value = res.json().await.unwrap();
    let id = job["id"].as_str().unwrap();
    let recorded = logged(&p, "check recorded", 2).await;
    let on_pool = logged(&p, "check finished", 2).await;
    assert_eq!(on_pool[1]["span"]["job"], id, "{}", on_pool[1]);
    assert_eq!(on_pool[1]["span"]["caller"], "console-bay-3");
    assert_eq!(recorded[1]["span"]["job"], id);
    let all = p.log.lock().unwrap().join("\n");
    assert!(!all.contains(token), "the token itself is never logged");
    let requests: Vec<Value> = lines(&p)
        .into_iter()
        .filter(|v| message(v) == "finished processing request")
        .collect();
    assert!(requests.len() >= 2);
    assert!(requests.iter().all(|v| v["span"]["request_id"].is_string()));
}

/// `hexguard healthcheck` (the container's probe): 0 against a live service, on its
/// wildcard-style address too; 1 once it has stopped; 2 for a flag it cannot read.
#[test]
fn healthcheck_probes_the_service() {
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_hexguard"))
            .arg("healthcheck")
            .args(args)
            .env_remove("HEXGUARD_ADDR")
            .output()
            .unwrap()
    };
    let mut p = common::Process::start(&[]);
    let addr = p.addr.to_string();
    let wildcard = format!("0.0.0.0:{}", p.addr.port());
    assert_eq!(run(&["--addr", &addr]).status.code(), Some(0));
    assert_eq!(
        run(&["--addr", &wildcard, "--ready"]).status.code(),
        Some(0)
    );
    p.child.kill().unwrap();
    p.child.wait().unwrap();
    let down = run(&["--addr", &addr]);
    assert_eq!(down.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&down.stderr).contains("unhealthy: GET /healthz"));
    assert_eq!(run(&["--timeout-s", "0"]).status.code(), Some(2));
}

/// `--no-metrics`: no page, a 404 that says why.
#[tokio::test]
async fn metrics_can_be_turned_off() {
    let s = common::Server::start(hexguard::service::api::ServiceConfig {
        metrics: false,
        ..Default::default()
    })
    .await;
    let res = common::client()
        .get(s.url("/metrics"))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 404);
    assert!(res.text().await.unwrap().contains("--no-metrics"));
}
