//! The library's error type. Every variant names the file or setting at fault and
//! what was expected, so the CLI can print it as is.

use std::path::PathBuf;

/// Result alias for the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What went wrong, and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The OS refused to read or write a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A file's bytes do not follow its format (header, body, type).
    #[error("{}: {problem}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line or element where known.
        problem: String,
    },
    /// The file parses but its content is unusable (no valid points, millimetres, ...).
    #[error("{}: {problem}", path.display())]
    Content {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to do about it.
        problem: String,
    },
    /// A setting or argument breaks a precondition.
    #[error("invalid {name}: {problem}")]
    Invalid {
        /// The setting.
        name: &'static str,
        /// The broken precondition.
        problem: String,
    },
    /// An object name that is not a category nor an alias.
    #[error("unknown object category '{name}'{}", suggestion.as_ref().map(|s| format!("; did you mean '{s}'?")).unwrap_or_default())]
    UnknownCategory {
        /// The name given.
        name: String,
        /// The nearest known name, if any is close.
        suggestion: Option<String>,
    },
    /// A stage could not produce its result on this scan.
    #[error("{stage}: {problem}")]
    Stage {
        /// The pipeline stage.
        stage: &'static str,
        /// What is missing in the scan.
        problem: String,
    },
}

impl Error {
    /// A stage's failure on a scan, as a content error naming `path`; other errors
    /// are returned as they are (they name their file or setting already).
    pub fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            Error::Stage { stage, problem } => Error::Content {
                path: path.to_path_buf(),
                problem: format!("{stage}: {problem}"),
            },
            e => e,
        }
    }

    /// A format error for `path`.
    pub fn format(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        Error::Format {
            path: path.into(),
            problem: problem.into(),
        }
    }

    /// A content error for `path`.
    pub fn content(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        Error::Content {
            path: path.into(),
            problem: problem.into(),
        }
    }

    /// An I/O error for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// An invalid-setting error.
    pub fn invalid(name: &'static str, problem: impl Into<String>) -> Self {
        Error::Invalid {
            name,
            problem: problem.into(),
        }
    }
}
