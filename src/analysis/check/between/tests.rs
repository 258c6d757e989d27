use proptest::prelude::*;

use super::bounds::{self, MotionBounds};
use super::*;
use crate::analysis::check::{self, CheckOptions, RunLimits, Verdict};
use crate::description::{
    AnalyticTrajectory, AngleUnit, DofMotion, RampShape, Sinusoid, SoftStart, TrajectoryInput,
};
use crate::ground::conditioning;
use crate::model::presets;
use crate::physics::machine::Machine;
use crate::trajectory::TrajectoryLimits;

fn wave(amplitude: f64, hz: f64, phase: f64) -> DofMotion {
    DofMotion {
        offset: 0.0,
        sinusoids: vec![Sinusoid {
            amplitude,
            frequency_hz: Some(hz),
            omega_rad_s: None,
            phase,
        }],
    }
}

fn analytic(duration_s: f64, rate_hz: f64) -> AnalyticTrajectory {
    AnalyticTrajectory {
        duration_s,
        sample_rate_hz: rate_hz,
        soft_start: None,
        surge: None,
        sway: None,
        heave: None,
        roll: None,
        pitch: None,
        yaw: None,
    }
}

/// The check of a motion already going at its first sample (start steps are not the point).
fn run(preset: &str, input: &TrajectoryInput, options: &CheckOptions) -> check::CheckReport {
    let model = presets::get(preset).unwrap();
    let input = TrajectoryInput {
        continues_motion: true,
        ..input.clone()
    };
    let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
    let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
    check::run(
        &machine,
        &tr,
        options,
        AngleUnit::Deg,
        &RunLimits::default(),
    )
    .unwrap()
}

/// Heave 0.83 m at 0.1 Hz on the 6x3: its crest at t = 2.5 s passes the usable stroke, and
/// 1 Hz samples at whole seconds miss it. Sampling passes it; the search finds the crest
/// between samples, at the time and with the excess that 1 kHz samples show.
#[test]
fn a_violation_only_between_samples_is_found() {
    let mut a = analytic(4.0, 1.0);
    a.heave = Some(wave(0.83, 0.1, 0.0));
    let sparse = |d: f64| {
        let mut a = a.clone();
        a.duration_s = d;
        TrajectoryInput::from_analytic(a)
    };
    let off = CheckOptions {
        between_samples: false,
        ..Default::default()
    };
    // 0 to 4 s at 1 Hz: samples at 2 and 3 s (0.79 m) are within, the crest between.
    let at_samples = run("hexapod-6x3", &sparse(4.0), &off);
    assert_eq!(at_samples.verdict, Verdict::Pass, "{}", at_samples.summary);
    assert_eq!(at_samples.coverage.level, CoverageLevel::Samples);
    let searched = run("hexapod-6x3", &sparse(4.0), &CheckOptions::default());
    assert_eq!(searched.verdict, Verdict::Fail);
    let mut dense = a.clone();
    dense.duration_s = 4.0;
    dense.sample_rate_hz = 1000.0;
    let truth = run("hexapod-6x3", &TrajectoryInput::from_analytic(dense), &off);
    for v in &searched.violations {
        assert!(
            v.between_samples && v.kind == ViolationKind::StrokeMax,
            "{v:?}"
        );
        let same = truth
            .violations
            .iter()
            .find(|w| w.leg == v.leg && w.kind == v.kind)
            .unwrap();
        assert!((v.peak_time_s - 2.5).abs() < 0.01, "{v:?}");
        // Located to the search's tolerance of the dense samples' peak (at 2.5 s exactly).
        assert!(
            (v.excess - same.excess).abs() <= 2e-3 * same.excess,
            "{v:?} {same:?}"
        );
    }
    assert_eq!(searched.violations.len(), 6);
}

/// A well-sampled trajectory far from its limits is certified, and the search changes
/// nothing in the sampled answer.
#[test]
fn a_passing_trajectory_is_certified_and_unchanged() {
    let mut a = analytic(10.0, 100.0);
    a.soft_start = Some(SoftStart {
        duration_s: 2.0,
        shape: RampShape::Quintic,
    });
    a.heave = Some(wave(0.1, 0.5, 0.0));
    a.roll = Some(wave(3.0, 0.3, 20.0));
    a.yaw = Some(wave(5.0, 0.2, 0.0));
    let input = TrajectoryInput::from_analytic(a);
    let on = run("hexapod-6x3", &input, &CheckOptions::default());
    let off = run(
        "hexapod-6x3",
        &input,
        &CheckOptions {
            between_samples: false,
            ..Default::default()
        },
    );
    assert_eq!(on.verdict, Verdict::Pass);
    assert_eq!(
        on.coverage.level,
        CoverageLevel::Certified,
        "{:?}",
        on.coverage
    );
    assert!(
        on.coverage
            .quantities
            .iter()
            .all(|q| q.status == CoverageStatus::Certified)
    );
    assert_eq!(
        (on.legs.clone(), on.singularity.max_condition_number),
        (off.legs, off.singularity.max_condition_number)
    );
    // Required certification: met here, not by the samples alone.
    let require = CheckOptions {
        require: check::Require::Certified,
        ..Default::default()
    };
    assert_eq!(run("hexapod-6x3", &input, &require).verdict, Verdict::Pass);
    let both = CheckOptions {
        between_samples: false,
        ..require
    };
    let r = run("hexapod-6x3", &input, &both);
    assert_eq!(r.verdict, Verdict::Fail);
    assert!(
        r.summary.contains("certification required"),
        "{}",
        r.summary
    );
}

/// A linear soft start is not smooth: the answer says so and stays at samples.
#[test]
fn a_linear_ramp_is_checked_at_samples_only() {
    let mut a = analytic(4.0, 100.0);
    a.soft_start = Some(SoftStart {
        duration_s: 1.0,
        shape: RampShape::Linear,
    });
    a.heave = Some(wave(0.05, 0.5, 0.0));
    let r = run(
        "hexapod-6x3",
        &TrajectoryInput::from_analytic(a),
        &CheckOptions::default(),
    );
    assert_eq!(r.coverage.level, CoverageLevel::Samples);
    assert!(
        r.coverage
            .reason
            .as_deref()
            .unwrap()
            .contains("linear soft start")
    );
}

/// A tube of 3 mm, 0.05 deg, 0.01 m/s and 0.1 m/s^2 on `model`.
fn test_tube(model: &crate::model::Platform) -> Tube {
    let te = crate::analysis::check::tube::TrackingError {
        position_m: Some(0.003),
        angle_deg: Some(0.05),
        velocity_m_s: Some(0.01),
        acceleration_m_s2: Some(0.1),
    };
    Tube::new(&te, model).unwrap()
}

/// Every enclosure over a step contains a dense sampling of the interpolant's leg lengths,
/// rates, accelerations, joint-angle cosines and condition number.
fn enclosures_hold(
    preset: &str,
    tr: &Trajectory,
    k: usize,
    parts: usize,
) -> std::result::Result<(), TestCaseError> {
    let model = presets::get(preset).unwrap();
    let ip = tr.interpolant().unwrap();
    let pivot = model.mobility.pivot();
    let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
    // The widened enclosure holds every widened excess.
    let tube = test_tube(model);
    for mb in [ip.bounds(k, ta, tb), ip.coarse_bounds(k, ta, tb)] {
        for t in [None, Some(&tube)] {
            let mb = MotionBounds::new(&mb, pivot.is_some());
            enclosures_hold_with(model, tr, k, parts, mb, t)?;
        }
    }
    Ok(())
}

fn enclosures_hold_with(
    model: &crate::model::Platform,
    tr: &Trajectory,
    k: usize,
    parts: usize,
    mb: MotionBounds,
    tube: Option<&Tube>,
) -> std::result::Result<(), TestCaseError> {
    let preset = &model.name;
    let ip = tr.interpolant().unwrap();
    let pivot = model.mobility.pivot();
    let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
    let at = |t: f64| {
        let [q, qd, qdd] = ip.state(k, t);
        let m = model.motion(&q, &qd, &qdd);
        let mut d = crate::model::kinematics::KinematicsData::new(model);
        kinematics::inverse(model, &m, &mut d);
        d
    };
    let (a, b) = (at(ta), at(tb));
    for (i, leg) in model.legs.iter().enumerate() {
        let arm = pivot.map_or(leg.platform.norm(), |(_, c)| (leg.platform - c).norm());
        let Some(e) = enclose(tube, i, &a.legs[i], &b.legs[i], &mb.point(arm), tb - ta) else {
            continue;
        };
        for j in 0..=parts {
            let s = at(ta + (tb - ta) * j as f64 / parts as f64).legs[i];
            for &kind in &LEG_KINDS {
                if monitored(leg, kind) {
                    let (_, mut excess) = reading(tube, i, kind, leg, &s);
                    let mut bound = bounds::excess_bound(kind, leg, &e);
                    if matches!(
                        kind,
                        ViolationKind::BaseJointAngle | ViolationKind::PlatformJointAngle
                    ) {
                        // An angle within its limit has no excess measured (-1), only "within".
                        (excess, bound) = (excess.max(0.0), bound.max(0.0));
                    }
                    prop_assert!(
                        excess <= bound + 1e-12,
                        "{preset} leg {i} {kind:?}: {excess} > {bound}"
                    );
                }
            }
            prop_assert!(e.contains(&s), "{preset} leg {i}: {s:?} outside {e:?}");
        }
    }
    Ok(())
}

fn sines(amplitudes: [f64; 6], hz: [f64; 6], phase: f64, rate_hz: f64) -> TrajectoryInput {
    let mut a = analytic(2.0, rate_hz);
    let deg = |x: f64| x.to_degrees();
    a.surge = Some(wave(amplitudes[0], hz[0], phase));
    a.sway = Some(wave(amplitudes[1], hz[1], 2.0 * phase));
    a.heave = Some(wave(amplitudes[2], hz[2], 0.5 * phase));
    a.roll = Some(wave(deg(amplitudes[3]), hz[3], phase));
    a.pitch = Some(wave(deg(amplitudes[4]), hz[4], 3.0 * phase));
    a.yaw = Some(wave(deg(amplitudes[5]), hz[5], phase));
    TrajectoryInput::from_analytic(a)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// On every preset with six free DOF, for analytic motion and for the quintic Hermite
    /// interpolant of its samples.
    #[test]
    fn enclosures_contain_the_motion(
        amp in prop::array::uniform6(0.0f64..0.04),
        hz in prop::array::uniform6(0.05f64..3.0),
        phase in 0.0f64..360.0,
        rate in 2.0f64..50.0,
        step in 0usize..3,
    ) {
        for model in presets::all() {
            if model.mobility.pivot().is_some() {
                continue;
            }
            let input = sines(amp, hz, phase, rate);
            let Ok(tr) = Trajectory::from_input(&input, model, &TrajectoryLimits::default()) else {
                continue;
            };
            enclosures_hold(&model.name, &tr, step, 64)?;
            let mut rows = tr.clone();
            rows.analytic = None;
            enclosures_hold(&model.name, &rows, step, 64)?;
            // Estimated derivatives: the rate Hermite.
            rows.derivatives = Some(crate::trajectory::DerivativeSource::Differenced);
            prop_assert_eq!(rows.interpolant().unwrap().kind(), crate::trajectory::interpolant::InterpolantKind::RateHermite);
            enclosures_hold(&model.name, &rows, step, 64)?;
        }
    }
}

/// A fast motion sampled at 5 Hz for `duration_s`, in the DOF `model` leaves free: all six
/// on a free platform, roll and pitch on a universal joint, the three angles on a spherical
/// one.
fn fast_motion(model: &crate::model::Platform, duration_s: f64) -> Trajectory {
    let mut amp = [0.05, 0.04, 0.08, 0.1, 0.08, 0.2];
    if model.mobility.pivot().is_some() {
        amp[..3].fill(0.0);
        if model.free_count() < 3 {
            amp[5] = 0.0;
        }
    }
    let mut input = sines(amp, [0.7, 0.9, 0.5, 1.1, 0.8, 0.6], 30.0, 5.0);
    if let Some(a) = input.analytic.as_mut() {
        a.duration_s = duration_s;
    }
    Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap()
}

/// The 6x3, the two-DOF universal joint and a spherical pivot: the three row forms.
fn row_forms() -> [crate::model::Platform; 3] {
    [
        presets::platform("hexapod-6x3").unwrap(),
        presets::platform("two-dof-universal").unwrap(),
        crate::test_support::spherical_pivot(),
    ]
}

/// The kinematics with the scaled Jacobian's rows at time `t` of step `k`.
fn rows_at(model: &crate::model::Platform, ip: &Interpolant, k: usize, t: f64) -> KinematicsData {
    let [q, qd, qdd] = ip.state(k, t);
    let m = model.motion(&q, &qd, &qdd);
    let mut d = KinematicsData::new(model);
    kinematics::inverse(model, &m, &mut d);
    kinematics::scaled_rows(model, &m, &mut d);
    d
}

/// The condition-number bound over a step contains the exact value inside it, for each
/// form of the rows.
#[test]
fn the_condition_bound_contains_the_exact_value() {
    for model in &row_forms() {
        let tr = fast_motion(model, 2.0);
        let ip = tr.interpolant().unwrap();
        let pinned = model.mobility.pivot().is_some();
        let arms = tube::arms(model);
        for k in 0..tr.len() - 1 {
            let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
            let mb = MotionBounds::new(&ip.bounds(k, ta, tb), pinned);
            let (a, b) = (rows_at(model, &ip, k, ta), rows_at(model, &ip, k, tb));
            let bound = singularity::step_bound(model, &mb, &arms, &a, &b, tb - ta);
            for j in 0..=32 {
                let s = rows_at(model, &ip, k, ta + (tb - ta) * j as f64 / 32.0);
                let kappa = conditioning::condition_number(&s.rows, model.free_count());
                assert!(kappa <= bound, "{} step {k}: {kappa} > {bound}", model.name);
            }
        }
    }
}

/// The rows move no faster than `jacobian_rate` says: |J(t) - J(ta)|_F <= rate (t - ta) at
/// 32 points of every step, for each form of the rows (the sharper test of the rate: the
/// condition number's bound above has Weyl's slack on top).
#[test]
fn the_rows_move_within_their_rate() {
    for model in &row_forms() {
        let tr = fast_motion(model, 4.0);
        let ip = tr.interpolant().unwrap();
        let pinned = model.mobility.pivot().is_some();
        let arms = tube::arms(model);
        let mut tightest = f64::INFINITY;
        for k in 0..tr.len() - 1 {
            let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
            let mb = MotionBounds::new(&ip.bounds(k, ta, tb), pinned);
            let (a, b) = (rows_at(model, &ip, k, ta), rows_at(model, &ip, k, tb));
            let (rate, _) = singularity::jacobian_rate(model, &mb, &arms, (&a, &b, tb - ta), None);
            for j in 1..=32 {
                let t = ta + (tb - ta) * j as f64 / 32.0;
                let s = rows_at(model, &ip, k, t);
                let moved = (a.rows.iter().zip(&s.rows))
                    .map(|(x, y)| (x - y).norm_squared())
                    .sum::<f64>()
                    .sqrt();
                assert!(
                    moved <= rate * (t - ta),
                    "{} step {k}: {moved} > rate",
                    model.name
                );
                tightest = tightest.min(rate * (t - ta) / moved);
            }
        }
        // A bound, not infinity: at best 3.3x the move on the 6x3, 7.8x on the spherical
        // pivot, 20.6x on the universal joint (its legs lie nearly along r: r x u is small,
        // its bound |r| is not).
        assert!(
            tightest < 30.0,
            "{}: the rate is {tightest}x the rows' move at best",
            model.name
        );
    }
}

/// The condition-number bound over a block of steps is at least each step's own (from the
/// step's coarse bounds and exact singular values at its ends) and the exact value at 17
/// points of every step, on a fast motion sampled at 5 Hz (blocks of 32 steps), for each
/// form of the rows.
#[test]
fn the_condition_bound_over_a_block_holds_its_steps() {
    for model in &row_forms() {
        let tr = fast_motion(model, 20.0);
        let ip = tr.interpolant().unwrap();
        let pinned = model.mobility.pivot().is_some();
        let arms = tube::arms(model);
        let mut search = singularity::SingularitySearch::new(model);
        search.begin(1000);
        for k0 in [0, 32, 64] {
            let states: Vec<_> = (k0..=k0 + 32)
                .map(|k| rows_at(model, &ip, k.min(k0 + 31), tr.time_s[k]))
                .collect();
            let h = (k0..k0 + 32)
                .map(|k| tr.time_s[k + 1] - tr.time_s[k])
                .fold(0.0, f64::max);
            let mb = MotionBounds::new(&ip.block_bounds(k0, k0 + 32), pinned);
            let block = search.block(model, k0, &states, (h, &mb), &arms, None, true);
            for k in k0..k0 + 32 {
                let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
                let own = MotionBounds::new(&ip.coarse_bounds(k, ta, tb), pinned);
                let (a, b) = (&states[k - k0], &states[k + 1 - k0]);
                let step = singularity::step_bound(model, &own, &arms, a, b, tb - ta);
                assert!(step <= block, "{} step {k}: {step} > {block}", model.name);
                for j in 0..=16 {
                    let s = rows_at(model, &ip, k, ta + (tb - ta) * j as f64 / 16.0);
                    let kappa = conditioning::condition_number(&s.rows, model.free_count());
                    assert!(kappa <= block, "{} step {k}: {kappa} > {block}", model.name);
                }
            }
        }
    }
}

/// The enclosure over a block of steps contains each step's own enclosure (from the step's
/// coarse bounds, with and without a tube) and a dense sampling of the motion.
fn block_holds(model: &crate::model::Platform, tr: &Trajectory, k0: usize, k1: usize) {
    let ip = tr.interpolant().unwrap();
    let pinned = model.mobility.pivot().is_some();
    let state = |q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6]| {
        let mut d = KinematicsData::new(model);
        kinematics::inverse(model, &model.motion(q, qd, qdd), &mut d);
        d
    };
    let states: Vec<_> = (k0..=k1)
        .map(|k| state(&tr.q[k], &tr.qd[k], &tr.qdd[k]))
        .collect();
    let h = (k0..k1)
        .map(|k| tr.time_s[k + 1] - tr.time_s[k])
        .fold(0.0, f64::max);
    let mb = MotionBounds::new(&ip.block_bounds(k0, k1), pinned);
    let tube = test_tube(model);
    let arms = tube::arms(model);
    for i in 0..model.legs.len() {
        let p = mb.point(arms[i]);
        let range = bounds::SampleRange::of(&states, i);
        let Some(plain) = bounds::enclose_block(&range, &p, h) else {
            continue;
        };
        for t in [None, Some(&tube)] {
            let block = t.map_or(plain, |t| plain.widened(t, i, &p));
            for k in k0..k1 {
                let (ta, tb) = (tr.time_s[k], tr.time_s[k + 1]);
                let own = MotionBounds::new(&ip.coarse_bounds(k, ta, tb), pinned);
                let (sa, sb) = (&states[k - k0].legs[i], &states[k + 1 - k0].legs[i]);
                let step = enclose(t, i, sa, sb, &own.point(arms[i]), tb - ta).unwrap();
                assert!(
                    block.holds(&step),
                    "leg {i} step {k}: {step:?} outside {block:?}"
                );
                for j in 0..=8 {
                    let [q, qd, qdd] = ip.state(k, ta + (tb - ta) * j as f64 / 8.0);
                    let s = state(&q, &qd, &qdd).legs[i];
                    assert!(
                        block.contains(&s),
                        "leg {i} step {k}: {s:?} outside {block:?}"
                    );
                }
            }
        }
    }
}

/// On every preset with six free DOF, over analytic motion, its quintic Hermite and its
/// rate Hermite (estimated derivatives).
#[test]
fn a_blocks_enclosure_holds_its_steps() {
    let input = sines(
        [0.03, 0.02, 0.04, 0.02, 0.03, 0.02],
        [0.7, 1.1, 2.3, 0.9, 1.7, 0.4],
        30.0,
        50.0,
    );
    for model in presets::all() {
        if model.mobility.pivot().is_some() {
            continue;
        }
        let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
        block_holds(model, &tr, 5, 37);
        let mut rows = tr.clone();
        rows.analytic = None;
        block_holds(model, &rows, 5, 37);
        rows.derivatives = Some(crate::trajectory::DerivativeSource::Differenced);
        block_holds(model, &rows, 5, 37);
    }
}

/// A console export of heave crests `amplitude_m` at 0.3 Hz with roll, 100 Hz rows for
/// 12 s, noise of 20 um, quantised to 0.1 mm and 0.001 deg.
fn export(amplitude_m: f64, method: crate::description::DerivativeMethod) -> TrajectoryInput {
    let mut noise = crate::test_support::noise(11, 2e-5);
    let q = |v: f64, step: f64| (v / step).round() * step;
    let data: Vec<f64> = (0..1201)
        .flat_map(|i| {
            let t = i as f64 * 0.01;
            let w = std::f64::consts::TAU * 0.3;
            let heave = amplitude_m * (w * t).sin() + noise();
            let roll = 2.0 * (0.5 * w * t).sin();
            [t, 0.0, 0.0, q(heave, 1e-4), q(roll, 1e-3), 0.0, 0.0]
        })
        .collect();
    let mut input = TrajectoryInput::from_rows(crate::description::FlatRows { width: 7, data });
    input.derivatives.method = method;
    input
}

/// The block tier only saves work: with it and without, the check's report is the same to
/// the bit, on console exports passing and failing (smooth and three-point derivatives),
/// on analytic motion and on its quintic Hermite, with and without a tube (one so wide that
/// the condition number reaches its limit), limits violated between samples; and the tier
/// decided some leg blocks and left others.
#[test]
fn the_block_tier_changes_no_report() {
    use crate::description::DerivativeMethod;
    let model = presets::get("hexapod-6x3").unwrap();
    let mut cases = Vec::new();
    for (amp, method) in [
        (0.3, DerivativeMethod::Smooth),
        (0.83, DerivativeMethod::Smooth),
        (0.83, DerivativeMethod::ThreePoint),
    ] {
        let input = TrajectoryInput {
            continues_motion: true,
            ..export(amp, method)
        };
        cases.push(Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap());
    }
    let mut sparse = analytic(20.0, 1.0);
    sparse.heave = Some(wave(0.83, 0.1, 0.0));
    let input = TrajectoryInput {
        continues_motion: true,
        ..TrajectoryInput::from_analytic(sparse)
    };
    let tr = Trajectory::from_input(&input, model, &TrajectoryLimits::default()).unwrap();
    let mut quintic = tr.clone();
    quintic.analytic = None;
    cases.extend([tr, quintic]);
    let machine = Machine::kinematic(std::borrow::Cow::Borrowed(model));
    let tubed = CheckOptions {
        tracking_error: Some(crate::analysis::check::tube::TrackingError {
            position_m: Some(0.003),
            angle_deg: Some(0.05),
            ..Default::default()
        }),
        ..CheckOptions::default()
    };
    // A tube so wide that the condition number's bound reaches its limit in places.
    let wide = CheckOptions {
        tracking_error: Some(crate::analysis::check::tube::TrackingError {
            position_m: Some(1.0),
            ..Default::default()
        }),
        ..CheckOptions::default()
    };
    let (mut between, mut left, mut taken, mut singular_cases) = (0, 0, 0, 0);
    for (n, tr) in cases.iter().enumerate() {
        for options in [&CheckOptions::default(), &tubed, &wide] {
            let report = |on: bool| {
                tier::set(on);
                let r = check::run(&machine, tr, options, AngleUnit::Deg, &RunLimits::default());
                (r.unwrap(), tier::set(true))
            };
            let ((with, decided), (without, none)) = (report(true), report(false));
            assert_eq!(format!("{with:?}"), format!("{without:?}"), "case {n}");
            assert_eq!(none, 0);
            let blocks = (tr.len() - 1).div_ceil(BLOCK_STEPS) * model.legs.len();
            assert!(decided <= blocks, "case {n}: {decided} of {blocks}");
            (left, taken) = (left + blocks - decided, taken + decided);
            between += with.violations.iter().filter(|v| v.between_samples).count();
            let singular = with
                .violations
                .iter()
                .any(|v| v.kind == ViolationKind::Singularity);
            singular_cases += singular as usize;
        }
    }
    assert!(
        left > 0 && taken > 0 && between > 0 && singular_cases > 0,
        "{left} {taken} {between} {singular_cases}"
    );
}
