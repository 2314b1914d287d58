//! `cde stats`: a stream decoded and its statistics printed (table or JSON).

use anyhow::Result;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use sw::Header;
use testbench::files::cannot;
use testbench::progress::with_spinner;
use testbench::stats::StreamReport;
use testbench::timing::DecodeTiming;

use super::{load_stream, say};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft).
    input: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Also time the connectivity decode in process (best of --runs) against meshoptimizer's index
    /// codec on the same triangles in the same run (JSON keys decode_mtri_per_s,
    /// peer_meshopt_decode_mtri_per_s).
    #[arg(long)]
    timing: bool,
    /// Timed runs of each codec with --timing (the best counts).
    #[arg(long, default_value_t = 5, value_name = "N", requires = "timing", value_parser = clap::value_parser!(u32).range(1..=1000))]
    runs: u32,
}

/// The JSON object: the stream's statistics, and the timing when asked for (same object, more keys).
#[derive(serde::Serialize)]
struct Out<'a> {
    #[serde(flatten)]
    report: &'a StreamReport,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    timing: Option<DecodeTiming>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let input = a.input.as_path();
    let (bytes, dec, _) = load_stream(input)?;
    let header = Header::parse(&bytes).map_err(|e| cannot("read", input, e))?;
    let r = StreamReport::new(bytes.len() as u64, &header, &dec.stats);
    let timing = if a.timing {
        let t = with_spinner(format!("timing the decode of {}", input.display()), || {
            testbench::timing::measure(&bytes, &dec.mesh.positions, a.runs)
        })
        .map_err(|e| cannot("time", input, e))?;
        Some(t)
    } else {
        None
    };
    if a.json {
        say!("{}", serde_json::to_string_pretty(&Out { report: &r, timing })?);
    } else {
        let mut text = r.table(&input.display().to_string());
        if let Some(t) = &timing {
            text.push_str(&format!(
                "  {:<22} {:.1} M triangles/s (best of {})\n  {:<22} {:.1} M triangles/s, {:.3} bits/triangle (same triangles, same run): {:.2}x\n",
                "decode (connectivity)",
                t.decode_mtri_per_s,
                t.timing_runs,
                "meshoptimizer index",
                t.peer_meshopt_decode_mtri_per_s,
                t.peer_meshopt_bits_per_triangle,
                t.decode_vs_meshopt
            ));
        }
        let _ = std::io::stdout().lock().write_all(text.as_bytes());
    }
    Ok(ExitCode::SUCCESS)
}
