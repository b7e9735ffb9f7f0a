//! Frame sequences: a scene's `animation` block, checked, and what it gives each frame — the
//! shutter interval in scene time and a seed of its own.

use crate::scene::SceneError;
use crate::scene::desc::AnimationDesc;
use std::path::Path;

/// A checked `animation` block (see `scene::desc::animation` for the JSON).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Animation {
    pub fps: f32,
    /// Frames `0..frames`.
    pub frames: u32,
    /// Degrees in [0, 360].
    pub shutter_angle: f32,
    /// Scene time at which frame 0's shutter opens.
    pub start: f32,
}

impl Animation {
    /// The checked block; errors name `file` and `animation.<field>`.
    pub fn from_desc(d: &AnimationDesc, file: &Path) -> Result<Self, SceneError> {
        let err =
            |field: &str, msg: String| SceneError::new(file, format!("animation.{field}"), msg);
        if !(d.fps.is_finite() && d.fps > 0.0) {
            return Err(err("fps", format!("must be > 0, got {}", d.fps)));
        }
        if d.frames < 1 {
            return Err(err("frames", format!("must be >= 1, got {}", d.frames)));
        }
        let frames = u32::try_from(d.frames).map_err(|_| {
            err(
                "frames",
                format!("must be <= {}, got {}", u32::MAX, d.frames),
            )
        })?;
        if !(0.0..=360.0).contains(&d.shutter_angle) {
            return Err(err(
                "shutter_angle",
                format!("must be in [0, 360] degrees, got {}", d.shutter_angle),
            ));
        }
        if !d.start.is_finite() {
            return Err(err(
                "start",
                format!("must be a finite number, got {}", d.start),
            ));
        }
        let a = Self {
            fps: d.fps,
            frames,
            shutter_angle: d.shutter_angle,
            start: d.start,
        };
        let (_, close) = a.shutter(frames - 1);
        if !close.is_finite() {
            return Err(err(
                "fps",
                format!(
                    "the last frame's shutter would close at {close}: not a finite time (fps {})",
                    d.fps
                ),
            ));
        }
        Ok(a)
    }

    /// Frame `frame`'s shutter `(open, close)` in scene time: it opens at `start + frame / fps`
    /// and stays open for `shutter_angle / 360 / fps` (computed in f64, rounded once to f32).
    pub fn shutter(&self, frame: u32) -> (f32, f32) {
        let fps = self.fps as f64;
        let open = self.start as f64 + frame as f64 / fps;
        let close = open + self.shutter_angle as f64 / 360.0 / fps;
        (open as f32, close as f32)
    }
}

/// The seed of frame `frame` of a sequence rendered with `seed`: the (frame + 1)-th output of a
/// SplitMix64 generator whose state starts at `seed` (Steele, Lea & Flood 2014),
/// `mix64(seed + (frame + 1) · 0x9e3779b97f4a7c15)`.
///
/// For one `seed` distinct frames get distinct seeds (the increment is odd and `mix64` is a
/// bijection), so identical frames of a static scene do not share noise; and the frame seeds of
/// nearby `seed`s are as unrelated as SplitMix64's outputs.
pub fn frame_seed(seed: u64, frame: u32) -> u64 {
    crate::sampling::mix64(
        seed.wrapping_add((frame as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn anim(json: &str) -> Result<Animation, SceneError> {
        let d: AnimationDesc = serde_json::from_str(json).unwrap();
        Animation::from_desc(&d, Path::new("a.json"))
    }

    #[test]
    fn frame_shutters_follow_fps_angle_and_start() {
        let a = anim(r#"{ "fps": 24, "frames": 48 }"#).unwrap();
        assert_eq!(a.shutter(0), (0.0, (0.5f64 / 24.0) as f32));
        assert_eq!(a.shutter(12), (0.5, (0.5 + 0.5 / 24.0) as f32));
        let a = anim(r#"{ "fps": 10, "frames": 3, "shutter_angle": 360, "start": 2 }"#).unwrap();
        assert_eq!(a.shutter(2), (2.2, 2.3));
        let a = anim(r#"{ "fps": 10, "frames": 3, "shutter_angle": 0 }"#).unwrap();
        let (o, c) = a.shutter(1);
        assert_eq!(o, c, "a 0° shutter does not open: no blur");
    }

    #[test]
    fn bad_values_are_located() {
        for (json, path, msg) in [
            (
                r#"{ "fps": 0, "frames": 4 }"#,
                "animation.fps",
                "must be > 0, got 0",
            ),
            (
                r#"{ "fps": -2, "frames": 4 }"#,
                "animation.fps",
                "must be > 0, got -2",
            ),
            (
                r#"{ "fps": 24, "frames": 0 }"#,
                "animation.frames",
                "must be >= 1, got 0",
            ),
            (
                r#"{ "fps": 24, "frames": -3 }"#,
                "animation.frames",
                "must be >= 1, got -3",
            ),
            (
                r#"{ "fps": 24, "frames": 5000000000 }"#,
                "animation.frames",
                "must be <= 4294967295, got 5000000000",
            ),
            (
                r#"{ "fps": 24, "frames": 2, "shutter_angle": 361 }"#,
                "animation.shutter_angle",
                "must be in [0, 360] degrees, got 361",
            ),
            (
                r#"{ "fps": 24, "frames": 2, "shutter_angle": -1 }"#,
                "animation.shutter_angle",
                "must be in [0, 360] degrees, got -1",
            ),
        ] {
            let e = anim(json).unwrap_err();
            assert_eq!((e.path.as_str(), e.msg.as_str()), (path, msg), "{json}");
        }
        // Infinities never come from a scene file (its document pass refuses 1e39 first, and
        // serde_json refuses it as an f32), but the checks do not rely on that.
        let desc = |fps, start| AnimationDesc {
            fps,
            frames: 4,
            shutter_angle: 180.0,
            start,
        };
        for (d, path, msg) in [
            (
                desc(f32::INFINITY, 0.0),
                "animation.fps",
                "must be > 0, got inf",
            ),
            (
                desc(24.0, f32::NEG_INFINITY),
                "animation.start",
                "must be a finite number, got -inf",
            ),
        ] {
            let e = Animation::from_desc(&d, Path::new("a.json")).unwrap_err();
            assert_eq!((e.path.as_str(), e.msg.as_str()), (path, msg));
        }
        let e = anim(r#"{ "fps": 1e-38, "frames": 4 }"#).unwrap_err();
        assert_eq!(e.path, "animation.fps");
        assert!(e.msg.contains("not a finite time"), "{}", e.msg);
    }

    #[test]
    fn frame_seeds_are_distinct_and_mixed() {
        // SplitMix64's reference outputs for state 0: 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4.
        assert_eq!(frame_seed(0, 0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(frame_seed(0, 1), 0x6e78_9e6a_a1b9_65f4);
        let mut seen = std::collections::HashSet::new();
        for seed in [0u64, 1, 2, 0x5eed, u64::MAX] {
            for f in 0..1000 {
                assert!(seen.insert(frame_seed(seed, f)), "seed {seed} frame {f}");
            }
        }
        // Neighbouring frames differ in about half their bits.
        let mean_flips = (0..1000)
            .map(|f| (frame_seed(7, f) ^ frame_seed(7, f + 1)).count_ones() as f64)
            .sum::<f64>()
            / 1000.0;
        assert!((mean_flips - 32.0).abs() < 1.0, "{mean_flips}");
    }
}
