//! CSV trajectories, as exported from motion consoles: a header row naming the columns, then
//! one sample per line. Columns: `t` (or `time`, `time_s`), `surge`, `sway`, `heave`, `roll`,
//! `pitch`, `yaw`; optionally the rates `v_surge` ... `v_yaw`, then the accelerations
//! `a_surge` ... `a_yaw`. Columns may come in any order; unknown ones are an error.

use crate::error::{Error, FieldError, Result};
use crate::pose::DOF_NAMES;

use super::TrajectoryLimits;
use crate::description::FlatRows;

/// Column name -> position in a flat row.
fn slot(name: &str) -> Option<usize> {
    let name = name.trim().to_ascii_lowercase();
    if matches!(name.as_str(), "t" | "time" | "time_s") {
        return Some(0);
    }
    let (prefix, dof) = match name.split_once('_') {
        Some(("v", d)) => (7, d),
        Some(("a", d)) => (13, d),
        _ => (1, name.as_str()),
    };
    DOF_NAMES.iter().position(|n| *n == dof).map(|k| prefix + k)
}

/// Parse CSV text into rows of width 7, 13 or 19.
pub fn parse(text: &[u8], limits: &TrajectoryLimits) -> Result<FlatRows> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text);
    let headers = reader
        .headers()
        .map_err(|e| Error::invalid("csv", format!("cannot read the header row: {e}")))?
        .clone();
    let headers: Vec<String> = headers.iter().map(|h| h.trim().to_string()).collect();
    let (map, width) = columns(&headers)?;
    // About 8 bytes a number at the least: reserve once instead of growing.
    let mut rows = FlatRows {
        width,
        data: Vec::with_capacity((text.len() / 8).min(limits.max_samples * width)),
    };
    let mut record = csv::StringRecord::new();
    let mut row = [0.0; 19];
    let mut n = 0usize;
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(Error::invalid("csv", format!("malformed CSV: {e}"))),
        }
        n += 1;
        if n > limits.max_samples {
            return Err(Error::TooLarge(FieldError::new(
                "csv",
                format!("more than the limit of {} samples", limits.max_samples),
            )));
        }
        read_record(&record, &headers, &map, &mut row)?;
        rows.data.extend_from_slice(&row[..width]);
    }
    Ok(rows)
}

/// One record's numbers into their slots of `row`.
fn read_record(
    record: &csv::StringRecord,
    headers: &[String],
    map: &[usize],
    row: &mut [f64; 19],
) -> Result<()> {
    let line = record.position().map_or(0, |p| p.line());
    if record.len() != map.len() {
        return Err(Error::invalid(
            format!("csv.line[{line}]"),
            format!(
                "has {} fields but the header names {}",
                record.len(),
                map.len()
            ),
        ));
    }
    for (c, field) in record.iter().enumerate() {
        let field = field.trim_ascii();
        row[map[c]] = field.parse::<f64>().map_err(|_| {
            Error::invalid(
                format!(
                    "csv.line[{line}].{}",
                    headers.get(c).map_or("?", |h| h.as_str())
                ),
                format!("'{field}' is not a number"),
            )
        })?;
    }
    Ok(())
}

/// Each header's slot in a flat row, and the row width (7, 13 or 19).
fn columns(headers: &[String]) -> Result<(Vec<usize>, usize)> {
    let mut map = Vec::with_capacity(headers.len());
    let mut seen = [false; 19];
    for (c, h) in headers.iter().enumerate() {
        let h = h.as_str();
        let s = slot(h).ok_or_else(|| {
            Error::invalid(
                format!("csv.header[{c}]"),
                format!(
                    "unknown column '{h}'; columns are t, surge, sway, heave, roll, pitch, yaw, \
                     optionally v_<dof> and a_<dof>"
                ),
            )
        })?;
        if seen[s] {
            return Err(Error::invalid(
                format!("csv.header[{c}]"),
                format!("column '{h}' appears twice"),
            ));
        }
        seen[s] = true;
        map.push(s);
    }
    let width = if seen[13..].iter().any(|&b| b) {
        19
    } else if seen[7..13].iter().any(|&b| b) {
        13
    } else {
        7
    };
    if let Some(missing) = (0..width).find(|&s| !seen[s]) {
        let name = match missing {
            0 => "t".to_string(),
            s if s < 7 => DOF_NAMES[s - 1].to_string(),
            s if s < 13 => format!("v_{}", DOF_NAMES[s - 7]),
            s => format!("a_{}", DOF_NAMES[s - 13]),
        };
        return Err(Error::invalid(
            "csv.header",
            format!("column '{name}' is missing"),
        ));
    }
    Ok((map, width))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_in_any_order() {
        let text = b"yaw,t,surge,sway,heave,roll,pitch\n1,0,2,3,4,5,6\n1,0.1,2,3,4,5,6\n";
        let r = parse(text, &TrajectoryLimits::default()).unwrap();
        assert_eq!(r.width, 7);
        assert_eq!(r.row(1), &[0.1, 2.0, 3.0, 4.0, 5.0, 6.0, 1.0]);
    }

    #[test]
    fn names_bad_fields() {
        let e = parse(
            b"t,surge,sway,heave,roll,pitch,yaw\n0,1,2,x,4,5,6\n",
            &TrajectoryLimits::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("csv.line[2].heave"), "{e}");
        let e = parse(
            b"t,surge,sway,heave,roll,pitch\n0,1,2,3,4,5\n",
            &TrajectoryLimits::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("'yaw' is missing"), "{e}");
        let e = parse(
            b"t,surge,sway,heave,roll,pitch,yaw,foo\n",
            &TrajectoryLimits::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("unknown column 'foo'"), "{e}");
    }
}
