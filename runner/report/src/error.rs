//! What can go wrong reading the report's inputs (the baseline, the paper claims) and writing
//! its files; every message names the file and what to do.

use std::path::PathBuf;

/// A report file could not be written, or several could not.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: cannot create: {source}", path.display())]
    CreateDir {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Every file that could not be written, one message a line.
    #[error("{}", lines(.0))]
    Several(Vec<ReportError>),
}

fn lines(errors: &[ReportError]) -> String {
    errors
        .iter()
        .map(ReportError::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

impl ReportError {
    pub(crate) fn write(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        |source| ReportError::Write {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn create_dir(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        |source| ReportError::CreateDir {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// The report's inputs could not be read before the batch: exit 2.
#[derive(Debug, thiserror::Error)]
pub enum InputsError {
    #[error(transparent)]
    Baseline(#[from] stewart_exec::baseline::BaselineError),
    #[error(transparent)]
    Claims(#[from] stewart_exec::paper_claims::ClaimsError),
}

/// Why a batch has no paper section: no claims file was given and the default one is missing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "No paper claims: {} not found (run from the repository root or pass --paper-claims).",
    stewart_exec::paper_claims::DEFAULT_CLAIMS_FILE
)]
pub struct NoClaims;
