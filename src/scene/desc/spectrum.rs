//! Spectrum-valued parameters: a number, a reference into `spectra`, or a spectrum object.

use super::{V3, json_kind, one};
use crate::object_only;
use serde::{Deserialize, Serialize};

/// A spectrum-valued parameter. A plain number means a constant for reflectances and IORs but
/// `v × D65` for emitters (Mitsuba's convention); a string references `spectra`.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumDesc {
    Value(f32),
    Ref(String),
    /// `{"type": "rgb", "value": [r, g, b]}`
    Rgb(V3),
    /// `{"type": "spectrum", "value": v}`: flat (equal-energy, no D65, even for emitters).
    Uniform(f32),
    /// `{"type": "spectrum", "value": [[λ, v], ...]}`: piecewise linear, 0 outside.
    Tabulated(Vec<[f32; 2]>),
    /// `{"type": "blackbody", "temperature": T, "scale": s}`
    Blackbody {
        temperature: f32,
        scale: f32,
    },
    /// `{"type": "d65", "scale": s}`
    D65 {
        scale: f32,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
struct RgbSpec {
    value: V3,
}
object_only!(RgbSpec);
#[derive(Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number or a list of [wavelength_nm, value] pairs"
)]
enum SpecValue {
    Uniform(f32),
    Tabulated(Vec<[f32; 2]>),
}
#[derive(Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
struct SpecSpec {
    value: SpecValue,
}
object_only!(SpecSpec);
#[derive(Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
struct BlackbodySpec {
    temperature: f32,
    #[serde(default = "one")]
    scale: f32,
}
object_only!(BlackbodySpec);
#[derive(Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
struct D65Spec {
    #[serde(default = "one")]
    scale: f32,
}
object_only!(D65Spec);

impl<'de> Deserialize<'de> for SpectrumDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use crate::scene::tagged::{nested_message, unknown_type, variant};
        use serde::de::Error;
        use serde_json::Value;
        let v = Value::deserialize(d)?;
        match v {
            Value::Number(n) => Ok(SpectrumDesc::Value(n.as_f64().unwrap_or(f64::NAN) as f32)),
            Value::String(s) => Ok(SpectrumDesc::Ref(s)),
            Value::Object(mut map) => {
                let ty = match map.remove("type") {
                    Some(Value::String(s)) => s,
                    _ => {
                        return Err(D::Error::custom(
                            "a spectrum object needs a string `type` (rgb, spectrum, blackbody, d65)",
                        ));
                    }
                };
                let rest = Value::Object(map);
                match ty.as_str() {
                    "rgb" => variant::<RgbSpec, D::Error>(rest).map(|s| SpectrumDesc::Rgb(s.value)),
                    "spectrum" => variant::<SpecSpec, D::Error>(rest).map(|s| match s.value {
                        SpecValue::Uniform(v) => SpectrumDesc::Uniform(v),
                        SpecValue::Tabulated(t) => SpectrumDesc::Tabulated(t),
                    }),
                    "blackbody" => {
                        variant::<BlackbodySpec, D::Error>(rest).map(|s| SpectrumDesc::Blackbody {
                            temperature: s.temperature,
                            scale: s.scale,
                        })
                    }
                    "d65" => variant::<D65Spec, D::Error>(rest)
                        .map(|s| SpectrumDesc::D65 { scale: s.scale }),
                    other => Err(unknown_type(
                        "spectrum",
                        other,
                        &["rgb", "spectrum", "blackbody", "d65"],
                    )),
                }
            }
            other => Err(D::Error::custom(nested_message(
                "",
                &format!(
                    "expected a number, a spectrum id or a spectrum object, got {}",
                    json_kind(&other)
                ),
            ))),
        }
    }
}

impl Serialize for SpectrumDesc {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m;
        match self {
            SpectrumDesc::Value(v) => return s.serialize_f32(*v),
            SpectrumDesc::Ref(r) => return s.serialize_str(r),
            SpectrumDesc::Rgb(v) => {
                m = s.serialize_map(Some(2))?;
                m.serialize_entry("type", "rgb")?;
                m.serialize_entry("value", v)?;
            }
            SpectrumDesc::Uniform(v) => {
                m = s.serialize_map(Some(2))?;
                m.serialize_entry("type", "spectrum")?;
                m.serialize_entry("value", v)?;
            }
            SpectrumDesc::Tabulated(t) => {
                m = s.serialize_map(Some(2))?;
                m.serialize_entry("type", "spectrum")?;
                m.serialize_entry("value", t)?;
            }
            SpectrumDesc::Blackbody { temperature, scale } => {
                m = s.serialize_map(Some(3))?;
                m.serialize_entry("type", "blackbody")?;
                m.serialize_entry("temperature", temperature)?;
                m.serialize_entry("scale", scale)?;
            }
            SpectrumDesc::D65 { scale } => {
                m = s.serialize_map(Some(2))?;
                m.serialize_entry("type", "d65")?;
                m.serialize_entry("scale", scale)?;
            }
        }
        m.end()
    }
}
