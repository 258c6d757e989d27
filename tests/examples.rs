//! The papers' reference motions shipped under examples/ run on their platforms, and the
//! verdicts are the ones the README reports.

use hexguard::analysis::check::{
    self, CheckOptions, CheckReport, RunLimits, Verdict, ViolationKind,
};
use hexguard::description::TrajectoryInput;
use hexguard::model::presets;
use hexguard::physics::machine::Machine;
use hexguard::trajectory::{Trajectory, TrajectoryLimits};

fn run(preset: &str, file: &str) -> CheckReport {
    let text =
        std::fs::read_to_string(format!("{}/examples/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let input: TrajectoryInput = serde_json::from_str(&text).unwrap();
    let model = presets::get(preset).unwrap();
    let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
    check::run(
        &Machine::kinematic(std::borrow::Cow::Borrowed(model)),
        &tr,
        &CheckOptions::default(),
        input.angle_unit,
        &RunLimits::default(),
    )
    .unwrap()
}

#[test]
fn tc1_passes_on_the_6x3_platform() {
    let r = run("hexapod-6x3", "tc1.json");
    assert_eq!(r.verdict, Verdict::Pass, "{}", r.summary);
    // TC1 asks 0.3 m heave at 1 rad/s: the legs stay well inside 1.5 m/s and 12 m/s^2.
    for l in &r.legs {
        assert!(
            l.speed_m_s.value < 0.5 && l.acceleration_m_s2.value < 0.6,
            "{l:?}"
        );
    }
}

/// TC2 (0.6 m heave) brings the platform to 5.6 m, 0.1 m above the settled height: the legs
/// enter the 0.1 m retracted cushion, but never reach the mechanical end.
#[test]
fn tc2_enters_the_retracted_margin_of_the_6x3_platform() {
    let r = run("hexapod-6x3", "tc2.json");
    assert_eq!(r.verdict, Verdict::Fail);
    assert!(
        r.violations
            .iter()
            .all(|v| v.kind == ViolationKind::StrokeMin && v.beyond_mechanical_end == Some(false))
    );
    assert!(r.violations.iter().all(|v| v.excess < 0.02));
}

#[test]
fn two_dof_circle_passes() {
    let r = run("two-dof-universal", "two-dof-circle.json");
    assert_eq!(r.verdict, Verdict::Pass, "{}", r.summary);
    // A 10 deg tilt: both actuators swing through the same stroke range.
    let (a, b) = (&r.legs[0].stroke, &r.legs[1].stroke);
    assert!(
        (a.max_m - a.min_m - (b.max_m - b.min_m)).abs() < 1e-4,
        "{a:?} {b:?}"
    );
}

#[test]
fn wood_reference_motions_exceed_the_04_m_platform() {
    let r = run("wood-pneumatic-0.4", "wood-sway-1hz.json");
    assert_eq!(r.verdict, Verdict::Fail);
    assert!(
        r.violations
            .iter()
            .any(|v| v.kind == ViolationKind::StrokeMax)
    );
    for f in ["wood-xyz-1hz.json", "wood-xyz-2hz.json"] {
        let r = run("wood-pneumatic-0.8", f);
        assert!(
            r.violations.iter().any(|v| v.kind == ViolationKind::Speed),
            "{f}: {}",
            r.summary
        );
    }
}

/// The cabin example of the README: the legs are too slow for it, the hinges hold it, and
/// the advice's scale passes when checked.
#[test]
fn cabin_example_fails_on_speed_with_the_hinges_holding() {
    use hexguard::service::requests::{self, CheckRequest};
    let text = std::fs::read_to_string(format!(
        "{}/examples/cabin-heave-pitch.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let body = format!(
        r#"{{"platform": "flight-simulator", "dynamics": {{"payload": "flight-simulator-cabin"}}, "trajectory": {text}}}"#
    );
    let req: CheckRequest = serde_json::from_str(&body).unwrap();
    let r = requests::check(&req, &Default::default()).unwrap();
    assert_eq!(r.check.verdict, Verdict::Fail);
    assert!(
        r.check
            .violations
            .iter()
            .all(|v| v.kind == ViolationKind::Speed)
    );
    let h = r.check.dynamics.as_ref().unwrap().hinges.as_ref().unwrap();
    assert!(h.lift_off_margin_n.unwrap() > 10_000.0);
    let scale = r.advice.as_ref().unwrap().amplitude_scale.unwrap();
    let scaled = body.replace(
        "\"amplitude\": 0.3",
        &format!("\"amplitude\": {}", 0.3 * scale),
    );
    let scaled = scaled.replace(
        "\"amplitude\": 8",
        &format!("\"amplitude\": {}", 8.0 * scale),
    );
    let req: CheckRequest = serde_json::from_str(&scaled).unwrap();
    let r = requests::check(&req, &Default::default()).unwrap();
    assert_eq!(r.check.verdict, Verdict::Pass, "{}", r.check.summary);
}
