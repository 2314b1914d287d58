//! `cde vectors`: test vectors for an external HDL testbench (docs/vectors.md).

use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use testbench::files::{cannot, check_paths, load_config, read_stream_lenient, write_file};

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft).
    input: PathBuf,
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    output: PathBuf,
    /// Hardware parameters (RON) for the expected cycle count; the built-in defaults otherwise.
    #[arg(long, value_name = "HW.ron")]
    config: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (input, out, config) = (a.input.as_path(), a.output.as_path(), a.config.as_deref());
    let cfg = load_config(config)?;
    let bytes = read_stream_lenient(input)?;
    let v = testbench::vectors::vectors(&bytes, &cfg).map_err(|e| cannot("make vectors of", input, e))?;
    let paths: Vec<PathBuf> = v.files.iter().map(|(name, _)| out.join(name)).collect();
    let outs: Vec<(Option<&Path>, &str)> = paths.iter().map(|p| (Some(p.as_path()), "a vectors output")).collect();
    check_paths(&[(Some(input), "the input"), (config, "the --config file")], &outs, &[])?;
    std::fs::create_dir_all(out).map_err(|e| cannot("create", out, e))?;
    for (name, text) in &v.files {
        write_file(&out.join(name), text.as_bytes())?;
    }
    let s = v.summary;
    say!(
        "{}: {} bytes, {} triangles, {} suppressed, {} vertices, {} cycles, checksum {:08x} -> {}",
        input.display(),
        s.bytes,
        s.triangles,
        s.suppressed,
        s.vertices,
        s.cycles,
        s.checksum,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}
