//! Progress bars on stderr for the steps that can take a second or more. They are drawn only when
//! both stdout and stderr are terminals, so scripts, pipes and tests see clean output.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fs::File;
use std::io::{self, IsTerminal, Read};
use std::path::Path;
use std::time::Duration;

/// Whether progress bars are drawn at all.
pub fn enabled() -> bool {
    io::stdout().is_terminal() && io::stderr().is_terminal()
}

fn target() -> ProgressDrawTarget {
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

/// Reads a whole file with a byte-count progress bar.
pub fn read_file(path: &Path) -> io::Result<Vec<u8>> {
    let mut file = File::open(path)?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let pb = ProgressBar::with_draw_target(Some(len), target());
    pb.set_style(
        ProgressStyle::with_template("reading {msg} {wide_bar} {bytes}/{total_bytes} [{elapsed}]")
            .unwrap(),
    );
    pb.set_message(path.display().to_string());
    // Bounded by the file's length as a hint only: the file may change while it is read.
    let mut buf = Vec::with_capacity(len.min(1 << 30) as usize);
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let n = match file.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => {
                pb.finish_and_clear();
                return Err(e);
            }
        };
        buf.extend_from_slice(&chunk[..n]);
        pb.inc(n as u64);
    }
    pb.finish_and_clear();
    Ok(buf)
}
