//! `summary.json`'s numbers: JSON has no number for an infinity or NaN, and serde_json writes all
//! three as `null`. A statistic that is undefined for the data (scipy's nan) stays `null`, as
//! the report documents; +∞ and −∞ (an F with no variance within groups, a t with no variance
//! of the differences) are written as the strings `"inf"` and `"-inf"`, as the CSV tables spell
//! them, so that a reader can tell an infinite statistic from an undefined one.
//!
//! Done by wrapping the serializer rather than every `f64` field of the analyses (a new field
//! would be missed): [`to_value`] hands serde_json's value serializer to the analyses through
//! an adaptor that changes only how a non-finite float is written.

use serde::ser::{
    Serialize, SerializeMap, SerializeSeq, SerializeStruct, SerializeStructVariant, SerializeTuple, SerializeTupleStruct, SerializeTupleVariant, Serializer,
};

/// `value` as a JSON value, with +∞ and −∞ as `"inf"` and `"-inf"`, and NaN as `null`.
pub fn to_value<T: Serialize + ?Sized>(value: &T) -> Result<serde_json::Value, serde_json::Error> {
    value.serialize(Keep(serde_json::value::Serializer))
}

/// A value serialized through [`Keep`].
struct Finite<'a, T: ?Sized>(&'a T);

impl<T: Serialize + ?Sized> Serialize for Finite<'_, T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(Keep(serializer))
    }
}

/// A serializer (or one of its compound serializers) that writes infinities as strings and
/// hands everything else to the one it wraps, its parts wrapped again.
struct Keep<S>(S);

fn float<S: Serializer>(s: S, v: f64) -> Result<S::Ok, S::Error> {
    if v == f64::INFINITY {
        s.serialize_str("inf")
    } else if v == f64::NEG_INFINITY {
        s.serialize_str("-inf")
    } else {
        s.serialize_f64(v)
    }
}

impl<S: Serializer> Serializer for Keep<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Keep<S::SerializeSeq>;
    type SerializeTuple = Keep<S::SerializeTuple>;
    type SerializeTupleStruct = Keep<S::SerializeTupleStruct>;
    type SerializeTupleVariant = Keep<S::SerializeTupleVariant>;
    type SerializeMap = Keep<S::SerializeMap>;
    type SerializeStruct = Keep<S::SerializeStruct>;
    type SerializeStructVariant = Keep<S::SerializeStructVariant>;

    fn serialize_f64(self, v: f64) -> Result<S::Ok, S::Error> {
        float(self.0, v)
    }
    fn serialize_f32(self, v: f32) -> Result<S::Ok, S::Error> {
        if v.is_infinite() {
            float(self.0, f64::from(v))
        } else {
            self.0.serialize_f32(v)
        }
    }

    fn serialize_bool(self, v: bool) -> Result<S::Ok, S::Error> {
        self.0.serialize_bool(v)
    }
    fn serialize_i8(self, v: i8) -> Result<S::Ok, S::Error> {
        self.0.serialize_i8(v)
    }
    fn serialize_i16(self, v: i16) -> Result<S::Ok, S::Error> {
        self.0.serialize_i16(v)
    }
    fn serialize_i32(self, v: i32) -> Result<S::Ok, S::Error> {
        self.0.serialize_i32(v)
    }
    fn serialize_i64(self, v: i64) -> Result<S::Ok, S::Error> {
        self.0.serialize_i64(v)
    }
    fn serialize_i128(self, v: i128) -> Result<S::Ok, S::Error> {
        self.0.serialize_i128(v)
    }
    fn serialize_u8(self, v: u8) -> Result<S::Ok, S::Error> {
        self.0.serialize_u8(v)
    }
    fn serialize_u16(self, v: u16) -> Result<S::Ok, S::Error> {
        self.0.serialize_u16(v)
    }
    fn serialize_u32(self, v: u32) -> Result<S::Ok, S::Error> {
        self.0.serialize_u32(v)
    }
    fn serialize_u64(self, v: u64) -> Result<S::Ok, S::Error> {
        self.0.serialize_u64(v)
    }
    fn serialize_u128(self, v: u128) -> Result<S::Ok, S::Error> {
        self.0.serialize_u128(v)
    }
    fn serialize_char(self, v: char) -> Result<S::Ok, S::Error> {
        self.0.serialize_char(v)
    }
    fn serialize_str(self, v: &str) -> Result<S::Ok, S::Error> {
        self.0.serialize_str(v)
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<S::Ok, S::Error> {
        self.0.serialize_bytes(v)
    }
    fn serialize_none(self) -> Result<S::Ok, S::Error> {
        self.0.serialize_none()
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<S::Ok, S::Error> {
        self.0.serialize_some(&Finite(value))
    }
    fn serialize_unit(self) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit()
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit_struct(name)
    }
    fn serialize_unit_variant(self, name: &'static str, index: u32, variant: &'static str) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit_variant(name, index, variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, name: &'static str, value: &T) -> Result<S::Ok, S::Error> {
        self.0.serialize_newtype_struct(name, &Finite(value))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(self, name: &'static str, index: u32, variant: &'static str, value: &T) -> Result<S::Ok, S::Error> {
        self.0.serialize_newtype_variant(name, index, variant, &Finite(value))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self::SerializeSeq, S::Error> {
        self.0.serialize_seq(len).map(Keep)
    }
    fn serialize_tuple(self, len: usize) -> Result<Self::SerializeTuple, S::Error> {
        self.0.serialize_tuple(len).map(Keep)
    }
    fn serialize_tuple_struct(self, name: &'static str, len: usize) -> Result<Self::SerializeTupleStruct, S::Error> {
        self.0.serialize_tuple_struct(name, len).map(Keep)
    }
    fn serialize_tuple_variant(self, name: &'static str, index: u32, variant: &'static str, len: usize) -> Result<Self::SerializeTupleVariant, S::Error> {
        self.0.serialize_tuple_variant(name, index, variant, len).map(Keep)
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Self::SerializeMap, S::Error> {
        self.0.serialize_map(len).map(Keep)
    }
    fn serialize_struct(self, name: &'static str, len: usize) -> Result<Self::SerializeStruct, S::Error> {
        self.0.serialize_struct(name, len).map(Keep)
    }
    fn serialize_struct_variant(self, name: &'static str, index: u32, variant: &'static str, len: usize) -> Result<Self::SerializeStructVariant, S::Error> {
        self.0.serialize_struct_variant(name, index, variant, len).map(Keep)
    }
    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// The compound serializers: each element or field wrapped again, the rest handed on.
macro_rules! keep_elements {
    ($($trait:ident::$method:ident),*) => {$(
        impl<S: $trait> $trait for Keep<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), S::Error> {
                self.0.$method(&Finite(value))
            }
            fn end(self) -> Result<S::Ok, S::Error> {
                self.0.end()
            }
        }
    )*};
}

macro_rules! keep_fields {
    ($($trait:ident),*) => {$(
        impl<S: $trait> $trait for Keep<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, value: &T) -> Result<(), S::Error> {
                self.0.serialize_field(key, &Finite(value))
            }
            fn skip_field(&mut self, key: &'static str) -> Result<(), S::Error> {
                self.0.skip_field(key)
            }
            fn end(self) -> Result<S::Ok, S::Error> {
                self.0.end()
            }
        }
    )*};
}

keep_elements!(SerializeSeq::serialize_element, SerializeTuple::serialize_element, SerializeTupleStruct::serialize_field, SerializeTupleVariant::serialize_field);
keep_fields!(SerializeStruct, SerializeStructVariant);

impl<S: SerializeMap> SerializeMap for Keep<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), S::Error> {
        self.0.serialize_key(&Finite(key))
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), S::Error> {
        self.0.serialize_value(&Finite(value))
    }
    fn end(self) -> Result<S::Ok, S::Error> {
        self.0.end()
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use serde::Serialize;
    use serde_json::json;

    #[derive(Serialize)]
    struct Test {
        f: f64,
        p: f64,
        df: (f64, f64),
    }

    #[derive(Serialize)]
    enum Outcome {
        Ran(Test),
        Pair(f32, f64),
        Undefined { why: String, value: Option<f64> },
    }

    #[derive(Serialize)]
    struct Wrapped(f64);

    #[test]
    fn infinities_are_strings_nan_is_null_and_everything_else_is_as_serde_json_writes_it() {
        let mut map = BTreeMap::new();
        map.insert("a", vec![Some(f64::INFINITY), None, Some(1.5), Some(f64::NAN)]);
        let value = (
            Test { f: f64::INFINITY, p: 0.0, df: (3.0, f64::NEG_INFINITY) },
            vec![Outcome::Ran(Test { f: 1.51, p: 0.26, df: (3.0, 12.0) }), Outcome::Pair(f32::NEG_INFINITY, f64::NAN), Outcome::Undefined { why: "n < 2".into(), value: Some(f64::INFINITY) }],
            map,
            Wrapped(f64::NEG_INFINITY),
            [f32::INFINITY, 0.25],
            ("text", 7u8, -3i64, true, ()),
        );
        let got = super::to_value(&value).unwrap();
        let want = json!([
            {"f": "inf", "p": 0.0, "df": [3.0, "-inf"]},
            [{"Ran": {"f": 1.51, "p": 0.26, "df": [3.0, 12.0]}}, {"Pair": ["-inf", null]}, {"Undefined": {"why": "n < 2", "value": "inf"}}],
            {"a": ["inf", null, 1.5, null]},
            "-inf",
            ["inf", 0.25],
            ["text", 7, -3, true, null],
        ]);
        assert_eq!(got, want);
        // Finite values are exactly serde_json's (the same numbers, bit for bit).
        let finite = (1.0f64 / 3.0, vec![0.1f64, 1e-300, -2.5e300], 0.1f32);
        assert_eq!(super::to_value(&finite).unwrap(), serde_json::to_value(finite).unwrap());
    }
}
