//! Pieces of a farm render: `render --samples K/N` (the K-th of N disjoint sample ranges of the
//! spp) and `render --crop X0,X1,Y0,Y1` (a window of the frame), alone or together, and with
//! `--frames`. A piece is written as a film state (`src/film/state.rs`): the window's per-pixel
//! sums and moments, which samples of which pixels at which seed it holds, frame and shutter,
//! scene digest and version. `neumann merge` ([`super::merge`]) adds pieces up.
//!
//! Every camera sample is a pure function of (seed, pixel, sample index), so the N sample
//! ranges of a render hold exactly the samples of the whole render, and their merge is the same
//! estimator (equal up to the order of the floating-point sums); the windows of a crop hold,
//! bit for bit, the full frame's sums of their pixels.

use neumann::film::{FilmOptions, SampleRange, StateHeader, TileRect};
use std::path::Path;

/// `--samples K/N`: the K-th (1-based) of N sample ranges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Samples {
    pub k: u32,
    pub n: u32,
}

impl Samples {
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "--samples must be K/N, the K-th of N sample ranges with 1 <= K <= N (e.g. 2/4), \
                 got `{text}`"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u32, u32) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// Samples `[start, end)` of `spp`: range K of N splits them as evenly as integers allow.
    pub fn range(&self, spp: u32) -> Result<(u32, u32), String> {
        if self.n > spp {
            return Err(format!(
                "--samples {}/{}: {} ranges of {spp} samples per pixel would leave some empty; \
                 give N <= {spp} or more --spp",
                self.k, self.n, self.n
            ));
        }
        let at = |i: u32| (i as u64 * spp as u64 / self.n as u64) as u32;
        Ok((at(self.k - 1), at(self.k)))
    }
}

/// `--crop X0,X1,Y0,Y1`: the pixels `[X0, X1) × [Y0, Y1)` of a `width × height` frame.
pub fn parse_crop(text: &str, width: u32, height: u32) -> Result<TileRect, String> {
    let bad = || {
        format!(
            "--crop must be X0,X1,Y0,Y1 with 0 <= X0 < X1 <= {width} and 0 <= Y0 < Y1 <= {height} \
             (the frame's pixels [X0, X1) × [Y0, Y1)), got `{text}`"
        )
    };
    let v: Vec<u32> = (text.split(','))
        .map(|s| s.trim().parse().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    let [x0, x1, y0, y1] = v[..] else {
        return Err(bad());
    };
    if !(x0 < x1 && x1 <= width && y0 < y1 && y1 <= height) {
        return Err(bad());
    }
    Ok(TileRect { x0, y0, x1, y1 })
}

/// The default output name of a piece: the scene's stem with what the piece is.
pub fn default_name(stem: &str, samples: Option<Samples>, crop: Option<TileRect>) -> String {
    let mut name = stem.to_string();
    if let Some(s) = samples {
        name += &format!("_s{}of{}", s.k, s.n);
    }
    if let Some(c) = crop {
        name += &format!("_crop{}-{}x{}-{}", c.x0, c.x1, c.y0, c.y1);
    }
    name + ".piece"
}

/// What a complete piece of this render holds, for a rerun to recognise it.
pub struct ExpectedPiece<'a> {
    pub frame: u32,
    pub options: FilmOptions,
    pub digest: &'a str,
    pub range: SampleRange,
}

/// Whether `path` already holds this piece, complete (a rerun of a sequence of pieces skips
/// it): absent is `Ok(false)`; a state of exactly this piece is `Ok(true)`; anything else is
/// an error, so that nothing is overwritten that is not this piece.
pub fn existing(path: &Path, e: &ExpectedPiece) -> Result<bool, String> {
    let remove = format!("remove it to render frame {}", e.frame);
    match std::fs::metadata(path) {
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(err) => return Err(format!("{}: {err}", path.display())),
        Ok(m) if m.is_dir() => return Err(format!("{}: is a directory", path.display())),
        Ok(_) => {}
    }
    let h: StateHeader = neumann::film::Film::read_state_header(path)
        .map_err(|err| format!("{err}: exists but is not a piece; {remove}"))?;
    let ours = h.info.single().is_some_and(|r| {
        (r.seed, r.start, r.end, r.window)
            == (e.range.seed, e.range.start, e.range.end, e.range.window)
    });
    if h.info.frame != e.frame
        || h.options != e.options
        || h.info.scene_digest != e.digest
        || h.info.version != neumann::film::VERSION
        || !ours
    {
        return Err(format!(
            "{}: exists but is another piece (of another frame, scene, sample range, window or \
             version); {remove}",
            path.display()
        ));
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_ranges_partition_the_spp() {
        for (spp, n) in [(16, 4), (10, 3), (7, 7), (1000, 16), (u32::MAX, 5)] {
            let mut next = 0;
            for k in 1..=n {
                let (a, b) = Samples { k, n }.range(spp).unwrap();
                assert_eq!(a, next, "spp {spp} n {n} k {k}");
                assert!(b > a);
                next = b;
            }
            assert_eq!(next, spp);
        }
        assert!(Samples { k: 1, n: 5 }.range(4).is_err());
        for bad in ["0/4", "5/4", "1/0", "4", "a/b", "-1/4", "1/4/2", ""] {
            assert!(Samples::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(Samples::parse(" 2 / 4").unwrap(), Samples { k: 2, n: 4 });
    }

    #[test]
    fn crops_must_be_non_empty_windows_of_the_frame() {
        let r = parse_crop("0,16,8,24", 32, 24).unwrap();
        assert_eq!((r.x0, r.x1, r.y0, r.y1), (0, 16, 8, 24));
        for bad in [
            "0,16,8",
            "16,16,0,4",
            "0,33,0,4",
            "0,4,0,25",
            "4,2,0,1",
            "a,1,0,1",
        ] {
            let e = parse_crop(bad, 32, 24).unwrap_err();
            assert!(e.starts_with("--crop must be X0,X1,Y0,Y1"), "{e}");
        }
    }
}
