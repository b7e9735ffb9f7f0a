//! Bidirectional scattering distribution functions.
//!
//! # Conventions (Mitsuba 3's, written once here)
//! * Every BSDF works in the **local shading frame**: the shading normal is +z.
//! * `wi` points **towards where the path came from** (the camera side) and `wo` towards the
//!   next vertex (the light side); both are unit vectors pointing away from the surface.
//! * [`Bxdf::eval`] returns `f(wi, wo) · |cos θo|`, the **cosine included**.
//! * [`Bxdf::sample`] returns `weight = eval / pdf` (for delta lobes, the lobe's value / its
//!   discrete probability) and `pdf` in solid angle (for delta lobes, the discrete probability).
//! * Sidedness (docs/conventions.md §5.6): `diffuse`, `conductor`, `roughconductor` are one-sided and black
//!   when `cos θi ≤ 0` or (for reflection) `cos θo ≤ 0`; `dielectric`, `roughdielectric` are
//!   two-sided and swap the IORs when `cos θi < 0`.
//! * A dispersive BSDF ([`Bsdf::is_dispersive`]) uses the hero wavelength's IOR; the integrator
//!   terminates the secondary wavelengths before it calls `sample`/`eval`/`pdf` on one.
//! * `uv` is the hit's surface coordinates ([`crate::shape`]'s, as Mitsuba's `si.uv`), at which
//!   textured parameters ([`crate::texture::Texture`]: reflectance, specular multipliers) are
//!   looked up; a BSDF without textures ignores it.
//! * Random numbers are passed in (`u1`, `u2`); BSDFs own no sampler.
//! * `sample` returns `None` when it produces no usable direction (back-facing microfacet, a
//!   reflection below the horizon, zero pdf). Mitsuba returns such samples with weight 0; both end
//!   the path. So `pdf` integrates to the probability that `sample` succeeds (≤ 1), and it is the
//!   exact density of the directions returned: every non-delta BSDF passes a χ² test
//!   (`crate::sampling::chi2`, run for each BSDF by `tests.rs`).
//! * `BsdfSample::eta` is Mitsuba's `bsdf_sample.eta`: η_t/η_i of the refraction sampled (η on
//!   entering a dielectric, 1/η on leaving), 1 on reflection. Refracted radiance is already scaled
//!   by 1/η_it² in `eval`/`weight` (radiance mode); the integrator's Russian roulette multiplies
//!   its throughput estimate by the running product of `eta`² as Mitsuba's does.
//!
//! # Adding a BSDF
//! Its file (a struct, its description doc, `impl Bxdf`), one arm in `bsdfs!` below, one arm in
//! the scene description and builder, one line in the χ² table of the tests, one arm in the
//! Mitsuba converter, one row in scenes/README.md.
//!
//! # Where neumann deliberately differs from Mitsuba 3.9.1 (sampling only, never `eval`)
//! * Beckmann visible-normal sampling: Mitsuba's `pdf` uses the rational G1 approximation
//!   (< 0.35 % off) in the visible-normal density, which is not quite the density its sampler draws
//!   from; ours uses the exact Smith G1 (erf form) there, so `weight = eval/pdf` exactly and the
//!   estimator is unbiased. `eval` keeps Mitsuba's rational G1.
//! * `roughdielectric` with `sample_visible: false`: Mitsuba 3 samples normals from the widened
//!   (×(1.2 − 0.2√|cos θi|)) distribution but computes the weight as if from the unwidened one
//!   (it omits D/D_widened); we return eval/pdf. Expectations differ by that bias of Mitsuba's.
//! * Lobe choice is `u1 < F` (Mitsuba: `u1 ≤ F`), which only matters at u1 = F = 0.
//! * Dispersion ([`Ior::Sellmeier`]) is a neumann extension: Mitsuba 3.9.1 has one η for all λ.

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod ior;
pub mod microfacet;
pub mod roughconductor;
pub mod roughdielectric;

pub use conductor::Conductor;
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use ior::Ior;
pub use microfacet::MicrofacetDistribution;
pub use roughconductor::RoughConductor;
pub use roughdielectric::RoughDielectric;

use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

/// Result of [`Bsdf::sample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// Sampled direction towards the next vertex, local frame.
    pub wo: Vec3,
    /// Solid-angle density of `wo` (discrete probability for a delta lobe).
    pub pdf: f32,
    /// `eval(wi, wo) / pdf`, cosine included.
    pub weight: SampledSpectrum,
    /// Relative IOR crossed: η_t/η_i on refraction (η on entering glass), 1 on reflection.
    pub eta: f32,
    /// The sampled lobe is a Dirac delta (no NEE, MIS weight 1 for emission it hits).
    pub delta: bool,
}

/// What kind of lobes a BSDF has, for the integrator's decisions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BsdfFlags {
    /// A non-delta lobe: next-event estimation is worthwhile.
    pub smooth: bool,
    /// A Dirac-delta lobe (perfect mirror or refraction).
    pub delta: bool,
    /// Its IOR depends on wavelength: the secondary wavelengths must be terminated first.
    pub dispersive: bool,
    /// [`Bxdf::sample`] reads `u1` (it chooses between lobes). When false its result does not
    /// depend on `u1`, and the integrator skips drawing it.
    pub samples_lobe: bool,
    /// [`Bxdf::sample`] reads `u2` (its lobe spreads over directions); false when every lobe is
    /// a delta.
    pub samples_direction: bool,
}

impl BsdfFlags {
    /// One lobe that spreads over directions.
    pub const SMOOTH: Self = Self {
        smooth: true,
        delta: false,
        dispersive: false,
        samples_lobe: false,
        samples_direction: true,
    };
    /// One delta lobe.
    pub const DELTA: Self = Self {
        smooth: false,
        delta: true,
        dispersive: false,
        samples_lobe: false,
        samples_direction: false,
    };

    /// These flags, dispersive when `d`.
    pub const fn dispersive_if(self, d: bool) -> Self {
        Self {
            dispersive: d,
            ..self
        }
    }

    /// These flags with a choice between two lobes (reflection and transmission).
    pub const fn two_lobes(self) -> Self {
        Self {
            samples_lobe: true,
            ..self
        }
    }
}

/// The contract every BSDF implements (conventions at the top of this module).
pub trait Bxdf {
    fn flags(&self) -> BsdfFlags;

    /// `f(wi, wo) · |cos θo|` at the path's wavelengths; zero for delta lobes.
    fn eval(&self, wl: &SampledWavelengths, uv: Vec2, wi: Vec3, wo: Vec3) -> SampledSpectrum;

    /// Solid-angle density with which `sample` returns `wo` given `wi`; zero for delta lobes.
    fn pdf(&self, wl: &SampledWavelengths, uv: Vec2, wi: Vec3, wo: Vec3) -> f32;

    /// `(eval, pdf)` together (MIS needs both); override when they share work.
    #[inline]
    fn eval_pdf(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        wo: Vec3,
    ) -> (SampledSpectrum, f32) {
        (self.eval(wl, uv, wi, wo), self.pdf(wl, uv, wi, wo))
    }

    /// Importance-sample `wo`; `u1` picks a lobe, `u2` the direction within it.
    fn sample(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample>;
}

/// Declares the closed [`Bsdf`] enum and its [`Bxdf`] dispatch from one list of arms.
macro_rules! bsdfs {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        /// All BSDFs, as a closed enum: no allocation per hit, static dispatch.
        #[derive(Clone, Debug, PartialEq)]
        pub enum Bsdf {
            $($variant($ty)),*
        }

        impl Bxdf for Bsdf {
            #[inline]
            fn flags(&self) -> BsdfFlags {
                match self { $(Bsdf::$variant(b) => b.flags()),* }
            }
            #[inline]
            fn eval(
                &self,
                wl: &SampledWavelengths,
                uv: Vec2,
                wi: Vec3,
                wo: Vec3,
            ) -> SampledSpectrum {
                match self { $(Bsdf::$variant(b) => b.eval(wl, uv, wi, wo)),* }
            }
            #[inline]
            fn pdf(&self, wl: &SampledWavelengths, uv: Vec2, wi: Vec3, wo: Vec3) -> f32 {
                match self { $(Bsdf::$variant(b) => b.pdf(wl, uv, wi, wo)),* }
            }
            #[inline]
            fn eval_pdf(
                &self,
                wl: &SampledWavelengths,
                uv: Vec2,
                wi: Vec3,
                wo: Vec3,
            ) -> (SampledSpectrum, f32) {
                match self { $(Bsdf::$variant(b) => b.eval_pdf(wl, uv, wi, wo)),* }
            }
            #[inline]
            fn sample(
                &self,
                wl: &SampledWavelengths,
                uv: Vec2,
                wi: Vec3,
                u1: f32,
                u2: Vec2,
            ) -> Option<BsdfSample> {
                match self { $(Bsdf::$variant(b) => b.sample(wl, uv, wi, u1, u2)),* }
            }
        }
    };
}

bsdfs! {
    Diffuse(Diffuse),
    Conductor(Conductor),
    RoughConductor(RoughConductor),
    Dielectric(Dielectric),
    RoughDielectric(RoughDielectric),
}

impl Bsdf {
    /// Has a non-delta component, so next-event estimation is worthwhile.
    #[inline]
    pub fn has_smooth(&self) -> bool {
        self.flags().smooth
    }

    /// Its IOR depends on wavelength: the secondary wavelengths must be terminated first.
    #[inline]
    pub fn is_dispersive(&self) -> bool {
        self.flags().dispersive
    }

    /// It transmits light (a dielectric): the only BSDFs that pass light into a closed
    /// shape, so the only ones whose shapes [`crate::shape::Shape::with_interior`] pays off for.
    pub fn transmits(&self) -> bool {
        matches!(self, Bsdf::Dielectric(_) | Bsdf::RoughDielectric(_))
    }

    /// A parameter is a texture, so evaluating the BSDF reads the hit's `uv` (otherwise the
    /// shapes it is on need not compute it: [`crate::shape::Shape::without_uv`]).
    pub fn reads_uv(&self) -> bool {
        let t = |t: &Texture| t.as_spectrum().is_none();
        match self {
            Bsdf::Diffuse(b) => t(&b.reflectance),
            Bsdf::Conductor(b) => t(&b.specular_reflectance),
            Bsdf::RoughConductor(b) => t(&b.specular_reflectance),
            Bsdf::Dielectric(b) => t(&b.specular_reflectance) || t(&b.specular_transmittance),
            Bsdf::RoughDielectric(b) => t(&b.specular_reflectance) || t(&b.specular_transmittance),
        }
    }
}

/// cos θ of a local-frame direction.
#[inline]
pub fn cos_theta(w: Vec3) -> f32 {
    w.z
}

#[cfg(test)]
mod tests;
