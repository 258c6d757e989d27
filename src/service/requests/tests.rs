//! One answer to one question, through every door: for random states on every preset (and
//! a flight simulator with speed-derated electric legs), the feasibility call's
//! `within_capacity` and `feasible`, the check's force monitors, the quasi-static balance's
//! binding and the workspace scan's force ratio agree, state by state. They read one
//! per-state evaluation (`state::evaluate`); this test holds them to it.

use proptest::prelude::*;

use super::*;
use crate::analysis::check::ViolationKind;
use crate::analysis::scan::ScanOptions;
use crate::description::{ActuatorDescription, AngleUnit, Dof6, PlatformDescription, PoseInput};
use crate::physics::state::{ActuatorBound, Binding};
use crate::physics::statics::Statics;

/// Every leg of the flight simulator electric: 60 kN both ways up to 0.2 m/s, falling to
/// 20 kN at 0.4 m/s (the reproduction).
fn electric_flight_simulator() -> PlatformDescription {
    // The canonical description (what GET /v1/platforms/flight-simulator gives): every leg.
    let mut d = crate::model::presets::get("flight-simulator")
        .unwrap()
        .description
        .clone();
    assert_eq!(d.legs.len(), 6);
    for l in &mut d.legs {
        l.actuator = Some(ActuatorDescription::Electric {
            max_push_n: 60_000.0,
            max_pull_n: 60_000.0,
            force_speed_curve: vec![[0.0, 60_000.0], [0.2, 60_000.0], [0.4, 20_000.0]],
        });
    }
    d
}

fn payload(name: &str) -> DynamicsInput {
    DynamicsInput {
        payload: Some(PayloadRef::Preset(name.into())),
        ..DynamicsInput::default()
    }
}

fn inline_payload(mass_kg: f64, com_z_m: f64) -> DynamicsInput {
    DynamicsInput {
        payload: Some(PayloadRef::Inline(crate::description::BodyDescription {
            mass_kg: Some(mass_kg),
            com_m: Some([0.0, 0.0, com_z_m]),
            inertia_kg_m2: None,
            parts: Vec::new(),
        })),
        ..DynamicsInput::default()
    }
}

/// Every preset with a payload that loads it, and the electric flight simulator.
fn cases() -> Vec<(PlatformRef, DynamicsInput)> {
    let preset = |n: &str| PlatformRef::Preset(n.into());
    vec![
        (preset("wood-pneumatic-0.4"), payload("wood-plate-50kg")),
        (preset("wood-pneumatic-0.8"), payload("wood-plate-50kg")),
        (
            preset("hydraulic-natural-frequency"),
            inline_payload(800.0, 0.3),
        ),
        (preset("hexapod-6x3"), payload("6x3-top-assembly")),
        (
            preset("hexapod-6x3-driven-pneumatics"),
            payload("6x3-top-assembly"),
        ),
        (preset("two-dof-universal"), payload("two-dof-load")),
        (
            preset("flight-simulator"),
            payload("flight-simulator-cabin"),
        ),
        (
            PlatformRef::Inline(Box::new(electric_flight_simulator())),
            inline_payload(12_000.0, 1.0),
        ),
    ]
}

fn dof6(v: &[f64; 6]) -> Dof6 {
    Dof6 {
        surge: v[0],
        sway: v[1],
        heave: v[2],
        roll: v[3],
        pitch: v[4],
        yaw: v[5],
    }
}

/// One state: offsets from neutral, rates and accelerations (SI, rad), on the free DOF.
#[derive(Debug, Clone)]
struct State {
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
}

fn state() -> impl Strategy<Value = State> {
    let pose = [0.08, 0.08, 0.08, 0.06, 0.06, 0.06];
    let rate = [0.4, 0.4, 0.6, 0.3, 0.3, 0.3];
    let accel = [6.0, 6.0, 9.0, 3.0, 3.0, 3.0];
    let six = |s: [f64; 6]| s.map(|x| -x..x);
    (six(pose), six(rate), six(accel)).prop_map(|(q, qd, qdd)| State { q, qd, qdd })
}

/// The state on the platform's free DOF only (a pivot blocks the others).
fn on_free(machine: &crate::physics::machine::Machine, s: &State) -> State {
    let free = machine.platform.free_dofs();
    let keep = |v: [f64; 6]| std::array::from_fn(|k| if free[k] { v[k] } else { 0.0 });
    State {
        q: keep(s.q),
        qd: keep(s.qd),
        qdd: keep(s.qdd),
    }
}

fn request(platform: &PlatformRef, dynamics: &DynamicsInput, s: &State) -> DynamicsRequest {
    DynamicsRequest {
        platform: platform.clone(),
        dynamics: dynamics.clone(),
        absolute: false,
        angle_unit: AngleUnit::Rad,
        axes: Default::default(),
        state: Some(PoseInput {
            pose: dof6(&s.q),
            velocity: Some(dof6(&s.qd)),
            acceleration: Some(dof6(&s.qdd)),
        }),
        states: None,
        precharge_masses_kg: None,
    }
}

/// The check of two samples of the state (rates and accelerations given).
fn check_of(platform: &PlatformRef, dynamics: &DynamicsInput, s: &State) -> Report {
    let row = |t: f64| -> Vec<f64> {
        std::iter::once(t)
            .chain(s.q)
            .chain(s.qd)
            .chain(s.qdd)
            .collect()
    };
    let rows = crate::description::FlatRows {
        width: 19,
        data: [row(0.0), row(0.01)].concat(),
    };
    let mut t = crate::description::TrajectoryInput::from_rows(rows);
    t.angle_unit = AngleUnit::Rad;
    let mut req = CheckRequest::new(platform.clone(), t);
    req.dynamics = dynamics.clone();
    req.options.advice = false;
    req.options.tipover = false;
    check(&req, &CallContext::default()).unwrap()
}

/// The feasibility call's verdict per leg agrees with the check's force monitors.
fn endpoint_and_check_agree(p: &PlatformRef, d: &DynamicsInput, s: &State) {
    let Ok(answer) = feasibility(&request(p, d, s), &CallContext::default()) else {
        return; // a singular force system: both refuse it (the check as non_finite)
    };
    let r = &answer.results[0];
    let report = check_of(p, d, s);
    for leg in &r.forces.legs {
        let Some(within) = leg.within_capacity else {
            continue;
        };
        let flagged = report.check.violations.iter().any(|v| {
            v.leg == Some(leg.leg)
                && matches!(v.kind, ViolationKind::ForcePush | ViolationKind::ForcePull)
        });
        assert_eq!(
            !within, flagged,
            "leg {} of {}: {leg:?}",
            leg.leg, answer.platform
        );
    }
    let infeasible = report
        .check
        .violations
        .iter()
        .any(|v| v.kind == ViolationKind::ForceDistribution);
    assert_eq!(
        infeasible,
        r.status.infeasible(),
        "{}: {:?}",
        answer.platform,
        r.status
    );
}

/// At rest, the balance's binding and the scan's force ratio say what the call says.
fn statics_and_scan_agree(p: &PlatformRef, d: &DynamicsInput, s: &State) {
    let rest = State {
        qd: [0.0; 6],
        qdd: [0.0; 6],
        ..s.clone()
    };
    let limits = CallContext::default();
    let Ok(answer) = feasibility(&request(p, d, &rest), &limits) else {
        return;
    };
    let r = &answer.results[0];
    let machine = machine(p, d, &limits, Forces::Always).unwrap();
    let model = &machine.platform;
    let q: [f64; 6] = std::array::from_fn(|k| model.neutral[k] + rest.q[k]);
    let binding = Statics::new(&machine).evaluate(&q, &[0.0; 6], true);
    match &binding {
        Some(Binding::Leg { .. } | Binding::Singularity { .. }) => return,
        Some(Binding::Actuator(ActuatorBound::Leg { leg, .. })) => {
            assert!(!r.feasible, "{}: {binding:?}", answer.platform);
            assert_eq!(r.binding.as_ref().and_then(|b| b.leg), Some(leg + 1));
        }
        Some(Binding::Actuator(_) | Binding::Actuators(_) | Binding::ForceSolver(_)) => {
            assert!(!r.feasible, "{}: {binding:?}", answer.platform)
        }
        _ => assert!(
            r.feasible,
            "{}: {binding:?} but {:?}",
            answer.platform, r.status
        ),
    }
    let all_within = r
        .forces
        .legs
        .iter()
        .all(|l| l.within_capacity != Some(false));
    let offsets: [f64; 6] = std::array::from_fn(|k| {
        if k >= 3 {
            rest.q[k].to_degrees()
        } else {
            rest.q[k]
        }
    });
    let options = ScanOptions {
        points_per_dof: 2,
        bounds: Some(offsets.map(|x| [x, x])),
        min_natural_frequency_hz: None,
        refine: false,
    };
    let workers = crate::ground::workers::Workers::fixed(1);
    let report =
        crate::analysis::scan::scan(&machine, &options, &workers, &Budget::unlimited()).unwrap();
    if let Some(w) = report
        .worst
        .iter()
        .find(|w| w.metric == crate::analysis::scan::Metric::ForceRatio)
    {
        assert_eq!(w.pass, all_within, "{}: ratio {}", answer.platform, w.value);
    }
}

/// The case's payload pressed down by `load` times the moving weight more (an external
/// force on the payload), so that states at rest exceed the capacities too.
fn loaded(p: &PlatformRef, d: &DynamicsInput, load: f64) -> DynamicsInput {
    let m = machine(p, d, &CallContext::default(), Forces::Always).unwrap();
    let weight =
        m.dynamics.as_ref().unwrap().body.mass_kg * crate::physics::dynamics::STANDARD_GRAVITY;
    DynamicsInput {
        external_wrench: Some(crate::description::WrenchDescription {
            force_n: [0.0, 0.0, -load * weight],
            ..Default::default()
        }),
        ..d.clone()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    #[test]
    fn every_analysis_gives_the_capacity_verdict_of_the_one_evaluation(
        k in 0usize..8,
        load in 0.0f64..6.0,
        s in state(),
    ) {
        let (p, d) = &cases()[k];
        let d = &loaded(p, d, load);
        let m = machine(p, d, &CallContext::default(), Forces::Always).unwrap();
        let s = on_free(&m, &s);
        endpoint_and_check_agree(p, d, &s);
        statics_and_scan_agree(p, d, &s);
    }
}

/// The reproduction: 12 t at 1 m above P on the electric flight simulator, heaving
/// at 0.5 m/s. The legs carry over 20 kN, the capacity the force-speed curve leaves at their
/// rate: the call says they are not within it, as the check does.
#[test]
fn a_derated_electric_leg_is_not_within_its_nominal_capacity() {
    let p = PlatformRef::Inline(Box::new(electric_flight_simulator()));
    let d = inline_payload(12_000.0, 1.0);
    let s = State {
        q: [0.0; 6],
        qd: [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
        qdd: [0.0; 6],
    };
    let answer = feasibility(&request(&p, &d, &s), &CallContext::default()).unwrap();
    let r = &answer.results[0];
    assert!(!r.feasible);
    let mut over = 0;
    for leg in &r.forces.legs {
        let push = leg.capacity_push_n.unwrap();
        assert!(push < 60_000.0, "derated: {leg:?}");
        if leg.force_n > push {
            over += 1;
            assert_eq!(leg.within_capacity, Some(false), "{leg:?}");
        }
    }
    assert!(over > 0, "{:?}", r.forces.legs);
    endpoint_and_check_agree(&p, &d, &s);
}
