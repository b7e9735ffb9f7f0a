//! The colour conversions the film needs, behind one private seam.
//!
//! The CIE tables live in `spectrum::cie`; the film reaches them only through this file, so the
//! hot path (`rgb_sum`, once per camera sample over its eight lanes) has one place to look at.

use glam::Vec3;

/// `M_XYZ→sRGB · x̄ȳz̄(λ)` (docs/conventions.md §2.1): the 5 nm table by direct index arithmetic, 0 outside.
#[cfg(test)]
pub(crate) use crate::spectrum::cie::rgb_bar;
/// `Σ_k v_k · rgb_bar(λ_k)` over a path's lanes.
pub(crate) use crate::spectrum::cie::rgb_sum;
pub(crate) use crate::spectrum::cie::{CIE_Y_NORMALIZATION, SRGB_TO_XYZ, XYZ_TO_SRGB};

/// Linear sRGB planes from X, Y, Z planes (`XYZ_TO_SRGB` per pixel), for display.
pub fn xyz_planes_to_srgb(x: &[f32], y: &[f32], z: &[f32]) -> [Vec<f32>; 3] {
    let n = x.len().min(y.len()).min(z.len());
    let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    for i in 0..n {
        let v = XYZ_TO_SRGB * Vec3::new(x[i], y[i], z[i]);
        out[0][i] = v.x;
        out[1][i] = v.y;
        out[2][i] = v.z;
    }
    out
}

/// The sRGB opto-electronic transfer function (IEC 61966-2-1), for 8-bit previews.
#[inline]
pub fn srgb_oetf(v: f32) -> f32 {
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear value → 8-bit sRGB code, after `exposure`, clamped to [0, 1]; NaN maps to 0.
#[inline]
pub fn encode_srgb8(v: f32, exposure: f32) -> u8 {
    let v = v * exposure;
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (srgb_oetf(v) * 255.0 + 0.5) as u8
}

/// Rec.709/sRGB luminance weights (the middle row of `SRGB_TO_XYZ`).
pub const LUMINANCE: Vec3 = Vec3::new(0.212671, 0.715160, 0.072169);
