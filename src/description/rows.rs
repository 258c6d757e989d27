//! Sample rows `[t, surge, sway, heave, roll, pitch, yaw, (6 rates), (6 accelerations)]`,
//! deserialized straight into one flat buffer: no allocation per row, and the row width is
//! checked as the rows arrive.

use std::cell::Cell;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};

/// Bounds on the rows of one parse, applied as the rows arrive: a body past them stops at
/// the first row beyond, rather than after the whole parse has filled memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowBounds {
    pub max_rows: usize,
    /// Longest span from the first row's time to a later row's (s).
    pub max_duration_s: f64,
}

thread_local! {
    static BOUNDS: Cell<Option<RowBounds>> = const { Cell::new(None) };
    static BEYOND: Cell<bool> = const { Cell::new(false) };
}

/// Run `parse` with `bounds` on every `FlatRows` it reads on this thread; the flag says
/// whether it stopped because rows went past them (a 413, not a malformed body).
pub fn within_bounds<T>(bounds: RowBounds, parse: impl FnOnce() -> T) -> (T, bool) {
    let before = BOUNDS.with(|b| b.replace(Some(bounds)));
    BEYOND.with(|b| b.set(false));
    let out = parse();
    BOUNDS.with(|b| b.set(before));
    (out, BEYOND.with(|b| b.replace(false)))
}

/// The error of a row past the bounds, noted for `within_bounds`.
fn beyond<E: de::Error>(reason: String) -> E {
    BEYOND.with(|b| b.set(true));
    E::custom(reason)
}

/// Accepted row widths: poses only, poses + rates, poses + rates + accelerations.
pub const WIDTHS: [usize; 3] = [7, 13, 19];

/// Rows of equal width stored row-major in one vector.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlatRows {
    pub width: usize,
    pub data: Vec<f64>,
}

impl FlatRows {
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.width).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.width..(i + 1) * self.width]
    }
}

impl Serialize for FlatRows {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut seq = s.serialize_seq(Some(self.len()))?;
        for i in 0..self.len() {
            seq.serialize_element(self.row(i))?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for FlatRows {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(RowsVisitor)
    }
}

struct RowsVisitor;

impl<'de> Visitor<'de> for RowsVisitor {
    type Value = FlatRows;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an array of rows, each an array of 7, 13 or 19 numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<FlatRows, A::Error> {
        let bounds = BOUNDS.with(Cell::get);
        let max_rows = bounds.map_or(usize::MAX, |b| b.max_rows);
        let mut rows = FlatRows {
            width: 0,
            data: Vec::with_capacity(seq.size_hint().unwrap_or(0).min(max_rows).min(1 << 20) * 7),
        };
        let mut count = 0usize;
        while let Some(width) = seq.next_element_seed(RowSeed(&mut rows.data))? {
            count += 1;
            if count > max_rows {
                // The rest only skipped (nothing kept), so the answer names what was sent.
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    count += 1;
                }
                return Err(beyond(format!(
                    "{count} samples is more than the limit of {max_rows}"
                )));
            }

            if rows.width == 0 {
                if !WIDTHS.contains(&width) {
                    return Err(de::Error::custom(format!(
                        "a row has {width} numbers; rows take 7 [t, surge, sway, heave, roll, \
                         pitch, yaw], 13 (with the 6 rates) or 19 (with rates and accelerations)"
                    )));
                }
                rows.width = width;
            } else if width != rows.width {
                return Err(de::Error::custom(format!(
                    "this row has {width} numbers but the first row has {}; all rows must \
                     have the same width",
                    rows.width
                )));
            }
            // Widths are 7 or more here: each row starts with its time.
            if let Some(b) = bounds {
                let (t0, t) = (rows.data[0], rows.data[rows.data.len() - width]);
                if t - t0 > b.max_duration_s {
                    return Err(beyond(format!(
                        "the samples span more than the limit of {} s (row {} is at t = {t} s)",
                        b.max_duration_s,
                        count - 1
                    )));
                }
            }
        }
        Ok(rows)
    }
}

/// Appends one row's numbers to the buffer and yields how many there were.
struct RowSeed<'a>(&'a mut Vec<f64>);

impl<'de> de::DeserializeSeed<'de> for RowSeed<'_> {
    type Value = usize;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for RowSeed<'_> {
    type Value = usize;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a row: an array of numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<usize, A::Error> {
        let mut n = 0;
        while let Some(x) = seq.next_element::<f64>()? {
            n += 1;
            if n > WIDTHS[2] {
                return Err(de::Error::custom("a row has more than 19 numbers"));
            }
            self.0.push(x);
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_checks_width() {
        let r: FlatRows = serde_json::from_str("[[0,1,2,3,4,5,6],[1,1,2,3,4,5,6]]").unwrap();
        assert_eq!((r.width, r.len()), (7, 2));
        assert_eq!(r.row(1)[0], 1.0);
        assert!(serde_json::from_str::<FlatRows>("[[0,1,2]]").is_err());
        assert!(
            serde_json::from_str::<FlatRows>("[[0,1,2,3,4,5,6],[0,1,2,3,4,5,6,7,8,9,10,11,12]]")
                .is_err()
        );
        let bounds = RowBounds {
            max_rows: 2,
            max_duration_s: 10.0,
        };
        let three = "[[0,1,2,3,4,5,6],[1,1,2,3,4,5,6],[2,1,2,3,4,5,6]]";
        let (r3, beyond) = within_bounds(bounds, || serde_json::from_str::<FlatRows>(three));
        assert!(
            beyond
                && r3
                    .unwrap_err()
                    .to_string()
                    .contains("3 samples is more than the limit of 2")
        );
        let long = "[[0,1,2,3,4,5,6],[11,1,2,3,4,5,6]]";
        let (r2, beyond) = within_bounds(bounds, || serde_json::from_str::<FlatRows>(long));
        assert!(beyond && r2.unwrap_err().to_string().contains("10 s"));
        let (ok, beyond) = within_bounds(bounds, || {
            serde_json::from_str::<FlatRows>(long[..].replace("11", "9").as_str())
        });
        assert!(ok.is_ok() && !beyond);
        let (bad, beyond) = within_bounds(bounds, || serde_json::from_str::<FlatRows>("[[0,1]]"));
        assert!(bad.is_err() && !beyond, "malformed, not too large");
        assert!(
            serde_json::from_str::<FlatRows>(three).is_ok(),
            "no bounds outside the scope"
        );
        let back = serde_json::to_string(&r).unwrap();
        assert_eq!(
            back,
            "[[0.0,1.0,2.0,3.0,4.0,5.0,6.0],[1.0,1.0,2.0,3.0,4.0,5.0,6.0]]"
        );
    }
}
