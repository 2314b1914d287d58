//! `cde edit` and `cde finalize`: the compression-domain editor on stream files.

use crate::output::write_bytes_atomic;
use crate::{cannot, say};
use std::io::Write as _;
use anyhow::Result;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;
use sw::edit::{script, EditOptions, Session};

fn open(input: &Path) -> Result<Session> {
    let bytes = crate::read_stream(input)?;
    crate::progress::with_spinner(format!("opening {} for editing", input.display()), || {
        Session::open(&bytes, EditOptions::default())
    })
    .map_err(|e| cannot("read", input, e))
}

/// Applies a RON script whole or not at all; nothing is written on any error.
pub fn cmd_edit(input: &Path, script_path: &Path, output: &Path) -> Result<ExitCode> {
    // Editing in place (`-o` the input) is meant: the output replaces the input by a rename.
    crate::check_paths(&[(Some(input), "the input"), (Some(script_path), "the --script file")], &[(Some(output), "the output")], &[(input, output)])?;
    let text = crate::input::read_text(script_path, crate::input::MAX_SCRIPT_BYTES).map_err(|e| cannot("read", script_path, e))?;
    let ops = script::parse_script(&text).map_err(|e| cannot("parse", script_path, e))?;
    let mut s = open(input)?;
    let t = Instant::now();
    s.apply_script(&ops).map_err(|e| cannot("apply", script_path, e))?;
    let el = t.elapsed();
    write_bytes_atomic(output, s.bytes()).map_err(|e| cannot("write", output, e))?;
    say!(
        "{}: {} primitives applied in {:.1} ms ({:.1} us each); {} deleted faces, {} appended components, {} recompressions; {} bytes",
        output.display(),
        ops.len(),
        el.as_secs_f64() * 1e3,
        el.as_secs_f64() * 1e6 / ops.len().max(1) as f64,
        s.deleted_faces(),
        s.appended_components(),
        s.stats.recompressions,
        s.bytes().len()
    );
    Ok(ExitCode::SUCCESS)
}

/// Recompresses an edited stream without status bits; the map gives each old vertex id its new one.
pub fn cmd_finalize(input: &Path, output: &Path, index_map: Option<&Path>) -> Result<ExitCode> {
    crate::check_paths(
        &[(Some(input), "the input")],
        &[(Some(output), "the output"), (index_map, "the --index-map output")],
        &[(input, output)],
    )?;
    let s = open(input)?;
    let (bytes, map) = s.finalize().map_err(|e| cannot("finalize", input, e))?;
    // The stream and its map appear together, or neither does.
    crate::write_stream_and_map(output, &bytes, index_map, || crate::index_map_text(&map))?;
    say!("{}: {} bytes, {} vertices kept of {}", output.display(), bytes.len(), map.iter().filter(|&&x| x >= 0).count(), map.len());
    Ok(ExitCode::SUCCESS)
}
