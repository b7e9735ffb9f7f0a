//! `neumann animate 'out/frame_%04d.exr' --frames 0..48 -o anim.png`: an animated preview of a
//! rendered sequence, as an APNG (see `neumann::film::png_io`).
//!
//! Each frame is tone-mapped exactly as `render --preview` maps it (exposure, clamp, sRGB), so
//! without `--width` the animation's frames are the preview PNGs bit for bit; `--width` first
//! shrinks the linear image by area averaging, which keeps a README animation small.

use super::frames::{FramePattern, FrameRange};
use super::outputs::{Format, Named};
use neumann::film::{Image, frame_keys, png_io};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct AnimateArgs {
    /// The frames' EXRs, as written by `render --frames`: a frame pattern such as
    /// out/frame_%04d.exr (%d, %4d, %04d; %% is a literal %).
    #[arg(value_name = "PATTERN")]
    pub pattern: PathBuf,
    /// The frames to show, A to B-1 (every one must exist).
    #[arg(long, value_name = "A..B")]
    pub frames: String,
    /// Frames per second (default: the first frame's neumann.fps, the scene's animation.fps).
    #[arg(long)]
    pub fps: Option<f32>,
    /// Output APNG (an animated PNG).
    #[arg(short, long, value_name = "OUT.png")]
    pub output: PathBuf,
    /// Shrink the frames to this width in pixels (area average; the height keeps the aspect).
    #[arg(long)]
    pub width: Option<usize>,
    /// Exposure multiplier, as for render --preview.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
}

pub fn run(a: &AnimateArgs) -> Result<(), String> {
    let range = FrameRange::parse(&a.frames, "--frames")?;
    let pattern = FramePattern::parse(&a.pattern, "PATTERN")?;
    if range.len() > 1 && !pattern.has_number() {
        return Err(format!(
            "PATTERN: `{}` has no frame number (%d, %04d, ...) for the {} frames {}..{}",
            a.pattern.display(),
            range.len(),
            range.start,
            range.end
        ));
    }
    if !(a.exposure.is_finite() && a.exposure > 0.0) {
        return Err(format!("--exposure must be > 0, got {}", a.exposure));
    }
    if a.width == Some(0) {
        return Err("--width must be >= 1".into());
    }
    let paths: Vec<PathBuf> = range.frames().map(|f| pattern.path(f)).collect();
    let inputs: Vec<Named> = (range.frames().zip(&paths))
        .map(|(f, p)| Named::new(format!("frame {f}"), p))
        .collect();
    super::outputs::check(&inputs, &[Named::writing("-o", &a.output, Format::Png)])?;

    let mut frames = Vec::with_capacity(range.len() as usize);
    let mut size = None;
    let mut fps = a.fps;
    for (f, path) in range.frames().zip(paths.iter().cloned()) {
        if !path.is_file() {
            return Err(format!(
                "{}: frame {f} is missing (render it with `neumann render SCENE --frames`)",
                path.display()
            ));
        }
        let img = Image::read_exr(&path).map_err(|e| e.to_string())?;
        if let Some(n) = img.meta(frame_keys::FRAME).and_then(|v| v.as_f64())
            && n != f as f64
        {
            return Err(format!("{}: holds frame {n}, not {f}", path.display()));
        }
        let (w, h) = (img.width, img.height);
        let (w0, h0, first) = *size.get_or_insert((w, h, f));
        if (w, h) != (w0, h0) {
            return Err(format!(
                "{}: frame {f} is {w}×{h}, but frame {first} is {w0}×{h0}",
                path.display()
            ));
        }
        if fps.is_none() {
            fps = Some(
                img.meta(frame_keys::FPS)
                    .and_then(|v| v.as_f64())
                    .map(|v| v as f32)
                    .ok_or_else(|| {
                        format!(
                            "--fps: not given, and {} has no {} attribute",
                            path.display(),
                            frame_keys::FPS
                        )
                    })?,
            );
        }
        let (ow, oh) = out_size(w, h, a.width)?;
        let img = if (ow, oh) == (w, h) {
            img
        } else {
            img.downscaled(ow, oh)
        };
        let [r, g, b] = img.display_rgb().ok_or_else(|| {
            format!(
                "{}: has neither R,G,B nor X,Y,Z channels (has {})",
                path.display(),
                img.channel_names().join(", ")
            )
        })?;
        frames.push((ow, oh, png_io::encode_preview([&r, &g, &b], a.exposure)));
    }
    let fps = fps.expect("at least one frame");
    png_io::frame_delay(fps).map_err(|e| format!("--fps: {e}"))?;
    let (w, h, _) = frames[0];
    let frames: Vec<Vec<u8>> = frames.into_iter().map(|(_, _, f)| f).collect();
    png_io::write_apng(&a.output, w, h, &frames, fps).map_err(|e| e.to_string())?;
    let bytes = std::fs::metadata(&a.output).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "neumann: {}: {} frames of {w}×{h} at {fps} fps, {:.1} kB",
        a.output.display(),
        frames.len(),
        bytes as f64 / 1e3
    );
    Ok(())
}

/// The animation's size: the frames' own, or `width` wide with the aspect kept.
fn out_size(w: usize, h: usize, width: Option<usize>) -> Result<(usize, usize), String> {
    match width {
        None => Ok((w, h)),
        Some(ow) if ow > w => Err(format!(
            "--width: {ow} is wider than the frames ({w}×{h}); it can only shrink them"
        )),
        Some(ow) => Ok((
            ow,
            ((h as f64 * ow as f64 / w as f64).round() as usize).max(1),
        )),
    }
}
