//! The `hexguard` binary: exit codes 0 (pass), 1 (violations), 2 (bad input), and the same
//! messages as the HTTP problems.

mod common;

use common::{hexguard, stderr, stdout};
use std::process::Command;

#[test]
fn passing_check_exits_0_with_text() {
    let o = hexguard(&[
        "check",
        "--platform",
        "hexapod-6x3",
        "--trajectory",
        "examples/tc1.json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("PASS: 60001 samples"), "{out}");
    assert!(out.contains("singularity: max condition number"));
}

#[test]
fn failing_check_exits_1_and_json_parses() {
    let o = hexguard(&[
        "check",
        "--platform",
        "hexapod-6x3",
        "--trajectory",
        "examples/tc2.json",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let report: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(report["verdict"], "fail");
    assert!(
        report["violations"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v["kind"] == "stroke_min")
    );
}

/// A recorded check is labelled with the trajectory's file name unless `--label` names it.
#[test]
fn a_recorded_check_is_labelled_with_its_file_name() {
    let dir = std::env::temp_dir().join(format!("hexguard-label-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let db = format!("sqlite://{}", dir.join("records.db").display());
    let run = |extra: &[&str]| {
        let mut args = vec![
            "check",
            "--platform",
            "hexapod-6x3",
            "--trajectory",
            "examples/tc2.json",
            "--format",
            "json",
            "--record",
            "--database",
            &db,
        ];
        args.extend_from_slice(extra);
        let o = hexguard(&args);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        serde_json::from_str::<serde_json::Value>(&stdout(&o)).unwrap()
    };
    let named = run(&[]);
    assert_eq!(named["label"], "tc2.json");
    assert_eq!(named["file_name"], "tc2.json");
    assert!(named["record_id"].is_string(), "{named}");
    let labelled = run(&["--label", "pre-flight 7"]);
    assert_eq!(labelled["label"], "pre-flight 7");
    assert_eq!(labelled["file_name"], "tc2.json");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn bad_input_exits_2_with_the_field() {
    let dir = std::env::temp_dir().join(format!("hexguard-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("bad.csv");
    std::fs::write(
        &csv,
        "t,surge,sway,heave,roll,pitch,yaw\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n2,0,0,0,0,0,0\n",
    )
    .unwrap();
    let o = hexguard(&[
        "check",
        "--platform",
        "hexapod-6x3",
        "--trajectory",
        csv.to_str().unwrap(),
    ]);
    // The repeated time of line 3 (1-based, the header is line 1), and how to drop it.
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("trajectory.csv.line[3].t")
            && stderr(&o).contains("--duplicate-times drop"),
        "{}",
        stderr(&o)
    );
    let o = hexguard(&[
        "check",
        "--platform",
        "hexapod-6x3",
        "--duplicate-times",
        "drop",
        "--trajectory",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("1 line repeated the time of the line before"),
        "{}",
        stdout(&o)
    );

    let o = hexguard(&[
        "check",
        "--platform",
        "nope",
        "--trajectory",
        "examples/tc1.json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no built-in platform is named 'nope'")
            && stderr(&o).contains("registered names need the database (`--database URL`"),
        "{}",
        stderr(&o)
    );

    let json = dir.join("bad.json");
    std::fs::write(&json, r#"{"rows": [[0, 1, 2]]}"#).unwrap();
    let o = hexguard(&[
        "check",
        "--platform",
        "hexapod-6x3",
        "--trajectory",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("trajectory.rows"), "{}", stderr(&o));

    let o = hexguard(&[
        "check",
        "--platform",
        "hexapod-6x3",
        "--trajectory",
        "does-not-exist.json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("cannot read"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn openapi_and_platforms() {
    let o = hexguard(&["openapi"]);
    assert_eq!(o.status.code(), Some(0));
    let file =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .unwrap();
    assert_eq!(
        stdout(&o),
        file,
        "`hexguard openapi` prints the committed document"
    );
    let o = hexguard(&["platforms"]);
    let list: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(
        list.as_array().unwrap().len(),
        hexguard::model::presets::NAMES.len()
    );
    let o = hexguard(&["platforms", "missing"]);
    assert_eq!(o.status.code(), Some(2));
}

/// `hexguard platforms NAME` prints a description that `--platform FILE` reads back, and it
/// checks exactly like the preset.
#[test]
fn a_printed_platform_reads_back() {
    let dir = std::env::temp_dir().join(format!("hexguard-roundtrip-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("p.json");
    let o = hexguard(&["platforms", "hexapod-6x3"]);
    assert_eq!(o.status.code(), Some(0));
    std::fs::write(&file, o.stdout).unwrap();
    let run = |platform: &str| {
        let o = hexguard(&[
            "check",
            "--platform",
            platform,
            "--trajectory",
            "examples/tc2.json",
            "--format",
            "json",
        ]);
        let mut r: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        r.as_object_mut().unwrap().remove("advice");
        r
    };
    let (mut from_file, mut preset) = (run(file.to_str().unwrap()), run("hexapod-6x3"));
    // The same description hashes alike; the file has no revision, the preset is revision 0.
    let (a, b) = (
        from_file["sources"]["platform"].take(),
        preset["sources"]["platform"].take(),
    );
    assert_eq!(
        (
            a["sha256"].clone(),
            a.get("revision"),
            b["revision"].clone()
        ),
        (b["sha256"].clone(), None, serde_json::json!(0))
    );
    assert_eq!(from_file, preset);
    std::fs::remove_dir_all(dir).ok();
}

/// A trajectory from standard input or from a file of any name is told CSV or JSON by its
/// content.
#[test]
fn trajectories_are_sniffed_by_content() {
    use std::io::Write;
    let mut csv = String::from("t;heave_mm\n");
    for i in 0..=200 {
        csv.push_str(&format!(
            "{};{}\n",
            i as f64 / 100.0,
            10.0 * (i as f64 / 100.0).sin()
        ));
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_hexguard"))
        .args([
            "check",
            "--platform",
            "hexapod-6x3",
            "--trajectory",
            "-",
            "--axes",
            "aerospace",
            // A sine already going at t = 0, not a start from rest.
            "--continues-motion",
        ])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(csv.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(stdout(&o).contains("no sway, roll, pitch, yaw") || stdout(&o).contains("taken as 0"));
    // A JSON trajectory in a file not named .json.
    let dir = std::env::temp_dir().join(format!("hexguard-sniff-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("export.txt");
    std::fs::copy("examples/tc1.json", &file).unwrap();
    let o = hexguard(&[
        "check",
        "--platform",
        "hexapod-6x3",
        "--trajectory",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::remove_dir_all(dir).ok();
}

/// The datasheet commands: readable tables, exit 1 when the scan finds a limit broken, and
/// exit 2 with the field for a bad flag.
#[test]
fn datasheet_commands_print_tables() {
    let o = hexguard(&[
        "envelope",
        "--platform",
        "hexapod-6x3",
        "--frequencies-hz",
        "0.5,2",
        "--pairs",
        "surge:pitch",
        "--directions",
        "8",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.starts_with("envelope of hexapod-6x3 (kinematic only)"),
        "{out}"
    );
    assert!(
        out.contains("heave ") && out.contains("combined surge-pitch: 8 vertices"),
        "{out}"
    );
    assert!(
        stderr(&o).is_empty(),
        "no progress bar off a terminal: {}",
        stderr(&o)
    );

    let o = hexguard(&[
        "frequencies",
        "--platform",
        "hydraulic-natural-frequency",
        "--pose",
        "heave=0.2",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["results"][0]["frequencies_hz"].as_array().unwrap().len(),
        6
    );

    let o = hexguard(&[
        "scan",
        "--platform",
        "hexapod-6x3",
        "--payload",
        "6x3-top-assembly",
        "--points-per-dof",
        "9",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.starts_with("FAIL: workspace scan of hexapod-6x3: 531441 grid poses"),
        "{out}"
    );
    assert!(out.contains("joint_angle") && out.contains("FAIL"), "{out}");

    for args in [
        &[
            "frequencies",
            "--platform",
            "hydraulic-natural-frequency",
            "--pose",
            "heave=x",
        ][..],
        &[
            "scan",
            "--platform",
            "hexapod-6x3",
            "--points-per-dof",
            "99",
        ][..],
    ] {
        let o = hexguard(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stdout(&o));
        assert!(
            stderr(&o).starts_with("error: invalid input: "),
            "{}",
            stderr(&o)
        );
    }
}

/// Every text answer ends its lines at their last character: the tables' left-aligned last
/// columns leave no padding for a diff or a copy-paste to trip over.
#[test]
fn text_answers_have_no_trailing_spaces() {
    let runs: [&[&str]; 4] = [
        &[
            "check",
            "--platform",
            "hexapod-6x3",
            "--payload",
            "6x3-top-assembly",
            "--trajectory",
            "examples/tc2.json",
        ],
        &["envelope", "--platform", "hexapod-6x3", "--directions", "8"],
        &["frequencies", "--platform", "hydraulic-natural-frequency"],
        &["scan", "--platform", "hexapod-6x3", "--points-per-dof", "5"],
    ];
    for args in runs {
        let o = hexguard(args);
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{args:?}: {}",
            stderr(&o)
        );
        let out = stdout(&o);
        assert!(out.lines().count() > 3, "{args:?}: {out}");
        for line in out.lines() {
            assert_eq!(
                line,
                line.trim_end(),
                "{args:?}: trailing spaces in {line:?}"
            );
        }
    }
}

/// What-ifs from the command line: a tolerance tube prints what it took of each margin, a
/// derating that lowers the speed limit below TC1's peak fails it (`--no-advice`: without
/// the advice), one that would raise a limit exits 2 naming the field.
#[test]
fn a_tube_and_a_derating_from_the_command_line() {
    let tc1 = [
        "check",
        "--platform",
        "hexapod-6x3",
        "--trajectory",
        "examples/tc1.json",
    ];
    let with = |extra: &[&str]| hexguard(&[&tc1[..], extra].concat());
    let o = with(&[
        "--tracking-error-position-m",
        "0.003",
        "--tracking-error-angle-deg",
        "0.05",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("in the tracking tube"), "{out}");
    assert!(
        out.contains("tracking tube {\"position_m\":0.003,\"angle_deg\":0.05}"),
        "{out}"
    );
    // The condition number over the tube; nothing else is left to the commanded motion
    // without a payload.
    assert!(out.contains("condition number: "), "{out}");
    assert!(out.contains(" in the tube (limit 100)"), "{out}");
    assert!(!out.contains("on the commanded motion only"), "{out}");
    let o = with(&["--derate-speed", "0.25", "--format", "json", "--no-advice"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["derated"]["speed"], 0.25);
    assert!(r.get("advice").is_none(), "--no-advice: {}", r["advice"]);
    assert!(
        r["violations"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v["kind"] == "speed"),
        "{}",
        r["summary"]
    );
    let o = with(&["--derate-speed", "1.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("options.derate.speed"),
        "{}",
        stderr(&o)
    );
}
