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

    /// The location of byte `offset` in `text`.
    pub fn at_offset(file: impl Into<PathBuf>, text: &str, offset: usize) -> Self {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        // Columns count characters, as editors show them, not bytes.
        let line_start = before.rfind('\n').map_or(0, |nl| nl + 1);
        let col = before[line_start..].chars().count() + 1;
        Self {
            file: file.into(),
            line_col: Some((line, col)),
        }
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
}
