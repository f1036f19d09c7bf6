//! Command-line parsing, validation and the commands. The library knows nothing of it.

use std::process::ExitCode;

/// Parses the command line, runs it, and maps errors to a message and exit code.
pub fn main() -> ExitCode {
    eprintln!("place-cloud: not built yet");
    ExitCode::FAILURE
}
