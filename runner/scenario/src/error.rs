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

/// Why the output directory `out` could not be created from `error`, with what to do: a path
/// that names a file (or runs through one) says so instead of "File exists (os error 17)".
pub fn out_dir_problem(out: &std::path::Path, error: &std::io::Error) -> String {
    if out.is_file() {
        return "`--out` names a file, not a directory\n  help: give a directory (it is created \
                if it does not exist), e.g. --out runs/sim"
            .to_string();
    }
    let through_file = out
        .ancestors()
        .skip(1)
        .find(|p| !p.as_os_str().is_empty() && p.is_file());
    match through_file {
        Some(file) => format!(
            "cannot create the output directory: {} is a file, not a directory\n  help: choose \
             an `--out` path whose parents are directories",
            file.display()
        ),
        None => format!(
            "cannot create the output directory: {error}\n  help: check the permissions of its \
             parent directory, or choose another `--out`"
        ),
    }
}
