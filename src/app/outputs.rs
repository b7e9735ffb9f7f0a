//! The files a command will write, checked against each other and against the files it reads,
//! before any work is done: each output may be replaced ([`neumann::film::check_output`]: absent
//! or a regular file, in a writable directory; links followed), and no output is also an input
//! or another output (`-o` naming the scene file, `--preview` equal to `-o`, `compare --png`
//! naming one of the images it compares), and no output's extension names a format other than
//! the one written to it ([`Format`]: `-o out.png` for an EXR).

use neumann::film::check_output;
use std::path::{Path, PathBuf};

/// A file named on the command line or by a scene, with what names it (`-o`, `the scene file`)
/// and, for an output, the format written to it.
pub struct Named<'a> {
    pub what: String,
    pub path: &'a Path,
    pub format: Option<Format>,
}

impl<'a> Named<'a> {
    pub fn new(what: impl Into<String>, path: &'a Path) -> Self {
        Self {
            what: what.into(),
            path,
            format: None,
        }
    }

    /// An output that holds `format`: a name whose extension says another format is refused.
    pub fn writing(what: impl Into<String>, path: &'a Path, format: Format) -> Self {
        Self {
            format: Some(format),
            ..Self::new(what, path)
        }
    }
}

/// What an output holds, for [`check`] to refuse a name that says otherwise (`-o out.png`
/// would have been an OpenEXR file named `.png`, which viewers then fail to open or show as
/// garbage). Names without an extension, or with one that names no format, are taken as given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Format {
    Exr,
    Png,
    /// A film state (`render --samples/--crop`, `merge --state`).
    Piece,
}

/// Extensions of files neumann reads or that image tools write: one of these on an output that
/// holds another format is a mistake, not a choice.
const KNOWN: &[&str] = &[
    "exr", "png", "apng", "piece", "jpg", "jpeg", "hdr", "pfm", "ppm", "pgm", "tif", "tiff", "bmp",
    "gif", "webp", "json", "obj", "ply", "xml",
];

impl Format {
    fn extensions(self) -> &'static [&'static str] {
        match self {
            Format::Exr => &["exr"],
            Format::Png => &["png", "apng"],
            Format::Piece => &["piece"],
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Format::Exr => "an OpenEXR image",
            Format::Png => "a PNG image",
            Format::Piece => "a film state (a piece: `neumann merge` the pieces into an EXR)",
        }
    }
}

/// Refuses `o` if its extension names a format other than the one written to it.
fn check_format(o: &Named) -> Result<(), String> {
    let (Some(format), Some(ext)) = (o.format, o.path.extension()) else {
        return Ok(());
    };
    let ext = ext.to_string_lossy().to_lowercase();
    if format.extensions().contains(&ext.as_str()) || !KNOWN.contains(&ext.as_str()) {
        return Ok(());
    }
    Err(format!(
        "{} {}: writes {}, but the name says .{ext}: name it .{}",
        o.what,
        o.path.display(),
        format.describe(),
        format.extensions()[0]
    ))
}

/// Checks `outputs` (see the module doc); the error is one line naming the flag and the file.
pub fn check(inputs: &[Named], outputs: &[Named]) -> Result<(), String> {
    for (i, o) in outputs.iter().enumerate() {
        check_output(o.path).map_err(|e| format!("{}: {e}", o.what))?;
        if let Some(input) = inputs.iter().find(|f| same_file(o.path, f.path)) {
            return Err(format!(
                "{} {}: is also {} ({}): an output must not replace an input",
                o.what,
                o.path.display(),
                input.what,
                input.path.display()
            ));
        }
        if let Some(other) = outputs[..i].iter().find(|f| same_file(o.path, f.path)) {
            return Err(format!(
                "{} {}: is the same file as {} ({})",
                o.what,
                o.path.display(),
                other.what,
                other.path.display()
            ));
        }
        // Last: a device, an input or another output is the graver mistake to report.
        check_format(o)?;
    }
    Ok(())
}

/// Whether two paths name the same file: the same inode if both exist (hard links, links,
/// `./a` and `a`), else the same absolute path once links and `..` are resolved.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        use std::os::unix::fs::MetadataExt;
        return (x.dev(), x.ino()) == (y.dev(), y.ino());
    }
    match (resolved(a), resolved(b)) {
        (Some(x), Some(y)) => x == y,
        _ => false,
    }
}

/// The absolute path of a file that may not exist yet: its directory canonicalised.
fn resolved(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = std::fs::canonicalize(p) {
        return Some(c);
    }
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(dir).ok()?.join(p.file_name()?))
}

/// The files a scene reads besides itself: every `filename` in its description (meshes),
/// resolved against the scene's directory as the loader resolves them.
pub fn scene_inputs(scene: &Path) -> Vec<PathBuf> {
    fn walk(v: &serde_json::Value, base: &Path, out: &mut Vec<PathBuf>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, v) in m {
                    match (k.as_str(), v) {
                        ("filename", serde_json::Value::String(f)) => out.push(base.join(f)),
                        _ => walk(v, base, out),
                    }
                }
            }
            serde_json::Value::Array(a) => a.iter().for_each(|v| walk(v, base, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(desc) = neumann::scene::read_file(scene)
        && let Ok(v) = serde_json::to_value(&desc)
    {
        let base = scene.parent().unwrap_or(Path::new("."));
        walk(&v, base, &mut out);
    }
    out
}
