//! Bounded input: every file the CLI reads is read incrementally and given up as soon as its bytes
//! cannot be what the command expects, so an endless or huge input (`/dev/zero`, a link to it, a
//! forged header) costs at most the input cap (`--max-input-mib`) in memory.
//!
//! - A stream's header comes first: its magic and fields are checked after the first
//!   [`sw::format::MAX_HEADER_LEN`] bytes, and the read stops at the length the header declares plus
//!   [`STREAM_SLACK`] bytes (so the decoder still names trailing data).
//! - Text inputs (edit scripts, hardware configs) have their own small caps.
//! - Mesh inputs go through `sw::io::read_mesh_from`, which sniffs the format and applies the cap.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use sw::format::MAX_HEADER_LEN;

/// Bytes read past a stream's declared length before the read gives up: enough for the decoder to
/// report the trailing data, bounded whatever follows.
pub const STREAM_SLACK: u64 = 64 << 10;

/// Default cap on any one input (after gzip decompression for meshes), in MiB.
pub const DEFAULT_MAX_INPUT_MIB: u64 = 4096;

/// Largest edit script read (a 100,000-primitive script is about 4 MB).
pub const MAX_SCRIPT_BYTES: u64 = 256 << 20;

/// Largest hardware configuration or regression case read.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

static CAP: std::sync::OnceLock<u64> = std::sync::OnceLock::new();

/// Sets the input cap for this process (`--max-input-mib`), once, before any read.
pub fn set_cap_mib(mib: u64) {
    let _ = CAP.set(mib.saturating_mul(1 << 20));
}

/// The input cap in bytes.
pub fn cap() -> u64 {
    *CAP.get().unwrap_or(&(DEFAULT_MAX_INPUT_MIB << 20))
}

/// Reads a mesh file within the input cap, incrementally: `sw::io` sniffs the format from the first
/// bytes and refuses as soon as they cannot be it. The error is the reason only.
pub fn read_mesh(path: &Path, allow_empty: bool) -> Result<sw::io::LoadedMesh, String> {
    let (file, len) = open(path).map_err(|e| e.to_string())?;
    let pb = bar(path, len);
    let name = path.to_string_lossy();
    let limits = sw::io::ReadLimits { max_bytes: cap(), allow_empty };
    // From the path: a .gltf's external buffers are read beside it, within the same cap.
    let r = sw::io::read_mesh_from_path(path, pb.wrap_read(file), &limits);
    pb.finish_and_clear();
    r.map_err(|e| mesh_reason(&name, &e))
}

/// A mesh error's reason without the file name it starts with (the caller names the file).
fn mesh_reason(name: &str, e: &sw::io::MeshIoError) -> String {
    let s = e.to_string();
    match s.strip_prefix(&format!("{name}: ")) {
        Some(r) => r.to_string(),
        None => s,
    }
}

/// How a stream that does not start with a valid header is treated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamCheck {
    /// Rejected at once with the header's error (stats, decompress, edit, render ...).
    Header,
    /// Read anyway, up to [`STREAM_SLACK`] bytes, so both decoders can reject it (sim, verify,
    /// vectors: a malformed stream is a legitimate hardware test).
    Lenient,
}

/// Reads from `r` until `buf` holds `limit` bytes or the input ends, with a progress bar.
fn read_up_to(r: &mut impl Read, buf: &mut Vec<u8>, limit: u64, pb: &ProgressBar) -> io::Result<()> {
    let mut chunk = vec![0u8; 1 << 20];
    while (buf.len() as u64) < limit {
        let want = (limit - buf.len() as u64).min(chunk.len() as u64) as usize;
        match r.read(&mut chunk[..want]) {
            Ok(0) => break,
            Ok(n) => {
                buf.extend_from_slice(&chunk[..n]);
                pb.inc(n as u64);
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

fn open(path: &Path) -> io::Result<(File, u64)> {
    let file = File::open(path)?;
    let m = file.metadata()?;
    if m.is_dir() {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "it is a directory"));
    }
    Ok((file, if m.is_file() { m.len() } else { 0 }))
}

fn bar(path: &Path, len: u64) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(Some(len), crate::progress::target());
    pb.set_style(ProgressStyle::with_template("reading {msg} {wide_bar} {bytes}/{total_bytes} [{elapsed}]").unwrap());
    pb.set_message(path.display().to_string());
    pb
}

fn mib(bytes: u64) -> u64 {
    bytes >> 20
}

/// Reads a stream file: at most the length its header declares plus [`STREAM_SLACK`], and never
/// more than `cap` bytes. The error is the reason only (the caller names the file).
pub fn read_stream(path: &Path, check: StreamCheck, cap: u64) -> Result<Vec<u8>, String> {
    let (mut file, len) = open(path).map_err(|e| e.to_string())?;
    let pb = bar(path, len);
    let mut buf = Vec::with_capacity(len.min(cap).min(1 << 30) as usize);
    let r = (|| {
        read_up_to(&mut file, &mut buf, MAX_HEADER_LEN as u64, &pb).map_err(|e| e.to_string())?;
        let limit = match sw::Header::declared_len(&buf) {
            Ok(declared) => {
                if declared > cap {
                    return Err(format!(
                        "its header declares {declared} bytes, more than the {} MiB input cap (raise it with --max-input-mib)",
                        mib(cap)
                    ));
                }
                declared + STREAM_SLACK
            }
            // A short file: the decoders say it is too short.
            Err(sw::FormatError::TooShort { .. }) => return Ok(()),
            Err(e) => match check {
                StreamCheck::Header => return Err(format!("not a cde stream: {e}")),
                StreamCheck::Lenient => STREAM_SLACK,
            },
        };
        read_up_to(&mut file, &mut buf, limit + 1, &pb).map_err(|e| e.to_string())?;
        if buf.len() as u64 > limit {
            return Err(match sw::Header::declared_len(&buf) {
                Ok(d) => format!("it goes on past the {d} bytes its header declares (read {limit} and stopped)"),
                Err(e) => format!("not a cde stream ({e}), and longer than {} KiB", STREAM_SLACK >> 10),
            });
        }
        Ok(())
    })();
    pb.finish_and_clear();
    r.map(|()| buf)
}

/// Reads a text file of at most `cap` bytes (an edit script, a configuration).
pub fn read_text(path: &Path, cap: u64) -> Result<String, String> {
    let (mut file, len) = open(path).map_err(|e| e.to_string())?;
    let pb = bar(path, len);
    let mut buf = Vec::with_capacity(len.min(cap) as usize);
    let r = read_up_to(&mut file, &mut buf, cap + 1, &pb);
    pb.finish_and_clear();
    r.map_err(|e| e.to_string())?;
    if buf.len() as u64 > cap {
        return Err(format!("larger than {} MiB: not a plausible input of this kind", mib(cap)));
    }
    if let Some(i) = buf.iter().position(|&b| b == 0) {
        return Err(format!("binary data (a NUL byte at byte {i}), expected text"));
    }
    String::from_utf8(buf).map_err(|e| format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_inputs_stop_early() {
        let zero = Path::new("/dev/zero");
        if !zero.exists() {
            return;
        }
        let e = read_stream(zero, StreamCheck::Header, 1 << 30).unwrap_err();
        assert!(e.starts_with("not a cde stream: bad magic"), "{e}");
        let e = read_stream(zero, StreamCheck::Lenient, 1 << 30).unwrap_err();
        assert!(e.contains("longer than 64 KiB"), "{e}");
        let e = read_text(zero, 1 << 20).unwrap_err();
        assert!(e.contains("larger than 1 MiB"), "{e}");
    }
}
