//! Scenes: the JSON description ([`desc`]) and the immutable world built from it: geometry,
//! materials, lights and camera; [`canonical`] writes the description out as the builder reads it. What to compute in it (integrator, sampler, filter, spp) is
//! [`crate::render::RenderSettings`], read from the same description.
//!
//! ```
//! let json = r#"{
//!   "sensor": { "type": "perspective", "fov": 40,
//!               "to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],
//!               "film": { "width": 32, "height": 24 } },
//!   "shapes": [ { "type": "sphere", "radius": 1, "bsdf": { "type": "diffuse" } } ],
//!   "emitters": [ { "type": "constant", "radiance": 1 } ]
//! }"#;
//! let scene = neumann::scene::load_str(json, "inline.json".as_ref(), ".".as_ref()).unwrap();
//! assert_eq!(scene.camera.width, 32);
//! ```

mod build;
pub mod desc;
pub mod document;
mod error;
pub mod tagged;

pub use build::{build, canonical, canonical_at};
pub use error::SceneError;

use crate::accel::Aggregate;
use crate::bsdf::Bsdf;
use crate::camera::Camera;
use crate::light::{Light, LightSampler};
use desc::SceneDesc;
use std::path::Path;

/// The immutable world a render reads: flattened geometry with its BVH, materials, lights, camera.
pub struct Scene {
    pub aggregate: Aggregate,
    pub bsdfs: Vec<Bsdf>,
    /// BSDF index of each shape.
    pub shape_bsdf: Vec<u32>,
    /// Light index of each shape that emits.
    pub shape_light: Vec<Option<usize>>,
    pub lights: Vec<Light>,
    pub light_sampler: LightSampler,
    /// Indices of the environment lights (seen by rays that escape the scene).
    pub env_lights: Vec<usize>,
    pub camera: Camera,
}

/// Parse a scene description; errors name `file` and the JSON path. The text must be one JSON
/// document with unique keys and numbers that fit `f32` ([`document`]); a leading UTF-8
/// byte-order mark is skipped.
pub fn parse_str(json: &str, file: &Path) -> Result<SceneDesc, SceneError> {
    let json = document::strip_bom(json);
    document::check(json).map_err(|e| SceneError::new(file, e.path, e.msg))?;
    let mut jd = serde_json::Deserializer::from_str(json);
    let desc: SceneDesc = serde_path_to_error::deserialize(&mut jd).map_err(|e| {
        let outer = e.path().to_string();
        let inner = e.into_inner();
        let (path, msg) = tagged::split_path(&outer, &inner.to_string());
        if inner.is_syntax() || inner.is_eof() {
            SceneError::new(file, "", format!("invalid JSON: {msg}"))
        } else {
            SceneError::new(file, if path == "." { String::new() } else { path }, msg)
        }
    })?;
    // Trailing content was refused by `document::check`; this keeps the reader honest alone.
    jd.end()
        .map_err(|e| SceneError::new(file, "", format!("invalid JSON: {e}")))?;
    Ok(desc)
}

/// Parse and build a scene from JSON text; relative mesh paths resolve against `base_dir`.
pub fn load_str(json: &str, file: &Path, base_dir: &Path) -> Result<Scene, SceneError> {
    let desc = parse_str(json, file)?;
    build(&desc, file, base_dir)
}

/// Read and parse a scene file: a regular file of at most
/// [`SCENE_MAX_BYTES`](crate::shape::input::SCENE_MAX_BYTES), UTF-8 text.
pub fn read_file(path: &Path) -> Result<SceneDesc, SceneError> {
    use crate::shape::input::{InputError, SCENE_MAX_BYTES, read_regular};
    let bytes = read_regular(path, SCENE_MAX_BYTES).map_err(|e| {
        SceneError::new(
            path,
            "",
            match e {
                InputError::NotFound => "scene file not found".to_string(),
                e => format!("cannot read the scene file: {e}"),
            },
        )
    })?;
    let json = String::from_utf8(bytes).map_err(|e| {
        let b = e.as_bytes();
        let msg = if b.starts_with(&[0xff, 0xfe]) || b.starts_with(&[0xfe, 0xff]) {
            "the scene file is UTF-16 text; save it as UTF-8".to_string()
        } else {
            let at = e.utf8_error().valid_up_to();
            format!(
                "the scene file is not UTF-8 text (byte 0x{:02x} at offset {at})",
                b[at]
            )
        };
        SceneError::new(path, "", msg)
    })?;
    parse_str(&json, path)
}

/// Read, parse and build a scene file.
pub fn load_file(path: &Path) -> Result<(SceneDesc, Scene), SceneError> {
    let desc = read_file(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let scene = build(&desc, path, base)?;
    Ok((desc, scene))
}
