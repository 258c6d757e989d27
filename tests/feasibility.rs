//! Force distribution, hinges, tip-over and advice over real HTTP.

mod common;

use common::*;
use serde_json::json;

#[tokio::test]
async fn feasibility_reports_every_path_honestly() {
    let s = Server::default().await;
    // Nine actuators, capacities far from binding: the least-squares split is the optimum.
    let req = json!({"platform": "hexapod-6x3-driven-pneumatics",
        "dynamics": {"payload": "6x3-top-assembly"},
        "states": [{}, {"pose": {"heave": 0.3}, "acceleration": {"surge": 1.0}}]});
    let (st, _, body) = post(&s, "/v1/feasibility", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert_eq!(body["unknowns"], 9);
    for r in body["results"].as_array().unwrap() {
        assert_eq!(r["status"], "least_squares", "{r}");
        assert_eq!(r["feasible"], true);
        assert_eq!(r["forces"]["legs"].as_array().unwrap().len(), 9);
        assert_eq!(r["capacity_margin"].as_array().unwrap().len(), 12);
    }

    // Weak hydraulics: the split must move load to the pneumatic legs (clarabel), or no
    // split exists at all.
    let mut weak = hexguard::model::presets::description("hexapod-6x3-driven-pneumatics").unwrap();
    let leg = &mut weak.symmetric.as_mut().unwrap().leg;
    if let Some(hexguard::description::ActuatorDescription::Hydraulic {
        supply_pressure_pa, ..
    }) = leg.actuator.as_mut()
    {
        *supply_pressure_pa = 12e5;
    }
    let req = json!({"platform": weak, "dynamics": {"payload": "6x3-top-assembly"}, "state": {}});
    let (st, _, body) = post(&s, "/v1/feasibility", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    let r = &body["results"][0];
    assert_eq!(r["status"], "solved", "{r}");
    assert!(r["solver_iterations"].as_u64().unwrap() > 0);
    for l in r["forces"]["legs"].as_array().unwrap() {
        assert_eq!(l["within_capacity"], true, "{l}");
    }

    // The square 6x3 preset with a payload it cannot carry: infeasible, by how much, which leg.
    let req = json!({"platform": "hexapod-6x3",
        "dynamics": {"payload": {"mass_kg": 200000, "com_m": [0, 0, -1]}}, "state": {}});
    let (st, _, body) = post(&s, "/v1/feasibility", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    let r = &body["results"][0];
    assert_eq!(r["status"], "infeasible", "{r}");
    assert!(r["excess_n"].as_f64().unwrap() > 0.0);
    let b = &r["binding"];
    assert_eq!(
        (b["kind"].as_str(), b["bound"].as_str()),
        (Some("actuator_capacity"), Some("upper")),
        "{r}"
    );
    assert!(
        b["leg"].as_u64().is_some() && b["text"].as_str().unwrap().contains("upper bound"),
        "{r}"
    );
    assert!(!r["active"].as_array().unwrap().is_empty());
    assert!(
        r["capacity_margin"]
            .as_array()
            .unwrap()
            .iter()
            .all(|m| m["margin"] == 0.0)
    );
}

#[tokio::test]
async fn hinges_and_tipover_of_the_flight_simulator_cabin() {
    let s = Server::default().await;
    let req = json!({"platform": "flight-simulator", "dynamics": {"payload": "flight-simulator-cabin"},
        "state": {"pose": {"roll": 5}}});
    let (st, _, body) = post(&s, "/v1/feasibility", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    let h = &body["results"][0]["hinges"];
    assert_eq!(h["feasible"], true, "{h}");
    let reactions = h["reactions"].as_array().unwrap();
    assert_eq!(reactions.len(), 3);
    // The three normal reactions carry the weight (the cabin tilted by 5 deg).
    let normal: f64 = reactions
        .iter()
        .map(|r| r["normal_n"].as_f64().unwrap())
        .sum();
    let weight = 12_000.0 * 9.80665 * 5f64.to_radians().cos();
    assert!(
        (normal - weight).abs() < 1e-6 * weight,
        "{normal} vs {weight}"
    );
    assert!(h["lift_off_margin_n"].as_f64().unwrap() > 0.0);
    assert!(h["force_angle_deg"].as_f64().unwrap() > 0.0);

    let req =
        json!({"platform": "flight-simulator", "dynamics": {"payload": "flight-simulator-cabin"}});
    let (st, _, body) = post(&s, "/v1/tipover", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert_eq!(body["sweep"].as_array().unwrap().len(), 72);
    for k in [
        "roll_positive",
        "roll_negative",
        "pitch_positive",
        "pitch_negative",
    ] {
        let d = &body[k];
        assert_eq!(d["status"], "limited", "{k}: {d}");
        assert!(d["limit_deg"].as_f64().unwrap() > 1.0);
        assert!(
            d["binding"]["kind"].is_string() && d["binding"]["text"].is_string(),
            "{d}"
        );
        assert_eq!(d["pair_reaction_angles_deg"].as_array().unwrap().len(), 3);
    }
    // A sustained 6 m/s^2 surge cue slides the resting cabin (mu = 0.5) at any attitude.
    let req = json!({"platform": "flight-simulator", "dynamics": {"payload": "flight-simulator-cabin"},
        "tipover": {"acceleration_m_s2": [6, 0, 0], "directions": 8}});
    let (st, _, body) = post(&s, "/v1/tipover", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert_eq!(body["roll_positive"]["status"], "infeasible_level");
    assert!(
        body["operator_message"]
            .as_str()
            .unwrap()
            .contains("Please specify a different range")
    );

    for (req, status, field) in [
        (
            json!({"platform": "flight-simulator", "dynamics": {}}),
            422,
            "dynamics.payload",
        ),
        (
            json!({"platform": "flight-simulator", "dynamics": {"payload": "flight-simulator-cabin"},
                   "tipover": {"directions": 100000}}),
            422,
            "tipover.directions",
        ),
        (
            json!({"platform": "flight-simulator", "dynamics": {"payload": "flight-simulator-cabin",
                   "hinges": [{"position_m": [1, 0, 0], "kind": "resting"}]}}),
            422,
            "dynamics.hinges",
        ),
        (
            json!({"platform": "flight-simulator", "dynamics": {"payload": "flight-simulator-cabin",
                   "hinges": [{"position_m": [1, 0, 0], "kind": "glued"}]}}),
            400,
            "kind",
        ),
    ] {
        assert_problem(
            &post(&s, "/v1/tipover", &req.to_string()).await,
            status,
            field,
        );
    }
}

#[tokio::test]
async fn check_with_hinges_tipover_and_advice() {
    let s = Server::default().await;
    let mut req: serde_json::Value =
        serde_json::from_str(&heave_request("flight-simulator", 0.3, 7.0)).unwrap();
    req["dynamics"] = json!({"payload": "flight-simulator-cabin"});
    let (st, _, body) = post(&s, "/v1/check", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    let h = &body["dynamics"]["hinges"];
    assert_eq!(h["hinges"].as_array().unwrap().len(), 3, "{h}");
    assert!(h["lift_off_margin_n"].as_f64().unwrap() > 0.0);
    assert_eq!(body["dynamics"]["feasibility"]["samples"]["direct"], 7001);
    assert!(body["tipover"]["least_limit_deg"].as_f64().unwrap() > 0.0);

    // Too fast for the legs: the report says how much to scale or slow it.
    let mut fast: serde_json::Value =
        serde_json::from_str(&heave_request("flight-simulator", 0.3, 7.0)).unwrap();
    fast["trajectory"]["analytic"]["heave"]["sinusoids"][0]["omega_rad_s"] = json!(6.0);
    let (st, _, body) = post(&s, "/v1/check", &fast.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert_eq!(body["verdict"], "fail");
    let a = &body["advice"];
    let scale = a["amplitude_scale"].as_f64().unwrap();
    assert!(scale > 0.0 && scale < 1.0, "{a}");
    assert!(a["time_stretch"].as_f64().unwrap() > 1.0, "{a}");
    // Checking the advised scale passes.
    fast["trajectory"]["analytic"]["heave"]["sinusoids"][0]["amplitude"] = json!(0.3 * scale);
    fast["options"] = json!({"advice": false});
    let (_, _, body) = post(&s, "/v1/check", &fast.to_string()).await;
    assert_eq!(body["verdict"], "pass", "{body}");
    assert!(body.get("advice").is_none());

    let mut bad = req.clone();
    bad["options"] = json!({"soft_start_s": -1});
    assert_problem(
        &post(&s, "/v1/check", &bad.to_string()).await,
        422,
        "options.soft_start_s",
    );
}

#[tokio::test]
async fn precharge_curve_and_wrench_series() {
    let s = Server::default().await;
    let req = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "precharge_masses_kg": [10000, 20000, 33870]});
    let (st, _, body) = post(&s, "/v1/dynamics/inverse", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    let curve = body["precharge_curve"].as_array().unwrap();
    let p: Vec<f64> = curve
        .iter()
        .map(|c| c["precharge"][0]["gauge_pressure_pa"].as_f64().unwrap())
        .collect();
    // The static gas force is affine in the pressure and the load in the mass: the curve is
    // a straight line through the single-payload answer.
    let slope = (p[1] - p[0]) / 10_000.0;
    assert!(
        (p[2] - (p[1] + slope * 13_870.0)).abs() < 1e-6 * p[2],
        "{p:?}"
    );
    let single = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}, "state": {}});
    let (_, _, one) = post(&s, "/v1/dynamics/inverse", &single.to_string()).await;
    let q = one["precharge"][0]["gauge_pressure_pa"].as_f64().unwrap();
    assert!((q - p[2]).abs() < 1e-6 * q);
    let too_many: Vec<f64> = (0..1001).map(|k| k as f64).collect();
    let req = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "precharge_masses_kg": too_many});
    assert_problem(
        &post(&s, "/v1/dynamics/inverse", &req.to_string()).await,
        413,
        "precharge_masses_kg",
    );
    for (bad, field) in [
        (json!([1000, -5]), "precharge_masses_kg[1]"),
        (json!([1000, "x"]), "precharge_masses_kg"),
    ] {
        let req = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
            "precharge_masses_kg": bad});
        let got = post(&s, "/v1/dynamics/inverse", &req.to_string()).await;
        assert!(got.0 == 422 || got.0 == 400, "{got:?}");
        assert_problem(&got, got.0, field);
    }

    // A per-sample wrench: a ramp that the check follows; bad series are named.
    let mut req: serde_json::Value =
        serde_json::from_str(&heave_request("flight-simulator", 0.1, 4.0)).unwrap();
    req["dynamics"] = json!({"payload": "flight-simulator-cabin",
        "external_wrench_series": {"time_s": [0, 4], "force_n": [[0, 0, 0], [0, 0, -50000]]}});
    let (st, _, body) = post(&s, "/v1/check", &req.to_string()).await;
    assert_eq!(st, 200, "{body}");
    let t = body["dynamics"]["legs"][0]["max_push_time_s"]
        .as_f64()
        .unwrap();
    assert!(
        t > 3.0,
        "the push peaks late, where the ramp is largest: {t}"
    );
    req["dynamics"]["external_wrench_series"]["time_s"] = json!([0, 0]);
    assert_problem(
        &post(&s, "/v1/check", &req.to_string()).await,
        422,
        "dynamics.external_wrench_series.time_s[1]",
    );
}
