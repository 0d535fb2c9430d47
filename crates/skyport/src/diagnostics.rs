//! Errors and warnings about input: each names the file, the line where known, and what is wrong.

use std::fmt;
use std::path::{Path, PathBuf};

/// One message about an input file: where (file, line) and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file the message is about.
    pub file: PathBuf,
    /// 1-based line in that file, where known.
    pub line: Option<u32>,
    /// What is wrong, in words.
    pub message: String,
}

impl Diagnostic {
    /// A message about `file` at `line`.
    pub fn new(file: impl AsRef<Path>, line: Option<u32>, message: impl Into<String>) -> Self {
        Self { file: file.as_ref().to_path_buf(), line, message: message.into() }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.file.display(), line, self.message),
            None => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

/// An input that cannot be rendered correctly: a scene, mesh or image file that is missing,
/// malformed or asks for something unsupported.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SceneError(pub Diagnostic);

impl SceneError {
    /// An error about `file` at `line`.
    pub fn new(file: impl AsRef<Path>, line: Option<u32>, message: impl Into<String>) -> Self {
        Self(Diagnostic::new(file, line, message))
    }
}
