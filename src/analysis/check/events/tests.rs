use super::*;
use crate::analysis::check::{self, CheckOptions, RunLimits, Verdict};
use crate::description::{AngleUnit, TrajectoryInput};
use crate::model::presets;
use crate::physics::machine::Machine;
use crate::trajectory::TrajectoryLimits;

fn violation(kind: ViolationKind, leg: usize, start_s: f64, end_s: f64, excess: f64) -> Violation {
    Violation {
        kind,
        leg: Some(leg),
        leg_name: Some(format!("L{leg}")),
        start_s,
        end_s,
        samples: 1,
        peak: 1.0 + excess,
        peak_time_s: start_s,
        limit: 1.0,
        excess,
        unit: "m/s",
        beyond_mechanical_end: None,
        binding: None,
        quantity: None,
        between_samples: false,
    }
}

#[test]
fn close_intervals_of_any_legs_and_kinds_make_one_event() {
    let model = presets::get("flight-simulator").unwrap();
    let vs = [
        violation(ViolationKind::Speed, 1, 10.0, 10.2, 0.1),
        violation(ViolationKind::Acceleration, 4, 10.1, 10.3, 0.5),
        // 0.9 s after the last end: still the same event.
        violation(ViolationKind::Speed, 2, 11.2, 11.25, 0.05),
        // 1.1 s after: a new one.
        violation(ViolationKind::Speed, 2, 12.35, 12.4, 0.05),
    ];
    let events = group(model, &Trajectory::default(), &vs, 1.0);
    assert_eq!(events.len(), 2);
    let e = &events[0];
    assert_eq!((e.start_s, e.end_s), (10.0, 11.25));
    assert_eq!(e.violations, vec![0, 1, 2]);
    assert_eq!(
        e.kinds,
        vec![ViolationKind::Speed, ViolationKind::Acceleration]
    );
    assert_eq!(e.legs.len(), 3);
    // Relative excess 0.5 beats 0.1.
    assert_eq!(
        (e.binding, e.binding_kind),
        (1, ViolationKind::Acceleration)
    );
    assert_eq!(e.worst_excess, 0.5);
    assert_eq!(events[1].violations, vec![3]);
}

#[test]
fn a_start_step_binds_only_when_nothing_else_does() {
    let model = presets::get("flight-simulator").unwrap();
    let vs = [
        violation(ViolationKind::StartStep, 1, 0.0, 0.0, 50.0),
        violation(ViolationKind::Speed, 1, 0.2, 0.4, 0.01),
    ];
    let events = group(model, &Trajectory::default(), &vs, 1.0);
    assert_eq!(events[0].binding_kind, ViolationKind::Speed);
}

/// g_k = dl/dq_k against central differences of the leg length, on every DOF (the
/// rotational ones go through the Euler-rate map to omega).
#[test]
fn the_coordinate_jacobian_is_the_derivative_of_the_length() {
    let model = presets::get("flight-simulator").unwrap();
    let q = [0.05, -0.08, model.neutral[2] + 0.1, 0.07, -0.05, 0.12];
    for leg in &model.legs {
        let g = coordinate_jacobian(model, leg, &q);
        for (k, gk) in g.iter().enumerate() {
            let at = |h: f64| {
                let mut p = q;
                p[k] += h;
                kinematics::leg_state(leg, &model.at_rest(&p)).length
            };
            let fd = (at(1e-6) - at(-1e-6)) / 2e-6;
            assert!((fd - gk).abs() < 1e-7, "dof {k}: {fd} vs {gk}");
        }
    }
}

fn heave_with_surge(heave_m: f64, surge_m: f64, hz: f64) -> Trajectory {
    let input: TrajectoryInput = serde_json::from_value(serde_json::json!({
        "continues_motion": true,
        "analytic": {"duration_s": 2.0, "sample_rate_hz": 200.0,
            "heave": {"sinusoids": [{"amplitude": heave_m, "frequency_hz": hz}]},
            "surge": {"sinusoids": [{"amplitude": surge_m, "frequency_hz": hz}]}}
    }))
    .unwrap();
    let model = presets::get("flight-simulator").unwrap();
    Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap()
}

/// A fast heave with a little surge fails on speed: heave drives it, the shares of the
/// rate add up to the rate itself (no remainder), and a fast surge reverses the roles.
#[test]
fn the_dof_that_moves_most_drives_the_event() {
    let model = presets::get("flight-simulator").unwrap();
    let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
    let run = |tr: &Trajectory| {
        let opts = CheckOptions {
            advice: false,
            ..CheckOptions::default()
        };
        check::run(&machine, tr, &opts, AngleUnit::Deg, &RunLimits::default()).unwrap()
    };
    for (tr, dof) in [
        (heave_with_surge(0.4, 0.05, 1.0), Dof::Heave),
        (heave_with_surge(0.05, 0.5, 1.0), Dof::Surge),
    ] {
        let r = run(&tr);
        assert_eq!(r.verdict, Verdict::Fail);
        assert!(!r.events.is_empty());
        for e in &r.events {
            let v = &r.violations[e.binding];
            let d = e.driven_by.as_ref().expect("a leg kind has a driver");
            assert_eq!(d.dof, dof, "{e:?}");
            assert!(d.share > 0.5 && d.share <= 1.0, "{d:?}");
            if v.kind == ViolationKind::Speed {
                let sum: f64 = d.contributions.iter().sum();
                assert!(d.remainder.abs() < 1e-9, "{d:?}");
                // |l'| at the nearest sample, close to the peak found (between samples too).
                assert!((sum - v.peak).abs() < 0.02 * v.peak, "{sum} vs {}", v.peak);
            }
        }
    }
}

#[test]
fn nearest_finds_the_closest_sample() {
    let t = [0.0, 1.0, 2.0];
    assert_eq!(nearest(&t, -1.0), 0);
    assert_eq!(nearest(&t, 0.4), 0);
    assert_eq!(nearest(&t, 0.6), 1);
    assert_eq!(nearest(&t, 5.0), 2);
}
