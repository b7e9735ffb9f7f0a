//! The scene description: what a scene file says, typed, parsed by serde, every object
//! `deny_unknown_fields`. Names and defaults follow Mitsuba 3's plugin parameters; see
//! `scenes/README.md` for every field. This is the editable form; [`super::build`] turns it into
//! the render scene and [`super::canonical`] into its canonical form (every default and preset
//! written out), which the Mitsuba converter (`tools/mitsuba_reference.py`) reads.
//!
//! One file per part of a scene file: [`integrator`], [`sensor`] (with its film and sampler),
//! [`transform`] (`to_world` chains), [`spectrum`], [`texture`], [`bsdf`], [`shape`], [`emitter`]
//! and [`animation`] (frame sequences).
//!
//! Every struct here derives its readers with `#[serde(remote = "Self")]` and gets its
//! `Deserialize` from [`object_only!`](crate::object_only): read from a JSON object only, never
//! from the array of its values that serde's derive would also take.

pub mod animation;
pub mod bsdf;
pub mod emitter;
pub mod integrator;
pub mod sensor;
pub mod shape;
pub mod spectrum;
pub mod texture;
pub mod transform;

pub use animation::*;
pub use bsdf::*;
pub use emitter::*;
pub use integrator::*;
pub use sensor::*;
pub use shape::*;
pub use spectrum::*;
pub use texture::*;
pub use transform::*;

use crate::object_only;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub type V3 = [f32; 3];

/// A whole scene file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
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
    /// The frame sequence; without it the scene is one image with the sensor's shutter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationDesc>,
}
object_only!(SceneDesc);

// Defaults shared by several parts (serde's `default = "..."` needs a function).

fn one() -> f32 {
    1.0
}
fn yes() -> bool {
    true
}
fn unit() -> SpectrumDesc {
    SpectrumDesc::Value(1.0)
}

/// "a number", "an object", ... for "expected X, got Y" messages.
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

#[cfg(test)]
mod tests;
