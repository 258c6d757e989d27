//! Fail closed: each finding of the hostile-caller review, as a test. A number that was not
//! computed never gives PASS, bad input gets a clear 4xx naming the field, work stops when
//! its answer has gone, and slow or many connections cannot hold the service.

mod common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use common::*;
use hexguard::service::api::ServiceConfig;
use serde_json::json;

fn check_body(dynamics: serde_json::Value, analytic: serde_json::Value) -> String {
    json!({"platform": "hexapod-6x3", "dynamics": dynamics, "trajectory": {"continues_motion": true, "analytic": analytic}})
        .to_string()
}

/// Finding 1: Overflowing inputs are refused before they can make NaN forces (which once gave PASS).
#[tokio::test]
async fn overflowing_inputs_are_422_not_pass() {
    let s = Server::default().await;
    let traj = json!({"duration_s": 10, "sample_rate_hz": 100});
    let cases = [
        (
            json!({"payload": {"mass_kg": 1000, "com_m": [1e155, 0, 0]}}),
            "dynamics.payload.com_m",
        ),
        (
            json!({"payload": {"mass_kg": 1000}, "gravity_m_s2": 1e305}),
            "dynamics.gravity_m_s2",
        ),
        (
            json!({"payload": {"mass_kg": 1000}, "external_wrench": {"force_n": [1e300, 0, 0], "point_m": [1e10, 0, 0]}}),
            "dynamics.external_wrench.force_n",
        ),
        (
            json!({"payload": {"mass_kg": 1e300}}),
            "dynamics.payload.mass_kg",
        ),
    ];
    for (dynamics, field) in cases {
        let got = post(&s, "/v1/check", &check_body(dynamics.clone(), traj.clone())).await;
        assert_problem(&got, 422, field);
        assert_problem(&got, 422, "physical ceiling");
        let feas = json!({"platform": "hexapod-6x3", "dynamics": dynamics, "state": {}});
        assert_problem(
            &post(&s, "/v1/feasibility", &feas.to_string()).await,
            422,
            field,
        );
    }
    let gravity = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly", "gravity_m_s2": 1e308}, "state": {}});
    assert_problem(
        &post(&s, "/v1/dynamics/inverse", &gravity.to_string()).await,
        422,
        "dynamics.gravity_m_s2",
    );
}

/// Finding 2: Fewer than two samples is a 422 that says why; the end sample is included when the
/// duration is a whole number of steps; every time is finite.
#[tokio::test]
async fn too_few_samples_is_422_and_the_end_is_inclusive() {
    let s = Server::default().await;
    let five_metres = json!({"duration_s": 1, "sample_rate_hz": 0.9,
        "heave": {"sinusoids": [{"amplitude": 5, "omega_rad_s": std::f64::consts::PI, "phase": 0}]}});
    let got = post(&s, "/v1/check", &check_body(json!({}), five_metres)).await;
    assert_problem(&got, 422, "trajectory.analytic.sample_rate_hz");
    assert_problem(&got, 422, "at least two");
    let tiny = json!({"duration_s": 1, "sample_rate_hz": 5e-324});
    assert_problem(
        &post(&s, "/v1/check", &check_body(json!({}), tiny)).await,
        422,
        "at least two",
    );
    for (duration, rate, samples, end) in [
        (1.5, 1.0, 2, 1.0),
        (0.3, 10.0, 4, 0.3),
        (2.0, 1000.0, 2001, 2.0),
    ] {
        let a = json!({"duration_s": duration, "sample_rate_hz": rate});
        let (st, _, r) = post(&s, "/v1/check", &check_body(json!({}), a)).await;
        assert_eq!(st, 200, "{r}");
        assert_eq!(r["samples"], samples, "{duration} s at {rate} Hz");
        assert_eq!(
            r["duration_s"].as_f64().unwrap(),
            end,
            "{duration} s at {rate} Hz"
        );
        assert_eq!(r["start_s"], 0.0);
    }
    let one_row = json!({"platform": "hexapod-6x3", "trajectory": {"rows": [[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]]}});
    assert_problem(
        &post(&s, "/v1/check", &one_row.to_string()).await,
        422,
        "at least two",
    );
    let close = json!({"platform": "hexapod-6x3", "trajectory": {"rows": [[0,0,0,0,0,0,0],[1e-9,0,0,0,0,0,0],[1,0,0,0,0,0,0]]}});
    assert_problem(
        &post(&s, "/v1/check", &close.to_string()).await,
        422,
        "trajectory.rows[1][0]",
    );
}

/// Finding 3: Huge but finite inputs are refused by name; no answer carries `null` for a number.
#[tokio::test]
async fn huge_finite_inputs_never_come_back_as_null() {
    let s = Server::default().await;
    let heave = json!({"platform": "hexapod-6x3", "pose": {"pose": {"heave": 1e200}}});
    assert_problem(
        &post(&s, "/v1/kinematics/inverse", &heave.to_string()).await,
        422,
        "pose.pose.heave",
    );
    let fast =
        json!({"platform": "hexapod-6x3", "pose": {"pose": {}, "velocity": {"surge": 1e16}}});
    assert_problem(
        &post(&s, "/v1/kinematics/inverse", &fast.to_string()).await,
        422,
        "pose.velocity.surge",
    );
    let spin = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "state": {"pose": {}, "acceleration": {"yaw": 1e300}}});
    assert_problem(
        &post(&s, "/v1/feasibility", &spin.to_string()).await,
        422,
        "state.acceleration.yaw",
    );
    let rows = json!({"platform": "hexapod-6x3", "trajectory": {"rows": [[0,0,0,1e200,0,0,0],[1,0,0,0,0,0,0],[2,0,0,0,0,0,0]]}});
    assert_problem(
        &post(&s, "/v1/check", &rows.to_string()).await,
        422,
        "trajectory.rows[0][3]",
    );
    // Within the ceilings, far from the workspace: every number is still a number.
    let far = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "states": [{"pose": {"heave": 900, "roll": 170}, "velocity": {"surge": 900, "yaw": 50000},
                    "acceleration": {"heave": 90000, "pitch": 5e6}}]});
    for path in ["/v1/dynamics/inverse", "/v1/feasibility"] {
        let (st, _, body) = post(&s, path, &far.to_string()).await;
        assert!(st == 200 || st == 422, "{path}: {st} {body}");
        assert!(!body.to_string().contains("null"), "{path}: {body}");
    }
    let far_pose = json!({"platform": "hexapod-6x3", "pose": {"pose": {"heave": 999, "surge": -999}, "velocity": {"heave": 999}}});
    let (st, _, body) = post(&s, "/v1/kinematics/inverse", &far_pose.to_string()).await;
    assert_eq!(st, 200, "{body}");
    assert!(!body.to_string().contains("null"), "{body}");
}

/// Finding 7: Flags and environment variables are validated like request fields: exit 2.
#[test]
fn bad_flags_exit_2() {
    let run = |args: &[&str], env: Option<(&str, &str)>| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_hexguard"));
        c.args(args);
        if let Some((k, v)) = env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    for (args, env, needle) in [
        (vec!["serve", "--timeout-s", "1e30"], None, "--timeout-s"),
        (
            vec!["serve", "--max-sample-rate-hz", "nan"],
            None,
            "--max-sample-rate-hz",
        ),
        (
            vec!["serve", "--max-duration-s", "nan"],
            None,
            "--max-duration-s",
        ),
        (
            vec!["serve", "--max-concurrent", "0"],
            None,
            "--max-concurrent",
        ),
        (
            vec!["serve"],
            Some(("HEXGUARD_TIMEOUT_S", "inf")),
            "--timeout-s",
        ),
        (
            vec!["serve", "--cpu-priority", "20"],
            None,
            "--cpu-priority",
        ),
        (
            vec!["serve"],
            Some(("HEXGUARD_CPU_PRIORITY", "low")),
            "--cpu-priority",
        ),
        (
            vec![
                "check",
                "--platform",
                "hexapod-6x3",
                "--trajectory",
                "examples/tc1.json",
                "--max-samples=-3",
            ],
            None,
            "--max-samples",
        ),
    ] {
        let o = run(&args, env);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// Finding 8: Nothing a caller sends is echoed unbounded: names in messages and request ids.
#[tokio::test]
async fn echoes_are_bounded() {
    let s = Server::default().await;
    let name = "x".repeat(1 << 20);
    let res = client()
        .get(s.url(&format!("/v1/platforms/{}", &name[..16384])))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 404);
    let text = res.text().await.unwrap();
    assert!(text.len() < 4096, "{} bytes", text.len());
    let req = json!({"platform": name, "trajectory": {"continues_motion": true, "analytic": {"duration_s": 1, "sample_rate_hz": 10}}});
    let (st, _, body) = post(&s, "/v1/check", &req.to_string()).await;
    assert_eq!(st, 404);
    assert!(body.to_string().len() < 4096);
    // An unknown field a megabyte long.
    let odd = format!(r#"{{"platform": "hexapod-6x3", "{name}": 1}}"#);
    let (st, _, body) = post(&s, "/v1/check", &odd).await;
    assert_eq!(st, 400);
    assert!(body.to_string().len() < 4096);

    let long_id = "a".repeat(8192);
    for (sent, echoed) in [
        (long_id.as_str(), false),
        ("bad id\u{7f}", false),
        ("console-7:run.42", true),
    ] {
        let res = client()
            .get(s.url("/healthz"))
            .header("x-request-id", sent)
            .send()
            .await;
        // reqwest refuses to send a control character; that case needs no server.
        let Ok(res) = res else { continue };
        let id = res.headers()["x-request-id"].to_str().unwrap().to_string();
        assert_eq!(id == sent, echoed, "{sent:.20}: got {id}");
        assert!(id.len() <= 64);
    }
    // A leg name in a platform is bounded too (it is echoed in every violation).
    let mut p =
        serde_json::to_value(hexguard::model::presets::description("flight-simulator").unwrap())
            .unwrap();
    p["symmetric"]["name_prefix"] = json!("L".repeat(1000));
    let req = json!({"platform": p, "trajectory": {"continues_motion": true, "analytic": {"duration_s": 1, "sample_rate_hz": 10}}});
    assert_problem(
        &post(&s, "/v1/check", &req.to_string()).await,
        422,
        "platform.symmetric.name_prefix",
    );
}

/// Finding 9: The docs page never asks an outside validator about the spec.
#[tokio::test]
async fn swagger_ui_has_no_validator() {
    let s = Server::default().await;
    let init = client()
        .get(s.url("/docs/swagger-initializer.js"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(init.contains(r#""validatorUrl": "none""#), "{init}");
}

/// Finding 6: Liveness never waits behind the CPU pool; readiness says when it is saturated.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_is_outside_the_limiter_and_readiness_tells_saturation() {
    let mut config = ServiceConfig {
        cpu_workers: 1,
        max_concurrent_requests: 2,
        request_timeout: Duration::from_secs(60),
        ..Default::default()
    };
    config.limits.trajectory.max_samples = 3_000_000;
    let s = Server::start(config).await;
    let (st, _, r) = get(&s, "/readyz").await;
    assert_eq!((st, r["status"].as_str()), (200, Some("ready")), "{r}");
    let heavy = heave_request("hexapod-6x3", 0.1, 2500.0);
    let running = spawn_post(&s, "/v1/check", heavy.clone());
    let queued = spawn_post(&s, "/v1/check", heavy);
    // Both slots of the limiter are taken: one runs, one waits for the CPU.
    let t0 = Instant::now();
    loop {
        let (st, _, r) = get(&s, "/readyz").await;
        if st == 503 {
            assert_eq!(r["status"], "saturated", "{r}");
            assert_eq!(
                (r["cpu_busy"].as_u64(), r["waiting"].as_u64()),
                (Some(1), Some(1))
            );
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "never saturated: {r}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let t = Instant::now();
    for _ in 0..5 {
        let (st, _, _) = get(&s, "/healthz").await;
        assert_eq!(st, 200);
    }
    assert!(
        !running.is_finished() && !queued.is_finished(),
        "the probes were answered while both checks were still in the limiter"
    );
    // Five probes, with the limiter full: none waited for a check (seconds each).
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    running.abort();
    queued.abort();
}

async fn get(s: &Server, path: &str) -> (u16, String, serde_json::Value) {
    let res = client().get(s.url(path)).send().await.unwrap();
    let st = res.status().as_u16();
    let ct = res
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    let text = res.text().await.unwrap();
    (st, ct, serde_json::from_str(&text).unwrap_or_default())
}

fn spawn_post(s: &Server, path: &str, body: String) -> tokio::task::JoinHandle<u16> {
    let url = s.url(path);
    tokio::spawn(async move {
        client()
            .post(url)
            .header("content-type", "application/json")
            .body(body)
            .send()
            .await
            .map(|r| r.status().as_u16())
            .unwrap_or(0)
    })
}

/// Read from `stream` until it closes; how long that took.
fn time_to_close(stream: &mut TcpStream, limit: Duration) -> Duration {
    stream.set_read_timeout(Some(limit)).unwrap();
    let t = Instant::now();
    let mut buf = [0u8; 4096];
    loop {
        match stream.read(&mut buf) {
            Ok(0) => return t.elapsed(),
            Ok(_) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => return t.elapsed(),
            Err(e) => panic!("still open after {:?}: {e}", t.elapsed()),
        }
    }
}

/// Finding 5: A connection that never finishes its header, or idles after an answer, is closed after
/// the header timeout; connections beyond the bound are closed at once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_and_idle_connections_are_closed() {
    let config = ServiceConfig {
        header_read_timeout: Duration::from_millis(400),
        max_connections: 3,
        ..Default::default()
    };
    let s = Server::start(config).await;
    let addr = s.base.trim_start_matches("http://").to_string();
    tokio::task::spawn_blocking(move || {
        let mut half = TcpStream::connect(&addr).unwrap();
        half.write_all(b"POST /v1/check HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            .unwrap();
        let waited = time_to_close(&mut half, Duration::from_secs(5));
        assert!(
            waited >= Duration::from_millis(300) && waited < Duration::from_secs(2),
            "{waited:?}"
        );

        let mut idle = TcpStream::connect(&addr).unwrap();
        idle.write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            .unwrap();
        let waited = time_to_close(&mut idle, Duration::from_secs(5));
        assert!(
            waited < Duration::from_secs(2),
            "idle keep-alive closed after {waited:?}"
        );

        // Three quiet connections fill the bound; a fourth is closed at once.
        let quiet: Vec<TcpStream> = (0..3).map(|_| TcpStream::connect(&addr).unwrap()).collect();
        std::thread::sleep(Duration::from_millis(50));
        let mut extra = TcpStream::connect(&addr).unwrap();
        let _ = extra.write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
        let waited = time_to_close(&mut extra, Duration::from_secs(5));
        assert!(waited < Duration::from_millis(300), "{waited:?}");
        drop(quiet);
        // Once the quiet ones are gone (or timed out), the service answers again.
        std::thread::sleep(Duration::from_millis(600));
        let mut ok = TcpStream::connect(&addr).unwrap();
        ok.write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            .unwrap();
        let mut text = String::new();
        ok.read_to_string(&mut text).unwrap();
        assert!(text.starts_with("HTTP/1.1 200"), "{text}");
    })
    .await
    .unwrap();
}

/// Finding 5: SIGTERM ends the process within its grace period although a client holds a
/// half-sent request open.
#[test]
fn sigterm_exits_within_the_grace_period_despite_a_stuck_client() {
    let mut p = Process::start(&["--shutdown-grace-s", "1", "--header-timeout-s", "600"]);
    let mut stuck = TcpStream::connect(p.addr).unwrap();
    stuck
        .write_all(b"POST /v1/check HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 100\r\n\r\n{")
        .unwrap();
    let mut idle = TcpStream::connect(p.addr).unwrap();
    idle.write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let t = Instant::now();
    p.terminate();
    let status = loop {
        if let Some(s) = p.child.try_wait().unwrap() {
            break s;
        }
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "still running after SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    assert!(
        t.elapsed() < Duration::from_millis(2500),
        "{:?}",
        t.elapsed()
    );
}

/// Finding 4: Requests answered 503 stop computing: the process's CPU time stands still within
/// 100 ms of the last 503, the threads stay bounded by the pool, and the service recovers.
#[test]
fn cpu_is_idle_soon_after_the_last_503() {
    let p = Process::start(&[
        "--timeout-s",
        "0.25",
        "--cpu-workers",
        "2",
        "--max-concurrent",
        "8",
    ]);
    // Heavy: 599 001 samples with forces and feasibility on the 6x3 with its payload
    // (0.55 s of work each in a release build on this VM, 0.93 s in the test build, against
    // a budget of 0.25 s: a budget of 1 s let an idle machine finish two of them).
    let body = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
        "options": {"advice": false, "tipover": false},
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": 599, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": 0.1, "omega_rad_s": 1.0}]}}}})
    .to_string();
    let rt = tokio::runtime::Runtime::new().unwrap();
    let url = p.url("/v1/check");
    let t0 = Instant::now();
    let answers: Vec<(u16, Instant)> = rt.block_on(async {
        let calls = (0..6).map(|_| {
            let (url, body) = (url.clone(), body.clone());
            tokio::spawn(async move {
                let r = client()
                    .post(url)
                    .header("content-type", "application/json")
                    .body(body)
                    .send()
                    .await
                    .unwrap();
                (r.status().as_u16(), Instant::now())
            })
        });
        let mut out = Vec::new();
        for c in calls.collect::<Vec<_>>() {
            out.push(c.await.unwrap());
        }
        out
    });
    assert!(answers.iter().all(|a| a.0 == 503), "{answers:?}");
    let last = answers.iter().map(|a| a.1).max().unwrap();
    let threads = p.threads();
    let rss = p.rss_bytes();
    // 100 ms after the last 503, the CPU time must stand still.
    std::thread::sleep(
        (last + Duration::from_millis(100)).saturating_duration_since(Instant::now()),
    );
    let a = p.cpu_seconds();
    std::thread::sleep(Duration::from_millis(400));
    let b = p.cpu_seconds();
    eprintln!(
        "six 503s after {:.2} s; threads {threads}; RSS {:.1} MB; CPU over the 400 ms after: {:.3} s",
        (last - t0).as_secs_f64(),
        rss as f64 / 1e6,
        b - a
    );
    assert!(
        b - a <= 0.03,
        "the process used {:.3} s of CPU after its answers",
        b - a
    );
    assert!(threads <= 16, "{threads} threads");
    let res = rt.block_on(async {
        client()
            .get(p.url("/healthz"))
            .send()
            .await
            .unwrap()
            .status()
    });
    assert_eq!(res, 200);
}

mod huge_inputs {
    use hexguard::analysis::check::Verdict;
    use hexguard::model::kinematics::{self, KinematicsData};
    use hexguard::physics::dynamics::{self, DynamicsData};
    use hexguard::service::requests::{self, CheckRequest};
    use hexguard::trajectory::Trajectory;
    use proptest::prelude::*;
    use serde_json::json;

    /// A magnitude: mostly an ordinary one, one time in six anywhere f64 reaches (so that
    /// a case mixes a few wild fields with sane ones, and some cases pass).
    fn magnitude() -> impl Strategy<Value = f64> {
        (
            any::<bool>(),
            prop_oneof![5 => -4.0f64..0.5, 1 => -320.0f64..308.0],
        )
            .prop_map(|(neg, e)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) })
            .prop_filter("finite", |v| v.is_finite())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]
        /// Whatever magnitudes a caller puts into the payload, gravity, wrench and motion, a
        /// check either refuses the input or reports only finite numbers, and a PASS is
        /// backed by finite kinematics and forces at every sample, recomputed here.
        #[test]
        fn never_pass_on_a_non_finite_quantity(
            preset in prop::sample::select(vec!["hexapod-6x3", "flight-simulator", "wood-pneumatic-0.4"]),
            mass in magnitude(), com in magnitude(), inertia in magnitude(), gravity in magnitude(),
            force in magnitude(), point in magnitude(), amplitude in magnitude(),
            omega in magnitude(), roll in magnitude(),
        ) {
            let req = json!({
                "platform": preset,
                "dynamics": {
                    "payload": {"mass_kg": mass.abs(), "com_m": [com, 0.0, com.abs()],
                                "inertia_kg_m2": [[inertia.abs(), 0, 0], [0, inertia.abs(), 0], [0, 0, inertia.abs()]]},
                    "gravity_m_s2": gravity.abs(),
                    "external_wrench": {"force_n": [force, 0.0, force], "point_m": [0.0, point, 0.0]}
                },
                "options": {"advice": false, "tipover": false},
                "trajectory": {"continues_motion": true, "analytic": {"duration_s": 0.5, "sample_rate_hz": 100,
                    "heave": {"sinusoids": [{"amplitude": amplitude, "omega_rad_s": omega.abs()}]},
                    "roll": {"sinusoids": [{"amplitude": roll, "frequency_hz": 0.5}]}}}
            });
            let Ok(req) = serde_json::from_value::<CheckRequest>(req) else { return Ok(()) };
            let Ok(report) = requests::check(&req, &Default::default()) else { return Ok(()) };
            prop_assert_eq!(hexguard::ground::finite_answer::first_non_finite(&report), None);
            if report.check.verdict != Verdict::Pass {
                return Ok(());
            }
            let catalog = hexguard::service::requests::Catalog::default();
            let (model, _) = req.platform.resolve(&catalog).unwrap();
            let tr = Trajectory::from_input(&req.trajectory, &model, &Default::default()).unwrap();
            let (dm, _) = req.dynamics.model(&model, 1, &catalog).unwrap();
            let mut kin = KinematicsData::new(&model);
            let mut out = DynamicsData::new(&model, &dm);
            for i in 0..tr.len() {
                let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
                kinematics::inverse(&model, &m, &mut kin);
                for s in &kin.legs {
                    prop_assert!((s.length + s.rate + s.acceleration).is_finite());
                }
                dynamics::inverse(&model, &dm, &m, &kin, &mut out).unwrap();
                prop_assert!(out.forces.iter().all(|f| f.is_finite()), "{:?}", out.forces);
            }
        }
    }
}
