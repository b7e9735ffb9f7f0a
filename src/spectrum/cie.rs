//! CIE 1931 2° colour matching functions and the CIE D65 illuminant, tabulated every 5 nm over
//! 360–830 nm (95 nodes), linearly interpolated and zero outside — exactly how Mitsuba 3's
//! spectral variants evaluate them (docs/conventions.md §2.1, §3.3).
//!
//! The x̄ȳz̄ values are the standard CIE 1931 data at 5 nm (the 1 nm table decimated), as used by
//! both Mitsuba (`src/core/spectrum.cpp`) and its `rgb2spec_opt` fit (`details/cie1931.h`).
//! The nodes are kept in `f64`, as published and as the coefficient-table fit
//! (`src/bin/rgb2spec_opt/`) reads them; the renderer reads `f32` copies rounded from them, which
//! is how Mitsuba's `Float(0.0001299)` literals round too.

// The published constants are kept digit for digit, even where f32 cannot hold them all.
#![allow(clippy::excessive_precision)]

use glam::{Mat3, Vec3};

/// Number of table nodes, Mitsuba's `MI_CIE_SAMPLES`.
pub const CIE_SAMPLES: usize = 95;
/// First node (nm), `MI_CIE_MIN`.
pub const CIE_MIN: f32 = 360.0;
/// Last node (nm), `MI_CIE_MAX`.
pub const CIE_MAX: f32 = 830.0;
/// Node spacing (nm).
pub const CIE_STEP: f32 = 5.0;

/// `MI_CIE_Y_NORMALIZATION`: makes a unit spectrum integrate to Y ≈ 1 (1.00100 with the
/// piecewise-linear 5 nm ȳ, whose own integral is 106.857; see docs/conventions.md §2.2).
pub const CIE_Y_NORMALIZATION: f32 = 1.0 / 106.7502593994140625;

/// `MI_CIE_D65_NORMALIZATION`: D65 (100 at 560 nm) times this has luminance ≈ 1.
pub const D65_NORMALIZATION: f32 = 1.0 / 98.99741751876255;

/// XYZ → linear sRGB / Rec. 709 (D65 white), Mitsuba's `xyz_to_srgb`. glam is column-major, so
/// each `Vec3` below is a *column*; the rows are `[3.240479, −1.537150, −0.498535]`, … .
pub const XYZ_TO_SRGB: Mat3 = Mat3::from_cols(
    Vec3::new(3.240479, -0.969256, 0.055648),
    Vec3::new(-1.537150, 1.875991, -0.204043),
    Vec3::new(-0.498535, 0.041556, 1.057311),
);

/// Linear sRGB → XYZ, Mitsuba's `srgb_to_xyz` (columns; rows are `[0.412453, 0.357580, 0.180423]`, …).
pub const SRGB_TO_XYZ: Mat3 = Mat3::from_cols(
    Vec3::new(0.412453, 0.212671, 0.019334),
    Vec3::new(0.357580, 0.715160, 0.119193),
    Vec3::new(0.180423, 0.072169, 0.950227),
);

/// Rows of [`XYZ_TO_SRGB`] in `f64`: the linear-sRGB matching functions are formed from the nodes
/// in `f64`, and the table fit uses them as its reference data (`xyz_to_srgb` there).
pub const XYZ_TO_SRGB_F64: [[f64; 3]; 3] = [
    [3.240479, -1.537150, -0.498535],
    [-0.969256, 1.875991, 0.041556],
    [0.055648, -0.204043, 1.057311],
];

/// CIE 1931 2° x̄, ȳ, z̄ at 360, 365, …, 830 nm.
#[rustfmt::skip]
pub const CIE1931_XYZ: [[f64; 3]; CIE_SAMPLES] = [
    [0.0001299, 0.000003917, 0.0006061], // 360
    [0.0002321, 0.000006965, 0.001086], // 365
    [0.0004149, 0.00001239, 0.001946], // 370
    [0.0007416, 0.00002202, 0.003486], // 375
    [0.001368, 0.000039, 0.006450001], // 380
    [0.002236, 0.000064, 0.01054999], // 385
    [0.004243, 0.00012, 0.02005001], // 390
    [0.00765, 0.000217, 0.03621], // 395
    [0.01431, 0.000396, 0.06785001], // 400
    [0.02319, 0.00064, 0.1102], // 405
    [0.04351, 0.00121, 0.2074], // 410
    [0.07763, 0.00218, 0.3713], // 415
    [0.13438, 0.004, 0.6456], // 420
    [0.21477, 0.0073, 1.0390501], // 425
    [0.2839, 0.0116, 1.3856], // 430
    [0.3285, 0.01684, 1.62296], // 435
    [0.34828, 0.023, 1.74706], // 440
    [0.34806, 0.0298, 1.7826], // 445
    [0.3362, 0.038, 1.77211], // 450
    [0.3187, 0.048, 1.7441], // 455
    [0.2908, 0.06, 1.6692], // 460
    [0.2511, 0.0739, 1.5281], // 465
    [0.19536, 0.09098, 1.28764], // 470
    [0.1421, 0.1126, 1.0419], // 475
    [0.09564, 0.13902, 0.8129501], // 480
    [0.05795001, 0.1693, 0.6162], // 485
    [0.03201, 0.20802, 0.46518], // 490
    [0.0147, 0.2586, 0.3533], // 495
    [0.0049, 0.323, 0.272], // 500
    [0.0024, 0.4073, 0.2123], // 505
    [0.0093, 0.503, 0.1582], // 510
    [0.0291, 0.6082, 0.1117], // 515
    [0.06327, 0.71, 0.07824999], // 520
    [0.1096, 0.7932, 0.05725001], // 525
    [0.1655, 0.862, 0.04216], // 530
    [0.2257499, 0.9148501, 0.02984], // 535
    [0.2904, 0.954, 0.0203], // 540
    [0.3597, 0.9803, 0.0134], // 545
    [0.4334499, 0.9949501, 0.008749999], // 550
    [0.5120501, 1.0, 0.005749999], // 555
    [0.5945, 0.995, 0.0039], // 560
    [0.6784, 0.9786, 0.002749999], // 565
    [0.7621, 0.952, 0.0021], // 570
    [0.8425, 0.9154, 0.0018], // 575
    [0.9163, 0.87, 0.001650001], // 580
    [0.9786, 0.8163, 0.0014], // 585
    [1.0263, 0.757, 0.0011], // 590
    [1.0567, 0.6949, 0.001], // 595
    [1.0622, 0.631, 0.0008], // 600
    [1.0456, 0.5668, 0.0006], // 605
    [1.0026, 0.503, 0.00034], // 610
    [0.9384, 0.4412, 0.00024], // 615
    [0.8544499, 0.381, 0.00019], // 620
    [0.7514, 0.321, 0.0001], // 625
    [0.6424, 0.265, 0.00004999999], // 630
    [0.5419, 0.217, 0.00003], // 635
    [0.4479, 0.175, 0.00002], // 640
    [0.3608, 0.1382, 0.00001], // 645
    [0.2835, 0.107, 0.0], // 650
    [0.2187, 0.0816, 0.0], // 655
    [0.1649, 0.061, 0.0], // 660
    [0.1212, 0.04458, 0.0], // 665
    [0.0874, 0.032, 0.0], // 670
    [0.0636, 0.0232, 0.0], // 675
    [0.04677, 0.017, 0.0], // 680
    [0.0329, 0.01192, 0.0], // 685
    [0.0227, 0.00821, 0.0], // 690
    [0.01584, 0.005723, 0.0], // 695
    [0.01135916, 0.004102, 0.0], // 700
    [0.008110916, 0.002929, 0.0], // 705
    [0.005790346, 0.002091, 0.0], // 710
    [0.004109457, 0.001484, 0.0], // 715
    [0.002899327, 0.001047, 0.0], // 720
    [0.00204919, 0.00074, 0.0], // 725
    [0.001439971, 0.00052, 0.0], // 730
    [0.0009999493, 0.0003611, 0.0], // 735
    [0.0006900786, 0.0002492, 0.0], // 740
    [0.0004760213, 0.0001719, 0.0], // 745
    [0.0003323011, 0.00012, 0.0], // 750
    [0.0002348261, 0.0000848, 0.0], // 755
    [0.0001661505, 0.00006, 0.0], // 760
    [0.000117413, 0.0000424, 0.0], // 765
    [0.00008307527, 0.00003, 0.0], // 770
    [0.00005870652, 0.0000212, 0.0], // 775
    [0.00004150994, 0.00001499, 0.0], // 780
    [0.00002935326, 0.0000106, 0.0], // 785
    [0.00002067383, 0.0000074657, 0.0], // 790
    [0.00001455977, 0.0000052578, 0.0], // 795
    [0.00001025398, 0.0000037029, 0.0], // 800
    [0.000007221456, 0.0000026078, 0.0], // 805
    [0.000005085868, 0.0000018366, 0.0], // 810
    [0.000003581652, 0.0000012934, 0.0], // 815
    [0.000002522525, 0.00000091093, 0.0], // 820
    [0.000001776509, 0.00000064153, 0.0], // 825
    [0.000001251141, 0.00000045181, 0.0], // 830
];

/// CIE standard illuminant D65, relative spectral power (100 at 560 nm), at 360, 365, …, 830 nm.
#[rustfmt::skip]
pub const CIE_D65: [f64; CIE_SAMPLES] = [
    46.6383, 49.3637, 52.0891, 51.0323, 49.9755, 52.3118, 54.6482, 68.7015,
    82.7549, 87.1204, 91.486, 92.4589, 93.4318, 90.057, 86.6823, 95.7736,
    104.865, 110.936, 117.008, 117.41, 117.812, 116.336, 114.861, 115.392,
    115.923, 112.367, 108.811, 109.082, 109.354, 108.578, 107.802, 106.296,
    104.79, 106.239, 107.689, 106.047, 104.405, 104.225, 104.046, 102.023,
    100.0, 98.1671, 96.3342, 96.0611, 95.788, 92.2368, 88.6856, 89.3459,
    90.0062, 89.8026, 89.5991, 88.6489, 87.6987, 85.4936, 83.2886, 83.4939,
    83.6992, 81.863, 80.0268, 80.1207, 80.2146, 81.2462, 82.2778, 80.281,
    78.2842, 74.0027, 69.7213, 70.6652, 71.6091, 72.979, 74.349, 67.9765,
    61.604, 65.7448, 69.8856, 72.4863, 75.087, 69.3398, 63.5927, 55.0054,
    46.4182, 56.6118, 66.8054, 65.0941, 63.3828, 63.8434, 64.304, 61.8779,
    59.4519, 55.7054, 51.959, 54.6998, 57.4406, 58.8765, 60.3125,
];

/// `f32` node tables read by the renderer: x̄ȳz̄, the same mapped to linear sRGB
/// (matrix applied at the nodes, then interpolated — equivalent to applying it afterwards), D65.
struct Nodes {
    xyz: [[f32; 3]; CIE_SAMPLES],
    rgb: [[f32; 3]; CIE_SAMPLES],
    d65: [f32; CIE_SAMPLES],
}

const fn build_nodes() -> Nodes {
    let mut n = Nodes {
        xyz: [[0.0; 3]; CIE_SAMPLES],
        rgb: [[0.0; 3]; CIE_SAMPLES],
        d65: [0.0; CIE_SAMPLES],
    };
    let mut i = 0;
    while i < CIE_SAMPLES {
        let v = CIE1931_XYZ[i];
        let mut c = 0;
        while c < 3 {
            n.xyz[i][c] = v[c] as f32;
            let m = XYZ_TO_SRGB_F64[c];
            n.rgb[i][c] = (m[0] * v[0] + m[1] * v[1] + m[2] * v[2]) as f32;
            c += 1;
        }
        n.d65[i] = CIE_D65[i] as f32;
        i += 1;
    }
    n
}

static NODES: Nodes = build_nodes();

/// Node intervals per nanometre: `t = (λ − 360) · NODES_PER_NM` is the position in the table.
const NODES_PER_NM: f32 = (CIE_SAMPLES - 1) as f32 / (CIE_MAX - CIE_MIN);

/// Left node index and weight of the right node for `lambda`, or `None` outside [360, 830].
/// Direct index arithmetic as in Mitsuba (`t = (λ − 360)·94/470`, `i0 = min(⌊t⌋, 93)`), no search.
#[inline(always)]
fn locate(lambda: f32) -> Option<(usize, f32)> {
    // `contains` is false for NaN too.
    if !(CIE_MIN..=CIE_MAX).contains(&lambda) {
        return None;
    }
    let t = (lambda - CIE_MIN) * NODES_PER_NM;
    // SAFETY: λ ∈ [360, 830] puts t in [0, 94] (and 470·NODES_PER_NM rounds to 94 at most a few
    // ulps either way), finite and inside u32: the truncation `t as usize` would do, without
    // its saturation checks for NaN and out-of-range values.
    let i = (unsafe { t.to_int_unchecked::<u32>() } as usize).min(CIE_SAMPLES - 2);
    Some((i, t - i as f32))
}

#[inline(always)]
fn lerp3(tab: &[[f32; 3]; CIE_SAMPLES], lambda: f32) -> Vec3 {
    match locate(lambda) {
        Some((i, w1)) => Vec3::from(tab[i]) * (1.0 - w1) + Vec3::from(tab[i + 1]) * w1,
        None => Vec3::ZERO,
    }
}

/// CIE 1931 x̄ȳz̄ at `lambda` (nm), piecewise linear between the 5 nm nodes, 0 outside [360, 830].
/// Unnormalised: multiply integrals by [`CIE_Y_NORMALIZATION`].
#[inline]
pub fn xyz_bar(lambda: f32) -> Vec3 {
    lerp3(&NODES.xyz, lambda)
}

/// Linear-sRGB matching functions `XYZ_TO_SRGB · xyz_bar(λ)` (Mitsuba's `linear_rgb_rec`).
#[inline]
pub fn rgb_bar(lambda: f32) -> Vec3 {
    lerp3(&NODES.rgb, lambda)
}

/// CIE ȳ alone (for luminance-only paths).
#[inline]
pub fn y_bar(lambda: f32) -> f32 {
    match locate(lambda) {
        Some((i, w1)) => NODES.xyz[i][1] * (1.0 - w1) + NODES.xyz[i + 1][1] * w1,
        None => 0.0,
    }
}

/// D65 normalised as Mitsuba's `d65` plugin: the 5 nm table interpolated, times
/// [`D65_NORMALIZATION`], 0 outside [360, 830]. Its CIE Y (× [`CIE_Y_NORMALIZATION`]) is 0.99989.
#[inline]
pub fn d65_norm(lambda: f32) -> f32 {
    match locate(lambda) {
        Some((i, w1)) => (NODES.d65[i] * (1.0 - w1) + NODES.d65[i + 1] * w1) * D65_NORMALIZATION,
        None => 0.0,
    }
}

/// [`d65_norm`] at four wavelengths: the cell index and weights of all lanes at once, then the
/// same interpolation lane by lane, so the same values bit for bit. An RGB emitter evaluates
/// this at every light sample and every emitter hit.
#[inline]
pub fn d65_norm4(lambda: glam::Vec4) -> glam::Vec4 {
    use glam::Vec4;
    let inside = lambda.cmpge(Vec4::splat(CIE_MIN)) & lambda.cmple(Vec4::splat(CIE_MAX));
    if !inside.all() {
        // Some lane outside [360, 830] (or NaN): zero there, as the scalar function.
        return Vec4::from_array(lambda.to_array().map(d65_norm));
    }
    let t = (lambda - Vec4::splat(CIE_MIN)) * NODES_PER_NM;
    // t ∈ [0, 94] in every lane: truncation to u32 is `locate`'s, as there without checks.
    let i = t
        .to_array()
        // SAFETY: each lane is finite and in [0, 94] (see `locate`).
        .map(|t| (unsafe { t.to_int_unchecked::<u32>() }).min(CIE_SAMPLES as u32 - 2));
    let w1 = t - glam::UVec4::from_array(i).as_vec4();
    let i = i.map(|i| i as usize);
    let lo = Vec4::from_array(i.map(|i| NODES.d65[i]));
    let hi = Vec4::from_array(i.map(|i| NODES.d65[i + 1]));
    (lo * (Vec4::ONE - w1) + hi * w1) * D65_NORMALIZATION
}

/// `Σ_k v_k · rgb_bar(λ_k)` over a path's lanes (what the film adds per sample): the cells and
/// weights of four lanes at a time, the lane's `v` folded into the two node weights, so each lane
/// costs two multiply-adds of a node's three values. Lanes outside [360, 830] (or NaN) add 0, as
/// `rgb_bar` is 0 there.
#[inline]
pub fn rgb_sum(
    lambda: crate::spectrum::SampledSpectrum,
    v: crate::spectrum::SampledSpectrum,
) -> Vec3 {
    use glam::Vec4;
    let mut rgb = Vec3::ZERO;
    for h in 0..2 {
        let (lambda, v) = (lambda.0[h], v.0[h]);
        let inside = lambda.cmpge(Vec4::splat(CIE_MIN)) & lambda.cmple(Vec4::splat(CIE_MAX));
        // Outside lanes are moved to 360 nm with weight 0, so their index is valid too.
        let t = (Vec4::select(inside, lambda, Vec4::splat(CIE_MIN)) - Vec4::splat(CIE_MIN))
            * NODES_PER_NM;
        let i = t
            .to_array()
            // SAFETY: each lane is finite and in [0, 94] (see `locate`).
            .map(|t| (unsafe { t.to_int_unchecked::<u32>() }).min(CIE_SAMPLES as u32 - 2));
        let w1 = t - glam::UVec4::from_array(i).as_vec4();
        let v = Vec4::select(inside, v, Vec4::ZERO);
        let (c0, c1) = ((v * (Vec4::ONE - w1)).to_array(), (v * w1).to_array());
        for k in 0..4 {
            let i = i[k] as usize;
            rgb += Vec3::from(NODES.rgb[i]) * c0[k] + Vec3::from(NODES.rgb[i + 1]) * c1[k];
        }
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::blackbody::planck;

    /// `locate`'s unchecked truncation is the saturating `as` cast on every f32 in
    /// [360, 830] (every 17th bit pattern, both ends exactly), and outside it `None`.
    #[test]
    fn locate_truncates_as_the_checked_cast_does() {
        let (lo, hi) = (CIE_MIN.to_bits(), CIE_MAX.to_bits());
        for b in (lo..=hi).step_by(17).chain([lo, hi]) {
            let l = f32::from_bits(b);
            let t = (l - CIE_MIN) * NODES_PER_NM;
            let i = (t as usize).min(CIE_SAMPLES - 2);
            assert_eq!(locate(l), Some((i, t - i as f32)), "{l}");
        }
        for l in [f32::NAN, 359.99997, 830.00006, f32::INFINITY, -1.0] {
            assert_eq!(locate(l), None, "{l}");
        }
    }

    /// ∫ f(λ)·g(λ) dλ over 360–830 by the midpoint rule at 0.01 nm in f64. Both factors are
    /// piecewise linear on 5 nm cells (or smooth), so this is exact to ~1e-9 relative.
    fn integrate(f: impl Fn(f32) -> [f64; 3]) -> [f64; 3] {
        let n = 47_000;
        let h = 470.0 / n as f64;
        let mut acc = [0.0f64; 3];
        for i in 0..n {
            let l = 360.0 + (i as f64 + 0.5) * h;
            let v = f(l as f32);
            for c in 0..3 {
                acc[c] += v[c] * h;
            }
        }
        acc
    }

    fn to_f64(v: Vec3) -> [f64; 3] {
        [v.x as f64, v.y as f64, v.z as f64]
    }

    fn xyz_of(s: impl Fn(f32) -> f32) -> [f64; 3] {
        let k = CIE_Y_NORMALIZATION as f64;
        integrate(|l| to_f64(xyz_bar(l) * s(l))).map(|v| v * k)
    }

    fn rgb_of(s: impl Fn(f32) -> f32) -> [f64; 3] {
        let k = CIE_Y_NORMALIZATION as f64;
        integrate(|l| to_f64(rgb_bar(l) * s(l))).map(|v| v * k)
    }

    fn assert_close(got: [f64; 3], want: [f64; 3], tol: f64, what: &str) {
        for c in 0..3 {
            assert!(
                (got[c] - want[c]).abs() < tol,
                "{what}: got {got:?}, want {want:?} (±{tol})"
            );
        }
    }

    #[test]
    fn reference_nodes() {
        // docs/conventions.md §2.1: ȳ(555) = 1, x̄(600) = 1.0622, z̄ = 0 from 650 nm up.
        assert_eq!(xyz_bar(555.0).y, 1.0);
        assert_eq!(xyz_bar(600.0).x, 1.0622);
        for l in (650..=830).step_by(5) {
            assert_eq!(xyz_bar(l as f32).z, 0.0, "{l}");
        }
        assert!(xyz_bar(645.0).z > 0.0);
        // D65 is 100 at 560 nm before normalisation.
        assert!((d65_norm(560.0) - 100.0 / 98.99741751876255).abs() < 1e-6);
    }

    #[test]
    fn interpolation_is_linear_and_zero_outside() {
        let a = xyz_bar(550.0);
        let b = xyz_bar(555.0);
        let m = xyz_bar(551.0);
        assert!((m - (a * 0.8 + b * 0.2)).abs().max_element() < 1e-6);
        assert_eq!(xyz_bar(359.999), Vec3::ZERO);
        assert_eq!(xyz_bar(830.001), Vec3::ZERO);
        assert_eq!(xyz_bar(f32::NAN), Vec3::ZERO);
        assert_eq!(d65_norm(359.0), 0.0);
        assert_eq!(d65_norm(831.0), 0.0);
        // Both end nodes are inside.
        assert!((xyz_bar(360.0).x - 0.0001299).abs() < 1e-10);
        assert!((xyz_bar(830.0).x - 0.000001251141).abs() < 1e-12);
        assert!((d65_norm(830.0) - 60.3125 / 98.99741751876255).abs() < 1e-6);
        assert_eq!(y_bar(577.3), xyz_bar(577.3).y);
    }

    #[test]
    fn d65_four_lanes_are_the_scalar_values_bit_for_bit() {
        let check = |l: [f32; 4]| {
            let v = d65_norm4(glam::Vec4::from_array(l)).to_array();
            for k in 0..4 {
                assert_eq!(v[k].to_bits(), d65_norm(l[k]).to_bits(), "λ = {}", l[k]);
            }
        };
        // Every 0.01 nm over the range, the nodes themselves, both ends exactly.
        for i in 0..47_000 {
            let l = 360.0 + i as f32 * 0.01;
            check([
                l,
                830.0 - i as f32 * 0.01,
                360.0 + (i % 95) as f32 * 5.0,
                830.0,
            ]);
        }
        check([360.0, 830.0, 359.99, 600.0]);
        check([f32::NAN, 500.0, 830.01, -1.0]);
        check([f32::INFINITY, f32::NEG_INFINITY, 550.0, 551.0]);
    }

    #[test]
    fn matrices_are_mitsubas_and_inverse() {
        // Row 0 of XYZ→sRGB read through glam's column-major storage.
        assert_eq!(
            XYZ_TO_SRGB.row(0),
            Vec3::new(3.240479, -1.537150, -0.498535)
        );
        assert_eq!(SRGB_TO_XYZ.row(1), Vec3::new(0.212671, 0.715160, 0.072169));
        let id = XYZ_TO_SRGB * SRGB_TO_XYZ;
        assert!(id.abs_diff_eq(Mat3::IDENTITY, 1e-5), "{id:?}");
        // rgb_bar = M · xyz_bar at any λ (matrix at the nodes ≡ matrix afterwards).
        for l in [380.0, 451.3, 555.0, 612.7, 700.0] {
            let d = rgb_bar(l) - XYZ_TO_SRGB * xyz_bar(l);
            assert!(d.abs().max_element() < 1e-6, "{l}: {d}");
        }
    }

    #[test]
    fn d65_luminance() {
        // docs/conventions.md §3.3: ∫ D65_norm ȳ dλ / 106.75… = 0.99989.
        let y = xyz_of(d65_norm)[1];
        assert!((y - 0.99989).abs() < 1e-5, "{y}");
    }

    #[test]
    fn d65_renders_white() {
        // docs/conventions.md §2.4: D65 scaled to 1 gives sRGB ≈ (0.99999, 0.99987, 0.99980).
        assert_close(rgb_of(d65_norm), [0.99999, 0.99987, 0.99980], 1e-4, "D65");
    }

    #[test]
    fn unit_spectrum() {
        // docs/conventions.md §2.4: XYZ = (1.00108, 1.00100, 1.00133), sRGB = (1.20609, 0.94918, 0.91017).
        assert_close(
            xyz_of(|_| 1.0),
            [1.00108, 1.00100, 1.00133],
            2e-5,
            "unit XYZ",
        );
        assert_close(
            rgb_of(|_| 1.0),
            [1.20609, 0.94918, 0.91017],
            2e-5,
            "unit sRGB",
        );
    }

    #[test]
    fn blackbody_6500k() {
        // Independent value: numpy, f64, 20-point Gauss–Legendre on each 5 nm cell of
        // (linear ȳ) × Planck — a different quadrature, language and interpolation code.
        let xyz = xyz_of(|l| planck(l, 6500.0));
        let y = xyz[1];
        assert!((y / BB6500_Y - 1.0).abs() < 1e-5, "{y} vs {BB6500_Y}");
        // Chromaticity on the Planckian locus near 6500 K (CIE 15: x ≈ 0.3135, y ≈ 0.3236).
        let s = xyz[0] + xyz[1] + xyz[2];
        let (cx, cy) = (xyz[0] / s, xyz[1] / s);
        assert!(
            (cx - 0.3135).abs() < 1e-3 && (cy - 0.3236).abs() < 1e-3,
            "({cx}, {cy})"
        );
    }

    /// CIE Y (× 1/106.75…) of a 6500 K blackbody over 360–830 nm, computed independently.
    const BB6500_Y: f64 = 42140.40536774301;
}
