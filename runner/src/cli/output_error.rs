//! A file of `--out` that could not be written, for the commands that write a batch's outputs
//! (`run`, `merge`).

use std::path::PathBuf;

/// An output file or the sweep section that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// summary.json, junit.xml or shard.json.
    #[error("{}: error: cannot write: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The sweep section of sweeps.md.
    #[error("{}: error: cannot write the sweep section: {source}", out.display())]
    SweepSection {
        out: PathBuf,
        source: std::io::Error,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::exit::CliError;
    use crate::cli::merge::MergeError;

    /// `run` and `merge` print the texts their own variants printed before (`{path}: error:
    /// cannot write: …`, `{out}: error: cannot write the sweep section: …`).
    #[test]
    fn run_and_merge_print_the_same_write_errors() {
        let denied = || std::io::Error::from(std::io::ErrorKind::PermissionDenied);
        let write = || OutputError::Write {
            path: "runs/summary.json".into(),
            source: denied(),
        };
        let sweep = || OutputError::SweepSection {
            out: "runs".into(),
            source: denied(),
        };
        let expected_write = format!("runs/summary.json: error: cannot write: {}", denied());
        let expected_sweep = format!("runs: error: cannot write the sweep section: {}", denied());
        assert_eq!(CliError::from(write()).to_string(), expected_write);
        assert_eq!(MergeError::from(write()).to_string(), expected_write);
        assert_eq!(CliError::from(sweep()).to_string(), expected_sweep);
        assert_eq!(MergeError::from(sweep()).to_string(), expected_sweep);
    }
}
