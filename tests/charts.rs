//! Charts over HTTP (`?chart=`, `?charts=true`, `/v1/envelope?chart=`) and from the CLI
//! (`--charts DIR`), against the real server and binary.

mod common;

use std::process::Command;

use common::{Server, assert_problem, post, send};
use serde_json::json;

fn failing() -> String {
    json!({
        "platform": "hexapod-6x3",
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": 6, "sample_rate_hz": 200,
            "soft_start": {"duration_s": 1},
            "heave": {"sinusoids": [{"amplitude": 0.6, "frequency_hz": 0.4}]}}},
        "dynamics": {"payload": "6x3-top-assembly"}
    })
    .to_string()
}

#[tokio::test]
async fn one_chart_is_svg_with_the_verdict_and_the_same_bytes_each_time() {
    let server = Server::default().await;
    let get = || async {
        let res = common::client()
            .post(server.url("/v1/check?chart=strokes"))
            .header("content-type", "application/json")
            .header("accept", "image/svg+xml")
            .body(failing())
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200);
        assert_eq!(res.headers()["content-type"], "image/svg+xml");
        assert_eq!(res.headers()["hexguard-verdict"], "fail");
        res.text().await.unwrap()
    };
    let (a, b) = (get().await, get().await);
    assert_eq!(a, b);
    let doc = roxmltree::Document::parse(&a).unwrap();
    assert_eq!(doc.root_element().attribute("width"), Some("1200"));
    assert!(a.contains("FAIL - hexapod-6x3 - leg strokes"));
}

#[tokio::test]
async fn every_chart_comes_with_the_report_and_missing_ones_are_refused_by_field() {
    let server = Server::default().await;
    let (s, ct, body) = post(&server, "/v1/check?charts=true", &failing()).await;
    assert_eq!((s, ct.as_str()), (200, "application/json"));
    assert_eq!(body["verdict"], "fail");
    assert!(body.get("series").is_none(), "no series unless asked");
    let kinds: Vec<_> = body["charts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        ["strokes", "speeds", "forces", "tipover", "frequencies"]
    );
    for c in body["charts"].as_array().unwrap() {
        assert!(c["svg"].as_str().unwrap().starts_with("<svg"));
        assert!(!c["frames"].as_array().unwrap().is_empty());
    }
    let got = post(&server, "/v1/check?chart=hinges", &failing()).await;
    assert_problem(&got, 422, "query.chart");
    let got = post(&server, "/v1/check?chart=sideways", &failing()).await;
    assert_problem(&got, 400, "query");
    let got = post(&server, "/v1/check?chart=strokes&charts=true", &failing()).await;
    assert_problem(&got, 400, "query.charts");
    let res = common::client()
        .post(server.url("/v1/check"))
        .header("content-type", "application/json")
        .header("accept", "image/svg+xml")
        .body(failing())
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 400);
    assert!(res.text().await.unwrap().contains("query.chart"));
}

#[tokio::test]
async fn a_console_export_gets_its_chart_and_typos_in_its_query_are_still_refused() {
    let server = Server::default().await;
    let csv = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/console/3-hard-landing.csv"
    ))
    .unwrap();
    let path = "/v1/check?platform=flight-simulator&axes=aerospace&chart=speeds";
    let (s, ct, body) = send(&server, path, &csv, "text/csv").await;
    assert_eq!((s, ct.as_str()), (200, "image/svg+xml"), "{body}");
    assert!(
        body.as_str()
            .unwrap()
            .contains("FAIL - flight-simulator - leg speeds")
    );
    let got = send(
        &server,
        "/v1/check?platform=flight-simulator&chrat=speeds",
        &csv,
        "text/csv",
    )
    .await;
    assert_problem(&got, 400, "chrat");
}

#[tokio::test]
async fn the_datasheet_draws_its_envelope_and_polygons() {
    let server = Server::default().await;
    let req = json!({"platform": "hexapod-6x3", "envelope": {"frequencies_hz": [0.3, 2.0], "directions": 12}}).to_string();
    for kind in ["envelope", "polygons"] {
        let (s, ct, body) = post(&server, &format!("/v1/envelope?chart={kind}"), &req).await;
        assert_eq!((s, ct.as_str()), (200, "image/svg+xml"), "{kind}: {body}");
        roxmltree::Document::parse(body.as_str().unwrap()).unwrap();
    }
    let got = post(&server, "/v1/envelope?chart=strokes", &req).await;
    assert_problem(&got, 422, "query.chart");
    let (s, _, body) = post(&server, "/v1/envelope", &req).await;
    assert_eq!(s, 200);
    assert!(body["dofs"].is_array());
}

#[test]
fn the_cli_writes_every_chart_into_a_folder() {
    let dir = std::env::temp_dir().join(format!("hexguard-charts-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_hexguard"))
        .args([
            "check",
            "--platform",
            "flight-simulator",
            "--axes",
            "aerospace",
            "--trajectory",
        ])
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/console/3-hard-landing.csv"
        ))
        .arg("--charts")
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["speeds.svg", "strokes.svg"]);
    let svg = std::fs::read_to_string(dir.join("strokes.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    // A folder that cannot be made is an input error (exit 2) naming the option.
    let out = Command::new(env!("CARGO_BIN_EXE_hexguard"))
        .args(["check", "--platform", "flight-simulator", "--trajectory"])
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/console/1-takeoff-roll.csv"
        ))
        .args(["--charts", "/proc/hexguard-no/charts"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--charts"));
}

/// The tip-over chart of a check written in aerospace axes (y and z flipped) titles its yaw
/// "0", not the "-0" a flipped zero prints as.
#[tokio::test]
async fn a_flipped_zero_yaw_is_titled_zero() {
    let server = Server::default().await;
    let mut body: serde_json::Value = serde_json::from_str(&failing()).unwrap();
    body["trajectory"]["axes"] = json!("aerospace");
    let res = common::client()
        .post(server.url("/v1/check?chart=tipover"))
        .header("content-type", "application/json")
        .header("accept", "image/svg+xml")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    let svg = res.text().await.unwrap();
    assert!(svg.contains("yaw 0 deg"), "{svg}");
    assert!(!svg.contains("-0 deg"), "{svg}");
}
