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

/// Excursion `dof` of an envelope answer, positive and negative.
fn excursion(env: &Value, dof: &str) -> (f64, f64) {
    let d = env["dofs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["dof"] == dof)
        .unwrap();
    let v = |side: &str| d[side]["value"].as_f64().unwrap();
    (v("positive"), v("negative"))
}

/// The datasheet in aerospace axes (x forward, y right, z down): heave and pitch excursions
/// swap their signs as the axes table says (down is positive heave, nose up positive pitch),
/// surge and roll stay; the swapped heave is what an aerospace check allows; polygons, scan
/// boxes and worst poses and mode shapes flip with their DOF.
#[tokio::test]
async fn the_datasheet_speaks_the_callers_axes() {
    let s = common::Server::default().await;
    let body = |axes: &str| {
        json!({"platform": "hexapod-6x3", "axes": axes,
        "envelope": {"frequencies_hz": [], "pairs": [["surge", "pitch"]], "directions": 12}})
    };
    let (_, z_up) = post(&s, "/v1/envelope", body("z_up")).await;
    let (status, aero) = post(&s, "/v1/envelope", body("aerospace")).await;
    assert_eq!(status, 200, "{aero}");
    assert_eq!(aero["axes"], "aerospace");
    for (dof, flips) in [
        ("surge", false),
        ("sway", true),
        ("heave", true),
        ("roll", false),
        ("pitch", true),
        ("yaw", true),
    ] {
        let (zp, zn) = excursion(&z_up, dof);
        let want = if flips { (zn, zp) } else { (zp, zn) };
        assert_eq!(excursion(&aero, dof), want, "{dof}");
    }
    let (down, up) = excursion(&aero, "heave");
    assert!(
        down < up,
        "the 6x3 reaches further up than down: {down} {up}"
    );
    let still = |h: f64| {
        json!({"axes": "aerospace",
        "analytic": {"duration_s": 1.0, "sample_rate_hz": 10.0, "heave": {"offset": h}}})
    };
    assert_eq!(verdict(&s, still(down - 1e-3)).await, "pass");
    assert_eq!(verdict(&s, still(down + 1e-3)).await, "fail");
    assert_eq!(verdict(&s, still(-(up - 1e-3))).await, "pass");
    let (zv, av) = (
        &z_up["combined"][0]["vertices"],
        &aero["combined"][0]["vertices"],
    );
    for (z, a) in zv.as_array().unwrap().iter().zip(av.as_array().unwrap()) {
        assert_eq!(a[0].as_f64(), z[0].as_f64());
        assert_eq!(a[1].as_f64().unwrap(), -z[1].as_f64().unwrap() + 0.0);
    }

    let scan = |axes: &str, heave: [f64; 2]| {
        json!({"platform": "hexapod-6x3", "axes": axes,
        "scan": {"points_per_dof": 3, "refine": false,
            "bounds": [[-0.1, 0.1], [-0.1, 0.1], heave, [-3, 3], [-3, 3], [-3, 3]]}})
    };
    let (_, zs) = post(&s, "/v1/workspace/scan", scan("z_up", [-0.3, 0.1])).await;
    let (status, aes) = post(&s, "/v1/workspace/scan", scan("aerospace", [-0.1, 0.3])).await;
    assert_eq!(status, 200, "{aes}");
    assert_eq!(
        aes["bounds"][2],
        json!([-0.1, 0.3]),
        "the box as the caller wrote it"
    );
    let signs = [1.0, -1.0, -1.0, 1.0, -1.0, -1.0];
    for (z, a) in zs["worst"]
        .as_array()
        .unwrap()
        .iter()
        .zip(aes["worst"].as_array().unwrap())
    {
        assert_eq!(z["value"], a["value"], "the same box scanned");
        for k in 0..6 {
            let (zk, ak) = (
                z["pose"][k].as_f64().unwrap(),
                a["pose"][k].as_f64().unwrap(),
            );
            assert_eq!(ak, signs[k] * zk + 0.0, "{k}: {z} {a}");
        }
    }

    let modes = |axes: &str| json!({"platform": "hydraulic-natural-frequency", "axes": axes});
    let (_, zf) = post(&s, "/v1/frequencies", modes("z_up")).await;
    let (_, af) = post(&s, "/v1/frequencies", modes("aerospace")).await;
    let (zm, am) = (&zf["results"][0]["modes"], &af["results"][0]["modes"]);
    for (z, a) in zm.as_array().unwrap().iter().zip(am.as_array().unwrap()) {
        assert_eq!(z["energy_share"], a["energy_share"]);
        for k in 0..6 {
            let (zk, ak) = (
                z["shape"][k].as_f64().unwrap(),
                a["shape"][k].as_f64().unwrap(),
            );
            assert_eq!(ak, signs[k] * zk + 0.0);
        }
    }
}

/// `Accept: text/plain` on the datasheet calls answers the CLI's table, the same text.
#[tokio::test]
async fn the_datasheet_answers_the_clis_tables() {
    let s = common::Server::default().await;
    let cases = [
        (
            "/v1/envelope",
            json!({"platform": "hexapod-6x3", "axes": "aerospace",
                "envelope": {"frequencies_hz": [], "pairs": [["surge", "pitch"]], "directions": 12}}),
            vec![
                "envelope",
                "--platform",
                "hexapod-6x3",
                "--axes",
                "aerospace",
                "--frequencies-hz",
                "none",
                "--pairs",
                "surge:pitch",
                "--directions",
                "12",
            ],
        ),
        (
            "/v1/frequencies",
            json!({"platform": "hydraulic-natural-frequency", "poses": [{"pose": {"heave": 0.1}}]}),
            vec![
                "frequencies",
                "--platform",
                "hydraulic-natural-frequency",
                "--pose",
                "heave=0.1",
            ],
        ),
        (
            "/v1/workspace/scan",
            json!({"platform": "hexapod-6x3", "scan": {"points_per_dof": 3}}),
            vec!["scan", "--platform", "hexapod-6x3", "--points-per-dof", "3"],
        ),
    ];
    for (path, body, args) in cases {
        let res = common::client()
            .post(s.url(path))
            .header("content-type", "application/json")
            .header("accept", "text/plain")
            .body(body.to_string())
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200, "{path}");
        let ct = res.headers()["content-type"].to_str().unwrap().to_string();
        assert!(ct.starts_with("text/plain"), "{path}: {ct}");
        let text = res.text().await.unwrap();
        let cli = std::process::Command::new(env!("CARGO_BIN_EXE_hexguard"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(text, String::from_utf8_lossy(&cli.stdout), "{path}");
    }
}

/// The console-limits export: per DOF min, max, speed and acceleration in the caller's axes
/// and angle unit, as CSV (`Accept: text/csv`, `hexguard envelope --format csv`), the same
/// numbers as the z-up JSON envelope in degrees.
#[tokio::test]
async fn console_limits_in_the_callers_axes_and_units() {
    let s = common::Server::default().await;
    let body = |axes: &str, unit: &str| {
        json!({"platform": "hexapod-6x3", "axes": axes, "angle_unit": unit,
        "envelope": {"frequencies_hz": [], "pairs": []}})
    };
    let (_, z_up) = post(&s, "/v1/envelope", body("z_up", "deg")).await;
    let res = common::client()
        .post(s.url("/v1/envelope"))
        .header("content-type", "application/json")
        .header("accept", "text/csv")
        .body(body("aerospace", "rad").to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    assert!(
        res.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let csv = res.text().await.unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("dof,unit,min,max,max_velocity,max_acceleration")
    );
    let signs = [1.0, -1.0, -1.0, 1.0, -1.0, -1.0];
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let dof = ["surge", "sway", "heave", "roll", "pitch", "yaw"][k];
        assert_eq!(cells[0], dof);
        let (u, per) = if k < 3 {
            ("m", 1.0)
        } else {
            ("rad", 1f64.to_radians())
        };
        assert_eq!(cells[1], u);
        let v: Vec<f64> = cells[2..].iter().map(|c| c.parse().unwrap()).collect();
        let (p, n) = excursion(&z_up, dof);
        let (min, max) = if signs[k] < 0.0 { (-p, n) } else { (-n, p) };
        let d = &z_up["dofs"][k];
        let want = [
            min * per,
            max * per,
            d["max_velocity"]["value"].as_f64().unwrap() * per,
            d["max_acceleration"]["value"].as_f64().unwrap() * per,
        ];
        for (got, want) in v.iter().zip(want) {
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{dof}: {got} {want}"
            );
        }
    }
    let cli = std::process::Command::new(env!("CARGO_BIN_EXE_hexguard"))
        .args([
            "envelope",
            "--platform",
            "hexapod-6x3",
            "--axes",
            "aerospace",
            "--angle-unit",
            "rad",
            "--frequencies-hz",
            "none",
            "--pairs",
            "",
            "--format",
            "csv",
        ])
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&cli.stdout),
        csv,
        "{}",
        String::from_utf8_lossy(&cli.stderr)
    );
}
