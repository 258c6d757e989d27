use super::*;
use crate::service::requests::{CallContext, FileCheckOptions, FileSource, PlatformRef};

/// A heave sine of `amplitude_m` at 0.5 Hz over 4 s, eased in, as a console writes it.
fn heave_csv(amplitude_m: f64) -> String {
    let mut s = String::from("t,heave\n");
    for i in 0..=400 {
        let t = i as f64 * 0.01;
        let ease = (t / 1.0).min(1.0);
        let ease = ease * ease * ease * (10.0 - 15.0 * ease + 6.0 * ease * ease);
        let z = amplitude_m * ease * (std::f64::consts::PI * t).sin();
        s.push_str(&format!("{t:.2},{z:.5}\n"));
    }
    s
}

fn outcome(name: &str, csv: &str) -> Outcome {
    let source = FileSource {
        platform: PlatformRef::Preset("hexapod-6x3".into()),
        payload: None,
        options: FileCheckOptions {
            advice: Some(false),
            ..FileCheckOptions::default()
        },
        file_name: Some(name.into()),
    };
    let limits = CallContext::default();
    match source
        .check(csv.as_bytes(), &limits)
        .and_then(|r| crate::service::requests::check_and_record(&r, &limits, false))
    {
        Ok(report) => Outcome::checked(name.into(), &report, 0.25).with_text(&report),
        Err(e) => Outcome::failed(name.into(), &e, 0.01),
    }
}

fn summary() -> Summary {
    Summary::of(
        vec![
            outcome("gentle.csv", &heave_csv(0.05)),
            outcome("wild <&\"'>.csv", &heave_csv(3.0)),
            outcome("broken.csv", "t,heave\n0,0\n0.01,x\n"),
        ],
        1.5,
        2,
    )
}

#[test]
fn each_file_gets_its_status_and_the_exit_code_the_worst_of_them() {
    let s = summary();
    let st: Vec<Status> = s.files.iter().map(|o| o.status).collect();
    assert_eq!(st, [Status::Pass, Status::Fail, Status::Error]);
    assert_eq!((s.counts.pass, s.counts.fail, s.counts.error), (1, 1, 1));
    assert_eq!(s.exit_code(), 2);
    assert_eq!(Summary::of(s.files[..2].to_vec(), 1.0, 1).exit_code(), 1);
    assert_eq!(Summary::of(s.files[..1].to_vec(), 1.0, 1).exit_code(), 0);
    // The fail names its first violation, the error its line.
    let first = &s.files[1].detail;
    assert!(
        first.starts_with("acceleration on P") && first.contains("peak"),
        "{first}"
    );
    assert!(
        s.files[2].detail.contains("line[3]"),
        "{}",
        s.files[2].detail
    );
}

#[test]
fn the_junit_document_parses_with_the_counts_and_the_names_escaped() {
    let s = summary();
    let xml = junit::render(&s, "hexguard screen");
    let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
    let suite = doc
        .descendants()
        .find(|n| n.has_tag_name("testsuite"))
        .unwrap();
    assert_eq!(suite.attribute("tests"), Some("3"));
    assert_eq!(suite.attribute("failures"), Some("1"));
    assert_eq!(suite.attribute("errors"), Some("1"));
    let cases: Vec<_> = suite
        .children()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    assert_eq!(cases.len(), 3);
    assert_eq!(cases[1].attribute("name"), Some("wild <&\"'>.csv"));
    let failure = cases[1]
        .children()
        .find(|n| n.has_tag_name("failure"))
        .unwrap();
    assert!(failure.text().unwrap().contains("FAIL"));
    assert!(cases[2].children().any(|n| n.has_tag_name("error")));
    assert!(!cases[0].children().any(|n| n.has_tag_name("failure")));
}

#[test]
fn the_csv_and_json_summaries_hold_every_row() {
    let s = summary();
    let text = export::csv(&s).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 3);
    assert_eq!(&rows[1][0], "wild <&\"'>.csv");
    assert_eq!(&rows[1][1], "fail");
    assert_eq!(&rows[2][1], "error");
    let json: serde_json::Value = serde_json::from_str(&export::json(&s)).unwrap();
    assert_eq!(json["counts"]["files"], 3);
    assert_eq!(json["files"][0]["status"], "pass");
    assert_eq!(json["files"][0]["coverage"], "certified");
}

#[test]
fn the_table_has_a_row_per_file_and_the_counts() {
    let s = summary();
    let t = table::render(&s);
    let lines: Vec<&str> = t.lines().collect();
    assert_eq!(lines.len(), 5);
    assert!(lines[1].starts_with("gentle.csv") && lines[1].contains(" pass "));
    assert!(lines[3].contains(" error "));
    assert_eq!(
        lines[4],
        "3 files: 1 pass, 1 fail, 1 error (1.5 s on 2 workers)"
    );
}
