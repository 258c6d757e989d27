//! Sample rows `[t, surge, sway, heave, roll, pitch, yaw, (6 rates), (6 accelerations)]`,
//! deserialized straight into one flat buffer: no allocation per row, and the row width is
//! checked as the rows arrive.

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};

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
        let mut rows = FlatRows {
            width: 0,
            data: Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 20) * 7),
        };
        while let Some(width) = seq.next_element_seed(RowSeed(&mut rows.data))? {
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
        let back = serde_json::to_string(&r).unwrap();
        assert_eq!(
            back,
            "[[0.0,1.0,2.0,3.0,4.0,5.0,6.0],[1.0,1.0,2.0,3.0,4.0,5.0,6.0]]"
        );
    }
}
