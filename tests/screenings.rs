//! Screenings over HTTP against the real server: a multipart form of console exports (and
//! a JSON list of checks) queued as one job per file, the counts and per-file states, the
//! summary as CSV and JUnit once final, the records, the server-sent progress and the
//! cancellation.

mod common;

use std::time::{Duration, Instant};

use common::{Http, heave_export as export};
use serde_json::{Value, json};

/// The form: platform and options once, then each file as a `trajectory` part.
fn form(files: &[(&str, String)], options: Value) -> reqwest::multipart::Form {
    let mut f = reqwest::multipart::Form::new()
        .text("platform", "hexapod-6x3")
        .text("options", options.to_string());
    for (name, text) in files {
        let part = reqwest::multipart::Part::text(text.clone()).file_name(name.to_string());
        f = f.part("trajectory", part);
    }
    f
}

async fn submit(base: &str, form: reqwest::multipart::Form) -> (u16, Value, String) {
    let res = common::client()
        .post(format!("{base}/v1/screenings"))
        .multipart(form)
        .send()
        .await
        .unwrap();
    let status = res.status().as_u16();
    let location = res
        .headers()
        .get("location")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    (status, res.json().await.unwrap(), location)
}

async fn until_final(h: &Http, link: &str) -> Value {
    let end = Instant::now() + Duration::from_secs(120);
    loop {
        let (st, s) = h.get(link).await;
        assert_eq!(st, 200, "{s}");
        if s["state"] != "running" {
            return s;
        }
        assert!(Instant::now() < end, "the screening ends: {s}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn accept(base: &str, link: &str, media: &str) -> (u16, String, String) {
    let res = common::client()
        .get(format!("{base}{link}"))
        .header("accept", media)
        .send()
        .await
        .unwrap();
    let st = res.status().as_u16();
    let ct = res.headers()["content-type"].to_str().unwrap().to_string();
    (st, ct, res.text().await.unwrap())
}

#[tokio::test]
async fn a_form_of_exports_is_screened_file_by_file_with_its_summary_and_records() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let files = [
        ("takeoff.csv", export(0.05, 6)),
        ("cruise.csv", export(0.08, 6)),
        ("landing.csv", export(1.5, 6)),
        ("broken.csv", "t,heave\n0,0\n0.01,x\n".to_string()),
        ("climb.csv", export(0.1, 6)),
    ];
    let (st, accepted, location) = submit(&s.base, form(&files, json!({"record": true}))).await;
    assert_eq!(st, 202, "{accepted}");
    let id = accepted["id"].as_str().unwrap();
    assert_eq!(location, format!("/v1/screenings/{id}"));
    assert_eq!(accepted["counts"]["files"], 5);
    // The refused file has its row at once; the others are queued jobs.
    assert_eq!(accepted["files"][3]["state"], "failed", "{accepted}");
    assert!(
        accepted["files"][3]["row"]["detail"]
            .as_str()
            .unwrap()
            .contains("line[3]"),
        "{accepted}"
    );

    let done = until_final(&h, &location).await;
    assert_eq!(done["state"], "done", "{done}");
    let c = &done["counts"];
    assert_eq!(
        (c["pass"].as_u64(), c["fail"].as_u64(), c["error"].as_u64()),
        (Some(3), Some(1), Some(1)),
        "{done}"
    );
    assert_eq!(done["progress"], 1.0);
    let names: Vec<&str> = done["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "takeoff.csv",
            "cruise.csv",
            "landing.csv",
            "broken.csv",
            "climb.csv"
        ]
    );
    // Each file's job has its whole report.
    let landing = &done["files"][2];
    assert_eq!(landing["row"]["status"], "fail");
    let (_, job) = h
        .get(&format!("/v1/checks/{}", landing["job"].as_str().unwrap()))
        .await;
    assert_eq!(job["report"]["verdict"], "fail");
    assert_eq!(job["report"]["label"], "landing.csv");

    let (st, ct, csv) = accept(&s.base, &location, "text/csv").await;
    assert_eq!((st, ct.as_str()), (200, "text/csv; charset=utf-8"), "{csv}");
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 5);
    assert_eq!((&rows[2][0], &rows[2][1]), ("landing.csv", "fail"));
    let (st, ct, xml) = accept(&s.base, &location, "application/junit+xml").await;
    assert_eq!(
        (st, ct.as_str()),
        (200, "application/junit+xml; charset=utf-8")
    );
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
        (Some("5"), Some("1"), Some("1"))
    );

    // One record per checked file, found by its name.
    for f in ["takeoff.csv", "landing.csv", "climb.csv"] {
        let (_, page) = h.get(&format!("/v1/checks?label={f}")).await;
        assert_eq!(page["records"].as_array().unwrap().len(), 1, "{f}: {page}");
    }
}

/// JSON checks, each its own platform; the events' progress never goes back and the last
/// event is the state and a link, small.
#[tokio::test]
async fn json_checks_stream_monotone_progress_and_end_with_a_small_event() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let check = |platform: &str, amplitude: f64, label: &str| {
        json!({"platform": platform, "label": label, "trajectory": {"analytic": {
            "duration_s": 20, "sample_rate_hz": 1000, "soft_start": {"duration_s": 2},
            "heave": {"sinusoids": [{"amplitude": amplitude, "frequency_hz": 0.3}]}}}})
    };
    let body = json!({"checks": [
        check("hexapod-6x3", 0.1, "a"),
        check("flight-simulator", 0.1, "b"),
        check("no-such-platform", 0.1, "c"),
        check("hexapod-6x3", 2.0, "d"),
    ]});
    let (st, accepted, _) = h.post("/v1/screenings", body).await;
    assert_eq!(st, 202, "{accepted}");
    let link = accepted["link"].as_str().unwrap();
    assert!(
        accepted["files"][2]["row"]["detail"]
            .as_str()
            .unwrap()
            .contains("no-such-platform")
    );
    let res = common::client()
        .get(format!("{}{link}/events", s.base))
        .timeout(Duration::from_secs(120))
        .send()
        .await
        .unwrap();
    let body = res.text().await.unwrap();
    let events = common::sse_events(&body);
    let (last, data) = *events.last().expect("events");
    assert_eq!(last, "done", "{body}");
    assert!(
        data.len() < 2048,
        "the last event is small: {} bytes",
        data.len()
    );
    let progress: Vec<f64> = events
        .iter()
        .map(|(_, d)| {
            serde_json::from_str::<Value>(d).unwrap()["progress"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert!(progress.windows(2).all(|w| w[0] <= w[1]), "{progress:?}");
    assert!(progress.iter().all(|p| (0.0..=1.0).contains(p)));
    let end: Value = serde_json::from_str(data).unwrap();
    assert_eq!(end["link"], link);
    assert!(end.get("files").is_none());
    let (_, done) = h.get(link).await;
    let statuses: Vec<&str> = done["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["row"]["status"].as_str().unwrap())
        .collect();
    assert_eq!(statuses, ["pass", "pass", "error", "fail"], "{done}");
}

/// A summary waits for every file; a cancelled screening ends `cancelled`, with what had
/// finished kept.
#[tokio::test]
async fn a_running_screening_has_no_summary_yet_and_can_be_cancelled() {
    let s = common::Server::start(hexguard::service::api::ServiceConfig {
        cpu_workers: 2,
        ..Default::default()
    })
    .await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let long: Vec<(String, String)> = (0..12)
        .map(|i| (format!("long-{i}.csv"), export(1.2, 300)))
        .collect();
    let files: Vec<(&str, String)> = long.iter().map(|(n, t)| (n.as_str(), t.clone())).collect();
    let (st, accepted, location) = submit(&s.base, form(&files, json!({}))).await;
    assert_eq!(st, 202, "{accepted}");
    let (st, _, text) = accept(&s.base, &location, "text/csv").await;
    assert_eq!(st, 409, "{text}");
    assert!(text.contains("running"), "{text}");
    let (st, cancelled) = h.delete(&location).await;
    assert_eq!(st, 200, "{cancelled}");
    let end = until_final(&h, &location).await;
    assert_eq!(end["state"], "cancelled", "{end}");
    assert!(end["counts"]["cancelled"].as_u64().unwrap() >= 10, "{end}");
    let (st, _, csv) = accept(&s.base, &location, "text/csv").await;
    assert_eq!(st, 200);
    assert!(csv.contains("cancelled"), "{csv}");
    let (st, missing) = h.get("/v1/screenings/nope").await;
    assert_eq!(st, 404, "{missing}");
}

/// A check of a 0.1 m heave at 0.5 Hz on `platform`, named `label`.
fn heave_check(platform: &str, label: &str) -> Value {
    json!({"platform": platform, "label": label, "trajectory": {"continues_motion": true,
        "analytic": {"duration_s": 5, "sample_rate_hz": 200, "soft_start": {"duration_s": 1},
        "heave": {"sinusoids": [{"amplitude": 0.1, "frequency_hz": 0.5}]}}}})
}

fn statuses(s: &Value) -> Vec<String> {
    s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["row"]["status"].as_str().unwrap_or("-").to_string())
        .collect()
}

/// After a platform revision one call runs the screening again: the files on the revised
/// platform are checked again (and fail on its slower leg), the file on an untouched preset
/// keeps its result, and a file refused for a platform not yet registered is checked now.
/// A replacement platform in the body applies to every file; mistakes are the caller's.
#[tokio::test]
async fn a_rerun_after_a_revision_checks_again_only_what_it_touched() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let mut rig = serde_json::to_value(
        &hexguard::model::presets::get("flight-simulator")
            .unwrap()
            .description,
    )
    .unwrap();
    assert_eq!(h.put("/v1/platforms/rig", rig.clone()).await.0, 201);
    let body = json!({"checks": [heave_check("rig", "on rig"),
        heave_check("hexapod-6x3", "on preset"), heave_check("later", "not yet")]});
    let (st, first, _) = h.post("/v1/screenings", body).await;
    assert_eq!(st, 202, "{first}");
    let link = first["link"].as_str().unwrap().to_string();
    let first = until_final(&h, &link).await;
    assert_eq!(statuses(&first), ["pass", "pass", "error"], "{first}");

    rig["legs"][0]["max_speed_m_s"] = json!(0.2);
    assert_eq!(h.put("/v1/platforms/rig", rig).await.0, 201, "revision 2");
    let later = serde_json::to_value(
        &hexguard::model::presets::get("hexapod-6x3")
            .unwrap()
            .description,
    )
    .unwrap();
    assert_eq!(h.put("/v1/platforms/later", later).await.0, 201);
    let (st, again, headers) = h
        .send(reqwest::Method::POST, &format!("{link}/rerun"), None)
        .await;
    assert_eq!(st, 202, "{again}");
    assert_eq!(again["rerun_of"], first["id"]);
    assert_eq!(headers["location"].to_str().unwrap(), again["link"]);
    let reused: Vec<&Value> = again["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| &f["reused_from"])
        .collect();
    assert_eq!(
        reused,
        [&Value::Null, &first["files"][1]["job"], &Value::Null],
        "only the preset's file keeps its result: {again}"
    );
    assert_eq!(again["files"][1]["state"], "done");
    let again = until_final(&h, again["link"].as_str().unwrap()).await;
    assert_eq!(statuses(&again), ["fail", "pass", "pass"], "{again}");
    let job = again["files"][0]["job"].as_str().unwrap();
    let (_, report) = h.get(&format!("/v1/checks/{job}")).await;
    assert_eq!(
        report["report"]["sources"]["platform"]["revision"], 2,
        "{report}"
    );

    // Every file on revision 1: the rig's file has that basis already, the others do not.
    let (st, pinned, _) = h
        .post(&format!("{link}/rerun"), json!({"platform": "rig@1"}))
        .await;
    assert_eq!(st, 202, "{pinned}");
    assert_eq!(pinned["files"][0]["reused_from"], first["files"][0]["job"]);
    assert!(pinned["files"][1].get("reused_from").is_none(), "{pinned}");
    let pinned = until_final(&h, pinned["link"].as_str().unwrap()).await;
    assert_eq!(statuses(&pinned), ["pass", "pass", "pass"], "{pinned}");

    for (body, status, field) in [
        (json!({"platfrom": "rig"}), 400, "platfrom"),
        (json!({"platform": "nope"}), 404, "platform"),
    ] {
        let (st, p, _) = h.post(&format!("{link}/rerun"), body).await;
        assert_eq!(st, status, "{p}");
        assert!(p.to_string().contains(field), "{p}");
    }
    let (st, p, _) = h
        .send(reqwest::Method::POST, "/v1/screenings/nope/rerun", None)
        .await;
    assert_eq!((st, p["errors"][0]["field"].as_str()), (404, Some("id")));
}

/// A JSON screening may name recorded checks: a job's record is checked again from the
/// job's request (on another platform when the item says so); a synchronous check's record,
/// which keeps no trajectory, and a record that does not exist are refused in their rows.
#[tokio::test]
async fn recorded_checks_are_screened_again_by_their_record() {
    let s = common::Server::default().await;
    let h = Http {
        base: s.base.clone(),
        token: None,
    };
    let mut job = heave_check("flight-simulator", "recorded job");
    job["record"] = json!(true);
    let (st, accepted, _) = h.post("/v1/checks", job).await;
    assert_eq!(st, 202, "{accepted}");
    let end = Instant::now() + Duration::from_secs(60);
    let from_job = loop {
        let (_, j) = h
            .get(&format!("/v1/checks/{}", accepted["id"].as_str().unwrap()))
            .await;
        if let Some(id) = j["report"]["record_id"].as_str() {
            break id.to_string();
        }
        assert!(Instant::now() < end, "{j}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let mut sync = heave_check("flight-simulator", "recorded check");
    sync["record"] = json!(true);
    let (st, checked, _) = h.post("/v1/check", sync).await;
    assert_eq!(st, 200, "{checked}");
    let from_sync = checked["record_id"].as_str().unwrap();
    let body = json!({"checks": [
        {"from_record": from_job},
        {"from_record": from_job, "platform": "hexapod-6x3"},
        {"from_record": from_sync},
        {"from_record": "no-such-record"},
        {"from_record": from_job, "plattform": "x"},
    ]});
    let (st, sc, _) = h.post("/v1/screenings", body).await;
    assert_eq!(st, 202, "{sc}");
    let done = until_final(&h, sc["link"].as_str().unwrap()).await;
    assert_eq!(
        statuses(&done),
        ["pass", "pass", "error", "error", "error"],
        "{done}"
    );
    let files = done["files"].as_array().unwrap();
    assert_eq!(
        files[0]["name"], "recorded job",
        "named by the record's label"
    );
    let detail = |i: usize| files[i]["row"]["detail"].as_str().unwrap().to_string();
    assert!(detail(2).contains("synchronous"), "{}", detail(2));
    assert!(detail(3).contains("no record"), "{}", detail(3));
    assert!(detail(4).contains("plattform"), "{}", detail(4));
    let (_, on_preset) = h
        .get(&format!("/v1/checks/{}", files[1]["job"].as_str().unwrap()))
        .await;
    assert_eq!(
        on_preset["report"]["sources"]["platform"]["name"], "hexapod-6x3",
        "{on_preset}"
    );
}
