//! `cde sim`: the cycle model on a stream, with its counters (table or JSON) and optionally its
//! waveform (VCD and/or FST, GTKWave save file).

use anyhow::Result;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use testbench::files::{cannot, check_paths, load_config, read_stream_lenient};
use testbench::progress::{with_spinner, SimProgress};
use testbench::stimulus::Stimulus;
use testbench::wave::WaveFiles;

use super::say;

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("wave").args(["vcd", "fst"]).multiple(true)))]
pub struct Args {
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
    /// Write the run's waveform as FST (GTKWave's compressed format; no string name variables). With
    /// --vcd too, one run writes both.
    #[arg(long, value_name = "OUT.fst")]
    fst: Option<PathBuf>,
    /// Write a GTKWave save file for the VCD, or for the FST without --vcd (signals grouped per stage,
    /// opcode names).
    #[arg(long, value_name = "OUT.gtkw", requires = "wave")]
    gtkw: Option<PathBuf>,
    /// First cycle the VCD (FST) holds.
    #[arg(long, value_name = "A", requires = "wave")]
    from_cycle: Option<u64>,
    /// Last cycle the VCD (FST) holds.
    #[arg(long, value_name = "B", requires = "wave")]
    to_cycle: Option<u64>,
    /// Give up after N cycles (an error: the run did not finish).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    max_cycles: Option<u64>,
    /// Also print the counter table when the hardware stops with an error.
    #[arg(long)]
    verbose: bool,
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
    stalls: BTreeMap<&'static str, u64>,
    implicit_steps: u64,
    ref_ram_reads: u64,
    max_frontier: u64,
    done: bool,
    /// The run reached `--max-cycles` before the stream ended.
    stopped_at_max_cycles: bool,
    error: Option<SimError>,
    /// Wall-clock seconds of the simulation (model and waveform writing; not reading the stream).
    sim_seconds: f64,
    /// cycles / sim_seconds: the model's speed in this run, traced or not.
    sim_cycles_per_s: f64,
}

#[derive(serde::Serialize)]
struct SimError {
    code: &'static str,
    cycle: u64,
    command: u64,
    bit: u64,
    detail: u64,
}

impl SimReport {
    fn new(run: &rtl_model::RunResult, unfinished: bool, elapsed: std::time::Duration) -> SimReport {
        let p = &run.perf;
        let stalls = [
            ("input_starvation", p.stall_input_starvation),
            ("output_backpressure", p.stall_output_backpressure),
            ("frontier_hazard", p.stall_frontier_hazard),
            ("implicit_step", p.stall_implicit_step),
            ("vertex_wait", p.stall_vertex_wait),
            ("other", p.stall_other),
        ]
        .into_iter()
        .collect();
        SimReport {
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
            sim_seconds: elapsed.as_secs_f64(),
            sim_cycles_per_s: p.cycles as f64 / elapsed.as_secs_f64().max(1e-9),
            error: run.error.map(|e| SimError {
                code: e.code.name(),
                cycle: e.cycle.0,
                command: e.command,
                bit: e.bit,
                detail: e.detail,
            }),
        }
    }
}

/// The cycles `--from-cycle`/`--to-cycle` ask for.
fn window(a: &Args) -> Result<Option<(u64, u64)>> {
    Ok(match (a.from_cycle, a.to_cycle) {
        (None, None) => None,
        (from, to) => {
            let (from, to) = (from.unwrap_or(0), to.unwrap_or(u64::MAX));
            if from > to {
                anyhow::bail!("--from-cycle {from} is after --to-cycle {to}");
            }
            Some((from, to))
        }
    })
}

/// Runs the model untraced in slices of 2^20 cycles (progress between them) up to `limit` cycles.
fn run_untraced(
    cfg: &rtl_model::Config,
    bytes: &[u8],
    input: &Path,
    config: Option<&Path>,
    limit: u64,
) -> Result<rtl_model::RunResult> {
    let mut m = rtl_model::Model::new(cfg, bytes).map_err(|e| cannot("read", config.unwrap_or(input), e))?;
    let mut prog = SimProgress::new(format!("simulating {}", input.display()));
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
    Ok(run)
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (input, config) = (a.input.as_path(), a.config.as_deref());
    let filters: Vec<PathBuf> = a.gtkw.as_deref().map(testbench::wave::filter_paths).unwrap_or_default();
    let mut outputs: Vec<(Option<&Path>, &str)> = Vec::new();
    if a.vcd.is_some() || a.fst.is_some() {
        outputs.push((a.vcd.as_deref(), "the --vcd output"));
        outputs.push((a.fst.as_deref(), "the --fst output"));
        outputs.push((a.gtkw.as_deref(), "the --gtkw output"));
    }
    outputs.extend(filters.iter().map(|p| (Some(p.as_path()), "a GTKWave filter file")));
    check_paths(&[(Some(input), "the input"), (config, "the --config file")], &outputs, &[])?;
    let cfg = load_config(config)?;
    let bytes = read_stream_lenient(input)?;
    let limit = a.max_cycles.unwrap_or(u64::MAX);
    let t0 = std::time::Instant::now();
    let files = WaveFiles { vcd: a.vcd.as_deref(), fst: a.fst.as_deref(), gtkw: a.gtkw.as_deref() };
    let run = if files.dump().is_none() {
        run_untraced(&cfg, &bytes, input, config, limit)?
    } else {
        let window = window(&a)?;
        let stim = Stimulus::ALWAYS_READY;
        let into: Vec<String> = [files.vcd, files.fst].into_iter().flatten().map(|p| p.display().to_string()).collect();
        let r = with_spinner(format!("simulating {} into {}", input.display(), into.join(" and ")), || {
            testbench::wave::write_wave_files(&cfg, &bytes, &stim, window, a.max_cycles, &files)
        })?;
        r.result
    };
    let unfinished = !run.done && run.error.is_none();
    let report = SimReport::new(&run, unfinished, t0.elapsed());
    let failed = run.error.is_some() || unfinished;
    if a.json {
        say!("{}", serde_json::to_string_pretty(&report)?);
    } else if !failed || a.verbose {
        print_table(input, &run, &report);
    }
    let p = &run.perf;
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

fn print_table(input: &Path, run: &rtl_model::RunResult, report: &SimReport) {
    let p = &run.perf;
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
