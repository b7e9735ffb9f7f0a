//! Frame sequences on the command line: `--frames A..B`, printf-style frame numbers in output
//! names (`frame_%04d.exr`), and whether a frame's output already exists complete.

use neumann::film::{FilmError, Image, frame_keys};
use std::path::{Path, PathBuf};

/// A half-open range of frames `start..end` (`--frames A..B`, or `N` for `N..N+1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    pub start: u32,
    pub end: u32,
}

impl FrameRange {
    /// Parses `A..B` or `N`; errors name `flag`.
    pub fn parse(text: &str, flag: &str) -> Result<Self, String> {
        let num = |s: &str| {
            s.trim().parse::<u32>().map_err(|_| {
                format!("{flag}: expected a frame range A..B or a frame number N, got `{text}`")
            })
        };
        let r = match text.split_once("..") {
            Some((a, b)) => FrameRange {
                start: num(a)?,
                end: num(b)?,
            },
            None => {
                let n = num(text)?;
                let end = n
                    .checked_add(1)
                    .ok_or_else(|| format!("{flag}: frame {n} is too large"))?;
                FrameRange { start: n, end }
            }
        };
        if r.end <= r.start {
            return Err(format!(
                "{flag}: the range {}..{} is empty (A..B renders A to B-1)",
                r.start, r.end
            ));
        }
        Ok(r)
    }

    /// The range must lie in `0..frames` (the scene's animation).
    pub fn check_within(&self, frames: u32, flag: &str) -> Result<(), String> {
        if self.end > frames {
            return Err(format!(
                "{flag}: {}..{} is outside the scene's frames 0..{frames}",
                self.start, self.end
            ));
        }
        Ok(())
    }

    pub fn len(&self) -> u32 {
        self.end - self.start
    }

    pub fn frames(&self) -> std::ops::Range<u32> {
        self.start..self.end
    }
}

/// An output name with at most one printf-style frame number: `%d`, `%Nd` (padded with
/// spaces to N digits), `%0Nd` (padded with zeros); `%%` is a literal `%`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FramePattern {
    prefix: String,
    number: Option<Number>,
    suffix: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Number {
    width: usize,
    zeros: bool,
}

impl FramePattern {
    /// Parses `path`; errors name `flag`.
    pub fn parse(path: &Path, flag: &str) -> Result<Self, String> {
        let text = path.to_str().ok_or_else(|| {
            format!(
                "{flag}: `{}` is not UTF-8 text, which a frame pattern must be",
                path.display()
            )
        })?;
        let mut p = FramePattern {
            prefix: String::new(),
            number: None,
            suffix: String::new(),
        };
        let mut chars = text.char_indices().peekable();
        while let Some((i, c)) = chars.next() {
            let out = if p.number.is_some() {
                &mut p.suffix
            } else {
                &mut p.prefix
            };
            if c != '%' {
                out.push(c);
                continue;
            }
            if chars.next_if(|&(_, c)| c == '%').is_some() {
                out.push('%');
                continue;
            }
            let mut spec = String::new();
            while let Some((_, d)) = chars.next_if(|(_, d)| d.is_ascii_digit()) {
                spec.push(d);
            }
            let conv = chars.next().map(|(_, c)| c);
            let end = chars.peek().map_or(text.len(), |&(j, _)| j);
            let written = &text[i..end];
            if conv != Some('d') {
                return Err(format!(
                    "{flag}: `{written}` in `{text}` is not a frame number (use %d, %4d or %04d; \
                     %% for a literal %)"
                ));
            }
            if p.number.is_some() {
                return Err(format!("{flag}: `{text}` has two frame numbers; give one"));
            }
            let zeros = spec.starts_with('0');
            let width: usize = if spec.is_empty() {
                0
            } else {
                spec.parse().unwrap_or(usize::MAX)
            };
            if width > 32 {
                return Err(format!("{flag}: `{written}` pads to more than 32 digits"));
            }
            p.number = Some(Number { width, zeros });
        }
        Ok(p)
    }

    /// The pattern holds a frame number.
    pub fn has_number(&self) -> bool {
        self.number.is_some()
    }

    /// The path of `frame` (the name itself when the pattern has no number).
    pub fn path(&self, frame: u32) -> PathBuf {
        let n = match self.number {
            None => String::new(),
            Some(Number { width, zeros: true }) => format!("{frame:0width$}"),
            Some(Number { width, .. }) => format!("{frame:width$}"),
        };
        PathBuf::from(format!("{}{n}{}", self.prefix, self.suffix))
    }
}

/// What a frame's output name holds before the frame is rendered.
pub enum Existing {
    /// Nothing: render the frame.
    Absent,
    /// The frame, complete: skip it.
    Complete,
}

/// What a complete output of frame `frame` must be.
pub struct Expected<'a> {
    pub frame: u32,
    pub width: usize,
    pub height: usize,
    pub frame_seed: u64,
    /// The channel names this render writes, sorted.
    pub channels: &'a [String],
}

/// Whether `path` already holds frame `e.frame`, complete. neumann writes every output to a
/// temporary file and renames it, so a file under the final name is whole; it is this frame if
/// it reads as an EXR of the film's size with this render's channels, whose `neumann.frame` and
/// `neumann.frameSeed` are the frame's (the spp and render time may differ: a resumed sequence
/// keeps what it has). Anything
/// else under the name is an error, so that nothing is overwritten that neumann did not write
/// for this frame.
pub fn existing(path: &Path, e: &Expected) -> Result<Existing, String> {
    let remove = format!("remove it to render frame {}", e.frame);
    match std::fs::metadata(path) {
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(Existing::Absent),
        Err(err) => return Err(format!("{}: {err}", path.display())),
        Ok(m) if m.is_dir() => return Err(format!("{}: is a directory", path.display())),
        Ok(_) => {}
    }
    let img = Image::read_exr(path).map_err(|err| {
        let why = match err {
            FilmError::Read { reason, .. } | FilmError::Write { reason, .. } => reason,
        };
        format!(
            "{}: exists but is not a readable EXR ({why}); {remove}",
            path.display()
        )
    })?;
    let frame = img.meta(frame_keys::FRAME).and_then(|v| v.as_f64());
    let Some(frame) = frame else {
        return Err(format!(
            "{}: exists but is not a frame of a neumann sequence (no {} attribute); {remove}",
            path.display(),
            frame_keys::FRAME
        ));
    };
    if frame != e.frame as f64 {
        return Err(format!(
            "{}: exists but holds frame {frame}, not {}; {remove}",
            path.display(),
            e.frame
        ));
    }
    if (img.width, img.height) != (e.width, e.height) {
        return Err(format!(
            "{}: exists but is {}×{}, not the film's {}×{}; {remove}",
            path.display(),
            img.width,
            img.height,
            e.width,
            e.height
        ));
    }
    let seed = img.meta(frame_keys::FRAME_SEED).and_then(|v| v.as_str());
    if seed != Some(e.frame_seed.to_string().as_str()) {
        return Err(format!(
            "{}: exists but frame {} was rendered with another seed ({} {}, this render's {}); \
             {remove}",
            path.display(),
            e.frame,
            frame_keys::FRAME_SEED,
            seed.unwrap_or("missing"),
            e.frame_seed
        ));
    }
    let mut names: Vec<&str> = img.channel_names();
    names.sort();
    if names != e.channels {
        return Err(format!(
            "{}: exists with the channels {}, but this render writes {}; {remove}",
            path.display(),
            names.join(", "),
            e.channels.join(", ")
        ));
    }
    Ok(Existing::Complete)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pat(s: &str) -> Result<FramePattern, String> {
        FramePattern::parse(Path::new(s), "-o")
    }

    #[test]
    fn patterns_format_like_printf() {
        let p = |s: &str, f: u32| pat(s).unwrap().path(f).to_str().unwrap().to_string();
        assert_eq!(p("out/frame_%04d.exr", 7), "out/frame_0007.exr");
        assert_eq!(p("out/frame_%04d.exr", 123_456), "out/frame_123456.exr");
        assert_eq!(p("f%d.exr", 0), "f0.exr");
        assert_eq!(p("f%d.exr", 42), "f42.exr");
        assert_eq!(p("f%5d.exr", 42), "f   42.exr");
        assert_eq!(p("f%0d.exr", 42), "f42.exr");
        assert_eq!(p("100%%_%03d.exr", 5), "100%_005.exr");
        assert_eq!(p("a%%d.exr", 5), "a%d.exr");
        assert_eq!(p("%02d/x.exr", 3), "03/x.exr");
        assert!(pat("out/frame_%04d.exr").unwrap().has_number());
        assert!(!pat("plain.exr").unwrap().has_number());
        assert!(!pat("50%%.exr").unwrap().has_number());
        assert_eq!(p("plain.exr", 9), "plain.exr");
    }

    #[test]
    fn other_conversions_and_two_numbers_are_refused() {
        for (s, want) in [
            ("f_%s.exr", "`%s`"),
            ("f_%x.exr", "`%x`"),
            ("f_%-4d.exr", "`%-`"),
            ("f_%.3d.exr", "`%.`"),
            ("f_%4.exr", "`%4.`"),
            ("f_%", "`%`"),
            ("f_%04", "`%04`"),
        ] {
            let e = pat(s).unwrap_err();
            assert!(
                e.starts_with("-o: ") && e.contains(want) && e.contains("not a frame number"),
                "{s}: {e}"
            );
        }
        let e = pat("f_%d_%04d.exr").unwrap_err();
        assert_eq!(e, "-o: `f_%d_%04d.exr` has two frame numbers; give one");
        assert!(pat("f_%099d.exr").unwrap_err().contains("32 digits"));
        let e = FramePattern::parse(Path::new("p_%q.png"), "--preview").unwrap_err();
        assert!(e.starts_with("--preview: "), "{e}");
    }

    #[test]
    fn frame_ranges() {
        let r = |s: &str| FrameRange::parse(s, "--frames");
        assert_eq!(r("0..48"), Ok(FrameRange { start: 0, end: 48 }));
        assert_eq!(r("5"), Ok(FrameRange { start: 5, end: 6 }));
        assert_eq!(r("3..4").unwrap().len(), 1);
        assert_eq!(
            r("4..4").unwrap_err(),
            "--frames: the range 4..4 is empty (A..B renders A to B-1)"
        );
        assert!(r("5..2").unwrap_err().contains("empty"));
        for bad in ["", "a..b", "-1..3", "1..", "..3", "1...3", "1-3", "2.5"] {
            let e = r(bad).unwrap_err();
            assert!(
                e.starts_with("--frames: expected a frame range"),
                "{bad}: {e}"
            );
        }
        assert!(r("4294967295").unwrap_err().contains("too large"));
        let ok = r("0..48").unwrap();
        assert_eq!(ok.check_within(48, "--frames"), Ok(()));
        assert_eq!(
            r("40..50")
                .unwrap()
                .check_within(48, "--frames")
                .unwrap_err(),
            "--frames: 40..50 is outside the scene's frames 0..48"
        );
    }
}
