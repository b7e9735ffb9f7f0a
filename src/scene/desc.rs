//! The scene description: what a scene file says, typed, parsed by serde, every object
//! `deny_unknown_fields`. Names and defaults follow Mitsuba 3's plugin parameters; see
//! `scenes/README.md` for every field. This is the editable form that the Mitsuba converter
//! (`tools/mitsuba_reference.py`) reads; [`super::build`] turns it into the render scene.

use crate::tagged_enum;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub type V3 = [f32; 3];

/// A whole scene file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    #[serde(default)]
    pub integrator: IntegratorDesc,
    pub sensor: SensorDesc,
    /// Named spectra, referenced by id from any spectrum field.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub spectra: BTreeMap<String, SpectrumDesc>,
    /// Named BSDFs, referenced by id from `shapes[i].bsdf`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub bsdfs: BTreeMap<String, BsdfDesc>,
    #[serde(default)]
    pub shapes: Vec<ShapeDesc>,
    /// Emitters that are not attached to a shape (point, directional, constant).
    #[serde(default)]
    pub emitters: Vec<EmitterDesc>,
}

// ---------------------------------------------------------------------------------------------
// Integrator

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum IntegratorDesc {
    Path(PathDesc),
}
tagged_enum!(IntegratorDesc, "integrator", { "path" => Path });

impl Default for IntegratorDesc {
    fn default() -> Self {
        IntegratorDesc::Path(PathDesc::default())
    }
}

/// Which estimators the path tracer combines (for stability studies); `mis` is the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StrategyDesc {
    #[default]
    Mis,
    Bsdf,
    Nee,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathDesc {
    /// Maximum number of path segments; −1 = unlimited (Mitsuba's meaning).
    pub max_depth: i32,
    /// Depth from which Russian roulette starts.
    pub rr_depth: i32,
    pub hide_emitters: bool,
    pub strategy: StrategyDesc,
}

impl Default for PathDesc {
    fn default() -> Self {
        Self {
            max_depth: -1,
            rr_depth: 5,
            hide_emitters: false,
            strategy: StrategyDesc::Mis,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sensor, film, sampler

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum SensorDesc {
    Perspective(PerspectiveDesc),
    Thinlens(PerspectiveDesc),
}
tagged_enum!(SensorDesc, "sensor", { "perspective" => Perspective, "thinlens" => Thinlens });

impl SensorDesc {
    pub fn params(&self) -> &PerspectiveDesc {
        match self {
            SensorDesc::Perspective(p) | SensorDesc::Thinlens(p) => p,
        }
    }
    pub fn params_mut(&mut self) -> &mut PerspectiveDesc {
        match self {
            SensorDesc::Perspective(p) | SensorDesc::Thinlens(p) => p,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FovAxis {
    #[default]
    X,
    Y,
    Diagonal,
    Smaller,
    Larger,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerspectiveDesc {
    /// Field of view in degrees along `fov_axis`; without it, `focal_length` is used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fov: Option<f32>,
    #[serde(default)]
    pub fov_axis: FovAxis,
    /// Focal length on 36×24 mm film, e.g. "50mm" (Mitsuba's default when `fov` is absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub focal_length: Option<String>,
    #[serde(default)]
    pub to_world: Vec<TransformOp>,
    #[serde(default = "default_near_clip")]
    pub near_clip: f32,
    #[serde(default = "default_far_clip")]
    pub far_clip: f32,
    /// Thin lens only: aperture radius (scene units) and focus distance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aperture_radius: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub focus_distance: Option<f32>,
    #[serde(default)]
    pub film: FilmDesc,
    #[serde(default)]
    pub sampler: SamplerDesc,
}

fn default_near_clip() -> f32 {
    0.01
}
fn default_far_clip() -> f32 {
    1e4
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilmDesc {
    pub width: u32,
    pub height: u32,
    pub rfilter: FilterDesc,
}

impl Default for FilmDesc {
    fn default() -> Self {
        Self {
            width: 768,
            height: 576,
            rfilter: FilterDesc::Box(BoxDesc {}),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum FilterDesc {
    Box(BoxDesc),
    Gaussian(GaussianDesc),
}
tagged_enum!(FilterDesc, "rfilter", { "box" => Box, "gaussian" => Gaussian });

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxDesc {}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaussianDesc {
    pub stddev: f32,
}
impl Default for GaussianDesc {
    fn default() -> Self {
        Self { stddev: 0.5 }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SamplerDesc {
    #[serde(rename = "type")]
    pub kind: SamplerKind,
    pub sample_count: u32,
    pub seed: u64,
}
impl Default for SamplerDesc {
    fn default() -> Self {
        Self {
            kind: SamplerKind::Independent,
            sample_count: 4,
            seed: 0,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    #[default]
    Independent,
}

// ---------------------------------------------------------------------------------------------
// Transforms

/// One step of a `to_world` chain. The chain `[a, b, c]` is the matrix `A·B·C` (as Mitsuba's
/// `T().a().b().c()`): the last step is applied to the object first.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum TransformOp {
    Translate(V3),
    Rotate {
        axis: V3,
        angle: f32,
    },
    Scale(ScaleDesc),
    /// Row-major 4×4 matrix (16 numbers or 4 rows of 4).
    Matrix(MatrixDesc),
    LookAt {
        origin: V3,
        target: V3,
        up: V3,
    },
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged, expecting = "a number or [x, y, z]")]
pub enum ScaleDesc {
    Uniform(f32),
    Axes(V3),
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged, expecting = "16 numbers (row-major) or 4 rows of 4 numbers")]
pub enum MatrixDesc {
    Flat([f32; 16]),
    Rows([[f32; 4]; 4]),
}

// ---------------------------------------------------------------------------------------------
// Spectra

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
#[serde(deny_unknown_fields)]
struct RgbSpec {
    value: V3,
}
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
#[serde(deny_unknown_fields)]
struct SpecSpec {
    value: SpecValue,
}
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BlackbodySpec {
    temperature: f32,
    #[serde(default = "one")]
    scale: f32,
}
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct D65Spec {
    #[serde(default = "one")]
    scale: f32,
}
fn one() -> f32 {
    1.0
}

impl<'de> Deserialize<'de> for SpectrumDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use super::tagged::{nested_message, unknown_type, variant};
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

fn json_kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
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

// ---------------------------------------------------------------------------------------------
// BSDFs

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
#[serde(deny_unknown_fields)]
pub struct DiffuseDesc {
    #[serde(default = "half")]
    pub reflectance: SpectrumDesc,
}
fn half() -> SpectrumDesc {
    SpectrumDesc::Value(0.5)
}
fn unit() -> SpectrumDesc {
    SpectrumDesc::Value(1.0)
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConductorDesc {
    /// Named measured metal (`Au`, `Ag`, `Cu`, `Al`, …) or `none` (perfect mirror, the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<SpectrumDesc>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<SpectrumDesc>,
    #[serde(default = "unit")]
    pub specular_reflectance: SpectrumDesc,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DistributionDesc {
    #[default]
    Beckmann,
    Ggx,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    #[serde(default = "unit")]
    pub specular_reflectance: SpectrumDesc,
}
fn yes() -> bool {
    true
}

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
                super::tagged::variant::<SellmeierDesc, D::Error>(v).map(IorDesc::Sellmeier)
            }
            other => Err(D::Error::custom(format!(
                "expected an IOR number, a preset name or a sellmeier object, got {}",
                json_kind(&other)
            ))),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
#[serde(deny_unknown_fields)]
pub struct DielectricDesc {
    #[serde(default = "bk7")]
    pub int_ior: IorDesc,
    #[serde(default = "air")]
    pub ext_ior: IorDesc,
    #[serde(default = "unit")]
    pub specular_reflectance: SpectrumDesc,
    #[serde(default = "unit")]
    pub specular_transmittance: SpectrumDesc,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    #[serde(default = "unit")]
    pub specular_reflectance: SpectrumDesc,
    #[serde(default = "unit")]
    pub specular_transmittance: SpectrumDesc,
}

// ---------------------------------------------------------------------------------------------
// Shapes

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ShapeDesc {
    Sphere(SphereDesc),
    Rectangle(BasicShapeDesc),
    Cube(BasicShapeDesc),
    Disk(BasicShapeDesc),
    Obj(MeshFileDesc),
    Ply(MeshFileDesc),
}
tagged_enum!(ShapeDesc, "shape", {
    "sphere" => Sphere,
    "rectangle" => Rectangle,
    "cube" => Cube,
    "disk" => Disk,
    "obj" => Obj,
    "ply" => Ply,
});

impl ShapeDesc {
    /// The fields every shape shares.
    pub fn common(&self) -> ShapeCommon<'_> {
        macro_rules! view {
            ($s:expr) => {
                ShapeCommon {
                    to_world: &$s.to_world,
                    flip_normals: $s.flip_normals,
                    bsdf: $s.bsdf.as_ref(),
                    emitter: $s.emitter.as_ref(),
                }
            };
        }
        match self {
            ShapeDesc::Sphere(s) => view!(s),
            ShapeDesc::Rectangle(s) | ShapeDesc::Cube(s) | ShapeDesc::Disk(s) => view!(s),
            ShapeDesc::Obj(s) | ShapeDesc::Ply(s) => view!(s),
        }
    }
}

/// Fields shared by every shape (each shape struct repeats them: `flatten` would hide the
/// JSON path of errors inside them).
#[derive(Clone, Copy, Debug)]
pub struct ShapeCommon<'a> {
    pub to_world: &'a [TransformOp],
    pub flip_normals: bool,
    pub bsdf: Option<&'a BsdfRef>,
    pub emitter: Option<&'a AreaEmitterDesc>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereDesc {
    #[serde(default)]
    pub center: V3,
    #[serde(default = "one")]
    pub radius: f32,
    #[serde(default)]
    pub to_world: Vec<TransformOp>,
    #[serde(default)]
    pub flip_normals: bool,
    /// Default: diffuse 0.5, or black when the shape is an emitter (Mitsuba).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bsdf: Option<BsdfRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emitter: Option<AreaEmitterDesc>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasicShapeDesc {
    #[serde(default)]
    pub to_world: Vec<TransformOp>,
    #[serde(default)]
    pub flip_normals: bool,
    /// Default: diffuse 0.5, or black when the shape is an emitter (Mitsuba).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bsdf: Option<BsdfRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emitter: Option<AreaEmitterDesc>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshFileDesc {
    /// Path relative to the scene file.
    pub filename: String,
    #[serde(default)]
    pub face_normals: bool,
    #[serde(default = "yes")]
    pub flip_tex_coords: bool,
    #[serde(default)]
    pub to_world: Vec<TransformOp>,
    #[serde(default)]
    pub flip_normals: bool,
    /// Default: diffuse 0.5, or black when the shape is an emitter (Mitsuba).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bsdf: Option<BsdfRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emitter: Option<AreaEmitterDesc>,
}

/// `{"type": "area", "radiance": ...}` inside a shape: one-sided emission on the normal's side.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaEmitterDesc {
    #[serde(rename = "type")]
    pub kind: AreaTag,
    #[serde(default = "unit")]
    pub radiance: SpectrumDesc,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AreaTag {
    Area,
}

// ---------------------------------------------------------------------------------------------
// Emitters not attached to shapes

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum EmitterDesc {
    Point(PointDesc),
    Directional(DirectionalDesc),
    Constant(ConstantDesc),
}
tagged_enum!(EmitterDesc, "emitter", {
    "point" => Point,
    "directional" => Directional,
    "constant" => Constant,
});

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointDesc {
    #[serde(default)]
    pub position: V3,
    /// Radiant intensity in W·sr⁻¹.
    #[serde(default = "unit")]
    pub intensity: SpectrumDesc,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionalDesc {
    /// Direction the light travels.
    #[serde(default = "plus_z")]
    pub direction: V3,
    /// Irradiance on a surface perpendicular to the beam, W·m⁻².
    #[serde(default = "unit")]
    pub irradiance: SpectrumDesc,
}
fn plus_z() -> V3 {
    [0.0, 0.0, 1.0]
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantDesc {
    #[serde(default = "unit")]
    pub radiance: SpectrumDesc,
}
