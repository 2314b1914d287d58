//! `cde report`: measures everything docs/results.md shows and regenerates it, with its plots, from
//! this run ([`testbench::report`]).

use anyhow::{anyhow, Result};
use std::path::PathBuf;
use std::process::ExitCode;

use testbench::files::{cannot, check_paths};
use testbench::report::{self, ReportOptions};

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The mesh set (../shared/meshes or $CDE_MESHES by default).
    #[arg(long, value_name = "DIR")]
    meshes: Option<PathBuf>,
    /// Output file; plots go to its directory's img/.
    #[arg(short = 'o', long = "output", value_name = "results.md", default_value = "docs/results.md")]
    output: PathBuf,
    /// Table 3 applies each primitive to every N-th face, vertex and edge (jumps).
    #[arg(long, value_name = "N", default_value_t = 1)]
    stride: usize,
    /// The same for the paper's locate method.
    #[arg(long, value_name = "N", default_value_t = 7)]
    paper_stride: usize,
    /// Regions per batch size for Figure 6.
    #[arg(long, value_name = "R", default_value_t = 300)]
    regions: usize,
    /// Subdivision levels of dragon_vrip for Figure 7 (3: up to 64x, ~56 M triangles; 0: skip).
    #[arg(long, value_name = "L", default_value_t = 3)]
    levels: u32,
    /// Memory cap of each editor process in Figure 7 (GiB).
    #[arg(long, value_name = "GiB", default_value_t = 3)]
    cap_gib: u64,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let meshes = match &a.meshes {
        Some(d) => d.clone(),
        None => sw::corpus::meshes_dir()
            .map_err(|e| anyhow!("no mesh directory ({e}): pass --meshes DIR or set CDE_MESHES"))?,
    };
    let canonical = meshes.canonicalize().map_err(|e| cannot("read", &meshes, e))?;
    let o = ReportOptions {
        // As given (relative to where the report ran), not this machine's absolute path; the default
        // as the README names it.
        meshes_shown: match (&a.meshes, std::env::var_os("CDE_MESHES")) {
            (Some(d), _) => d.display().to_string(),
            (None, Some(d)) => PathBuf::from(d).display().to_string(),
            (None, None) => "../shared/meshes".to_string(),
        },
        meshes: canonical,
        out: a.output,
        stride: a.stride,
        paper_stride: a.paper_stride,
        regions: a.regions,
        levels: a.levels,
        cap_gib: a.cap_gib,
        cde: std::env::current_exe().unwrap_or_else(|_| PathBuf::from("cde")),
    };
    // The report appends the hand-recorded results beside it: never write over them.
    check_paths(&[(Some(&o.recorded()), "the hand-recorded results")], &[(Some(&o.out), "the output")], &[])?;
    let r = report::measure(&o)?;
    report::write(&o, &r)?;
    say!("wrote {} and its plots under {}", o.out.display(), o.docs().join("img").display());
    Ok(ExitCode::SUCCESS)
}
