//! The library's [`place_cloud::Progress`] drawn on stderr with indicatif: a stage
//! [`Spinner`] and a step [`Bar`], shown only when stderr is a terminal (never in
//! pipes, CI or tests).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

/// A stage spinner; silent when stderr is not a terminal.
pub struct Spinner {
    bar: Option<ProgressBar>,
}

impl Spinner {
    /// Starts a spinner if stderr is a terminal.
    pub fn start() -> Self {
        if !std::io::stderr().is_terminal() {
            return Spinner { bar: None };
        }
        let bar = ProgressBar::new_spinner();
        bar.set_draw_target(ProgressDrawTarget::stderr());
        bar.enable_steady_tick(Duration::from_millis(100));
        Spinner { bar: Some(bar) }
    }
}

impl place_cloud::Progress for Spinner {
    /// Shows what is being done now.
    fn stage(&self, what: &str) {
        if let Some(b) = &self.bar {
            b.set_message(what.to_string());
        }
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// A bar of steps (`template` is indicatif's, e.g. `{msg} [{bar:30}] {pos}/{len}`);
/// hidden when stderr is not a terminal. A stage sets its message.
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar of `len` steps (0: set later by the job) with `message`.
    pub fn new(len: u64, template: &str, message: &str) -> Bar {
        if !std::io::stderr().is_terminal() {
            return Bar(ProgressBar::hidden());
        }
        let b = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(template) {
            b.set_style(style.progress_chars("=> "));
        }
        b.set_message(message.to_string());
        Bar(b)
    }

    /// Prints `line` on stderr without tearing the bar.
    pub fn println(&self, line: &str) {
        self.0.suspend(|| eprintln!("{line}"));
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl place_cloud::Progress for Bar {
    fn stage(&self, what: &str) {
        self.0.set_message(what.to_string());
    }
    fn set_total(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
}
