//! `cde demo`: the product end to end on one mesh ([`testbench::demo`]), the summary printed as it goes.

use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use sw::Mesh;
use testbench::demo;
use testbench::files::{check_paths, load_mesh};
use testbench::progress::with_spinner;
use testbench::vcd_out::WaveFormat;

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Use this mesh instead of the built-in one.
    #[arg(long, value_name = "PATH")]
    mesh: Option<PathBuf>,
    /// Where the outputs go.
    #[arg(long, value_name = "DIR", default_value = "cde-demo")]
    out: PathBuf,
    /// Write the waveform as FST (edited.fst, GTKWave's compressed format) instead of VCD.
    #[arg(long)]
    fst: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (mesh_path, out) = (a.mesh.as_deref(), a.out.as_path());
    let opts = demo::DemoOptions { wave: if a.fst { WaveFormat::Fst } else { WaveFormat::Vcd } };
    let outs = demo::output_paths_with(out, &opts);
    let outs: Vec<(Option<&Path>, &str)> = outs.iter().map(|p| (Some(p.as_path()), "a demo output")).collect();
    check_paths(&[(mesh_path, "the --mesh input")], &outs, &[])?;
    let (name, mesh): (String, Mesh) = match mesh_path {
        Some(p) => (p.display().to_string(), load_mesh(p, false)?.mesh),
        None => with_spinner("generating the demo mesh", demo::demo_mesh),
    };
    let r = demo::run_with(&name, &mesh, out, &opts, &mut |line| say!("{line}"))?;
    say!("open the waveform with:  gtkwave {}", r.gtkw.display());
    if r.pass {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("cde: demo: a check failed for {name} (see {})", r.summary.display());
        Ok(ExitCode::FAILURE)
    }
}
