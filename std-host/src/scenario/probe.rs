//! A second reading of a TOML document whose errors are data: the document as a
//! [`toml::Value`] is fed to the schema type through a deserializer generic in its error
//! type, so serde's error constructors (`missing_field`, `invalid_type`, ...) reach a
//! [`ProbeError`] that keeps what they were given. With serde_path_to_error's key path this
//! says where a structure error is and what it is about, without reading any message.

use serde::de::value::{MapDeserializer, SeqDeserializer};
use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// What a structure error is about, as serde's error constructors said it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum ErrorKind {
    /// A required key is absent from the table at the error's path (the key's name).
    Missing(&'static str),
    /// The value at the error's path has the wrong type or is out of the type's range.
    Value,
    /// Anything else (an unknown key or variant, a wrong length, a custom check).
    Other,
}

/// An error of the probe: its kind and serde's text for it (the text toml's own error
/// would hold for the same constructor call).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct ProbeError {
    pub kind: ErrorKind,
    pub message: String,
}

impl ProbeError {
    fn new(kind: ErrorKind, text: de::value::Error) -> Self {
        ProbeError {
            kind,
            message: text.to_string(),
        }
    }
}

impl fmt::Display for ProbeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ProbeError {}

impl de::Error for ProbeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        ProbeError::new(ErrorKind::Other, de::value::Error::custom(msg))
    }
    fn invalid_type(unexp: de::Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        ProbeError::new(ErrorKind::Value, de::value::Error::invalid_type(unexp, exp))
    }
    fn invalid_value(unexp: de::Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        ProbeError::new(
            ErrorKind::Value,
            de::value::Error::invalid_value(unexp, exp),
        )
    }
    fn missing_field(field: &'static str) -> Self {
        let text = de::value::Error::missing_field(field);
        ProbeError::new(ErrorKind::Missing(field), text)
    }
}

/// The first error met reading `value` as `T`: its key path (as serde_path_to_error writes
/// it) and the error. `None` if it reads without error.
pub(super) fn probe<T: DeserializeOwned>(value: toml::Value) -> Option<(String, ProbeError)> {
    match serde_path_to_error::deserialize::<_, T>(ValueDe::new(value)) {
        Ok(_) => None,
        Err(e) => Some((e.path().to_string(), e.into_inner())),
    }
}

/// A [`toml::Value`] as a deserializer with error type `E`.
struct ValueDe<E> {
    value: toml::Value,
    error: PhantomData<E>,
}

impl<E> ValueDe<E> {
    fn new(value: toml::Value) -> Self {
        ValueDe {
            value,
            error: PhantomData,
        }
    }
}

impl<'de, E: de::Error> IntoDeserializer<'de, E> for ValueDe<E> {
    type Deserializer = Self;
    fn into_deserializer(self) -> Self {
        self
    }
}

impl<'de, E: de::Error> de::Deserializer<'de> for ValueDe<E> {
    type Error = E;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, E> {
        use toml::Value as T;
        match self.value {
            T::String(s) => visitor.visit_string(s),
            T::Integer(i) => visitor.visit_i64(i),
            T::Float(f) => visitor.visit_f64(f),
            T::Boolean(b) => visitor.visit_bool(b),
            T::Datetime(d) => visitor.visit_string(d.to_string()),
            T::Array(a) => {
                let mut seq = SeqDeserializer::new(a.into_iter().map(ValueDe::new));
                let v = visitor.visit_seq(&mut seq)?;
                seq.end()?;
                Ok(v)
            }
            T::Table(t) => {
                let mut map =
                    MapDeserializer::new(t.into_iter().map(|(k, v)| (k, ValueDe::new(v))));
                let v = visitor.visit_map(&mut map)?;
                map.end()?;
                Ok(v)
            }
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, E> {
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, E> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, E> {
        match self.value {
            toml::Value::String(s) => visitor.visit_enum(s.into_deserializer()),
            toml::Value::Table(t) => {
                let map = MapDeserializer::new(t.into_iter().map(|(k, v)| (k, ValueDe::new(v))));
                visitor.visit_enum(de::value::MapAccessDeserializer::new(map))
            }
            other => ValueDe::new(other).deserialize_any(visitor),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, E> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct seq tuple tuple_struct map struct identifier
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)] // read only for its errors
    struct Outer {
        inner: Inner,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        a: f64,
        #[serde(default)]
        b: Vec<u32>,
    }

    fn first_error(src: &str) -> (String, ProbeError) {
        probe::<Outer>(toml::from_str(src).unwrap()).unwrap()
    }

    #[test]
    fn a_missing_key_is_named_as_data() {
        let (path, e) = first_error("[inner]\nb = [1]\n");
        assert_eq!((path.as_str(), e.kind), ("inner", ErrorKind::Missing("a")));
        assert_eq!(e.message, "missing field `a`");
    }

    #[test]
    fn a_bad_value_keeps_its_path_and_serdes_text() {
        let (path, e) = first_error("[inner]\na = 1.0\nb = [1, \"x\"]\n");
        assert_eq!((path.as_str(), e.kind), ("inner.b[1]", ErrorKind::Value));
        assert_eq!(e.message, "invalid type: string \"x\", expected u32");
        let (path, e) = first_error("[inner]\na = 1.0\nc = 2\n");
        assert_eq!((path.as_str(), e.kind), ("inner.c", ErrorKind::Other));
        assert!(first_error_free("[inner]\na = 2\n"));
    }

    fn first_error_free(src: &str) -> bool {
        probe::<Outer>(toml::from_str(src).unwrap()).is_none()
    }
}
