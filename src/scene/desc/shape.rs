//! `shapes`: geometry with its BSDF and, optionally, an area emitter.

use super::{AreaEmitterDesc, BsdfRef, TransformOp, V3, one, yes};
use crate::tagged_enum;
use serde::{Deserialize, Serialize};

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
