//! A plain float image with named channels and header attributes: what EXR files are read into
//! and written from, ours or Mitsuba's.

use super::{FilmError, exr_io, png_io};
use std::path::Path;

/// A header attribute value.
#[derive(Clone, Debug, PartialEq)]
pub enum MetaValue {
    Text(String),
    I32(i32),
    F32(f32),
    F64(f64),
    /// An attribute of another EXR type, as its debug text (read only).
    Other(String),
}

impl MetaValue {
    /// An integer: `I32` when it fits, else `F64`.
    pub fn int(v: i64) -> Self {
        match i32::try_from(v) {
            Ok(i) => MetaValue::I32(i),
            Err(_) => MetaValue::F64(v as f64),
        }
    }
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            MetaValue::I32(v) => Some(v as f64),
            MetaValue::F32(v) => Some(v as f64),
            MetaValue::F64(v) => Some(v),
            MetaValue::Text(ref s) => s.trim().parse().ok(),
            MetaValue::Other(_) => None,
        }
    }
    pub fn as_str(&self) -> Option<&str> {
        match self {
            MetaValue::Text(s) => Some(s),
            _ => None,
        }
    }
}

impl From<&str> for MetaValue {
    fn from(s: &str) -> Self {
        MetaValue::Text(s.to_string())
    }
}
impl From<String> for MetaValue {
    fn from(s: String) -> Self {
        MetaValue::Text(s)
    }
}
impl From<f64> for MetaValue {
    fn from(v: f64) -> Self {
        MetaValue::F64(v)
    }
}
impl From<f32> for MetaValue {
    fn from(v: f32) -> Self {
        MetaValue::F32(v)
    }
}
impl From<i32> for MetaValue {
    fn from(v: i32) -> Self {
        MetaValue::I32(v)
    }
}

impl std::fmt::Display for MetaValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MetaValue::Text(s) | MetaValue::Other(s) => f.write_str(s),
            MetaValue::I32(v) => write!(f, "{v}"),
            MetaValue::F32(v) => write!(f, "{v}"),
            MetaValue::F64(v) => write!(f, "{v}"),
        }
    }
}

/// Row-major float channels (row 0 at the top), each `width · height` long.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub channels: Vec<(String, Vec<f32>)>,
    /// Header attributes other than the structural ones (channels, windows, compression).
    pub metadata: Vec<(String, MetaValue)>,
    /// How [`Image::write_exr`] compresses the pixels.
    pub compression: ExrCompression,
}

/// The pixel compression of a written EXR. All are lossless and part of the OpenEXR standard.
///
/// `None` is the default: on float32 renders ZIP saved 2–7 % of the file (a 4-spp 320×240
/// render: 886 KB instead of 904 KB; cornell_box at 256 spp, 256²: 716 KB instead of 772 KB) for
/// 12–25 ms of compression per 256² image on 2 cores, against 0.2 ms uncompressed — Monte Carlo
/// noise in the low mantissa bits leaves deflate little to find; PIZ was slower still.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ExrCompression {
    #[default]
    None,
    /// Deflate over blocks of 16 scanlines (`ZIP_COMPRESSION`, OpenEXR's own default).
    Zip,
    /// Wavelet and Huffman coding (`PIZ_COMPRESSION`, Mitsuba's choice).
    Piz,
}

impl Image {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            ..Default::default()
        }
    }

    pub fn pixel_count(&self) -> usize {
        self.width * self.height
    }

    /// Adds (or replaces) a channel.
    pub fn push_channel(&mut self, name: impl Into<String>, data: Vec<f32>) {
        let name = name.into();
        if let Some(c) = self.channels.iter_mut().find(|(n, _)| *n == name) {
            c.1 = data;
        } else {
            self.channels.push((name, data));
        }
    }

    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        self.channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, d)| d.as_slice())
    }

    pub fn channel_names(&self) -> Vec<&str> {
        self.channels.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Three channels by name, or `None` if any is missing.
    pub fn channels3(&self, names: [&str; 3]) -> Option<[&[f32]; 3]> {
        Some([
            self.channel(names[0])?,
            self.channel(names[1])?,
            self.channel(names[2])?,
        ])
    }

    /// `R, G, B`.
    pub fn rgb(&self) -> Option<[&[f32]; 3]> {
        self.channels3(["R", "G", "B"])
    }

    /// `var.R, var.G, var.B`: the variance of each pixel mean, as neumann writes it.
    pub fn variance_rgb(&self) -> Option<[&[f32]; 3]> {
        self.channels3(["var.R", "var.G", "var.B"])
    }

    /// Variance channel of `name` (`var.<name>`).
    pub fn variance(&self, name: &str) -> Option<&[f32]> {
        self.channel(&format!("var.{name}"))
    }

    /// Spectral channels of the Fichet et al. 2021 layout (`S0.<λ>nm`), sorted by wavelength.
    pub fn spectral(&self) -> Vec<(f32, &[f32])> {
        let mut v: Vec<(f32, &[f32])> = self
            .channels
            .iter()
            .filter_map(|(n, d)| Some((exr_io::parse_spectral_channel_name(n)?, d.as_slice())))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    }

    pub fn meta(&self, key: &str) -> Option<&MetaValue> {
        self.metadata.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// Sets (or replaces) a header attribute.
    pub fn set_meta(&mut self, key: impl Into<String>, value: MetaValue) {
        let key = key.into();
        if let Some(m) = self.metadata.iter_mut().find(|(k, _)| *k == key) {
            m.1 = value;
        } else {
            self.metadata.push((key, value));
        }
    }

    /// Writes every channel as float32 to an EXR, atomically.
    pub fn write_exr(&self, path: impl AsRef<Path>) -> Result<(), FilmError> {
        exr_io::write_image(path.as_ref(), self)
    }

    /// Reads a float EXR (float32, float16 or u32 channels; first layer).
    pub fn read_exr(path: impl AsRef<Path>) -> Result<Image, FilmError> {
        exr_io::read_exr(path)
    }

    /// Writes an 8-bit sRGB preview of `R, G, B` (or `X, Y, Z` converted to sRGB).
    pub fn write_png(&self, path: impl AsRef<Path>, exposure: f32) -> Result<(), FilmError> {
        let path = path.as_ref();
        let rgb = self.display_rgb().ok_or_else(|| {
            FilmError::write(
                path,
                format!(
                    "the image has neither R,G,B nor X,Y,Z channels (has {})",
                    self.channel_names().join(", ")
                ),
            )
        })?;
        png_io::write_rgb_preview(
            path,
            self.width,
            self.height,
            [&rgb[0], &rgb[1], &rgb[2]],
            exposure,
        )
    }

    /// The image shrunk to `width × height` (each at most the current size, at least 1) by
    /// area averaging: an output pixel is the mean of the input over its footprint, partly
    /// covered pixels weighted by their overlap. Every channel is resampled; metadata is kept.
    pub fn downscaled(&self, width: usize, height: usize) -> Image {
        assert!(
            (1..=self.width).contains(&width) && (1..=self.height).contains(&height),
            "downscale {}×{} to {width}×{height}",
            self.width,
            self.height
        );
        let wx = area_weights(self.width, width);
        let wy = area_weights(self.height, height);
        let mut out = Image {
            width,
            height,
            channels: Vec::with_capacity(self.channels.len()),
            metadata: self.metadata.clone(),
            compression: self.compression,
        };
        for (name, data) in &self.channels {
            // Rows first (width), then columns (height), in f64.
            let mut rows = vec![0.0f64; width * self.height];
            for y in 0..self.height {
                for (x, taps) in wx.iter().enumerate() {
                    rows[y * width + x] = taps
                        .iter()
                        .map(|&(i, w)| w * data[y * self.width + i] as f64)
                        .sum();
                }
            }
            let mut v = vec![0.0f32; width * height];
            for (y, taps) in wy.iter().enumerate() {
                for x in 0..width {
                    v[y * width + x] = taps
                        .iter()
                        .map(|&(j, w)| w * rows[j * width + x])
                        .sum::<f64>() as f32;
                }
            }
            out.channels.push((name.clone(), v));
        }
        out
    }

    /// Linear sRGB for display: `R, G, B` as they are, or `XYZ_TO_SRGB · (X, Y, Z)`.
    pub fn display_rgb(&self) -> Option<[Vec<f32>; 3]> {
        if let Some([r, g, b]) = self.rgb() {
            return Some([r.to_vec(), g.to_vec(), b.to_vec()]);
        }
        let [x, y, z] = self.channels3(["X", "Y", "Z"])?;
        Some(super::color::xyz_planes_to_srgb(x, y, z))
    }
}

/// For each of `m` output cells over `n ≥ m` input cells: the input indices it overlaps and
/// their weights (overlap / footprint), summing to 1.
fn area_weights(n: usize, m: usize) -> Vec<Vec<(usize, f64)>> {
    let scale = n as f64 / m as f64;
    (0..m)
        .map(|o| {
            let (lo, hi) = (o as f64 * scale, (o + 1) as f64 * scale);
            let first = lo.floor() as usize;
            let last = (hi.ceil() as usize).min(n);
            (first..last)
                .filter_map(|i| {
                    let overlap = hi.min(i as f64 + 1.0) - lo.max(i as f64);
                    (overlap > 0.0).then_some((i, overlap / scale))
                })
                .collect()
        })
        .collect()
}
