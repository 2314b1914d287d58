//! Progress bars on stderr for the steps that can take a second or more. They are drawn only when
//! both stdout and stderr are terminals, so scripts, pipes and tests see clean output.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{self, IsTerminal};
use std::time::Duration;

/// Whether progress bars are drawn at all.
pub fn enabled() -> bool {
    io::stdout().is_terminal() && io::stderr().is_terminal()
}

pub fn target() -> ProgressDrawTarget {
    if enabled() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    }
}

/// A spinner with elapsed time for a step whose progress the library does not report.
pub fn spinner(msg: impl Into<String>) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(None, target());
    pb.set_style(ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").unwrap());
    pb.set_message(msg.into());
    pb.enable_steady_tick(Duration::from_millis(100));
    pb
}

/// A bar of `len` steps labelled `msg` (finish it with `finish_and_clear`).
pub fn bar(len: u64, msg: impl Into<String>) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(Some(len), target());
    pb.set_style(ProgressStyle::with_template("{msg} {wide_bar} {pos}/{len} [{elapsed}]").unwrap());
    pb.set_message(msg.into());
    pb
}

/// Runs `f` under a spinner labelled `msg`, clearing the spinner afterwards.
pub fn with_spinner<T>(msg: impl Into<String>, f: impl FnOnce() -> T) -> T {
    let pb = spinner(msg);
    let r = f();
    pb.finish_and_clear();
    r
}

/// Progress of a long simulation on stderr: nothing for the first two seconds, then a spinner with
/// the cycles and commands so far (drawn only when stderr is a terminal).
pub struct SimProgress {
    msg: String,
    start: std::time::Instant,
    pb: Option<ProgressBar>,
}

impl SimProgress {
    pub fn new(msg: String) -> Self {
        SimProgress { msg, start: std::time::Instant::now(), pb: None }
    }

    /// Called between slices of the run.
    pub fn tick(&mut self, cycles: u64, commands: u64) {
        if self.pb.is_none() && self.start.elapsed() >= Duration::from_secs(2) && io::stderr().is_terminal() {
            let pb = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            pb.set_style(ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").unwrap());
            pb.enable_steady_tick(Duration::from_millis(200));
            self.pb = Some(pb);
        }
        if let Some(pb) = &self.pb {
            pb.set_message(format!("{}: {cycles} cycles, {commands} commands", self.msg));
        }
    }

    pub fn finish(self) {
        if let Some(pb) = self.pb {
            pb.finish_and_clear();
        }
    }
}
