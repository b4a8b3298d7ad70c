//! User-facing errors for bad input: always a file, a line when one is known, and what to do.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem with a file the user gave us (scenario, parameter file, CSV).
/// Rendered as `file:line:column: error: message` followed by a `help:` line.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    pub file: PathBuf,
    /// 1-based line and column, when the problem has a position.
    pub position: Option<(u64, u64)>,
    pub message: String,
    /// What the user can do about it.
    pub help: Option<String>,
}

impl InputError {
    pub fn new(file: &Path, message: impl Into<String>) -> Self {
        InputError {
            file: file.to_path_buf(),
            position: None,
            message: message.into(),
            help: None,
        }
    }

    pub fn at(mut self, line: u64, column: u64) -> Self {
        if line > 0 {
            self.position = Some((line, column.max(1)));
        }
        self
    }

    pub fn at_location(self, location: &serde_saphyr::Location) -> Self {
        self.at(location.line(), location.column())
    }

    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.position {
            write!(f, ":{line}:{column}")?;
        }
        write!(f, ": error: {}", self.message)?;
        if let Some(help) = &self.help {
            write!(f, "\n  help: {help}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}

/// The message a panic carried (`panic!` with a literal or a formatted string), for reports
/// that turn a panic into a run's error or note.
pub fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".to_string())
}
