//! Two replicas on one PostgreSQL behind nginx, as a site runs them: a platform registered
//! through one is checked on the other, jobs submitted through nginx run on both, a replica
//! killed with SIGKILL mid-job has that job finished by the other, and no job is lost or
//! run to completion twice (each recorded exactly once).
//!
//! Needs PostgreSQL (`HEXGUARD_TEST_POSTGRES`, a server URL; `.ci/postgres start` prints
//! one) and Debian's nginx. Runs when `HEXGUARD_TEST_REPLICAS=1` (`.ci/run` sets it, and
//! then anything missing is a failure); otherwise it says why it skipped.

mod common;

use std::io::Write;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use common::{Http, Process};
use serde_json::{Value, json};

/// What the test needs, or why it cannot run.
fn wanted() -> Option<String> {
    let asked = std::env::var("HEXGUARD_TEST_REPLICAS").is_ok_and(|v| v == "1");
    let pg = std::env::var("HEXGUARD_TEST_POSTGRES").ok();
    let nginx = Command::new("nginx").arg("-v").output().is_ok();
    match (asked, pg, nginx) {
        (true, Some(pg), true) => Some(pg),
        (true, pg, nginx) => panic!(
            "HEXGUARD_TEST_REPLICAS=1 but PostgreSQL URL {pg:?}, nginx found: {nginx} \
             (install postgresql and nginx-light; .ci/run does)"
        ),
        (false, _, _) => {
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED two_replicas_behind_nginx: set HEXGUARD_TEST_REPLICAS=1 with \
                 HEXGUARD_TEST_POSTGRES=postgres://... and nginx installed (.ci/run does)"
            );
            None
        }
    }
}

/// A database of the test's own on the server (the other PostgreSQL tests share it).
async fn fresh_database(server: &str) -> String {
    use sqlx::Connection;
    let name = format!("hexguard_replicas_{}", std::process::id());
    let mut c = sqlx::PgConnection::connect(server).await.unwrap();
    sqlx::query(&format!("DROP DATABASE IF EXISTS {name}"))
        .execute(&mut c)
        .await
        .unwrap();
    sqlx::query(&format!("CREATE DATABASE {name}"))
        .execute(&mut c)
        .await
        .unwrap();
    let (base, _) = server.rsplit_once('/').unwrap();
    format!("{base}/{name}")
}

/// nginx on a loopback port, round-robin over `upstreams`, in a folder of its own.
struct Nginx {
    child: Child,
    base: String,
    /// Its prefix folder, with nginx.conf and the pid file.
    dir: std::path::PathBuf,
}

impl Nginx {
    fn start(upstreams: &[std::net::SocketAddr]) -> Nginx {
        let dir = std::env::temp_dir().join(format!("hexguard-nginx-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("logs")).unwrap();
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let servers: String = upstreams
            .iter()
            .map(|a| format!("    server {a} max_fails=1 fail_timeout=2s;\n"))
            .collect();
        // SAFETY: geteuid reads the process's effective user id.
        let user = if unsafe { libc::geteuid() } == 0 {
            "user root;"
        } else {
            ""
        };
        let conf = format!(
            "{user}\ndaemon off;\nworker_processes 1;\npid {d}/nginx.pid;\nerror_log {d}/logs/error.log warn;\n\
             events {{ worker_connections 256; }}\nhttp {{\n  access_log off;\n\
             client_body_temp_path {d}/body; proxy_temp_path {d}/proxy;\n\
             fastcgi_temp_path {d}/fcgi; uwsgi_temp_path {d}/uwsgi; scgi_temp_path {d}/scgi;\n\
             upstream hexguard {{\n{servers}    keepalive 8;\n  }}\n\
             server {{\n    listen 127.0.0.1:{port};\n    client_max_body_size 80m;\n\
             location / {{\n      proxy_pass http://hexguard;\n      proxy_http_version 1.1;\n\
             proxy_set_header Connection \"\";\n      proxy_set_header X-Request-Id $request_id;\n\
             proxy_set_header Host $host;\n\
             proxy_read_timeout 120s;\n      proxy_next_upstream error timeout http_502;\n    }}\n  }}\n}}\n",
            d = dir.display()
        );
        let path = dir.join("nginx.conf");
        std::fs::write(&path, conf).unwrap();
        let child = Command::new("nginx")
            .arg("-p")
            .arg(&dir)
            .arg("-c")
            .arg(&path)
            .spawn()
            .unwrap();
        Nginx {
            child,
            base: format!("http://127.0.0.1:{port}"),
            dir,
        }
    }
}

impl Drop for Nginx {
    /// A fast shutdown by the master (`-s stop`: SIGTERM), which ends its worker too; a
    /// SIGKILL of the master alone would leave the worker running, holding the port and
    /// the test's output pipe.
    fn drop(&mut self) {
        let stopped = Command::new("nginx")
            .arg("-p")
            .arg(&self.dir)
            .arg("-c")
            .arg(self.dir.join("nginx.conf"))
            .args(["-s", "stop"])
            .status()
            .is_ok_and(|s| s.success());
        if !stopped {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

fn replica(db: &str, name: &str) -> Process {
    Process::start(&[
        "--database",
        db,
        "--replica",
        name,
        "--cpu-workers",
        "2",
        "--job-lease-s",
        "3",
    ])
}

fn http(base: &str) -> Http {
    Http {
        base: base.to_string(),
        token: None,
    }
}

async fn wait_until<F, Fut>(what: &str, within: Duration, mut f: F) -> Value
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Option<Value>>,
{
    let end = Instant::now() + within;
    loop {
        if let Some(v) = f().await {
            return v;
        }
        assert!(Instant::now() < end, "{what} within {within:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn job(h: &Http, id: &str) -> Value {
    h.get(&format!("/v1/checks/{id}")).await.1
}

async fn finished(h: &Http, id: &str) -> Value {
    wait_until(
        &format!("job {id} finished"),
        Duration::from_secs(120),
        || async {
            let j = job(h, id).await;
            ["done", "failed", "cancelled"]
                .contains(&j["state"].as_str().unwrap_or(""))
                .then_some(j)
        },
    )
    .await
}

/// A check job of `duration_s` at 1 kHz on the registered platform, recorded.
fn job_request(platform: &str, duration_s: f64, payload: bool) -> Value {
    let mut r = json!({"platform": platform, "record": true, "options": {"tipover": false},
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": duration_s, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": 0.2, "omega_rad_s": 1.0}]}}}});
    if payload {
        r["platform"] = json!("hexapod-6x3");
        r["dynamics"] = json!({"payload": "6x3-top-assembly"});
    }
    r
}

#[tokio::test]
async fn two_replicas_behind_nginx() {
    let Some(server) = wanted() else { return };
    let db = fresh_database(&server).await;
    let mut replicas = [replica(&db, "replica-a"), replica(&db, "replica-b")];
    let nginx = Nginx::start(&[replicas[0].addr, replicas[1].addr]);
    let front = http(&nginx.base);
    wait_until("nginx answers", Duration::from_secs(10), || async {
        let ok = common::client()
            .get(format!("{}/healthz", nginx.base))
            .send()
            .await
            .is_ok_and(|r| r.status() == 200);
        ok.then_some(Value::Null)
    })
    .await;

    // Registered on a, checked on b.
    let d = serde_json::to_value(
        &hexguard::model::presets::get("flight-simulator")
            .unwrap()
            .description,
    )
    .unwrap();
    let (st, rev) = http(&replicas[0].base)
        .put("/v1/platforms/site-sim", d)
        .await;
    assert_eq!(st, 201, "{rev}");
    let (st, report, _) = http(&replicas[1].base)
        .post("/v1/check", job_request("site-sim", 2.0, false))
        .await;
    assert_eq!(st, 200, "{report}");
    assert_eq!(report["sources"]["platform"]["revision"], 1, "{report}");

    // Jobs through nginx: every one done, run by both replicas between them.
    let mut ids = Vec::new();
    for _ in 0..8 {
        let (st, j, _) = front
            .post("/v1/checks", job_request("site-sim", 30.0, false))
            .await;
        assert_eq!(st, 202, "{j}");
        ids.push(j["id"].as_str().unwrap().to_string());
    }
    let mut ran_on = std::collections::BTreeMap::<String, usize>::new();
    for id in &ids {
        let j = finished(&front, id).await;
        assert_eq!(j["state"], "done", "{j}");
        *ran_on
            .entry(j["replica"].as_str().unwrap().to_string())
            .or_default() += 1;
    }
    assert_eq!(ran_on.len(), 2, "both replicas ran jobs: {ran_on:?}");
    eprintln!("jobs per replica: {ran_on:?}");
    ids.extend(screening_on_both(&front).await);

    // A long job (a failing 599 s check whose advice re-runs it a dozen times: seconds of
    // work); kill its replica while it runs; the other takes the lease over.
    let mut long = job_request("site-sim", 599.0, true);
    long["trajectory"]["analytic"]["heave"]["sinusoids"][0]["amplitude"] = json!(0.8);
    let (st, j, _) = front.post("/v1/checks", long).await;
    assert_eq!(st, 202, "{j}");
    let long = j["id"].as_str().unwrap().to_string();
    let running = wait_until("the long job runs", Duration::from_secs(30), || async {
        let j = job(&front, &long).await;
        (j["state"] == "running").then_some(j)
    })
    .await;
    let victim = running["replica"].as_str().unwrap().to_string();
    let k = usize::from(victim.starts_with("replica-b"));
    assert!(
        victim.starts_with(["replica-a", "replica-b"][k]),
        "{victim}"
    );
    let survivor = ["replica-b", "replica-a"][k];
    replicas[k].child.kill().unwrap(); // SIGKILL
    replicas[k].child.wait().unwrap();
    let j = finished(&front, &long).await;
    assert_eq!(j["state"], "done", "{j}");
    assert_eq!(j["attempts"], 2, "run again once: {j}");
    assert!(j["replica"].as_str().unwrap().starts_with(survivor), "{j}");
    eprintln!(
        "the long job: killed on {victim}, finished on {}",
        j["replica"]
    );
    ids.push(long);

    // None lost, none completed twice: one record per job, each naming it.
    let (st, page) = front.get("/v1/checks?limit=100").await;
    assert_eq!(st, 200, "{page}");
    let mut jobs: Vec<String> = page["records"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| r["job_id"].as_str().map(str::to_string))
        .collect();
    jobs.sort();
    let mut want = ids.clone();
    want.sort();
    assert_eq!(jobs, want, "exactly one record per job");
    drop(nginx);
}

/// A screening of 50 console exports through nginx: both replicas run its jobs, every file
/// has exactly one record, and its JUnit summary parses with the counts.
async fn screening_on_both(front: &Http) -> Vec<String> {
    let mut form = reqwest::multipart::Form::new()
        .text("platform", "site-sim")
        .text("options", r#"{"record": true}"#);
    for i in 0..50 {
        let amplitude = if i % 10 == 7 {
            1.5
        } else {
            0.05 + 0.002 * i as f64
        };
        let csv = common::heave_export(amplitude, 30);
        let part = reqwest::multipart::Part::text(csv).file_name(format!("export-{i:02}.csv"));
        form = form.part("trajectory", part);
    }
    let res = common::client()
        .post(format!("{}/v1/screenings", front.base))
        .multipart(form)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 202);
    let accepted: Value = res.json().await.unwrap();
    let link = accepted["link"].as_str().unwrap().to_string();
    let done = wait_until("the screening ends", Duration::from_secs(120), || async {
        let (_, s) = front.get(&link).await;
        (s["state"] != "running").then_some(s)
    })
    .await;
    assert_eq!(done["state"], "done", "{done}");
    assert_eq!(done["counts"]["pass"], 45, "{done}");
    assert_eq!(done["counts"]["fail"], 5, "{done}");
    let files = done["files"].as_array().unwrap();
    let mut ran_on = std::collections::BTreeMap::<String, usize>::new();
    for f in files {
        let replica = f["replica"].as_str().unwrap();
        *ran_on.entry(replica[..9].to_string()).or_default() += 1;
        let job = f["job"].as_str().unwrap();
        let (_, page) = front
            .get(&format!("/v1/checks?label={}", f["name"].as_str().unwrap()))
            .await;
        let records: Vec<&Value> = page["records"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["job_id"] == job)
            .collect();
        assert_eq!(records.len(), 1, "exactly one record of {f}");
    }
    assert_eq!(
        ran_on.len(),
        2,
        "both replicas ran the screening: {ran_on:?}"
    );
    eprintln!("screening files per replica: {ran_on:?}");
    let res = common::client()
        .get(format!("{}{link}", front.base))
        .header("accept", "application/junit+xml")
        .send()
        .await
        .unwrap();
    let xml = res.text().await.unwrap();
    let doc = roxmltree::Document::parse(&xml).expect("JUnit XML parses");
    let suite = doc
        .descendants()
        .find(|n| n.has_tag_name("testsuite"))
        .unwrap();
    assert_eq!(
        (
            suite.attribute("tests"),
            suite.attribute("failures"),
            suite.attribute("errors")
        ),
        (Some("50"), Some("5"), Some("0"))
    );
    // Run again with nothing revised: every file on either replica's basis (one build) is
    // taken as it was, done at once, and writes no second record.
    let (st, again, _) = front
        .send(reqwest::Method::POST, &format!("{link}/rerun"), None)
        .await;
    assert_eq!(st, 202, "{again}");
    assert_eq!(again["state"], "done", "{again}");
    let reused: Vec<&Value> = again["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| &f["reused_from"])
        .collect();
    let jobs: Vec<&Value> = files.iter().map(|f| &f["job"]).collect();
    assert_eq!(reused, jobs, "every file reused from its own job");
    assert_eq!(
        (
            again["counts"]["pass"].clone(),
            again["counts"]["fail"].clone()
        ),
        (json!(45), json!(5))
    );
    files
        .iter()
        .map(|f| f["job"].as_str().unwrap().to_string())
        .collect()
}
