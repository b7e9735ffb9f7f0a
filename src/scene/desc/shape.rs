//! `shapes`: geometry with its BSDF and, optionally, an area emitter.
//!
//! Every shape reads the fields of [`ShapeCommonDesc`] (`to_world`, `flip_normals`, `bsdf`,
//! `emitter`) and those of its type ([`ShapeKindDesc`]); both come from one JSON object:
//!
//! ```json
//! { "type": "sphere", "center": [0, 1, 0], "radius": 0.5,
//!   "to_world": [{ "translate": [1, 0, 0] }], "bsdf": "white" }
//! ```

use super::{AreaEmitterDesc, BsdfRef, ToWorldDesc, V3, one, yes};
use crate::object_only;
use crate::tagged_common;
use serde::{Deserialize, Serialize};

/// One entry of `shapes`: the common fields and the type's own. Written back as one object
/// (`type`, the type's fields, then the common ones).
#[derive(Clone, Debug, Serialize)]
pub struct ShapeDesc {
    #[serde(flatten)]
    pub kind: ShapeKindDesc,
    #[serde(flatten)]
    pub common: ShapeCommonDesc,
}
tagged_common!(ShapeDesc { common: ShapeCommonDesc, kind: ShapeKindDesc }, "shape", {
    "sphere" => Sphere,
    "rectangle" => Rectangle,
    "cube" => Cube,
    "disk" => Disk,
    "obj" => Obj,
    "ply" => Ply,
});

/// The fields every shape has, whatever its type.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct ShapeCommonDesc {
    #[serde(default)]
    pub to_world: ToWorldDesc,
    #[serde(default)]
    pub flip_normals: bool,
    /// Default: diffuse 0.5, or black when the shape is an emitter (Mitsuba).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bsdf: Option<BsdfRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emitter: Option<AreaEmitterDesc>,
}
object_only!(ShapeCommonDesc);

/// The shape's type and the fields only that type has.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ShapeKindDesc {
    Sphere(SphereDesc),
    Rectangle(BasicShapeDesc),
    Cube(BasicShapeDesc),
    Disk(BasicShapeDesc),
    Obj(MeshFileDesc),
    Ply(MeshFileDesc),
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct SphereDesc {
    #[serde(default)]
    pub center: V3,
    #[serde(default = "one")]
    pub radius: f32,
}
object_only!(SphereDesc);

/// Rectangle, cube and disk: no fields of their own (their size and placement is `to_world`).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct BasicShapeDesc {}
object_only!(BasicShapeDesc);

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct MeshFileDesc {
    /// Path relative to the scene file.
    pub filename: String,
    #[serde(default)]
    pub face_normals: bool,
    #[serde(default = "yes")]
    pub flip_tex_coords: bool,
}
object_only!(MeshFileDesc);
