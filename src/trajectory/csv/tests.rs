use super::*;

fn read(text: &str) -> Result<CsvRows> {
    parse(
        text.as_bytes(),
        &TrajectoryLimits::default(),
        &CsvOptions::default(),
    )
}

fn kinds(r: &CsvRows) -> Vec<WarningKind> {
    r.warnings.iter().map(|w| w.kind).collect()
}

#[test]
fn reads_columns_in_any_order() {
    let r = read("yaw,t,surge,sway,heave,roll,pitch\n1,0,2,3,4,5,6\n1,0.1,2,3,4,5,6\n").unwrap();
    assert_eq!(r.rows.width, 7);
    assert_eq!(r.rows.row(1), &[0.1, 2.0, 3.0, 4.0, 5.0, 6.0, 1.0]);
    assert!(r.warnings.is_empty());
}

#[test]
fn names_bad_fields() {
    let e = read("t,surge,sway,heave,roll,pitch,yaw\n0,1,2,x,4,5,6\n").unwrap_err();
    assert!(e.to_string().contains("csv.line[2].heave"), "{e}");
    let e = read("t,surge,sway,heave,roll,pitch,yaw\n0,1,2,3,4,5\n").unwrap_err();
    assert!(e.to_string().contains("has 6 fields"), "{e}");
    let e = read("t,heave_deg\n0,1\n").unwrap_err();
    assert!(e.to_string().contains("_m, _mm, _cm"), "{e}");
    let e = read("heave,pitch\n0,1\n").unwrap_err();
    assert!(e.to_string().contains("time column is missing"), "{e}");
    let e = read("t,foo\n0,1\n").unwrap_err();
    assert!(e.to_string().contains("among foo"), "{e}");
}

#[test]
fn aliases_and_unit_suffixes_set_each_column() {
    let r = read("time_ms,x_mm,y,z_cm,phi_rad,theta,psi_deg\n0,1,2,3,0.5,5,6\n10,1,2,3,0.5,5,6\n")
        .unwrap();
    let row = r.rows.row(1);
    assert_eq!(row[0], 0.01);
    assert_eq!(row[1], 1e-3);
    assert_eq!(row[2], 2.0);
    assert!((row[3] - 0.03).abs() < 1e-15);
    assert!((row[4] - 0.5f64.to_degrees()).abs() < 1e-12);
    assert_eq!((row[5], row[6]), (5.0, 6.0));
    let rad = parse(
        b"t,roll_deg\n0,90\n1,90\n",
        &TrajectoryLimits::default(),
        &CsvOptions {
            angle_unit: AngleUnit::Rad,
            ..CsvOptions::default()
        },
    )
    .unwrap();
    assert!((rad.rows.row(0)[4] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
}

#[test]
fn rates_and_accelerations_come_whole_or_not_at_all() {
    let head = "t,surge,sway,heave,roll,pitch,yaw,v_surge,v_sway,v_heave,v_roll,v_pitch,v_yaw_rad";
    let r = read(&format!("{head}\n0,0,0,0,0,0,0,1,2,3,4,5,0.1\n")).unwrap();
    assert_eq!(r.rows.width, 13);
    assert!((r.rows.row(0)[12] - 0.1f64.to_degrees()).abs() < 1e-12);
    let e = read("t,heave,v_heave\n0,0,1\n").unwrap_err();
    assert!(e.to_string().contains("'v_surge' is missing"), "{e}");
}

#[test]
fn separators_decimal_commas_bom_and_crlf() {
    let semicolon = "\u{feff}t;heave;pitch\r\n0,000;0,5;1,25\r\n0,001;0,6;1,5\r\n";
    let r = read(semicolon).unwrap();
    assert_eq!(r.rows.row(1)[0], 0.001);
    assert_eq!((r.rows.row(1)[3], r.rows.row(1)[5]), (0.6, 1.5));
    let tab = read("t\theave\n0\t0.5\n0.001\t0.6\n").unwrap();
    assert_eq!(tab.rows.row(1)[3], 0.6);
    let spaces = read("# exported\n  t   heave\n\n 0   0.5\n 0.001  0.6\n").unwrap();
    assert_eq!(spaces.rows.row(1)[3], 0.6);
    let comma = read("t,heave\n0,0.5\n0.001,0.6\n").unwrap();
    assert_eq!(comma.rows.row(1)[3], 0.6);
}

#[test]
fn extra_columns_are_ignored_and_missing_dof_are_zero_with_warnings() {
    let r = read("frame,t,heave,comment\n1,0,0.5,a\n2,0.001,0.6,b\n").unwrap();
    assert_eq!(r.rows.row(1), &[0.001, 0.0, 0.0, 0.6, 0.0, 0.0, 0.0]);
    assert_eq!(
        kinds(&r),
        [WarningKind::ColumnsMissing, WarningKind::ColumnsIgnored]
    );
    assert!(
        r.warnings[1].message.contains("frame, comment"),
        "{:?}",
        r.warnings
    );
    assert!(
        r.warnings[0]
            .message
            .contains("surge, sway, roll, pitch, yaw")
    );
}

#[test]
fn without_a_header_the_columns_are_positional() {
    let r = read("0,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n").unwrap();
    assert_eq!((r.rows.width, r.rows.len()), (7, 2));
    assert!(r.warnings.is_empty());
    let extra = read("0 1 2 3 4 5 6 7 8\n0.1 1 2 3 4 5 6 7 8\n").unwrap();
    assert_eq!(extra.rows.width, 7);
    assert_eq!(kinds(&extra), [WarningKind::ColumnsIgnored]);
    let e = read("0,1,2\n0.1,1,2\n").unwrap_err();
    assert!(e.to_string().contains("at least 7 numbers"), "{e}");
}

#[test]
fn a_mapping_names_any_column() {
    let options = CsvOptions {
        columns: parse_columns("Zeit:t, HubMM:heave_mm ,Nick=pitch,frame:ignore").unwrap(),
        ..CsvOptions::default()
    };
    let r = parse(
        b"frame;Zeit;HubMM;Nick\n1;0;1,5;2\n2;0,01;1,5;2\n",
        &TrajectoryLimits::default(),
        &options,
    )
    .unwrap();
    assert_eq!(r.rows.row(1)[..6], [0.01, 0.0, 0.0, 1.5e-3, 0.0, 2.0]);
    assert_eq!(kinds(&r), [WarningKind::ColumnsMissing]);
    let bad = CsvOptions {
        columns: parse_columns("Zeit:when").unwrap(),
        ..CsvOptions::default()
    };
    let e = parse(b"Zeit,heave\n0,1\n", &TrajectoryLimits::default(), &bad).unwrap_err();
    assert!(e.to_string().contains("not a column"), "{e}");
    assert!(parse_columns("Zeit").is_err());
}

#[test]
fn a_body_without_line_breaks_says_how_to_send_it() {
    let e = read("t,surge,sway,heave,roll,pitch,yaw0.000,0,0,0,0,0,0").unwrap_err();
    assert!(matches!(e, Error::Malformed(_)), "{e}");
    assert!(e.to_string().contains("--data-binary"), "{e}");
    let e = parse(
        b"t,heave\n\xff\n",
        &TrajectoryLimits::default(),
        &CsvOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("not UTF-8"), "{e}");
}

/// Over the sample limit the answer names the count sent (comments and blank lines not
/// counted) beside the limit.
#[test]
fn too_many_rows_are_counted() {
    let limits = TrajectoryLimits {
        max_samples: 3,
        ..TrajectoryLimits::default()
    };
    let text = "t,heave\n0,0\n# a comment\n0.1,0\n0.2,0\n\n0.3,0\n0.4,0\n";
    let e = parse(text.as_bytes(), &limits, &CsvOptions::default()).unwrap_err();
    assert!(matches!(e, Error::TooLarge(_)), "{e}");
    assert!(
        e.to_string()
            .contains("5 samples is more than the limit of 3"),
        "{e}"
    );
}

fn fields_of(e: &Error) -> Vec<String> {
    e.field_errors().into_iter().map(|f| f.field).collect()
}

#[test]
fn units_in_brackets_parentheses_and_after_a_slash_read_as_suffixes() {
    let r = read("Time [s],Heave (mm),pitch/deg,Roll [rad]\n0,1,2,0.1\n0.01,1,2,0.1\n").unwrap();
    let row = r.rows.row(1);
    assert_eq!(row[0], 0.01);
    assert_eq!(row[3], 1e-3);
    assert_eq!(row[5], 2.0);
    assert!((row[4] - 0.1f64.to_degrees()).abs() < 1e-12);
    assert_eq!(kinds(&r), [WarningKind::ColumnsMissing]);
    for (name, ours) in [
        ("v_heave [m/s]", "v_heave_m"),
        ("a_pitch (deg/s^2)", "a_pitch_deg"),
        ("Time (sec)", "time_s"),
        ("Yaw [\u{b0}]", "yaw_deg"),
        ("  Heave ", "heave"),
        ("heave_mm", "heave_mm"),
    ] {
        assert_eq!(with_unit_suffix(name), ours);
    }
    // A unit that does not fit is still refused, by the name the file gave.
    let e = read("t,Heave [deg]\n0,1\n0.01,1\n").unwrap_err();
    assert!(e.to_string().contains("Heave [deg]"), "{e}");
}

#[test]
fn unmatched_columns_get_a_columns_suggestion() {
    let e = read("Zeit,Hub\n0,1\n0.01,1\n").unwrap_err();
    assert!(
        e.to_string()
            .contains("e.g. columns=Zeit:t,Hub:<dof>_<unit>"),
        "{e}"
    );
    let e = read("Zeit,heave\n0,1\n0.01,1\n").unwrap_err();
    assert!(e.to_string().contains("e.g. columns=Zeit:t"), "{e}");
    let r = read("t,heave,Frame\n0,1,1\n0.01,1,2\n").unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.message.contains("columns=Frame:<dof>_<unit>"))
    );
}

#[test]
fn a_trailing_separator_is_no_column() {
    let r = read("t,heave,\n0,1,\n0.01,1,\n").unwrap();
    assert_eq!(kinds(&r), [WarningKind::ColumnsMissing]);
    let r = read("t;heave;\n0;1,5;\n0,01;1,5;\n").unwrap();
    assert_eq!(r.rows.row(1)[3], 1.5);
}

#[test]
fn row_errors_name_the_file_line_from_one() {
    let e = read("t,heave\n# comment\n0,1\n0.01,1\n0.02,nan\n").unwrap_err();
    assert_eq!(fields_of(&e), ["csv.line[5].heave"]);
    let e = read("t,heave\n0,1\n0.02,1\n0.01,1\n").unwrap_err();
    assert_eq!(fields_of(&e), ["csv.line[4].t"]);
    assert!(e.to_string().contains("does not come after"), "{e}");
    let e = read("t,heave\n0,1\n0.01,1e12\n").unwrap_err();
    assert_eq!(fields_of(&e), ["csv.line[3].heave"]);
    // A wrapped angle, in degrees or in radians: the line where it wraps.
    let e = read("t,yaw\n# wraps\n0,178\n0.01,179.5\n0.02,-179\n").unwrap_err();
    assert_eq!(fields_of(&e), ["csv.line[5].yaw"]);
    assert!(e.to_string().contains("unwrapped"), "{e}");
    let e = read("t,roll_rad\n0,3.1\n0.01,-3.1\n").unwrap_err();
    assert_eq!(fields_of(&e), ["csv.line[3].roll"]);
    assert!(
        read("t,yaw\n0,170\n0.01,190\n").is_ok(),
        "unwrapped beyond 180 is a motion"
    );
}

#[test]
fn repeated_times_are_refused_or_dropped() {
    let text = "t,heave\n0,1\n0.01,1\n0.01,1\n0.02,1\n0.02,1\n0.03,1\n";
    let e = read(text).unwrap_err();
    assert_eq!(fields_of(&e), ["csv.line[4].t"]);
    assert!(e.to_string().contains("of line 3"), "{e}");
    assert!(e.to_string().contains("duplicate_times=drop"), "{e}");
    let options = CsvOptions {
        duplicate_times: DuplicateTimes::Drop,
        ..CsvOptions::default()
    };
    let r = parse(text.as_bytes(), &TrajectoryLimits::default(), &options).unwrap();
    assert_eq!(r.rows.len(), 4);
    let times: Vec<f64> = (0..4).map(|i| r.rows.row(i)[0]).collect();
    assert_eq!(times, [0.0, 0.01, 0.02, 0.03]);
    let w = r
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::DuplicateTimesDropped)
        .unwrap();
    assert!(w.message.starts_with("2 lines repeated"), "{}", w.message);
}

/// The fields as they were split before they were read without a list: `str::split` and
/// the full trim of every field.
fn fields_by_split(line: &str, sep: Separator) -> Vec<&str> {
    fn clean(f: &str) -> &str {
        f.trim().trim_matches('"').trim()
    }
    match sep {
        Separator::Char(c) => {
            let line = line.trim_end();
            let line = line.strip_suffix(c).unwrap_or(line);
            line.split(c).map(clean).collect()
        }
        Separator::Spaces => line.split_whitespace().map(clean).collect(),
    }
}

proptest::proptest! {
    /// Quotes, blanks (an ideographic space too), empty fields, a trailing separator and
    /// non-ASCII text split and clean as `str::split` and `trim` do.
    #[test]
    fn fields_split_as_str_split_does(
        line in "[0-9a-zé\\.,;\\t \"\u{3000}-]{0,40}",
        which in 0usize..4,
    ) {
        let sep = [
            Separator::Char(','),
            Separator::Char(';'),
            Separator::Char('\t'),
            Separator::Spaces,
        ][which];
        let new: Vec<&str> = fields(&line, sep).collect();
        proptest::prop_assert_eq!(new, fields_by_split(&line, sep));
    }
}
