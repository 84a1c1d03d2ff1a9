//! The library's one error type. Input errors (scene, mesh, options) carry the
//! file and, where there is one, the line and column; the CLI maps them to exit
//! status 2. Vulkan errors name the failing call; the CLI maps them to 1.

use std::fmt;
use std::path::PathBuf;

use ash::vk;

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A place in an input file, 1-based, like pbrt's `FileLoc`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileLoc {
    pub file: PathBuf,
    pub line_col: Option<(usize, usize)>,
}

impl FileLoc {
    pub fn file(file: impl Into<PathBuf>) -> Self {
        Self {
            file: file.into(),
            line_col: None,
        }
    }

    /// The location of byte `offset` in `text`. Counts the lines before
    /// it: a reader that locates many offsets in one text takes `Lines`.
    pub fn at_offset(file: impl Into<PathBuf>, text: &str, offset: usize) -> Self {
        let offset = char_start(text, offset);
        let line_start = text[..offset].rfind('\n').map_or(0, |nl| nl + 1);
        let line = text[..line_start].matches('\n').count() + 1;
        Self::at_line(file, text, line, line_start, offset)
    }

    fn at_line(
        file: impl Into<PathBuf>,
        text: &str,
        line: usize,
        line_start: usize,
        offset: usize,
    ) -> Self {
        // Columns count characters, as editors show them, not bytes.
        let col = text[line_start..offset].chars().count() + 1;
        Self {
            file: file.into(),
            line_col: Some((line, col)),
        }
    }
}

/// `offset` within `text`, moved back to a character's first byte.
fn char_start(text: &str, offset: usize) -> usize {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Where each line of a text starts, and whether it is all ASCII, found
/// once: locating an offset is then a binary search, and on an ASCII line
/// its column is its distance from the line's start (on another, a count
/// of the characters before it), whatever the text's length.
#[derive(Debug, Clone)]
pub struct Lines {
    starts: Vec<usize>,
    ascii: Vec<bool>,
}

impl Lines {
    pub fn new(text: &str) -> Lines {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let ends = starts.iter().skip(1).copied().chain([text.len()]);
        let ascii = starts
            .iter()
            .zip(ends)
            .map(|(&a, b)| text.as_bytes()[a..b].is_ascii())
            .collect();
        Lines { starts, ascii }
    }

    /// The location of byte `offset` of `text` (the text this was made from).
    pub fn at(&self, file: impl Into<PathBuf>, text: &str, offset: usize) -> FileLoc {
        let offset = char_start(text, offset);
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line - 1];
        if self.ascii[line - 1] {
            return FileLoc {
                file: file.into(),
                line_col: Some((line, offset - start + 1)),
            };
        }
        FileLoc::at_line(file, text, line, start, offset)
    }
}

impl fmt::Display for FileLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.line_col {
            write!(f, ":{line}:{col}")?;
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a scene, mesh or option that cannot be used as given.
    #[error("{loc}: {message}")]
    Input { loc: FileLoc, message: String },

    /// A bad option or value with no file behind it.
    #[error("{0}")]
    Usage(String),

    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{call} failed: {result}")]
    Vulkan {
        call: &'static str,
        result: vk::Result,
    },

    /// No Vulkan loader or driver: says what to install.
    #[error("{0}")]
    NoVulkan(String),

    /// No suitable device; lists why each one was rejected.
    #[error("{0}")]
    NoDevice(String),

    /// A library call that cannot be right whatever the input: a program's
    /// mistake, such as drawing one renderer's prepared frame with another.
    #[error("{0}")]
    Misuse(String),
}

impl Error {
    pub fn input(loc: FileLoc, message: impl Into<String>) -> Self {
        Error::Input {
            loc,
            message: message.into(),
        }
    }

    /// True for errors in what the user gave, files that cannot be read or
    /// written included (exit status 2); false for failures of the machine or
    /// its Vulkan driver (exit status 1).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Error::Input { .. } | Error::Usage(_) | Error::Io { .. }
        )
    }
}

/// Maps a `vk::Result` to `Error::Vulkan` naming the call.
pub(crate) trait VkCheck<T> {
    fn check(self, call: &'static str) -> Result<T>;
}

impl<T> VkCheck<T> for std::result::Result<T, vk::Result> {
    fn check(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vulkan { call, result })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_map_to_one_based_line_and_column() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(FileLoc::at_offset("f", text, 0).line_col, Some((1, 1)));
        assert_eq!(FileLoc::at_offset("f", text, 6).line_col, Some((2, 1)));
        assert_eq!(FileLoc::at_offset("f", text, 11).line_col, Some((2, 6)));
        assert_eq!(FileLoc::at_offset("f", text, 6).to_string(), "f:2:1");
        let accented = "é = 1\nnom = \"ü\" x\n";
        let x = accented.find('x').unwrap();
        assert_eq!(FileLoc::at_offset("f", accented, x).line_col, Some((2, 11)));
    }

    #[test]
    fn lines_locate_every_offset_as_counting_does() {
        let text = "é = 1\n\nnom = \"ü\" x\nlast = 2\n";
        let lines = Lines::new(text);
        for offset in 0..=text.len() + 2 {
            assert_eq!(
                lines.at("f", text, offset),
                FileLoc::at_offset("f", text, offset),
                "offset {offset}"
            );
        }
    }
}
