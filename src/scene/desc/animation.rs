//! `animation`: the frame sequence a scene is rendered as (read by `render::Animation`).
//!
//! ```json
//! "animation": { "fps": 24, "frames": 48, "shutter_angle": 180, "start": 0 }
//! ```
//!
//! | field | type | default | meaning |
//! |---|---|---|---|
//! | `fps` | number > 0 | required | frames per second of scene time |
//! | `frames` | integer ≥ 1 | required | length of the sequence: frames `0..frames` |
//! | `shutter_angle` | degrees in [0, 360] | 180 | fraction of a frame the shutter is open (0: no blur) |
//! | `start` | number | 0 | scene time at which frame 0's shutter opens |
//!
//! Frame f's shutter opens at `start + f / fps` and closes `shutter_angle / 360 / fps` later;
//! it replaces `sensor.shutter_open`/`shutter_close`.
//!
//! ```
//! let json = r#"{ "sensor": { "type": "perspective" }, "animation": { "fps": 24, "frames": 48 } }"#;
//! let desc = neumann::scene::parse_str(json, "a.json".as_ref()).unwrap();
//! let a = desc.animation.unwrap();
//! assert_eq!((a.fps, a.frames, a.shutter_angle, a.start), (24.0, 48, 180.0, 0.0));
//! ```

use crate::object_only;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct AnimationDesc {
    /// Frames per second of scene time.
    pub fps: f32,
    /// Number of frames; a signed integer so that 0 and negative counts get a range error.
    pub frames: i64,
    /// Degrees of a full frame (360) during which the shutter is open.
    #[serde(default = "default_shutter_angle")]
    pub shutter_angle: f32,
    /// Scene time at which frame 0's shutter opens.
    #[serde(default)]
    pub start: f32,
}
object_only!(AnimationDesc);

fn default_shutter_angle() -> f32 {
    180.0
}
