//! Bidirectional scattering distribution functions.
//!
//! # Conventions (Mitsuba 3's, written once here)
//! * Every BSDF works in the **local shading frame**: the shading normal is +z.
//! * `wi` points **towards where the path came from** (the camera side) and `wo` towards the
//!   next vertex (the light side); both are unit vectors pointing away from the surface.
//! * [`Bsdf::eval`] returns `f(wi, wo) · |cos θo|`, the **cosine included**.
//! * [`Bsdf::sample`] returns `weight = eval / pdf` (for delta lobes, the lobe's value / its
//!   discrete probability) and `pdf` in solid angle (for delta lobes, the discrete probability).
//! * Sidedness (MITSUBA.md §7): `diffuse`, `conductor`, `roughconductor` are one-sided and black
//!   when `cos θi ≤ 0` or (for reflection) `cos θo ≤ 0`; `dielectric`, `roughdielectric` are
//!   two-sided and swap the IORs when `cos θi < 0`.
//! * A dispersive BSDF ([`Bsdf::is_dispersive`]) uses the hero wavelength's IOR; the integrator
//!   terminates the secondary wavelengths before it calls `sample`/`eval`/`pdf` on one.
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

/// All BSDFs, as a closed enum: no allocation per hit, static dispatch.
#[derive(Clone, Debug, PartialEq)]
pub enum Bsdf {
    Diffuse(Diffuse),
    Conductor(Conductor),
    RoughConductor(RoughConductor),
    Dielectric(Dielectric),
    RoughDielectric(RoughDielectric),
}

/// Dispatch one method call to every variant.
macro_rules! dispatch {
    ($self:ident, $b:ident => $e:expr) => {
        match $self {
            Bsdf::Diffuse($b) => $e,
            Bsdf::Conductor($b) => $e,
            Bsdf::RoughConductor($b) => $e,
            Bsdf::Dielectric($b) => $e,
            Bsdf::RoughDielectric($b) => $e,
        }
    };
}

impl Bsdf {
    /// `f(wi, wo) · |cos θo|` at the path's wavelengths; zero for delta lobes.
    #[inline]
    pub fn eval(&self, wl: &SampledWavelengths, wi: Vec3, wo: Vec3) -> SampledSpectrum {
        dispatch!(self, b => b.eval(wl, wi, wo))
    }

    /// Solid-angle density with which `sample` returns `wo` given `wi`; zero for delta lobes.
    #[inline]
    pub fn pdf(&self, wl: &SampledWavelengths, wi: Vec3, wo: Vec3) -> f32 {
        dispatch!(self, b => b.pdf(wl, wi, wo))
    }

    /// `(eval, pdf)` together, cheaper than two calls for the microfacet BSDFs (MIS needs both).
    #[inline]
    pub fn eval_pdf(&self, wl: &SampledWavelengths, wi: Vec3, wo: Vec3) -> (SampledSpectrum, f32) {
        match self {
            Bsdf::RoughConductor(b) => b.eval_pdf(wl, wi, wo),
            Bsdf::RoughDielectric(b) => b.eval_pdf(wl, wi, wo),
            _ => (self.eval(wl, wi, wo), self.pdf(wl, wi, wo)),
        }
    }

    /// Importance-sample `wo`; `u1` picks a lobe, `u2` the direction within it.
    #[inline]
    pub fn sample(
        &self,
        wl: &SampledWavelengths,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        dispatch!(self, b => b.sample(wl, wi, u1, u2))
    }

    /// Has a non-delta component, so next-event estimation is worthwhile.
    #[inline]
    pub fn has_smooth(&self) -> bool {
        match self {
            Bsdf::Diffuse(_) | Bsdf::RoughConductor(_) | Bsdf::RoughDielectric(_) => true,
            Bsdf::Conductor(_) | Bsdf::Dielectric(_) => false,
        }
    }

    /// Its IOR depends on wavelength: the secondary wavelengths must be terminated first.
    #[inline]
    pub fn is_dispersive(&self) -> bool {
        match self {
            Bsdf::Dielectric(b) => b.is_dispersive(),
            Bsdf::RoughDielectric(b) => b.is_dispersive(),
            Bsdf::Diffuse(_) | Bsdf::Conductor(_) | Bsdf::RoughConductor(_) => false,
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
