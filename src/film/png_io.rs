//! 8-bit sRGB PNG previews and animated previews (APNG) of frame sequences, written atomically.
//!
//! An animation is APNG (the `png` crate's `Encoder::set_animated`): lossless 8-bit RGB, the
//! same tone mapping as a still preview ([`encode_preview`]), looping forever, shown by every
//! current browser (so in a README), with no new dependency and no external program.

use super::FilmError;
use super::atomic::write_atomic;
use super::color::encode_srgb8;
use std::path::Path;

/// Writes interleaved 8-bit RGB (`width · height · 3` bytes, row 0 at the top) as a PNG.
pub fn write_rgb8(path: &Path, width: usize, height: usize, rgb8: &[u8]) -> Result<(), FilmError> {
    if width == 0 || height == 0 || width > u32::MAX as usize || height > u32::MAX as usize {
        return Err(FilmError::write(
            path,
            format!("invalid image size {width}×{height}"),
        ));
    }
    if rgb8.len() != width * height * 3 {
        return Err(FilmError::write(
            path,
            format!("{} bytes for a {width}×{height} RGB image", rgb8.len()),
        ));
    }
    write_atomic(path, |out| {
        let mut enc = png::Encoder::new(out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(rgb8).map_err(|e| e.to_string())?;
        w.finish().map_err(|e| e.to_string())
    })
}

/// Tone-maps linear sRGB planes (`exposure ·`, clamp to [0, 1], sRGB OETF) into interleaved bytes.
pub fn encode_preview(planes: [&[f32]; 3], exposure: f32) -> Vec<u8> {
    let n = planes[0].len();
    let mut out = Vec::with_capacity(n * 3);
    for i in 0..n {
        for p in planes {
            out.push(encode_srgb8(p[i], exposure));
        }
    }
    out
}

/// Writes linear sRGB planes as an 8-bit sRGB preview PNG.
pub fn write_rgb_preview(
    path: &Path,
    width: usize,
    height: usize,
    planes: [&[f32]; 3],
    exposure: f32,
) -> Result<(), FilmError> {
    if planes.iter().any(|p| p.len() != width * height) {
        return Err(FilmError::write(
            path,
            "channel sizes do not match the image size",
        ));
    }
    write_rgb8(path, width, height, &encode_preview(planes, exposure))
}

/// The APNG frame delay for `fps` as a fraction of seconds `(numerator, denominator)`: exactly
/// `1/fps` for an integer rate up to 65535, else `round(10000/fps)/10000` s (fps in [0.16, 10⁴]).
pub fn frame_delay(fps: f32) -> Result<(u16, u16), String> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(format!("the frame rate must be > 0, got {fps}"));
    }
    if fps.fract() == 0.0 && fps <= u16::MAX as f32 {
        return Ok((1, fps as u16));
    }
    let num = (10_000.0 / fps as f64).round();
    if !(1.0..=u16::MAX as f64).contains(&num) {
        return Err(format!(
            "a frame rate of {fps} cannot be written as an APNG delay (0.16 to 10000 fps)"
        ));
    }
    Ok((num as u16, 10_000))
}

/// Writes `frames` (each interleaved 8-bit RGB, `width · height · 3` bytes, e.g. from
/// [`encode_preview`]) as an APNG that shows each frame for `1/fps` s and loops forever. The
/// first frame is also the still image viewers without APNG support show.
pub fn write_apng(
    path: &Path,
    width: usize,
    height: usize,
    frames: &[Vec<u8>],
    fps: f32,
) -> Result<(), FilmError> {
    let err = |e: String| FilmError::write(path, e);
    if width == 0 || height == 0 || width > u32::MAX as usize || height > u32::MAX as usize {
        return Err(err(format!("invalid image size {width}×{height}")));
    }
    if frames.is_empty() {
        return Err(err("no frames".into()));
    }
    if let Some((i, f)) = frames
        .iter()
        .enumerate()
        .find(|(_, f)| f.len() != width * height * 3)
    {
        return Err(err(format!(
            "frame {i} has {} bytes for a {width}×{height} RGB image",
            f.len()
        )));
    }
    let n = u32::try_from(frames.len()).map_err(|_| err("too many frames".into()))?;
    let (num, den) = frame_delay(fps).map_err(err)?;
    write_atomic(path, |out| {
        let mut enc = png::Encoder::new(out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        enc.set_animated(n, 0).map_err(|e| e.to_string())?;
        enc.set_frame_delay(num, den).map_err(|e| e.to_string())?;
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        for f in frames {
            w.write_image_data(f).map_err(|e| e.to_string())?;
        }
        w.finish().map_err(|e| e.to_string())
    })
}
