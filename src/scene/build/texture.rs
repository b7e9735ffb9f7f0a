//! Reflectance-like parameters: spectra and textures.

use super::{Builder, Result, Role};
use crate::geometry::Transform;
use crate::scene::desc::{CheckerboardDesc, TextureDesc};
use crate::texture::{Checkerboard, Texture};
use glam::{Affine2, Mat2, Vec2};

impl Builder<'_> {
    /// A texture whose colours are read in `role` (docs/conventions.md §3.1).
    pub(super) fn texture(&self, d: &TextureDesc, role: Role, path: &str) -> Result<Texture> {
        match d {
            TextureDesc::Spectrum(s) => Ok(Texture::Spectrum(self.spectrum(s, role, path)?)),
            TextureDesc::Checkerboard(c) => Ok(Checkerboard {
                color0: self.spectrum(&c.color0, role, &format!("{path}.color0"))?,
                color1: self.spectrum(&c.color1, role, &format!("{path}.color1"))?,
                to_uv: uv_map(&self.to_uv(c, path)?),
            }
            .into()),
        }
    }

    /// The `to_uv` chain's product, the 4×4 that the canonical form writes.
    pub(super) fn to_uv(&self, c: &CheckerboardDesc, path: &str) -> Result<Transform> {
        self.transform(&c.to_uv, &format!("{path}.to_uv"))
    }
}

/// The 2D affine map of a 4×4 transform applied to points (u, v, 0): its upper-left 2×2 block
/// and the first two entries of its translation column, as Mitsuba's `Transform4f::extract`.
pub(super) fn uv_map(t: &Transform) -> Affine2 {
    let m = t.m;
    Affine2::from_mat2_translation(
        Mat2::from_cols(
            m.x_axis.truncate().truncate(),
            m.y_axis.truncate().truncate(),
        ),
        Vec2::new(m.w_axis.x, m.w_axis.y),
    )
}
