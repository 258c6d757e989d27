//! What motion consoles send, over HTTP: exports in their own dialects, a description of
//! their own platform beside them, and scripts that want the verdict without parsing JSON.

mod common;

use common::{Server, assert_problem, client, send};
use reqwest::multipart::{Form, Part};

/// A gentle heave at 100 Hz over 3 s written as `line(t, heave_m)`, after `header`.
fn export(header: &str, line: impl Fn(f64, f64) -> String) -> String {
    let mut out = String::from(header);
    for i in 0..=300 {
        let t = i as f64 / 100.0;
        out.push_str(&line(t, 0.05 * (1.0 - (t * 2.0).cos())));
    }
    out
}

async fn check_csv(s: &Server, query: &str, body: &str) -> (u16, String, serde_json::Value) {
    send(
        s,
        &format!("/v1/check?platform=hexapod-6x3{query}"),
        body,
        "text/csv",
    )
    .await
}

fn peak(r: &serde_json::Value) -> f64 {
    r["legs"][0]["stroke"]["max_m"].as_f64().unwrap()
}

/// One motion in four dialects (comma and header, semicolons with decimal commas, a
/// headerless file in millimetres with a mapping, whitespace with aliases) gives one report.
#[tokio::test]
async fn console_dialects_read_the_same() {
    let s = Server::default().await;
    let comma = export("t,surge,sway,heave,roll,pitch,yaw\n", |t, z| {
        format!("{t:.2},0,0,{z:.6},0,0,0\n")
    });
    let semicolon = export("\u{feff}Zeit;Hub_mm;Bild\r\n", |t, z| {
        format!(
            "{};{};{}\r\n",
            format!("{t:.2}").replace('.', ","),
            format!("{:.3}", z * 1e3).replace('.', ","),
            t as i64
        )
    });
    let spaces = export("# console 7\n time_ms   z   theta\n", |t, z| {
        format!(" {:.0}   {z:.6}   0\n", t * 1e3)
    });
    let (st, _, a) = check_csv(&s, "", &comma).await;
    assert_eq!(st, 200, "{a}");
    let (st, _, b) = check_csv(
        &s,
        "&columns=Zeit:t,Hub_mm:heave_mm,Bild:ignore",
        &semicolon,
    )
    .await;
    assert_eq!(st, 200, "{b}");
    let (st, _, c) = check_csv(&s, "", &spaces).await;
    assert_eq!(st, 200, "{c}");
    for r in [&b, &c] {
        assert!(
            (peak(r) - peak(&a)).abs() < 1e-6,
            "{} vs {}",
            peak(r),
            peak(&a)
        );
    }
    // Missing DOF and the mapping are reported, never silent.
    let kinds: Vec<&str> = b["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"columns_missing"), "{kinds:?}");
    let extra = export("frame,t,heave\n", |t, z| {
        format!("{},{t},{z}\n", (t * 100.0) as i64)
    });
    let (_, _, d) = check_csv(&s, "", &extra).await;
    assert!(
        d["warnings"]
            .to_string()
            .contains("columns not used: frame"),
        "{d}"
    );
}

/// `curl --data-binary @file` without a type arrives as a form-urlencoded body and is read
/// by content; `curl -d`, which strips the line breaks, gets a 400 that says what to do.
#[tokio::test]
async fn curl_defaults_are_understood() {
    let s = Server::default().await;
    let csv = export("t,heave\n", |t, z| format!("{t},{z}\n"));
    let (st, _, r) = send(
        &s,
        "/v1/check?platform=hexapod-6x3",
        &csv,
        "application/x-www-form-urlencoded",
    )
    .await;
    assert_eq!(st, 200, "{r}");
    let stripped = csv.replace('\n', "");
    assert_problem(&check_csv(&s, "", &stripped).await, 400, "--data-binary");
}

/// A description of one's own platform goes with the export as multipart/form-data, with
/// options as JSON; the same check by JSON body agrees.
#[tokio::test]
async fn own_platform_with_a_csv_as_a_form() {
    let s = Server::default().await;
    let platform = serde_json::json!({
        "name": "my-hexapod",
        "symmetric": {
            "base_radius_m": 1.0, "platform_radius_m": 0.6,
            "base_pair_separation_deg": 20, "platform_pair_separation_deg": 20,
            "leg": {"min_length_m": 0.7, "max_length_m": 1.3, "max_speed_m_s": 1,
                    "max_acceleration_m_s2": 10}
        }
    });
    let csv = export("t,z_mm\n", |t, z| format!("{t},{:.3}\n", z * 1e3));
    let form = Form::new()
        .part(
            "platform",
            Part::text(platform.to_string()).file_name("my.json"),
        )
        .part(
            "trajectory",
            Part::text(csv.clone()).file_name("console.csv"),
        )
        .text("options", r#"{"axes": "aerospace", "max_violations": 5}"#);
    let res = client()
        .post(s.url("/v1/check"))
        .multipart(form)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    let header = res.headers()["hexguard-verdict"]
        .to_str()
        .unwrap()
        .to_string();
    let r: serde_json::Value = res.json().await.unwrap();
    // Rows with estimated derivatives: the rate Hermite between samples, certified.
    assert_eq!(header, "pass; certified", "{}", r["coverage"]);
    assert_eq!(r["coverage"]["interpolant"], "rate_hermite");
    assert_eq!(r["platform"], "my-hexapod");
    assert_eq!(r["axes"], "aerospace");
    // Aerospace heave is down: the legs shorten from mid-stroke (0.3 m).
    let stroke_min = r["legs"][0]["stroke"]["min_m"].as_f64().unwrap();
    assert!(stroke_min < 0.3 - 0.05, "{stroke_min}");
    let bad = Form::new()
        .text("platform", "hexapod-6x3")
        .text("trajectroy", csv);
    let res = client()
        .post(s.url("/v1/check"))
        .multipart(bad)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 400);
    let body: serde_json::Value = res.json().await.unwrap();
    assert!(body.to_string().contains("trajectroy"), "{body}");
}

/// Every check answer carries the verdict in a header; `Accept: text/plain` gives the CLI's
/// text report.
#[tokio::test]
async fn scripts_get_the_verdict_in_a_header_and_text_on_request() {
    let s = Server::default().await;
    for (amplitude, verdict) in [(0.05, "pass; certified"), (2.0, "fail")] {
        let res = client()
            .post(s.url("/v1/check"))
            .header("content-type", "application/json")
            .header("accept", "text/plain")
            .body(common::heave_request("hexapod-6x3", amplitude, 5.0))
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200);
        assert_eq!(res.headers()["hexguard-verdict"], verdict);
        assert!(
            res.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("text/plain")
        );
        let text = res.text().await.unwrap();
        let word = verdict.split(';').next().unwrap().to_uppercase();
        assert!(text.starts_with(&word), "{text}");
        assert!(text.contains(&format!("verdict: {verdict}")), "{text}");
    }
}

/// A console export asks what-ifs in the query: a tracking tube (the report says what it
/// took of each margin), a derating (the limits in the report are the derated ones), and a
/// derating that would raise a limit or a negative tube is a 422 naming the field.
#[tokio::test]
async fn a_console_export_asks_for_a_tube_and_a_derating_in_the_query() {
    let s = Server::default().await;
    // Quantised to 0.1 mm as consoles write it.
    let csv = export("time,heave_mm\n", |t, z| format!("{t:.2},{:.1}\n", z * 1e3));
    let (st, _, plain) = check_csv(&s, "&continues_motion=true", &csv).await;
    assert_eq!(st, 200, "{plain}");
    assert!(plain.get("tube").is_none());
    let tube =
        "&continues_motion=true&tracking_error_position_m=0.003&tracking_error_angle_deg=0.05";
    let (st, _, r) = check_csv(&s, tube, &csv).await;
    assert_eq!(st, 200, "{r}");
    assert_eq!(r["verdict"], "pass", "{r}");
    assert!(
        r["summary"].as_str().unwrap().contains("tracking tube"),
        "{}",
        r["summary"]
    );
    assert_eq!(r["tube"]["tracking_error"]["position_m"], 0.003);
    let limits = r["tube"]["limits"].as_array().unwrap();
    let stroke = limits.iter().find(|u| u["kind"] == "stroke_max").unwrap();
    // The stroke takes at least the position error and at most it plus the angle on the
    // 6x3's arms (its platform joints are under 3 m from the platform origin).
    let allowance = stroke["allowance"].as_f64().unwrap();
    assert!(
        (0.003..0.003 + 0.05f64.to_radians() * 3.0).contains(&allowance),
        "{stroke}"
    );
    let commanded = stroke["margin_commanded"].as_f64().unwrap();
    let left = stroke["margin_in_tube"].as_f64().unwrap();
    assert!((commanded - allowance - left).abs() < 1e-12, "{stroke}");
    // The condition number over the tube, at least the commanded one; nothing is left to
    // the commanded motion without a payload.
    let c = &r["tube"]["condition"];
    assert!(
        c["in_tube"].as_f64().unwrap() >= c["commanded"].as_f64().unwrap(),
        "{c}"
    );
    assert_eq!(r["tube"]["commanded_only"], serde_json::json!([]), "{r}");

    // A twentieth of the speed limit (0.075 m/s): the same export now breaks it, against the derated limit.
    let speed = plain["legs"][0]["speed_m_s"].clone();
    let (st, _, r) = check_csv(&s, "&continues_motion=true&derate_speed=0.05", &csv).await;
    assert_eq!(st, 200, "{r}");
    assert_eq!(r["verdict"], "fail", "{r}");
    assert_eq!(r["derated"]["speed"], 0.05);
    let v = r["violations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["kind"] == "speed")
        .unwrap();
    let limit = speed["limit"].as_f64().unwrap() * 0.05;
    assert!(
        (v["limit"].as_f64().unwrap() - limit).abs() < 1e-12,
        "{v} {speed}"
    );
    assert!(
        r["summary"].as_str().unwrap().contains("derated"),
        "{}",
        r["summary"]
    );
    assert_eq!(r["advice"]["status"], "complete", "{}", r["advice"]);
    // The advice can be turned off in the query.
    let query = "&continues_motion=true&derate_speed=0.05&advice=false";
    let (st, _, quiet) = check_csv(&s, query, &csv).await;
    assert_eq!(st, 200, "{quiet}");
    assert!(quiet.get("advice").is_none(), "{quiet}");
    assert_eq!(quiet["violations"], r["violations"]);

    for (query, field) in [
        ("&derate_speed=1.5", "options.derate.speed"),
        (
            "&tracking_error_position_m=-0.001",
            "options.tracking_error.position_m",
        ),
        ("&derate_stroke_m=5", "options.derate.stroke_m"),
    ] {
        assert_problem(&check_csv(&s, query, &csv).await, 422, field);
    }
}

/// Ten minutes of gentle heave and pitch at 100 Hz, quantised as a console writes them,
/// with one 0.2 s heave bump of 6 cm at 400 s.
fn recorded_run_with_a_bump() -> String {
    let mut out = String::from("time,heave_mm,pitch_deg\n");
    for i in 0..=60_000 {
        let t = i as f64 / 100.0;
        let mut h = 0.1 * (std::f64::consts::TAU * 0.05 * t).sin();
        let tb = t - 400.0;
        if (0.0..=0.2).contains(&tb) {
            h += 0.03 * (1.0 - (std::f64::consts::TAU * tb / 0.2).cos());
        }
        let p = 3.0 * (std::f64::consts::TAU * 0.1 * t).sin();
        out.push_str(&format!("{t:.2},{:.1},{p:.3}\n", h * 1e3));
    }
    out
}

/// The bump is one event at 400.00 to 400.20 s (legs and kinds grouped, not 20 rows),
/// driven by heave, with a local remedy that passes when the whole run is checked again
/// with it; the text answer lists the event, and the rows only on request.
#[tokio::test]
async fn one_bump_in_a_recorded_run_is_one_event_with_a_local_remedy() {
    let s = Server::default().await;
    let csv = recorded_run_with_a_bump();
    let path = "/v1/check?platform=flight-simulator&continues_motion=true";
    let (st, _, r) = send(&s, path, &csv, "text/csv").await;
    assert_eq!(st, 200, "{r}");
    assert_eq!(r["verdict"], "fail");
    let events = r["events"].as_array().unwrap();
    assert_eq!(events.len(), 1, "{events:?}");
    let e = &events[0];
    let (start, end) = (e["start_s"].as_f64().unwrap(), e["end_s"].as_f64().unwrap());
    assert!(
        (start - 400.0).abs() < 0.011 && (end - 400.2).abs() < 0.011,
        "{e}"
    );
    assert_eq!(e["binding_kind"], "acceleration", "{e}");
    assert_eq!(e["driven_by"]["dof"], "heave", "{e}");
    assert_eq!(e["legs"].as_array().unwrap().len(), 6);
    assert!(
        r["violation_count"].as_u64().unwrap() > 6,
        "{}",
        r["summary"]
    );
    let advice = &r["advice"];
    assert_eq!(advice["status"], "complete", "{advice}");
    assert_eq!(advice["events"][0]["event"], 0);
    let remedy = &advice["events"][0]["remedy"];
    let scale = remedy["scale"].as_f64().unwrap();
    assert!(scale > 0.0 && scale < 1.0, "{remedy}");
    assert_eq!(remedy["ramp_s"], 1.0);
    assert_eq!(advice["local_remedies_pass"], true, "{advice}");
    assert!(
        advice["summary"]
            .as_str()
            .unwrap()
            .starts_with("At 400.00 to 400.20 s (acceleration, driven by heave"),
        "{advice}"
    );

    // Text: the event and its remedy; the rows on request.
    for (query, rows) in [("", false), ("&rows=true", true)] {
        let res = client()
            .post(s.url(&format!("{path}{query}")))
            .header("content-type", "text/csv")
            .header("accept", "text/plain")
            .body(csv.clone())
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200);
        let text = res.text().await.unwrap();
        assert!(text.contains("\nevents (1 from "), "{text}");
        assert!(
            text.contains("heave 100%") || text.contains("heave 9"),
            "{text}"
        );
        assert!(text.contains("scale to "), "{text}");
        assert_eq!(text.contains("\nviolations ("), rows, "{text}");
    }
}

/// Headers as consoles write them, over HTTP: units in brackets and parentheses, a trailing
/// separator, repeated frames (refused with their 1-based line, or dropped on request), a
/// `columns=` suggestion for names nobody knows, and millimetres without a unit refused
/// instead of failing on every sample.
#[tokio::test]
async fn headers_as_consoles_write_them() {
    let s = Server::default().await;
    let plain = export("time,heave_mm\n", |t, z| format!("{t:.2},{:.1}\n", z * 1e3));
    let (st, _, want) = check_csv(&s, "&continues_motion=true", &plain).await;
    assert_eq!(st, 200, "{want}");
    let bracketed = export("Time [s];Heave (mm);\n", |t, z| {
        format!("{t:.2};{:.1};\n", z * 1e3).replace('.', ",")
    });
    let (st, _, got) = check_csv(&s, "&continues_motion=true", &bracketed).await;
    assert_eq!(st, 200, "{got}");
    assert_eq!(peak(&got), peak(&want));
    assert_eq!(got["warnings"], want["warnings"], "no column left unused");

    // A frame written twice: refused at its line (header line 1, so sample 101 is line 102),
    // or dropped and counted.
    let mut lines: Vec<&str> = plain.lines().collect();
    let twice = lines[101];
    lines.insert(102, twice);
    let doubled = lines.join("\n") + "\n";
    let got = check_csv(&s, "&continues_motion=true", &doubled).await;
    assert_problem(&got, 422, "trajectory.csv.line[103].t");
    assert_problem(&got, 422, "duplicate_times=drop");
    let query = "&continues_motion=true&duplicate_times=drop";
    let (st, _, dropped) = check_csv(&s, query, &doubled).await;
    assert_eq!(st, 200, "{dropped}");
    assert_eq!(peak(&dropped), peak(&want));
    let kinds: Vec<&str> = dropped["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"duplicate_times_dropped"), "{kinds:?}");

    let got = check_csv(&s, "", "Zeit,Hub\n0,1\n0.01,1\n").await;
    assert_problem(&got, 422, "columns=Zeit:t,Hub:<dof>_<unit>");

    // Millimetres with no unit: a refusal naming the header; with the unit said to be
    // metres, the caller meant it: a check (that fails) with the warning.
    let mm = export("time,heave\n", |t, z| format!("{t:.2},{:.1}\n", z * 1e3));
    let got = check_csv(&s, "&continues_motion=true", &mm).await;
    assert_problem(&got, 422, "trajectory.csv.header");
    assert_problem(&got, 422, "heave_mm");
    let metres = mm.replacen("time,heave", "time,heave_m", 1);
    let (st, _, r) = check_csv(&s, "&continues_motion=true&advice=false", &metres).await;
    assert_eq!(st, 200, "{r}");
    assert_eq!(r["verdict"], "fail");
    assert!(
        r["warnings"]
            .to_string()
            .contains("translations_probably_millimetres")
    );
}

/// Ten minutes at 1 kHz (599 001 rows, 28 MB) of heave and pitch with one 0.2 s bump at
/// 300 s, on the flight simulator with its cabin, as a console exports it.
fn long_export_with_a_bump() -> String {
    let mut out = String::with_capacity(30 << 20);
    out.push_str("time_s,heave_m,pitch_deg\n");
    for i in 0..=599_000 {
        let t = i as f64 / 1000.0;
        let e = (t / 5.0).min(1.0);
        let ease = e * e * e * (10.0 - 15.0 * e + 6.0 * e * e);
        let mut z = ease * 0.05 * (std::f64::consts::TAU * 0.1 * t).sin();
        let p = ease * (std::f64::consts::TAU * 0.07 * t).sin();
        let tb = t - 300.0;
        if (0.0..=0.2).contains(&tb) {
            z += 0.03 * (1.0 - (std::f64::consts::TAU * tb / 0.2).cos());
        }
        out.push_str(&format!("{t:.3},{z:.4},{p:.3}\n"));
    }
    out
}

/// The long failing export answers its FAIL within the default budget (30 s): the advice
/// keeps to its share and says whether it finished, with what it found; `advice=false`
/// answers the verdict alone.
#[tokio::test]
async fn a_long_failing_export_gets_its_verdict_within_the_budget() {
    let s = Server::default().await;
    let csv = long_export_with_a_bump();
    let path = "/v1/check?platform=flight-simulator&payload=flight-simulator-cabin";
    let (st, _, r) = send(&s, path, &csv, "text/csv").await;
    assert_eq!(st, 200, "{r}");
    assert_eq!(r["verdict"], "fail");
    assert_eq!(r["samples"], 599_001);
    let events = r["events"].as_array().unwrap();
    assert_eq!(events.len(), 1, "{events:?}");
    assert!((events[0]["start_s"].as_f64().unwrap() - 300.0).abs() < 0.011);
    let advice = &r["advice"];
    let status = advice["status"].as_str().unwrap();
    assert!(["complete", "incomplete"].contains(&status), "{advice}");
    // What the advice found before it stopped is kept: the local remedy comes first.
    if let Some(remedy) = advice["events"][0].get("remedy") {
        assert!(remedy["scale"].as_f64().unwrap() < 1.0, "{advice}");
    }
    let (st, _, quick) = send(&s, &format!("{path}&advice=false"), &csv, "text/csv").await;
    assert_eq!(st, 200);
    assert!(quick.get("advice").is_none(), "{}", quick["advice"]);
    assert_eq!(
        quick["violations"], r["violations"],
        "the same verdict either way"
    );
}
