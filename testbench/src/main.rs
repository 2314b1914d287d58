//! `cde`: compress meshes into BFT streams, decompress them, report on them, and run the demo.
//!
//! Errors are one line on stderr (`cde: cannot read FILE: reason`) with exit code 1; usage errors
//! are clap's, with exit code 2. Every output file is written atomically (see [`output`]).

mod bench_editor;
mod demo_cmd;
mod edit_cmd;
mod input;
mod output;
mod progress;
mod render_cmd;
mod report;
mod report_cmd;
mod verify_cmd;
mod wave;

use anyhow::{anyhow, Context as _, Result};
use clap::{Parser, Subcommand};
use std::fmt::Display;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use sw::io::{LoadedMesh, MeshFormat};
use sw::{EncodeOptions, Header, Mesh};

use output::Staged;
use progress::with_spinner;
use report::StreamReport;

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
    /// Compress a mesh (PLY, OBJ or OFF, optionally .gz) into a BFT stream.
    Compress {
        /// Input mesh file.
        input: PathBuf,
        /// Output stream (.bft).
        #[arg(short = 'o', long = "output", value_name = "OUT.bft")]
        output: PathBuf,
        /// Bits per quantized coordinate.
        #[arg(long, default_value_t = 16, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=16))]
        quant_bits: u8,
        /// Largest frontier the stream may need (the decoder's RAM depth), at least 3.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(3..))]
        max_frontier: Option<u64>,
        /// Also write, one line per input vertex, its index in the stream's vertex array or -1 if dropped.
        #[arg(long, value_name = "MAP.txt")]
        index_map: Option<PathBuf>,
        /// Give every face command a status bit (as the editor and the hardware need).
        #[arg(long)]
        status_bits: bool,
        /// Accept a mesh without faces (an empty stream); refused otherwise.
        #[arg(long)]
        allow_empty: bool,
    },
    /// Decode a BFT stream into a mesh (.obj or .ply, optionally .gz), vertices in stream order.
    Decompress {
        /// Input stream (.bft).
        input: PathBuf,
        /// Output mesh (.obj or .ply).
        #[arg(short = 'o', long = "output", value_name = "OUT.{obj,ply}")]
        output: PathBuf,
    },
    /// Decode a BFT stream and report its statistics.
    Stats {
        /// Input stream (.bft).
        input: PathBuf,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Run the cycle model of the hardware decoder on a stream and report cycles and stalls.
    Sim {
        /// Input stream (.bft).
        input: PathBuf,
        /// Hardware parameters (RON); the built-in defaults (traces/configs/default.ron) otherwise.
        #[arg(long, value_name = "HW.ron")]
        config: Option<PathBuf>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Write the run's waveform (VCD, for GTKWave).
        #[arg(long, value_name = "OUT.vcd")]
        vcd: Option<PathBuf>,
        /// Write a GTKWave save file for the VCD (signals grouped per stage, opcode names).
        #[arg(long, value_name = "OUT.gtkw", requires = "vcd")]
        gtkw: Option<PathBuf>,
        /// First cycle the VCD holds.
        #[arg(long, value_name = "A", requires = "vcd")]
        from_cycle: Option<u64>,
        /// Last cycle the VCD holds.
        #[arg(long, value_name = "B", requires = "vcd")]
        to_cycle: Option<u64>,
        /// Give up after N cycles (an error: the run did not finish).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        max_cycles: Option<u64>,
        /// Also print the counter table when the hardware stops with an error.
        #[arg(long)]
        verbose: bool,
    },
    /// Run the cycle model on a stream against the golden decoder, event by event (exit 1 with the
    /// first mismatch).
    Verify {
        /// Input stream (.bft).
        input: PathBuf,
        /// Hardware parameters (RON); the built-in defaults otherwise.
        #[arg(long, value_name = "HW.ron")]
        config: Option<PathBuf>,
        /// Seed of the random back-pressure (printed on failure; the same seed replays the run).
        /// Without it the downstream is always ready.
        #[arg(long, value_name = "S")]
        seed: Option<u64>,
        /// Print the functional coverage table.
        #[arg(long)]
        coverage: bool,
        /// On a mismatch, write DIR/NAME.vcd and .gtkw around it.
        #[arg(long, value_name = "DIR")]
        vcd_on_fail: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// The stream is meant to be rejected with this error code (e.g. `bad_magic`, as `cde sim --json`
        /// names it): pass when both decoders reject it so, fail otherwise.
        #[arg(long, value_name = "CODE")]
        expect_error: Option<String>,
        /// Give up after N cycles (a failure: the run did not finish).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        max_cycles: Option<u64>,
        /// On a failure, also print the first mismatch, the replay command and the waveform on stdout.
        #[arg(long)]
        verbose: bool,
        /// Self-test of the testbench: corrupt the golden record of live triangle N (its first two
        /// corners swapped), so the run must fail there.
        #[arg(long, value_name = "N", hide = true)]
        inject_golden_fault: Option<usize>,
    },
    /// Write test vectors for an external HDL testbench: the stream as a `$readmemh` file, the expected
    /// triangle and vertex outputs, and the expected counts and cycles (docs/vectors.md).
    Vectors {
        /// Input stream (.bft).
        input: PathBuf,
        /// Output directory.
        #[arg(short = 'o', long = "output", value_name = "DIR")]
        output: PathBuf,
        /// Hardware parameters (RON) for the expected cycle count; the built-in defaults otherwise.
        #[arg(long, value_name = "HW.ron")]
        config: Option<PathBuf>,
    },
    /// Replay the golden regression cases (traces/cases/*.ron) and report every difference.
    Regress {
        /// Directory of cases.
        #[arg(default_value = "traces/cases")]
        dir: PathBuf,
        /// Rewrite the cases' expectations from this run (on purpose: review the diff).
        #[arg(long)]
        bless: bool,
        /// Print the suite's functional coverage table.
        #[arg(long)]
        coverage: bool,
    },
    /// Random meshes x random edit scripts x random configs x random back-pressure, for a time.
    Soak {
        /// How long to run.
        #[arg(long, value_name = "N")]
        seconds: u64,
        /// Base seed (run i uses seed + i); random otherwise. Printed first.
        #[arg(long, value_name = "S")]
        seed: Option<u64>,
        /// Stop after this many runs.
        #[arg(long, value_name = "N")]
        runs: Option<u64>,
        /// On a mismatch, write DIR/soak-SEED.vcd and .gtkw around it.
        #[arg(long, value_name = "DIR")]
        vcd_on_fail: Option<PathBuf>,
    },
    /// Apply a RON edit script to a stream in the compressed domain (whole or not at all). The output
    /// keeps status bits: it is what the hardware decodes.
    Edit {
        /// Input stream (.bft).
        input: PathBuf,
        /// Edit script (RON list of primitives).
        #[arg(long, value_name = "EDITS.ron")]
        script: PathBuf,
        /// Output stream (.bft).
        #[arg(short = 'o', long = "output", value_name = "OUT.bft")]
        output: PathBuf,
    },
    /// End an editing session: recompress without status bits (vertices may be renumbered).
    Finalize {
        /// Input stream (.bft), usually the output of `cde edit`.
        input: PathBuf,
        /// Output stream (.bft).
        #[arg(short = 'o', long = "output", value_name = "OUT.bft")]
        output: PathBuf,
        /// Also write, one line per vertex id of the input, its id in the output or -1 if dropped.
        #[arg(long, value_name = "MAP.txt")]
        index_map: Option<PathBuf>,
    },
    /// The product end to end on one mesh (a generated torus with holes by default): compress, edit in
    /// the compressed domain, run the cycle model against the golden decoder, and write the streams, a
    /// VCD with its GTKWave save file, renders before and after, and a summary to DIR.
    Demo {
        /// Use this mesh instead of the built-in one.
        #[arg(long, value_name = "PATH")]
        mesh: Option<PathBuf>,
        /// Where the outputs go.
        #[arg(long, value_name = "DIR", default_value = "cde-demo")]
        out: PathBuf,
    },
    /// Draw the triangles a stream decodes to (deleted faces absent), from the golden decoder or from
    /// the cycle model, with a small software rasterizer.
    Render {
        /// Input stream (.bft).
        input: PathBuf,
        /// Output image (.png).
        #[arg(short = 'o', long = "output", value_name = "OUT.png")]
        output: PathBuf,
        /// Which decoder's triangles to draw.
        #[arg(long, value_enum, default_value = "golden")]
        from: render_cmd::From,
        /// Camera and shading, e.g. `az=30,el=20,zoom=1.2,size=800x600,shade=lambert`.
        #[arg(long, value_name = "VIEW", long_help = testbench::render::VIEW_SYNTAX)]
        view: Option<String>,
        /// Hardware parameters for `--from model` (RON).
        #[arg(long, value_name = "HW.ron")]
        config: Option<PathBuf>,
    },
    /// Measure everything docs/results.md shows and regenerate it, with its plots, from this run.
    Report {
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
    },
    /// One editor in its own process, for `cde report`'s Figure 7 (prints JSON).
    #[command(hide = true)]
    BenchEditor {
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
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    input::set_cap_mib(cli.max_input_mib);
    let result = match cli.command {
        Cmd::Compress { input, output, quant_bits, max_frontier, index_map, status_bits, allow_empty } => {
            let max_frontier = match max_frontier {
                Some(n) => usize::try_from(n).unwrap_or(usize::MAX),
                None => EncodeOptions::default().max_frontier,
            };
            let opts = EncodeOptions { quant_bits, max_frontier, status_bits, ..Default::default() };
            cmd_compress(&input, &output, &opts, index_map.as_deref(), allow_empty)
        }
        Cmd::Decompress { input, output } => cmd_decompress(&input, &output),
        Cmd::Stats { input, json } => cmd_stats(&input, json),
        Cmd::Demo { mesh, out } => demo_cmd::cmd_demo(mesh.as_deref(), &out),
        Cmd::Render { input, output, from, view, config } => render_cmd::cmd_render(&input, &output, from, view.as_deref(), config.as_deref()),
        Cmd::Report { meshes, output, stride, paper_stride, regions, levels, cap_gib } => {
            report_cmd::cmd_report(&report_cmd::ReportArgs { meshes, out: output, stride, paper_stride, regions, levels, cap_gib })
        }
        Cmd::BenchEditor { editor, input, subdivide, ops, seed, prepare } => match prepare {
            Some(out) => bench_editor::cmd_prepare(&input, subdivide, &out),
            None => bench_editor::cmd_bench_editor(&editor, &input, subdivide, ops, seed),
        },
        Cmd::Edit { input, script, output } => edit_cmd::cmd_edit(&input, &script, &output),
        Cmd::Finalize { input, output, index_map } => edit_cmd::cmd_finalize(&input, &output, index_map.as_deref()),
        Cmd::Sim { input, config, json, vcd, gtkw, from_cycle, to_cycle, max_cycles, verbose } => {
            let wave = vcd.map(|v| WaveArgs { vcd: v, gtkw, from: from_cycle, to: to_cycle });
            cmd_sim(&input, config.as_deref(), json, wave, max_cycles, verbose)
        }
        Cmd::Verify { input, config, seed, coverage, vcd_on_fail, json, expect_error, max_cycles, verbose, inject_golden_fault } => {
            let opts = verify_cmd::VerifyArgs { seed, coverage, vcd_on_fail, json, expect_error, max_cycles, verbose, fault: inject_golden_fault };
            verify_cmd::cmd_verify(&input, config.as_deref(), &opts)
        }
        Cmd::Vectors { input, output, config } => verify_cmd::cmd_vectors(&input, &output, config.as_deref()),
        Cmd::Regress { dir, bless, coverage } => verify_cmd::cmd_regress(&dir, bless, coverage),
        Cmd::Soak { seconds, seed, runs, vcd_on_fail } => verify_cmd::cmd_soak(seconds, seed, runs, vcd_on_fail.as_deref()),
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

/// Prints to stdout; a closed pipe (`cde stats x | head`) is not an error worth a panic.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => {{
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}

pub(crate) fn cannot(verb: &str, path: &Path, reason: impl Display) -> anyhow::Error {
    anyhow!("cannot {verb} {}: {reason}", path.display())
}


/// Refuses, before any work, outputs that are inputs or each other or special files (see
/// [`output::check_paths`]); `None` entries are left out.
pub(crate) fn check_paths(inputs: &[(Option<&Path>, &str)], outputs: &[(Option<&Path>, &str)], in_place: &[(&Path, &Path)]) -> Result<()> {
    output::check_paths(&present(inputs), &present(outputs), in_place).map_err(|(p, why)| cannot("write", &p, why))
}

fn present<'a>(v: &[(Option<&'a Path>, &'a str)]) -> Vec<(&'a Path, &'a str)> {
    v.iter().filter_map(|&(p, r)| Some((p?, r))).collect()
}

pub(crate) fn load_mesh(path: &Path, allow_empty: bool) -> Result<LoadedMesh> {
    input::read_mesh(path, allow_empty).map_err(|e| cannot("read", path, e))
}

/// Reads a stream file (bounded; refused at once when its header is not a stream's).
pub(crate) fn read_stream(path: &Path) -> Result<Vec<u8>> {
    input::read_stream(path, input::StreamCheck::Header, input::cap()).map_err(|e| cannot("read", path, e))
}

/// Reads a stream file for a hardware run: a malformed header is read too (bounded), for both
/// decoders to reject.
pub(crate) fn read_stream_lenient(path: &Path) -> Result<Vec<u8>> {
    input::read_stream(path, input::StreamCheck::Lenient, input::cap()).map_err(|e| cannot("read", path, e))
}

/// Reads and fully decodes a stream.
fn load_stream(path: &Path) -> Result<(Vec<u8>, sw::Decoded, Duration)> {
    let bytes = read_stream(path)?;
    let t = Instant::now();
    let dec = with_spinner(format!("decoding {}", path.display()), || sw::decode_all(&bytes))
        .map_err(|e| cannot("read", path, e))?;
    Ok((bytes, dec, t.elapsed()))
}

fn format_name(m: &LoadedMesh) -> String {
    let f = match m.format {
        MeshFormat::Ply => "PLY",
        MeshFormat::Obj => "OBJ",
        MeshFormat::Off => "OFF",
    };
    if m.gzipped {
        format!("{f}, gzip")
    } else {
        f.to_string()
    }
}

/// Writes a stream and, when asked, its index map: both appear, or after an error neither is new
/// (see [`output::commit_together`]).
pub(crate) fn write_stream_and_map(output: &Path, bytes: &[u8], index_map: Option<&Path>, map_text: impl FnOnce() -> Vec<u8>) -> Result<()> {
    let stream = Staged::create(output, |w| w.write_all(bytes)).map_err(|e| cannot("write", output, e))?;
    let mut staged = vec![stream];
    if let Some(p) = index_map {
        let text = map_text();
        staged.push(Staged::create(p, |w| w.write_all(&text)).map_err(|e| cannot("write", p, e))?);
    }
    output::commit_together(staged).map_err(|e| cannot("write", index_map.unwrap_or(output), e))
}

/// The index map as text: one line per input vertex.
pub(crate) fn index_map_text(map: &[i64]) -> Vec<u8> {
    let mut s = String::with_capacity(map.len() * 8);
    for &i in map {
        use std::fmt::Write as _;
        let _ = writeln!(s, "{i}");
    }
    s.into_bytes()
}

fn cmd_compress(input: &Path, output: &Path, opts: &EncodeOptions, index_map: Option<&Path>, allow_empty: bool) -> Result<ExitCode> {
    check_paths(&[(Some(input), "the input")], &[(Some(output), "the output"), (index_map, "the --index-map output")], &[])?;
    let loaded = load_mesh(input, allow_empty)?;
    let mesh = &loaded.mesh;
    let t = Instant::now();
    let enc = with_spinner(format!("compressing {}", input.display()), || sw::compress(mesh, opts))
        .map_err(|e| cannot("compress", input, e))?;
    let encode_time = t.elapsed();
    let s = &enc.stats;

    // A limited frontier can split the traversal: count the components it would have had without.
    let unlimited_components = if s.forced_nulls > 0 {
        let free = EncodeOptions { max_frontier: usize::MAX, ..opts.clone() };
        with_spinner("compressing again without the frontier limit", || sw::compress(mesh, &free))
            .ok()
            .map(|e| e.stats.components)
    } else {
        None
    };

    // Stage every output, then rename them together: after an error none of them is new.
    write_stream_and_map(output, &enc.bytes, index_map, || index_map_text(&enc.index_map))?;

    let header = Header::parse(&enc.bytes).context("compressor produced an invalid header")?;
    say!("compressed {} -> {}", input.display(), output.display());
    say!(
        "  input          {} vertices, {} triangles ({})",
        s.input_vertices,
        s.input_triangles,
        format_name(&loaded)
    );
    if loaded.faces_skipped > 0 || loaded.polygons_fanned > 0 {
        say!(
            "  reader         {} faces with < 3 corners skipped, {} polygons fan-triangulated",
            loaded.faces_skipped,
            loaded.polygons_fanned
        );
    }
    if let Some((line, keyword)) = &loaded.first_skipped {
        say!(
            "  reader         {} unknown statements skipped (the first: `{keyword}` on line {line})",
            loaded.statements_skipped
        );
    }
    say!(
        "  dropped        {} degenerate faces, {} unreferenced vertices",
        s.degenerate_dropped,
        s.unreferenced_dropped
    );
    say!(
        "  stream         {} vertices, {} triangles, {}",
        s.vertices,
        s.triangles,
        plural(s.components as u64, "component")
    );
    say!(
        "  size           {} bytes (vertex array {}, commands {}), {} commands",
        enc.bytes.len(),
        header.vertex_array_bytes(),
        header.command_bytes(),
        s.commands
    );
    say!("  connectivity   {} bits = {:.3} bits/triangle", s.connectivity_bits, s.bits_per_triangle());
    say!("  max frontier   {} (limit {})", s.max_frontier, opts.max_frontier);
    if s.forced_nulls > 0 {
        let extra = match unlimited_components {
            Some(free) if s.components > free => format!(
                "forced {} new components ({} instead of {})",
                s.components - free,
                s.components,
                free
            ),
            Some(_) => "forced no new components".to_string(),
            None => "may have forced new components".to_string(),
        };
        say!(
            "  forced NULLs   {}: the frontier limit {} {extra}",
            s.forced_nulls,
            opts.max_frontier
        );
    }
    if let Some(p) = index_map {
        say!("  index map      {} ({} lines)", p.display(), enc.index_map.len());
    }
    say!("  encode time    {}", ms(encode_time));
    Ok(ExitCode::SUCCESS)
}

/// Whether `sw::io::write_mesh_file` can write this name (checked before decoding a big stream).
fn writable_mesh_name(path: &Path) -> bool {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let base = name.strip_suffix(".gz").unwrap_or(&name);
    matches!(base.rsplit_once('.'), Some((_, "obj" | "ply")))
}

fn cmd_decompress(input: &Path, output: &Path) -> Result<ExitCode> {
    check_paths(&[(Some(input), "the input")], &[(Some(output), "the output")], &[])?;
    if !writable_mesh_name(output) {
        return Err(cannot("write", output, "unsupported output format (expected .obj or .ply, optionally .gz)"));
    }
    let (_, dec, decode_time) = load_stream(input)?;
    with_spinner(format!("writing {}", output.display()), || output::write_mesh(&dec.mesh, output))
        .map_err(|e| cannot("write", output, e))?;
    say!(
        "decompressed {} -> {}: {} vertices, {} triangles",
        input.display(),
        output.display(),
        dec.mesh.positions.len(),
        dec.mesh.triangles.len()
    );
    if dec.stats.deleted > 0 {
        say!("  {} deleted faces left out", dec.stats.deleted);
    }
    say!("  decode time    {}", ms(decode_time));
    Ok(ExitCode::SUCCESS)
}

fn cmd_stats(input: &Path, json: bool) -> Result<ExitCode> {
    let (bytes, dec, _) = load_stream(input)?;
    let header = Header::parse(&bytes).map_err(|e| cannot("read", input, e))?;
    let r = StreamReport::new(bytes.len() as u64, &header, &dec.stats);
    if json {
        say!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        let _ = io::stdout().lock().write_all(r.table(&input.display().to_string()).as_bytes());
    }
    Ok(ExitCode::SUCCESS)
}

/// The `sim` report: counters of one run of the cycle model. The JSON keys are a public interface.
#[derive(serde::Serialize)]
struct SimReport {
    cycles: u64,
    commands: u64,
    triangles: u64,
    suppressed: u64,
    vertices: u64,
    commands_per_cycle: f64,
    stalls: std::collections::BTreeMap<&'static str, u64>,
    implicit_steps: u64,
    ref_ram_reads: u64,
    max_frontier: u64,
    done: bool,
    /// The run reached `--max-cycles` before the stream ended.
    stopped_at_max_cycles: bool,
    error: Option<SimError>,
}

#[derive(serde::Serialize)]
struct SimError {
    code: &'static str,
    cycle: u64,
    command: u64,
    bit: u64,
    detail: u64,
}

/// `cde sim --vcd`: where the waveform goes and which cycles it holds.
struct WaveArgs {
    vcd: PathBuf,
    gtkw: Option<PathBuf>,
    from: Option<u64>,
    to: Option<u64>,
}

fn cmd_sim(input: &Path, config: Option<&Path>, json: bool, wave: Option<WaveArgs>, max_cycles: Option<u64>, verbose: bool) -> Result<ExitCode> {
    let mut outputs: Vec<(Option<&Path>, &str)> = Vec::new();
    let filters: Vec<PathBuf> = wave.as_ref().and_then(|w| w.gtkw.as_deref()).map(wave::filter_paths).unwrap_or_default();
    if let Some(w) = &wave {
        outputs.push((Some(&w.vcd), "the --vcd output"));
        outputs.push((w.gtkw.as_deref(), "the --gtkw output"));
    }
    outputs.extend(filters.iter().map(|p| (Some(p.as_path()), "a GTKWave filter file")));
    check_paths(&[(Some(input), "the input"), (config, "the --config file")], &outputs, &[])?;
    let cfg = verify_cmd::load_config(config)?;
    let bytes = read_stream_lenient(input)?;
    let limit = max_cycles.unwrap_or(u64::MAX);
    let run = match &wave {
        None => {
            let mut m = rtl_model::Model::new(&cfg, &bytes).map_err(|e| cannot("read", config.unwrap_or(input), e))?;
            let mut prog = progress::SimProgress::new(format!("simulating {}", input.display()));
            let mut run;
            loop {
                let stop = m.cycle().0.saturating_add(1 << 20).min(limit);
                run = m.run_until(|_| (true, true), false, stop);
                prog.tick(m.cycle().0, run.perf.commands);
                if run.done || run.error.is_some() || m.cycle().0 >= limit {
                    break;
                }
            }
            prog.finish();
            run
        }
        Some(w) => {
            let window = match (w.from, w.to) {
                (None, None) => None,
                (a, b) => {
                    let (a, b) = (a.unwrap_or(0), b.unwrap_or(u64::MAX));
                    if a > b {
                        anyhow::bail!("--from-cycle {a} is after --to-cycle {b}");
                    }
                    Some((a, b))
                }
            };
            let stim = testbench::scoreboard::Stimulus::ALWAYS_READY;
            let r = with_spinner(format!("simulating {} into {}", input.display(), w.vcd.display()), || {
                wave::write_vcd_files(&cfg, &bytes, &stim, window, max_cycles, &w.vcd, w.gtkw.as_deref())
            })?;
            r.result
        }
    };
    let unfinished = !run.done && run.error.is_none();
    let p = &run.perf;
    let stalls: std::collections::BTreeMap<&'static str, u64> = [
        ("input_starvation", p.stall_input_starvation),
        ("output_backpressure", p.stall_output_backpressure),
        ("frontier_hazard", p.stall_frontier_hazard),
        ("implicit_step", p.stall_implicit_step),
        ("vertex_wait", p.stall_vertex_wait),
        ("other", p.stall_other),
    ]
    .into_iter()
    .collect();
    let report = SimReport {
        cycles: p.cycles,
        commands: p.commands,
        triangles: p.triangles,
        suppressed: p.suppressed,
        vertices: p.vertices,
        commands_per_cycle: p.commands_per_cycle(),
        stalls,
        implicit_steps: p.implicit_steps,
        ref_ram_reads: p.ref_ram_reads,
        max_frontier: p.max_frontier,
        done: run.done,
        stopped_at_max_cycles: unfinished,
        error: run.error.map(|e| SimError { code: e.code.name(), cycle: e.cycle.0, command: e.command, bit: e.bit, detail: e.detail }),
    };
    let failed = run.error.is_some() || unfinished;
    if json {
        say!("{}", serde_json::to_string_pretty(&report)?);
    } else if !failed || verbose {
        say!("sim {}", input.display());
        say!("  cycles         {}", p.cycles);
        say!("  commands       {} ({:.3} per cycle)", p.commands, p.commands_per_cycle());
        say!("  triangles      {} emitted, {} suppressed", p.triangles, p.suppressed);
        say!("  vertices       {}", p.vertices);
        say!("  implicit steps {} ({} rotations, {} compactions)", p.implicit_steps, p.rotations, p.compactions);
        say!("  REF RAM reads  {}", p.ref_ram_reads);
        say!("  max frontier   {}", p.max_frontier);
        say!("  stall cycles   {}", p.stalls());
        for (k, v) in &report.stalls {
            say!("    {:<20} {}", k, v);
        }
        if let Some(e) = &run.error {
            say!("  error register {e}");
        }
    }
    match run.error {
        None if unfinished => {
            eprintln!(
                "cde: sim {}: stopped at --max-cycles {} before the stream ended ({} commands decoded)",
                input.display(),
                limit,
                p.commands
            );
            Ok(ExitCode::FAILURE)
        }
        None => Ok(ExitCode::SUCCESS),
        Some(e) => {
            eprintln!("cde: sim {}: the hardware stops: {e}", input.display());
            Ok(ExitCode::FAILURE)
        }
    }
}

fn plural(n: u64, what: &str) -> String {
    if n == 1 {
        format!("{n} {what}")
    } else {
        format!("{n} {what}s")
    }
}

fn ms(d: Duration) -> String {
    format!("{:.1} ms", d.as_secs_f64() * 1e3)
}

/// The built-in demo mesh: a genus-1 torus with square holes (boundary loops), about 245k triangles.
pub(crate) fn demo_mesh() -> (String, Mesh) {
    let (n, m, holes, size) = (384, 320, 48, 4);
    let name = format!("generated torus_with_holes({n}, {m}, {holes}, {size})");
    (name, sw::generate::torus_with_holes(n, m, holes, size))
}

