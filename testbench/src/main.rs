//! `cde`: compress meshes into BFT streams, edit them in the compressed domain, decode them, run the
//! cycle model of the hardware decoder against the golden decoder, and measure it all.
//!
//! This binary only parses arguments and dispatches: each subcommand is one file under [`cli`], and
//! the work is the `testbench` library's. Errors are one line on stderr (`cde: cannot read FILE:
//! reason`) with exit code 1; usage errors are clap's, with exit code 2. Every output file is written
//! atomically (`testbench::output`).

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

use testbench::input;

#[derive(Parser, Debug)]
#[command(name = "cde", version, about = "BFT mesh-connectivity compressor, decoder and testbench")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
    /// Largest input accepted, in MiB (a mesh after gzip decompression; a stream as its header
    /// declares it). Larger inputs are refused before they fill memory.
    #[arg(long, global = true, value_name = "MIB", default_value_t = input::DEFAULT_MAX_INPUT_MIB, value_parser = clap::value_parser!(u64).range(1..=1 << 24))]
    max_input_mib: u64,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Compress a mesh (PLY, OBJ, OFF, glTF or GLB, optionally .gz) into a BFT stream.
    Compress(cli::compress::Args),
    /// Decode a BFT stream into a mesh (.obj, .ply, .glb or .gltf, optionally .gz), vertices in stream order.
    Decompress(cli::decompress::Args),
    /// Decode a BFT stream and report its statistics.
    Stats(cli::stats::Args),
    /// Run the cycle model of the hardware decoder on a stream and report cycles and stalls.
    Sim(cli::sim::Args),
    /// Run the cycle model on a stream against the golden decoder, event by event (exit 1 with the
    /// first mismatch).
    Verify(cli::verify::Args),
    /// Write test vectors for an external HDL testbench: the stream as a `$readmemh` file, the expected
    /// triangle and vertex outputs, and the expected counts and cycles (docs/vectors.md).
    Vectors(cli::vectors::Args),
    /// Run the Verilated RTL (rtl_model/hdl, or your own) and the cycle model in lock-step on a stream,
    /// comparing every output and probe every cycle (exit 1 at the first divergence).
    Cosim(cli::cosim::Args),
    /// Write the Verilog parameter header of a hardware configuration (for the RTL).
    HdlParams(cli::hdl_params::Args),
    /// Replay the golden regression cases (traces/cases/*.ron) and report every difference.
    Regress(cli::regress::Args),
    /// Random meshes x random edit scripts x random configs x random back-pressure, for a time.
    Soak(cli::soak::Args),
    /// Apply a RON edit script to a stream in the compressed domain (whole or not at all). The output
    /// keeps status bits: it is what the hardware decodes.
    Edit(cli::edit::Args),
    /// End an editing session: recompress without status bits (vertices may be renumbered).
    Finalize(cli::finalize::Args),
    /// The product end to end on one mesh (a generated torus with holes by default): compress, edit in
    /// the compressed domain, run the cycle model against the golden decoder, and write the streams, a
    /// VCD (FST with --fst) with its GTKWave save file, renders before and after, and a summary to DIR.
    Demo(cli::demo::Args),
    /// Draw the triangles a stream decodes to (deleted faces absent), from the golden decoder or from
    /// the cycle model, with a small software rasterizer.
    Render(cli::render::Args),
    /// Measure everything docs/results.md shows and regenerate it, with its plots, from this run.
    Report(cli::report::Args),
    /// One editor in its own process, for `cde report`'s Figure 7 (prints JSON).
    #[command(hide = true)]
    BenchEditor(cli::bench_editor::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    input::set_cap_mib(cli.max_input_mib);
    let result = match cli.command {
        Cmd::Compress(a) => cli::compress::run(a),
        Cmd::Decompress(a) => cli::decompress::run(a),
        Cmd::Stats(a) => cli::stats::run(a),
        Cmd::Sim(a) => cli::sim::run(a),
        Cmd::Verify(a) => cli::verify::run(a),
        Cmd::Vectors(a) => cli::vectors::run(a),
        Cmd::Cosim(a) => cli::cosim::run(a),
        Cmd::HdlParams(a) => cli::hdl_params::run(a),
        Cmd::Regress(a) => cli::regress::run(a),
        Cmd::Soak(a) => cli::soak::run(a),
        Cmd::Edit(a) => cli::edit::run(a),
        Cmd::Finalize(a) => cli::finalize::run(a),
        Cmd::Demo(a) => cli::demo::run(a),
        Cmd::Render(a) => cli::render::run(a),
        Cmd::Report(a) => cli::report::run(a),
        Cmd::BenchEditor(a) => cli::bench_editor::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            // One line: the outermost message already names the file and the reason.
            let msg = format!("{e}").replace(['\n', '\r'], " ");
            eprintln!("cde: {msg}");
            ExitCode::FAILURE
        }
    }
}
