//! Derivatives of real console exports: rounded, sampled, sometimes unevenly. Each case is
//! checked against the exact answer of the same motion given analytically.

use hexguard::analysis::check::Verdict;
use hexguard::description::{
    AnalyticTrajectory, DerivativeMethod, DofMotion, Sinusoid, TrajectoryInput,
};
use hexguard::model::presets;
use hexguard::service::requests::{
    self, CallContext, CheckRequest, FileCheckOptions, PlatformRef, Report,
};
use hexguard::trajectory::{Trajectory, TrajectoryLimits};

const PLATFORM: &str = "hexapod-6x3";

/// x(t) per DOF in SI (m, rad).
type Motion<'a> = dyn Fn(f64) -> [f64; 6] + 'a;

/// A console export: `t` and the six DOF (m, deg) written with `decimals` decimals.
fn export(rate_hz: f64, duration_s: f64, decimals: usize, f: &Motion<'_>) -> String {
    let mut out = String::from("t,surge,sway,heave,roll,pitch,yaw\n");
    let n = (duration_s * rate_hz).round() as usize;
    for i in 0..=n {
        let t = i as f64 / rate_hz;
        let q = f(t);
        out.push_str(&format!("{t:.6}"));
        for (k, x) in q.iter().enumerate() {
            let v = if k >= 3 { x.to_degrees() } else { *x };
            out.push_str(&format!(",{v:.decimals$}"));
        }
        out.push('\n');
    }
    out
}

/// The check of an export of a motion already going at its first row (these tests are
/// about the derivatives, not the start).
fn csv_check(csv: &str, options: &FileCheckOptions) -> Report {
    let options = FileCheckOptions {
        continues_motion: Some(true),
        ..options.clone()
    };
    let req = requests::file_check(
        PlatformRef::Preset(PLATFORM.into()),
        None,
        csv.as_bytes(),
        &options,
        &CallContext::default(),
    )
    .unwrap();
    requests::check(&req, &CallContext::default()).unwrap()
}

/// The same motion as sinusoids, exactly: heave and pitch amplitudes (m, deg) at omega.
fn analytic(heave_m: f64, pitch_deg: f64, omega_rad_s: f64, duration_s: f64) -> Report {
    let sine = |a: f64| DofMotion {
        offset: 0.0,
        sinusoids: vec![Sinusoid {
            amplitude: a,
            frequency_hz: None,
            omega_rad_s: Some(omega_rad_s),
            phase: 0.0,
        }],
    };
    let a = AnalyticTrajectory {
        duration_s,
        sample_rate_hz: 1000.0,
        soft_start: None,
        surge: None,
        sway: None,
        heave: Some(sine(heave_m)),
        roll: None,
        pitch: Some(sine(pitch_deg)),
        yaw: None,
    };
    let req = CheckRequest::new(
        PlatformRef::Preset(PLATFORM.into()),
        TrajectoryInput::from_analytic(a),
    );
    requests::check(&req, &CallContext::default()).unwrap()
}

fn peak_accelerations(r: &Report) -> Vec<f64> {
    r.check
        .legs
        .iter()
        .map(|l| l.acceleration_m_s2.value)
        .collect()
}

fn gentle(t: f64) -> [f64; 6] {
    [
        0.0,
        0.0,
        0.3 * t.sin(),
        0.0,
        1.5f64.to_radians() * t.sin(),
        0.0,
    ]
}

/// (a) The gentle trajectory, rounded to 0.1 mm at 1 kHz: three-point differences
/// fail it with accelerations near 100 m/s^2; the smooth estimate passes it with every leg's
/// peak within 10 % of the exact one.
#[test]
fn a_quantised_gentle_export_passes_with_its_true_accelerations() {
    let csv = export(1000.0, 60.0, 4, &gentle);
    let exact = peak_accelerations(&analytic(0.3, 1.5, 1.0, 60.0));
    let smooth = csv_check(&csv, &FileCheckOptions::default());
    assert_eq!(
        smooth.check.verdict,
        Verdict::Pass,
        "{}",
        smooth.check.summary
    );
    for (leg, (got, want)) in peak_accelerations(&smooth).iter().zip(&exact).enumerate() {
        assert!(
            (got / want - 1.0).abs() < 0.10,
            "leg {}: {got} m/s^2 against {want} exactly",
            leg + 1
        );
    }
    // The report states the resolution it found and the floors before and after.
    let heave = &smooth.check.derivatives.dofs[2];
    assert_eq!(heave.resolution, 1e-4);
    // Bounds: (0.1 mm / 2) 4 / h^2 = 200 m/s^2 for three points; about 0.05 smooth.
    assert!(
        (heave.three_point_acceleration_noise_floor - 200.0).abs() < 1.0,
        "{heave:?}"
    );
    assert!(heave.acceleration_noise_floor < 0.07, "{heave:?}");
    let three = csv_check(
        &csv,
        &FileCheckOptions {
            derivative_method: Some(DerivativeMethod::ThreePoint),
            ..FileCheckOptions::default()
        },
    );
    assert_eq!(three.check.verdict, Verdict::Fail);
    assert!(
        three
            .check
            .warnings
            .iter()
            .any(|w| w.message.contains("are noise"))
    );
}

/// (b) A 5 Hz heave whose exact leg acceleration is 20 % over the limit, rounded the same
/// way: the smooth estimate still fails it, with the peak within 5 %.
#[test]
fn a_real_violation_at_5_hz_is_caught_with_its_size() {
    let model = presets::get(PLATFORM).unwrap();
    let limit = model.legs[0].max_acceleration_m_s2;
    let omega = 2.0 * std::f64::consts::PI * 5.0;
    let unit = peak_accelerations(&analytic(1e-3, 0.0, omega, 4.0));
    let worst = unit.iter().copied().fold(0.0, f64::max);
    let amplitude = 1e-3 * 1.2 * limit / worst;
    let exact = peak_accelerations(&analytic(amplitude, 0.0, omega, 4.0));
    let csv = export(1000.0, 4.0, 4, &|t| {
        [0.0, 0.0, amplitude * (omega * t).sin(), 0.0, 0.0, 0.0]
    });
    let r = csv_check(&csv, &FileCheckOptions::default());
    assert_eq!(r.check.verdict, Verdict::Fail);
    assert!(
        r.check
            .violations
            .iter()
            .any(|v| v.kind.label() == "acceleration")
    );
    for (leg, (got, want)) in peak_accelerations(&r).iter().zip(&exact).enumerate() {
        assert!(
            (got / want - 1.0).abs() < 0.05,
            "leg {}: {got} m/s^2 against {want} exactly",
            leg + 1
        );
    }
}

/// Heave acceleration estimated from `csv`.
fn heave_acceleration(csv: &str) -> (Vec<f64>, Vec<f64>) {
    let req = requests::file_check(
        PlatformRef::Preset(PLATFORM.into()),
        None,
        csv.as_bytes(),
        &FileCheckOptions::default(),
        &CallContext::default(),
    )
    .unwrap();
    let tr = Trajectory::from_input(
        &req.trajectory,
        presets::get(PLATFORM).unwrap(),
        &TrajectoryLimits::default(),
    )
    .unwrap();
    (tr.time_s, tr.qdd.iter().map(|q| q[2]).collect())
}

/// (c) The corner of a soft start: the acceleration steps from 0 to 2 m/s^2 at t = 1 s; the
/// estimate crosses half the step within the narrowest window's half-width of the corner
/// and settles to the step.
#[test]
fn a_step_in_acceleration_is_located_within_the_window() {
    let (t0, a) = (1.0, 2.0);
    let csv = export(1000.0, 2.0, 4, &|t| {
        let s = (t - t0).max(0.0);
        [0.0, 0.0, 0.5 * a * s * s, 0.0, 0.0, 0.0]
    });
    let (t, acc) = heave_acceleration(&csv);
    let crossing = t[acc.iter().position(|&x| x > 0.5 * a).unwrap()];
    let half_window = 0.7046 / 20.0;
    assert!(
        (crossing - t0).abs() <= half_window,
        "crosses at {crossing} s, corner at {t0} s"
    );
    let settled = (0..t.len())
        .filter(|&i| t[i] > t0 + 0.3 && t[i] < 1.8)
        .map(|i| (acc[i] - a).abs())
        .fold(0.0, f64::max);
    assert!(
        settled < 0.05,
        "off the step by {settled} m/s^2 once settled"
    );
}

/// (d) An uneven grid (the console's clock jitters by up to 30 % of a step), rounded to
/// 0.1 mm: the accelerations of a 1 Hz heave stay within 3 % of its peak.
#[test]
fn an_uneven_grid_is_differentiated_on_its_own_times() {
    let w = 2.0 * std::f64::consts::PI;
    let mut csv = String::from("t,heave\n");
    let mut seed = 7u64;
    let mut times = Vec::new();
    for i in 0..4000 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let jitter = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.6e-3;
        let t = i as f64 * 1e-3 + jitter;
        times.push(t);
        csv.push_str(&format!("{t:.7},{:.4}\n", 0.1 * (w * t).sin()));
    }
    let (t, acc) = heave_acceleration(&csv);
    let peak = 0.1 * w * w;
    let worst = (200..t.len() - 200)
        .map(|i| (acc[i] + peak * (w * t[i]).sin()).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.03 * peak, "worst error {worst} m/s^2 of {peak}");
}

/// Rows that carry rates keep them; the accelerations come from the rates.
#[test]
fn given_rates_are_kept() {
    let mut csv = String::from(
        "t,surge,sway,heave,roll,pitch,yaw,v_surge,v_sway,v_heave,v_roll,v_pitch,v_yaw\n",
    );
    for i in 0..=2000 {
        let t = i as f64 * 1e-3;
        csv.push_str(&format!(
            "{t},0,0,{:.4},0,0,0,0,0,{:.4},0,0,0\n",
            0.2 * t.sin(),
            0.2 * t.cos()
        ));
    }
    let r = csv_check(&csv, &FileCheckOptions::default());
    assert_eq!(
        <&str>::from(r.check.derivatives.source),
        "given_rates_differenced_accelerations"
    );
    assert_eq!(r.check.derivatives.dofs[2].resolution, 1e-4);
}

/// Below twice the bandwidth the samples cannot hold the motion, and the report says so.
#[test]
fn a_slow_export_is_warned_about() {
    let csv = export(25.0, 20.0, 4, &gentle);
    let r = csv_check(&csv, &FileCheckOptions::default());
    assert!(
        r.check
            .warnings
            .iter()
            .any(|w| w.kind.label() == "sample_rate_below_bandwidth"),
        "{:?}",
        r.check.warnings
    );
}
