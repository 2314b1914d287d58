//! `cde edit`: a RON edit script applied to a stream in the compressed domain, whole or not at all.

use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use sw::edit::script;
use testbench::files::{cannot, check_paths, read_text, write_file};
use testbench::input::MAX_SCRIPT_BYTES;

use super::{open_session, say};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft).
    input: PathBuf,
    /// Edit script (RON list of primitives).
    #[arg(long, value_name = "EDITS.ron")]
    script: PathBuf,
    /// Output stream (.bft).
    #[arg(short = 'o', long = "output", value_name = "OUT.bft")]
    output: PathBuf,
}

/// Applies a RON script whole or not at all; nothing is written on any error.
pub fn run(a: Args) -> Result<ExitCode> {
    let (input, script_path, output) = (a.input.as_path(), a.script.as_path(), a.output.as_path());
    // Editing in place (`-o` the input) is meant: the output replaces the input by a rename.
    check_paths(
        &[(Some(input), "the input"), (Some(script_path), "the --script file")],
        &[(Some(output), "the output")],
        &[(input, output)],
    )?;
    let text = read_text(script_path, MAX_SCRIPT_BYTES)?;
    let ops = script::parse_script(&text).map_err(|e| cannot("parse", script_path, e))?;
    let mut s = open_session(input)?;
    let t = Instant::now();
    s.apply_script(&ops).map_err(|e| cannot("apply", script_path, e))?;
    let el = t.elapsed();
    write_file(output, s.bytes())?;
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
