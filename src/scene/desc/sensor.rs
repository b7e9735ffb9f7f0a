//! `sensor`: the camera, with its `film` (size, reconstruction filter) and `sampler`.

use super::ToWorldDesc;
pub use crate::camera::FovAxis;
use crate::object_only;
use crate::tagged_enum;
use serde::{Deserialize, Serialize};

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

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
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
    pub to_world: ToWorldDesc,
    #[serde(default = "default_near_clip")]
    pub near_clip: f32,
    #[serde(default = "default_far_clip")]
    pub far_clip: f32,
    /// Thin lens only: aperture radius (scene units) and focus distance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aperture_radius: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub focus_distance: Option<f32>,
    /// The box shutter's interval in scene time (Mitsuba's names); equal = no time sampling.
    #[serde(default)]
    pub shutter_open: f32,
    #[serde(default)]
    pub shutter_close: f32,
    #[serde(default)]
    pub film: FilmDesc,
    #[serde(default)]
    pub sampler: SamplerDesc,
}
object_only!(PerspectiveDesc);

fn default_near_clip() -> f32 {
    0.01
}
fn default_far_clip() -> f32 {
    1e4
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields, default)]
pub struct FilmDesc {
    pub width: u32,
    pub height: u32,
    pub rfilter: FilterDesc,
}
object_only!(FilmDesc);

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
#[serde(remote = "Self", deny_unknown_fields)]
pub struct BoxDesc {}
object_only!(BoxDesc);

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields, default)]
pub struct GaussianDesc {
    pub stddev: f32,
}
object_only!(GaussianDesc);
impl Default for GaussianDesc {
    fn default() -> Self {
        Self { stddev: 0.5 }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields, default)]
pub struct SamplerDesc {
    #[serde(rename = "type")]
    pub kind: SamplerKind,
    pub sample_count: u32,
    pub seed: u64,
}
object_only!(SamplerDesc);
impl Default for SamplerDesc {
    fn default() -> Self {
        Self {
            kind: SamplerKind::ZSobol,
            sample_count: 4,
            seed: 0,
        }
    }
}

/// `sensor.sampler.type` (see [`crate::sampling`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// Independent uniform numbers (Mitsuba's `independent`).
    Independent,
    /// Owen-scrambled Sobol' points in Morton order (pbrt-v4's `zsobol`, and its default).
    #[default]
    ZSobol,
    /// Shuffled Owen-scrambled Sobol' points per pixel (Burley 2020; pbrt-v4's `paddedsobol`).
    PaddedSobol,
}
