//! `cde bench-editor` (hidden; `cde report` runs it): one editor in its own process
//! ([`testbench::bench_editor`]), one JSON object on stdout.

use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

use testbench::bench_editor::{bench, prepare};

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// cde (INPUT is a stream), adjacency or halfedge (INPUT is a mesh).
    #[arg(long, default_value = "cde")]
    editor: String,
    #[arg(long)]
    input: PathBuf,
    /// Midpoint subdivision levels applied to a mesh INPUT.
    #[arg(long, default_value_t = 0)]
    subdivide: u32,
    #[arg(long, default_value_t = 2000)]
    ops: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Instead: write INPUT subdivided and compressed to this stream.
    #[arg(long, value_name = "OUT.bft")]
    prepare: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    match &a.prepare {
        Some(out) => {
            let p = prepare(&a.input, a.subdivide, out)?;
            say!("{{\"triangles\": {}, \"vertices\": {}, \"bytes\": {}}}", p.triangles, p.vertices, p.bytes);
        }
        None => say!("{}", bench(&a.editor, &a.input, a.subdivide, a.ops, a.seed)?),
    }
    Ok(ExitCode::SUCCESS)
}
