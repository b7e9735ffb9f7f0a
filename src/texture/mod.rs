//! Textures: spectra that vary over a surface, looked up at a hit's uv at the path's wavelengths
//! (Mitsuba's `Texture`). A BSDF's reflectance-like parameters are textures; a plain spectrum is
//! the texture that is the same everywhere ([`Texture::Spectrum`]), and costs one branch more
//! than the spectrum itself.
//!
//! uv is the shape's own parameterisation, as Mitsuba's (see [`crate::shape`]): mesh vertex uvs
//! or barycentrics, `(φ/2π, θ/π)` on spheres, `(r, φ/2π)` on disks, `[0, 1]²` on each face of a
//! `rectangle` or `cube`.
//!
//! # Adding a texture
//! Its file (a struct, its description doc, a lookup), one arm in [`Texture`], one arm in the
//! scene description and builder, one in the canonical form and one in the Mitsuba converter,
//! one row in scenes/README.md.

pub mod checkerboard;

pub use checkerboard::Checkerboard;

use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use glam::Vec2;

/// A spectrum-valued function of surface position.
#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    /// The same spectrum everywhere.
    Spectrum(Spectrum),
    /// Two spectra in alternating cells of uv space (Mitsuba's `checkerboard`).
    Checkerboard(Box<Checkerboard>),
}

impl Texture {
    /// The value at surface coordinates `uv` and the path's wavelengths.
    #[inline]
    pub fn eval(&self, uv: Vec2, wl: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Texture::Spectrum(s) => s.eval(wl),
            Texture::Checkerboard(c) => c.at(uv).eval(wl),
        }
    }

    /// The spectrum when the texture is the same everywhere.
    pub fn as_spectrum(&self) -> Option<&Spectrum> {
        match self {
            Texture::Spectrum(s) => Some(s),
            _ => None,
        }
    }
}

impl From<Spectrum> for Texture {
    fn from(s: Spectrum) -> Self {
        Texture::Spectrum(s)
    }
}

impl From<Checkerboard> for Texture {
    fn from(c: Checkerboard) -> Self {
        Texture::Checkerboard(Box::new(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Affine2;

    #[test]
    fn a_spectrum_is_the_same_everywhere() {
        let t = Texture::from(Spectrum::Constant(0.3));
        let wl = SampledWavelengths::sample_visible(0.4);
        for uv in [Vec2::ZERO, Vec2::new(0.7, 0.2), Vec2::new(-3.5, 12.25)] {
            assert_eq!(t.eval(uv, &wl), SampledSpectrum::splat(0.3));
        }
        assert_eq!(t.as_spectrum(), Some(&Spectrum::Constant(0.3)));
    }

    #[test]
    fn a_checkerboard_evaluates_the_spectrum_of_its_cell() {
        let c = Checkerboard {
            color0: Spectrum::from_rgb_reflectance([0.9, 0.1, 0.1]),
            color1: Spectrum::Constant(0.2),
            to_uv: Affine2::IDENTITY,
        };
        let t = Texture::from(c.clone());
        let wl = SampledWavelengths::sample_visible(0.1);
        assert_eq!(t.eval(Vec2::new(0.25, 0.25), &wl), c.color0.eval(&wl));
        assert_eq!(
            t.eval(Vec2::new(0.75, 0.25), &wl),
            SampledSpectrum::splat(0.2)
        );
        assert!(t.as_spectrum().is_none());
    }
}
