//! The scenario arguments of `stewart-run` and `validate`: files and glob patterns, expanded
//! into the files they name.

/// A scenario argument that names no file.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioArgsError {
    #[error("{arg}: invalid glob pattern: {source}")]
    Pattern {
        arg: String,
        source: glob::PatternError,
    },
    #[error("{arg}: {source}")]
    Entry {
        arg: String,
        source: glob::GlobError,
    },
    #[error("{arg}: no such file, and no file matches it as a pattern (give a scenario .yaml file or a glob such as 'scenarios/*.yaml')")]
    NoMatch { arg: String },
}

/// Expands files and glob patterns into a sorted, de-duplicated list of files. A pattern that
/// matches nothing, or a file that does not exist, is an error.
pub fn expand_scenario_args(args: &[String]) -> Result<Vec<std::path::PathBuf>, ScenarioArgsError> {
    let mut files = Vec::new();
    for arg in args {
        let path = std::path::Path::new(arg);
        if path.exists() {
            files.push(path.to_path_buf());
            continue;
        }
        let matches = glob::glob(arg).map_err(|source| ScenarioArgsError::Pattern {
            arg: arg.clone(),
            source,
        })?;
        let before = files.len();
        for entry in matches {
            let entry = entry.map_err(|source| ScenarioArgsError::Entry {
                arg: arg.clone(),
                source,
            })?;
            if entry.is_file() {
                files.push(entry);
            }
        }
        if files.len() == before {
            return Err(ScenarioArgsError::NoMatch { arg: arg.clone() });
        }
    }
    files.sort();
    files.dedup();
    Ok(files)
}
