//! From the description to the render scene: resolves references, checks every value's range
//! (errors carry the JSON path), loads meshes, builds the BVH and the light sampler.

//!
//! One `impl Builder` block per part of the description: [`spectrum`], [`texture`],
//! [`transform`], [`bsdf`], [`shape`] and [`sensor`]; this file holds the value checks they
//! share and [`build`] itself.
//! [`canonical`] writes out the description as the builder reads it.

mod bsdf;
mod canonical;
mod sensor;
mod shape;
mod spectrum;
mod texture;
mod transform;

pub use canonical::{canonical, canonical_at};

use super::desc::*;
use super::{Scene, SceneError};
use crate::accel::Aggregate;
use crate::anim::Motion;
use crate::bsdf::{Bsdf, Diffuse};
use crate::geometry::Vec3;
use crate::light::{
    AreaLight, ConstantLight, DirectionalLight, Emitter, Light, LightSampler, LightSamplerKind,
    PointLight,
};
use crate::spectrum::Spectrum;
use std::collections::HashMap;
use std::path::Path;

type Result<T> = std::result::Result<T, SceneError>;

/// Largest magnitude of a world-space coordinate (geometry, lights, the camera's rays). The
/// watertight triangle test multiplies three coordinates relative to the ray's origin (its
/// `t·det`), which overflows f32 beyond a few 10¹² and makes every triangle miss, silently:
/// the Cornell box renders the same image at every uniform scale from 1e-12 to 1e11
/// (tests/bad_input.rs) and a black one at 1e15. Squared distances are then far from overflow.
pub const MAX_COORDINATE: f32 = 1e12;

/// Largest emitted spectral value at any wavelength (radiance, intensity or irradiance, per
/// nm): the estimator multiplies emission by weights (1/pdf of the wavelengths, BSDF over pdf,
/// 1/pick probability), and this leaves them 3·10⁸ of f32's range, so a sample is not lost
/// to overflow.
pub const MAX_EMISSION: f32 = 1e30;

/// How a spectrum-valued parameter is read (docs/conventions.md §3.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    /// Reflectance-like, bounded in [0, 1]; a number is a constant.
    Reflectance,
    /// Unbounded, e.g. a complex IOR's η or k; a number is a constant; RGB is refused
    /// (Mitsuba clamps RGB IORs to [0, 1] silently: docs/conventions.md §3.9).
    Unbounded,
    /// Emission; a number v means v·D65 and RGB is D65-based (docs/conventions.md §3.8).
    Illuminant,
}

struct Builder<'a> {
    desc: &'a SceneDesc,
    file: &'a Path,
    base_dir: &'a Path,
    bsdfs: Vec<Bsdf>,
    named_bsdf: HashMap<String, u32>,
    /// Canonical form only: resolve keyed transforms at this time ([`canonical_at`]).
    at_time: Option<f32>,
    /// Triangles of the meshes loaded so far (what their BVH will need).
    triangles: std::cell::Cell<u64>,
}

/// Build the render scene from a parsed description.
pub fn build(desc: &SceneDesc, file: &Path, base_dir: &Path) -> Result<Scene> {
    Builder::new(desc, file, base_dir).build()
}

fn fmt_num(v: f32) -> String {
    format!("{v}")
}

impl<'a> Builder<'a> {
    fn new(desc: &'a SceneDesc, file: &'a Path, base_dir: &'a Path) -> Self {
        Builder {
            desc,
            file,
            base_dir,
            bsdfs: Vec::new(),
            named_bsdf: HashMap::new(),
            at_time: None,
            triangles: std::cell::Cell::new(0),
        }
    }
}

impl Builder<'_> {
    fn err(&self, path: impl Into<String>, msg: impl Into<String>) -> SceneError {
        SceneError::new(self.file, path, msg)
    }

    fn check(&self, ok: bool, path: &str, msg: impl FnOnce() -> String) -> Result<()> {
        if ok {
            Ok(())
        } else {
            Err(self.err(path, msg()))
        }
    }

    fn finite(&self, v: f32, path: &str) -> Result<f32> {
        self.check(v.is_finite(), path, || {
            format!("must be a finite number, got {v}")
        })?;
        Ok(v)
    }

    fn positive(&self, v: f32, path: &str) -> Result<f32> {
        self.finite(v, path)?;
        self.check(v > 0.0, path, || format!("must be > 0, got {}", fmt_num(v)))?;
        Ok(v)
    }

    fn non_negative(&self, v: f32, path: &str) -> Result<f32> {
        self.finite(v, path)?;
        self.check(v >= 0.0, path, || {
            format!("must be >= 0, got {}", fmt_num(v))
        })?;
        Ok(v)
    }

    fn vec3(&self, v: [f32; 3], path: &str) -> Result<Vec3> {
        self.check(v.iter().all(|x| x.is_finite()), path, || {
            format!("must be finite, got {v:?}")
        })?;
        Ok(Vec3::from_array(v))
    }

    fn build(&mut self) -> Result<Scene> {
        let desc = self.desc;
        let mut shapes = Vec::with_capacity(desc.shapes.len());
        let mut shape_bsdf = Vec::with_capacity(desc.shapes.len());
        let mut shape_light = Vec::with_capacity(desc.shapes.len());
        let mut lights = Vec::new();
        let mut black: Option<u32> = None;
        let mut grey: Option<u32> = None;

        // The JSON path of each light's emission, for the checks of its derived quantities.
        let mut light_paths = Vec::new();
        for (i, sd) in desc.shapes.iter().enumerate() {
            let path = format!("shapes[{i}]");
            let shape = self.shape(sd, &path)?;
            self.within_extent(&shape.bounds(), &path)?;
            let c = &sd.common;
            let emitter = match &c.emitter {
                Some(e) => Some(self.spectrum(
                    &e.radiance,
                    Role::Illuminant,
                    &format!("{path}.emitter.radiance"),
                )?),
                None => None,
            };
            let bsdf = match &c.bsdf {
                Some(r) => self.bsdf_ref(r, &format!("{path}.bsdf"))?,
                // Mitsuba: black for emitters, diffuse 0.5 otherwise.
                None if emitter.is_some() => *black.get_or_insert_with(|| {
                    self.bsdfs.push(Bsdf::Diffuse(Diffuse {
                        reflectance: Spectrum::Constant(0.0).into(),
                    }));
                    (self.bsdfs.len() - 1) as u32
                }),
                None => *grey.get_or_insert_with(|| {
                    self.bsdfs.push(Bsdf::Diffuse(Diffuse {
                        reflectance: Spectrum::Constant(0.5).into(),
                    }));
                    (self.bsdfs.len() - 1) as u32
                }),
            };
            shape_bsdf.push(bsdf);
            shape_light.push(emitter.map(|radiance| {
                light_paths.push(format!("{path}.emitter.radiance"));
                lights.push(Light::Area(AreaLight {
                    shape: i as u32,
                    radiance,
                }));
                lights.len() - 1
            }));
            // The BSDF is the only reader of a hit's surface coordinates; only a transmissive
            // one makes next-event estimation look into a closed shape.
            let b = &self.bsdfs[bsdf as usize];
            let shape = if b.reads_uv() {
                shape
            } else {
                shape.without_uv()
            };
            shapes.push(if b.transmits() {
                shape.with_interior()
            } else {
                shape
            });
        }

        let mut env_lights = Vec::new();
        for (i, ed) in desc.emitters.iter().enumerate() {
            let path = format!("emitters[{i}]");
            let light = match ed {
                EmitterDesc::Point(p) => {
                    let position = self.vec3(p.position, &format!("{path}.position"))?;
                    let motion =
                        self.motion(&p.to_world, &format!("{path}.to_world"), |_, _| Ok(()))?;
                    let (position, motion) = match motion {
                        Motion::Static(t) => (t.point(position), None),
                        Motion::Animated(a) => (position, Some(Box::new(a))),
                    };
                    Light::Point(PointLight {
                        position,
                        intensity: self.spectrum(
                            &p.intensity,
                            Role::Illuminant,
                            &format!("{path}.intensity"),
                        )?,
                        motion,
                    })
                }
                EmitterDesc::Directional(dl) => {
                    let d = self.vec3(dl.direction, &format!("{path}.direction"))?;
                    self.check(d.length() > 0.0, &format!("{path}.direction"), || {
                        "must not be zero".into()
                    })?;
                    let motion =
                        self.motion(&dl.to_world, &format!("{path}.to_world"), |_, _| Ok(()))?;
                    let (direction, motion) = match motion {
                        Motion::Static(t) => (t.vector(d).normalize(), None),
                        Motion::Animated(a) => (d.normalize(), Some(Box::new(a))),
                    };
                    Light::Directional(DirectionalLight {
                        direction,
                        irradiance: self.spectrum(
                            &dl.irradiance,
                            Role::Illuminant,
                            &format!("{path}.irradiance"),
                        )?,
                        motion,
                    })
                }
                EmitterDesc::Constant(cd) => {
                    // Mitsuba allows one environment emitter per scene.
                    if !env_lights.is_empty() {
                        return Err(
                            self.err(path, "only one `constant` environment emitter is allowed")
                        );
                    }
                    env_lights.push(lights.len());
                    Light::Constant(ConstantLight {
                        radiance: self.spectrum(
                            &cd.radiance,
                            Role::Illuminant,
                            &format!("{path}.radiance"),
                        )?,
                    })
                }
            };
            light_paths.push(match ed {
                EmitterDesc::Point(_) => format!("{path}.intensity"),
                EmitterDesc::Directional(_) => format!("{path}.irradiance"),
                EmitterDesc::Constant(_) => format!("{path}.radiance"),
            });
            lights.push(light);
        }

        // Named spectra and BSDFs that nothing references are still checked, so a typo in one
        // is reported rather than ignored. A spectrum's valid range depends on the role of the
        // field that uses it; as emission, every well-formed spectrum is accepted, so that is
        // the structural check for unreferenced ones (referenced ones were checked in role).
        for (id, s) in &desc.spectra {
            if matches!(s, SpectrumDesc::Ref(_)) {
                return Err(self.err(
                    format!("spectra.{id}"),
                    "a named spectrum cannot be a reference",
                ));
            }
            self.spectrum(s, Role::Illuminant, &format!("spectra.{id}"))?;
        }
        for (id, b) in &desc.bsdfs {
            if !self.named_bsdf.contains_key(id) {
                self.bsdf(b, &format!("bsdfs.{id}"))?;
            }
        }

        let camera = self.camera()?;
        let aggregate = Aggregate::new(shapes);
        let (_, radius) = aggregate.bounds().bounding_sphere();
        let powers: Vec<f32> = lights
            .iter()
            .map(|l| l.power(&aggregate, radius.max(1e-3)))
            .collect();
        let bounds: Vec<_> = lights.iter().map(|l| l.bounds(&aggregate)).collect();
        let infinite: Vec<f32> = lights.iter().map(|l| l.infinite_importance()).collect();
        self.lights_derived(&light_paths, &powers, &bounds, &infinite)?;
        let kind = match &desc.integrator {
            IntegratorDesc::Path(p) => match p.light_sampler {
                LightSamplerDesc::Bvh => LightSamplerKind::Bvh,
                LightSamplerDesc::BvhAdaptive => LightSamplerKind::BvhAdaptive,
                LightSamplerDesc::Power => LightSamplerKind::Power,
                LightSamplerDesc::Uniform => LightSamplerKind::Uniform,
            },
        };
        let light_sampler = LightSampler::with_infinite(kind, &powers, &bounds, &infinite);

        Ok(Scene {
            aggregate,
            bsdfs: std::mem::take(&mut self.bsdfs),
            shape_bsdf,
            shape_light,
            lights,
            light_sampler,
            env_lights,
            camera,
        })
    }
}

impl Builder<'_> {
    /// `b` (a shape's or light's world box) lies within ±[`MAX_COORDINATE`].
    fn within_extent(&self, b: &crate::geometry::Aabb, path: &str) -> Result<()> {
        let m = b.min.abs().max(b.max.abs()).max_element();
        self.check(m <= MAX_COORDINATE, path, || {
            format!(
                "lies beyond ±{MAX_COORDINATE:e} (its bounds reach {m:e}): the triangle test's products of three coordinates would overflow 32-bit floats"
            )
        })
    }

    /// What the light sampler multiplies together: each light's power (emission × area, or
    /// × the scene's cross-section for lights at infinity), their sum, and the importance of
    /// lights at infinity must be finite; a point light must lie within the scene's extent.
    fn lights_derived(
        &self,
        paths: &[String],
        powers: &[f32],
        bounds: &[Option<crate::light::LightBounds>],
        infinite: &[f32],
    ) -> Result<()> {
        let mut total = 0.0f64;
        for (i, path) in paths.iter().enumerate() {
            let p = powers[i];
            self.check(p.is_finite() && infinite[i].is_finite(), path, || {
                format!(
                    "the light's power ({p:e}: its emission times its area, or the scene's cross-section for a light at infinity) overflows 32-bit floats"
                )
            })?;
            if let Some(b) = &bounds[i] {
                self.within_extent(&b.bounds, path.rsplit_once('.').map_or(path, |(p, _)| p))?;
            }
            total += p as f64;
            self.check(total <= f32::MAX as f64, path, || {
                "the lights' total power overflows 32-bit floats".into()
            })?;
        }
        Ok(())
    }
}

/// "unknown bsdf id `x`; defined in `bsdfs`: a, b" (or "none").
fn unknown_id<'a>(
    kind: &str,
    id: &str,
    table: &str,
    known: impl Iterator<Item = &'a String>,
) -> String {
    let known: Vec<&str> = known.map(|s| s.as_str()).collect();
    let list = if known.is_empty() {
        "none".to_string()
    } else {
        known.join(", ")
    };
    format!("unknown {kind} id `{id}`; defined in `{table}`: {list}")
}

#[cfg(test)]
mod tests;
