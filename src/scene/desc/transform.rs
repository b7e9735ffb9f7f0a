//! `to_world`: a chain of transform steps.

use super::V3;
use crate::object_only;
use serde::{Deserialize, Serialize};

/// One step of a `to_world` chain. The chain `[a, b, c]` is the matrix `A·B·C` (as Mitsuba's
/// `T().a().b().c()`): the last step is applied to the object first.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum TransformOp {
    Translate(V3),
    Rotate(RotateDesc),
    Scale(ScaleDesc),
    /// Row-major 4×4 matrix (16 numbers or 4 rows of 4).
    Matrix(MatrixDesc),
    LookAt(LookAtDesc),
}

/// `{"rotate": {"axis": [x, y, z], "angle": degrees}}`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct RotateDesc {
    pub axis: V3,
    pub angle: f32,
}
object_only!(RotateDesc);

/// `{"look_at": {"origin": ..., "target": ..., "up": ...}}`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct LookAtDesc {
    pub origin: V3,
    pub target: V3,
    pub up: V3,
}
object_only!(LookAtDesc);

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

/// A `to_world`: a plain chain of steps (static), or keys `{"keys": [{"time": t, "to_world":
/// [steps]}, ...]}` interpolated over time ([`crate::anim::AnimatedTransform`]).
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum ToWorldDesc {
    Static(Vec<TransformOp>),
    Keys(KeysDesc),
}

impl Default for ToWorldDesc {
    fn default() -> Self {
        ToWorldDesc::Static(Vec::new())
    }
}

impl ToWorldDesc {
    pub fn is_animated(&self) -> bool {
        matches!(self, ToWorldDesc::Keys(_))
    }
}

/// The keyed form of a [`ToWorldDesc`].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct KeysDesc {
    pub keys: Vec<TransformKeyDesc>,
}
object_only!(KeysDesc);

/// One key: the chain of steps that holds at `time`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct TransformKeyDesc {
    pub time: f32,
    pub to_world: Vec<TransformOp>,
}
object_only!(TransformKeyDesc);

// An array is a chain, an object is keys. Written by hand (not `untagged`) so that an error
// inside either form keeps its JSON path (`to_world.keys[1].to_world[0].scale`).
impl<'de> Deserialize<'de> for ToWorldDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = ToWorldDesc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(r#"a list of transform steps or {"keys": [{"time": t, "to_world": [...]}, ...]}"#)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                a: A,
            ) -> Result<ToWorldDesc, A::Error> {
                Vec::deserialize(serde::de::value::SeqAccessDeserializer::new(a))
                    .map(ToWorldDesc::Static)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                a: A,
            ) -> Result<ToWorldDesc, A::Error> {
                KeysDesc::deserialize(serde::de::value::MapAccessDeserializer::new(a))
                    .map(ToWorldDesc::Keys)
            }
        }
        d.deserialize_any(V)
    }
}
