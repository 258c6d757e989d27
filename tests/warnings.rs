//! Warnings that mean something: a corpus of well-made console exports (eased starts,
//! gentle motion, several consoles' dialects) gets no warning at all, and each badly made
//! export gets exactly the warnings it deserves. The exports are written the way consoles
//! write them: rounded to their decimals, in their separators, units and headers.

use hexguard::analysis::check::ViolationKind;
use hexguard::description::DerivativeMethod;
use hexguard::service::requests::{
    self, CallContext, FileCheckOptions, PayloadRef, PlatformRef, Report,
};
use std::f64::consts::PI;

/// x(t) per DOF in SI (m, rad), z-up.
type Motion = fn(f64) -> [f64; 6];

/// How a console writes its columns: header names, each DOF's factor from SI and decimals,
/// the separator and the decimal mark.
struct Dialect {
    header: [&'static str; 7],
    factor: [f64; 6],
    decimals: [usize; 6],
    separator: char,
    decimal_comma: bool,
}

const DEG: f64 = 180.0 / PI;

/// `time_s;surge_m;...` with decimal commas, 0.1 mm and 0.001 deg (a European console).
const SEMICOLON: Dialect = Dialect {
    header: [
        "time_s",
        "surge_m",
        "sway_m",
        "heave_m",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
    ],
    factor: [1.0, 1.0, 1.0, DEG, DEG, DEG],
    decimals: [4, 4, 4, 3, 3, 3],
    separator: ';',
    decimal_comma: true,
};

/// `Time [s],Surge (m),...` with six decimals (a spreadsheet export).
const SPREADSHEET: Dialect = Dialect {
    header: [
        "Time [s]",
        "Surge (m)",
        "Sway (m)",
        "Heave (m)",
        "Roll (deg)",
        "Pitch (deg)",
        "Yaw (deg)",
    ],
    factor: [1.0, 1.0, 1.0, DEG, DEG, DEG],
    decimals: [6, 6, 6, 4, 4, 4],
    separator: ',',
    decimal_comma: false,
};

/// Tab-separated millimetres to 0.01 mm and radians (a motion-control log).
const TABS_MM_RAD: Dialect = Dialect {
    header: [
        "t",
        "x_mm",
        "y_mm",
        "z_mm",
        "roll_rad",
        "pitch_rad",
        "yaw_rad",
    ],
    factor: [1e3, 1e3, 1e3, 1.0, 1.0, 1.0],
    decimals: [2, 2, 2, 6, 6, 6],
    separator: '\t',
    decimal_comma: false,
};

fn write(d: &Dialect, rate_hz: f64, duration_s: f64, motion: Motion) -> String {
    let sep = d.separator.to_string();
    let mut out = d.header.join(&sep);
    out.push('\n');
    let n = (duration_s * rate_hz).round() as usize;
    for i in 0..=n {
        let t = i as f64 / rate_hz;
        let q = motion(t);
        let mut cells = vec![format!("{t:.4}")];
        for ((x, f), n) in q.iter().zip(d.factor).zip(d.decimals) {
            cells.push(format!("{:.*}", n, x * f));
        }
        let mut line = cells.join(&sep);
        if d.decimal_comma {
            line = line.replace('.', ",");
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// A quintic ease from 0 to 1 over `t_s`: no velocity or acceleration step at either end.
fn ease(t: f64, t_s: f64) -> f64 {
    let u = (t / t_s).clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// Heave and pitch at 0.3 Hz, eased in over 2 s from rest.
fn eased_heave_pitch(t: f64) -> [f64; 6] {
    let e = ease(t, 2.0);
    let w = 2.0 * PI * 0.3 * t;
    [0.0, 0.0, e * 0.08 * w.sin(), 0.0, e * 0.05 * w.sin(), 0.0]
}

/// A gentle sway and yaw at 0.05 Hz that start from rest (a cosine, zero velocity at t = 0).
fn gentle_sway(t: f64) -> [f64; 6] {
    let c = 1.0 - (2.0 * PI * 0.05 * t).cos();
    [0.0, 0.03 * c, 0.0, 0.0, 0.0, 0.02 * c]
}

/// All six DOF, eased in over 3 s, at mixed frequencies (a cueing profile).
fn six_dof_cueing(t: f64) -> [f64; 6] {
    let e = ease(t, 3.0);
    let s = |a: f64, f: f64| e * a * (2.0 * PI * f * t).sin();
    [
        s(0.05, 0.2),
        s(0.04, 0.25),
        s(0.06, 0.4),
        s(0.04, 0.3),
        s(0.05, 0.35),
        s(0.03, 0.15),
    ]
}

fn check(csv: &str, options: &FileCheckOptions, payload: Option<&str>) -> Report {
    let ctx = CallContext::default();
    let req = requests::file_check(
        PlatformRef::Preset("flight-simulator".into()),
        payload.map(|p| PayloadRef::Preset(p.into())),
        csv.as_bytes(),
        options,
        &ctx,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    requests::check(&req, &ctx).unwrap_or_else(|e| panic!("{e}"))
}

fn kinds(r: &Report) -> Vec<&'static str> {
    r.check.warnings.iter().map(|w| w.kind.label()).collect()
}

fn aerospace() -> FileCheckOptions {
    FileCheckOptions {
        axes: Some(hexguard::description::Axes::Aerospace),
        ..FileCheckOptions::default()
    }
}

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap()
}

/// Well-made exports in four dialects, the README's console examples among them: not one
/// warning, whatever the verdict.
#[test]
fn well_made_exports_get_no_warning() {
    let none = FileCheckOptions::default();
    let corpus = [
        (
            "eased, ; and decimal commas, 100 Hz",
            write(&SEMICOLON, 100.0, 30.0, eased_heave_pitch),
            none.clone(),
            None,
        ),
        (
            "gentle sway, spreadsheet headers, 50 Hz",
            write(&SPREADSHEET, 50.0, 60.0, gentle_sway),
            none.clone(),
            None,
        ),
        (
            "six DOF, tabs, mm and rad, 200 Hz",
            write(&TABS_MM_RAD, 200.0, 20.0, six_dof_cueing),
            none.clone(),
            None,
        ),
        (
            "six DOF with the cabin",
            write(&SEMICOLON, 100.0, 20.0, six_dof_cueing),
            none.clone(),
            Some("flight-simulator-cabin"),
        ),
        (
            "takeoff roll",
            read("examples/console/1-takeoff-roll.csv"),
            aerospace(),
            None,
        ),
        (
            "turbulence",
            read("examples/console/2-turbulence.csv"),
            aerospace(),
            None,
        ),
        (
            "hard landing (a FAIL)",
            read("examples/console/3-hard-landing.csv"),
            aerospace(),
            None,
        ),
    ];
    for (name, csv, options, payload) in corpus {
        let r = check(&csv, &options, payload);
        assert!(
            r.check.warnings.is_empty(),
            "{name}: {:?}",
            r.check.warnings
        );
        assert!(
            r.check
                .violations
                .iter()
                .all(|v| v.kind != ViolationKind::StartStep),
            "{name}: starts from rest"
        );
    }
}

/// The turbulence export's derivatives section says why the smooth method was needed:
/// three-point differences would be noise there. A warning says so only when the request
/// asked for three-point differences.
#[test]
fn a_method_not_used_is_a_field_not_a_warning() {
    let csv = read("examples/console/2-turbulence.csv");
    let smooth = check(&csv, &aerospace(), None);
    assert_eq!(
        smooth.check.derivatives.three_point_noise_dominated.len(),
        6,
        "{:?}",
        smooth.check.derivatives
    );
    let few = write(&SPREADSHEET, 50.0, 0.1, gentle_sway);
    let asked = FileCheckOptions {
        derivative_method: Some(DerivativeMethod::ThreePoint),
        ..FileCheckOptions::default()
    };
    let r = check(&few, &asked, None);
    assert_eq!(kinds(&r), ["three_point_noise_dominated"]);
    assert!(r.check.derivatives.three_point_noise_dominated.is_empty());
    let fallen_back = check(&few, &FileCheckOptions::default(), None);
    assert_eq!(kinds(&fallen_back), ["too_few_samples_to_smooth"]);
    assert!(
        !fallen_back
            .check
            .derivatives
            .three_point_noise_dominated
            .is_empty()
    );
}

/// Each badly made export gets exactly the warnings it deserves.
#[test]
fn badly_made_exports_get_their_warnings() {
    let none = FileCheckOptions::default();
    let good = write(&SPREADSHEET, 50.0, 20.0, gentle_sway);
    let lines: Vec<&str> = good.lines().collect();
    // Radians written under degree headers: the angles barely move.
    let radians = write(
        &Dialect {
            factor: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            ..SEMICOLON
        },
        100.0,
        20.0,
        six_dof_cueing,
    );
    // A frame counter nobody mapped.
    let framed: String = lines
        .iter()
        .enumerate()
        .map(|(i, l)| match i {
            0 => format!("{l},Frame\n"),
            _ => format!("{l},{i}\n"),
        })
        .collect();
    // Heave alone.
    let heave_only: String = write(&SEMICOLON, 100.0, 20.0, eased_heave_pitch)
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(';').collect();
            format!("{};{}\n", cells[0], cells[3])
        })
        .collect();
    // A frame written twice, dropped on request.
    let mut doubled = lines.clone();
    doubled.insert(200, lines[199]);
    let doubled = doubled.join("\n") + "\n";
    let drop = FileCheckOptions {
        duplicate_times: Some(hexguard::trajectory::csv::DuplicateTimes::Drop),
        ..none.clone()
    };
    let cases = [
        (
            "radians under degree headers",
            radians,
            none.clone(),
            vec!["angles_probably_radians"],
        ),
        (
            "a 1 Hz export",
            write(&SPREADSHEET, 1.0, 60.0, gentle_sway),
            none.clone(),
            vec!["sample_rate_below_bandwidth"],
        ),
        (
            "an unmapped column",
            framed,
            none.clone(),
            vec!["columns_ignored"],
        ),
        (
            "heave alone",
            heave_only,
            none.clone(),
            vec!["columns_missing"],
        ),
        (
            "a frame twice, dropped",
            doubled,
            drop,
            vec!["duplicate_times_dropped"],
        ),
        (
            "five rows",
            lines[..6].join("\n"),
            none.clone(),
            vec!["too_few_samples_to_smooth"],
        ),
    ];
    for (name, csv, options, want) in cases {
        let r = check(&csv, &options, None);
        assert_eq!(kinds(&r), want, "{name}: {:?}", r.check.warnings);
    }
    // Millimetres under a header that says metres: the caller said so, the check runs (and
    // fails), with the warning.
    let mm = write(
        &Dialect {
            factor: [1e3, 1e3, 1e3, DEG, DEG, DEG],
            ..SPREADSHEET
        },
        50.0,
        20.0,
        gentle_sway,
    );
    let r = check(&mm, &none, None);
    assert_eq!(kinds(&r), ["translations_probably_millimetres"]);
    // A sine already going at its first row, from rest: no warning, a start_step violation
    // (the verdict says it), unless the export says it continues a motion.
    let going = write(&SPREADSHEET, 50.0, 20.0, |t| {
        [0.0, 0.0, 0.05 * (2.0 * PI * 0.5 * t).sin(), 0.0, 0.0, 0.0]
    });
    let r = check(&going, &none, None);
    assert!(kinds(&r).is_empty(), "{:?}", r.check.warnings);
    assert!(
        r.check
            .violations
            .iter()
            .any(|v| v.kind == ViolationKind::StartStep)
    );
    let continues = FileCheckOptions {
        continues_motion: Some(true),
        ..none
    };
    let r = check(&going, &continues, None);
    assert!(kinds(&r).is_empty() && r.check.violations.is_empty());
}
