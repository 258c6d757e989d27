//! CSV trajectories the way motion consoles write them.
//!
//! - Separator: `;`, tab or `,` (in that order of preference, from the first line), else
//!   runs of spaces; with `;`, tab or spaces a decimal comma (`0,25`) is read as a point.
//! - A UTF-8 byte-order mark, CRLF line ends, blank lines and `#` comments are skipped.
//! - Header optional: without one (every field of the first line a number) the columns are
//!   positional, `t, surge, sway, heave, roll, pitch, yaw`, then the 6 rates, then the 6
//!   accelerations; further columns are ignored with a warning.
//! - Header names: `t`/`time`, `surge`/`x`, `sway`/`y`, `heave`/`z`, `roll`/`phi`,
//!   `pitch`/`theta`, `yaw`/`psi`; `v_<dof>` a rate and `a_<dof>` an acceleration; a unit
//!   suffix sets the column's unit (`_s`, `_ms`; `_m`, `_mm`, `_cm`; `_deg`, `_rad`), per s
//!   and per s^2 for rates and accelerations; a unit in brackets, parentheses or after a
//!   slash reads the same (`Time [s]`, `Heave (mm)`, `pitch/deg`). `columns` maps any other
//!   names. Unknown columns are ignored with a warning naming them (and a `columns=`
//!   suggestion); a missing DOF column is taken as zero, with a warning.
//! - One trailing separator per line is ignored. Every row is checked here, so errors name
//!   the file's 1-based line (`csv.line[12].heave`); a line repeating the previous line's time
//!   is refused, or dropped with `duplicate_times: drop` (counted in a warning).
//!
//! Values come out in s, m and the trajectory's angle unit.

use crate::description::{AngleUnit, FlatRows};
use crate::ground::error::{Error, FieldError, Result};
use crate::ground::pose::DOF_NAMES;
use crate::ground::warning::{Warning, WarningKind};

use super::TrajectoryLimits;

/// How to read a CSV export.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvOptions {
    /// Column name -> what it is (`t`, `heave_mm`, `v_pitch_rad`, or `ignore`), for names
    /// the aliases do not know. Names compare case-insensitively.
    pub columns: Vec<(String, String)>,
    /// The unit angles come out in (columns without a unit suffix are taken to be in it).
    pub angle_unit: AngleUnit,
    /// What to do with a line whose time repeats the line before (a frame written twice).
    pub duplicate_times: DuplicateTimes,
}

/// What to do with a line whose time repeats the previous line's.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    serde::Deserialize,
    serde::Serialize,
    utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum DuplicateTimes {
    /// Refuse the file, naming the line (the default: a repeat may hide a broken export).
    #[default]
    Error,
    /// Drop the repeated lines (the first of each time stays) and count them in a warning.
    Drop,
}

/// `name:target,name:target` (or `=`) as a column mapping.
pub fn parse_columns(text: &str) -> Result<Vec<(String, String)>> {
    text.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|pair| {
            let (name, target) = pair.split_once([':', '=']).ok_or_else(|| {
                Error::invalid(
                    "columns",
                    format!("'{pair}' is not name:target (e.g. Time:t,PosZ:heave_mm)"),
                )
            })?;
            Ok((name.trim().to_string(), target.trim().to_string()))
        })
        .collect()
}

/// Rows read from a CSV, and what was noticed on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvRows {
    pub rows: FlatRows,
    pub warnings: Vec<Warning>,
    /// A surge, sway or heave column came without a unit (taken as metres): translations
    /// far beyond the stroke are then refused as probably millimetres, not just warned of.
    pub unitless_translations: bool,
}

/// Where a column goes in a flat row, and the factor to s, m or the angle unit.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Column {
    slot: usize,
    factor: f64,
    /// The header gave a unit (a suffix, brackets or a slash).
    unit_given: bool,
}

/// How fields are separated.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Separator {
    Char(char),
    Spaces,
}

/// The separator of `line` and whether decimals may be written with a comma.
fn dialect(line: &str) -> (Separator, bool) {
    for c in [';', '\t', ','] {
        if line.contains(c) {
            return (Separator::Char(c), c != ',');
        }
    }
    (Separator::Spaces, true)
}

fn clean(f: &str) -> &str {
    // The common field starts and ends with a printable ASCII character that is not a
    // quote: there is nothing to trim (the rows' fields, millions of them).
    let plain = |b: u8| b > b' ' && b < 0x7f && b != b'"';
    match f.as_bytes() {
        [first, .., last] if plain(*first) && plain(*last) => f,
        [only] if plain(*only) => f,
        _ => f.trim().trim_matches('"').trim(),
    }
}

/// The fields of a line; one trailing separator (`t,heave,`) ends the line, no empty field.
/// An iterator, not a list: a row's fields are read without an allocation.
fn fields(line: &str, sep: Separator) -> Fields<'_> {
    match sep {
        Separator::Char(c) => {
            let line = line.trim_end();
            Fields::Byte {
                rest: Some(line.strip_suffix(c).unwrap_or(line)),
                // Every separator `dialect` picks is ASCII: one byte.
                sep: c as u8,
            }
        }
        Separator::Spaces => Fields::Spaces(line.split_whitespace()),
    }
}

/// The fields of one line, cleaned (see `fields`).
enum Fields<'a> {
    /// What is left after the fields read so far (None once the last one was read).
    Byte {
        rest: Option<&'a str>,
        sep: u8,
    },
    Spaces(std::str::SplitWhitespace<'a>),
}

impl<'a> Iterator for Fields<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        match self {
            Fields::Byte { rest, sep } => {
                let s = (*rest)?;
                // Splitting at an ASCII byte splits at a character boundary. Not
                // `str::split(char)`: the parse took 1.2x as long with it (`parse_csv`, paired).
                let field = match s.bytes().position(|b| b == *sep) {
                    Some(i) => {
                        *rest = Some(&s[i + 1..]);
                        &s[..i]
                    }
                    None => {
                        *rest = None;
                        s
                    }
                };
                Some(clean(field))
            }
            Fields::Spaces(words) => words.next().map(clean),
        }
    }
}

/// A field as a number; `decimal_comma` reads `0,25` as 0.25.
fn number(field: &str, decimal_comma: bool) -> Option<f64> {
    if let Ok(x) = field.parse::<f64>() {
        return Some(x);
    }
    if decimal_comma && field.contains(',') && field.len() <= 64 {
        let mut buf = [0u8; 64];
        for (b, c) in buf.iter_mut().zip(field.bytes()) {
            *b = if c == b',' { b'.' } else { c };
        }
        return std::str::from_utf8(&buf[..field.len()]).ok()?.parse().ok();
    }
    None
}

/// Parse CSV text into rows of width 7, 13 or 19 (s, m, the angle unit).
pub fn parse(text: &[u8], limits: &TrajectoryLimits, options: &CsvOptions) -> Result<CsvRows> {
    let text = std::str::from_utf8(text.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(text))
        .map_err(|e| Error::malformed("csv", format!("the CSV is not UTF-8 text: {e}")))?;
    if !text.contains(['\n', '\r']) {
        return Err(Error::malformed(
            "csv",
            "the CSV has no line breaks, so it cannot hold two samples; if it came through \
             curl, send it with --data-binary @file (curl -d strips the line breaks)",
        ));
    }
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .peekable();
    let Some(&(_, first)) = lines.peek() else {
        return Err(Error::invalid("csv", "the CSV has no rows"));
    };
    let (sep, decimal_comma) = dialect(first);
    let first_fields: Vec<&str> = fields(first, sep).collect();
    let headerless = first_fields
        .iter()
        .all(|f| number(f, decimal_comma).is_some());
    let mut warnings = Vec::new();
    let (map, width) = if headerless {
        positional(first_fields.len(), &mut warnings)?
    } else {
        lines.next();
        let names: Vec<String> = first_fields.iter().map(|s| s.to_string()).collect();
        named(&names, options, &mut warnings)?
    };
    let layout = Layout {
        sep,
        decimal_comma,
        map: &map,
        width,
    };
    let capacity = (text.len() / 8).min(limits.max_samples * width);
    let (rows, dropped) = body(lines, &layout, limits, options, capacity)?;
    if dropped > 0 {
        warnings.push(Warning::new(
            WarningKind::DuplicateTimesDropped,
            format!(
                "{dropped} {} repeated the time of the line before and {} dropped",
                if dropped == 1 { "line" } else { "lines" },
                if dropped == 1 { "was" } else { "were" }
            ),
        ));
    }
    let unitless_translations = map
        .iter()
        .flatten()
        .any(|c| (1..=3).contains(&c.slot) && !c.unit_given);
    Ok(CsvRows {
        rows,
        warnings,
        unitless_translations,
    })
}

/// How a file's lines are laid out: separator, decimal comma, columns, row width.
struct Layout<'a> {
    sep: Separator,
    decimal_comma: bool,
    map: &'a [Option<Column>],
    width: usize,
}

/// The data lines as rows, each checked here so that errors name the file's line; with
/// the number of repeated-time lines dropped.
fn body<'t>(
    mut lines: impl Iterator<Item = (usize, &'t str)>,
    layout: &Layout,
    limits: &TrajectoryLimits,
    options: &CsvOptions,
    capacity: usize,
) -> Result<(FlatRows, usize)> {
    let width = layout.width;
    let mut rows = FlatRows {
        width,
        data: Vec::with_capacity(capacity),
    };
    let mut row = [0.0; 19];
    let to_rad = options.angle_unit.to_rad();
    let ceilings = super::row_ceilings(width, to_rad);
    let mut last: Option<(f64, usize)> = None;
    let mut dropped = 0usize;
    while let Some((line, content)) = lines.next() {
        if rows.len() >= limits.max_samples {
            // The rest only counted (not parsed), so the answer names what was sent.
            let sent = rows.len() + 1 + lines.count();
            return Err(Error::TooLarge(FieldError::new(
                "csv",
                format!(
                    "{sent} samples is more than the limit of {}",
                    limits.max_samples
                ),
            )));
        }
        let (sep, comma) = (layout.sep, layout.decimal_comma);
        read_line(content, line, sep, comma, layout.map, &mut row)?;
        let r = &row[..width];
        super::check_row(r, 0, &ceilings).map_err(|e| at_line(e, line))?;
        if let Some((t, before)) = last
            && r[0] == t
        {
            match options.duplicate_times {
                DuplicateTimes::Drop => {
                    dropped += 1;
                    continue;
                }
                DuplicateTimes::Error => return Err(repeated(line, before, t)),
            }
        }
        if let Some((t, _)) = last {
            super::check_step(t, r[0], 0).map_err(|e| at_line(e, line))?;
            let before = &rows.data[rows.data.len() - width..];
            let angles = |r: &[f64]| [4, 5, 6].map(|j| r[j] * to_rad);
            super::check_angle_step(angles(before), angles(r), 0).map_err(|e| at_line(e, line))?;
        }
        last = Some((r[0], line));
        rows.data.extend_from_slice(r);
    }
    Ok((rows, dropped))
}

/// A row error (`rows[0][j]`) as the file's line (`csv.line[12].heave`), 1-based.
fn at_line(e: Error, line: usize) -> Error {
    e.map_fields(|f| {
        let slot = f
            .strip_prefix("rows[0][")
            .and_then(|r| r.strip_suffix(']'))
            .and_then(|j| j.parse::<usize>().ok());
        match slot {
            Some(j) => format!("csv.line[{line}].{}", slot_name(j)),
            None => format!("csv.line[{line}]"),
        }
    })
}

fn repeated(line: usize, before: usize, t: f64) -> Error {
    Error::invalid(
        format!("csv.line[{line}].t"),
        format!(
            "repeats the time {t} s of line {before} (a frame written twice?); send \
             duplicate_times=drop (on the CLI --duplicate-times drop) to drop repeated lines"
        ),
    )
}

/// One line's numbers into their slots of `row` (slots no column fills stay 0).
fn read_line(
    content: &str,
    line: usize,
    sep: Separator,
    decimal_comma: bool,
    map: &[Option<Column>],
    row: &mut [f64; 19],
) -> Result<()> {
    let mut count = 0;
    for (c, field) in fields(content, sep).enumerate() {
        count += 1;
        let Some(Some(col)) = map.get(c) else {
            continue;
        };
        let x = number(field, decimal_comma).ok_or_else(|| {
            Error::invalid(
                format!("csv.line[{line}].{}", slot_name(col.slot)),
                format!(
                    "'{}' is not a number",
                    crate::ground::error::truncate(field, 32)
                ),
            )
        })?;
        row[col.slot] = x * col.factor;
    }
    if count != map.len() {
        return Err(Error::invalid(
            format!("csv.line[{line}]"),
            format!("has {count} fields but the first line has {}", map.len()),
        ));
    }
    Ok(())
}

/// Columns without a header: t, the six poses, then rates and accelerations if there are
/// enough of them; the rest ignored.
fn positional(n: usize, warnings: &mut Vec<Warning>) -> Result<(Vec<Option<Column>>, usize)> {
    let width = match n {
        0..7 => {
            return Err(Error::invalid(
                "csv.line[1]",
                format!(
                    "without a header a row needs at least 7 numbers (t, surge, sway, heave, \
                     roll, pitch, yaw), this one has {n}; name the columns in a header row to \
                     give fewer"
                ),
            ));
        }
        7..13 => 7,
        13..19 => 13,
        _ => 19,
    };
    if n > width {
        warnings.push(Warning::new(
            WarningKind::ColumnsIgnored,
            format!(
                "the rows have {n} numbers and no header: columns {} to {n} were ignored",
                width + 1
            ),
        ));
    }
    let map = (0..n)
        .map(|c| {
            (c < width).then_some(Column {
                slot: c,
                factor: 1.0,
                unit_given: false,
            })
        })
        .collect();
    Ok((map, width))
}

/// Columns from a header: each name's slot and unit; unknown names ignored, missing DOF
/// taken as zero (both with a warning).
fn named(
    names: &[String],
    options: &CsvOptions,
    warnings: &mut Vec<Warning>,
) -> Result<(Vec<Option<Column>>, usize)> {
    let mut map = Vec::with_capacity(names.len());
    let mut seen = [false; 19];
    let mut unknown = Vec::new();
    for (c, name) in names.iter().enumerate() {
        let field = format!("csv.header[{c}]");
        let mapped = options
            .columns
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, t)| t.as_str());
        let col = match mapped {
            Some(t) if t.eq_ignore_ascii_case("ignore") => None,
            Some(t) => match column(t, options.angle_unit) {
                Ok(Some(c)) => Some(c),
                Ok(None) => {
                    return Err(Error::invalid(
                        "columns",
                        format!(
                            "'{name}' maps to '{t}', which is not a column (t, surge_mm, \
                             v_pitch_rad, ... or ignore)"
                        ),
                    ));
                }
                Err(r) => {
                    return Err(Error::invalid(
                        "columns",
                        format!("'{name}' maps to '{t}': {r}"),
                    ));
                }
            },
            None => match column(name, options.angle_unit) {
                Ok(Some(c)) => Some(c),
                Ok(None) => {
                    unknown.push(name.clone());
                    None
                }
                Err(r) => return Err(Error::invalid(&field, format!("column '{name}': {r}"))),
            },
        };
        if let Some(col) = col
            && std::mem::replace(&mut seen[col.slot], true)
        {
            return Err(Error::invalid(
                field,
                format!("column '{name}' is a second {}", slot_name(col.slot)),
            ));
        }
        map.push(col);
    }
    let width = complete(&seen, &unknown, warnings)?;
    if !unknown.is_empty() {
        warnings.push(Warning::new(
            WarningKind::ColumnsIgnored,
            format!(
                "columns not used: {} (map them with `columns` if they are motion{})",
                unknown.join(", "),
                suggestion(&unknown, false)
            ),
        ));
    }
    Ok((map, width))
}

/// The row width the named slots call for; missing time, rates or accelerations are
/// errors, missing poses zero with a warning.
fn complete(seen: &[bool; 19], unknown: &[String], warnings: &mut Vec<Warning>) -> Result<usize> {
    if !seen[1..7].iter().any(|&b| b) {
        return Err(Error::invalid(
            "csv.header",
            format!(
                "no motion columns found{}; columns are t, surge (x), sway (y), heave (z), \
                 roll (phi), pitch (theta), yaw (psi), with optional unit suffixes, or map them \
                 with `columns`{}",
                if unknown.is_empty() {
                    String::new()
                } else {
                    format!(" among {}", unknown.join(", "))
                },
                suggestion(unknown, !seen[0])
            ),
        ));
    }
    if !seen[0] {
        return Err(Error::invalid(
            "csv.header",
            format!(
                "the time column is missing (t, time, time_s or time_ms){}",
                suggestion(unknown, true)
            ),
        ));
    }
    let width = if seen[13..].iter().any(|&b| b) {
        19
    } else if seen[7..13].iter().any(|&b| b) {
        13
    } else {
        7
    };
    if let Some(s) = (7..width).find(|&s| !seen[s]) {
        return Err(Error::invalid(
            "csv.header",
            format!(
                "column '{}' is missing: give all six rates (and accelerations) or none",
                slot_name(s)
            ),
        ));
    }
    let missing: Vec<&str> = (1..7)
        .filter(|&s| !seen[s])
        .map(|s| DOF_NAMES[s - 1])
        .collect();
    if !missing.is_empty() {
        warnings.push(Warning::new(
            WarningKind::ColumnsMissing,
            format!("no {} column: taken as 0", missing.join(", ")),
        ));
    }
    Ok(width)
}

/// ", e.g. columns=Zeit:t,Hub:<dof>_<unit>" for the unmatched names (the first as the time
/// when that is missing); nothing when all matched.
fn suggestion(unknown: &[String], time_missing: bool) -> String {
    if unknown.is_empty() {
        return String::new();
    }
    let pairs: Vec<String> = unknown
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let target = if i == 0 && time_missing {
                "t"
            } else {
                "<dof>_<unit>"
            };
            format!("{n}:{target}")
        })
        .collect();
    format!(", e.g. columns={}", pairs.join(","))
}

/// `t`, `heave`, `v_heave`, `a_heave` for a slot.
fn slot_name(s: usize) -> String {
    match s {
        0 => "t".into(),
        1..7 => DOF_NAMES[s - 1].into(),
        7..13 => format!("v_{}", DOF_NAMES[s - 7]),
        _ => format!("a_{}", DOF_NAMES[s - 13]),
    }
}

/// The column a name denotes: `Ok(None)` for a name that is not one of ours, `Err` for one
/// that is but with a unit that does not fit.
fn column(name: &str, angle_unit: AngleUnit) -> std::result::Result<Option<Column>, String> {
    let name = with_unit_suffix(name);
    let (offset, rest) = match name.split_at_checked(2) {
        Some(("v_", r)) => (7, r),
        Some(("a_", r)) => (13, r),
        _ => (1, name.as_str()),
    };
    let (base, unit) = match rest.rsplit_once('_') {
        Some((b, u)) if UNITS.iter().any(|(n, ..)| *n == u) => (b, Some(u)),
        _ => (rest, None),
    };
    let Some(dof) = dof_index(base) else {
        return Ok(None);
    };
    let Some(dof) = dof else {
        // Time.
        if offset != 1 {
            return Ok(None);
        }
        return factor(unit, Kind::Time, angle_unit).map(|f| {
            Some(Column {
                slot: 0,
                factor: f,
                unit_given: unit.is_some(),
            })
        });
    };
    let kind = if dof >= 3 { Kind::Angle } else { Kind::Length };
    factor(unit, kind, angle_unit).map(|f| {
        Some(Column {
            slot: offset + dof,
            factor: f,
            unit_given: unit.is_some(),
        })
    })
}

/// A header name as our names write it: lower case, and a unit in brackets, parentheses
/// or after a slash as the suffix: `Time [s]` is `time_s`, `Heave (mm)` `heave_mm`,
/// `pitch/deg` `pitch_deg`, `v_heave [m/s]` `v_heave_m` (the `v_` and `a_` prefixes say
/// per s and per s^2, so `/s` and `/s^2` go).
fn with_unit_suffix(name: &str) -> String {
    let name = name.trim().to_ascii_lowercase();
    let bracket = name
        .rfind(['[', '('])
        .filter(|_| name.ends_with([']', ')']))
        .map(|open| (&name[..open], &name[open + 1..name.len() - 1]));
    let Some((base, unit)) = bracket.or_else(|| name.split_once('/')) else {
        return name;
    };
    let unit: String = unit.chars().filter(|c| !c.is_whitespace()).collect();
    let unit = ["/s^2", "/s2", "/s\u{b2}", "/s"]
        .iter()
        .find_map(|p| unit.strip_suffix(p))
        .unwrap_or(&unit);
    let unit = match unit {
        "\u{b0}" | "degree" | "degrees" => "deg",
        "sec" => "s",
        u => u,
    };
    let base = base.trim().replace([' ', '-'], "_");
    if unit.is_empty() {
        base
    } else {
        format!("{base}_{unit}")
    }
}

/// `Some(None)` for time, `Some(Some(k))` for DOF k, `None` for anything else.
fn dof_index(base: &str) -> Option<Option<usize>> {
    const ALIASES: [(&str, Option<usize>); 14] = [
        ("t", None),
        ("time", None),
        ("surge", Some(0)),
        ("x", Some(0)),
        ("sway", Some(1)),
        ("y", Some(1)),
        ("heave", Some(2)),
        ("z", Some(2)),
        ("roll", Some(3)),
        ("phi", Some(3)),
        ("pitch", Some(4)),
        ("theta", Some(4)),
        ("yaw", Some(5)),
        ("psi", Some(5)),
    ];
    ALIASES.iter().find(|(n, _)| *n == base).map(|(_, k)| *k)
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Time,
    Length,
    Angle,
}

/// Unit suffixes: name, what they measure, and their size in s, m or rad.
const UNITS: [(&str, Kind, f64); 7] = [
    ("s", Kind::Time, 1.0),
    ("ms", Kind::Time, 1e-3),
    ("m", Kind::Length, 1.0),
    ("mm", Kind::Length, 1e-3),
    ("cm", Kind::Length, 1e-2),
    ("deg", Kind::Angle, std::f64::consts::PI / 180.0),
    ("rad", Kind::Angle, 1.0),
];

/// The factor from a column's unit to s, m or the angle unit.
fn factor(
    unit: Option<&str>,
    kind: Kind,
    angle_unit: AngleUnit,
) -> std::result::Result<f64, String> {
    let Some(u) = unit else {
        return Ok(1.0);
    };
    let (_, k, size) = UNITS
        .iter()
        .find(|(n, ..)| *n == u)
        .expect("a known suffix");
    if *k != kind {
        let fits = UNITS
            .iter()
            .filter(|(_, k, _)| *k == kind)
            .map(|(n, ..)| format!("_{n}"))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(format!("the unit _{u} does not fit here; use {fits}"));
    }
    Ok(if kind == Kind::Angle {
        size / angle_unit.to_rad()
    } else {
        *size
    })
}

#[cfg(test)]
mod tests;
