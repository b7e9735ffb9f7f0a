//! Reflectance-like parameters: a spectrum, or a texture that varies over the surface.

use super::{SpectrumDesc, TransformOp, json_kind};
use crate::object_only;
use serde::{Deserialize, Serialize};

/// A parameter Mitsuba accepts a texture for (a diffuse `reflectance`, the `specular_*`
/// multipliers): any spectrum, or `{"type": "checkerboard", ...}`.
#[derive(Clone, Debug)]
pub enum TextureDesc {
    Spectrum(SpectrumDesc),
    Checkerboard(CheckerboardDesc),
}

/// `{"type": "checkerboard", "color0": .., "color1": .., "to_uv": [steps]}`
/// (`crate::texture::Checkerboard`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct CheckerboardDesc {
    #[serde(default = "point_four")]
    pub color0: SpectrumDesc,
    #[serde(default = "point_two")]
    pub color1: SpectrumDesc,
    /// Applied to the point (u, v, 0); the lookup reads x and y.
    #[serde(default)]
    pub to_uv: Vec<TransformOp>,
}
object_only!(CheckerboardDesc);

// Mitsuba's defaults.
fn point_four() -> SpectrumDesc {
    SpectrumDesc::Value(0.4)
}
fn point_two() -> SpectrumDesc {
    SpectrumDesc::Value(0.2)
}

impl TextureDesc {
    /// The spectrum when the parameter is not a texture.
    pub fn as_spectrum(&self) -> Option<&SpectrumDesc> {
        match self {
            TextureDesc::Spectrum(s) => Some(s),
            _ => None,
        }
    }
}

impl From<SpectrumDesc> for TextureDesc {
    fn from(s: SpectrumDesc) -> Self {
        TextureDesc::Spectrum(s)
    }
}

const SPECTRUM_TYPES: [&str; 4] = ["rgb", "spectrum", "blackbody", "d65"];
const TEXTURE_TYPES: [&str; 1] = ["checkerboard"];

impl<'de> Deserialize<'de> for TextureDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use crate::scene::tagged::{nested_message, unknown_type, variant};
        use serde::de::Error;
        use serde_json::Value;
        let v = Value::deserialize(d)?;
        let all = || [&SPECTRUM_TYPES[..], &TEXTURE_TYPES[..]].concat();
        match v {
            Value::Object(mut map) => {
                let ty = match map.get("type") {
                    Some(Value::String(s)) => s.clone(),
                    _ => {
                        return Err(D::Error::custom(format!(
                            "a spectrum or texture object needs a string `type` ({})",
                            all().join(", ")
                        )));
                    }
                };
                if ty == "checkerboard" {
                    map.remove("type");
                    return variant::<CheckerboardDesc, D::Error>(Value::Object(map))
                        .map(TextureDesc::Checkerboard);
                }
                if !SPECTRUM_TYPES.contains(&ty.as_str()) {
                    return Err(unknown_type("spectrum or texture", &ty, &all()));
                }
                spectrum::<D>(Value::Object(map))
            }
            v @ (Value::Number(_) | Value::String(_)) => spectrum::<D>(v),
            other => Err(D::Error::custom(nested_message(
                "",
                &format!(
                    "expected a number, a spectrum id, or a spectrum or texture object, got {}",
                    json_kind(&other)
                ),
            ))),
        }
    }
}

/// A value that is a spectrum, read as [`SpectrumDesc`] reads it (its errors keep their paths).
fn spectrum<'de, D: serde::Deserializer<'de>>(
    v: serde_json::Value,
) -> Result<TextureDesc, D::Error> {
    use serde::de::Error;
    SpectrumDesc::deserialize(v)
        .map(TextureDesc::Spectrum)
        .map_err(|e| D::Error::custom(e.to_string()))
}

impl Serialize for TextureDesc {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            TextureDesc::Spectrum(sp) => sp.serialize(s),
            TextureDesc::Checkerboard(c) => {
                let mut m = s.serialize_map(Some(4))?;
                m.serialize_entry("type", "checkerboard")?;
                m.serialize_entry("color0", &c.color0)?;
                m.serialize_entry("color1", &c.color1)?;
                m.serialize_entry("to_uv", &c.to_uv)?;
                m.end()
            }
        }
    }
}
