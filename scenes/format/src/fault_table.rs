//! One `[[faults]]` table read as a serde enum: `kind` names the variant, the other fields
//! are its fields, and every error says which field it is about.
//!
//! serde's own tagged enums buffer the table and lose which field failed, and `flatten`
//! does not combine with `deny_unknown_fields`; this deserializer keeps both.

use serde::de::{self, DeserializeSeed, EnumAccess, IntoDeserializer, MapAccess, VariantAccess, Visitor};

/// One fault's table without `kind`, `start` and `end`: what its variant reads.
pub(super) struct FaultTable<'a> {
    /// The `kind` field: the variant.
    pub kind: &'a str,
    /// Every other field, in the table's order.
    pub fields: Vec<(&'a str, &'a toml::Value)>,
}

/// Why a table is not a fault, by field.
#[derive(Debug)]
pub(super) enum TableError {
    /// `kind` names no variant; `known` are the names.
    UnknownKind { known: &'static [&'static str] },
    /// `field` is not one the kind takes; `takes` are the ones it does.
    NotTaken {
        field: String,
        takes: &'static [&'static str],
    },
    /// The kind needs `field`.
    Missing { field: &'static str },
    /// `field`'s value is wrong: `message` says how.
    Value { field: String, message: String },
    /// Anything else (a variant this reader cannot fill).
    Other(String),
}

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

impl std::error::Error for TableError {}

impl de::Error for TableError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Self::Other(msg.to_string())
    }

    fn unknown_variant(_: &str, known: &'static [&'static str]) -> Self {
        Self::UnknownKind { known }
    }

    fn unknown_field(field: &str, takes: &'static [&'static str]) -> Self {
        Self::NotTaken {
            field: field.to_string(),
            takes,
        }
    }

    fn missing_field(field: &'static str) -> Self {
        Self::Missing { field }
    }
}

impl<'de> de::Deserializer<'de> for FaultTable<'_> {
    type Error = TableError;

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, TableError> {
        visitor.visit_enum(self)
    }

    fn deserialize_any<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, TableError> {
        Err(de::Error::custom(
            "a fault table reads only into an enum of fault kinds",
        ))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct identifier
        ignored_any
    }
}

impl<'de> EnumAccess<'de> for FaultTable<'_> {
    type Error = TableError;
    type Variant = Self;

    fn variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<(S::Value, Self), TableError> {
        let variant = seed.deserialize(self.kind.into_deserializer())?;
        Ok((variant, self))
    }
}

impl<'de> VariantAccess<'de> for FaultTable<'_> {
    type Error = TableError;

    fn unit_variant(self) -> Result<(), TableError> {
        match self.fields.first() {
            Some((field, _)) => Err(de::Error::unknown_field(field, &[])),
            None => Ok(()),
        }
    }

    fn newtype_variant_seed<S: DeserializeSeed<'de>>(self, _seed: S) -> Result<S::Value, TableError> {
        Err(de::Error::custom("fault kinds have named fields"))
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, _visitor: V) -> Result<V::Value, TableError> {
        Err(de::Error::custom("fault kinds have named fields"))
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, TableError> {
        visitor.visit_map(Fields {
            rest: self.fields.into_iter(),
            value: None,
        })
    }
}

/// The fields of a struct variant, one key and value at a time.
struct Fields<'a> {
    rest: std::vec::IntoIter<(&'a str, &'a toml::Value)>,
    /// The value of the key just read, with the key.
    value: Option<(&'a str, &'a toml::Value)>,
}

impl<'de> MapAccess<'de> for Fields<'_> {
    type Error = TableError;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, TableError> {
        let Some((key, value)) = self.rest.next() else {
            return Ok(None);
        };
        self.value = Some((key, value));
        seed.deserialize(key.into_deserializer()).map(Some)
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, TableError> {
        let (key, value) = self
            .value
            .take()
            .ok_or_else(|| de::Error::custom("a value asked for before its key"))?;
        seed.deserialize(value.clone()).map_err(|e| TableError::Value {
            field: key.to_string(),
            message: e.message().to_string(),
        })
    }
}
