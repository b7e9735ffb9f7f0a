//! A comparison picture: neumann | reference | z-map, side by side in one PNG.
//!
//! The previews are tone-mapped like `Film::write_png` (exposure, clamp, sRGB OETF). The z-map
//! shows the luminance difference in units of its standard deviation on a diverging scale
//! saturating at ±4σ: blue where neumann is darker, white where they agree, red where it is
//! brighter; grey where the variance is unknown. Luminance uses the Rec. 709 weights for
//! `R, G, B` channels, `Y` for `X, Y, Z`, the channel mean otherwise; its variance ignores the
//! covariance between channels (we only keep per-channel variances on disk).

use super::{CompareError, CompareOptions, Estimate};
use crate::film::{LUMINANCE, png_io};
use std::path::Path;

/// Resolution of the z-map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ZMapMode {
    /// z of each block mean, as the block test sees it (shows biases).
    #[default]
    Blocks,
    /// z of each pixel (shows where, e.g. edges; a small bias is hidden in the noise).
    Pixels,
}

/// Pixels between panels.
const GAP: usize = 4;
/// Where |z| saturates.
const Z_MAX: f64 = 4.0;

fn luminance_weights(e: &Estimate, names: &[String]) -> Vec<(usize, f64)> {
    let idx = |n: &str| e.channels.iter().position(|c| c.name == n);
    let has = |n: &[&str]| n.iter().all(|c| names.iter().any(|m| m == c));
    if has(&["R", "G", "B"]) {
        ["R", "G", "B"]
            .iter()
            .zip([LUMINANCE.x, LUMINANCE.y, LUMINANCE.z])
            .filter_map(|(n, w)| Some((idx(n)?, w as f64)))
            .collect()
    } else if has(&["Y"]) {
        idx("Y").map(|i| vec![(i, 1.0)]).unwrap_or_default()
    } else {
        let ids: Vec<usize> = names.iter().filter_map(|n| idx(n)).collect();
        let w = 1.0 / ids.len().max(1) as f64;
        ids.into_iter().map(|i| (i, w)).collect()
    }
}

/// Per-pixel luminance and its variance.
fn luminance(e: &Estimate, weights: &[(usize, f64)], scale: f64) -> (Vec<f64>, Vec<f64>) {
    let n = e.width * e.height;
    let (mut y, mut v) = (vec![0.0; n], vec![0.0; n]);
    for &(c, w) in weights {
        let ch = &e.channels[c];
        for i in 0..n {
            y[i] += w * ch.mean[i] as f64;
            v[i] += w
                * w
                * ch.variance
                    .as_ref()
                    .map_or(0.0, |var| var[i] as f64 * scale);
        }
    }
    (y, v)
}

/// Blue–white–red, saturating at ±Z_MAX; grey for NaN.
fn diverging(z: f64) -> [u8; 3] {
    if z.is_nan() {
        return [128, 128, 128];
    }
    let t = (z / Z_MAX).clamp(-1.0, 1.0);
    let (end, t) = if t < 0.0 {
        ([59.0, 76.0, 192.0], -t)
    } else {
        ([180.0, 4.0, 38.0], t)
    };
    let mix = |e: f64| (255.0 + (e - 255.0) * t).round() as u8;
    [mix(end[0]), mix(end[1]), mix(end[2])]
}

/// Linear sRGB planes of an estimate for display.
fn display_planes(e: &Estimate) -> [Vec<f32>; 3] {
    let get = |n: &str| e.channel(n).map(|c| c.mean.clone());
    if let (Some(r), Some(g), Some(b)) = (get("R"), get("G"), get("B")) {
        return [r, g, b];
    }
    if let (Some(x), Some(y), Some(z)) = (get("X"), get("Y"), get("Z")) {
        return crate::film::xyz_planes_to_srgb(&x, &y, &z);
    }
    let c = e
        .channels
        .first()
        .map(|c| c.mean.clone())
        .unwrap_or_default();
    [c.clone(), c.clone(), c]
}

/// Writes `neumann | reference | z-map` as one 8-bit sRGB PNG (atomically).
pub fn write_comparison_png(
    path: &Path,
    ours: &Estimate,
    reference: &Estimate,
    opts: &CompareOptions,
) -> Result<(), CompareError> {
    if (ours.width, ours.height) != (reference.width, reference.height) {
        return Err(CompareError::SizeMismatch {
            ours_w: ours.width,
            ours_h: ours.height,
            ref_w: reference.width,
            ref_h: reference.height,
        });
    }
    let (w, h) = (ours.width, ours.height);
    let wo = luminance_weights(ours, &opts.channels);
    let wr = luminance_weights(reference, &opts.channels);
    if wo.is_empty() || wr.is_empty() {
        return Err(CompareError::Invalid("no channel to compare".into()));
    }
    let (yo, vo) = luminance(ours, &wo, opts.ours_var_scale);
    let (yr, vr) = luminance(reference, &wr, opts.reference_var_scale);
    let z_of = |a: f64, b: f64, v: f64| -> f64 {
        if v.is_nan() || !a.is_finite() || !b.is_finite() {
            f64::NAN
        } else {
            super::z_score(a - b, v)
        }
    };
    let mut z = vec![f64::NAN; w * h];
    match opts.zmap {
        ZMapMode::Pixels => {
            for i in 0..w * h {
                z[i] = z_of(yo[i], yr[i], vo[i] + vr[i]);
            }
        }
        ZMapMode::Blocks => {
            let bs = opts.block_size.max(1);
            for by in (0..h).step_by(bs) {
                for bx in (0..w).step_by(bs) {
                    let (mut a, mut b, mut v, mut m) = (0.0, 0.0, 0.0, 0.0);
                    for y in by..(by + bs).min(h) {
                        for x in bx..(bx + bs).min(w) {
                            let i = y * w + x;
                            a += yo[i];
                            b += yr[i];
                            v += vo[i] + vr[i];
                            m += 1.0;
                        }
                    }
                    let zb = z_of(a / m, b / m, v / (m * m));
                    for y in by..(by + bs).min(h) {
                        for x in bx..(bx + bs).min(w) {
                            z[y * w + x] = zb;
                        }
                    }
                }
            }
        }
    }

    let total_w = 3 * w + 2 * GAP;
    let mut buf = vec![40u8; total_w * h * 3];
    let po = display_planes(ours);
    let pr = display_planes(reference);
    let panels = [
        png_io::encode_preview([&po[0], &po[1], &po[2]], opts.exposure),
        png_io::encode_preview([&pr[0], &pr[1], &pr[2]], opts.exposure),
        z.iter().flat_map(|&v| diverging(v)).collect(),
    ];
    for (p, panel) in panels.iter().enumerate() {
        let x0 = p * (w + GAP);
        for y in 0..h {
            let dst = (y * total_w + x0) * 3;
            buf[dst..dst + 3 * w].copy_from_slice(&panel[y * w * 3..(y + 1) * w * 3]);
        }
    }
    // A scene of a subdirectory (`stress/veach_mis`) has its PNG in the same subdirectory.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| CompareError::Invalid(format!("{}: {e}", dir.display())))?;
    }
    png_io::write_rgb8(path, total_w, h, &buf)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diverging_scale() {
        assert_eq!(diverging(0.0), [255, 255, 255]);
        assert_eq!(diverging(4.0), [180, 4, 38]);
        assert_eq!(diverging(100.0), [180, 4, 38]);
        assert_eq!(diverging(f64::NEG_INFINITY), [59, 76, 192]);
        assert_eq!(diverging(f64::NAN), [128, 128, 128]);
        let half = diverging(-2.0);
        assert!(half[2] > half[0] && half[0] > 59);
    }
}
