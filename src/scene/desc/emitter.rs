//! Emitters: `emitters` (point, directional, constant) and the area emitter of a shape.

use super::{SpectrumDesc, ToWorldDesc, V3, unit};
use crate::object_only;
use crate::tagged_enum;
use serde::{Deserialize, Serialize};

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
#[serde(remote = "Self", deny_unknown_fields)]
pub struct PointDesc {
    #[serde(default)]
    pub position: V3,
    /// Radiant intensity in W·sr⁻¹.
    #[serde(default = "unit")]
    pub intensity: SpectrumDesc,
    /// Places `position` (object space) in the world; static or keyed.
    #[serde(default)]
    pub to_world: ToWorldDesc,
}
object_only!(PointDesc);

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct DirectionalDesc {
    /// Direction the light travels.
    #[serde(default = "plus_z")]
    pub direction: V3,
    /// Irradiance on a surface perpendicular to the beam, W·m⁻².
    #[serde(default = "unit")]
    pub irradiance: SpectrumDesc,
    /// Turns `direction` (object space) into the world; static or keyed.
    #[serde(default)]
    pub to_world: ToWorldDesc,
}
object_only!(DirectionalDesc);
fn plus_z() -> V3 {
    [0.0, 0.0, 1.0]
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct ConstantDesc {
    #[serde(default = "unit")]
    pub radiance: SpectrumDesc,
}
object_only!(ConstantDesc);

/// `{"type": "area", "radiance": ...}` inside a shape: one-sided emission on the normal's side.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct AreaEmitterDesc {
    #[serde(rename = "type")]
    pub kind: AreaTag,
    #[serde(default = "unit")]
    pub radiance: SpectrumDesc,
}
object_only!(AreaEmitterDesc);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AreaTag {
    Area,
}
