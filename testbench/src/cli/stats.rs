//! `cde stats`: a stream decoded and its statistics printed (table or JSON).

use anyhow::Result;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use sw::Header;
use testbench::files::cannot;
use testbench::stats::StreamReport;

use super::{load_stream, say};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft).
    input: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let input = a.input.as_path();
    let (bytes, dec, _) = load_stream(input)?;
    let header = Header::parse(&bytes).map_err(|e| cannot("read", input, e))?;
    let r = StreamReport::new(bytes.len() as u64, &header, &dec.stats);
    if a.json {
        say!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        let _ = std::io::stdout().lock().write_all(r.table(&input.display().to_string()).as_bytes());
    }
    Ok(ExitCode::SUCCESS)
}
