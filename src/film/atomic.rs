//! Atomic file replacement: write a temporary file beside the target, flush it to disk, rename
//! it over the target. On any error the temporary file is removed and an existing target is left
//! exactly as it was; a reader never sees a partial file.
//!
//! What an output path may name: nothing yet, or a regular file (replaced). A symbolic link is
//! followed to the file it names, so the rename replaces that file and the link stays a link
//! (as `cp` or a shell redirection would write through it). Anything else (a directory, a FIFO,
//! a device such as `/dev/null`, a socket) is refused: a rename would replace the special file
//! itself with a regular one. [`check_output`] runs the same checks before a render starts,
//! and creates and removes the temporary file the write will use, so an unwritable directory or
//! a name the file system cannot hold is refused before any work is done.

use super::FilmError;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Longest part of the target's name kept in the temporary name (bytes): the temporary name adds
/// about 30 bytes, and file systems limit a name to 255.
const TEMP_NAME_KEEP: usize = 96;

fn temp_path(path: &Path) -> Result<PathBuf, String> {
    let name = path
        .file_name()
        .ok_or_else(|| "the path has no file name".to_string())?
        .to_string_lossy();
    let mut keep = name.len().min(TEMP_NAME_KEEP);
    while !name.is_char_boundary(keep) {
        keep -= 1;
    }
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    Ok(parent_dir(path).join(format!(".{}.{}.{n}.tmp", &name[..keep], std::process::id())))
}

/// The directory a path's file lives in (`.` for a bare name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The path with every symbolic link of its last component followed (a dangling link resolves to
/// the path it names).
fn follow_links(path: &Path) -> Result<PathBuf, String> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = std::fs::read_link(&p).map_err(|e| format!("cannot read the link: {e}"))?;
                p = if t.is_absolute() {
                    t
                } else {
                    parent_dir(&p).join(t)
                };
            }
            _ => return Ok(p),
        }
    }
    Err("too many levels of symbolic links".into())
}

/// The file an output path names (links followed), if it may be replaced: absent or a regular
/// file, in an existing directory.
fn output_target(path: &Path) -> Result<PathBuf, String> {
    let target = follow_links(path)?;
    let via = if target != path {
        format!(" (the link's target {})", target.display())
    } else {
        String::new()
    };
    match std::fs::metadata(&target) {
        Ok(m) if m.is_file() => {}
        Ok(m) => {
            return Err(format!(
                "is {}{via}, not a regular file",
                crate::shape::input::file_kind(&m.file_type())
            ));
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(format!("{e}{via}")),
    }
    let dir = parent_dir(&target);
    if !dir.is_dir() {
        return Err(format!(
            "the output directory {} does not exist{via}",
            dir.display()
        ));
    }
    Ok(target)
}

/// Checks before rendering that `path` can be written as [`write_atomic`] will write it: what it
/// names may be replaced, and a temporary file can be created beside it (created and removed
/// here). Returns the file the write will replace (links followed).
pub fn check_output(path: &Path) -> Result<PathBuf, FilmError> {
    let target = output_target(path).map_err(|e| FilmError::write(path, e))?;
    let tmp = temp_path(&target).map_err(|e| FilmError::write(path, e))?;
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| {
            FilmError::write(
                path,
                format!(
                    "cannot create a file in {}: {e}",
                    parent_dir(&target).display()
                ),
            )
        })?;
    let _ = std::fs::remove_file(&tmp);
    Ok(target)
}

/// Writes `bytes` to `path` atomically (a report, a checkpoint).
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<(), FilmError> {
    write_atomic(path, |w| w.write_all(bytes).map_err(|e| e.to_string()))
}

/// Runs `write` on a buffered temporary file and renames it to `path` if everything succeeded.
pub(crate) fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), String>,
) -> Result<(), FilmError> {
    let target = output_target(path).map_err(|e| FilmError::write(path, e))?;
    let tmp = temp_path(&target).map_err(|e| FilmError::write(path, e))?;
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| FilmError::write(path, format!("cannot create a temporary file: {e}")))?;
    let result = (|| {
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        w.flush().map_err(|e| e.to_string())?;
        let file = w.into_inner().map_err(|e| e.error().to_string())?;
        file.sync_all().map_err(|e| e.to_string())?;
        drop(file);
        std::fs::rename(&tmp, &target).map_err(|e| format!("cannot rename the temporary file: {e}"))
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(FilmError::write(path, e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("neumann-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_long_name_gets_a_temporary_name_the_file_system_can_hold() {
        let d = scratch("long");
        let name = format!("{}.exr", "é".repeat(120)); // 244 bytes: the target fits, barely
        let p = d.join(&name);
        check_output(&p).unwrap();
        write_atomic(&p, |w| w.write_all(b"x").map_err(|e| e.to_string())).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"x");
    }

    #[cfg(unix)]
    #[test]
    fn links_are_written_through_and_special_files_refused() {
        let d = scratch("links");
        let target = d.join("real.exr");
        std::fs::write(&target, b"old").unwrap();
        let link = d.join("link.exr");
        std::os::unix::fs::symlink("real.exr", &link).unwrap();
        assert_eq!(check_output(&link).unwrap(), d.join("real.exr"));
        write_atomic(&link, |w| w.write_all(b"new").map_err(|e| e.to_string())).unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        // A link to a device, and the device itself.
        let dev = d.join("null.exr");
        std::os::unix::fs::symlink("/dev/null", &dev).unwrap();
        for p in [dev.as_path(), Path::new("/dev/null")] {
            let e = check_output(p).unwrap_err().to_string();
            assert!(e.contains("character device"), "{e}");
            assert!(write_atomic(p, |_| Ok(())).is_err());
        }
        use std::os::unix::fs::FileTypeExt;
        assert!(
            std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        let e = check_output(&d).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
    }
}
