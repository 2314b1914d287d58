//! `cde finalize`: the end of an editing session — the stream recompressed without status bits, and
//! optionally the map from old vertex ids to new ones.

use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

use testbench::files::{cannot, check_paths, index_map_text, write_stream_and_map};

use super::{open_session, say};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft), usually the output of `cde edit`.
    input: PathBuf,
    /// Output stream (.bft).
    #[arg(short = 'o', long = "output", value_name = "OUT.bft")]
    output: PathBuf,
    /// Also write, one line per vertex id of the input, its id in the output or -1 if dropped.
    #[arg(long, value_name = "MAP.txt")]
    index_map: Option<PathBuf>,
}

/// Recompresses an edited stream without status bits; the map gives each old vertex id its new one.
pub fn run(a: Args) -> Result<ExitCode> {
    let (input, output, index_map) = (a.input.as_path(), a.output.as_path(), a.index_map.as_deref());
    check_paths(
        &[(Some(input), "the input")],
        &[(Some(output), "the output"), (index_map, "the --index-map output")],
        &[(input, output)],
    )?;
    let s = open_session(input)?;
    let (bytes, map) = s.finalize().map_err(|e| cannot("finalize", input, e))?;
    // The stream and its map appear together, or neither does.
    write_stream_and_map(output, &bytes, index_map, || index_map_text(&map))?;
    say!(
        "{}: {} bytes, {} vertices kept of {}",
        output.display(),
        bytes.len(),
        map.iter().filter(|&&x| x >= 0).count(),
        map.len()
    );
    Ok(ExitCode::SUCCESS)
}
