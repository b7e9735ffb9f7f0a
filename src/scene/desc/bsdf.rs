//! BSDFs: `bsdfs` entries and `shapes[i].bsdf`.

use super::{SpectrumDesc, TextureDesc, V3, json_kind, yes};
use crate::object_only;
use crate::tagged_enum;
use serde::{Deserialize, Serialize};

/// A BSDF given inline or by id (`"bsdf": "white"`).
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum BsdfRef {
    Id(String),
    Inline(Box<BsdfDesc>),
}

impl<'de> Deserialize<'de> for BsdfRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::String(s) => Ok(BsdfRef::Id(s)),
            v @ serde_json::Value::Object(_) => BsdfDesc::deserialize(v)
                .map(|b| BsdfRef::Inline(Box::new(b)))
                .map_err(|e| D::Error::custom(e.to_string())),
            other => Err(D::Error::custom(format!(
                "expected a bsdf id or a bsdf object, got {}",
                json_kind(&other)
            ))),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum BsdfDesc {
    Diffuse(DiffuseDesc),
    Conductor(ConductorDesc),
    Roughconductor(RoughConductorDesc),
    Dielectric(DielectricDesc),
    Roughdielectric(RoughDielectricDesc),
}
tagged_enum!(BsdfDesc, "bsdf", {
    "diffuse" => Diffuse,
    "conductor" => Conductor,
    "roughconductor" => Roughconductor,
    "dielectric" => Dielectric,
    "roughdielectric" => Roughdielectric,
});

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct DiffuseDesc {
    #[serde(default = "half")]
    pub reflectance: TextureDesc,
}
object_only!(DiffuseDesc);
fn half() -> TextureDesc {
    TextureDesc::Spectrum(SpectrumDesc::Value(0.5))
}
fn one() -> TextureDesc {
    TextureDesc::Spectrum(SpectrumDesc::Value(1.0))
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct ConductorDesc {
    /// Named measured metal (`Au`, `Ag`, `Cu`, `Al`, …) or `none` (perfect mirror, the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<SpectrumDesc>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<SpectrumDesc>,
    #[serde(default = "one")]
    pub specular_reflectance: TextureDesc,
}
object_only!(ConductorDesc);

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DistributionDesc {
    #[default]
    Beckmann,
    Ggx,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct RoughConductorDesc {
    #[serde(default)]
    pub distribution: DistributionDesc,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_u: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_v: Option<f32>,
    #[serde(default = "yes")]
    pub sample_visible: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<SpectrumDesc>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<SpectrumDesc>,
    #[serde(default = "one")]
    pub specular_reflectance: TextureDesc,
}
object_only!(RoughConductorDesc);

/// An index of refraction: a number, a named preset (Mitsuba's table: `bk7`, `air`, `water`, …),
/// or a Sellmeier glass (`{"type": "sellmeier", "B": [..], "C": [..]}` with C in µm², or
/// `{"type": "sellmeier", "material": "SF11"}`), which makes the BSDF dispersive.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum IorDesc {
    Value(f32),
    Named(String),
    Sellmeier(SellmeierDesc),
}

impl<'de> Deserialize<'de> for IorDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::Number(n) => {
                Ok(IorDesc::Value(n.as_f64().unwrap_or(f64::NAN) as f32))
            }
            serde_json::Value::String(s) => Ok(IorDesc::Named(s)),
            v @ serde_json::Value::Object(_) => {
                crate::scene::tagged::variant::<SellmeierDesc, D::Error>(v).map(IorDesc::Sellmeier)
            }
            other => Err(D::Error::custom(format!(
                "expected an IOR number, a preset name or a sellmeier object, got {}",
                json_kind(&other)
            ))),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct SellmeierDesc {
    #[serde(rename = "type")]
    pub kind: SellmeierTag,
    #[serde(rename = "B", default, skip_serializing_if = "Option::is_none")]
    pub b: Option<V3>,
    #[serde(rename = "C", default, skip_serializing_if = "Option::is_none")]
    pub c: Option<V3>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
}
object_only!(SellmeierDesc);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SellmeierTag {
    Sellmeier,
}

fn bk7() -> IorDesc {
    IorDesc::Named("bk7".into())
}
fn air() -> IorDesc {
    IorDesc::Named("air".into())
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct DielectricDesc {
    #[serde(default = "bk7")]
    pub int_ior: IorDesc,
    #[serde(default = "air")]
    pub ext_ior: IorDesc,
    #[serde(default = "one")]
    pub specular_reflectance: TextureDesc,
    #[serde(default = "one")]
    pub specular_transmittance: TextureDesc,
}
object_only!(DielectricDesc);

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct RoughDielectricDesc {
    #[serde(default)]
    pub distribution: DistributionDesc,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_u: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_v: Option<f32>,
    #[serde(default = "yes")]
    pub sample_visible: bool,
    #[serde(default = "bk7")]
    pub int_ior: IorDesc,
    #[serde(default = "air")]
    pub ext_ior: IorDesc,
    #[serde(default = "one")]
    pub specular_reflectance: TextureDesc,
    #[serde(default = "one")]
    pub specular_transmittance: TextureDesc,
}
object_only!(RoughDielectricDesc);
