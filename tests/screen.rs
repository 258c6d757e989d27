//! `hexguard screen` over libraries of console exports made like consoles write them: the
//! table, the JUnit XML a CI system reads (parsed here by a JUnit reader), the summaries,
//! the exit codes, the manifest and the records.

mod common;

use std::path::{Path, PathBuf};

use common::{hexguard, stderr, stdout};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hexguard-screen-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 10 s heave export at 100 Hz, eased in over 2 s, quantised to 0.1 mm with a little
/// deterministic noise on top: `seed` varies amplitude, frequency and the file's dialect
/// (comma CSV, a spreadsheet's `Time [s]` header with semicolons, or JSON rows).
fn export(seed: usize, amplitude_m: f64) -> (String, &'static str) {
    let f_hz = 0.2 + 0.01 * (seed % 30) as f64;
    let rows: Vec<(f64, f64)> = (0..=1000)
        .map(|i| {
            let t = i as f64 * 0.01;
            let e = (t / 2.0).min(1.0);
            let ease = e * e * e * (10.0 - 15.0 * e + 6.0 * e * e);
            let noise = 2e-5 * (((i * 7919 + seed * 104_729) % 11) as f64 - 5.0) / 5.0;
            let z = amplitude_m * ease * (2.0 * std::f64::consts::PI * f_hz * t).sin() + noise;
            (t, (z * 1e4).round() / 1e4)
        })
        .collect();
    match seed % 3 {
        0 => {
            let mut s = String::from("t,surge,sway,heave,roll,pitch,yaw\n");
            for (t, z) in &rows {
                s.push_str(&format!("{t:.2},0,0,{z:.4},0,0,0\n"));
            }
            (s, "csv")
        }
        1 => {
            let mut s = String::from("Time [s];Heave (m)\n");
            for (t, z) in &rows {
                s.push_str(&format!("{t:.2};{z:.4}\n").replace('.', ","));
            }
            (s, "csv")
        }
        _ => {
            let r: Vec<[f64; 7]> = rows
                .iter()
                .map(|(t, z)| [*t, 0., 0., *z, 0., 0., 0.])
                .collect();
            (serde_json::json!({ "rows": r }).to_string(), "json")
        }
    }
}

/// 200 exports: 197 passing, 2 failing (far too much heave), 1 that is no export at all.
fn library(dir: &Path) {
    for i in 0..200 {
        let folder = dir.join(format!("aircraft-{}", i % 4));
        std::fs::create_dir_all(&folder).unwrap();
        if i == 77 {
            std::fs::write(
                folder.join("run-077.csv"),
                b"\x89PNG\r\n\x1a\n\x00\x00binary",
            )
            .unwrap();
            continue;
        }
        let amplitude = if i == 13 || i == 152 {
            1.5
        } else {
            0.05 + 0.001 * (i % 50) as f64
        };
        let (text, ext) = export(i, amplitude);
        std::fs::write(folder.join(format!("run-{i:03}.{ext}")), text).unwrap();
    }
    // Not a trajectory: a folder's other files are left alone.
    std::fs::write(dir.join("README.md"), "exports of the week").unwrap();
}

#[test]
fn a_library_of_200_exports_gives_a_table_a_junit_report_and_exit_2_for_the_unreadable() {
    let dir = scratch("library");
    library(&dir);
    let (junit, summary) = (dir.join("junit.xml"), dir.join("summary.json"));
    let o = hexguard(&[
        "screen",
        dir.to_str().unwrap(),
        "--platform",
        "hexapod-6x3",
        "--jobs",
        "2",
        "--junit",
        junit.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(2), "{out}{}", stderr(&o));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 202, "{out}");
    assert!(lines[0].starts_with("file ") && lines[0].contains("verdict"));
    assert_eq!(
        lines[201].split(" (").next().unwrap(),
        "200 files: 197 pass, 2 fail, 1 error"
    );
    let bad = lines.iter().find(|l| l.contains("run-077.csv")).unwrap();
    assert!(
        bad.contains(" error ") && bad.contains("trajectory"),
        "{bad}"
    );
    for failing in ["run-013.csv", "run-152.json"] {
        let row = lines.iter().find(|l| l.contains(failing)).unwrap();
        assert!(row.contains(" fail ") && row.contains(" on P"), "{row}");
    }

    let xml = std::fs::read_to_string(&junit).unwrap();
    let doc = roxmltree::Document::parse(&xml).expect("JUnit XML parses");
    let suites = doc.root_element();
    assert_eq!(suites.tag_name().name(), "testsuites");
    let suite = suites
        .children()
        .find(|n| n.has_tag_name("testsuite"))
        .unwrap();
    let count = |attr: &str| suite.attribute(attr).unwrap().parse::<usize>().unwrap();
    assert_eq!(
        (count("tests"), count("failures"), count("errors")),
        (200, 2, 1)
    );
    let cases: Vec<_> = suite
        .children()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    assert_eq!(cases.len(), 200);
    let with = |tag: &str| {
        cases
            .iter()
            .filter(|c| c.children().any(|n| n.has_tag_name(tag)))
            .map(|c| c.attribute("name").unwrap())
            .collect::<Vec<_>>()
    };
    let failures = with("failure");
    assert_eq!(failures.len(), 2);
    assert!(
        failures
            .iter()
            .all(|n| n.contains("run-013") || n.contains("run-152"))
    );
    let errors = with("error");
    assert_eq!(errors.len(), 1);
    assert!(errors[0].ends_with("aircraft-1/run-077.csv"), "{errors:?}");
    assert!(
        cases
            .iter()
            .all(|c| c.attribute("time").unwrap().parse::<f64>().is_ok())
    );

    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(s["counts"]["files"], 200);
    assert_eq!(s["workers"], 2);
    let files = s["files"].as_array().unwrap();
    // In name order, folder by folder.
    assert!(
        files[0]["file"]
            .as_str()
            .unwrap()
            .ends_with("aircraft-0/run-000.csv")
    );
    assert!(
        files
            .iter()
            .filter(|f| f["status"] == "pass")
            .all(|f| f["coverage"] == "certified")
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn exit_0_when_all_pass_1_when_one_fails_and_2_before_any_work_for_a_bad_flag() {
    let dir = scratch("codes");
    for (i, a) in [(0, 0.05), (3, 0.08), (6, 1.5)] {
        let (text, _) = export(i, a);
        std::fs::write(dir.join(format!("e{i}.csv")), text).unwrap();
    }
    let glob = dir.join("e[03].csv");
    let o = hexguard(&[
        "screen",
        glob.to_str().unwrap(),
        "--platform",
        "hexapod-6x3",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(stdout(&o).contains("2 files: 2 pass, 0 fail, 0 errors"));
    let o = hexguard(&["screen", dir.to_str().unwrap(), "--platform", "hexapod-6x3"]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    // A path that names nothing is a row of its own; the others are still screened.
    let gone = dir.join("gone.csv");
    let o = hexguard(&[
        "screen",
        gone.to_str().unwrap(),
        dir.join("e0.csv").to_str().unwrap(),
        "--platform",
        "hexapod-6x3",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stdout(&o).contains("gone.csv") && stdout(&o).contains("no such file or folder"));
    assert!(stdout(&o).contains("1 pass"));
    let o = hexguard(&[
        "screen",
        dir.to_str().unwrap(),
        "--platform",
        "hexapod-6x3",
        "--summary",
        "out.xlsx",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--summary") && stdout(&o).is_empty(),
        "{}",
        stderr(&o)
    );
    let o = hexguard(&["screen", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--platform"), "{}", stderr(&o));
    std::fs::remove_dir_all(dir).ok();
}

/// The same export in two folders: the manifest's entry for one derates its stroke so it
/// fails; a JSON file goes to another platform; a wrong option is named by its place.
#[test]
fn a_manifest_names_per_file_platforms_and_options_over_its_default() {
    let dir = scratch("manifest");
    let (text, _) = export(0, 0.25);
    for folder in ["a", "b"] {
        std::fs::create_dir_all(dir.join(folder)).unwrap();
        std::fs::write(dir.join(folder).join("run.csv"), &text).unwrap();
    }
    let (json, _) = export(2, 0.05);
    std::fs::write(dir.join("a").join("small.json"), json).unwrap();
    let manifest = dir.join("manifest.json");
    std::fs::write(
        &manifest,
        serde_json::json!({
            "default": {"platform": "flight-simulator"},
            "files": [
                {"match": "b/*.csv", "options": {"derate_stroke_m": 0.6}},
                {"match": "*.json", "platform": "hexapod-6x3"}
            ]
        })
        .to_string(),
    )
    .unwrap();
    let summary = dir.join("summary.csv");
    let charts = dir.join("charts");
    let o = hexguard(&[
        "screen",
        dir.to_str().unwrap(),
        "--manifest",
        manifest.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
        "--charts",
        charts.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let text = std::fs::read_to_string(&summary).unwrap();
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    // The manifest itself is no trajectory.
    assert_eq!(rows.len(), 3, "{text}");
    let row = |end: &str| rows.iter().find(|r| r[0].ends_with(end)).unwrap();
    assert_eq!(
        (&row("a/run.csv")[1], &row("a/run.csv")[5]),
        ("pass", "flight-simulator")
    );
    assert_eq!(&row("b/run.csv")[1], "fail");
    assert!(row("b/run.csv")[8].starts_with("stroke_"), "{text}");
    assert_eq!(
        (&row("a/small.json")[1], &row("a/small.json")[5]),
        ("pass", "hexapod-6x3")
    );
    // One chart, of the failing file's first violation, named by its path in the library.
    let drawn: Vec<String> = std::fs::read_dir(&charts)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(drawn, ["b_run.csv.strokes.svg"]);

    std::fs::write(
        &manifest,
        r#"{"default": {"platform": "flight-simulator"}, "files": [{"match": "*", "options": {"axis": "aerospace"}}]}"#,
    )
    .unwrap();
    let o = hexguard(&[
        "screen",
        dir.to_str().unwrap(),
        "--manifest",
        manifest.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("manifest.files[0].options"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("axis"), "{}", stderr(&o));
    std::fs::remove_dir_all(dir).ok();
}

/// `--record` writes one record per file, labelled with its path, that the service lists.
#[tokio::test]
async fn recorded_screenings_leave_one_labelled_record_per_file() {
    let dir = scratch("record");
    for i in 0..3 {
        let (text, _) = export(i * 3, 0.05);
        std::fs::write(dir.join(format!("r{i}.csv")), text).unwrap();
    }
    let db = format!("sqlite://{}", dir.join("records.db").display());
    let summary = dir.join("summary.json");
    let o = hexguard(&[
        "screen",
        dir.to_str().unwrap(),
        "--platform",
        "hexapod-6x3",
        "--record",
        "--database",
        &db,
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let server = common::Server::start(hexguard::service::api::ServiceConfig {
        database: Some(db.clone()),
        ..Default::default()
    })
    .await;
    for f in s["files"].as_array().unwrap() {
        let label = f["file"].as_str().unwrap();
        let res = common::client()
            .get(server.url(&format!("/v1/checks?label={}", urlencode(label))))
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200);
        let listed: serde_json::Value = res.json().await.unwrap();
        let items = listed["records"].as_array().expect("a listing");
        assert_eq!(items.len(), 1, "{listed}");
        assert_eq!(items[0]["id"], f["record_id"]);
        assert_eq!(items[0]["file_name"], label.rsplit('/').next().unwrap());
    }
    std::fs::remove_dir_all(dir).ok();
}

fn urlencode(s: &str) -> String {
    s.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}
