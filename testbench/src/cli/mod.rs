//! The `cde` subcommands, one file each: each parses its arguments (clap), calls the library and
//! prints. Shared here: printing helpers and the two ways of opening a stream (decoded, or for editing). The file helpers (bounded reads, atomic writes, one-line
//! errors) are the library's [`testbench::files`].

pub mod bench_editor;
pub mod compress;
pub mod cosim;
pub mod decompress;
pub mod demo;
pub mod edit;
pub mod finalize;
pub mod hdl_params;
pub mod regress;
pub mod render;
pub mod report;
pub mod sim;
pub mod soak;
pub mod stats;
pub mod vectors;
pub mod verify;

use anyhow::Result;
use std::path::Path;
use std::time::{Duration, Instant};

use sw::edit::{EditOptions, Session};
use testbench::files::{cannot, read_stream};
use testbench::progress::with_spinner;

/// Prints to stdout; a closed pipe (`cde stats x | head`) is not an error worth a panic.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}
pub(crate) use say;

/// `1 component`, `2 components`.
pub fn plural(n: u64, what: &str) -> String {
    if n == 1 {
        format!("{n} {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// A duration in milliseconds, one decimal.
pub fn ms(d: Duration) -> String {
    format!("{:.1} ms", d.as_secs_f64() * 1e3)
}

/// Reads and fully decodes a stream (mesh and counts, no per-face list: [`sw::decode_mesh`]): its bytes,
/// the decode and the decode's time.
pub fn load_stream(path: &Path) -> Result<(Vec<u8>, sw::Decoded, Duration)> {
    let bytes = read_stream(path)?;
    let t = Instant::now();
    let dec = with_spinner(format!("decoding {}", path.display()), || sw::decode_mesh(&bytes))
        .map_err(|e| cannot("read", path, e))?;
    Ok((bytes, dec, t.elapsed()))
}

/// Opens a stream file for editing.
pub fn open_session(input: &Path) -> Result<Session> {
    let bytes = read_stream(input)?;
    with_spinner(format!("opening {} for editing", input.display()), || Session::open(&bytes, EditOptions::default()))
        .map_err(|e| cannot("read", input, e))
}
