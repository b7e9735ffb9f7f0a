//! Reading the files a scene names (the scene file itself, OBJ and PLY meshes) safely.
//!
//! Every such file must be a **regular file** (after following symbolic links): a directory,
//! a named pipe, a device such as `/dev/zero` or a socket is refused by what it is, before it is
//! opened (opening a FIFO would wait for a writer; reading `/dev/zero` never ends). Its size is
//! capped before it is read, and the read itself stops one byte past the cap, so a file that
//! grows while it is read, or claims a size it does not have, cannot exhaust memory either.
//!
//! | file | at most |
//! |---|---|
//! | scene (JSON) | [`SCENE_MAX_BYTES`] (256 MiB) |
//! | mesh (OBJ, PLY) | 1/16 of the machine's memory ([`mesh_max_bytes`]): a mesh and its BVH take about 14 times its file's bytes |

use std::io::Read;
use std::path::Path;

/// Largest scene file read: far beyond any hand-written or generated scene (meshes live in
/// their own files).
pub const SCENE_MAX_BYTES: u64 = 256 << 20;

/// Largest mesh file read: 1/16 of the machine's physical memory ([`physical_memory`]). A
/// loaded mesh with its BVH takes about 270 bytes per triangle at its peak (measured on the
/// 10M-triangle torus knot: 2598 MiB), some 14 times the 19 bytes a triangle takes in a
/// binary PLY (an OBJ's text takes about as much), so a larger file could not be rendered here.
pub fn mesh_max_bytes() -> u64 {
    physical_memory() / 16
}

/// Peak bytes a triangle takes once loaded with its BVH (measured on the 10M-triangle knot).
pub const BYTES_PER_TRIANGLE: u64 = 270;

/// The machine's physical memory (`MemTotal` of `/proc/meminfo`), or 16 GiB where that cannot
/// be read.
pub fn physical_memory() -> u64 {
    read_meminfo().unwrap_or(16 << 30)
}

fn read_meminfo() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// Why a file could not be read; `Display` reads after "cannot read FILE: ".
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum InputError {
    NotFound,
    /// Not a regular file: what it is instead ("a directory", "a named pipe (FIFO)", …).
    NotRegular(&'static str),
    TooLarge {
        size: u64,
        max: u64,
    },
    Io(String),
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InputError::NotFound => f.write_str("not found"),
            InputError::NotRegular(what) => write!(f, "it is {what}, not a regular file"),
            InputError::TooLarge { size, max } => write!(
                f,
                "it is {}, more than the {} allowed",
                bytes(*size),
                bytes(*max)
            ),
            InputError::Io(e) => f.write_str(e),
        }
    }
}

/// A mesh file's bytes ([`read_regular`] with [`mesh_max_bytes`]), errors naming the file.
pub(crate) fn read_mesh(path: &Path) -> Result<Vec<u8>, super::MeshError> {
    let name = path.display().to_string();
    read_regular(path, mesh_max_bytes()).map_err(|e| {
        super::MeshError::new(
            &name,
            None,
            match e {
                InputError::NotFound => "mesh file not found".to_string(),
                e => format!("cannot read the mesh file: {e}"),
            },
        )
    })
}

/// The lines of `text`, each ended by `\n`, `\r\n` or a lone `\r` (classic Mac OS), without
/// their ends: what a robust reader of text meshes accepts whatever system wrote the file.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = text;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let Some(i) = rest.find(['\n', '\r']) else {
            return Some(std::mem::take(&mut rest));
        };
        let line = &rest[..i];
        let end = if rest[i..].starts_with("\r\n") { 2 } else { 1 };
        rest = &rest[i + end..];
        Some(line)
    })
}

/// `12.3 MiB`, `4 GiB`, `512 bytes`.
pub fn bytes(n: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if n < 1024 {
        return format!("{n} bytes");
    }
    let mut v = n as f64 / 1024.0;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", UNITS[u])
}

/// What a file type is, for a refusal ("is a directory, not a regular file"): the one
/// wording of inputs (scene, meshes) and outputs (`film`'s atomic writes, film states).
pub fn file_kind(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_dir() {
        "a directory"
    } else if ft.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// The whole of the regular file at `path`, if it has at most `max` bytes.
pub fn read_regular(path: &Path, max: u64) -> Result<Vec<u8>, InputError> {
    let io = |e: std::io::Error| match e.kind() {
        std::io::ErrorKind::NotFound => InputError::NotFound,
        std::io::ErrorKind::PermissionDenied => InputError::Io("permission denied".into()),
        _ => InputError::Io(e.to_string()),
    };
    // `metadata` follows symbolic links; it does not open the file (a FIFO would block).
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(InputError::NotRegular(file_kind(&meta.file_type())));
    }
    if meta.len() > max {
        return Err(InputError::TooLarge {
            size: meta.len(),
            max,
        });
    }
    let file = std::fs::File::open(path).map_err(io)?;
    // The file may have been replaced between the two looks.
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(InputError::NotRegular(file_kind(&meta.file_type())));
    }
    let mut data = Vec::with_capacity(meta.len().min(max) as usize);
    file.take(max + 1).read_to_end(&mut data).map_err(io)?;
    if data.len() as u64 > max {
        return Err(InputError::TooLarge {
            size: data.len() as u64,
            max,
        });
    }
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_is_not_a_regular_file() {
        let dir = std::env::temp_dir().join(format!("neumann-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(
            read_regular(&dir, 100),
            Err(InputError::NotRegular("a directory"))
        );
        assert_eq!(
            read_regular(&dir.join("absent"), 100),
            Err(InputError::NotFound)
        );
        #[cfg(unix)]
        assert_eq!(
            read_regular(Path::new("/dev/zero"), 100),
            Err(InputError::NotRegular("a character device"))
        );
        let f = dir.join("f.txt");
        std::fs::write(&f, b"hello").unwrap();
        assert_eq!(read_regular(&f, 5).unwrap(), b"hello");
        assert_eq!(
            read_regular(&f, 4),
            Err(InputError::TooLarge { size: 5, max: 4 })
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_line_end() {
        for text in ["a\nb\n\nc", "a\r\nb\r\n\r\nc", "a\rb\r\rc", "a\nb\r\n\rc\n"] {
            assert_eq!(
                lines(text).collect::<Vec<_>>(),
                ["a", "b", "", "c"],
                "{text:?}"
            );
        }
        assert_eq!(lines("").count(), 0);
    }

    #[test]
    fn sizes_read_well() {
        assert_eq!(bytes(10), "10 bytes");
        assert_eq!(bytes(1536), "1.5 KiB");
        assert_eq!(bytes(256 << 20), "256.0 MiB");
        assert!(mesh_max_bytes() > 1 << 20);
    }
}
