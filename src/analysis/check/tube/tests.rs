use proptest::prelude::*;

use super::*;
use crate::model::kinematics::leg_state;
use crate::model::presets;

/// The rotation angle between two orientations (rad).
fn angle_between(a: &nalgebra::Matrix3<f64>, b: &nalgebra::Matrix3<f64>) -> f64 {
    let c = ((a * b.transpose()).trace() - 1.0) / 2.0;
    c.clamp(-1.0, 1.0).acos()
}

#[test]
fn a_tube_of_no_width_allows_nothing() {
    let model = presets::get("hexapod-6x3").unwrap();
    let tube = Tube::new(&TrackingError::default(), model).unwrap();
    let a = tube.allowance(0, 2.0, 0.7, 9.0, 0.3);
    assert_eq!(a, Allowance::ZERO);
}

#[test]
fn a_tube_that_reaches_the_base_joint_bounds_nothing() {
    let model = presets::get("hexapod-6x3").unwrap();
    let te = TrackingError {
        position_m: Some(3.0),
        ..Default::default()
    };
    let a = Tube::new(&te, model)
        .unwrap()
        .allowance(0, 2.0, 0.0, 0.0, 0.0);
    assert!(a.length_m.is_infinite() && a.acceleration_m_s2.is_infinite());
}

#[test]
fn negative_or_huge_tracking_errors_are_refused_by_field() {
    let te = TrackingError {
        position_m: Some(-0.001),
        angle_deg: Some(120.0),
        ..Default::default()
    };
    let e = te
        .validate("options.tracking_error")
        .unwrap_err()
        .to_string();
    assert!(e.contains("options.tracking_error.position_m"), "{e}");
    assert!(e.contains("options.tracking_error.angle_deg"), "{e}");
}

/// Enclosures hold: any state off the commanded one (pose, rates, accelerations perturbed),
/// with the tube set to just contain it (its measured position, rotation and joint velocity
/// and acceleration errors), moves every leg's length, rate, acceleration and joint angles
/// by at most the allowance computed from the commanded state. Every preset.
fn allowance_holds(preset: &str, q: [f64; 6], qd: [f64; 6], qdd: [f64; 6], d: [[f64; 6]; 3]) {
    let model = presets::get(preset).unwrap();
    let add = |a: [f64; 6], b: [f64; 6]| std::array::from_fn::<f64, 6, _>(|k| a[k] + b[k]);
    let m = model.motion(&q, &qd, &qdd);
    let m2 = model.motion(&add(q, d[0]), &add(qd, d[1]), &add(qdd, d[2]));
    let states: Vec<_> = model
        .legs
        .iter()
        .map(|l| (leg_state(l, &m), leg_state(l, &m2)))
        .collect();
    let max = |f: &dyn Fn(&LegState, &LegState) -> f64| {
        states.iter().map(|(a, b)| f(a, b)).fold(0.0, f64::max)
    };
    let te = TrackingError {
        position_m: Some((m2.position - m.position).norm()),
        angle_deg: Some(angle_between(&m2.rotation, &m.rotation).to_degrees()),
        velocity_m_s: Some(max(&|a, b| (b.joint_velocity - a.joint_velocity).norm())),
        acceleration_m_s2: Some(max(&|a, b| {
            (b.joint_acceleration - a.joint_acceleration).norm()
        })),
    };
    let tube = Tube::new(&te, model).unwrap();
    let acos = |c: f64| c.clamp(-1.0, 1.0).acos();
    for (i, (a, b)) in states.iter().enumerate() {
        let al = tube.at(i, a);
        let tol = 1e-9;
        assert!(
            (b.length - a.length).abs() <= al.length_m + tol,
            "{preset} leg {i} length"
        );
        assert!(
            (b.rate - a.rate).abs() <= al.rate_m_s + tol,
            "{preset} leg {i} rate"
        );
        assert!(
            (b.acceleration - a.acceleration).abs() <= al.acceleration_m_s2 + tol,
            "{preset} leg {i} acceleration: {} > {}",
            (b.acceleration - a.acceleration).abs(),
            al.acceleration_m_s2
        );
        assert!((acos(b.cos_base) - acos(a.cos_base)).abs() <= al.base_turn.angle_rad() + tol);
        assert!(
            (acos(b.cos_platform) - acos(a.cos_platform)).abs()
                <= al.platform_turn.angle_rad() + tol
        );
    }
}

/// The preset's neutral pose moved by `q`.
fn around_neutral(preset: &str, q: [f64; 6]) -> [f64; 6] {
    let neutral = presets::get(preset).unwrap().neutral;
    std::array::from_fn(|k| neutral[k] + q[k])
}

fn coords(scale: [f64; 6]) -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(-1.0..1.0f64).prop_map(move |u| std::array::from_fn(|k| u[k] * scale[k]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn the_allowance_bounds_every_state_in_the_tube(
        preset in prop::sample::select(presets::NAMES.to_vec()),
        q in coords([0.05, 0.05, 0.05, 0.05, 0.05, 0.05]),
        qd in coords([0.3, 0.3, 0.3, 0.3, 0.3, 0.3]),
        qdd in coords([3.0, 3.0, 3.0, 2.0, 2.0, 2.0]),
        dq in coords([0.004, 0.004, 0.004, 0.002, 0.002, 0.002]),
        dqd in coords([0.02, 0.02, 0.02, 0.01, 0.01, 0.01]),
        dqdd in coords([0.2, 0.2, 0.2, 0.1, 0.1, 0.1]),
    ) {
        allowance_holds(preset, around_neutral(preset, q), qd, qdd, [dq, dqd, dqdd]);
    }

    /// Fast and smooth: the leg's turning (|v_perp|^2 / l) dominates its acceleration.
    #[test]
    fn the_allowance_bounds_fast_smooth_states_in_the_tube(
        preset in prop::sample::select(presets::NAMES.to_vec()),
        q in coords([0.05, 0.05, 0.05, 0.05, 0.05, 0.05]),
        qd in coords([1.5, 1.5, 0.5, 1.0, 1.0, 1.0]),
        dq in coords([0.004, 0.004, 0.004, 0.002, 0.002, 0.002]),
        dqd in coords([0.1, 0.1, 0.1, 0.05, 0.05, 0.05]),
    ) {
        let q = around_neutral(preset, q);
        allowance_holds(preset, q, qd, [0.0; 6], [dq, dqd, [0.0; 6]]);
    }
}

/// The rows' shift bounds how far the scaled Jacobian of a pose off the commanded one moves
/// (the tube set to just contain that pose), and the condition number there stays within
/// the bound made of it. Every preset, and a spherical pivot.
fn row_shift_holds(model: &crate::model::Platform, q: [f64; 6], dq: [f64; 6]) {
    use crate::ground::conditioning;
    use crate::model::kinematics::{self, KinematicsData};
    let preset = &model.name;
    let rest = [0.0; 6];
    let state = |q: &[f64; 6]| {
        let m = model.motion(q, &rest, &rest);
        let mut d = KinematicsData::new(model);
        kinematics::inverse(model, &m, &mut d);
        kinematics::scaled_rows(model, &m, &mut d);
        (m, d)
    };
    let (m, a) = state(&q);
    let (m2, b) = state(&std::array::from_fn(|k| q[k] + dq[k]));
    let te = TrackingError {
        position_m: Some((m2.position - m.position).norm() * (1.0 + 1e-9)),
        angle_deg: Some(
            angle_between(&m2.rotation, &m.rotation).to_degrees() * (1.0 + 1e-9) + 1e-12,
        ),
        ..Default::default()
    };
    let tube = Tube::new(&te, model).unwrap();
    let shift = tube.row_shift(&model.actuated, |i| a.legs[i].length);
    let moved = (a.rows.iter().zip(&b.rows))
        .map(|(x, y)| (x - y).norm_squared())
        .sum::<f64>()
        .sqrt();
    assert!(
        moved <= shift * (1.0 + 1e-9) + 1e-12,
        "{preset}: {moved} > {shift}"
    );
    let k = model.free_count();
    let (lo, hi) = conditioning::singular_extremes(&a.rows, k);
    let kappa = conditioning::condition_number(&b.rows, k);
    let bound = conditioning::ratio(lo - shift, hi + shift);
    assert!(kappa <= bound * (1.0 + 1e-9), "{preset}: {kappa} > {bound}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn the_row_shift_bounds_every_jacobian_in_the_tube(
        preset in prop::sample::select(presets::NAMES.to_vec()),
        q in coords([0.05, 0.05, 0.05, 0.05, 0.05, 0.05]),
        dq in coords([0.02, 0.02, 0.02, 0.02, 0.02, 0.02]),
    ) {
        row_shift_holds(presets::get(preset).unwrap(), around_neutral(preset, q), dq);
    }

    #[test]
    fn the_row_shift_bounds_a_spherical_pivots_jacobians(
        q in coords([0.0, 0.0, 0.0, 0.1, 0.1, 0.1]),
        dq in coords([0.0, 0.0, 0.0, 0.03, 0.03, 0.03]),
    ) {
        row_shift_holds(&crate::test_support::spherical_pivot(), q, dq);
    }
}

#[test]
fn a_tube_of_no_width_shifts_no_row() {
    let model = presets::get("hexapod-6x3").unwrap();
    let tube = Tube::new(&TrackingError::default(), model).unwrap();
    assert_eq!(tube.row_shift(&model.actuated, |_| 2.0), 0.0);
    let wide = TrackingError {
        position_m: Some(3.0),
        ..Default::default()
    };
    let tube = Tube::new(&wide, model).unwrap();
    assert_eq!(tube.row_shift(&model.actuated, |_| 2.0), f64::INFINITY);
}

/// A pivot's rows are bounded in the tube as a free platform's are: a tube of no width
/// shifts none, and one that reaches a base joint bounds nothing.
#[test]
fn a_pivots_rows_shift_by_the_tube() {
    let model = presets::get("two-dof-universal").unwrap();
    assert!(model.mobility.pivot().is_some());
    let none = Tube::new(&TrackingError::default(), model).unwrap();
    assert_eq!(none.row_shift(&model.actuated, |_| 1.0), 0.0);
    let te = |angle_deg: f64| TrackingError {
        angle_deg: Some(angle_deg),
        ..Default::default()
    };
    let small = Tube::new(&te(0.05), model)
        .unwrap()
        .row_shift(&model.actuated, |_| 0.25);
    assert!(small > 0.0 && small.is_finite(), "{small}");
    let wide = Tube::new(&te(80.0), model).unwrap();
    assert!(wide.row_shift(&model.actuated, |_| 0.05).is_infinite());
}

/// The screen's bound is above `Tube::at` in every term it bounds, for a leg as long as its
/// floor: rate and acceleration allowances at least as large, and no widened joint-angle
/// cosine below a floor that `cos_stays_above` lets pass. States from every preset, slow
/// and fast, in tubes from none to wide.
fn screen_holds(preset: &str, q: [f64; 6], qd: [f64; 6], qdd: [f64; 6], te: TrackingError) {
    let model = presets::get(preset).unwrap();
    let tube = Tube::new(&te, model).unwrap();
    let Some(screen) = screen::Screen::new(&tube, model) else {
        return;
    };
    let m = model.motion(&q, &qd, &qdd);
    let b = screen.at(&m);
    for (i, leg) in model.legs.iter().enumerate() {
        let s = leg_state(leg, &m);
        if s.length < tube.floors_m[i] {
            continue;
        }
        let a = tube.at(i, &s);
        assert!(b.rate_m_s >= a.rate_m_s, "{preset} leg {i} rate");
        assert!(
            b.acceleration_m_s2 >= a.acceleration_m_s2,
            "{preset} leg {i}: {} < {}",
            b.acceleration_m_s2,
            a.acceleration_m_s2
        );
        let widened = widened_cosines(&s, &a);
        for (k, cos) in [s.cos_base, s.cos_platform].into_iter().enumerate() {
            let just_above = widened[k] + 4.0 * f64::EPSILON;
            assert!(
                !screen::cos_stays_above(cos, b.turn_sin2[k], b.keep[k], just_above),
                "{preset} leg {i} joint {k}: {cos} widened to {}",
                widened[k]
            );
        }
    }
}

fn tracking_errors() -> impl Strategy<Value = TrackingError> {
    (0.0..0.2f64, 0.0..10.0f64, 0.0..0.5f64, 0.0..5.0f64).prop_map(|(p, a, v, acc)| TrackingError {
        position_m: Some(p),
        angle_deg: Some(a),
        velocity_m_s: Some(v),
        acceleration_m_s2: Some(acc),
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn the_screens_bound_is_above_the_allowance(
        preset in prop::sample::select(presets::NAMES.to_vec()),
        q in coords([0.1, 0.1, 0.1, 0.2, 0.2, 0.2]),
        qd in coords([1.5, 1.5, 1.0, 1.0, 1.0, 1.0]),
        qdd in coords([5.0, 5.0, 5.0, 3.0, 3.0, 3.0]),
        te in tracking_errors(),
    ) {
        screen_holds(preset, around_neutral(preset, q), qd, qdd, te);
    }

    /// At the floors' lengths and longer, the rows' shift is at most the floors' shift.
    #[test]
    fn the_floors_shift_bounds_the_rows_shift(
        preset in prop::sample::select(presets::NAMES.to_vec()),
        q in coords([0.1, 0.1, 0.1, 0.2, 0.2, 0.2]),
        te in tracking_errors(),
    ) {
        let model = presets::get(preset).unwrap();
        let tube = Tube::new(&te, model).unwrap();
        let m = model.motion(&around_neutral(preset, q), &[0.0; 6], &[0.0; 6]);
        let lengths: Vec<f64> = model.legs.iter().map(|l| leg_state(l, &m).length).collect();
        let shift = tube.row_shift(&model.actuated, |i| lengths[i]);
        match tube.floor_shift(&model.actuated, |i| lengths[i]) {
            Some(d) => prop_assert!(d >= shift, "{d} < {shift}"),
            None => prop_assert!(model.actuated.iter().any(|&i| lengths[i] < tube.floors_m[i])),
        }
    }
}

/// The screen settles a leg well within every limit once the least margins noted are
/// smaller than its own, and never before anything is noted, nor a leg whose bound reaches
/// a limit.
#[test]
fn the_screen_settles_legs_only_behind_the_least_margins() {
    let _switch = SWITCH.lock().unwrap_or_else(|e| e.into_inner());
    let model = presets::get("hexapod-6x3").unwrap();
    let te = TrackingError {
        position_m: Some(0.003),
        angle_deg: Some(0.05),
        ..Default::default()
    };
    let mut tc = TubeCheck::new(&te, model).unwrap();
    let rest = [0.0; 6];
    let m = model.motion(&model.neutral, &rest, &rest);
    let (leg, s) = (&model.legs[0], leg_state(&model.legs[0], &m));
    let e = crate::model::kinematics::leg_excess(leg, &s);
    tc.set_motion(&m);
    assert!(!tc.settles(0, &s, &e));
    for j in 0..6 {
        tc.note(0, j, f64::NEG_INFINITY, 0.0, 0.0);
    }
    assert!(tc.settles(0, &s, &e));
    let delta = 0.003 + 0.05f64.to_radians() * tc.tube.arms_m()[0];
    let beyond = crate::model::kinematics::LegExcess {
        extended_m: -delta / 2.0,
        ..e
    };
    assert!(!tc.settles(0, &s, &beyond));
}

/// A turn of sine at most s moves a cosine by about s sin(phi): `cos_stays_above` lets a
/// floor a little below that pass, and none above it; nor an angle past 90 deg, nor NaN.
#[test]
fn a_turned_cosine_stays_above_what_its_bound_says() {
    let above = |c: f64, s: f64, floor: f64| screen::cos_stays_above(c, s * s, 1.0 - s * s, floor);
    let (phi, s) = (0.6f64, 0.01f64);
    let turned = (phi + s.asin()).cos();
    assert!(above(phi.cos(), s, turned - 1e-4));
    assert!(!above(phi.cos(), s, turned + 1e-12));
    assert!(above(1.0, 0.0, 1.0 - 1e-9));
    assert!(!above(-0.1, 0.0, -1.0));
    assert!(!above(f64::NAN, s, -2.0));
    assert!(above(0.5, s, f64::NEG_INFINITY));
}
