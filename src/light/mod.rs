//! Emitters and the choice of one for next-event estimation.
//!
//! | type | parameters | units |
//! |---|---|---|
//! | `area` (on a shape) | `radiance` | W·m⁻²·sr⁻¹·nm⁻¹, one-sided (front = normal side) |
//! | `point` | `position`, `intensity` | W·sr⁻¹·nm⁻¹ |
//! | `directional` | `direction` (of travel), `irradiance` | W·m⁻²·nm⁻¹ perpendicular to the beam |
//! | `constant` | `radiance` | W·m⁻²·sr⁻¹·nm⁻¹ from every direction, at infinity |
//!
//! Conventions follow Mitsuba 3 (docs/conventions.md §4): a delta light (point, directional) has no MIS and
//! is invisible to camera and BSDF rays; the constant environment is occluded by everything.

//!
//! # Contract
//! Each emitter is a struct in its own file implementing [`Emitter`]; [`Light`] is the closed
//! enum the scene stores them in (one arm per type, dispatched statically). An emitter answers
//! for itself: how to sample it from a point ([`Emitter::sample_li`]) and with what density
//! ([`Emitter::pdf_li`]), what it emits towards a viewer who found it by chance (on its surface,
//! [`Emitter::le`]; at infinity, [`Emitter::eval_environment`]), and roughly how much power it
//! has ([`Emitter::power`], for choosing lights) and where it is ([`Emitter::bounds`], for the
//! light BVH). Every query takes the path's `time`; static
//! emitters ignore it.

mod area;
mod constant;
mod directional;
mod point;
mod sampler;

pub use area::AreaLight;
pub use constant::ConstantLight;
pub use directional::DirectionalLight;
pub use point::PointLight;
pub use sampler::{LightBounds, LightSampler, LightSamplerKind};

use crate::accel::Aggregate;
use crate::geometry::{Vec2, Vec3};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

/// What every emitter answers. `aggregate` holds the shapes an area light lies on.
pub trait Emitter {
    /// A Dirac delta in position or direction (point, directional): never hit by a ray, no MIS.
    fn is_delta(&self) -> bool;

    /// At infinity, seen by every ray that escapes the scene.
    fn is_environment(&self) -> bool {
        false
    }

    /// Sample incident illumination at `ref_p` at `time`. A delta emitter has one direction
    /// and ignores `u` (the integrator leaves it undrawn).
    fn sample_li(
        &self,
        aggregate: &Aggregate,
        ref_p: Vec3,
        time: f32,
        wl: &SampledWavelengths,
        u: Vec2,
    ) -> Option<LightSample>;

    /// Solid-angle density with which [`Emitter::sample_li`] would produce the direction from
    /// `ref_p` to the emitter point `p` with normal `n` (area), or any direction (environment).
    fn pdf_li(&self, aggregate: &Aggregate, ref_p: Vec3, time: f32, p: Vec3, n: Vec3) -> f32;

    /// Radiance leaving a point of the emitter's surface with shading normal `n` towards `wo`
    /// (pointing from the surface to the viewer). Zero for emitters without a surface.
    fn le(&self, _n: Vec3, _wo: Vec3, _wl: &SampledWavelengths) -> SampledSpectrum {
        SampledSpectrum::ZERO
    }

    /// Radiance arriving from infinity along `-d` (a ray with direction `d` escaped). Zero for
    /// emitters that are not environments.
    fn eval_environment(&self, _d: Vec3, _wl: &SampledWavelengths) -> SampledSpectrum {
        SampledSpectrum::ZERO
    }

    /// Approximate emitted power (for choosing lights in proportion to it), in the units of a
    /// spectrum mean. `scene_radius` is the radius of the scene's bounding sphere.
    fn power(&self, aggregate: &Aggregate, scene_radius: f32) -> f32;

    /// Where the emitter is and which way it emits, for the light BVH; `None` for a light at
    /// infinity (constant, directional), which the light sampler treats apart.
    fn bounds(&self, _aggregate: &Aggregate) -> Option<LightBounds> {
        None
    }

    /// For a light at infinity, π times the largest irradiance it gives a surface, the scale of
    /// [`LightBounds::importance`] (π² L̄ for the constant environment, π Ē for a directional
    /// light); 0 for bounded lights.
    fn infinite_importance(&self) -> f32 {
        0.0
    }
}

/// A sampled emitter point as seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the reference point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled point (infinite for directional and environment lights).
    pub dist: f32,
    /// Sampled point and its normal (for offsetting the shadow ray end).
    pub p: Vec3,
    pub n: Vec3,
    /// Solid-angle density of `wi` (not including the light selection probability); 1 for deltas.
    pub pdf: f32,
    /// Incident radiance (or for deltas, the irradiance-like value divided by nothing): the
    /// contribution is `li · bsdf.eval(wi) / pdf`.
    pub li: SampledSpectrum,
    pub delta: bool,
}

/// Declares the closed [`Light`] enum and its [`Emitter`] dispatch from one list of arms.
macro_rules! lights {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        /// All emitters, as a closed enum: static dispatch, no allocation.
        #[derive(Clone, Debug)]
        pub enum Light {
            $($variant($ty)),*
        }

        impl Emitter for Light {
            #[inline]
            fn is_delta(&self) -> bool {
                match self { $(Light::$variant(l) => l.is_delta()),* }
            }
            #[inline]
            fn is_environment(&self) -> bool {
                match self { $(Light::$variant(l) => l.is_environment()),* }
            }
            #[inline]
            fn sample_li(
                &self,
                aggregate: &Aggregate,
                ref_p: Vec3,
                time: f32,
                wl: &SampledWavelengths,
                u: Vec2,
            ) -> Option<LightSample> {
                match self { $(Light::$variant(l) => l.sample_li(aggregate, ref_p, time, wl, u)),* }
            }
            #[inline]
            fn pdf_li(&self, aggregate: &Aggregate, ref_p: Vec3, time: f32, p: Vec3, n: Vec3) -> f32 {
                match self { $(Light::$variant(l) => l.pdf_li(aggregate, ref_p, time, p, n)),* }
            }
            #[inline]
            fn le(&self, n: Vec3, wo: Vec3, wl: &SampledWavelengths) -> SampledSpectrum {
                match self { $(Light::$variant(l) => l.le(n, wo, wl)),* }
            }
            #[inline]
            fn eval_environment(&self, d: Vec3, wl: &SampledWavelengths) -> SampledSpectrum {
                match self { $(Light::$variant(l) => l.eval_environment(d, wl)),* }
            }
            fn power(&self, aggregate: &Aggregate, scene_radius: f32) -> f32 {
                match self { $(Light::$variant(l) => l.power(aggregate, scene_radius)),* }
            }
            fn bounds(&self, aggregate: &Aggregate) -> Option<LightBounds> {
                match self { $(Light::$variant(l) => l.bounds(aggregate)),* }
            }
            fn infinite_importance(&self) -> f32 {
                match self { $(Light::$variant(l) => l.infinite_importance()),* }
            }
        }
    };
}

lights! {
    Area(AreaLight),
    Point(PointLight),
    Directional(DirectionalLight),
    Constant(ConstantLight),
}
