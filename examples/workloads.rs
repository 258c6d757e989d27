//! The benchmark workloads, each run once, for instruction counts: on a machine whose
//! timings move by a third from run to run, `valgrind --tool=callgrind` counts the same
//! instructions every time, so two builds compare to a fraction of a percent.
//!
//!     cargo build --release --examples
//!     valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!         target/release/examples/workloads check
//!
//! Workloads: `check` (TC1, 60 s at 1 kHz, on the 6x3: kinematics), `tube` (the same in the
//! README's 3 mm / 0.05 deg tracking tube), `build` and `build_three_point` (TC1 as 60 001
//! sampled rows made into a trajectory, smooth or three-point), `forces` (the same with
//! the top assembly, least-squares forces), `forces_tube` (those in the README's tube with
//! 0.1 m/s^2 of joint acceleration, which widens the forces too), `feasible` (with the capacities enforced),
//! `envelope` (the 6x3 datasheet table with its payload), `envelope_full` (with the chart
//! and polygons), `scan` (the default workspace scan); all on one worker.

use hexguard::service::requests::{self, CallContext, CheckRequest, EnvelopeRequest, ScanRequest};
use serde_json::{Value, json};

#[path = "../benches/support/tc1.rs"]
mod tc1;

fn tc1() -> Value {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tc1.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn check(payload: Option<&str>, feasibility: bool, tube: Option<Value>) -> usize {
    let mut body = json!({"platform": "hexapod-6x3", "trajectory": tc1(),
        "options": {"advice": false, "tipover": false, "feasibility": feasibility}});
    if let Some(p) = payload {
        body["dynamics"] = json!({"payload": p});
    }
    if let Some(te) = tube {
        body["options"]["tracking_error"] = te;
    }
    let req: CheckRequest = serde_json::from_value(body).unwrap();
    requests::check(&req, &CallContext::default())
        .unwrap()
        .check
        .samples
}

/// The README's tracking tube: 3 mm and 0.05 deg.
fn readme_tube() -> Value {
    json!({"position_m": 0.003, "angle_deg": 0.05})
}

/// The README's tube with 0.1 m/s^2 of joint acceleration, which widens the forces too.
fn accel_tube() -> Value {
    json!({"position_m": 0.003, "angle_deg": 0.05, "acceleration_m_s2": 0.1})
}

/// TC1 as 60 001 sampled rows turned into a trajectory, with the default smooth derivatives
/// or three-point differences (the rows' own making, from the analytic TC1, counts too).
fn build(three_point: bool) -> usize {
    let model = hexguard::model::presets::get("hexapod-6x3").unwrap();
    let (json, _) = tc1::bodies(&tc1::rows());
    let mut req: CheckRequest = serde_json::from_str(&json).unwrap();
    if three_point {
        req.trajectory.derivatives.method = hexguard::description::DerivativeMethod::ThreePoint;
    }
    let limits = hexguard::trajectory::TrajectoryLimits::default();
    hexguard::trajectory::Trajectory::from_input(&req.trajectory, model, &limits)
        .unwrap()
        .len()
}

fn envelope(full: bool) -> usize {
    let mut body = json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}});
    if !full {
        body["envelope"] = json!({"frequencies_hz": [], "pairs": []});
    }
    let req: EnvelopeRequest = serde_json::from_value(body).unwrap();
    requests::envelope(&req, &CallContext::default())
        .unwrap()
        .envelope
        .poses_evaluated
}

fn scan() -> usize {
    let req: ScanRequest = serde_json::from_value(
        json!({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}}),
    )
    .unwrap();
    requests::workspace_scan(&req, &CallContext::default())
        .unwrap()
        .scan
        .poses_evaluated
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let n = match which.as_str() {
        "check" => check(None, false, None),
        "tube" => check(None, false, Some(readme_tube())),
        "forces" => check(Some("6x3-top-assembly"), false, None),
        "forces_tube" => check(Some("6x3-top-assembly"), false, Some(accel_tube())),
        "feasible" => check(Some("6x3-top-assembly"), true, None),
        "build" => build(false),
        "build_three_point" => build(true),
        "envelope" => envelope(false),
        "envelope_full" => envelope(true),
        "scan" => scan(),
        other => {
            eprintln!(
                "unknown workload '{other}': check, tube, forces, forces_tube, feasible, build, \
                 build_three_point, envelope, envelope_full, scan"
            );
            std::process::exit(2);
        }
    };
    println!("{which}: {n}");
}
