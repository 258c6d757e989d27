//! Aerospace axes (x forward, y right, z down) at the edge: the same motion written either way
//! gives the same strokes and forces, and poses come back in the axes they were sent in.

use hexguard::description::{AnalyticTrajectory, Axes, DofMotion, TrajectoryInput};
use hexguard::service::requests::{
    self, CallContext, CheckRequest, DynamicsRequest, ForwardRequest, InverseRequest, PayloadRef,
    PlatformRef, Report, TipoverRequest,
};
use serde_json::json;

const PLATFORM: &str = "hexapod-6x3";

fn offsets(pitch_deg: f64, axes: Axes) -> TrajectoryInput {
    let hold = |x: f64| {
        Some(DofMotion {
            offset: x,
            sinusoids: Vec::new(),
        })
    };
    let mut t = TrajectoryInput::from_analytic(AnalyticTrajectory {
        duration_s: 1.0,
        sample_rate_hz: 100.0,
        soft_start: None,
        surge: hold(0.05),
        sway: hold(0.1),
        heave: hold(0.08),
        roll: hold(2.0),
        pitch: hold(pitch_deg),
        yaw: hold(3.0),
    });
    t.axes = axes;
    t
}

fn check(t: TrajectoryInput) -> Report {
    let req = CheckRequest::new(PlatformRef::Preset(PLATFORM.into()), t)
        .with_payload(Some(PayloadRef::Preset("6x3-top-assembly".into())), None);
    requests::check(&req, &CallContext::default()).unwrap()
}

/// Pitch up 5 deg in aerospace axes is pitch -5 deg in z-up (and sway, heave and yaw flip):
/// the same strokes and the same forces, to the last bit.
#[test]
fn pitch_up_in_aerospace_axes_is_negative_pitch_in_z_up() {
    let mut z_up = offsets(-5.0, Axes::ZUp);
    let a = z_up.analytic.as_mut().unwrap();
    a.sway.as_mut().unwrap().offset = -0.1;
    a.heave.as_mut().unwrap().offset = -0.08;
    a.yaw.as_mut().unwrap().offset = -3.0;
    let from_z = check(z_up);
    let from_aero = check(offsets(5.0, Axes::Aerospace));
    assert_eq!(from_aero.check.axes, Axes::Aerospace);
    for (a, z) in from_aero.check.legs.iter().zip(&from_z.check.legs) {
        assert_eq!(a.stroke.max_m, z.stroke.max_m, "{}", a.name);
        assert_eq!(a.stroke.min_m, z.stroke.min_m, "{}", a.name);
    }
    let (fa, fz) = (
        from_aero.check.dynamics.as_ref().unwrap(),
        from_z.check.dynamics.as_ref().unwrap(),
    );
    for (a, z) in fa.legs.iter().zip(&fz.legs) {
        assert_eq!(a.max_push_n, z.max_push_n);
        assert_eq!(a.max_pull_n, z.max_pull_n);
    }
    // The tip-over directions come back mirrored: aerospace's nose-up is z-up's nose-down.
    let (ta, tz) = (from_aero.tipover.unwrap(), from_z.tipover.unwrap());
    assert_eq!(ta.pitch_positive.limit_deg, tz.pitch_negative.limit_deg);
    assert_eq!(ta.roll_positive.limit_deg, tz.roll_positive.limit_deg);
}

/// Positive pitch in aerospace axes lifts the nose: a point ahead of P's origin rises.
#[test]
fn aerospace_pitch_up_lifts_the_nose() {
    let req: InverseRequest = serde_json::from_value(json!({
        "platform": PLATFORM, "axes": "aerospace",
        "poses": [{"pose": {"pitch": 0.0}}, {"pose": {"pitch": 5.0}}]
    }))
    .unwrap();
    let r = requests::inverse(&req, &CallContext::default()).unwrap();
    // The platform joints ahead of the origin (x > 0) lengthen when the nose goes up.
    let model = hexguard::model::presets::get(PLATFORM).unwrap();
    for (i, leg) in model.legs.iter().enumerate() {
        let (l0, l5) = (r.results[0].legs[i].length_m, r.results[1].legs[i].length_m);
        if leg.platform.x > 0.1 {
            assert!(l5 > l0, "{}: {l0} -> {l5}", leg.name);
        } else if leg.platform.x < -0.1 {
            assert!(l5 < l0, "{}: {l0} -> {l5}", leg.name);
        }
    }
}

/// Poses sent in aerospace axes come back in them, and forward kinematics of the lengths
/// gives the same aerospace pose: z_up -> aerospace -> z_up is the identity.
#[test]
fn poses_round_trip_through_both_axes() {
    let pose =
        json!({"surge": 0.05, "sway": 0.1, "heave": 0.08, "roll": 2.0, "pitch": 5.0, "yaw": 3.0});
    let inverse = |axes: &str, pose: &serde_json::Value| {
        let req: InverseRequest = serde_json::from_value(json!({
            "platform": PLATFORM, "axes": axes, "pose": {"pose": pose}
        }))
        .unwrap();
        requests::inverse(&req, &CallContext::default()).unwrap()
    };
    let aero = inverse("aerospace", &pose);
    let offset = &aero.results[0].offset;
    assert!((offset.sway - 0.1).abs() < 1e-12 && (offset.pitch - 5.0).abs() < 1e-12);
    let mirrored = json!({"surge": 0.05, "sway": -0.1, "heave": -0.08, "roll": 2.0, "pitch": -5.0, "yaw": -3.0});
    let z = inverse("z_up", &mirrored);
    for (a, b) in aero.results[0].legs.iter().zip(&z.results[0].legs) {
        assert_eq!(a.length_m, b.length_m);
    }
    let lengths: Vec<f64> = aero.results[0].legs.iter().map(|l| l.length_m).collect();
    let fwd: ForwardRequest = serde_json::from_value(json!({
        "platform": PLATFORM, "axes": "aerospace", "lengths_m": lengths
    }))
    .unwrap();
    let back = requests::forward(&fwd, &CallContext::default()).unwrap();
    let o = &back.results[0].offset;
    for (got, want) in [
        (o.surge, 0.05),
        (o.sway, 0.1),
        (o.heave, 0.08),
        (o.roll, 2.0),
        (o.pitch, 5.0),
        (o.yaw, 3.0),
    ] {
        assert!((got - want).abs() < 1e-7, "{got} vs {want}");
    }
}

/// Forces of one state written in either axes agree, and tip-over answers mirror.
#[test]
fn dynamics_and_tipover_take_the_axes() {
    let state = |axes: &str, pitch: f64, heave: f64| {
        let req: DynamicsRequest = serde_json::from_value(json!({
            "platform": PLATFORM, "axes": axes,
            "dynamics": {"payload": "6x3-top-assembly"},
            "state": {"pose": {"pitch": pitch, "heave": heave}, "acceleration": {"heave": heave * 10.0}}
        }))
        .unwrap();
        let r = requests::inverse_dynamics(&req, &CallContext::default()).unwrap();
        serde_json::to_value(&r.results[0]).unwrap()
    };
    assert_eq!(state("aerospace", 4.0, -0.05), state("z_up", -4.0, 0.05));
    let tip = |axes: &str| {
        let req: TipoverRequest = serde_json::from_value(json!({
            "platform": PLATFORM, "axes": axes, "dynamics": {"payload": "6x3-top-assembly"},
            "tipover": {"directions": 8}
        }))
        .unwrap();
        requests::tipover_limits(&req, &CallContext::default()).unwrap()
    };
    let (a, z) = (tip("aerospace"), tip("z_up"));
    assert_eq!(
        a.limits.pitch_positive.limit_deg,
        z.limits.pitch_negative.limit_deg
    );
    assert_eq!(a.limits.sweep.len(), z.limits.sweep.len());
}
