//! Scene errors: one line naming the file, the JSON path and the reason.

use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: PathBuf,
    /// JSON path such as `shapes[2].bsdf.alpha`; empty for whole-file errors.
    pub path: String,
    pub msg: String,
}

impl SceneError {
    pub fn new(file: &Path, path: impl Into<String>, msg: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            path: path.into(),
            msg: msg.into(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // One line whatever the file name, the path (a key may hold an escaped newline) or the
        // message holds.
        let (file, path, msg) = (
            one_line(&self.file.display().to_string()),
            one_line(&self.path),
            one_line(&self.msg),
        );
        if path.is_empty() {
            write!(f, "{file}: {msg}")
        } else {
            write!(f, "{file}: {path}: {msg}")
        }
    }
}

/// `s` with its control characters and Unicode line separators escaped (`\n`, `\u{2028}`), so
/// that it prints as one line.
pub fn one_line(s: &str) -> String {
    if !s.chars().any(breaks_line) {
        return s.to_string();
    }
    s.chars()
        .map(|c| {
            if breaks_line(c) {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

fn breaks_line(c: char) -> bool {
    c.is_control() || matches!(c, '\u{2028}' | '\u{2029}')
}

impl std::error::Error for SceneError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn always_one_line() {
        let e = SceneError::new(
            Path::new("a\nb.json"),
            "s\nsor.type",
            "bad\r\nvalue \u{2028}x\u{85}",
        );
        assert_eq!(
            e.to_string(),
            "a\\nb.json: s\\nsor.type: bad\\r\\nvalue \\u{2028}x\\u{85}"
        );
        assert_eq!(one_line("plain: text"), "plain: text");
    }
}
