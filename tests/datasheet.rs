//! The datasheet endpoints over HTTP: the envelope agrees with the check it is computed
//! from, the frequencies and the scan answer from curl, bad options are 4xx naming the field,
//! and a check warns when its content reaches half the lowest natural frequency.

use serde_json::{Value, json};

mod common;

async fn post(s: &common::Server, path: &str, body: Value) -> (u16, Value) {
    let (status, _, v) = common::post(s, path, &body.to_string()).await;
    (status, v)
}

/// A check of `trajectory` on the 6x3 with its payload: its verdict.
async fn verdict(s: &common::Server, trajectory: Value) -> String {
    let body = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "trajectory": trajectory, "options": {"advice": false, "tipover": false}});
    let (status, v) = post(s, "/v1/check", body).await;
    assert_eq!(status, 200, "{v}");
    v["verdict"].as_str().unwrap().to_string()
}

fn sinusoid(dof: &str, amplitude: f64, hz: f64) -> Value {
    // A steady sinusoid, as the datasheet's chart assumes: already going at t = 0.
    json!({"continues_motion": true, "analytic": {"duration_s": 1.25 / hz, "sample_rate_hz": 400.0 * hz,
        dof: {"sinusoids": [{"amplitude": amplitude, "frequency_hz": hz}]}}})
}

/// The heave excursion and a chart point, checked back through /v1/check: a little inside
/// passes, a little outside fails. The datasheet and the verdict cannot disagree.
#[tokio::test]
async fn the_envelope_is_what_the_check_allows() {
    let s = common::Server::default().await;
    let body = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "envelope": {"frequencies_hz": [0.5, 2.0], "pairs": [["surge", "pitch"]], "directions": 12}});
    let (status, env) = post(&s, "/v1/envelope", body).await;
    assert_eq!(status, 200, "{env}");
    assert_eq!(env["with_forces"], true);
    let heave = env["dofs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["dof"] == "heave")
        .unwrap();
    let up = heave["positive"]["value"].as_f64().unwrap();
    let binding = &heave["positive"]["binding"];
    assert!(
        ["stroke_retracted", "stroke_extended"].contains(&binding["kind"].as_str().unwrap()),
        "{binding}"
    );
    assert!(binding["text"].as_str().unwrap().contains("stroke"));
    assert!(binding["leg"].as_u64().is_some() && binding["leg_name"].is_string());
    let still = |h: f64| json!({"analytic": {"duration_s": 1.0, "sample_rate_hz": 10.0, "heave": {"offset": h}}});
    assert_eq!(verdict(&s, still(up - 1e-3)).await, "pass");
    assert_eq!(verdict(&s, still(up + 1e-3)).await, "fail");
    let chart = env["amplitude_frequency"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["dof"] == "heave")
        .unwrap();
    let point = &chart["points"][1];
    assert_eq!(point["frequency_hz"], 2.0);
    let a = point["amplitude"].as_f64().unwrap();
    // The bound takes the rate limits at neutral; the sinusoid's extremes are elsewhere.
    let bound = point["bound"].as_f64().unwrap();
    assert!((a / bound - 1.0).abs() < 0.1, "{point}");
    assert_eq!(verdict(&s, sinusoid("heave", 0.98 * a, 2.0)).await, "pass");
    assert_eq!(verdict(&s, sinusoid("heave", 1.05 * a, 2.0)).await, "fail");
    let polygon = &env["combined"][0];
    assert_eq!(polygon["dofs"], json!(["surge", "pitch"]));
    assert_eq!(polygon["vertices"].as_array().unwrap().len(), 12);
}

#[tokio::test]
async fn frequencies_and_scan_answer_and_bad_options_name_their_field() {
    let s = common::Server::default().await;
    let (status, f) = post(
        &s,
        "/v1/frequencies",
        json!({"platform": "hydraulic-natural-frequency", "poses": [{"pose": {}}, {"pose": {"heave": 0.3}}]}),
    )
    .await;
    assert_eq!(status, 200, "{f}");
    let hz: Vec<f64> = f["results"][0]["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(hz.windows(2).all(|w| w[0] <= w[1]), "{hz:?}");
    assert!((hz[0] - 19.85).abs() < 0.01, "{hz:?}");
    assert!(f["results"][1]["modes"][0]["dominant"].is_string());

    let (status, e) = post(
        &s,
        "/v1/frequencies",
        json!({"platform": "hexapod-6x3", "pose": {"pose": {}}}),
    )
    .await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["errors"][0]["field"], "dynamics.payload");

    let (status, r) = post(
        &s,
        "/v1/workspace/scan",
        json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
               "scan": {"points_per_dof": 3}}),
    )
    .await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["grid_poses"], 729);
    assert!(r["poses_evaluated"].as_u64().unwrap() >= 729);
    let metrics: Vec<&str> = r["worst"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["metric"].as_str().unwrap())
        .collect();
    for m in [
        "condition_number",
        "joint_angle",
        "force_ratio",
        "natural_frequency",
    ] {
        assert!(metrics.contains(&m), "{metrics:?}");
    }

    for (path, body, field) in [
        (
            "/v1/workspace/scan",
            json!({"platform": "hexapod-6x3", "scan": {"points_per_dof": 40}}),
            "scan.points_per_dof",
        ),
        (
            "/v1/envelope",
            json!({"platform": "hexapod-6x3", "envelope": {"frequencies_hz": [-1.0]}}),
            "envelope.frequencies_hz[0]",
        ),
        (
            "/v1/envelope",
            json!({"platform": "hexapod-6x3", "envelope": {"pairs": [["heave", "heave"]]}}),
            "envelope.pairs[0]",
        ),
    ] {
        let (status, e) = post(&s, path, body).await;
        assert_eq!(status, 422, "{path}: {e}");
        assert_eq!(e["errors"][0]["field"], field, "{e}");
    }
}

/// The large hydraulic hexapod's lowest mode is 19.85 Hz: a 12 Hz heave reaches above half
/// of it and is warned about; a 2 Hz one is not.
#[tokio::test]
async fn a_check_warns_near_the_natural_frequency() {
    let s = common::Server::default().await;
    for (hz, warned) in [(12.0, true), (2.0, false)] {
        let body = json!({"platform": "hydraulic-natural-frequency", "trajectory": {"continues_motion": true, "analytic": {
            "duration_s": 1.0, "sample_rate_hz": 1000.0,
            "heave": {"sinusoids": [{"amplitude": 0.0005, "frequency_hz": hz}]}}}});
        let (status, r) = post(&s, "/v1/check", body).await;
        assert_eq!(status, 200, "{r}");
        let nf = &r["natural_frequency"];
        assert!(
            (nf["lowest_hz"].as_f64().unwrap() - 19.85).abs() < 0.1,
            "{nf}"
        );
        assert_eq!(nf["content_above_half_frequency"], warned, "{nf}");
        // No warnings at all leaves the field out.
        let kinds: Vec<&str> = r["warnings"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|w| w["kind"].as_str().unwrap())
            .collect();
        assert_eq!(
            kinds.contains(&"near_natural_frequency"),
            warned,
            "{kinds:?}"
        );
    }
}
