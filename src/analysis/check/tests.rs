use super::*;
use crate::description::{AnalyticTrajectory, DofMotion, Sinusoid, TrajectoryInput};
use crate::ground::error::Error;
use crate::model::kinematics::KinematicsData;
use crate::model::presets;
use crate::trajectory::TrajectoryLimits;

fn heave(amplitude_m: f64, omega: f64, duration_s: f64) -> TrajectoryInput {
    let mut a = AnalyticTrajectory {
        duration_s,
        sample_rate_hz: 1000.0,
        soft_start: None,
        surge: None,
        sway: None,
        heave: None,
        roll: None,
        pitch: None,
        yaw: None,
    };
    a.heave = sinusoid(amplitude_m, omega, 0.0);
    // A test signal: the motion is already going at t = 0 (start_step has its own test).
    TrajectoryInput {
        continues_motion: true,
        ..TrajectoryInput::from_analytic(a)
    }
}

/// The kinematic check of a platform (no dynamics).
fn run(
    model: &Platform,
    tr: &Trajectory,
    options: &CheckOptions,
    unit: AngleUnit,
    limits: &RunLimits,
) -> Result<CheckReport> {
    let machine = Machine::kinematic(std::borrow::Cow::Owned(model.clone()));
    super::run(&machine, tr, options, unit, limits)
}

fn check(preset: &str, input: &TrajectoryInput, options: &CheckOptions) -> CheckReport {
    let model = presets::get(preset).unwrap();
    let tr = Trajectory::from_input(input, model, &TrajectoryLimits::default()).unwrap();
    run(model, &tr, options, AngleUnit::Deg, &RunLimits::default()).unwrap()
}

/// The check with dynamics: `body` as the payload, standard gravity, default options.
fn run_loaded(model: &Platform, tr: &Trajectory, body: &crate::model::Body) -> CheckReport {
    run_loaded_with(model, tr, body, &CheckOptions::default())
}

/// `run_loaded` with `options`.
fn run_loaded_with(
    model: &Platform,
    tr: &Trajectory,
    body: &crate::model::Body,
    options: &CheckOptions,
) -> CheckReport {
    let dm = crate::physics::dynamics::DynamicsModel::new(
        model,
        Some(body),
        9.80665,
        Default::default(),
    )
    .unwrap();
    super::run(
        &Machine::of(model, dm).unwrap(),
        tr,
        options,
        AngleUnit::Deg,
        &RunLimits::default(),
    )
    .unwrap()
}
/// From rest, a first sample that moves is a velocity step: a `start_step` on every leg it
/// moves, its size the leg's rate there (heave 0.05 m/s at 1 rad/s: u_z 0.05 m/s). A motion
/// in progress, or eased in from rest, has none.
#[test]
fn a_trajectory_that_starts_moving_fails_with_a_start_step() {
    let model = presets::get("hexapod-6x3").unwrap();
    let mut input = heave(0.05, 1.0, 2.0);
    input.continues_motion = false;
    let r = check("hexapod-6x3", &input, &CheckOptions::default());
    assert_eq!(r.verdict, Verdict::Fail);
    let steps: Vec<&Violation> = r
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::StartStep)
        .collect();
    assert_eq!(steps.len(), model.legs.len(), "{}", r.summary);
    let mut d = KinematicsData::new(model);
    kinematics::inverse(model, &model.at_rest(&model.neutral), &mut d);
    for v in &steps {
        let u_z = d.legs[v.leg.unwrap() - 1].unit.z;
        assert!((v.peak - 0.05 * u_z).abs() < 1e-12, "{v:?}");
        assert_eq!((v.start_s, v.samples, v.unit), (0.0, 1, "m/s"));
    }
    input.continues_motion = true;
    assert_eq!(
        check("hexapod-6x3", &input, &CheckOptions::default()).verdict,
        Verdict::Pass
    );
    input.continues_motion = false;
    input.analytic.as_mut().unwrap().soft_start = Some(crate::description::SoftStart {
        duration_s: 1.0,
        shape: crate::description::RampShape::Quintic,
    });
    let r = check("hexapod-6x3", &input, &CheckOptions::default());
    assert_eq!(r.verdict, Verdict::Pass, "{}", r.summary);
}

/// A console export eased in from rest (quintic over 2 s, rounded to 0.1 mm and 0.001 deg,
/// 100 Hz, with noise) starts at rest within the data's own velocity error: no start step;
/// the same motion cut in at full speed has one.
#[test]
fn an_eased_export_starts_at_rest_and_a_cut_one_does_not() {
    let export = |eased: bool| {
        let mut noise = crate::test_support::noise(7, 1e-5);
        let data: Vec<f64> = (0..2001)
            .flat_map(|i| {
                let t = i as f64 * 0.01;
                let x = (t / 2.0).min(1.0);
                let ease = if eased {
                    x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
                } else {
                    1.0
                };
                let heave = 0.1 * ease * (1.2 * t).sin() + noise();
                let roll = 3.0 * ease * (0.8 * t).sin();
                let q = |v: f64, step: f64| (v / step).round() * step;
                [t, 0.0, 0.0, q(heave, 1e-4), q(roll, 1e-3), 0.0, 0.0]
            })
            .collect();
        TrajectoryInput::from_rows(crate::description::FlatRows { width: 7, data })
    };
    let eased = check("hexapod-6x3", &export(true), &CheckOptions::default());
    assert!(
        eased
            .violations
            .iter()
            .all(|v| v.kind != ViolationKind::StartStep),
        "{:?}",
        eased.violations
    );
    let cut = check("hexapod-6x3", &export(false), &CheckOptions::default());
    assert!(
        cut.violations
            .iter()
            .any(|v| v.kind == ViolationKind::StartStep),
        "{}",
        cut.summary
    );
}

#[test]
fn small_motion_passes_with_margins() {
    let r = check(
        "hexapod-6x3",
        &heave(0.05, 1.0, 10.0),
        &CheckOptions::default(),
    );
    assert_eq!(r.verdict, Verdict::Pass, "{}", r.summary);
    assert_eq!(r.samples, 10_001);
    assert!(r.summary.starts_with("PASS"));
    for l in &r.legs {
        assert!(l.stroke.margin_retracted_m > 0.0 && l.stroke.margin_extended_m > 0.0);
        assert!(l.speed_m_s.margin.unwrap() > 0.0);
    }
}

/// Pure heave of a symmetric platform: the stroke peak is the analytic one,
/// l(h) = sqrt(d^2 + h^2), and each excursion above the usable end is one interval.
#[test]
fn heave_beyond_the_stroke_gives_one_interval_per_crest() {
    let model = presets::get("hexapod-6x3").unwrap();
    let amp = 0.8;
    let r = check(
        "hexapod-6x3",
        &heave(amp, 1.0, 4.0 * std::f64::consts::PI),
        &CheckOptions::default(),
    );
    assert_eq!(r.verdict, Verdict::Fail);
    let leg = &model.legs[0];
    let l0 = {
        let mut d = KinematicsData::new(model);
        kinematics::inverse(
            model,
            &model.motion(&model.neutral, &[0.0; 6], &[0.0; 6]),
            &mut d,
        );
        d.legs[0].length
    };
    let h0 = model.neutral[2];
    let span2 = l0 * l0 - h0 * h0;
    let top = (span2 + (h0 + amp).powi(2)).sqrt() - leg.min_length_m;
    let maxes: Vec<&Violation> = r
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::StrokeMax && v.leg == Some(1))
        .collect();
    assert_eq!(maxes.len(), 2, "two crests in two periods: {maxes:?}");
    for v in &maxes {
        assert!(
            (v.peak - top).abs() < 1e-6,
            "peak {} vs analytic {top}",
            v.peak
        );
        assert!((v.excess - (top - leg.usable_stroke_m().1)).abs() < 1e-6);
        assert!(v.start_s < v.peak_time_s && v.peak_time_s < v.end_s);
        // Crest of sin(t) at pi/2 + 2 pi k.
        let tau = std::f64::consts::TAU;
        let r = (v.peak_time_s - std::f64::consts::FRAC_PI_2).rem_euclid(tau);
        assert!(r.min(tau - r) < 2e-3, "{v:?}");
    }
    assert!(
        r.violations
            .iter()
            .any(|v| v.kind == ViolationKind::StrokeMin)
    );
    assert!(
        r.summary.starts_with("FAIL") && r.summary.contains("stroke_max on H1"),
        "{}",
        r.summary
    );
}

/// The screened singularity maximum equals the brute-force exact maximum.
#[test]
fn screened_condition_maximum_is_exact_and_within_the_slack() {
    let mut input = heave(0.3, 2.0, 8.0);
    let a = input.analytic.as_mut().unwrap();
    a.roll = Some(DofMotion {
        offset: 0.0,
        sinusoids: vec![Sinusoid {
            amplitude: 8.0,
            frequency_hz: Some(0.3),
            omega_rad_s: None,
            phase: 10.0,
        }],
    });
    a.yaw = Some(DofMotion {
        offset: 0.0,
        sinusoids: vec![Sinusoid {
            amplitude: 15.0,
            frequency_hz: Some(0.7),
            omega_rad_s: None,
            phase: 0.0,
        }],
    });
    for preset in ["flight-simulator", "hexapod-6x3"] {
        let model = presets::get(preset).unwrap();
        let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
        let r = run(
            model,
            &tr,
            &CheckOptions::default(),
            AngleUnit::Deg,
            &RunLimits::default(),
        )
        .unwrap();
        let mut d = KinematicsData::new(model);
        let mut best = (0.0, 0.0);
        for i in 0..tr.len() {
            let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
            kinematics::inverse(model, &m, &mut d);
            let k = kinematics::condition_number(model, &m, &mut d);
            if k > best.0 {
                best = (k, tr.time_s[i]);
            }
        }
        // The reported maximum is an exact value, and within MAX_SLACK of the true maximum.
        let got = r.singularity.max_condition_number;
        assert!(
            got <= best.0 * (1.0 + 1e-12),
            "{preset}: {got} above the true maximum {}",
            best.0
        );
        assert!(
            got * (1.0 + crate::ground::conditioning::MAX_SLACK) >= best.0,
            "{preset}: {got} vs {}",
            best.0
        );
        let i = tr
            .time_s
            .iter()
            .position(|&t| t == r.singularity.max_time_s)
            .unwrap();
        let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
        kinematics::inverse(model, &m, &mut d);
        assert!((kinematics::condition_number(model, &m, &mut d) - got).abs() < 1e-12 * got);
        assert!(
            r.singularity.exact_evaluations < tr.len() / 2,
            "{preset}: {} exact of {}",
            r.singularity.exact_evaluations,
            tr.len()
        );
    }
}

#[test]
fn a_low_singularity_limit_is_a_violation() {
    let mut desc = presets::description("flight-simulator").unwrap();
    let model = Platform::from_description(&desc).unwrap();
    let k0 = crate::model::kinematics::condition_number_at(&model, &model.neutral);
    desc.singularity_limit = k0 * 1.001;
    let model = Platform::from_description(&desc).unwrap();
    let tr = Trajectory::from_input(&heave(0.3, 1.0, 7.0), &model, &TrajectoryLimits::default())
        .unwrap();
    let r = run(
        &model,
        &tr,
        &CheckOptions::default(),
        AngleUnit::Deg,
        &RunLimits::default(),
    )
    .unwrap();
    let s: Vec<_> = r
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::Singularity)
        .collect();
    assert!(!s.is_empty(), "{}", r.summary);
    assert!(s.iter().all(|v| v.leg.is_none() && v.peak > v.limit));
}

#[test]
fn series_is_decimated_and_capped() {
    let opts = CheckOptions {
        series_every: Some(100),
        ..Default::default()
    };
    let r = check("wood-pneumatic-0.8", &heave(0.05, 3.0, 2.0), &opts);
    let s = r.series.unwrap();
    assert_eq!(s.time_s.len(), 21);
    assert_eq!(s.length_m[0].len(), 6);
    assert!((s.time_s[1] - 0.1).abs() < 1e-12);
    let model = presets::get("wood-pneumatic-0.8").unwrap();
    let tr = Trajectory::from_input(&heave(0.05, 3.0, 2.0), model, &TrajectoryLimits::default())
        .unwrap();
    let limits = RunLimits {
        max_series_rows: 10,
        ..Default::default()
    };
    let e = run(model, &tr, &opts, AngleUnit::Deg, &limits).unwrap_err();
    assert!(matches!(e, Error::TooLarge(_)), "{e}");
}

#[test]
fn a_past_deadline_stops_the_check() {
    let model = presets::get("hexapod-6x3").unwrap();
    let tr = Trajectory::from_input(&heave(0.1, 1.0, 10.0), model, &TrajectoryLimits::default())
        .unwrap();
    let limits = RunLimits {
        budget: Budget::from(std::time::Instant::now(), std::time::Duration::ZERO),
        ..Default::default()
    };
    std::thread::sleep(std::time::Duration::from_millis(2));
    let e = run(
        model,
        &tr,
        &CheckOptions::default(),
        AngleUnit::Deg,
        &limits,
    )
    .unwrap_err();
    assert!(matches!(e, Error::DeadlineExceeded { .. }));
}

/// With the pumps off, the accumulators give up exactly the oil the hydraulic legs swept:
/// sum_i A_bore,i (l_i(end) - l_i(start)) for a pure extension; the pressure follows
/// p = p_0 V / (V - V_oil), and running dry is a supply_pressure violation.
#[test]
fn accumulators_give_the_swept_oil() {
    let mut d = crate::model::presets::description("flight-simulator").unwrap();
    d.hydraulic_supply = Some(crate::description::HydraulicSupplyDescription {
        pump_flow_m3_s: 0.0,
        supply_pressure_pa: 207e5,
        accumulator_volume_m3: 0.2,
        precharge_pa: 100e5,
        min_pressure_pa: None,
    });
    let model = Platform::from_description(&d).unwrap();
    // Heave up at constant speed 0.1 m/s for 2 s (rows with exact rates).
    let rows: Vec<f64> = (0..=200)
        .flat_map(|i| {
            let t = i as f64 * 0.01;
            let mut r = vec![t, 0.0, 0.0, 0.1 * t, 0.0, 0.0, 0.0];
            r.extend([0.0, 0.0, 0.1, 0.0, 0.0, 0.0]);
            r.extend([0.0; 6]);
            r
        })
        .collect();
    let input = TrajectoryInput::from_rows(crate::description::FlatRows {
        width: 19,
        data: rows,
    });
    let tr = Trajectory::from_input(&input, &model, &TrajectoryLimits::default()).unwrap();
    let body = crate::model::Body {
        mass_kg: 1000.0,
        com: Default::default(),
        inertia: nalgebra::Matrix3::identity() * 100.0,
    };
    let r = run_loaded(&model, &tr, &body);
    let s = r.dynamics.as_ref().unwrap().supply.clone().unwrap();
    let bore = 0.0113;
    let l = |q: &crate::ground::pose::Coords| {
        let mut k = KinematicsData::new(&model);
        kinematics::inverse(&model, &model.motion(q, &[0.0; 6], &[0.0; 6]), &mut k);
        k.legs.iter().map(|s| s.length).collect::<Vec<_>>()
    };
    let swept: f64 = l(&tr.q[200])
        .iter()
        .zip(l(&tr.q[0]))
        .map(|(a, b)| bore * (a - b))
        .sum();
    // Trapezoid-free bookkeeping: the rectangle rule over 200 steps of the (nearly constant) rate.
    assert!(
        (s.usable_oil_m3 - s.min_oil_m3 - swept).abs() < 2e-3 * swept,
        "{} vs {swept}",
        s.usable_oil_m3 - s.min_oil_m3
    );
    let oil = s.min_oil_m3;
    assert!(
        (s.min_pressure_pa - 100e5 * 0.2 / (0.2 - oil)).abs() < 1.0,
        "{}",
        s.min_pressure_pa
    );
    assert!(
        r.violations
            .iter()
            .all(|v| v.kind != ViolationKind::SupplyPressure)
    );

    // A smaller accumulator runs dry: the supply fails from then on.
    d.hydraulic_supply.as_mut().unwrap().accumulator_volume_m3 = 0.005;
    let model = Platform::from_description(&d).unwrap();
    let r = run_loaded(&model, &tr, &body);
    let v: Vec<_> = r
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::SupplyPressure)
        .collect();
    assert_eq!(v.len(), 1, "{}", r.summary);
    assert!(v[0].end_s == 2.0 && v[0].peak == 0.0 && v[0].unit == "Pa");
}

/// The valve parabola: needed flow over K_q sqrt(1 - P_L/P_s).
#[test]
fn valve_flow_ratio_follows_the_parabola() {
    let mut d = crate::model::presets::description("flight-simulator").unwrap();
    if let Some(crate::description::ActuatorDescription::Hydraulic {
        no_load_flow_m3_s, ..
    }) = d.symmetric.as_mut().unwrap().leg.actuator.as_mut()
    {
        *no_load_flow_m3_s = Some(0.01);
    }
    let model = Platform::from_description(&d).unwrap();
    let tr = Trajectory::from_input(&heave(0.3, 2.0, 4.0), &model, &TrajectoryLimits::default())
        .unwrap();
    let heavy = crate::model::Body {
        mass_kg: 20_000.0,
        com: Default::default(),
        inertia: nalgebra::Matrix3::identity() * 1e4,
    };
    let r = run_loaded(&model, &tr, &heavy);
    let dynamics = r.dynamics.unwrap();
    let valve = &dynamics.valves[0];
    // Recompute the ratio at its peak from the leg's own force and rate.
    let i = tr
        .time_s
        .iter()
        .position(|&t| t == valve.max_time_s)
        .unwrap();
    let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
    let mut kin = KinematicsData::new(&model);
    kinematics::inverse(&model, &m, &mut kin);
    let dm = crate::physics::dynamics::DynamicsModel::new(
        &model,
        Some(&heavy),
        9.80665,
        Default::default(),
    )
    .unwrap();
    let mut out = crate::physics::dynamics::DynamicsData::new(&model, &dm);
    crate::physics::dynamics::inverse(&model, &dm, &m, &kin, &mut out).unwrap();
    let (f, rate) = (out.forces[0], kin.legs[0].rate);
    let (area, load) = if rate >= 0.0 {
        (0.0113, f / 0.0113)
    } else {
        (0.0063, -f / 0.0063)
    };
    let expected = area * rate.abs() / (0.01 * (1.0 - load / 207e5).sqrt());
    assert!(
        (valve.max_flow_ratio - expected).abs() < 1e-12 * expected,
        "{} vs {expected}",
        valve.max_flow_ratio
    );
    assert!(valve.max_flow_ratio > 0.1);
}

/// An electric actuator whose force limit falls with speed: the same heave motion and load
/// pass with a flat limit and break the derated one, and the interval reports the limit
/// at the peak from the curve.
#[test]
fn speed_dependent_electric_limit() {
    let curve = vec![[0.0, 60_000.0], [0.2, 60_000.0], [0.4, 20_000.0]];
    let mut d = crate::model::presets::description("flight-simulator").unwrap();
    let run = |d: &crate::description::PlatformDescription| {
        let model = Platform::from_description(d).unwrap();
        let tr =
            Trajectory::from_input(&heave(0.3, 2.0, 6.0), &model, &TrajectoryLimits::default())
                .unwrap();
        let body = crate::model::Body {
            mass_kg: 12_000.0,
            com: nalgebra::Vector3::new(0.0, 0.0, 1.0),
            inertia: nalgebra::Matrix3::identity() * 2e4,
        };
        let r = run_loaded(&model, &tr, &body);
        (model, r)
    };
    let leg = &mut d.symmetric.as_mut().unwrap().leg;
    leg.actuator = Some(crate::description::ActuatorDescription::Electric {
        max_push_n: 60_000.0,
        max_pull_n: 60_000.0,
        force_speed_curve: Vec::new(),
    });
    let (_, flat) = run(&d);
    assert!(
        flat.violations
            .iter()
            .all(|v| v.kind != ViolationKind::ForcePush),
        "{:?}",
        flat.violations
    );
    let leg = &mut d.symmetric.as_mut().unwrap().leg;
    leg.actuator = Some(crate::description::ActuatorDescription::Electric {
        max_push_n: 60_000.0,
        max_pull_n: 60_000.0,
        force_speed_curve: curve.clone(),
    });
    let (model, derated) = run(&d);
    let v = derated
        .violations
        .iter()
        .find(|v| v.kind == ViolationKind::ForcePush)
        .expect("a push violation with the derated limit");
    // The reported limit is the curve at the leg's speed at the peak.
    assert!(v.limit < 60_000.0 && v.limit >= 20_000.0, "{v:?}");
    let leg = &model.legs[v.leg.unwrap() - 1];
    let interp = |s: f64| {
        if s <= 0.2 {
            60_000.0
        } else if s >= 0.4 {
            20_000.0
        } else {
            60_000.0 - (s - 0.2) / 0.2 * 40_000.0
        }
    };
    assert!((leg.capacity_at(0.3).unwrap().0 - interp(0.3)).abs() < 1e-9);
    assert_eq!(leg.capacity_at(-0.5).unwrap(), (20_000.0, 20_000.0));
    assert!(
        derated
            .dynamics
            .as_ref()
            .unwrap()
            .feasibility
            .as_ref()
            .unwrap()
            .samples
            .get(crate::physics::feasibility::Status::Infeasible)
            > 0
    );
    // A curve with speeds out of order is refused, naming the point.
    let leg = &mut d.symmetric.as_mut().unwrap().leg;
    leg.actuator = Some(crate::description::ActuatorDescription::Electric {
        max_push_n: 1.0,
        max_pull_n: 1.0,
        force_speed_curve: vec![[0.0, 1.0], [0.5, 1.0], [0.3, 1.0]],
    });
    let e = format!("{:?}", Platform::from_description(&d).unwrap_err());
    assert!(e.contains("force_speed_curve[2]"), "{e}");
}

/// A wrench series that holds one value gives the forces of that constant wrench, and one
/// that ramps gives, at each sample, the forces of the constant wrench of that instant.
#[test]
fn external_wrench_series_matches_constant_wrenches() {
    use crate::description::{WrenchDescription, WrenchSeries};
    use crate::physics::dynamics::{DynamicsData, DynamicsModel};
    let model = presets::get("flight-simulator").unwrap();
    let tr =
        Trajectory::from_input(&heave(0.2, 1.0, 2.0), model, &TrajectoryLimits::default()).unwrap();
    let body = crate::model::Body {
        mass_kg: 8000.0,
        com: nalgebra::Vector3::new(0.0, 0.0, 1.0),
        inertia: nalgebra::Matrix3::identity() * 1e4,
    };
    let constant = WrenchDescription {
        force_n: [3000.0, 0.0, -5000.0],
        moment_n_m: [0.0, 1000.0, 0.0],
        point_m: [0.5, 0.0, 1.0],
    };
    let series = WrenchSeries {
        time_s: vec![0.0, 1.0, 2.0],
        force_n: vec![
            [0.0, 0.0, 0.0],
            [3000.0, 0.0, -5000.0],
            [6000.0, 0.0, -10000.0],
        ],
        moment_n_m: vec![[0.0, 0.0, 0.0], [0.0, 1000.0, 0.0], [0.0, 2000.0, 0.0]],
        point_m: [0.5, 0.0, 1.0],
    };
    series.validate("s", 10).unwrap();
    let mut with_series =
        DynamicsModel::new(model, Some(&body), 9.80665, Default::default()).unwrap();
    with_series.external_series = Some(series.clone());
    let mut kin = KinematicsData::new(model);
    let mut a = DynamicsData::new(model, &with_series);
    for i in (0..tr.len()).step_by(97) {
        let t = tr.time_s[i];
        let m = model.motion(&tr.q[i], &tr.qd[i], &tr.qdd[i]);
        kinematics::inverse(model, &m, &mut kin);
        a.set_time(&with_series, t);
        crate::physics::dynamics::inverse(model, &with_series, &m, &kin, &mut a).unwrap();
        // The constant wrench of this instant: the series is linear, t / 1 s of `constant`.
        let s = t;
        let here = WrenchDescription {
            force_n: constant.force_n.map(|v| v * s),
            moment_n_m: constant.moment_n_m.map(|v| v * s),
            point_m: constant.point_m,
        };
        let dm = DynamicsModel::new(model, Some(&body), 9.80665, here).unwrap();
        let mut b = DynamicsData::new(model, &dm);
        crate::physics::dynamics::inverse(model, &dm, &m, &kin, &mut b).unwrap();
        for (x, y) in a.forces.iter().zip(&b.forces) {
            assert!(
                (x - y).abs() < 1e-6 * (1.0 + y.abs()),
                "t = {t}: {x} vs {y}"
            );
        }
    }
    // Bad series are refused by field.
    let mut bad = series.clone();
    bad.time_s[2] = 0.5;
    bad.force_n.pop();
    let e = format!(
        "{:?}",
        bad.validate("dynamics.external_wrench_series", 10)
            .unwrap_err()
    );
    assert!(
        e.contains("external_wrench_series.force_n") && e.contains("time_s[2]"),
        "{e}"
    );
    assert!(series.validate("s", 2).is_err());
}

/// A quantity that is not a number fails the check (it once passed: NaN compares false
/// with every limit). The payload is built here past the validation that would refuse it,
/// so the monitor itself is tested: NaN forces are `non_finite` violations on every leg,
/// a NaN-only leg reports zero extremes, and nothing in the report is non-finite.
#[test]
fn non_finite_quantities_fail_the_check() {
    let model = presets::get("hexapod-6x3").unwrap();
    let tr = Trajectory::from_input(&heave(0.05, 1.0, 1.0), model, &TrajectoryLimits::default())
        .unwrap();
    let sane = run_loaded(model, &tr, &crate::model::Body::NONE);
    assert_eq!(sane.verdict, Verdict::Pass, "{}", sane.summary);
    let nan = crate::model::Body {
        mass_kg: 1000.0,
        com: nalgebra::Vector3::new(f64::NAN, 0.0, 0.0),
        ..crate::model::Body::NONE
    };
    let r = run_loaded(model, &tr, &nan);
    assert_eq!(r.verdict, Verdict::Fail, "{}", r.summary);
    let nf: Vec<&Violation> = r
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::NonFinite)
        .collect();
    assert!(!nf.is_empty(), "{}", r.summary);
    for v in &nf {
        assert_eq!(v.quantity, Some(Quantity::Force), "{v:?}");
        assert_eq!((v.start_s, v.samples), (0.0, tr.len()));
        assert_eq!((v.peak, v.limit, v.excess), (0.0, 0.0, 0.0));
    }
    assert!(r.summary.contains("non_finite"), "{}", r.summary);
    assert_eq!(crate::ground::finite_answer::first_non_finite(&r), None);

    // One sample of NaN in the kinematic state: one interval of one sample, on its leg.
    let mut tr2 = tr.clone();
    tr2.q[500][2] = f64::NAN;
    let r = run(
        model,
        &tr2,
        &CheckOptions::default(),
        AngleUnit::Deg,
        &RunLimits::default(),
    )
    .unwrap();
    assert_eq!(r.verdict, Verdict::Fail);
    let nf: Vec<&Violation> = r
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::NonFinite)
        .collect();
    assert_eq!(nf.len(), model.legs.len(), "{:?}", r.violations);
    assert!(
        nf.iter()
            .all(|v| v.samples == 1 && v.start_s == tr.time_s[500])
    );
    assert!(nf.iter().all(|v| v.quantity == Some(Quantity::Length)));
    assert_eq!(crate::ground::finite_answer::first_non_finite(&r), None);
}

/// Every sample NaN: the extremes never set are 0 in the report, not infinities.
#[test]
fn a_check_of_nothing_finite_reports_no_infinity() {
    let model = presets::get("flight-simulator").unwrap();
    let mut tr =
        Trajectory::from_input(&heave(0.05, 1.0, 0.1), model, &TrajectoryLimits::default())
            .unwrap();
    for q in &mut tr.q {
        q[0] = f64::INFINITY;
    }
    let r = run(
        model,
        &tr,
        &CheckOptions::default(),
        AngleUnit::Deg,
        &RunLimits::default(),
    )
    .unwrap();
    assert_eq!(r.verdict, Verdict::Fail);
    assert_eq!(
        crate::ground::finite_answer::first_non_finite(&r),
        None,
        "{r:?}"
    );
    assert!(
        r.legs
            .iter()
            .all(|l| l.stroke.min_m == 0.0 && l.stroke.max_m == 0.0)
    );
}

fn with_tube(position_m: f64) -> CheckOptions {
    CheckOptions {
        tracking_error: Some(tube::TrackingError {
            position_m: Some(position_m),
            ..Default::default()
        }),
        ..CheckOptions::default()
    }
}

/// A tube of no width goes through every widening and answers what the plain check does,
/// to the bit: the same verdict, violations, coverage and extremes, passing or failing.
#[test]
fn a_tube_of_no_width_is_the_plain_check_to_the_bit() {
    for input in [
        heave(0.05, 1.0, 6.0),
        heave(0.8, 1.0, 4.0 * std::f64::consts::PI),
    ] {
        let plain = check("hexapod-6x3", &input, &CheckOptions::default());
        let tubed = check("hexapod-6x3", &input, &with_tube(0.0));
        assert_eq!(tubed.verdict, plain.verdict);
        assert_eq!(tubed.violations, plain.violations);
        assert_eq!(tubed.violation_count, plain.violation_count);
        assert_eq!(tubed.coverage, plain.coverage);
        assert_eq!(tubed.legs, plain.legs);
        assert_eq!(tubed.singularity, plain.singularity);
        assert!(plain.tube.is_none());
        let t = tubed.tube.unwrap();
        assert!(t.limits.iter().all(|u| u.allowance == 0.0), "{t:?}");
        // The condition number goes through the tube's path too, and it adds nothing.
        let c = t.condition.unwrap();
        assert_eq!(c.in_tube, c.commanded);
        assert_eq!(c.commanded, plain.singularity.max_condition_number);
        assert!(
            t.commanded_only
                .iter()
                .all(|k| *k != ViolationKind::Singularity)
        );
    }
}

/// The condition number is watched over the tube: a narrow tube raises its bound a little
/// and keeps it below the limit; a wide one takes the bound past the limit, a singularity
/// violation that the plain check does not have.
#[test]
fn the_tube_watches_the_condition_number() {
    let input = heave(0.05, 1.0, 6.0);
    let plain = check("hexapod-6x3", &input, &CheckOptions::default());
    let singular = |r: &CheckReport| {
        (r.violations.iter())
            .filter(|v| v.kind == ViolationKind::Singularity)
            .count()
    };
    assert_eq!(singular(&plain), 0);
    let narrow = check("hexapod-6x3", &input, &with_tube(0.001));
    let c = narrow.tube.as_ref().unwrap().condition.unwrap();
    assert!(c.commanded < c.in_tube && c.in_tube < c.limit, "{c:?}");
    assert_eq!(singular(&narrow), 0);
    // 1 m on 6.6 m legs: D passes sigma_min, so some pose in the tube may be singular.
    let wide = check("hexapod-6x3", &input, &with_tube(1.0));
    let c = wide.tube.as_ref().unwrap().condition.unwrap();
    assert!(c.in_tube > c.limit, "{c:?}");
    assert!(singular(&wide) > 0, "{:?}", wide.violations);
}

/// On a pivot (the two-DOF universal joint, pitching) the condition number is certified
/// between samples and watched over the tube as on a free platform: a tube of no width
/// adds nothing to it, a 0.5 deg one raises its bound and leaves it below the limit, and
/// it is not among the quantities the tube leaves on the commanded motion.
#[test]
fn a_pivots_condition_number_is_certified_and_watched_in_the_tube() {
    let mut input = heave(0.0, 1.0, 6.0);
    if let Some(a) = input.analytic.as_mut() {
        a.pitch = a.heave.take().map(|mut d| {
            d.sinusoids[0].amplitude = 5.0;
            d
        });
    }
    let singular = |r: &CheckReport| {
        let mut q = r.coverage.quantities.iter();
        q.find(|q| q.kind == ViolationKind::Singularity)
            .map(|q| q.status)
    };
    let plain = check("two-dof-universal", &input, &CheckOptions::default());
    assert_eq!(singular(&plain), Some(between::CoverageStatus::Certified));
    let angle = |deg: f64| CheckOptions {
        tracking_error: Some(tube::TrackingError {
            angle_deg: Some(deg),
            ..Default::default()
        }),
        ..CheckOptions::default()
    };
    let none = check("two-dof-universal", &input, &angle(0.0));
    let c = none.tube.as_ref().unwrap().condition.unwrap();
    assert_eq!(c.in_tube, c.commanded);
    assert_eq!(c.commanded, plain.singularity.max_condition_number);
    let tubed = check("two-dof-universal", &input, &angle(0.5));
    let t = tubed.tube.as_ref().unwrap();
    let c = t.condition.unwrap();
    assert!(c.commanded < c.in_tube && c.in_tube < c.limit, "{c:?}");
    assert!(!t.commanded_only.contains(&ViolationKind::Singularity));
    assert_eq!(singular(&tubed), Some(between::CoverageStatus::Certified));
}

/// A slow heave whose tightest stroke margin is 5 mm: a 4 mm position tube passes with
/// 1 mm left (80 % of the margin used), a 6 mm one fails by 1 mm, found between samples
/// or at them, on the stroke alone.
#[test]
fn a_tube_that_uses_4_of_5_mm_passes_and_one_of_6_mm_fails() {
    let omega = 0.5;
    let input = |a: f64| heave(a, omega, std::f64::consts::TAU / omega / 2.0);
    let margin = |a: f64| {
        let r = check("hexapod-6x3", &input(a), &CheckOptions::default());
        let m = r.legs.iter().map(|l| l.stroke.margin_extended_m);
        m.fold(f64::INFINITY, f64::min)
    };
    // The crest height that leaves 5 mm, by bisection on the checked margin.
    let (mut lo, mut hi) = (0.1, 1.0);
    assert!(margin(lo) > 0.005 && margin(hi) < 0.005);
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if margin(mid) > 0.005 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let a = 0.5 * (lo + hi);
    let pass = check("hexapod-6x3", &input(a), &with_tube(0.004));
    assert_eq!(pass.verdict, Verdict::Pass, "{}", pass.summary);
    let used = pass.tube.as_ref().unwrap();
    let stroke = used
        .limits
        .iter()
        .find(|u| u.kind == ViolationKind::StrokeMax)
        .unwrap();
    assert!((stroke.margin_in_tube - 0.001).abs() < 1e-6, "{stroke:?}");
    assert!((stroke.share.unwrap() - 0.8).abs() < 1e-3, "{stroke:?}");
    assert!(pass.summary.contains("tracking tube"), "{}", pass.summary);

    let fail = check("hexapod-6x3", &input(a), &with_tube(0.006));
    assert_eq!(fail.verdict, Verdict::Fail, "{}", fail.summary);
    assert!(
        fail.violations
            .iter()
            .all(|v| v.kind == ViolationKind::StrokeMax),
        "{:?}",
        fail.violations
    );
    let worst = fail.violations.iter().map(|v| v.excess).fold(0.0, f64::max);
    assert!((worst - 0.001).abs() < 1e-6, "{worst}");
}

/// The search between samples on a second worker, beside the samples, gives the one-worker
/// report to the bit: heave crests that drift against 1 Hz samples (some caught at samples,
/// some only between them), with forces (their intervals close after the search's) and a
/// cap that lists fewer intervals than there are.
#[test]
fn the_search_beside_the_samples_gives_the_same_report() {
    let model = presets::get("hexapod-6x3").unwrap();
    let mut input = heave(0.80, 2.0 * std::f64::consts::PI * 0.0937, 60.0);
    if let Some(a) = input.analytic.as_mut() {
        a.sample_rate_hz = 1.0;
    }
    let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
    let body = crate::model::Body {
        mass_kg: 1000.0,
        com: Default::default(),
        inertia: nalgebra::Matrix3::identity() * 100.0,
    };
    let dm = crate::physics::dynamics::DynamicsModel::new(
        model,
        Some(&body),
        9.80665,
        Default::default(),
    )
    .unwrap();
    let machine = Machine::of(model, dm).unwrap();
    let on = |n: usize, max_violations: usize| {
        let options = CheckOptions {
            max_violations,
            ..CheckOptions::default()
        };
        let limits = RunLimits {
            workers: crate::ground::workers::Workers::fixed(n),
            ..Default::default()
        };
        super::run(&machine, &tr, &options, AngleUnit::Deg, &limits).unwrap()
    };
    let all = on(1, 1000);
    assert!(
        all.violations
            .iter()
            .any(|v| v.between_samples && v.samples == 0)
            && all.violations.iter().any(|v| v.samples > 0),
        "{:#?}",
        all.violations
    );
    assert_eq!(format!("{all:?}"), format!("{:?}", on(2, 1000)));
    let capped = on(1, 3);
    assert!(capped.violations_truncated, "{}", capped.violation_count);
    assert_eq!(format!("{capped:?}"), format!("{:?}", on(2, 3)));
}

/// A kinematic check runs in two halves of its samples, each with its own search (the
/// second on a second worker when one is free; with a series, only the search in two parts,
/// the second evaluating its own kinematics): one worker or two give the same report to the
/// bit, and so does one pass over every sample (no part's evaluations run out here), with
/// and without a tube. Heave at the sample rate: every sample at mid-stroke, every step's
/// crest past the stroke's end, so one interval found only between samples spans the split;
/// and a crest on the split at 1 kHz, caught at samples across it and between them; each
/// with a cap that lists fewer intervals than there are.
#[test]
fn a_kinematic_check_in_two_parts_is_one_check() {
    let model = presets::get("hexapod-6x3").unwrap();
    let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
    // 2101 samples at 0.2 Hz, split at step 1056 (t = 5280 s): 0.3 m + 0.45 m cresting
    // there, within at every sample; 0.1 m at 0.2 Hz, zero at each sample, takes every
    // step's crest past the stroke's end for some minutes around the split.
    let mut aliased = heave(0.1, 0.4 * std::f64::consts::PI, 10500.0);
    if let Some(a) = aliased.analytic.as_mut() {
        a.sample_rate_hz = 0.2;
        let heave = a.heave.as_mut().unwrap();
        heave.offset = 0.3;
        heave.sinusoids.push(Sinusoid {
            amplitude: 0.45,
            frequency_hz: None,
            omega_rad_s: Some(0.5 * std::f64::consts::PI / 5280.0),
            phase: 0.0,
        });
    }
    // 5001 samples, split at step 2496, t = 2.496 s: this crests within that step.
    let on_the_split = heave(0.8, 0.5 * std::f64::consts::PI / 2.4965, 5.0);
    let long = TrajectoryLimits {
        max_duration_s: 20_000.0,
        ..Default::default()
    };
    for (input, split) in [(aliased, 1056), (on_the_split, 2496)] {
        let tr = Trajectory::from_input(&input, model, &long).unwrap();
        assert_eq!(super::part_starts(&machine, &tr, false), [0, split]);
        let on = |n: usize, options: &CheckOptions, parts: bool| {
            let limits = RunLimits {
                workers: crate::ground::workers::Workers::fixed(n),
                ..Default::default()
            };
            super::split::set(parts);
            let r = super::run(&machine, &tr, options, AngleUnit::Deg, &limits).unwrap();
            super::split::set(true);
            r
        };
        // Each part screens the condition number against its own running maximum, so it
        // may evaluate more samples exactly; the maximum is the same within the screen's
        // slack (here the split's first sample is evaluated and is the largest), and so is
        // the tube's bound on it.
        let but_the_condition = |mut r: CheckReport, of: &CheckReport| {
            let (a, b) = (
                r.singularity.max_condition_number,
                of.singularity.max_condition_number,
            );
            assert!((a - b).abs() <= conditioning::MAX_SLACK * b, "{a} {b}");
            r.singularity = of.singularity.clone();
            if let (Some(t), Some(u)) = (r.tube.as_mut(), of.tube.as_ref()) {
                let (a, b) = (t.condition.unwrap().in_tube, u.condition.unwrap().in_tube);
                assert!((a - b).abs() <= conditioning::MAX_SLACK * b, "{a} {b}");
                t.condition = u.condition;
            }
            format!("{r:?}")
        };
        let capped = CheckOptions {
            max_violations: 3,
            ..CheckOptions::default()
        };
        let series = CheckOptions {
            series_every: Some(7),
            ..CheckOptions::default()
        };
        for options in [CheckOptions::default(), capped, with_tube(0.002), series] {
            let one = on(1, &options, true);
            let text = format!("{one:?}");
            if options.max_violations == 3 {
                assert!(one.violations_truncated, "{text}");
            } else {
                assert!(text.contains("between_samples: true"), "{text}");
            }
            assert_eq!(text, format!("{:?}", on(2, &options, true)));
            let whole = on(1, &options, false);
            assert_eq!(but_the_condition(one, &whole), format!("{whole:?}"));
        }
    }
}

/// One sinusoid of `amplitude` (m or deg) at `omega` (rad/s).
fn sinusoid(amplitude: f64, omega: f64, phase: f64) -> Option<DofMotion> {
    Some(DofMotion {
        offset: 0.0,
        sinusoids: vec![Sinusoid {
            amplitude,
            frequency_hz: None,
            omega_rad_s: Some(omega),
            phase,
        }],
    })
}

/// The tube's screen at the samples (`tube::screen`) spares most legs the exact allowance
/// and changes no report, to the bit: tubes from narrow to wide (some failing on joint
/// angles, strokes and the condition number), motions in every axis, on presets of each
/// mobility and size.
#[test]
fn the_tubes_screen_changes_no_report() {
    let mut every_axis = heave(0.25, 2.0, 8.0);
    if let Some(a) = every_axis.analytic.as_mut() {
        (a.surge, a.sway) = (sinusoid(0.2, 1.3, 0.4), sinusoid(0.15, 0.7, 1.1));
        (a.roll, a.pitch) = (sinusoid(8.0, 0.9, 0.2), sinusoid(6.0, 1.7, 2.0));
        a.yaw = sinusoid(12.0, 0.5, 0.9);
    }
    let mut pitching = heave(0.0, 1.0, 6.0);
    if let Some(a) = pitching.analytic.as_mut() {
        (a.heave, a.pitch) = (None, sinusoid(5.0, 2.0, 0.0));
    }
    let tube = |p: f64, a: f64, v: f64, acc: f64| CheckOptions {
        tracking_error: Some(tube::TrackingError {
            position_m: Some(p),
            angle_deg: Some(a),
            velocity_m_s: Some(v),
            acceleration_m_s2: Some(acc),
        }),
        ..CheckOptions::default()
    };
    let tubes = [
        tube(0.003, 0.05, 0.0, 0.0),
        tube(0.01, 0.5, 0.02, 0.5),
        tube(0.08, 4.0, 0.3, 5.0),
    ];
    let cases = [
        ("hexapod-6x3", heave(0.8, 1.0, 4.0 * std::f64::consts::PI)),
        ("hexapod-6x3", every_axis.clone()),
        ("flight-simulator", every_axis.clone()),
        ("wood-pneumatic-0.4", every_axis),
        ("two-dof-universal", pitching),
    ];
    let _switch = tube::SWITCH.lock().unwrap_or_else(|e| e.into_inner());
    let mut failing = 0;
    for (preset, input) in &cases {
        for options in &tubes {
            let screened = check(preset, input, options);
            tube::EXACT_ONLY.store(true, std::sync::atomic::Ordering::Relaxed);
            let exact = check(preset, input, options);
            tube::EXACT_ONLY.store(false, std::sync::atomic::Ordering::Relaxed);
            assert_eq!(screened, exact, "{preset} {options:?}");
            failing += usize::from(screened.verdict == Verdict::Fail);
        }
    }
    assert!(failing >= 3, "the cases pass and fail: {failing} fail");
}

/// With forces, the tube widens each actuated leg's push and pull over its accelerations: a
/// tube of no width changes no force result, to the bit; one whose allowance takes half the
/// least force margin passes with that half left, and one that takes one and a half of it
/// fails on a force limit; the report lists the force limits as widened in part.
#[test]
fn the_tube_widens_the_forces_over_its_accelerations() {
    let model = presets::get("hexapod-6x3").unwrap();
    let tr = Trajectory::from_input(&heave(0.05, 1.0, 3.0), model, &TrajectoryLimits::default())
        .unwrap();
    // The report's top assembly (the 6x3-top-assembly payload preset).
    let body = crate::model::Body {
        mass_kg: 33_870.0,
        com: nalgebra::Vector3::new(0.0, 0.0, -1.8175),
        inertia: nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
            3.6773e6, 3.6748e6, 5.5416e6,
        )),
    };
    let accel = |ea: f64| CheckOptions {
        tracking_error: Some(tube::TrackingError {
            acceleration_m_s2: Some(ea),
            ..Default::default()
        }),
        ..CheckOptions::default()
    };
    let plain = run_loaded_with(model, &tr, &body, &CheckOptions::default());
    assert_eq!(plain.verdict, Verdict::Pass, "{}", plain.summary);
    let none = run_loaded_with(model, &tr, &body, &accel(0.0));
    assert_eq!(none.verdict, plain.verdict);
    assert_eq!(none.violations, plain.violations);
    assert_eq!(none.dynamics, plain.dynamics);
    let force_use = |r: &CheckReport| {
        let t = r.tube.as_ref().unwrap();
        assert!(
            t.partly_widened.contains(&ViolationKind::ForcePush),
            "{t:?}"
        );
        assert!(
            !t.commanded_only.contains(&ViolationKind::ForcePull),
            "{t:?}"
        );
        (t.limits.iter())
            .filter(|u| matches!(u.kind, ViolationKind::ForcePush | ViolationKind::ForcePull))
            .min_by(|a, b| a.margin_in_tube.total_cmp(&b.margin_in_tube))
            .cloned()
            .unwrap()
    };
    let u0 = force_use(&none);
    assert_eq!(u0.allowance, 0.0);
    // Every leg pushes all along: the least push margin is the summary's.
    let mut push = none.tube.as_ref().unwrap().limits.iter();
    let push = push.find(|u| u.kind == ViolationKind::ForcePush).unwrap();
    let legs = plain.dynamics.as_ref().unwrap().legs.iter();
    let least_push = legs
        .filter_map(|l| l.margin_push_n)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(push.margin_commanded, least_push);
    // The allowance grows in proportion to e_a: find the e_a that takes the whole margin.
    let probe = force_use(&run_loaded_with(model, &tr, &body, &accel(0.1)));
    assert!(probe.allowance > 0.0, "{probe:?}");
    let whole = 0.1 * probe.margin_commanded / probe.allowance;
    let half = run_loaded_with(model, &tr, &body, &accel(0.5 * whole));
    let u = force_use(&half);
    assert_eq!(half.verdict, Verdict::Pass, "{}", half.summary);
    assert!(u.margin_in_tube > 0.0 && u.share.unwrap() <= 0.51, "{u:?}");
    assert_eq!(u.margin_in_tube, u.margin_commanded - u.allowance);
    let over = run_loaded_with(model, &tr, &body, &accel(1.5 * whole));
    assert_eq!(over.verdict, Verdict::Fail, "{}", over.summary);
    assert!(force_use(&over).margin_in_tube < 0.0);
    let forces = (over.violations.iter())
        .filter(|v| matches!(v.kind, ViolationKind::ForcePush | ViolationKind::ForcePull));
    assert!(forces.count() > 0, "{:?}", over.violations);
}
