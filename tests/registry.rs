//! The registry, records, jobs and tokens over HTTP, against the real server; the crash
//! test kills a real `hexguard serve` process under queued and running jobs.

use std::time::{Duration, Instant};

use hexguard::service::api::ServiceConfig;
use hexguard::service::api::auth::{Scope, TokenEntry, Tokens};
use serde_json::{Value, json};

mod common;

use common::Http;

fn flight_simulator() -> Value {
    let p = hexguard::model::presets::get("flight-simulator").unwrap();
    serde_json::to_value(&p.description).unwrap()
}

fn heave(platform: &str, amplitude: f64) -> Value {
    json!({"platform": platform, "trajectory": {"continues_motion": true, "analytic": {"duration_s": 5, "sample_rate_hz": 200,
        "soft_start": {"duration_s": 1},
        "heave": {"sinusoids": [{"amplitude": amplitude, "frequency_hz": 0.5}]}}}})
}

/// Register, re-register, revise, resolve `name` and `name@N` in checks, retire.
#[tokio::test]
async fn platforms_are_registered_as_revisions() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let mut d = flight_simulator();
    let (st, r1) = h.put("/v1/platforms/bay-3", d.clone()).await;
    assert_eq!(
        (st, r1["revision"].clone(), r1["created"].clone()),
        (201, json!(1), json!(true)),
        "{r1}"
    );
    let (st, same) = h.put("/v1/platforms/bay-3", d.clone()).await;
    assert_eq!(
        (st, same["revision"].clone()),
        (200, json!(1)),
        "identical: the existing revision"
    );
    d["legs"][0]["max_speed_m_s"] = json!(0.2);
    let (st, r2) = h.put("/v1/platforms/bay-3", d.clone()).await;
    assert_eq!((st, r2["revision"].clone()), (201, json!(2)));
    assert_ne!(r1["sha256"], r2["sha256"]);
    let (_, latest) = h.get("/v1/platforms/bay-3").await;
    assert_eq!(
        (latest["revision"].clone(), latest["sha256"].clone()),
        (json!(2), r2["sha256"].clone())
    );
    let (_, first) = h.get("/v1/platforms/bay-3?revision=1").await;
    assert_eq!(first["description"]["legs"][0]["max_speed_m_s"], json!(0.8));

    // The slower leg of revision 2 fails where revision 1 passes; the report says which ran.
    let (_, c1, _) = h.post("/v1/check", heave("bay-3@1", 0.1)).await;
    let (_, c2, _) = h.post("/v1/check", heave("bay-3", 0.1)).await;
    assert_eq!(
        (c1["verdict"].as_str(), c2["verdict"].as_str()),
        (Some("pass"), Some("fail")),
        "{} / {}",
        c1["summary"],
        c2["summary"]
    );
    assert_eq!(
        c1["sources"]["platform"],
        json!({"name": "bay-3", "revision": 1, "sha256": r1["sha256"]})
    );
    assert_eq!(c2["sources"]["platform"]["revision"], 2);
    let (_, preset) = h
        .post("/v1/check", heave("flight-simulator", 0.1))
        .await
        .1
        .clone()
        .pipe(|v| (0, v));
    assert_eq!(preset["sources"]["platform"]["revision"], 0);
    let (_, detail) = h.get("/v1/platforms/flight-simulator").await;
    assert_eq!(
        preset["sources"]["platform"]["sha256"], detail["sha256"],
        "the description GET gives, hashed"
    );
    assert_eq!(detail["revision"], 0);

    let (st, e) = h.put("/v1/platforms/hexapod-6x3", d.clone()).await;
    assert_eq!(st, 409, "{e}");
    let (st, _) = h.put("/v1/platforms/bad%20name", d.clone()).await;
    assert_eq!(st, 422);
    let (_, revs) = h.get("/v1/platforms/bay-3/revisions").await;
    assert_eq!(revs["revisions"].as_array().unwrap().len(), 2);
    assert_eq!(h.delete("/v1/platforms/bay-3").await.0, 204);
    assert_eq!(h.get("/v1/platforms/bay-3").await.0, 404, "retired");
    assert_eq!(
        h.get("/v1/platforms/bay-3?revision=2").await.0,
        200,
        "its revisions stay readable"
    );
    assert_eq!(h.post("/v1/check", heave("bay-3", 0.1)).await.0, 404);
    assert_eq!(h.post("/v1/check", heave("bay-3@1", 0.1)).await.0, 200);
    assert_eq!(h.delete("/v1/platforms/hexapod-6x3").await.0, 409);

    let (st, p) = h
        .put(
            "/v1/payloads/cab-12t",
            json!({"mass_kg": 12000, "com_m": [0, 0, 1.5]}),
        )
        .await;
    assert_eq!((st, p["revision"].clone()), (201, json!(1)), "{p}");
    let mut req = heave("flight-simulator", 0.05);
    req["dynamics"] = json!({"payload": "cab-12t@1"});
    let (_, c, _) = h.post("/v1/check", req).await;
    assert_eq!(c["sources"]["payload"]["name"], "cab-12t", "{c}");
    assert!(c["dynamics"].is_object());
}

trait Pipe: Sized {
    fn pipe<T>(self, f: impl FnOnce(Self) -> T) -> T {
        f(self)
    }
}
impl<T> Pipe for T {}

/// A recorded check is listed and read back; filters and pages work.
#[tokio::test]
async fn checks_leave_records() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let mut ids = Vec::new();
    for a in [0.05, 0.1, 2.0] {
        let mut req = heave("flight-simulator", a);
        req["record"] = json!(true);
        req["label"] = json!(format!("heave {a} m"));
        let (st, r, _) = h.post("/v1/check", req).await;
        assert_eq!(st, 200, "{r}");
        ids.push(r["record_id"].as_str().unwrap().to_string());
    }
    let (_, unrecorded, _) = h.post("/v1/check", heave("flight-simulator", 0.05)).await;
    assert!(unrecorded.get("record_id").is_none());
    let (_, all) = h.get("/v1/checks").await;
    assert_eq!(all["records"].as_array().unwrap().len(), 3);
    let (_, fails) = h
        .get("/v1/checks?verdict=fail&platform=flight-simulator")
        .await;
    assert_eq!(fails["records"].as_array().unwrap().len(), 1);
    assert_eq!(fails["records"][0]["label"], "heave 2 m");
    let (_, one) = h.get(&format!("/v1/checks/{}", ids[0])).await;
    assert_eq!(
        one["report"]["record_id"].as_str(),
        None,
        "the report as it was when recorded"
    );
    let sha = one["trajectory_sha256"].as_str().unwrap().to_string();
    let (_, same) = h.get(&format!("/v1/checks?trajectory_sha256={sha}")).await;
    assert_eq!(same["records"][0]["id"].as_str(), Some(ids[0].as_str()));
    let (_, page) = h.get("/v1/checks?limit=2").await;
    let next = page["next"].as_str().unwrap();
    let (_, rest) = h
        .get(&format!("/v1/checks?limit=2&cursor={}", urlencode(next)))
        .await;
    assert_eq!(rest["records"].as_array().unwrap().len(), 1);
    assert_eq!(h.get("/v1/checks?since=yesterday").await.0, 422);
    assert_eq!(h.get("/v1/checks/none").await.0, 404);
}

/// A console export of 6 s at 100 Hz as a console writes it: a heave from rest, quantised to
/// 0.1 mm, units in brackets.
fn console_export(amplitude_m: f64) -> String {
    let mut csv = String::from("Time [s];Heave [mm];Pitch [deg]\n");
    for i in 0..=600 {
        let t = i as f64 / 100.0;
        let z = amplitude_m * (1.0 - (std::f64::consts::PI * t / 3.0).cos()) * 1e3;
        csv.push_str(&format!(
            "{t:.2};{z:.1};{:.3}\n",
            0.5 * z / amplitude_m / 1e3
        ));
    }
    csv
}

/// POST a file body (`text/csv`) and read the JSON answer.
async fn post_csv(h: &Http, path: &str, csv: &str) -> (u16, Value) {
    let res = common::client()
        .post(format!("{}{path}", h.base))
        .header("content-type", "text/csv")
        .body(csv.to_string())
        .send()
        .await
        .unwrap();
    let status = res.status().as_u16();
    (status, res.json().await.unwrap_or(Value::Null))
}

/// Console exports go wherever a JSON trajectory goes: a CSV check records with its label,
/// a CSV body and a form become jobs whose reports and records are the synchronous check's,
/// the form's file name labels its record; a bad file or label is refused at submission.
#[tokio::test]
async fn console_exports_are_recorded_and_run_as_jobs() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let csv = console_export(0.1);
    let q = "platform=flight-simulator&record=true";
    let (st, sync) = post_csv(&h, &format!("/v1/check?{q}&label=run%2042"), &csv).await;
    assert_eq!(st, 200, "{sync}");
    let (_, rec) = h
        .get(&format!(
            "/v1/checks/{}",
            sync["record_id"].as_str().unwrap()
        ))
        .await;
    assert_eq!(rec["label"], "run 42", "{rec}");
    assert!(rec.get("file_name").is_none(), "a body has no file name");
    assert_eq!(rec["trajectory_sha256"], sync["trajectory_sha256"]);

    let (st, job) = post_csv(&h, &format!("/v1/checks?{q}&label=csv-job"), &csv).await;
    assert_eq!(st, 202, "{job}");
    let done = wait_final(&h, job["id"].as_str().unwrap(), Duration::from_secs(30)).await;
    assert_eq!(done["state"], "done", "{done}");
    let report = &done["report"];
    assert_eq!(
        report["check"], sync["check"],
        "a CSV job reports what the check does"
    );
    assert_eq!(report["trajectory_sha256"], sync["trajectory_sha256"]);
    let (_, listed) = h.get("/v1/checks?label=csv-job").await;
    let listed = listed["records"].as_array().unwrap();
    assert_eq!(listed.len(), 1, "{listed:?}");
    assert_eq!(listed[0]["job_id"], job["id"]);

    let form = reqwest::multipart::Form::new()
        .text(
            "options",
            r#"{"platform": "flight-simulator", "record": true}"#,
        )
        .part(
            "trajectory",
            reqwest::multipart::Part::text(csv.clone()).file_name("exports/takeoff.csv"),
        );
    let res = common::client()
        .post(format!("{}/v1/checks", h.base))
        .multipart(form)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 202);
    let job: Value = res.json().await.unwrap();
    let done = wait_final(&h, job["id"].as_str().unwrap(), Duration::from_secs(30)).await;
    let (_, rec) = h
        .get(&format!(
            "/v1/checks/{}",
            done["report"]["record_id"].as_str().unwrap()
        ))
        .await;
    assert_eq!(
        (rec["label"].as_str(), rec["file_name"].as_str()),
        (Some("takeoff.csv"), Some("takeoff.csv")),
        "{rec}"
    );

    let bad = csv.replacen("0.01;", "0.01;x", 1);
    let (st, p) = post_csv(&h, &format!("/v1/checks?{q}"), &bad).await;
    assert_eq!(st, 422, "{p}");
    assert_eq!(
        p["errors"][0]["field"], "trajectory.csv.line[3].heave",
        "{p}"
    );
    let (st, p) = post_csv(&h, "/v1/checks?platform=flight-simulator&label=a%0Ab", &csv).await;
    assert_eq!(st, 422, "{p}");
    assert_eq!(p["errors"][0]["field"], "label", "{p}");
}

/// A job's server-sent events: progress, then one final event with the state and a link to
/// the report, not the report; the stream ends there.
#[tokio::test]
async fn job_events_end_with_the_state_and_a_link() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let (st, job, _) = h.post("/v1/checks", heave("flight-simulator", 0.1)).await;
    assert_eq!(st, 202, "{job}");
    let id = job["id"].as_str().unwrap();
    let res = common::client()
        .get(format!("{}/v1/checks/{id}/events", h.base))
        .timeout(Duration::from_secs(60))
        .send()
        .await
        .unwrap();
    assert!(
        res.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/event-stream")
    );
    let body = res.text().await.unwrap();
    let events: Vec<(&str, Value)> = common::sse_events(&body)
        .into_iter()
        .map(|(name, data)| (name, serde_json::from_str(data).unwrap()))
        .collect();
    let (last, status) = events.last().expect("events");
    assert_eq!(*last, "done", "{body}");
    assert_eq!(status["state"], "done");
    assert_eq!(status["link"], format!("/v1/checks/{id}"));
    assert!(
        events.iter().all(|(_, e)| e.get("report").is_none()),
        "{body}"
    );
    assert!(
        events[..events.len() - 1]
            .iter()
            .all(|(n, _)| *n == "progress")
    );
    let (_, full) = h.get(status["link"].as_str().unwrap()).await;
    assert_eq!(full["report"]["verdict"], "pass", "the link has the report");
}

fn urlencode(s: &str) -> String {
    s.replace(':', "%3A")
        .replace('|', "%7C")
        .replace('+', "%2B")
}

async fn wait_final(h: &Http, id: &str, within: Duration) -> Value {
    let end = Instant::now() + within;
    loop {
        let (_, j) = h.get(&format!("/v1/checks/{id}")).await;
        if ["done", "failed", "cancelled"].contains(&j["state"].as_str().unwrap_or("")) {
            return j;
        }
        assert!(Instant::now() < end, "job {id} still {j}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// A job is accepted, runs, is done with its report and record; a cancelled one stops; a
/// full queue answers 429.
#[tokio::test]
async fn jobs_run_report_and_cancel() {
    let s = common::Server::start(ServiceConfig {
        max_jobs: 2,
        cpu_workers: 2,
        ..ServiceConfig::default()
    })
    .await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let mut req = heave("flight-simulator", 0.1);
    req["record"] = json!(true);
    let (st, j, headers) = h.post("/v1/checks", req).await;
    assert_eq!(st, 202, "{j}");
    let id = j["id"].as_str().unwrap().to_string();
    assert_eq!(
        headers["location"].to_str().unwrap(),
        format!("/v1/checks/{id}")
    );
    let done = wait_final(&h, &id, Duration::from_secs(30)).await;
    assert_eq!(done["state"], "done", "{done}");
    assert_eq!(done["report"]["verdict"], "pass");
    let record = done["report"]["record_id"].as_str().unwrap();
    let (_, r) = h.get(&format!("/v1/checks/{record}")).await;
    assert_eq!(r["job_id"].as_str(), Some(id.as_str()));

    // A long one, cancelled while it runs; then the queue bound.
    let long = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": 599, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": 0.3, "omega_rad_s": 1.0}]}}}});
    let (_, j, _) = h.post("/v1/checks", long.clone()).await;
    let long_id = j["id"].as_str().unwrap().to_string();
    let (_, j2, _) = h.post("/v1/checks", long.clone()).await;
    let (st, full, headers) = h.post("/v1/checks", long).await;
    assert_eq!(st, 429, "{full}");
    assert!(headers.contains_key("retry-after"));
    let (st, c) = h.delete(&format!("/v1/checks/{long_id}")).await;
    assert_eq!((st, c["state"].as_str()), (200, Some("cancelled")));
    let id2 = j2["id"].as_str().unwrap();
    assert_eq!(h.delete(&format!("/v1/checks/{id2}")).await.0, 200);
    assert_eq!(
        h.delete(&format!("/v1/checks/{id}")).await.0,
        409,
        "done stays done"
    );
    assert_eq!(h.post("/v1/checks", json!({"platform": 1})).await.0, 400);
}

/// Each scope against the routes that need it; a wrong, a missing and an under-scoped token.
#[tokio::test]
async fn tokens_and_scopes() {
    let entry = |name: &str, token: &str, scopes: Vec<Scope>| TokenEntry {
        name: name.into(),
        sha256: hexguard::service::store::sha256_hex(token.as_bytes()),
        scopes,
    };
    let tokens = Tokens::new(vec![
        entry("viewer", "r-token", vec![Scope::Read]),
        entry("console", "c-token", vec![Scope::Check]),
        entry("ops", "a-token", vec![Scope::Admin]),
    ])
    .unwrap();
    let s = common::Server::start(ServiceConfig {
        tokens: Some(std::sync::Arc::new(tokens)),
        ..ServiceConfig::default()
    })
    .await;
    let as_ = |t: Option<&str>| Http {
        base: s.base.clone(),
        token: t.map(str::to_string),
    };
    let (anon, read, check, admin) = (
        as_(None),
        as_(Some("r-token")),
        as_(Some("c-token")),
        as_(Some("a-token")),
    );
    assert_eq!(anon.get("/healthz").await.0, 200, "probes are open");
    assert_eq!(anon.get("/openapi.json").await.0, 200);
    let (st, p) = anon.get("/v1/platforms").await;
    assert_eq!((st, p["status"].clone()), (401, json!(401)));
    assert_eq!(as_(Some("wrong")).get("/v1/platforms").await.0, 401);
    assert_eq!(read.get("/v1/platforms").await.0, 200);
    assert_eq!(read.get("/v1/checks").await.0, 200);
    assert_eq!(
        read.post("/v1/check", heave("flight-simulator", 0.05))
            .await
            .0,
        403
    );
    assert_eq!(check.get("/v1/checks").await.0, 403);
    let mut req = heave("flight-simulator", 0.05);
    req["record"] = json!(true);
    let (st, r, _) = check.post("/v1/check", req).await;
    assert_eq!(st, 200, "{r}");
    assert_eq!(
        check.put("/v1/platforms/rig", flight_simulator()).await.0,
        403
    );
    assert_eq!(
        read.put("/v1/platforms/rig", flight_simulator()).await.0,
        403
    );
    assert_eq!(
        admin.put("/v1/platforms/rig", flight_simulator()).await.0,
        201
    );
    assert_eq!(admin.delete("/v1/platforms/rig").await.0, 204);
    assert_eq!(
        check
            .post("/v1/checks", heave("flight-simulator", 0.05))
            .await
            .0,
        202
    );
    // The record names the token, never the token itself.
    let (_, rec) = admin
        .get(&format!("/v1/checks/{}", r["record_id"].as_str().unwrap()))
        .await;
    assert_eq!(rec["requester"], "console");
    let (_, revs) = admin.get("/v1/platforms/rig/revisions").await;
    assert_eq!(revs["revisions"][0]["created_by"], "ops");
}

#[tokio::test]
async fn no_tokens_only_on_loopback() {
    let listener = tokio::net::TcpListener::bind("0.0.0.0:0").await.unwrap();
    let e = hexguard::service::api::serve_on(listener, &ServiceConfig::default(), async {})
        .await
        .unwrap_err();
    assert!(e.to_string().contains("without tokens"), "{e}");
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let bad = ServiceConfig {
        database: Some("sqlite:///nonexistent-dir/x/y.db".into()),
        ..ServiceConfig::default()
    };
    let e = hexguard::service::api::serve_on(listener, &bad, async {})
        .await
        .unwrap_err();
    assert!(e.to_string().contains("cannot open the database"), "{e}");
}

/// SIGKILL under queued and running jobs; a restart on the same database ends every accepted
/// job done (or failed), each done one with its record.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_survive_a_crash() {
    let dir = std::env::temp_dir().join(format!("hexguard-crash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let db = format!("sqlite://{}", dir.join("jobs.db").display());
    let args = ["--database", db.as_str(), "--cpu-workers", "2"];
    let mut p = common::Process::start(&args);
    let h = Http {
        base: p.base.clone(),
        token: None,
    };
    let mut req = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}, "record": true,
        "options": {"tipover": false},
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": 599, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": 0.3, "omega_rad_s": 1.0}]}}}});
    let mut ids = Vec::new();
    for _ in 0..4 {
        let (st, j, _) = h.post("/v1/checks", req.clone()).await;
        assert_eq!(st, 202, "{j}");
        ids.push(j["id"].as_str().unwrap().to_string());
    }
    req["record"] = json!(false);
    tokio::time::sleep(Duration::from_millis(700)).await;
    let (_, first) = h.get(&format!("/v1/checks/{}", ids[0])).await;
    assert_eq!(
        first["state"], "running",
        "killed while it runs: {}",
        first["problem"]
    );
    p.child.kill().unwrap();
    p.child.wait().unwrap();
    let p2 = common::Process::start(&args);
    let h2 = Http {
        base: p2.base.clone(),
        token: None,
    };
    for id in &ids {
        let j = wait_final(&h2, id, Duration::from_secs(90)).await;
        assert_eq!(j["state"], "done", "{}", j["problem"]);
        let rec = j["report"]["record_id"].as_str().expect("recorded");
        assert_eq!(h2.get(&format!("/v1/checks/{rec}")).await.0, 200);
    }
    let (_, all) = h2.get("/v1/checks").await;
    assert_eq!(
        all["records"].as_array().unwrap().len(),
        4,
        "one record per job, none twice"
    );
    drop(p2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A finished job (and the record it wrote) draws its charts again against the revision it
/// ran on, after the name has a newer one; a synchronous record and a kind it has not are
/// refused by field.
#[tokio::test]
async fn a_job_and_its_record_draw_their_charts() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    assert_eq!(
        h.put("/v1/platforms/bay-9", flight_simulator()).await.0,
        201
    );
    let mut req = heave("bay-9", 0.1);
    req["record"] = json!(true);
    let (_, j, _) = h.post("/v1/checks", req.clone()).await;
    let id = j["id"].as_str().unwrap().to_string();
    let done = wait_final(&h, &id, Duration::from_secs(30)).await;
    assert_eq!(done["report"]["sources"]["platform"]["revision"], 1);
    let record = done["report"]["record_id"].as_str().unwrap().to_string();
    // A second revision with a shorter speed limit: the chart still shows revision 1's.
    let mut slower = flight_simulator();
    for leg in slower["legs"].as_array_mut().unwrap() {
        leg["max_speed_m_s"] = json!(0.05);
    }
    let (st, rev) = h.put("/v1/platforms/bay-9", slower).await;
    assert_eq!((st, rev["revision"].as_i64()), (201, Some(2)), "{rev}");
    for who in [&id, &record] {
        let res = common::client()
            .get(format!("{}/v1/checks/{who}?chart=speeds", s.base))
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200);
        assert_eq!(res.headers()["content-type"], "image/svg+xml");
        assert_eq!(
            res.headers()["hexguard-verdict"],
            "pass; certified",
            "revision 1 passes"
        );
        let svg = res.text().await.unwrap();
        assert!(svg.contains("PASS - bay-9 - leg speeds"), "{}", &svg[..400]);
    }
    // Checked now, the name means revision 2, which fails: the chart was pinned.
    let (_, now, _) = h.post("/v1/check", heave("bay-9", 0.1)).await;
    assert_eq!(now["verdict"], "fail", "{now}");
    let (st, p) = h.get(&format!("/v1/checks/{id}?chart=forces")).await;
    assert_eq!(st, 422, "{p}");
    assert!(p.to_string().contains("query.chart"));
    // A synchronous check's record keeps no trajectory.
    let (_, sync, _) = h.post("/v1/check", req).await;
    let sync_id = sync["record_id"].as_str().unwrap();
    let (st, p) = h.get(&format!("/v1/checks/{sync_id}?chart=strokes")).await;
    assert_eq!(st, 409, "{p}");
    assert!(p.to_string().contains("jobs"), "{p}");
    assert_eq!(h.get("/v1/checks/nope?chart=strokes").await.0, 404);
}

/// What GET gives comes back through PUT: every preset's `description` (and every payload
/// preset's `body`) registers under a new name as the same description; the whole GET
/// answer is refused with the member to send.
#[tokio::test]
async fn get_then_put_round_trips_every_preset() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    for name in hexguard::model::presets::NAMES {
        let (got, whole, back) = round_trip(&h, "platforms", name, "description").await;
        assert!(
            whole["detail"]
                .as_str()
                .unwrap()
                .contains("jq .description"),
            "{whole}"
        );
        let mut want = got["description"].clone();
        want["name"] = json!(format!("{name}-copy"));
        assert_eq!(back["description"], want, "{name}");
    }
    for name in hexguard::model::presets::payloads::NAMES {
        let (got, _, back) = round_trip(&h, "payloads", name, "body").await;
        assert_eq!(back["body"], got["body"], "{name}");
        assert_eq!(back["sha256"], got["sha256"], "{name}");
    }
}

/// GET `/v1/{kind}/{name}`, PUT that whole answer under `{name}-copy` (a 400 naming
/// `member`), PUT its `member` (201), GET the copy: (the GET, the 400, the copy).
async fn round_trip(h: &Http, kind: &str, name: &str, member: &str) -> (Value, Value, Value) {
    let (st, got) = h.get(&format!("/v1/{kind}/{name}")).await;
    assert_eq!(st, 200, "{got}");
    let copy = format!("/v1/{kind}/{name}-copy");
    let (st, whole) = h.put(&copy, got.clone()).await;
    assert_eq!(st, 400, "{whole}");
    assert_eq!(whole["errors"][0]["field"], member, "{whole}");
    let (st, put) = h.put(&copy, got[member].clone()).await;
    assert_eq!(st, 201, "{name}: {put}");
    let (_, back) = h.get(&copy).await;
    (got, whole, back)
}

/// A long failing job (its advice re-runs the check about a dozen times): the fraction its
/// events show never goes back, the last event is small, and its record's strokes chart
/// answers within the default budget (the chart re-runs the check alone, not its advice).
#[tokio::test]
async fn a_long_jobs_progress_never_goes_back_and_its_record_charts_in_time() {
    let s = common::Server::start(ServiceConfig {
        cpu_workers: 2,
        ..ServiceConfig::default()
    })
    .await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let req = json!({"platform": "flight-simulator", "record": true,
        "dynamics": {"payload": "flight-simulator-cabin"},
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": 120, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": 0.8, "frequency_hz": 0.2}]}}}});
    let (st, job, _) = h.post("/v1/checks", req).await;
    assert_eq!(st, 202, "{job}");
    let id = job["id"].as_str().unwrap();
    let body = common::client()
        .get(format!("{}/v1/checks/{id}/events", h.base))
        .timeout(Duration::from_secs(300))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let events = common::sse_events(&body);
    let (last, data) = *events.last().expect("events");
    assert_eq!(last, "done", "{body}");
    assert!(data.len() < 2048, "the last event is {} bytes", data.len());
    let fractions: Vec<f64> = events
        .iter()
        .filter_map(|(_, d)| {
            serde_json::from_str::<Value>(d).unwrap()["progress"]["fraction"].as_f64()
        })
        .collect();
    assert!(fractions.len() >= 3, "several progress events: {body}");
    assert!(
        fractions.windows(2).all(|w| w[0] <= w[1])
            && fractions.iter().all(|f| (0.0..1.0).contains(f)),
        "{fractions:?}"
    );
    let (_, done) = h.get(&format!("/v1/checks/{id}")).await;
    assert_eq!(
        done["report"]["verdict"], "fail",
        "{}",
        done["report"]["summary"]
    );
    let record = done["report"]["record_id"].as_str().unwrap();
    let res = common::client()
        .get(format!("{}/v1/checks/{record}?chart=strokes", h.base))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200, "within the default budget");
    assert_eq!(res.headers()["content-type"], "image/svg+xml");
}

/// The records listing as CSV and as a text table, a page at a time: the next page in a
/// `Link` header, every record once over the pages, each with its coverage.
#[tokio::test]
async fn records_export_as_csv_and_text_page_by_page() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    for (i, amplitude) in [0.05, 0.1, 2.0].into_iter().enumerate() {
        let mut req = heave("flight-simulator", amplitude);
        req["record"] = json!(true);
        req["label"] = json!(format!("export {i}, \"quoted\""));
        req["options"] = json!({"advice": false});
        let (st, r, _) = h.post("/v1/check", req).await;
        assert_eq!(st, 200, "{r}");
    }
    let mut seen = Vec::new();
    let mut path = "/v1/checks?limit=2&platform=flight-simulator".to_string();
    loop {
        let res = common::client()
            .get(format!("{}{path}", h.base))
            .header("accept", "text/csv")
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200);
        assert_eq!(res.headers()["content-type"], "text/csv; charset=utf-8");
        let link = res
            .headers()
            .get("link")
            .map(|l| l.to_str().unwrap().to_string());
        let text = res.text().await.unwrap();
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let head = r.headers().unwrap().clone();
        let col = |name: &str| head.iter().position(|h| h == name).unwrap();
        for row in r.records().map(Result::unwrap) {
            assert_eq!(&row[col("coverage")], "certified", "{text}");
            seen.push((
                row[col("label")].to_string(),
                row[col("verdict")].to_string(),
            ));
        }
        match link {
            Some(l) => {
                let next = l
                    .strip_prefix('<')
                    .and_then(|l| l.split_once(">; rel=\"next\""));
                path = next.expect("a next link").0.to_string();
            }
            None => break,
        }
    }
    seen.sort();
    assert_eq!(
        seen,
        [
            ("export 0, \"quoted\"".to_string(), "pass".to_string()),
            ("export 1, \"quoted\"".to_string(), "pass".to_string()),
            ("export 2, \"quoted\"".to_string(), "fail".to_string()),
        ]
    );
    let res = common::client()
        .get(format!("{}/v1/checks?limit=5", h.base))
        .header("accept", "text/plain")
        .send()
        .await
        .unwrap();
    let text = res.text().await.unwrap();
    assert_eq!(text.lines().count(), 4, "{text}");
    assert!(
        text.lines().nth(1).unwrap().contains("fail"),
        "newest first: {text}"
    );
}
