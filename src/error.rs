//! The library's error type. Every variant names the file or setting at fault and
//! what was expected, so the CLI can print it as is. Text that came from a file (a
//! token, a header line, a name, the path itself) is escaped when shown
//! ([`escape_text`]), so a hostile file cannot put control bytes on a terminal.

use std::path::PathBuf;

/// Longest message part shown, characters (a file's text beyond it is cut, `...`).
pub const MAX_SHOWN: usize = 2000;

/// A path as shown in messages: escaped, at most 500 characters.
fn shown_path(path: &std::path::Path) -> String {
    escape_text(&path.display().to_string(), 500)
}

/// Result alias for the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What went wrong, and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The OS refused to read or write a file.
    #[error("{}: {}", shown_path(path), escape_text(&source.to_string(), MAX_SHOWN))]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A file's bytes do not follow its format (header, body, type).
    #[error("{}: {}", shown_path(path), escape_text(problem, MAX_SHOWN))]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line or element where known.
        problem: String,
    },
    /// The file parses but its content is unusable (no valid points, millimetres, ...).
    #[error("{}: {}", shown_path(path), escape_text(problem, MAX_SHOWN))]
    Content {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to do about it.
        problem: String,
    },
    /// A setting or argument breaks a precondition.
    #[error("invalid {name}: {}", escape_text(problem, MAX_SHOWN))]
    Invalid {
        /// The setting.
        name: &'static str,
        /// The broken precondition.
        problem: String,
    },
    /// An object name that is not a category nor an alias.
    #[error("unknown object category '{}'{}", escape_text(name, 80), suggestion.as_ref().map(|s| format!("; did you mean '{s}'?")).unwrap_or_default())]
    UnknownCategory {
        /// The name given.
        name: String,
        /// The nearest known name, if any is close.
        suggestion: Option<String>,
    },
    /// A stage could not produce its result on this scan.
    #[error("{stage}: {}", escape_text(problem, MAX_SHOWN))]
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

/// Text taken from a file, made safe to print in a message: control bytes (and
/// DEL, and C1 controls) become `\n`, `\t`, `\r`, `\0` or `\xNN` / `\u{NNNN}`, so a
/// hostile file cannot move the cursor or recolour the terminal; at most `max_chars`
/// characters are kept (then `...`).
pub fn escape_text(text: &str, max_chars: usize) -> String {
    let mut out = String::with_capacity(text.len().min(max_chars) + 3);
    for (k, c) in text.chars().enumerate() {
        if k == max_chars {
            out.push_str("...");
            break;
        }
        match c {
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            '\0' => out.push_str("\\0"),
            c if (c as u32) < 0x80 && c.is_control() => {
                out.push_str(&format!("\\x{:02x}", c as u32))
            }
            c if c.is_control() => out.push_str(&format!("\\u{{{:04x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

/// [`escape_text`] on bytes that may not be UTF-8 (invalid bytes become U+FFFD).
pub fn escape_bytes(bytes: &[u8], max_chars: usize) -> String {
    escape_text(&String::from_utf8_lossy(bytes), max_chars)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_bytes_are_escaped() {
        assert_eq!(
            escape_text("a\x1b[31mb\n\x7f\u{85}", 80),
            "a\\x1b[31mb\\n\\x7f\\u{0085}"
        );
        assert_eq!(escape_bytes(b"ok\xff\x00", 80), "ok\u{fffd}\\0");
        assert_eq!(escape_text("abcdef", 3), "abc...");
        assert_eq!(escape_text("métres", 80), "métres");
    }
}
