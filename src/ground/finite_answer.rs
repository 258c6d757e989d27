//! The last guard before an answer leaves: the path of the first non-finite number in what
//! is about to be serialized. serde_json writes NaN and infinities as `null`, which the
//! published schema does not allow where it says number, and which a caller would read as
//! "no value" rather than "not computable". The check's own monitors turn non-finite
//! quantities into violations; this guard catches whatever else could slip through.

use std::fmt;

use serde::ser::{self, Serialize};

/// The JSON path (`results[0].legs[2].force_n`) of the first NaN or infinity in `value`.
pub fn first_non_finite<T: Serialize + ?Sized>(value: &T) -> Option<String> {
    let mut f = Finder::default();
    match value.serialize(&mut f) {
        Err(Found) => Some(f.path()),
        Ok(()) => None,
    }
}

/// One step of a path.
#[derive(Debug, Clone)]
enum Seg {
    Field(&'static str),
    Key(String),
    Index(usize),
}

#[derive(Debug, Default)]
struct Finder {
    path: Vec<Seg>,
    /// Per open sequence, the index of its next element.
    next: Vec<usize>,
}

impl Finder {
    fn path(&self) -> String {
        let mut out = String::new();
        for s in &self.path {
            match s {
                Seg::Field(n) => push_name(&mut out, n),
                Seg::Key(k) => push_name(&mut out, k),
                Seg::Index(i) => out.push_str(&format!("[{i}]")),
            }
        }
        out
    }

    fn float(&mut self, v: f64) -> Result<(), Found> {
        if v.is_finite() { Ok(()) } else { Err(Found) }
    }

    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        let i = self.next.last_mut().expect("inside a sequence");
        self.path.push(Seg::Index(*i));
        *i += 1;
        value.serialize(&mut *self)?;
        self.path.pop();
        Ok(())
    }

    fn field<T: Serialize + ?Sized>(&mut self, seg: Seg, value: &T) -> Result<(), Found> {
        self.path.push(seg);
        value.serialize(&mut *self)?;
        self.path.pop();
        Ok(())
    }

    fn open(&mut self) -> Result<&mut Self, Found> {
        self.next.push(0);
        Ok(self)
    }

    fn close(&mut self) -> Result<(), Found> {
        self.next.pop();
        Ok(())
    }
}

fn push_name(out: &mut String, name: &str) {
    if !out.is_empty() {
        out.push('.');
    }
    out.push_str(name);
}

/// Stops the walk at the first non-finite number (the path is left in place).
#[derive(Debug)]
struct Found;

impl fmt::Display for Found {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("non-finite number")
    }
}

impl std::error::Error for Found {}

impl ser::Error for Found {
    fn custom<T: fmt::Display>(_: T) -> Self {
        Found
    }
}

type R = Result<(), Found>;

impl ser::Serializer for &mut Finder {
    type Ok = ();
    type Error = Found;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    fn serialize_f64(self, v: f64) -> R {
        self.float(v)
    }
    fn serialize_f32(self, v: f32) -> R {
        self.float(v.into())
    }
    fn serialize_bool(self, _: bool) -> R {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> R {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> R {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> R {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> R {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> R {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> R {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> R {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> R {
        Ok(())
    }
    fn serialize_char(self, _: char) -> R {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> R {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> R {
        Ok(())
    }
    fn serialize_none(self) -> R {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R {
        v.serialize(self)
    }
    fn serialize_unit(self) -> R {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> R {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> R {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> R {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> R {
        self.field(Seg::Field(variant), v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self, Found> {
        self.open()
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, Found> {
        self.open()
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, Found> {
        self.open()
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, Found> {
        self.open()
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self, Found> {
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Found> {
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, Found> {
        Ok(self)
    }
}

impl ser::SerializeSeq for &mut Finder {
    type Ok = ();
    type Error = Found;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        self.close()
    }
}

impl ser::SerializeTuple for &mut Finder {
    type Ok = ();
    type Error = Found;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        self.close()
    }
}

impl ser::SerializeTupleStruct for &mut Finder {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        self.close()
    }
}

impl ser::SerializeTupleVariant for &mut Finder {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        self.close()
    }
}

impl ser::SerializeMap for &mut Finder {
    type Ok = ();
    type Error = Found;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> R {
        // Keys are names (strings) in every answer; remember it for the value's path.
        let name = match serde_json::to_value(key) {
            Ok(serde_json::Value::String(s)) => s,
            _ => "?".to_string(),
        };
        self.path.push(Seg::Key(name));
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        v.serialize(&mut **self)?;
        self.path.pop();
        Ok(())
    }
    fn end(self) -> R {
        Ok(())
    }
}

impl ser::SerializeStruct for &mut Finder {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, name: &'static str, v: &T) -> R {
        self.field(Seg::Field(name), v)
    }
    fn end(self) -> R {
        Ok(())
    }
}

impl ser::SerializeStructVariant for &mut Finder {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, name: &'static str, v: &T) -> R {
        self.field(Seg::Field(name), v)
    }
    fn end(self) -> R {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Leg {
        name: String,
        force_n: f64,
    }

    #[derive(Serialize)]
    struct Answer {
        results: Vec<Vec<Leg>>,
        #[serde(flatten)]
        extra: BTreeMap<String, [f64; 2]>,
    }

    #[test]
    fn names_the_path_of_the_first_non_finite_number() {
        let leg = |f: f64| Leg {
            name: "L1".into(),
            force_n: f,
        };
        let mut a = Answer {
            results: vec![vec![leg(1.0)], vec![leg(2.0), leg(3.0)]],
            extra: BTreeMap::from([("range".to_string(), [0.0, 1.0])]),
        };
        assert_eq!(first_non_finite(&a), None);
        a.results[1][1].force_n = f64::NAN;
        assert_eq!(
            first_non_finite(&a).as_deref(),
            Some("results[1][1].force_n")
        );
        a.results[1][1].force_n = 0.0;
        a.extra.insert("span".into(), [0.0, f64::NEG_INFINITY]);
        assert_eq!(first_non_finite(&a).as_deref(), Some("span[1]"));
        assert_eq!(first_non_finite(&Some(f64::INFINITY)).as_deref(), Some(""));
    }
}
