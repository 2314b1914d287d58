//! `cde cosim`: the Verilated RTL and the cycle model in lock-step on one stream (docs/cosim.md).

use anyhow::{bail, Result};
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

use testbench::cosim::{self, bugs, CosimOptions, DesignSpec};
use testbench::files::{cannot, load_config, read_stream_lenient};
use testbench::progress::with_spinner;
use testbench::stimulus::Stimulus;
use testbench::vcd_out::WaveFormat;

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft).
    #[arg(required_unless_present = "list_bugs")]
    input: Option<PathBuf>,
    /// Hardware parameters (RON); the built-in defaults (traces/configs/default.ron) otherwise.
    #[arg(long, value_name = "HW.ron")]
    config: Option<PathBuf>,
    /// Seed of the stimulus (random back-pressure and memory jitter); without it the downstream and
    /// the memory are always ready.
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// On a divergence, write waveforms of both simulators around it (VCDs and a .gtkw) to DIR.
    #[arg(long, value_name = "DIR")]
    vcd_on_fail: Option<PathBuf>,
    /// With --vcd-on-fail: write the waveforms as FST (model.fst, rtl.fst, cosim.fst) instead of VCD.
    #[arg(long, requires = "vcd_on_fail")]
    fst: bool,
    /// Build the RTL with bug N of the zoo (`--list-bugs`).
    #[arg(long, value_name = "N")]
    bug: Option<u32>,
    /// List the bug zoo and exit.
    #[arg(long)]
    list_bugs: bool,
    /// The design's directory (default: the reference RTL, rtl_model/hdl).
    #[arg(long, value_name = "DIR")]
    hdl: Option<PathBuf>,
    /// The design's top module.
    #[arg(long, value_name = "NAME", default_value = "cde_decoder")]
    top: String,
    /// Measure simulation speed instead, side by side in this run: the Verilated RTL (untraced and
    /// with its VCD) and the cycle model (untraced and with its VCD), downstream always ready. The
    /// VCDs go to DIR.
    #[arg(long, value_name = "DIR")]
    speed: Option<PathBuf>,
    /// Give up after N cycles (a divergence: the model did not finish).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    max_cycles: Option<u64>,
}

/// `--json`: the keys are a public interface.
#[derive(Serialize)]
struct Report {
    cycles: u64,
    divergences: u64,
    first_divergence: Option<FirstDivergence>,
    rtl_cycles_per_s: f64,
    model_cycles_per_s: f64,
    done: bool,
    error_code: u8,
    probes_compared: usize,
    probes_missing: Vec<&'static str>,
    bug: Option<u32>,
    seed: Option<u64>,
    waveforms: Vec<String>,
}

#[derive(Serialize)]
struct FirstDivergence {
    cycle: u64,
    signal: String,
    rtl: u64,
    model: u64,
    command: Option<u64>,
    opcode: Option<&'static str>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if a.list_bugs {
        for b in bugs::BUGS {
            say!("{:>2}  {:<14} {}", b.number, b.module, b.what);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let Some(input) = a.input.clone() else { bail!("no input stream") };
    if let Some(n) = a.bug {
        if bugs::bug(n).is_none() {
            bail!("there is no bug {n} in the zoo (cde cosim --list-bugs)");
        }
    }
    let cfg = load_config(a.config.as_deref())?;
    let bytes = read_stream_lenient(&input)?;
    let spec = DesignSpec {
        hdl_dir: a.hdl.clone().unwrap_or_else(cosim::verilate::default_hdl_dir),
        top: a.top.clone(),
        bug: a.bug,
        // A design with a bug of the zoo runs until its first divergence, usually early: build it
        // quickly (the C++ unoptimised).
        quick: a.bug.is_some(),
        ..Default::default()
    };
    let lib = with_spinner(format!("building {} with Verilator", spec.top), || cosim::build(&spec, &cfg))
        .map_err(|e| cannot("build", &spec.hdl_dir, e))?;
    if let Some(dir) = &a.speed {
        let rows = with_spinner(format!("measuring simulation speed on {}", input.display()), || {
            cosim::speed::measure(&spec, &cfg, &bytes, dir)
        })
        .map_err(|e| cannot("measure", &input, e))?;
        if a.json {
            say!("{}", serde_json::to_string_pretty(&rows)?);
        } else {
            say!("| simulator | cycles | seconds | M cycles/s | VCD bytes |");
            say!("|---|---:|---:|---:|---:|");
            for r in &rows {
                let vcd = r.vcd_bytes.map_or("-".to_string(), |b| b.to_string());
                say!("| {} | {} | {:.3} | {:.3} | {vcd} |", r.what, r.cycles, r.seconds, r.cycles_per_s / 1e6);
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let mut design = cosim::Design::load(&lib, &spec.top).map_err(|e| cannot("load", &spec.hdl_dir, e))?;
    let stim = a.seed.map_or(Stimulus::ALWAYS_READY, Stimulus::random);
    let opts = CosimOptions {
        max_cycles: a.max_cycles.unwrap_or(1 << 34),
        window: if a.vcd_on_fail.is_some() { 200 } else { 0 },
    };
    let res = with_spinner(format!("co-simulating {}", input.display()), || {
        cosim::run(&mut design, &cfg, &bytes, &stim, &opts)
    });
    let mut waveforms = Vec::new();
    if let (Some(dir), Some(_)) = (&a.vcd_on_fail, &res.first_divergence) {
        let format = if a.fst { WaveFormat::Fst } else { WaveFormat::Vcd };
        waveforms = cosim::wave::write_failure_as(dir, &res, &design.probe_names(), format)?
            .into_iter()
            .map(|p| p.display().to_string())
            .collect();
    }
    let fd = res.first_divergence.as_ref();
    if a.json {
        let r = Report {
            cycles: res.cycles,
            divergences: res.divergences,
            first_divergence: fd.map(|d| FirstDivergence {
                cycle: d.cycle,
                signal: d.signal.clone(),
                rtl: d.rtl,
                model: d.model,
                command: d.command.map(|c| c.0),
                opcode: d.command.map(|c| c.1),
            }),
            rtl_cycles_per_s: res.rtl_cycles_per_s(),
            model_cycles_per_s: res.model_cycles_per_s(),
            done: res.done,
            error_code: res.error_code,
            probes_compared: res.probes_compared,
            probes_missing: res.probes_missing.clone(),
            bug: a.bug,
            seed: a.seed,
            waveforms,
        };
        say!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        let end = if res.divergences > 0 {
            "stopped after the first divergence".to_string()
        } else if res.done {
            "done".to_string()
        } else {
            format!("both stopped with error code {}", res.error_code)
        };
        say!(
            "{}: {} cycles in lock-step ({end}), {} probes compared{}; RTL {:.3} M cycles/s, model {:.3} M cycles/s",
            input.display(),
            res.cycles,
            res.probes_compared,
            if res.probes_missing.is_empty() {
                String::new()
            } else {
                format!(
                    " ({} missing in the design, skipped: {})",
                    res.probes_missing.len(),
                    res.probes_missing.join(", ")
                )
            },
            res.rtl_cycles_per_s() / 1e6,
            res.model_cycles_per_s() / 1e6
        );
        match fd {
            None => say!("0 divergences"),
            Some(d) => {
                let cmd = d
                    .command
                    .map_or(String::new(), |(i, op)| format!(" while command {i} ({op}) is at the head of the queue"));
                say!(
                    "first divergence at cycle {}: {} is {:#x} in the RTL, {:#x} in the model{cmd}",
                    d.cycle,
                    d.signal,
                    d.rtl,
                    d.model
                );
                for w in &waveforms {
                    say!("wrote {w}");
                }
            }
        }
    }
    Ok(if res.divergences == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
