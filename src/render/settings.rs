//! What to compute, apart from the world it is computed in: the integrator, the sampler, the
//! film's reconstruction filter and extra channels, and the budget.
//!
//! A scene file states both the world (`shapes`, `emitters`, `sensor` geometry) and these
//! settings (`integrator`, `sensor.sampler`, `sensor.film.rfilter`); [`RenderSettings::from_desc`]
//! reads the latter, with the same located errors as the scene builder, and the command line
//! overrides them (`--sampler`, `--spp`, `--seed`, `--spectral-bands`, `--time-budget`, `--frames`). The
//! `animation` block and the frame to render are here too: a frame's shutter replaces the
//! sensor's and its seed is derived from `seed` ([`super::frame_seed`]).

use super::Animation;
use crate::film::{Filter, TileRect};
use crate::integrator::{PathIntegrator, Strategy};
use crate::scene::SceneError;
use crate::scene::desc::{FilterDesc, IntegratorDesc, SamplerKind, SceneDesc, StrategyDesc};
use std::path::Path;
use std::time::Duration;

/// Which sample generator drives the camera samples (see [`crate::sampling`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SamplerType {
    /// Independent uniform samples (Mitsuba's `independent`).
    #[default]
    Independent,
    /// Owen-scrambled Sobol' points in Morton order (pbrt-v4's `zsobol`,
    /// [`crate::sampling::ZSobol`]).
    ZSobol,
    /// Shuffled Owen-scrambled Sobol' points per pixel, padded (Burley 2020,
    /// [`crate::sampling::PaddedSobol`]).
    PaddedSobol,
}

impl SamplerType {
    /// Its name in a scene file and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SamplerType::Independent => "independent",
            SamplerType::ZSobol => "zsobol",
            SamplerType::PaddedSobol => "paddedsobol",
        }
    }

    /// The sampler of [`SamplerType::name`] `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Independent, Self::ZSobol, Self::PaddedSobol]
            .into_iter()
            .find(|s| s.name() == name)
    }

    /// Whether the samples of a pixel are independent, so that their spread estimates the
    /// variance of the pixel mean (`--variance`, the block test of [`crate::compare`]).
    pub fn has_independent_samples(self) -> bool {
        self == SamplerType::Independent
    }
}

/// Everything a render needs besides the [`crate::scene::Scene`].
#[derive(Clone, Debug)]
pub struct RenderSettings {
    pub integrator: PathIntegrator,
    pub sampler: SamplerType,
    /// Samples per pixel (with `time_budget`, the maximum).
    pub spp: u32,
    pub seed: u64,
    pub filter: Filter,
    /// Equal spectral bands over 360–830 nm accumulated as extra channels (0: none).
    pub spectral_bands: u32,
    /// Render progressive passes until this much wall-clock time is spent.
    pub time_budget: Option<Duration>,
    /// The scene's frame sequence, if it has one.
    pub animation: Option<Animation>,
    /// With `animation`: the frame rendered. Its shutter ([`Animation::shutter`]) replaces the
    /// sensor's and the camera samples are seeded with [`super::frame_seed`]`(seed, frame)`.
    /// Without `animation` it is ignored and `seed` is used as it is.
    pub frame: u32,
    /// The spp the sampler lays its samples out for, if not `spp` (a resumed render keeps the
    /// layout of the render it continues: zsobol's sample indices depend on it).
    pub layout_spp: Option<u32>,
    /// The first sample index rendered: a render draws samples `[first_sample, spp)` of every
    /// pixel (a sample range of a farm render, `--samples K/N`; 0 otherwise).
    pub first_sample: u32,
    /// Render only these pixels of the frame (a crop of a farm render, `--crop`): the film
    /// holds the window, and samples are drawn in it and in the filter's margin around it.
    pub window: Option<TileRect>,
}

/// The library's neutral settings for programs and tests that build a render by hand, with the
/// `independent` sampler (whose per-pixel spread is the variance of the mean, as the statistical
/// tests need); a scene file without `sensor.sampler.type` gets `zsobol`.
impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            integrator: PathIntegrator::default(),
            sampler: SamplerType::Independent,
            spp: 4,
            seed: 0,
            filter: Filter::Box,
            spectral_bands: 0,
            time_budget: None,
            animation: None,
            frame: 0,
            layout_spp: None,
            first_sample: 0,
            window: None,
        }
    }
}

impl RenderSettings {
    /// The seed the camera samples are drawn with: `seed`, or the frame's own seed in a sequence.
    pub fn sample_seed(&self) -> u64 {
        match &self.animation {
            Some(_) => super::frame_seed(self.seed, self.frame),
            None => self.seed,
        }
    }

    /// The spp the sampler lays its samples out for: `layout_spp`, else `spp` (u32::MAX for an
    /// open-ended render with a time budget).
    pub fn sampler_spp(&self) -> u32 {
        self.layout_spp.unwrap_or(self.spp)
    }

    /// The shutter `(open, close)` that replaces the sensor's: the frame's, in a sequence.
    pub fn shutter(&self) -> Option<(f32, f32)> {
        self.animation.as_ref().map(|a| a.shutter(self.frame))
    }

    /// The settings a scene description states; errors name `file` and the JSON path.
    pub fn from_desc(desc: &SceneDesc, file: &Path) -> Result<Self, SceneError> {
        let err = |path: &str, msg: String| SceneError::new(file, path, msg);
        let params = desc.sensor.params();
        let filter = match &params.film.rfilter {
            FilterDesc::Box(_) => Filter::Box,
            FilterDesc::Gaussian(g) => {
                if !(g.stddev.is_finite() && g.stddev > 0.0) {
                    return Err(err(
                        "sensor.film.rfilter.stddev",
                        format!("must be > 0, got {}", g.stddev),
                    ));
                }
                let f = Filter::Gaussian { stddev: g.stddev };
                f.validate()
                    .map_err(|e| err("sensor.film.rfilter.stddev", e))?;
                f
            }
        };
        let sampler = &params.sampler;
        if sampler.sample_count < 1 {
            return Err(err(
                "sensor.sampler.sample_count",
                format!("must be >= 1, got {}", sampler.sample_count),
            ));
        }
        let integrator = match &desc.integrator {
            IntegratorDesc::Path(p) => {
                if p.max_depth < -1 {
                    return Err(err(
                        "integrator.max_depth",
                        format!("must be >= -1 (-1 = unlimited), got {}", p.max_depth),
                    ));
                }
                if p.rr_depth < 1 {
                    return Err(err(
                        "integrator.rr_depth",
                        format!("must be >= 1, got {}", p.rr_depth),
                    ));
                }
                PathIntegrator {
                    max_depth: if p.max_depth < 0 {
                        u32::MAX
                    } else {
                        p.max_depth as u32
                    },
                    rr_depth: p.rr_depth as u32,
                    hide_emitters: p.hide_emitters,
                    strategy: match p.strategy {
                        StrategyDesc::Mis => Strategy::Mis,
                        StrategyDesc::Bsdf => Strategy::Bsdf,
                        StrategyDesc::Nee => Strategy::Nee,
                    },
                }
            }
        };
        let animation = match &desc.animation {
            Some(a) => Some(Animation::from_desc(a, file)?),
            None => None,
        };
        Ok(Self {
            integrator,
            sampler: match sampler.kind {
                SamplerKind::Independent => SamplerType::Independent,
                SamplerKind::ZSobol => SamplerType::ZSobol,
                SamplerKind::PaddedSobol => SamplerType::PaddedSobol,
            },
            spp: sampler.sample_count,
            seed: sampler.seed,
            filter,
            spectral_bands: 0,
            time_budget: None,
            animation,
            frame: 0,
            layout_spp: None,
            first_sample: 0,
            window: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_selects_the_sampler_by_name() {
        let scene = |sampler: &str| {
            format!(
                r#"{{ "sensor": {{ "type": "perspective", "fov": 40, "sampler": {sampler} }},
                   "shapes": [{{ "type": "sphere" }}] }}"#
            )
        };
        let file = std::path::Path::new("s.json");
        // The example of `sampling::zsobol`'s module doc.
        let doc = r#"{ "type": "zsobol", "sample_count": 64, "seed": 0 }"#;
        let desc = crate::scene::parse_str(&scene(doc), file).unwrap();
        let s = RenderSettings::from_desc(&desc, file).unwrap();
        assert_eq!((s.sampler, s.spp, s.seed), (SamplerType::ZSobol, 64, 0));
        assert_eq!(s.sampler.name(), "zsobol");
        let desc = crate::scene::parse_str(&scene("{}"), file).unwrap();
        let s = RenderSettings::from_desc(&desc, file).unwrap();
        assert_eq!(s.sampler, SamplerType::ZSobol, "a scene's default");
        let e = crate::scene::parse_str(&scene(r#"{ "type": "sobol" }"#), file).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("independent") && msg.contains("zsobol"),
            "{msg}"
        );
    }
}
