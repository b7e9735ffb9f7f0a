//! The film: turns camera samples (eight-wavelength radiance) into pixels, like Mitsuba 3's
//! `hdrfilm` (docs/conventions.md §2, §8, §11), and writes them as EXR (float32) or PNG previews.
//!
//! ## What a sample becomes
//! A sample with radiance `L_k` at wavelengths `λ_k` drawn with densities `pdf_k` is converted at
//! once to linear sRGB (Rec. 709 primaries, D65 white, no white balance, negatives kept):
//!
//! `RGB = (1/8) · Σ_k L_k / pdf_k · rgb_bar(λ_k) · CIE_Y_NORMALIZATION`, lanes with `pdf_k = 0`
//! skipped (terminated secondaries). A pixel is `Σ w·RGB / Σ w` over the samples reaching it, `w`
//! being the [`Filter`] weight (1 for the box filter, which puts a sample into the pixel it was
//! generated in and nowhere else). XYZ output is `SRGB_TO_XYZ · RGB` of the developed pixel, as
//! Mitsuba's `pixel_format: xyz` does.
//!
//! Optional spectral bands: `N` equal bands over 360–830 nm; band `b` holds the band-averaged
//! spectral radiance `(1/Δλ) ∫_b L dλ`, estimated without bias from the lanes that fall in it,
//! `(1/8) Σ_k [λ_k ∈ b] L_k / (pdf_k · Δλ)`, filtered like RGB. They are written as OpenEXR
//! channels in the spectral layout of Fichet, Pacanowski & Wilkie 2021 (see [`exr_io`]).
//!
//! ## Variance
//! Per pixel the film keeps `Σw`, `Σw²`, `Σw·x` and the weighted second moments `Σw·x_i·x_j` of
//! the per-sample RGB, all in `f64`. [`Film::variance_of_mean`] is then, for the box filter, the
//! unbiased sample variance divided by the sample count — the variance of the pixel mean. For a
//! Gaussian filter it is the reliability-weighted analogue (`σ² · Σw²/(Σw)²`), which also absorbs
//! the spatial variation within the footprint, so use the box filter for validation renders.
//!
//! ## Tiles, threads and determinism
//! The renderer takes a [`FilmTile`] per tile ([`Film::tile`]), fills it on any thread with
//! [`FilmTile::add_sample`], and hands the tiles back. **Rule:** tiles are merged in a fixed
//! order — [`Film::merge_tiles`] sorts them by [`FilmTile::index`] (row-major tile origin, ties
//! kept in the order given) and adds them in that order — and the samples within a tile are added
//! in a fixed order by the renderer. Floating-point sums then happen in the same order whatever
//! the thread count, so the image is bit-identical. (With the box filter tiles do not overlap and
//! any merge order gives the same bits; Gaussian tiles overlap by the filter margin, so only the
//! sorted merge is deterministic.) Progressive passes (`--time`) are just more merges: every
//! quantity is a sum, so merging the tiles of pass 2 after pass 1 equals rendering both at once
//! (up to summation order). [`Film::merge_film`] adds a whole film.
//!
//! ```
//! use neumann::film::{Film, FilmOptions, Filter};
//! use neumann::spectrum::{SampledSpectrum, SampledWavelengths};
//! use glam::{UVec2, Vec2};
//!
//! let mut film = Film::new(FilmOptions { width: 4, height: 2, filter: Filter::Box, spectral_bands: 0 });
//! let tiles: Vec<_> = film
//!     .tile_rects(2)
//!     .into_iter()
//!     .map(|r| {
//!         let mut tile = film.tile(r.x0, r.y0, r.x1, r.y1);
//!         for y in r.y0..r.y1 {
//!             for x in r.x0..r.x1 {
//!                 let wl = SampledWavelengths::sample_visible(0.3);
//!                 let pos = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
//!                 tile.add_sample(UVec2::new(x, y), pos, &wl, SampledSpectrum::splat(1.0));
//!             }
//!         }
//!         tile
//!     })
//!     .collect();
//! film.merge_tiles(tiles);
//! assert_eq!(film.sample_count(), 8);
//! ```

mod atomic;
mod color;
pub mod exr_io;
pub mod filter;
mod image;
pub mod png_io;
mod state;

pub use atomic::{check_output, write_file_atomic};
pub use color::{LUMINANCE, encode_srgb8, srgb_oetf, xyz_planes_to_srgb};
pub use exr_io::{
    EMISSIVE_UNITS, SPECTRAL_LAYOUT_VERSION, parse_spectral_channel_name, read_exr,
    spectral_channel_name,
};
pub use filter::Filter;
pub use image::{ExrCompression, Image, MetaValue};
pub use state::{Fnv64, STATE_FORMAT, SampleRange, StateHeader, StateInfo};

use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN, N_LAMBDA, SampledSpectrum, SampledWavelengths};
use color::{CIE_Y_NORMALIZATION, SRGB_TO_XYZ, rgb_sum};
use filter::GaussianKernel;
use glam::{Mat3, UVec2, Vec2, Vec3, Vec4};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// An error reading or writing an image file; `Display` is one line naming the file.
#[derive(Debug, thiserror::Error)]
pub enum FilmError {
    #[error("cannot write {}: {reason}", .path.display())]
    Write { path: PathBuf, reason: String },
    #[error("cannot read {}: {reason}", .path.display())]
    Read { path: PathBuf, reason: String },
}

impl FilmError {
    pub(crate) fn write(path: &Path, reason: impl std::fmt::Display) -> Self {
        FilmError::Write {
            path: path.to_path_buf(),
            reason: one_line(reason),
        }
    }
    pub(crate) fn read(path: &Path, reason: impl std::fmt::Display) -> Self {
        FilmError::Read {
            path: path.to_path_buf(),
            reason: one_line(reason),
        }
    }
}

fn one_line(reason: impl std::fmt::Display) -> String {
    reason.to_string().replace(['\n', '\r'], " ")
}

/// Film size, filter and spectral output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmOptions {
    pub width: u32,
    pub height: u32,
    pub filter: Filter,
    /// Number of equal spectral bands over 360–830 nm to accumulate (0: none).
    pub spectral_bands: u32,
}

/// The colour channels written to an EXR.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputColor {
    /// Linear sRGB / Rec. 709, D65 white: channels `R, G, B`.
    #[default]
    Rgb,
    /// CIE XYZ = `SRGB_TO_XYZ · RGB`: channels `X, Y, Z`.
    Xyz,
}

impl OutputColor {
    pub fn channel_names(self) -> [&'static str; 3] {
        match self {
            OutputColor::Rgb => ["R", "G", "B"],
            OutputColor::Xyz => ["X", "Y", "Z"],
        }
    }
    fn matrix(self) -> Mat3 {
        match self {
            OutputColor::Rgb => Mat3::IDENTITY,
            OutputColor::Xyz => SRGB_TO_XYZ,
        }
    }
}

/// What [`Film::write_exr`] writes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExrOptions {
    pub color: OutputColor,
    /// Write the spectral bands (if the film has any) as `S0.<λ>nm` channels.
    pub spectral: bool,
    /// Write the variance of each colour channel's pixel mean as `var.R, var.G, var.B` (or
    /// `var.X …`).
    pub variance: bool,
    /// Extra header attributes, e.g. from [`RenderInfo::metadata`].
    pub metadata: Vec<(String, MetaValue)>,
    pub compression: ExrCompression,
}

/// What a render records in its EXR header (keys `neumann.*`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderInfo {
    pub spp: u32,
    pub seed: u64,
    /// Wall-clock render time in seconds.
    pub render_time_s: f64,
    pub scene_file: String,
    /// The frame of a sequence this render is (scenes with an `animation` block).
    pub frame: Option<FrameInfo>,
}

/// What a frame of a sequence records besides [`RenderInfo`]: which frame, the seed its camera
/// samples were drawn with, and its shutter in scene time. A sequence resumes by reading these
/// back (`neumann.frame`, `neumann.frameSeed`), so they are the file's identity as a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameInfo {
    pub frame: u32,
    /// The seed derived from (seed, frame) (`render::frame_seed`).
    pub frame_seed: u64,
    pub fps: f32,
    pub shutter_open: f32,
    pub shutter_close: f32,
}

/// Header attribute keys of a sequence frame.
pub mod frame_keys {
    /// int: the frame number.
    pub const FRAME: &str = "neumann.frame";
    /// text: the frame's own seed (a u64, as `neumann.seed`).
    pub const FRAME_SEED: &str = "neumann.frameSeed";
    /// float: the animation's frames per second.
    pub const FPS: &str = "neumann.fps";
    /// float: the frame's shutter interval in scene time.
    pub const SHUTTER_OPEN: &str = "neumann.shutterOpen";
    pub const SHUTTER_CLOSE: &str = "neumann.shutterClose";
}

impl RenderInfo {
    pub fn metadata(&self) -> Vec<(String, MetaValue)> {
        let mut m = vec![
            ("neumann.spp".into(), MetaValue::int(self.spp as i64)),
            // A u64 fits neither an EXR int nor exactly a double.
            (
                "neumann.seed".into(),
                MetaValue::Text(self.seed.to_string()),
            ),
            (
                "neumann.renderTime".into(),
                MetaValue::F64(self.render_time_s),
            ),
            (
                "neumann.sceneFile".into(),
                MetaValue::Text(self.scene_file.clone()),
            ),
        ];
        if let Some(f) = &self.frame {
            // An EXR int (a double for frame numbers beyond i32, see `MetaValue::int`).
            m.push((frame_keys::FRAME.into(), MetaValue::int(f.frame as i64)));
            m.push((
                frame_keys::FRAME_SEED.into(),
                MetaValue::Text(f.frame_seed.to_string()),
            ));
            m.push((frame_keys::FPS.into(), MetaValue::F32(f.fps)));
            m.push((
                frame_keys::SHUTTER_OPEN.into(),
                MetaValue::F32(f.shutter_open),
            ));
            m.push((
                frame_keys::SHUTTER_CLOSE.into(),
                MetaValue::F32(f.shutter_close),
            ));
        }
        m
    }
}

/// The neumann version string written as `neumann.version`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A rectangle of pixels `[x0, x1) × [y0, y1)`: where a tile generates its samples, or the
/// window of the frame a film holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TileRect {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl TileRect {
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }
    pub fn pixels(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }
    #[inline]
    pub fn contains(&self, p: UVec2) -> bool {
        p.x >= self.x0 && p.x < self.x1 && p.y >= self.y0 && p.y < self.y1
    }
    pub fn contains_rect(&self, r: &TileRect) -> bool {
        r.x0 >= self.x0 && r.y0 >= self.y0 && r.x1 <= self.x1 && r.y1 <= self.y1
    }
    /// Whether the two share a pixel.
    pub fn overlaps(&self, r: &TileRect) -> bool {
        self.x0 < r.x1 && r.x0 < self.x1 && self.y0 < r.y1 && r.y0 < self.y1
    }
}

impl std::fmt::Display for TileRect {
    /// As `--crop` takes it: `X0,X1,Y0,Y1`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.x1, self.y0, self.y1)
    }
}

// Per-pixel accumulator layout (f64 each): Σw, Σw², Σw·(R,G,B), Σw·(RR, GG, BB, RG, RB, GB),
// then Σw·band_b for each spectral band.
const SW: usize = 0;
const SW2: usize = 1;
const SUM: usize = 2;
const MOM: usize = 5;
const HEAD: usize = 11;

/// One equal-width spectral band of the film.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralBand {
    pub lo: f32,
    pub hi: f32,
}

impl SpectralBand {
    pub fn centre(&self) -> f32 {
        0.5 * (self.lo + self.hi)
    }
}

/// How a film (and each of its tiles) turns samples into per-pixel sums: no allocation, no search.
#[derive(Clone, Copy, Debug)]
struct Splatter {
    filter: Filter,
    kernel: GaussianKernel,
    bands: u32,
    /// Bands per nm, `N / (830 − 360)`.
    band_per_nm: f32,
    /// `1 / (N_LAMBDA·Δλ)`: the per-lane band estimate is `L/pdf · band_norm`.
    band_norm: f32,
    stride: usize,
}

impl Splatter {
    fn new(filter: Filter, bands: u32) -> Self {
        let width = LAMBDA_MAX - LAMBDA_MIN;
        let stddev = match filter {
            Filter::Gaussian { stddev } => stddev,
            Filter::Box => 0.5,
        };
        Self {
            filter,
            kernel: GaussianKernel::new(stddev),
            bands,
            band_per_nm: bands as f32 / width,
            band_norm: if bands > 0 {
                bands as f32 / (width * N_LAMBDA as f32)
            } else {
                0.0
            },
            stride: HEAD + bands as usize,
        }
    }
}

/// Per-sample quantities, computed once and splatted into every pixel the filter reaches.
#[derive(Clone, Copy)]
struct SampleValue {
    rgb: [f64; 3],
    /// Whether the film has spectral bands (else `band` and `band_val` are unused).
    bands: bool,
    band: [u32; N_LAMBDA],
    band_val: [f64; N_LAMBDA],
}

const NO_BAND: u32 = u32::MAX;

impl SampleValue {
    /// `None` when the sample is not finite (a NaN or ∞ from the integrator).
    #[inline(always)]
    fn new(sp: &Splatter, wl: &SampledWavelengths, l: SampledSpectrum) -> Option<Self> {
        // Each lane's estimate L_k / pdf_k; a terminated lane (pdf 0) adds nothing.
        let v = l.zip4(wl.pdf, |l, pdf| {
            Vec4::select(pdf.cmpne(Vec4::ZERO), l / pdf, Vec4::ZERO)
        });
        let rgb = rgb_sum(wl.lambda, v) * (CIE_Y_NORMALIZATION / N_LAMBDA as f32);
        if !v.is_finite() || !rgb.is_finite() {
            return None;
        }
        let mut band = [NO_BAND; N_LAMBDA];
        let mut band_val = [0.0f64; N_LAMBDA];
        if sp.bands > 0 {
            for k in 0..N_LAMBDA {
                let lambda = wl.lambda[k];
                if wl.pdf[k] == 0.0 {
                    continue;
                }
                let b = ((lambda - LAMBDA_MIN) * sp.band_per_nm) as i32;
                // λ = 830 nm exactly belongs to the last band.
                let b = if lambda == LAMBDA_MAX {
                    sp.bands as i32 - 1
                } else {
                    b
                };
                if lambda >= LAMBDA_MIN && (b as u32) < sp.bands {
                    band[k] = b as u32;
                    band_val[k] = (v[k] * sp.band_norm) as f64;
                }
            }
        }
        Some(Self {
            rgb: [rgb.x as f64, rgb.y as f64, rgb.z as f64],
            bands: sp.bands > 0,
            band,
            band_val,
        })
    }

    #[inline(always)]
    fn accumulate(&self, d: &mut [f64], w: f64) {
        let (head, bands) = d.split_at_mut(HEAD);
        let [r, g, b] = self.rgb;
        head[SW] += w;
        head[SW2] += w * w;
        head[SUM] += w * r;
        head[SUM + 1] += w * g;
        head[SUM + 2] += w * b;
        head[MOM] += w * r * r;
        head[MOM + 1] += w * g * g;
        head[MOM + 2] += w * b * b;
        head[MOM + 3] += w * r * g;
        head[MOM + 4] += w * r * b;
        head[MOM + 5] += w * g * b;
        if self.bands {
            for k in 0..N_LAMBDA {
                if let Some(slot) = bands.get_mut(self.band[k] as usize) {
                    *slot += w * self.band_val[k];
                }
            }
        }
    }
}

/// The accumulated image: per-pixel sums in `f64` (see the module docs for the layout rule).
///
/// A film holds a window of the frame `options.width × options.height` (all of it, unless made
/// by [`Film::with_window`]): the pixels a crop of a farm render keeps. Its images and per-pixel
/// accessors are the window's (`width × height`, coordinates relative to the window's corner);
/// [`Film::tile`] and [`Film::tile_rects`] speak in frame pixels, and a window film's tiles
/// generate samples in the window widened by the filter margin, so that every sample that
/// reaches the window's pixels is drawn: the window's sums are then those of the full frame's
/// film, bit for bit (see `crop_windows_assemble_the_full_film_exactly`).
#[derive(Clone, Debug)]
pub struct Film {
    /// The window's size.
    width: u32,
    height: u32,
    /// The window, in frame pixels.
    window: TileRect,
    options: FilmOptions,
    splat: Splatter,
    data: Vec<f64>,
    samples: u64,
    nonfinite: u64,
}

/// `n` zeros, written rather than left to the allocator's zeroed pages. `vec![0.0; n]` maps
/// fresh pages to the kernel's shared zero page on the first read, so the first `+=` of a
/// splat faults twice, the second time copying the page and flushing the TLB of every other
/// thread's core (an IPI per page); writing the zeros first faults each page once, with no
/// copy and no flush (seed_case2 at 1 spp: the kernel took 31 % of the run's CPU time).
fn zeroed(n: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(n);
    v.resize(n, 0.0);
    v
}

/// A rectangle of the film, with a margin of the filter radius, filled by one thread.
#[derive(Clone, Debug)]
pub struct FilmTile {
    rect: TileRect,
    index: u64,
    /// Accumulation buffer origin and size in film pixels (the rect plus margin, clipped).
    bx: u32,
    by: u32,
    bw: u32,
    bh: u32,
    /// The film's window: samples generated outside it (in the margin) are splatted but not
    /// counted, so that assembled windows count every sample once.
    window: TileRect,
    splat: Splatter,
    data: Vec<f64>,
    samples: u64,
    nonfinite: u64,
}

impl Film {
    /// A black film. Panics on a zero size or an invalid filter (the scene parser validates both
    /// and reports them with their JSON path).
    pub fn new(options: FilmOptions) -> Self {
        let full = TileRect {
            x0: 0,
            y0: 0,
            x1: options.width,
            y1: options.height,
        };
        Self::with_window(options, full)
    }

    /// A black film holding the pixels `window` of the frame `options` describes. Panics on an
    /// empty window or one outside the frame (the command line checks `--crop`).
    pub fn with_window(options: FilmOptions, window: TileRect) -> Self {
        assert!(
            options.width > 0 && options.height > 0,
            "film size must be positive"
        );
        assert!(
            window.x0 < window.x1
                && window.y0 < window.y1
                && window.x1 <= options.width
                && window.y1 <= options.height,
            "window {window:?} outside the {}×{} frame",
            options.width,
            options.height
        );
        if let Err(e) = options.filter.validate() {
            panic!("{e}");
        }
        let splat = Splatter::new(options.filter, options.spectral_bands);
        let n = window.width() as usize * window.height() as usize;
        Self {
            width: window.width(),
            height: window.height(),
            window,
            options,
            splat,
            data: zeroed(n * splat.stride),
            samples: 0,
            nonfinite: 0,
        }
    }

    /// Bytes a render at `options` holds at its peak, for the check before allocating: the film
    /// (per pixel: RGB sums, their second moments, the weight and each spectral band, as f64),
    /// the EXR's float32 planes of every channel `opts` asks for, and the preview's 8-bit RGB.
    pub fn peak_bytes(options: &FilmOptions, opts: &ExrOptions) -> u64 {
        let pixels = options.width as u64 * options.height as u64;
        let stride = (HEAD + options.spectral_bands as usize) as u64;
        let planes =
            3 * (1 + opts.variance as u64) + opts.spectral as u64 * options.spectral_bands as u64;
        pixels * (stride * 8 + planes * 4 + 3)
    }

    /// The width of the film's image: its window's (the frame's, unless made by
    /// [`Film::with_window`]).
    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    /// The pixels of the frame the film holds.
    pub fn window(&self) -> TileRect {
        self.window
    }
    /// Whether the film holds the whole frame.
    pub fn is_full_frame(&self) -> bool {
        (self.width, self.height) == (self.options.width, self.options.height)
    }
    pub fn options(&self) -> &FilmOptions {
        &self.options
    }
    pub fn filter(&self) -> Filter {
        self.options.filter
    }
    /// Camera samples merged so far.
    pub fn sample_count(&self) -> u64 {
        self.samples
    }
    /// Samples dropped because their value was NaN or infinite (an integrator bug to chase).
    pub fn nonfinite_count(&self) -> u64 {
        self.nonfinite
    }

    /// The spectral bands, in increasing wavelength.
    pub fn spectral_bands(&self) -> Vec<SpectralBand> {
        let n = self.options.spectral_bands;
        let d = (LAMBDA_MAX - LAMBDA_MIN) / n as f32;
        (0..n)
            .map(|i| SpectralBand {
                lo: LAMBDA_MIN + i as f32 * d,
                hi: LAMBDA_MIN + (i + 1) as f32 * d,
            })
            .collect()
    }

    /// The frame pixels whose samples can reach the window: the window widened by the filter
    /// margin, within the frame.
    pub fn source_rect(&self) -> TileRect {
        let (w, m) = (self.window, self.options.filter.margin());
        TileRect {
            x0: w.x0.saturating_sub(m),
            y0: w.y0.saturating_sub(m),
            x1: (w.x1.saturating_add(m)).min(self.options.width),
            y1: (w.y1.saturating_add(m)).min(self.options.height),
        }
    }

    /// Tiles covering [`Film::source_rect`] (all of the frame for a full film): the cells of
    /// the frame's grid of `size × size` pixels (smaller at the right and bottom edges),
    /// clipped to it, in row-major order — the order [`Film::merge_tiles`] merges in. A window's
    /// tiles are the full frame's cells cut down, so each pixel of the window receives the same
    /// sums in the same order as in the full frame.
    pub fn tile_rects(&self, size: u32) -> Vec<TileRect> {
        assert!(size > 0);
        let src = self.source_rect();
        let mut v = Vec::new();
        let (gx0, gy0) = (src.x0 - src.x0 % size, src.y0 - src.y0 % size);
        for y0 in (gy0..src.y1).step_by(size as usize) {
            for x0 in (gx0..src.x1).step_by(size as usize) {
                v.push(TileRect {
                    x0: x0.max(src.x0),
                    y0: y0.max(src.y0),
                    x1: (x0 + size).min(src.x1),
                    y1: (y0 + size).min(src.y1),
                });
            }
        }
        v
    }

    /// An empty tile for samples generated in frame pixels `[x0, x1) × [y0, y1)`, which must lie
    /// in [`Film::source_rect`].
    pub fn tile(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> FilmTile {
        let src = self.source_rect();
        assert!(
            x0 < x1 && y0 < y1 && x0 >= src.x0 && y0 >= src.y0 && x1 <= src.x1 && y1 <= src.y1,
            "tile [{x0}, {x1}) × [{y0}, {y1}) outside the film's pixels {src:?}"
        );
        let (m, w) = (self.options.filter.margin(), self.window);
        // The accumulation buffer: the rect with the filter's margin, within the window. Never
        // empty: a rect within the source rect lies within the margin of the window.
        let bx = x0.saturating_sub(m).max(w.x0);
        let by = y0.saturating_sub(m).max(w.y0);
        let bw = (x1.saturating_add(m)).min(w.x1) - bx;
        let bh = (y1.saturating_add(m)).min(w.y1) - by;
        FilmTile {
            rect: TileRect { x0, y0, x1, y1 },
            index: y0 as u64 * self.options.width as u64 + x0 as u64,
            bx,
            by,
            bw,
            bh,
            window: w,
            splat: self.splat,
            data: zeroed(bw as usize * bh as usize * self.splat.stride),
            samples: 0,
            nonfinite: 0,
        }
    }

    /// Adds one tile's sums. Deterministic on its own only for the box filter; use
    /// [`Film::merge_tiles`] to merge a pass (see the module docs).
    pub fn merge_tile(&mut self, tile: FilmTile) {
        let w = self.window;
        assert!(
            tile.splat.stride == self.splat.stride
                && tile.splat.filter == self.splat.filter
                && tile.window == w
                && tile.bx >= w.x0
                && tile.by >= w.y0
                && tile.bx + tile.bw <= w.x1
                && tile.by + tile.bh <= w.y1,
            "tile comes from a different film"
        );
        let s = self.splat.stride;
        let row = tile.bw as usize * s;
        for ty in 0..tile.bh as usize {
            let fy = (tile.by - w.y0) as usize + ty;
            let dst0 = (fy * self.width as usize + (tile.bx - w.x0) as usize) * s;
            let dst = &mut self.data[dst0..dst0 + row];
            let src = &tile.data[ty * row..(ty + 1) * row];
            for (d, v) in dst.iter_mut().zip(src) {
                *d += v;
            }
        }
        self.samples += tile.samples;
        self.nonfinite += tile.nonfinite;
    }

    /// Merges tiles in [`FilmTile::index`] order (stable for equal indices): the fixed order that
    /// makes the image independent of the thread count.
    pub fn merge_tiles(&mut self, mut tiles: Vec<FilmTile>) {
        tiles.sort_by_key(|t| t.index);
        for t in tiles {
            self.merge_tile(t);
        }
    }

    /// Adds another film's sums (a separately rendered pass, or a piece of a farm render) to
    /// the pixels of its window. The same frame and options are required, and its window must
    /// lie within this one's ([`Film::can_merge`]).
    pub fn merge_film(&mut self, other: &Film) {
        assert!(
            self.can_merge(other),
            "cannot merge films of different frames"
        );
        let s = self.splat.stride;
        let (w, o) = (self.window, other.window);
        let row = other.width as usize * s;
        for y in 0..other.height as usize {
            let dy = (o.y0 - w.y0) as usize + y;
            let d0 = (dy * self.width as usize + (o.x0 - w.x0) as usize) * s;
            let dst = &mut self.data[d0..d0 + row];
            for (d, v) in dst.iter_mut().zip(&other.data[y * row..(y + 1) * row]) {
                *d += v;
            }
        }
        self.samples += other.samples;
        self.nonfinite += other.nonfinite;
    }

    /// Whether [`Film::merge_film`] can add `other`: the same frame and options, and a window
    /// within this one's.
    pub fn can_merge(&self, other: &Film) -> bool {
        self.options == other.options && self.window.contains_rect(&other.window)
    }

    #[inline]
    fn px(&self, x: u32, y: u32) -> &[f64] {
        let s = self.splat.stride;
        let i = (y as usize * self.width as usize + x as usize) * s;
        &self.data[i..i + s]
    }

    /// Σw of a pixel (the sample count with the box filter).
    pub fn weight_sum(&self, x: u32, y: u32) -> f64 {
        self.px(x, y)[SW]
    }

    /// The developed linear-sRGB value of a pixel (0 where no sample landed).
    pub fn pixel_rgb(&self, x: u32, y: u32) -> Vec3 {
        let d = self.px(x, y);
        if d[SW] > 0.0 {
            let inv = 1.0 / d[SW];
            Vec3::new(
                (d[SUM] * inv) as f32,
                (d[SUM + 1] * inv) as f32,
                (d[SUM + 2] * inv) as f32,
            )
        } else {
            Vec3::ZERO
        }
    }

    /// Covariance matrix (row-major, RGB) of a pixel's mean, or `None` with fewer than two
    /// (effective) samples, where it is unknown.
    pub fn covariance_of_mean(&self, x: u32, y: u32) -> Option<[[f64; 3]; 3]> {
        let d = self.px(x, y);
        let (sw, sw2) = (d[SW], d[SW2]);
        // Effective sample count (Σw)²/Σw² must exceed 1 for the variance to be estimable.
        if sw.is_nan() || sw <= 0.0 || sw * sw <= sw2 * (1.0 + 1e-9) {
            return None;
        }
        let denom = sw - sw2 / sw;
        let scale = sw2 / (sw * sw) / denom;
        let s = [d[SUM], d[SUM + 1], d[SUM + 2]];
        let m = |i: usize, j: usize| -> f64 {
            match (i.min(j), i.max(j)) {
                (0, 0) => d[MOM],
                (1, 1) => d[MOM + 1],
                (2, 2) => d[MOM + 2],
                (0, 1) => d[MOM + 3],
                (0, 2) => d[MOM + 4],
                _ => d[MOM + 5],
            }
        };
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (m(i, j) - s[i] * s[j] / sw) * scale;
            }
            c[i][i] = c[i][i].max(0.0);
        }
        Some(c)
    }

    /// Developed colour channels (row-major, row 0 at the top).
    pub fn color(&self, color: OutputColor) -> [Vec<f32>; 3] {
        let m = color.matrix();
        let n = self.width as usize * self.height as usize;
        let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for y in 0..self.height {
            for x in 0..self.width {
                let i = (y * self.width + x) as usize;
                let v = m * self.pixel_rgb(x, y);
                out[0][i] = v.x;
                out[1][i] = v.y;
                out[2][i] = v.z;
            }
        }
        out
    }

    /// Developed linear sRGB.
    pub fn rgb(&self) -> [Vec<f32>; 3] {
        self.color(OutputColor::Rgb)
    }

    /// Per-pixel variance of the pixel mean of each channel (NaN where unknown: < 2 samples).
    pub fn variance_of_mean_in(&self, color: OutputColor) -> [Vec<f32>; 3] {
        let m = color.matrix();
        let n = self.width as usize * self.height as usize;
        let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for y in 0..self.height {
            for x in 0..self.width {
                let i = (y * self.width + x) as usize;
                let c = self.covariance_of_mean(x, y);
                for (k, plane) in out.iter_mut().enumerate() {
                    plane[i] = match c {
                        None => f32::NAN,
                        Some(c) => {
                            // Var((M x)_k) = Σ_ij M_ki M_kj C_ij.
                            let row = m.row(k);
                            let mut v = 0.0;
                            for a in 0..3 {
                                for b in 0..3 {
                                    v += row[a] as f64 * row[b] as f64 * c[a][b];
                                }
                            }
                            v.max(0.0) as f32
                        }
                    };
                }
            }
        }
        out
    }

    /// Per-pixel variance of the RGB pixel mean (NaN where unknown).
    pub fn variance_of_mean(&self) -> [Vec<f32>; 3] {
        self.variance_of_mean_in(OutputColor::Rgb)
    }

    /// Developed spectral bands: (band centre in nm, band-averaged radiance per pixel).
    pub fn spectral(&self) -> Vec<(f32, Vec<f32>)> {
        let n = self.width as usize * self.height as usize;
        self.spectral_bands()
            .iter()
            .enumerate()
            .map(|(b, band)| {
                let mut v = vec![0.0f32; n];
                for (i, out) in v.iter_mut().enumerate() {
                    let d = &self.data[i * self.splat.stride..];
                    if d[SW] > 0.0 {
                        *out = (d[HEAD + b] / d[SW]) as f32;
                    }
                }
                (band.centre(), v)
            })
            .collect()
    }

    /// The developed image with the channels and header attributes an EXR of it would have.
    pub fn to_image(&self, opts: &ExrOptions) -> Image {
        let mut img = Image::new(self.width as usize, self.height as usize);
        img.compression = opts.compression;
        let names = opts.color.channel_names();
        for (name, data) in names.iter().zip(self.color(opts.color)) {
            img.push_channel(*name, data);
        }
        if opts.variance {
            for (name, data) in names.iter().zip(self.variance_of_mean_in(opts.color)) {
                img.push_channel(format!("var.{name}"), data);
            }
        }
        let spectral = opts.spectral && self.options.spectral_bands > 0;
        if spectral {
            for (centre, data) in self.spectral() {
                img.push_channel(spectral_channel_name(centre), data);
            }
        }
        img.set_meta("neumann.version", MetaValue::Text(VERSION.into()));
        img.set_meta(
            "neumann.filter",
            MetaValue::Text(match self.options.filter {
                Filter::Box => "box".into(),
                Filter::Gaussian { stddev } => format!("gaussian stddev={stddev}"),
            }),
        );
        img.set_meta("neumann.samples", MetaValue::F64(self.samples as f64));
        if spectral {
            img.set_meta(
                "spectralLayoutVersion",
                MetaValue::Text(SPECTRAL_LAYOUT_VERSION.into()),
            );
            img.set_meta("emissiveUnits", MetaValue::Text(EMISSIVE_UNITS.into()));
            let b = self.spectral_bands()[0];
            img.set_meta("neumann.spectralBandWidth", MetaValue::F32(b.hi - b.lo));
        }
        for (k, v) in &opts.metadata {
            img.set_meta(k, v.clone());
        }
        img
    }

    /// Writes a float32 EXR atomically (temp file in the same directory, then rename).
    pub fn write_exr(&self, path: impl AsRef<Path>, opts: &ExrOptions) -> Result<(), FilmError> {
        self.to_image(opts).write_exr(path)
    }

    /// Writes an 8-bit sRGB preview: `exposure · RGB`, clamped to [0, 1], sRGB-encoded; atomic.
    pub fn write_png(&self, path: impl AsRef<Path>, exposure: f32) -> Result<(), FilmError> {
        let [r, g, b] = self.rgb();
        png_io::write_rgb_preview(
            path.as_ref(),
            self.width as usize,
            self.height as usize,
            [&r, &g, &b],
            exposure,
        )
    }
}

impl FilmTile {
    /// The fixed merge key: `y0 · width + x0` of the tile's rect.
    pub fn index(&self) -> u64 {
        self.index
    }
    pub fn rect(&self) -> TileRect {
        self.rect
    }
    pub fn sample_count(&self) -> u64 {
        self.samples
    }

    /// Adds one camera sample generated in film pixel `pixel` at continuous film position `pos`
    /// (pixel (i, j) covers `[i, i+1) × [j, j+1)`), carrying radiance `l` at wavelengths `wl`.
    /// `pixel` must lie in the tile's rect. Non-finite samples are dropped and counted; returns
    /// whether the sample was kept.
    #[inline]
    pub fn add_sample(
        &mut self,
        pixel: UVec2,
        pos: Vec2,
        wl: &SampledWavelengths,
        l: SampledSpectrum,
    ) -> bool {
        debug_assert!(
            pixel.x >= self.rect.x0
                && pixel.x < self.rect.x1
                && pixel.y >= self.rect.y0
                && pixel.y < self.rect.y1,
            "sample of pixel {pixel} outside tile {:?}",
            self.rect
        );
        // Samples of the margin around a window are counted by the window they belong to.
        let own = self.window.contains(pixel);
        let Some(v) = SampleValue::new(&self.splat, wl, l) else {
            self.nonfinite += own as u64;
            return false;
        };
        self.samples += own as u64;
        let s = self.splat.stride;
        match self.splat.filter {
            Filter::Box => {
                let lx = pixel.x.wrapping_sub(self.bx);
                let ly = pixel.y.wrapping_sub(self.by);
                if lx < self.bw && ly < self.bh {
                    let i = (ly as usize * self.bw as usize + lx as usize) * s;
                    v.accumulate(&mut self.data[i..i + s], 1.0);
                }
            }
            Filter::Gaussian { .. } => self.splat_gaussian(&v, pos),
        }
        true
    }

    #[inline]
    fn splat_gaussian(&mut self, v: &SampleValue, pos: Vec2) {
        let k = self.splat.kernel;
        let s = self.splat.stride;
        // Distances are to pixel centres i + 0.5, so work relative to pos − 0.5.
        let (cx, cy) = (pos.x - 0.5, pos.y - 0.5);
        let x_lo = ((cx - k.radius).ceil() as i64).max(self.bx as i64);
        let x_hi = ((cx + k.radius).floor() as i64).min(self.bx as i64 + self.bw as i64 - 1);
        let y_lo = ((cy - k.radius).ceil() as i64).max(self.by as i64);
        let y_hi = ((cy + k.radius).floor() as i64).min(self.by as i64 + self.bh as i64 - 1);
        if x_lo > x_hi || y_lo > y_hi {
            return;
        }
        // 2·MAX_RADIUS + 1 ≤ 31 columns.
        let mut wx = [0.0f32; 32];
        let nx = ((x_hi - x_lo + 1) as usize).min(32);
        for (i, w) in wx.iter_mut().enumerate().take(nx) {
            *w = k.eval((x_lo + i as i64) as f32 - cx);
        }
        for y in y_lo..=y_hi {
            let wy = k.eval(y as f32 - cy);
            if wy == 0.0 {
                continue;
            }
            let row = (y - self.by as i64) as usize * self.bw as usize;
            for (i, &wxi) in wx.iter().enumerate().take(nx) {
                let w = wxi * wy;
                if w == 0.0 {
                    continue;
                }
                let p = (row + (x_lo + i as i64 - self.bx as i64) as usize) * s;
                v.accumulate(&mut self.data[p..p + s], w as f64);
            }
        }
    }
}

#[cfg(test)]
mod tests;
