//! JSON as wetcell writes it, read back typed.
//!
//! JSON has no NaN: serde_json writes a non-finite `f64` as `null`. A
//! report keeps NaN where a number is undefined (a standard error from one
//! sample, a fit with no degree of freedom), so [`from_str`] reads a `null`
//! back as NaN wherever the type asks for a float, also inside arrays and
//! tuples, and as `None` where it asks for an `Option` (so `Some(NaN)`
//! comes back as `None`). Everything else is as strict as serde_json: a
//! missing or renamed field is an error, never a silent NaN.

use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};
use serde_json::Value;

/// Parse `text` as a `T`, with `null` read as NaN for floats.
pub fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, serde_json::Error> {
    let v: Value = serde_json::from_str(text)?;
    T::deserialize(Lenient(v))
}

/// A JSON value whose `null` is NaN to a float.
struct Lenient(Value);

impl<'de> IntoDeserializer<'de, serde_json::Error> for Lenient {
    type Deserializer = Self;
    fn into_deserializer(self) -> Self {
        self
    }
}

impl<'de> de::Deserializer<'de> for Lenient {
    type Error = serde_json::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Array(a) => {
                let mut seq = de::value::SeqDeserializer::new(a.into_iter().map(Lenient));
                let v = visitor.visit_seq(&mut seq)?;
                seq.end()?;
                Ok(v)
            }
            Value::Object(m) => {
                let mut map =
                    de::value::MapDeserializer::new(m.into_iter().map(|(k, v)| (k, Lenient(v))));
                let v = visitor.visit_map(&mut map)?;
                map.end()?;
                Ok(v)
            }
            other => other.deserialize_any(visitor),
        }
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        if self.0.is_null() {
            visitor.visit_f64(f64::NAN)
        } else {
            self.deserialize_any(visitor)
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        if self.0.is_null() {
            visitor.visit_f32(f32::NAN)
        } else {
            self.deserialize_any(visitor)
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        if self.0.is_null() {
            visitor.visit_none()
        } else {
            visitor.visit_some(self)
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::String(s) => visitor.visit_enum(s.into_deserializer()),
            other => other.deserialize_enum(name, variants, visitor),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char str string bytes
        byte_buf unit unit_struct seq tuple tuple_struct map struct
        identifier ignored_any
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Serialize, Deserialize)]
    struct Row {
        x: f64,
        pair: (f64, f64),
        ci: [f64; 2],
        maybe: Option<f64>,
        list: Vec<(f64, usize)>,
        name: String,
        inner: Option<Inner>,
    }

    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    struct Inner {
        y: f64,
    }

    /// NaN written as null comes back as NaN in fields, tuples, arrays and
    /// vectors; a None stays None; finite numbers come back bit for bit.
    #[test]
    fn nan_written_as_null_reads_back_as_nan() {
        let row = Row {
            x: f64::NAN,
            pair: (0.1, f64::NAN),
            ci: [f64::NAN, 2.5e-7],
            maybe: None,
            list: vec![(f64::NAN, 3), (1.0 / 3.0, 4)],
            name: "n".into(),
            inner: Some(Inner { y: f64::NAN }),
        };
        let text = serde_json::to_string(&row).unwrap();
        assert!(text.contains("\"x\":null"), "{text}");
        let back: Row = super::from_str(&text).unwrap();
        assert!(back.x.is_nan() && back.pair.1.is_nan() && back.ci[0].is_nan());
        assert_eq!(back.pair.0.to_bits(), 0.1f64.to_bits());
        assert_eq!(back.ci[1].to_bits(), 2.5e-7f64.to_bits());
        assert!(back.maybe.is_none());
        assert!(back.list[0].0.is_nan() && back.list[0].1 == 3);
        assert_eq!(back.list[1].0.to_bits(), (1.0f64 / 3.0).to_bits());
        assert!(back.inner.unwrap().y.is_nan());
    }

    /// A missing or renamed field is an error that names it, never a NaN.
    #[test]
    fn a_missing_field_is_an_error_that_names_it() {
        let text = r#"{"x": 1.0, "pair": [1, 2], "ci": [1, 2], "maybe": null,
                      "list": [], "nmae": "typo", "inner": null}"#;
        let err = super::from_str::<Row>(text).unwrap_err().to_string();
        assert!(err.contains("missing field `name`"), "{err}");
        let err = super::from_str::<Row>(r#"{"x": "one"}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("invalid type"), "{err}");
    }
}
