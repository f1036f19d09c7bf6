//! Command-line parsing, validation and the commands. The library knows nothing of it.
//!
//! `main` = `run(parse())`: raw flags are parsed by clap, validated into high-level
//! arguments ([`args`]), and run; errors print as `place-cloud: error: <chain>` with
//! exit status 2 for usage and input errors and 1 for internal failures. A closed
//! stdout or stderr (`place-cloud ... --json | head -1`) ends the program quietly
//! with status 0, as ripgrep does.

mod args;
mod arrange;
mod arrange_text;
mod batch;
mod calibrate;
mod eval;
mod inspect;
mod inspect_text;
mod progress;
mod rate;
mod synth;
mod train;

use std::process::ExitCode;

/// A usage error found while validating the command line (exit status 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

/// A library error about a setting, as a usage error naming the flag that set it
/// ([`place_cloud::job::setting_flags`]); any other error as it is.
pub fn flag_error(e: place_cloud::Error) -> anyhow::Error {
    match place_cloud::job::setting_flags::flag_message(&e) {
        Some(m) => Usage(m).into(),
        None => e.into(),
    }
}

/// A failure that is not the user's input: writing results, a broken invariant
/// (exit status 1).
#[derive(Debug, thiserror::Error)]
#[error("{what}")]
pub struct Internal {
    /// What was being done.
    pub what: String,
    /// Why it failed.
    #[source]
    pub source: place_cloud::Error,
}

/// Exit status for usage and input errors.
const EXIT_USAGE: u8 = 2;
/// Exit status for internal failures.
const EXIT_INTERNAL: u8 = 1;

/// Parses the command line, runs it, and maps errors to a message and exit code.
pub fn main() -> ExitCode {
    quiet_broken_pipes();
    let ran = std::panic::catch_unwind(|| match parse().and_then(run) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("place-cloud: error: {}", message(&err));
            ExitCode::from(exit_status(&err))
        }
    });
    match ran {
        Ok(code) => code,
        // The reader went away: what it wanted was written, so this is no failure.
        Err(payload) if is_broken_pipe(&*payload) => ExitCode::SUCCESS,
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

/// Whether a panic is `print!`'s on a closed stdout or stderr (EPIPE, os error 32).
fn is_broken_pipe(payload: &(dyn std::any::Any + Send)) -> bool {
    let text = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    text.starts_with("failed printing to std") && text.contains("os error 32")
}

/// Makes the panic hook silent for [`is_broken_pipe`] panics (the others still print).
fn quiet_broken_pipes() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !is_broken_pipe(info.payload()) {
            previous(info);
        }
    }));
}

/// The error chain joined by `: `, skipping a cause whose text the message already
/// holds (library errors print their source inline).
pub(crate) fn message(err: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// The first marker in the error chain decides: [`Internal`] -> 1; [`Usage`] or a
/// library error (bad file, bad setting, unknown category, unusable scan) -> 2.
fn exit_status(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if cause.is::<Internal>() {
            return EXIT_INTERNAL;
        }
        if cause.is::<Usage>() || cause.is::<place_cloud::Error>() {
            return EXIT_USAGE;
        }
    }
    EXIT_INTERNAL
}

/// A parsed and validated command, or `Ok(None)`-like exit for --help/--version.
enum Parsed {
    /// Run this.
    Run(args::Command),
    /// Already handled (help or version printed).
    Done(ExitCode),
}

fn parse() -> anyhow::Result<Parsed> {
    use clap::Parser;
    match args::RawCli::try_parse() {
        Ok(raw) => Ok(Parsed::Run(args::validate(raw)?)),
        Err(e) => {
            use clap::error::ErrorKind;
            match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    print!("{e}");
                    Ok(Parsed::Done(ExitCode::SUCCESS))
                }
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    eprint!("{e}");
                    Ok(Parsed::Done(ExitCode::from(EXIT_USAGE)))
                }
                _ => {
                    // clap's message starts with "error: "; keep its usage lines.
                    let text = e.render().to_string();
                    eprint!("place-cloud: {text}");
                    Ok(Parsed::Done(ExitCode::from(EXIT_USAGE)))
                }
            }
        }
    }
}

fn run(parsed: Parsed) -> anyhow::Result<ExitCode> {
    match parsed {
        Parsed::Done(code) => Ok(code),
        Parsed::Run(args::Command::Arrange(a)) => arrange::run(&a),
        Parsed::Run(args::Command::Inspect(a)) => inspect::run(&a),
        Parsed::Run(args::Command::Synth(a)) => synth::run(&a),
        Parsed::Run(args::Command::Eval(a)) => eval::run(&a),
        Parsed::Run(args::Command::Train(a)) => train::run(&a),
        Parsed::Run(args::Command::Batch(a)) => batch::run(&a),
        Parsed::Run(args::Command::Rate(a)) => rate::run(&a),
        Parsed::Run(args::Command::Calibrate(a)) => calibrate::run(&a),
        Parsed::Run(args::Command::MakeClouds { dir, seed }) => {
            let settings = place_cloud::synth::CloudSettings {
                seed,
                ..Default::default()
            };
            let written = place_cloud::synth::make_clouds(&dir, &settings)?;
            for p in written {
                let size = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
                println!("{} ({:.1} kB)", p.display(), size as f64 / 1e3);
            }
            Ok(ExitCode::SUCCESS)
        }
        Parsed::Run(args::Command::Schemas(dir)) => {
            for p in place_cloud::file_schemas::write_schemas(&dir)? {
                println!("{}", p.display());
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
