//! The film's whole state as a file: what a checkpoint holds (`render --checkpoint`, resumed with
//! `--resume`), and the one format of the pieces of a farm render (`render --samples K/N`,
//! `--crop`) that `neumann merge` adds up.
//!
//! Layout: the magic line `neumann film state\n`, a little-endian `u64` byte length, that many
//! bytes of a JSON header, then the film's per-pixel sums as little-endian `f64` (every
//! channel: RGB sums, their second moments, the filter weight, spectral bands; see
//! [`super::Film`]), for the pixels of its window, row by row. The header holds the frame's
//! size, the window, the film options, the sample counts, a 64-bit FNV-1a checksum of the
//! payload (a truncated or damaged file is refused, never half-read) and what the writer records
//! about the render ([`StateInfo`]): which sample ranges of which pixels at which seed it holds,
//! sampler, frame and shutter, scene digest, neumann version, channels asked for. Written
//! atomically like every output.

use super::{
    Film, FilmError, FilmOptions, Filter, FrameInfo, OutputColor, Splatter, TileRect,
    atomic::write_atomic,
};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8] = b"neumann film state\n";

/// Format version of the file (bumped when the payload's meaning changes). Format 2 added the
/// window and the sample ranges.
pub const STATE_FORMAT: u32 = 2;

/// What a state file records about the render besides the film itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateInfo {
    /// neumann's version that wrote it.
    pub version: String,
    /// Digest of everything the image depends on in the scene (its canonical description and
    /// the bytes of the files it reads), hex.
    pub scene_digest: String,
    /// The scene file, as given on the command line (for messages).
    pub scene_file: String,
    /// The sampler's name ([`crate::render::SamplerType::name`]).
    pub sampler: String,
    /// The spp the sampler laid the samples out for (zsobol's index layout).
    pub layout_spp: u32,
    /// Frame of an animated scene (0 otherwise).
    pub frame: u32,
    /// An animated scene's frame: its seed, fps and shutter (what its EXR header records).
    pub animation: Option<FrameInfo>,
    /// The colour channels and variance the render asked for (what a merged EXR writes).
    pub color: OutputColor,
    pub variance: bool,
    /// Render time spent so far, seconds (summed over merged pieces).
    pub seconds: f64,
    /// Paths, rays and shadow rays traced so far.
    pub paths: u64,
    pub rays: u64,
    pub shadow_rays: u64,
    /// The samples the film holds: one range for a render, a checkpoint or a piece; the
    /// ranges of every piece for a merged state.
    pub ranges: Vec<SampleRange>,
}

/// Samples `[start, end)` of every pixel of `window`, drawn with `seed` (the user's seed; an
/// animated scene derives each frame's from it).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampleRange {
    pub seed: u64,
    pub start: u32,
    pub end: u32,
    pub window: TileRect,
    /// The checksum of the payload of the file this range was first written in: the identity
    /// by which `neumann merge` recognises a piece it has already merged (renders are
    /// deterministic, so a rerun task writes the same piece). Empty until written.
    #[serde(default)]
    pub id: String,
}

impl SampleRange {
    pub fn spp(&self) -> u32 {
        self.end - self.start
    }

    /// Whether the two hold a common sample: the same seed, a common pixel and a common sample
    /// index (samples are a pure function of seed, pixel and index, see `sampling`).
    pub fn overlaps(&self, o: &SampleRange) -> bool {
        self.seed == o.seed
            && self.start < o.end
            && o.start < self.end
            && self.window.overlaps(&o.window)
    }
}

impl StateInfo {
    /// The one range of a render or a checkpoint (`None` for a merged state of several).
    pub fn single(&self) -> Option<&SampleRange> {
        match self.ranges.as_slice() {
            [r] => Some(r),
            _ => None,
        }
    }
}

/// A state file's header: everything but the per-pixel sums ([`Film::read_state_header`]).
#[derive(Clone, Debug)]
pub struct StateHeader {
    pub options: FilmOptions,
    pub window: TileRect,
    /// The payload's checksum.
    pub checksum: String,
    pub info: StateInfo,
}
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: u32,
    /// The frame's size, and the window of it the file holds.
    width: u32,
    height: u32,
    window: TileRect,
    /// `box`, or the Gaussian's standard deviation in pixels.
    filter: FilterState,
    spectral_bands: u32,
    samples: u64,
    nonfinite: u64,
    values: u64,
    checksum: String,
    info: StateInfo,
}

#[derive(Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
enum FilterState {
    Box,
    Gaussian { stddev: f32 },
}

/// 64-bit FNV-1a over bytes (Fowler, Noll, Vo): a checksum, not a cryptographic hash.
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Fnv64(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv64 {
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

impl Film {
    /// Writes the film's state with `info` to `path`, atomically. Ranges without an id get
    /// the payload's checksum as theirs.
    pub fn write_state(&self, path: &Path, info: &StateInfo) -> Result<(), FilmError> {
        let mut sum = Fnv64::default();
        for v in &self.data {
            sum.update(&v.to_le_bytes());
        }
        let mut info = info.clone();
        for r in info.ranges.iter_mut().filter(|r| r.id.is_empty()) {
            r.id = sum.hex();
        }
        let header = Header {
            format: STATE_FORMAT,
            width: self.options.width,
            height: self.options.height,
            window: self.window,
            filter: match self.options.filter {
                Filter::Box => FilterState::Box,
                Filter::Gaussian { stddev } => FilterState::Gaussian { stddev },
            },
            spectral_bands: self.options.spectral_bands,
            samples: self.samples,
            nonfinite: self.nonfinite,
            values: self.data.len() as u64,
            checksum: sum.hex(),
            info,
        };
        let json = serde_json::to_vec(&header).map_err(|e| FilmError::write(path, e))?;
        write_atomic(path, |w| {
            let mut put = |b: &[u8]| w.write_all(b).map_err(|e| e.to_string());
            put(MAGIC)?;
            put(&(json.len() as u64).to_le_bytes())?;
            put(&json)?;
            // The payload in chunks: no second copy of a large film in memory.
            let mut chunk = Vec::with_capacity(1 << 16);
            for part in self.data.chunks(1 << 13) {
                chunk.clear();
                part.iter()
                    .for_each(|v| chunk.extend_from_slice(&v.to_le_bytes()));
                put(&chunk)?;
            }
            Ok(())
        })
    }

    /// Reads a state file: the film and what its writer recorded. Anything that is not a whole
    /// state file of this format is refused with one line naming the file.
    pub fn read_state(path: &Path) -> Result<(Film, StateInfo), FilmError> {
        let (h, mut f, payload_start) = read_header(path)?;
        let err = |e: String| FilmError::read(path, e);
        use std::io::{Seek, SeekFrom};
        f.seek(SeekFrom::Start(payload_start))
            .map_err(|e| err(e.to_string()))?;
        let mut film = Film::with_window(h.options, h.window);
        let mut sum = Fnv64::default();
        let mut chunk = vec![0u8; 1 << 16];
        for part in film.data.chunks_mut(1 << 13) {
            let bytes = &mut chunk[..part.len() * 8];
            f.read_exact(bytes)
                .map_err(|e| err(format!("truncated: {e}")))?;
            sum.update(bytes);
            for (d, b) in part.iter_mut().zip(bytes.chunks_exact(8)) {
                *d = f64::from_le_bytes(b.try_into().expect("8 bytes"));
            }
        }
        if sum.hex() != h.checksum {
            return Err(err("damaged: the checksum does not match".into()));
        }
        film.samples = h.samples;
        film.nonfinite = h.nonfinite;
        Ok((film, h.info))
    }

    /// Reads only the header of a state file (its size and checks are those of
    /// [`Film::read_state`], except the payload's checksum): what `neumann merge` checks every
    /// piece against before it adds any.
    pub fn read_state_header(path: &Path) -> Result<StateHeader, FilmError> {
        let (h, _, _) = read_header(path)?;
        Ok(StateHeader {
            options: h.options,
            window: h.window,
            checksum: h.checksum,
            info: h.info,
        })
    }
}

struct ParsedHeader {
    options: FilmOptions,
    window: TileRect,
    samples: u64,
    nonfinite: u64,
    checksum: String,
    info: StateInfo,
}

/// The header of a state file, the open file and where its payload starts.
fn read_header(path: &Path) -> Result<(ParsedHeader, std::fs::File, u64), FilmError> {
    let err = |e: String| FilmError::read(path, e);
    let meta = std::fs::metadata(path).map_err(|e| err(e.to_string()))?;
    if !meta.is_file() {
        return Err(err(format!(
            "is {}, not a film state (checkpoint or piece) file",
            crate::shape::input::file_kind(&meta.file_type())
        )));
    }
    let mut f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut magic = vec![0u8; MAGIC.len()];
    if f.read_exact(&mut magic).is_err() || magic != MAGIC {
        return Err(err(
            "not a neumann film state (checkpoint or piece) file".into()
        ));
    }
    let mut len = [0u8; 8];
    f.read_exact(&mut len)
        .map_err(|_| err("truncated header".into()))?;
    let len = u64::from_le_bytes(len);
    if len > (1 << 26) || MAGIC.len() as u64 + 8 + len > meta.len() {
        return Err(err("damaged header".into()));
    }
    let mut json = vec![0u8; len as usize];
    f.read_exact(&mut json)
        .map_err(|_| err("truncated header".into()))?;
    let h: Header =
        serde_json::from_slice(&json).map_err(|e| err(format!("damaged header: {e}")))?;
    if h.format != STATE_FORMAT {
        return Err(err(format!(
            "state format {} (this neumann reads format {STATE_FORMAT})",
            h.format
        )));
    }
    let filter = match h.filter {
        FilterState::Box => Filter::Box,
        FilterState::Gaussian { stddev } => Filter::Gaussian { stddev },
    };
    let w = h.window;
    if h.width == 0
        || h.height == 0
        || filter.validate().is_err()
        || h.spectral_bands > 470
        || !(w.x0 < w.x1 && w.y0 < w.y1 && w.x1 <= h.width && w.y1 <= h.height)
    {
        return Err(err(
            "damaged header: film options or window out of range".into()
        ));
    }
    if h.info.ranges.is_empty()
        || (h.info.ranges.iter()).any(|r| r.start >= r.end || !w.contains_rect(&r.window))
    {
        return Err(err("damaged header: a sample range out of range".into()));
    }
    let options = FilmOptions {
        width: h.width,
        height: h.height,
        filter,
        spectral_bands: h.spectral_bands,
    };
    let splat = Splatter::new(filter, h.spectral_bands);
    let values = w.pixels() * splat.stride as u64;
    let payload_start = MAGIC.len() as u64 + 8 + len;
    let file_len = payload_start.checked_add(values.saturating_mul(8));
    if h.values != values || Some(meta.len()) != file_len {
        return Err(err(format!(
            "truncated or damaged: {} bytes, the header describes {}",
            meta.len(),
            file_len.map_or("more than can exist".into(), |n| n.to_string())
        )));
    }
    let parsed = ParsedHeader {
        options,
        window: w,
        samples: h.samples,
        nonfinite: h.nonfinite,
        checksum: h.checksum,
        info: h.info,
    };
    Ok((parsed, f, payload_start))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{UVec2, Vec2};
    use crate::spectrum::{SampledSpectrum, SampledWavelengths};

    fn film(filter: Filter, bands: u32) -> Film {
        let mut f = Film::new(FilmOptions {
            width: 7,
            height: 5,
            filter,
            spectral_bands: bands,
        });
        let mut t = f.tile(0, 0, 7, 5);
        for i in 0..100u32 {
            let (x, y) = (i % 7, (i / 7) % 5);
            let wl = SampledWavelengths::sample_visible((i as f32 + 0.5) / 100.0);
            let pos = Vec2::new(x as f32 + 0.3, y as f32 + 0.6);
            t.add_sample(
                UVec2::new(x, y),
                pos,
                &wl,
                SampledSpectrum::splat(i as f32 * 0.1),
            );
        }
        f.merge_tiles(vec![t]);
        f
    }

    fn info() -> StateInfo {
        StateInfo {
            version: "v".into(),
            scene_digest: "d".into(),
            scene_file: "s.json".into(),
            sampler: "zsobol".into(),
            layout_spp: 64,
            frame: 0,
            animation: None,
            color: OutputColor::Rgb,
            variance: false,
            // The shortest decimal of this f64 is one that serde_json's default (not round-trip)
            // parser reads one ulp off.
            seconds: 0.031220170999999998,
            paths: 100,
            rays: 200,
            shadow_rays: 150,
            ranges: vec![SampleRange {
                seed: 4,
                start: 0,
                end: 3,
                window: TileRect {
                    x0: 0,
                    y0: 0,
                    x1: 7,
                    y1: 5,
                },
                id: String::new(),
            }],
        }
    }

    #[test]
    fn a_state_reads_back_exactly() {
        let dir = std::env::temp_dir().join(format!("neumann-state-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (k, (filter, bands)) in [(Filter::Box, 0), (Filter::Gaussian { stddev: 0.5 }, 12)]
            .into_iter()
            .enumerate()
        {
            let f = film(filter, bands);
            let p = dir.join(format!("{k}.ckpt"));
            f.write_state(&p, &info()).unwrap();
            let (g, i) = Film::read_state(&p).unwrap();
            let mut expected = info();
            expected.ranges[0].id = Film::read_state_header(&p).unwrap().checksum;
            assert_eq!(i, expected);
            assert_eq!(g.window, f.window);
            assert_eq!(g.options, f.options);
            assert_eq!((g.samples, g.nonfinite), (f.samples, f.nonfinite));
            assert!(
                g.data
                    .iter()
                    .zip(&f.data)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            // Merging a state into a film is merging the films (pieces of a render).
            let mut m = film(filter, bands);
            m.merge_film(&g);
            assert_eq!(m.samples, 2 * f.samples);
            // Any single damaged byte of the payload, and any truncation, is refused.
            let bytes = std::fs::read(&p).unwrap();
            for cut in [1, 8, bytes.len() / 2] {
                std::fs::write(&p, &bytes[..bytes.len() - cut]).unwrap();
                assert!(Film::read_state(&p).is_err(), "cut {cut}");
            }
            let mut bad = bytes.clone();
            bad[bytes.len() - 3] ^= 0x10;
            std::fs::write(&p, &bad).unwrap();
            let e = Film::read_state(&p).unwrap_err().to_string();
            assert!(e.contains("checksum"), "{e}");
        }
    }
}
