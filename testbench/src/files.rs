//! The file edge shared by every command and by the library's writers: reading inputs bounded
//! ([`crate::input`]), writing outputs atomically ([`crate::output`]), and turning their failures into
//! the one-line message the CLI prints (`cannot read FILE: reason`).

use anyhow::{anyhow, Result};
use std::fmt::Display;
use std::io::Write as _;
use std::path::Path;

use sw::io::LoadedMesh;

use crate::input;
use crate::output::{self, Staged};

/// The one-line error of a failed file operation: `cannot VERB PATH: REASON`.
pub fn cannot(verb: &str, path: &Path, reason: impl Display) -> anyhow::Error {
    anyhow!("cannot {verb} {}: {reason}", path.display())
}

/// Refuses, before any work, outputs that are inputs or each other or special files (see
/// [`output::check_paths`]); `None` entries are left out. `in_place` lists the (input, output) pairs
/// that may be the same file (an update by rename).
pub fn check_paths(
    inputs: &[(Option<&Path>, &str)],
    outputs: &[(Option<&Path>, &str)],
    in_place: &[(&Path, &Path)],
) -> Result<()> {
    output::check_paths(&present(inputs), &present(outputs), in_place).map_err(|(p, why)| cannot("write", &p, why))
}

fn present<'a>(v: &[(Option<&'a Path>, &'a str)]) -> Vec<(&'a Path, &'a str)> {
    v.iter().filter_map(|&(p, r)| Some((p?, r))).collect()
}

/// Reads a mesh file (PLY, OBJ, OFF, glTF or GLB, optionally gzip), bounded by the input cap.
pub fn load_mesh(path: &Path, allow_empty: bool) -> Result<LoadedMesh> {
    input::read_mesh(path, allow_empty).map_err(|e| cannot("read", path, e))
}

/// Reads a stream file (bounded; refused at once when its header is not a stream's).
pub fn read_stream(path: &Path) -> Result<Vec<u8>> {
    input::read_stream(path, input::StreamCheck::Header, input::cap()).map_err(|e| cannot("read", path, e))
}

/// Reads a stream file for a hardware run: a malformed header is read too (bounded), for both
/// decoders to reject.
pub fn read_stream_lenient(path: &Path) -> Result<Vec<u8>> {
    input::read_stream(path, input::StreamCheck::Lenient, input::cap()).map_err(|e| cannot("read", path, e))
}

/// Reads a small text input (an edit script, a configuration, a regression case) of at most `max` bytes.
pub fn read_text(path: &Path, max: u64) -> Result<String> {
    input::read_text(path, max).map_err(|e| cannot("read", path, e))
}

/// The hardware parameters of `config` (RON), or the built-in defaults (traces/configs/default.ron).
pub fn load_config(config: Option<&Path>) -> Result<rtl_model::Config> {
    Ok(match config {
        Some(p) => {
            let text = read_text(p, input::MAX_CONFIG_BYTES)?;
            rtl_model::Config::from_ron(&text).map_err(|e| cannot("read", p, e))?
        }
        None => rtl_model::Config::default(),
    })
}

/// Writes `bytes` to `path` atomically.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    output::write_bytes_atomic(path, bytes).map_err(|e| cannot("write", path, e))
}

/// Writes a stream and, when asked, its index map: both appear, or after an error neither is new
/// (see [`output::commit_together`]).
pub fn write_stream_and_map(
    output: &Path,
    bytes: &[u8],
    index_map: Option<&Path>,
    map_text: impl FnOnce() -> Vec<u8>,
) -> Result<()> {
    let stream = Staged::create(output, |w| w.write_all(bytes)).map_err(|e| cannot("write", output, e))?;
    let mut staged = vec![stream];
    if let Some(p) = index_map {
        let text = map_text();
        staged.push(Staged::create(p, |w| w.write_all(&text)).map_err(|e| cannot("write", p, e))?);
    }
    output::commit_together(staged).map_err(|e| cannot("write", index_map.unwrap_or(output), e))
}

/// The index map as text: one line per input vertex, its new index or -1.
pub fn index_map_text(map: &[i64]) -> Vec<u8> {
    let mut s = String::with_capacity(map.len() * 8);
    for &i in map {
        use std::fmt::Write as _;
        let _ = writeln!(s, "{i}");
    }
    s.into_bytes()
}
