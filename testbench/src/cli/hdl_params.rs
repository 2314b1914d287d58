//! `cde hdl-params`: the Verilog parameter header (`cde_cfg.vh`) of a hardware configuration, for the
//! reference RTL (rtl_model/hdl), its synthesis script and co-simulation.

use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

use testbench::files::{check_paths, load_config, write_file};

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Hardware parameters (RON, traces/configs/*.ron).
    config: PathBuf,
    /// Write the header here (atomically); stdout otherwise.
    #[arg(short = 'o', long, value_name = "OUT.vh")]
    output: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    check_paths(&[(Some(a.config.as_path()), "configuration")], &[(a.output.as_deref(), "header")], &[])?;
    let cfg = load_config(Some(&a.config))?;
    let text = testbench::hdl_params::header(&cfg, &a.config.display().to_string());
    match &a.output {
        Some(o) => write_file(o, text.as_bytes())?,
        None => say!("{}", text.trim_end()),
    }
    Ok(ExitCode::SUCCESS)
}
