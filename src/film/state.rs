//! The film's whole state as a file: what a checkpoint holds (`render --checkpoint`, resumed with
//! `--resume`), and the one format for pieces of a render that are merged later.
//!
//! Layout: the magic line `neumann film state\n`, a little-endian `u64` byte length, that many
//! bytes of a JSON header, then the film's per-pixel sums as little-endian `f64` (every
//! channel: RGB sums, their second moments, the filter weight, spectral bands; see
//! [`super::Film`]). The header holds the film options, the sample counts, a 64-bit FNV-1a
//! checksum of the payload (a truncated or damaged file is refused, never half-read) and
//! whatever the writer records about the render ([`StateInfo`]): spp, seed, sampler, scene
//! digest, neumann version. Written atomically like every output.

use super::{Film, FilmError, FilmOptions, Filter, Splatter, atomic::write_atomic};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8] = b"neumann film state\n";

/// Format version of the file (bumped when the payload's meaning changes).
pub const STATE_FORMAT: u32 = 1;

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
    /// Complete samples per pixel in the film: samples `[0, spp)` of every pixel.
    pub spp: u32,
    pub seed: u64,
    /// `independent` or `zsobol`.
    pub sampler: String,
    /// The spp the sampler laid the samples out for (zsobol's index layout).
    pub layout_spp: u32,
    /// Frame of an animated scene.
    pub frame: u32,
    /// Render time spent so far, seconds.
    pub seconds: f64,
    /// Paths, rays and shadow rays traced so far.
    pub paths: u64,
    pub rays: u64,
    pub shadow_rays: u64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: u32,
    width: u32,
    height: u32,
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
    /// Writes the film's state with `info` to `path`, atomically.
    pub fn write_state(&self, path: &Path, info: &StateInfo) -> Result<(), FilmError> {
        let mut sum = Fnv64::default();
        for v in &self.data {
            sum.update(&v.to_le_bytes());
        }
        let header = Header {
            format: STATE_FORMAT,
            width: self.width,
            height: self.height,
            filter: match self.options.filter {
                Filter::Box => FilterState::Box,
                Filter::Gaussian { stddev } => FilterState::Gaussian { stddev },
            },
            spectral_bands: self.options.spectral_bands,
            samples: self.samples,
            nonfinite: self.nonfinite,
            values: self.data.len() as u64,
            checksum: sum.hex(),
            info: info.clone(),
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
        let err = |e: String| FilmError::read(path, e);
        let meta = std::fs::metadata(path).map_err(|e| err(e.to_string()))?;
        if !meta.is_file() {
            return Err(err(format!(
                "is {}, not a checkpoint file",
                super::atomic::describe_type(meta.file_type())
            )));
        }
        let mut f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
        let mut magic = vec![0u8; MAGIC.len()];
        if f.read_exact(&mut magic).is_err() || magic != MAGIC {
            return Err(err("not a neumann film state (checkpoint) file".into()));
        }
        let mut len = [0u8; 8];
        f.read_exact(&mut len)
            .map_err(|_| err("truncated header".into()))?;
        let len = u64::from_le_bytes(len);
        if len > (1 << 20) || MAGIC.len() as u64 + 8 + len > meta.len() {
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
        if h.width == 0 || h.height == 0 || filter.validate().is_err() || h.spectral_bands > 470 {
            return Err(err("damaged header: film options out of range".into()));
        }
        let options = FilmOptions {
            width: h.width,
            height: h.height,
            filter,
            spectral_bands: h.spectral_bands,
        };
        let splat = Splatter::new(filter, h.spectral_bands);
        let values = h.width as u64 * h.height as u64 * splat.stride as u64;
        let payload_len = MAGIC.len() as u64 + 8 + len + values * 8;
        if h.values != values || meta.len() != payload_len {
            return Err(err(format!(
                "truncated or damaged: {} bytes, the header describes {payload_len}",
                meta.len()
            )));
        }
        let mut film = Film::new(options);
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
            spp: 3,
            seed: 4,
            sampler: "zsobol".into(),
            layout_spp: 64,
            frame: 0,
            seconds: 1.5,
            paths: 100,
            rays: 200,
            shadow_rays: 150,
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
            assert_eq!(i, info());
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
