//! Deserialisation of `{"type": ..., ...}` objects with full JSON paths in errors.
//!
//! serde's internally tagged enums buffer their content, which hides the path inside the variant
//! from `serde_path_to_error` (an error would read `shapes[2].bsdf: invalid type` instead of
//! `shapes[2].bsdf.alpha: invalid type`). So tagged objects are read as a JSON map, the `type` is
//! taken out, and the rest is deserialised into the variant's struct with its own path tracker;
//! the inner path travels inside the error message (between [`MARK`]s) and [`split_path`] joins
//! it to the outer path when the error is reported.
//!
//! Types whose variants share fields (every shape has `to_world`, `flip_normals`, `bsdf`,
//! `emitter`) declare those once, in a struct of their own, and [`tagged_common!`](crate::tagged_common) reads each
//! object into that struct and the variant's ([`split_variant`]), with the errors a single
//! `deny_unknown_fields` struct would give.
//!
//! Structs are read from JSON objects only ([`ObjectFields`], [`object_only!`](crate::object_only)).

use serde::de::Error as _;
use serde_json::{Map, Value};

/// Separates a nested JSON path from the message in a custom serde error.
pub const MARK: char = '\u{1}';

/// Encode an inner path and message as one serde error message.
pub fn nested_message(path: &str, msg: &str) -> String {
    format!("{MARK}{path}{MARK}{msg}")
}

/// Join an outer JSON path with an inner one (`shapes[2]` + `bsdf.alpha`).
pub fn join_path(outer: &str, inner: &str) -> String {
    if outer.is_empty() || outer == "." {
        inner.to_string()
    } else if inner.is_empty() || inner == "." {
        outer.to_string()
    } else if inner.starts_with('[') {
        format!("{outer}{inner}")
    } else {
        format!("{outer}.{inner}")
    }
}

/// Decode the path/message pairs nested by [`nested_message`] into one path and the message.
/// serde may append " at line L column C" to a custom message; that suffix is kept.
pub fn split_path(outer: &str, msg: &str) -> (String, String) {
    let mut path = outer.to_string();
    let mut rest = msg;
    while let Some(stripped) = rest.strip_prefix(MARK) {
        match stripped.find(MARK) {
            Some(end) => {
                path = join_path(&path, &stripped[..end]);
                rest = &stripped[end + 1..];
            }
            None => break,
        }
    }
    (path, rest.to_string())
}

/// Read a JSON object and take out its `type` string. `what` names the kind ("bsdf", "shape").
pub fn take_type<'de, D: serde::Deserializer<'de>>(
    d: D,
    what: &str,
) -> Result<(String, Value), D::Error> {
    // Errors here (JSON syntax, or not an object) pass through unchanged, so that a syntax
    // error is still reported as one.
    let mut map: Map<String, Value> = serde::Deserialize::deserialize(d)?;
    let ty = match map.remove("type") {
        Some(Value::String(s)) => s,
        Some(other) => {
            return Err(D::Error::custom(nested_message(
                "type",
                &format!("expected a string, got {other}"),
            )));
        }
        None => {
            return Err(D::Error::custom(format!(
                "missing field `type` for this {what}"
            )));
        }
    };
    Ok((ty, Value::Object(map)))
}

/// Deserialise the rest of a tagged object into `T`, keeping the inner path in the error.
pub fn variant<'de, T: serde::de::DeserializeOwned, E: serde::de::Error>(v: Value) -> Result<T, E> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let path = e.path().to_string();
        E::custom(nested_message(&path, &e.into_inner().to_string()))
    })
}

/// Deserialise the fields of a tagged object (its `type` taken out) into the part every variant
/// shares, `C`, and the variant's own part, `K`, exactly as if they were one
/// `deny_unknown_fields` struct with `K`'s fields then `C`'s. (`#[serde(flatten)]` would do the
/// split but hides the JSON path of errors inside the parts and cannot deny unknown fields.)
///
/// Each key goes to the part that declares it. Of the errors, the one serde reports for the
/// single struct is kept: the first key, in map order, that is unknown (the message lists both
/// parts' fields) or whose value fails; else the first missing field, `K`'s before `C`'s.
pub fn split_variant<C, K, E>(rest: Value) -> Result<(C, K), E>
where
    C: serde::de::DeserializeOwned,
    K: serde::de::DeserializeOwned,
    E: serde::de::Error,
{
    let Value::Object(map) = rest else {
        return Err(E::custom("expected an object"));
    };
    let (kind_fields, common_fields) = (struct_fields::<K>(), struct_fields::<C>());
    let (mut kind, mut common) = (Map::new(), Map::new());
    let mut keys = Vec::with_capacity(map.len());
    let mut unknown = None;
    for (key, v) in map {
        if kind_fields.contains(&key.as_str()) {
            kind.insert(key.clone(), v);
        } else if common_fields.contains(&key.as_str()) {
            common.insert(key.clone(), v);
        } else if unknown.is_none() {
            unknown = Some((keys.len(), key.clone()));
        }
        keys.push(key);
    }
    let kind = serde_path_to_error::deserialize::<_, K>(Value::Object(kind));
    let common = serde_path_to_error::deserialize::<_, C>(Value::Object(common));
    match (kind, common, unknown) {
        (Ok(k), Ok(c), None) => Ok((c, k)),
        (kind, common, unknown) => {
            // Where serde would have stopped: at the key an error is under (missing fields last).
            let rank = |e: &serde_path_to_error::Error<serde_json::Error>| {
                let key = match e.path().iter().next() {
                    Some(serde_path_to_error::Segment::Map { key }) => key,
                    _ => return usize::MAX,
                };
                keys.iter().position(|k| k == key).unwrap_or(usize::MAX)
            };
            let mut errors: Vec<(usize, String, String)> = Vec::new();
            if let Some((i, key)) = unknown {
                let mut valid = kind_fields.to_vec();
                valid.extend_from_slice(common_fields);
                errors.push((i, key.clone(), unknown_field(&key, &valid)));
            }
            for e in [kind.err(), common.err()].into_iter().flatten() {
                errors.push((rank(&e), e.path().to_string(), e.into_inner().to_string()));
            }
            let (_, path, msg) = errors
                .into_iter()
                .min_by_key(|(rank, ..)| *rank)
                .expect("an error");
            Err(E::custom(nested_message(&path, &msg)))
        }
    }
}

/// The field names of a struct that derives `Deserialize` (serde's derive passes them to
/// `deserialize_struct`; this deserializer only records them).
pub fn struct_fields<T: serde::de::DeserializeOwned>() -> &'static [&'static str] {
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// A deserializer that records the field names passed to `deserialize_struct` and fails.
pub struct Probe<'a>(&'a mut &'static [&'static str]);

/// [`Probe`]'s error: the names are recorded (or the type is not a struct).
#[derive(Debug)]
pub struct Stop;

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("field names recorded")
    }
}

impl std::error::Error for Stop {}

impl serde::de::Error for Stop {
    fn custom<M: std::fmt::Display>(_: M) -> Self {
        Stop
    }
}

impl<'de> serde::Deserializer<'de> for Probe<'_> {
    type Error = Stop;
    fn deserialize_struct<V: serde::de::Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _visitor: V,
    ) -> Result<V::Value, Stop> {
        *self.0 = fields;
        Err(Stop)
    }
    fn deserialize_any<V: serde::de::Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
        Err(Stop)
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
        ignored_any
    }
}

/// A struct of the scene description read from a JSON object only: `from_fields` is serde's
/// derived deserializer (`#[serde(remote = "Self")]` makes it an inherent function), which
/// [`object_only!`](crate::object_only) calls with the object's entries alone.
///
/// serde's derived `Deserialize` also reads a struct from an array of its field values in
/// declaration order, so `"film": [64, 64]` would have been a 64×64 film and a whole scene
/// could be an array; Mitsuba's format has no such form, and a scene file that means something
/// else by an array must not render silently.
pub trait ObjectFields<'de>: Sized {
    fn from_fields<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
}

/// The field names of an [`ObjectFields`] struct, in declaration order (as [`struct_fields`]).
pub fn object_fields<T: for<'de> ObjectFields<'de>>() -> &'static [&'static str] {
    let mut fields: &'static [&'static str] = &[];
    let _ = T::from_fields(Probe(&mut fields));
    fields
}

/// The visitor of an [`ObjectFields`] struct: a JSON object, handed to the derived reader;
/// anything else is refused as "invalid type: …, expected an object".
pub struct ObjectOnly<T>(pub std::marker::PhantomData<T>);

impl<'de, T: ObjectFields<'de>> serde::de::Visitor<'de> for ObjectOnly<T> {
    type Value = T;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an object")
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, a: A) -> Result<T, A::Error> {
        T::from_fields(serde::de::value::MapAccessDeserializer::new(a))
    }
}

/// `Deserialize` (from a JSON object only, [`ObjectFields`]) and `Serialize` for structs that
/// derive both with `#[serde(remote = "Self")]`: `object_only!(FilmDesc, GaussianDesc);`
#[macro_export]
macro_rules! object_only {
    ($($t:ident),+ $(,)?) => {$(
        impl<'de> $crate::scene::tagged::ObjectFields<'de> for $t {
            fn from_fields<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                // The inherent function `#[serde(remote = "Self")]` derives.
                $t::deserialize(d)
            }
        }
        impl<'de> serde::Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                // The field names, for deserializers that ask for them ([`struct_fields`]).
                static FIELDS: std::sync::OnceLock<&'static [&'static str]> =
                    std::sync::OnceLock::new();
                let fields = *FIELDS.get_or_init($crate::scene::tagged::object_fields::<$t>);
                d.deserialize_struct(
                    stringify!($t),
                    fields,
                    $crate::scene::tagged::ObjectOnly::<$t>(std::marker::PhantomData),
                )
            }
        }
        impl serde::Serialize for $t {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                $t::serialize(self, s)
            }
        }
    )+};
}

/// serde's message for an unknown field (`serde::de::Error::unknown_field`), for a list of
/// valid fields that is not `'static`.
fn unknown_field(field: &str, valid: &[&str]) -> String {
    let quoted: Vec<String> = valid.iter().map(|f| format!("`{f}`")).collect();
    match quoted.as_slice() {
        [] => format!("unknown field `{field}`, there are no fields"),
        [a] => format!("unknown field `{field}`, expected {a}"),
        [a, b] => format!("unknown field `{field}`, expected {a} or {b}"),
        _ => format!(
            "unknown field `{field}`, expected one of {}",
            quoted.join(", ")
        ),
    }
}

/// Error for an unknown `type`, listing the valid ones.
pub fn unknown_type<E: serde::de::Error>(what: &str, ty: &str, valid: &[&str]) -> E {
    E::custom(nested_message(
        "type",
        &format!(
            "unknown {what} type `{ty}`; valid types: {}",
            valid.join(", ")
        ),
    ))
}

/// Implements `Deserialize` for an enum of `{"type": ...}` objects whose variants each wrap one
/// struct: `tagged_enum!(BsdfDesc, "bsdf", { "diffuse" => Diffuse, ... });`
#[macro_export]
macro_rules! tagged_enum {
    ($enum:ident, $what:literal, { $($name:literal => $variant:ident),+ $(,)? }) => {
        impl<'de> serde::Deserialize<'de> for $enum {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let (ty, rest) = $crate::scene::tagged::take_type(d, $what)?;
                match ty.as_str() {
                    $($name => $crate::scene::tagged::variant(rest).map($enum::$variant),)+
                    other => Err($crate::scene::tagged::unknown_type($what, other, &[$($name),+])),
                }
            }
        }
    };
}

/// Implements `Deserialize` for a struct `{ common: C, kind: K }` read from one `{"type": ...}`
/// object, where `C` holds the fields every type accepts and the enum `K` wraps one struct per
/// type with its own fields ([`split_variant`]):
/// `tagged_common!(ShapeDesc { common: ShapeCommonDesc, kind: ShapeKindDesc }, "shape", { "sphere" => Sphere, ... });`
#[macro_export]
macro_rules! tagged_common {
    ($struct:ident { common: $common:ty, kind: $kind:ident }, $what:literal,
     { $($name:literal => $variant:ident),+ $(,)? }) => {
        impl<'de> serde::Deserialize<'de> for $struct {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let (ty, rest) = $crate::scene::tagged::take_type(d, $what)?;
                let (common, kind) = match ty.as_str() {
                    $($name => {
                        let (c, k) = $crate::scene::tagged::split_variant::<$common, _, D::Error>(rest)?;
                        (c, $kind::$variant(k))
                    })+
                    other => {
                        return Err($crate::scene::tagged::unknown_type($what, other, &[$($name),+]));
                    }
                };
                Ok($struct { common, kind })
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn paths_join() {
        let msg = nested_message("bsdf", &nested_message("alpha", "must be > 0"));
        assert_eq!(
            split_path("shapes[2]", &msg),
            (
                "shapes[2].bsdf.alpha".to_string(),
                "must be > 0".to_string()
            )
        );
        assert_eq!(join_path("shapes", "[1]"), "shapes[1]");
        assert_eq!(join_path(".", "x"), "x");
    }

    #[test]
    fn struct_fields_in_declaration_order() {
        #[derive(serde::Deserialize)]
        #[allow(dead_code)]
        struct A {
            zeta: u32,
            alpha: u32,
            #[serde(rename = "B")]
            b: u32,
        }
        #[derive(serde::Deserialize)]
        struct Empty {}
        assert_eq!(struct_fields::<A>(), ["zeta", "alpha", "B"]);
        assert!(struct_fields::<Empty>().is_empty());
    }

    #[test]
    fn unknown_field_message_is_serdes() {
        use serde::de::Error;
        for names in [&[][..], &["a"], &["a", "b"], &["a", "b", "c"]] {
            assert_eq!(
                unknown_field("x", names),
                serde_json::Error::unknown_field("x", names).to_string()
            );
        }
    }
}
