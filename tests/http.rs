//! The service over real HTTP: every endpoint, and every kind of bad input getting a clear
//! problem+json answer.

mod common;

use std::time::{Duration, Instant};

use common::*;
use hexguard::service::api::ServiceConfig;
use serde_json::json;

#[tokio::test]
async fn health_platforms_and_request_ids() {
    let s = Server::default().await;
    let res = client().get(s.url("/healthz")).send().await.unwrap();
    assert_eq!(res.status(), 200);
    assert!(res.headers().get("x-request-id").is_some());
    let res = client()
        .get(s.url("/healthz"))
        .header("x-request-id", "abc-123")
        .send()
        .await
        .unwrap();
    assert_eq!(
        res.headers()["x-request-id"],
        "abc-123",
        "a caller's id is echoed"
    );

    let list: serde_json::Value = client()
        .get(s.url("/v1/platforms"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, hexguard::model::presets::NAMES);
    let two = list
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "two-dof-universal")
        .unwrap();
    assert_eq!(two["free_dofs"], json!(["roll", "pitch"]));

    let one: serde_json::Value = client()
        .get(s.url("/v1/platforms/hexapod-6x3"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(one["description"]["legs"].as_array().unwrap().len(), 9);
    assert!(
        !one["description"]["assumptions"]
            .as_array()
            .unwrap()
            .is_empty()
    );

    let res = client()
        .get(s.url("/v1/platforms/nope"))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 404);
    let body: serde_json::Value = res.json().await.unwrap();
    assert!(
        body["detail"].as_str().unwrap().contains("hexapod-6x3"),
        "{body}"
    );
}

#[tokio::test]
async fn docs_and_openapi_are_served() {
    let s = Server::default().await;
    let spec: serde_json::Value = client()
        .get(s.url("/openapi.json"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(spec["paths"]["/v1/check"]["post"].is_object());
    let res = client().get(s.url("/docs/")).send().await.unwrap();
    assert_eq!(res.status(), 200);
    let page = res.text().await.unwrap();
    assert!(
        page.contains("swagger"),
        "the docs page is the vendored Swagger UI"
    );
}

#[tokio::test]
async fn check_passes_and_fails_with_intervals() {
    let s = Server::default().await;
    let (st, _, body) = post(&s, "/v1/check", &heave_request("hexapod-6x3", 0.05, 10.0)).await;
    assert_eq!(st, 200, "{body}");
    assert_eq!(body["verdict"], "pass");
    assert_eq!(body["samples"], 10001);
    assert!(body.get("series").is_none(), "no series unless asked");

    let (st, _, body) = post(&s, "/v1/check", &heave_request("hexapod-6x3", 0.8, 7.0)).await;
    assert_eq!(st, 200);
    assert_eq!(body["verdict"], "fail");
    let v = &body["violations"][0];
    for key in [
        "kind",
        "leg",
        "start_s",
        "end_s",
        "peak",
        "peak_time_s",
        "limit",
        "excess",
        "unit",
    ] {
        assert!(v.get(key).is_some(), "violation lacks {key}: {v}");
    }
    assert!(body["summary"].as_str().unwrap().starts_with("FAIL"));
}

#[tokio::test]
async fn csv_and_json_rows_give_the_same_report() {
    let s = Server::default().await;
    let n = 400;
    let mut csv = String::from("t,surge,sway,heave,roll,pitch,yaw\n");
    let mut rows = Vec::new();
    for i in 0..n {
        let t = i as f64 * 0.01;
        let row = [
            t,
            0.1 * t.sin(),
            0.0,
            0.2 * (2.0 * t).sin(),
            2.0 * t.sin(),
            0.0,
            1.0 * t.cos(),
        ];
        csv.push_str(
            &row.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(","),
        );
        csv.push('\n');
        rows.push(row.to_vec());
    }
    let (st, _, from_csv) = send(&s, "/v1/check?platform=hexapod-6x3", &csv, "text/csv").await;
    assert_eq!(st, 200, "{from_csv}");
    let req = json!({"platform": "hexapod-6x3", "trajectory": {"rows": rows}}).to_string();
    let (_, _, from_json) = post(&s, "/v1/check", &req).await;
    // JSON numbers are parsed to within an ulp (serde_json's fast path), CSV numbers exactly:
    // the reports agree to rounding, amplified at most by the 1/h^2 of the differences.
    assert_close(&from_csv, &from_json, 1e-9);
    assert_eq!(from_csv["derivatives"]["source"], "differenced");
    assert_eq!(from_csv["derivatives"]["method"], "smooth");

    let (st, _, bad) = send(&s, "/v1/check", &csv, "text/csv").await;
    assert_eq!(st, 400, "{bad}");
    assert!(bad.to_string().contains("query.platform"));
    let csv_nan =
        "t,surge,sway,heave,roll,pitch,yaw\n0,0,0,0,0,0,0\n0.1,NaN,0,0,0,0,0\n0.2,0,0,0,0,0,0\n";
    assert_problem(
        &send(&s, "/v1/check?platform=hexapod-6x3", csv_nan, "text/csv").await,
        422,
        "trajectory.csv.line[3].surge",
    );
    let csv_inf =
        "t,surge,sway,heave,roll,pitch,yaw\n0,0,0,0,0,0,0\n0.1,0,0,0,inf,0,0\n0.2,0,0,0,0,0,0\n";
    assert_problem(
        &send(&s, "/v1/check?platform=hexapod-6x3", csv_inf, "text/csv").await,
        422,
        "finite",
    );
}

/// Two JSON values equal but for numbers, which agree to `rel` (relative to max(1, |x|)).
fn assert_close(a: &serde_json::Value, b: &serde_json::Value, rel: f64) {
    use serde_json::Value::*;
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= rel * x.abs().max(1.0), "{x} vs {y}");
        }
        (Array(x), Array(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter().zip(y).for_each(|(x, y)| assert_close(x, y, rel));
        }
        (Object(x), Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>());
            x.iter().for_each(|(k, v)| assert_close(v, &y[k], rel));
        }
        _ => assert_eq!(a, b),
    }
}

#[tokio::test]
async fn series_on_request() {
    let s = Server::default().await;
    let mut req: serde_json::Value =
        serde_json::from_str(&heave_request("flight-simulator", 0.1, 2.0)).unwrap();
    req["options"] = json!({"series_every": 50});
    let (st, _, body) = post(&s, "/v1/check", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert_eq!(body["series"]["time_s"].as_array().unwrap().len(), 41);
    assert_eq!(body["series"]["length_m"][0].as_array().unwrap().len(), 6);
}

#[tokio::test]
async fn inverse_and_forward_kinematics_round_trip() {
    let s = Server::default().await;
    let req = json!({"platform": "hexapod-6x3", "pose": {"pose": {"heave": 0.2, "yaw": 2.0}, "velocity": {"heave": 0.1}}});
    let (st, _, ik) = post(&s, "/v1/kinematics/inverse", &req.to_string()).await;
    assert_eq!(st, 200, "{ik}");
    let r = &ik["results"][0];
    assert_eq!(r["legs"].as_array().unwrap().len(), 9);
    assert_eq!(r["jacobian"].as_array().unwrap().len(), 9);
    assert!(r["condition_number"].as_f64().unwrap() > 1.0);
    let lengths: Vec<f64> = r["legs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["length_m"].as_f64().unwrap())
        .collect();

    let (st, _, fk) = post(
        &s,
        "/v1/kinematics/forward",
        &json!({"platform": "hexapod-6x3", "lengths_m": lengths}).to_string(),
    )
    .await;
    assert_eq!(st, 200, "{fk}");
    let off = &fk["results"][0]["offset"];
    assert!((off["heave"].as_f64().unwrap() - 0.2).abs() < 1e-9, "{fk}");
    assert!((off["yaw"].as_f64().unwrap() - 2.0).abs() < 1e-7, "{fk}");
    assert!(fk["results"][0]["residual_m"].as_f64().unwrap() <= 1e-9);

    let batch =
        json!({"platform": "flight-simulator", "poses": [{"pose": {}}, {"pose": {"surge": 0.1}}]});
    let (st, _, ik) = post(&s, "/v1/kinematics/inverse", &batch.to_string()).await;
    assert_eq!(st, 200);
    assert_eq!(ik["results"].as_array().unwrap().len(), 2);

    let bad = json!({"platform": "hexapod-6x3", "lengths_m": [1.0, 2.0]});
    assert_problem(
        &post(&s, "/v1/kinematics/forward", &bad.to_string()).await,
        422,
        "lengths_m",
    );
    let moved = json!({"platform": "two-dof-universal", "pose": {"pose": {"surge": 0.01}}});
    assert_problem(
        &post(&s, "/v1/kinematics/inverse", &moved.to_string()).await,
        422,
        "pose.pose.surge",
    );
}

#[tokio::test]
async fn malformed_bodies_are_400_naming_the_field() {
    let s = Server::default().await;
    assert_problem(
        &post(&s, "/v1/check", "{not json").await,
        400,
        "key must be a string",
    );
    let unknown = json!({"platform": "hexapod-6x3", "trajectory": {"rows": [[0,0,0,0,0,0,0]]}, "optoins": {}});
    assert_problem(
        &post(&s, "/v1/check", &unknown.to_string()).await,
        400,
        "optoins",
    );
    // serde_json refuses numbers beyond f64: a non-finite number cannot arrive as JSON.
    let inf = r#"{"platform":"hexapod-6x3","trajectory":{"rows":[[0,1e999,0,0,0,0,0]]}}"#;
    assert_problem(
        &post(&s, "/v1/check", inf).await,
        400,
        "trajectory.rows[0][1]",
    );
    let width = json!({"platform": "hexapod-6x3", "trajectory": {"rows": [[0, 1, 2]]}});
    assert_problem(
        &post(&s, "/v1/check", &width.to_string()).await,
        400,
        "13 (with the 6 rates) or 19",
    );
    let leg = json!({"platform": {"name": "x", "legs": [{"min_length_m": "long"}]}, "trajectory": {"rows": []}});
    assert_problem(
        &post(&s, "/v1/check", &leg.to_string()).await,
        400,
        "platform.legs[0].min_length_m",
    );
    let res = client()
        .post(s.url("/v1/check"))
        .body("{}")
        .header("content-type", "application/xml")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 415);
    let res = client().get(s.url("/v1/check")).send().await.unwrap();
    assert_eq!(res.status(), 405);
    assert_eq!(res.headers()["content-type"], "application/problem+json");
}

#[tokio::test]
async fn bad_trajectories_are_422() {
    let s = Server::default().await;
    let req = |traj: serde_json::Value| {
        json!({"platform": "hexapod-6x3", "trajectory": traj}).to_string()
    };
    assert_problem(
        &post(&s, "/v1/check", &req(json!({"rows": []}))).await,
        422,
        "no samples",
    );
    let back = json!({"rows": [[0,0,0,0,0,0,0],[0.2,0,0,0,0,0,0],[0.1,0,0,0,0,0,0]]});
    assert_problem(
        &post(&s, "/v1/check", &req(back)).await,
        422,
        "trajectory.rows[2][0]",
    );
    let same = json!({"rows": [[0,0,0,0,0,0,0],[0,0,0,0,0,0,0],[0.1,0,0,0,0,0,0]]});
    assert_problem(
        &post(&s, "/v1/check", &req(same)).await,
        422,
        "strictly increase",
    );
    assert_problem(
        &post(&s, "/v1/check", &req(json!({}))).await,
        422,
        "exactly one of",
    );
    let no_rate = json!({"analytic": {"duration_s": 1, "sample_rate_hz": 0}});
    assert_problem(
        &post(&s, "/v1/check", &req(no_rate)).await,
        422,
        "trajectory.analytic.sample_rate_hz",
    );
    let long = json!({"analytic": {"duration_s": 1e9, "sample_rate_hz": 100}});
    assert_problem(
        &post(&s, "/v1/check", &req(long)).await,
        422,
        "longer than the limit of 3600",
    );
    let many = json!({"analytic": {"duration_s": 3000, "sample_rate_hz": 5000}});
    assert_problem(
        &post(&s, "/v1/check", &req(many)).await,
        413,
        "15000001 samples",
    );
    let freq = json!({"analytic": {"duration_s": 1, "sample_rate_hz": 10, "roll": {"sinusoids": [{"amplitude": 1}]}}});
    assert_problem(
        &post(&s, "/v1/check", &req(freq)).await,
        422,
        "trajectory.analytic.roll.sinusoids[0].frequency_hz",
    );
    let wave = json!({"amplitude": 0.01, "frequency_hz": 1});
    let waves: Vec<_> = (0..65).map(|_| wave.clone()).collect();
    let absurd =
        json!({"analytic": {"duration_s": 1, "sample_rate_hz": 10, "heave": {"sinusoids": waves}}});
    assert_problem(
        &post(&s, "/v1/check", &req(absurd)).await,
        422,
        "65 sinusoids in all is more than the limit of 64",
    );
    let pivot = json!({"platform": "two-dof-universal", "trajectory": {"rows": [[0,0,0,0,1,0,0],[0.1,0,0,0,1,0,2],[0.2,0,0,0,1,0,0]]}});
    assert_problem(
        &post(&s, "/v1/check", &pivot.to_string()).await,
        422,
        "yaw moves",
    );
    assert_problem(
        &post(&s, "/v1/check", &heave_request("nope", 0.1, 1.0)).await,
        404,
        "no platform named 'nope' is registered or built in",
    );
}

/// A description with six legs for tests to break.
fn hexapod() -> serde_json::Value {
    json!({
        "name": "test-hexapod",
        "symmetric": {
            "base_radius_m": 1.0, "platform_radius_m": 0.6,
            "base_pair_separation_deg": 20, "platform_pair_separation_deg": 20,
            "neutral_height_m": 0.8,
            "leg": {"min_length_m": 0.7, "max_length_m": 1.3, "max_speed_m_s": 1, "max_acceleration_m_s2": 10}
        }
    })
}

#[tokio::test]
async fn bad_platforms_are_422_naming_the_field() {
    let s = Server::default().await;
    let req = |p: serde_json::Value| {
        json!({"platform": p, "trajectory": {"rows": [[0,0,0,0,0,0,0],[0.1,0,0,0,0,0,0],[0.2,0,0,0,0,0,0]]}}).to_string()
    };
    let (st, _, ok) = post(&s, "/v1/check", &req(hexapod())).await;
    assert_eq!(st, 200, "{ok}");

    let mut p = hexapod();
    p["symmetric"]["leg"]["min_length_m"] = json!(1.5);
    assert_problem(
        &post(&s, "/v1/check", &req(p)).await,
        422,
        "platform.symmetric.leg.min_length_m",
    );

    let mut p = hexapod();
    p["symmetric"]["neutral_height_m"] = json!(2.0);
    assert_problem(
        &post(&s, "/v1/check", &req(p)).await,
        422,
        "outside its length range",
    );

    // Six vertical legs: every Jacobian row is [0, 0, 1, ...]; the pose is singular.
    let legs: Vec<serde_json::Value> = (0..6)
        .map(|i| {
            let a = (i as f64 * 60.0f64).to_radians();
            let (x, y) = (a.cos(), a.sin());
            json!({"base_joint_m": [x, y, 0], "platform_joint_m": [x, y, 0], "min_length_m": 0.5, "max_length_m": 1.5,
                   "max_speed_m_s": 1, "max_acceleration_m_s2": 10})
        })
        .collect();
    let vertical = json!({"name": "vertical", "legs": legs, "neutral_pose": {"z_m": 1.0}});
    assert_problem(
        &post(&s, "/v1/check", &req(vertical)).await,
        422,
        "singular at its neutral pose",
    );

    let mut p = hexapod();
    let leg = json!({"base_joint_m": [1, 0, 0], "platform_joint_m": [0.6, 0, 0], "min_length_m": 0.7, "max_length_m": 1.3,
                     "max_speed_m_s": 1, "max_acceleration_m_s2": 10});
    p["legs"] = json!([leg.clone(), leg]);
    assert_problem(
        &post(&s, "/v1/check", &req(p)).await,
        422,
        "coincident legs",
    );

    let few = json!({"name": "few", "legs": [{"base_joint_m": [1, 0, 0], "platform_joint_m": [0.5, 0, 0], "min_length_m": 0.5,
                     "max_length_m": 1.5, "max_speed_m_s": 1, "max_acceleration_m_s2": 10}], "neutral_pose": {"z_m": 1.0}});
    assert_problem(
        &post(&s, "/v1/check", &req(few)).await,
        422,
        "1 actuated legs cannot drive 6",
    );

    let mut p = hexapod();
    let many: Vec<_> = (0..100_000)
        .map(|i| {
            json!({"base_joint_m": [1, i, 0], "platform_joint_m": [0.6, 0, 0],
        "min_length_m": 0.7, "max_length_m": 1.3, "max_speed_m_s": 1, "max_acceleration_m_s2": 10})
        })
        .collect();
    p["legs"] = json!(many);
    assert_problem(
        &post(&s, "/v1/check", &req(p)).await,
        422,
        "100006 legs is more than the limit of 64",
    );

    let mut p = hexapod();
    p["symmetric"]["base_radius_m"] = json!(-1);
    p["singularity_limit"] = json!(0.5);
    let got = post(&s, "/v1/check", &req(p)).await;
    assert_problem(&got, 422, "platform.symmetric.base_radius_m");
    assert_problem(&got, 422, "platform.singularity_limit");
}

#[tokio::test]
async fn size_limits_give_413() {
    let config = ServiceConfig {
        max_body_bytes: 2000,
        ..Default::default()
    };
    let s = Server::start(config).await;
    let rows: Vec<[f64; 7]> = (0..200)
        .map(|i| [i as f64 * 0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let big = json!({"platform": "hexapod-6x3", "trajectory": {"rows": rows}}).to_string();
    assert_problem(
        &post(&s, "/v1/check", &big).await,
        413,
        "larger than the service's limit",
    );

    let mut config = ServiceConfig::default();
    config.limits.trajectory.max_samples = 100;
    let s = Server::start(config.clone()).await;
    assert_problem(
        &post(&s, "/v1/check", &big).await,
        413,
        "200 samples is more than the limit of 100",
    );
    config.limits.max_batch = 1;
    let s = Server::start(config).await;
    let batch = json!({"platform": "hexapod-6x3", "poses": [{}, {}]});
    assert_problem(
        &post(&s, "/v1/kinematics/inverse", &batch.to_string()).await,
        413,
        "limit of 1",
    );
}

/// A check past the time budget gets a 503 problem; the server answers afterwards.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn timeout_is_503_and_the_server_lives_on() {
    let config = ServiceConfig {
        request_timeout: Duration::from_millis(1),
        ..Default::default()
    };
    let s = Server::start(config).await;
    let got = post(&s, "/v1/check", &heave_request("hexapod-6x3", 0.1, 500.0)).await;
    assert_problem(&got, 503, "time limit");
    let res = client().get(s.url("/healthz")).send().await.unwrap();
    assert!(res.status() == 200 || res.status() == 503);
}

/// POST a check in the background.
fn spawn_check(s: &Server, body: String) -> tokio::task::JoinHandle<reqwest::Response> {
    let url = s.url("/v1/check");
    tokio::spawn(async move {
        client()
            .post(url)
            .header("content-type", "application/json")
            .body(body)
            .send()
            .await
            .unwrap()
    })
}

/// With one CPU worker busy on a long check, health checks are still answered first: the
/// check runs off the async threads.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_long_check_does_not_stall_other_callers() {
    let mut config = ServiceConfig {
        cpu_workers: 1,
        request_timeout: Duration::from_secs(600),
        ..Default::default()
    };
    config.limits.trajectory.max_samples = 2_000_000;
    let s = Server::start(config).await;
    let long = spawn_check(&s, heave_request("hexapod-6x3", 0.1, 1500.0));
    tokio::time::sleep(Duration::from_millis(50)).await;
    for _ in 0..5 {
        let res = client().get(s.url("/healthz")).send().await.unwrap();
        assert_eq!(res.status(), 200);
    }
    assert!(
        !long.is_finished(),
        "the health checks were answered while the check still ran"
    );
    assert_eq!(long.await.unwrap().status(), 200);
}

/// On shutdown the request in flight still gets its answer.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn graceful_shutdown_finishes_requests_in_flight() {
    let mut s = Server::start(ServiceConfig {
        request_timeout: Duration::from_secs(600),
        ..Default::default()
    })
    .await;
    let inflight = spawn_check(&s, heave_request("hexapod-6x3", 0.1, 500.0));
    tokio::time::sleep(Duration::from_millis(50)).await;
    s.shutdown();
    let res = inflight.await.unwrap();
    assert_eq!(res.status(), 200);
    let body: serde_json::Value = res.json().await.unwrap();
    assert_eq!(body["samples"], 500_001);
    s.handle.await.unwrap().unwrap();
}

#[tokio::test]
async fn dynamics_endpoint_and_check_with_payload() {
    let s = Server::default().await;
    // Static, neutral: the 6x3 with its top assembly; the gas springs carry most of the weight.
    let req = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}, "state": {}});
    let (st, _, body) = post(&s, "/v1/dynamics/inverse", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    let legs = body["results"][0]["legs"].as_array().unwrap();
    assert_eq!(legs.len(), 9);
    let up: f64 = legs.iter().map(|l| l["force_n"].as_f64().unwrap()).sum();
    assert!(up > 0.0);
    assert_eq!(
        body["results"][0]["gas_pressure_pa"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    assert!(body["massless_legs"].as_array().unwrap().is_empty());

    // The two-DOF platform: two actuators and the joint's reactions.
    let req = json!({"platform": "two-dof-universal", "dynamics": {"payload": "two-dof-load", "gravity_m_s2": 9.81},
                     "state": {"pose": {"roll": 5}}});
    let (st, _, body) = post(&s, "/v1/dynamics/inverse", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert!(
        body["results"][0]["reaction_force_n"][2].as_f64().unwrap() > 100.0,
        "{body}"
    );
    assert_eq!(body["massless_legs"], json!(["A1", "A2"]));

    // A check with a payload reports forces; with a tiny capacity the forces are violations.
    let mut req: serde_json::Value =
        serde_json::from_str(&heave_request("flight-simulator", 0.2, 7.0)).unwrap();
    req["dynamics"] = json!({"payload": {"mass_kg": 14000, "com_m": [0, 0, 1.0],
        "inertia_kg_m2": [[20000, 0, 0], [0, 30000, 0], [0, 0, 25000]]}});
    let (st, _, body) = post(&s, "/v1/check", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert_eq!(body["dynamics"]["moving_mass_kg"], 14000.0);
    assert!(
        body["dynamics"]["legs"][0]["max_push_n"].as_f64().unwrap() > 14000.0 * 9.8 / 6.0 * 0.9
    );
    // In a tube of 0.5 m/s^2 of joint acceleration the actuators' push and pull are widened
    // over its accelerations: the push limit gives up some of its margin, and the answer
    // says which limits were widened in part and which not at all.
    let mut tubed = req.clone();
    tubed["options"] = json!({"tracking_error": {"acceleration_m_s2": 0.5}});
    let (st, _, t) = post(&s, "/v1/check", &tubed.to_string()).await;
    assert_eq!(st, 200, "{t}");
    assert_eq!(
        t["tube"]["partly_widened"],
        json!(["force_push", "force_pull"]),
        "{t}"
    );
    assert_eq!(
        t["tube"]["commanded_only"],
        json!(["force_distribution"]),
        "{t}"
    );
    let limits = t["tube"]["limits"].as_array().unwrap();
    let push = limits.iter().find(|u| u["kind"] == "force_push").unwrap();
    assert_eq!(push["unit"], "N", "{push}");
    let allowance = push["allowance"].as_f64().unwrap();
    assert!(allowance > 14000.0 * 0.5 / 6.0, "{push}");
    let margin = |k: &str| push[k].as_f64().unwrap();
    assert!((margin("margin_commanded") - allowance - margin("margin_in_tube")).abs() < 1e-6);
    let mut weak = req.clone();
    weak["platform"] =
        serde_json::to_value(hexguard::model::presets::description("flight-simulator").unwrap())
            .unwrap();
    weak["platform"]["symmetric"]["leg"]["actuator"] =
        json!({"kind": "given", "max_push_n": 1000, "max_pull_n": 1000});
    let (st, _, body) = post(&s, "/v1/check", &weak.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert!(
        body["violations"]
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v["kind"] == "force_push" && v["unit"] == "N"),
        "{body}"
    );

    let bad = json!({"platform": "hexapod-6x3", "dynamics": {"payload": {"mass_kg": 10, "inertia_kg_m2": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}}, "state": {}});
    assert_problem(
        &post(&s, "/v1/dynamics/inverse", &bad.to_string()).await,
        422,
        "dynamics.payload.inertia_kg_m2",
    );
    let unknown = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "piano"}, "state": {}});
    assert_problem(
        &post(&s, "/v1/dynamics/inverse", &unknown.to_string()).await,
        404,
        "6x3-top-assembly",
    );
}

/// A single-pose kinematics call takes the express lane: answered while a long check holds
/// the only CPU worker, not after it.
#[tokio::test]
async fn kinematics_does_not_wait_behind_a_long_check() {
    let s = common::Server::start(hexguard::service::api::ServiceConfig {
        cpu_workers: 1,
        ..Default::default()
    })
    .await;
    let long = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "options": {"tipover": false},
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": 599, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": 0.3, "omega_rad_s": 1.0}]}}}});
    let url = s.url("/v1/check");
    let check = tokio::spawn(async move {
        common::client()
            .post(url)
            .json(&long)
            .send()
            .await
            .unwrap()
            .status()
    });
    let end = Instant::now() + Duration::from_secs(30);
    let h = common::Http {
        base: s.base.clone(),
        token: None,
    };
    loop {
        let (_, r) = h.get("/readyz").await;
        if r["cpu_busy"] == 1 {
            break;
        }
        assert!(Instant::now() < end, "the check never took the worker: {r}");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let pose = r#"{"platform": "flight-simulator", "pose": {"pose": {"heave": 0.1}}}"#;
    let (st, _, k) = common::post(&s, "/v1/kinematics/inverse", pose).await;
    assert_eq!(st, 200, "{k}");
    assert!(!check.is_finished(), "answered while the check still runs");
    assert_eq!(check.await.unwrap(), 200);
}
