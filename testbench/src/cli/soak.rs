//! `cde soak`: random meshes x random edit scripts x random configs x random back-pressure for a
//! time, each run scored against the golden decoder ([`testbench::soak`]); a failure replays from its
//! seed.

use anyhow::{Context as _, Result};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use testbench::coverage::{bin_names, Coverage};
use testbench::wave::write_failure_vcd;

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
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
    /// Also run every soak run on the Verilated RTL in lock-step with the model (`cde cosim`). For
    /// it, run `seed` takes configuration `seed mod N` of a fixed pool of `--cosim-configs` (N)
    /// random configurations (each is a Verilator build), so a seed replays on its own.
    #[arg(long)]
    cosim: bool,
    /// Random configurations in the co-simulation pool.
    #[arg(long, value_name = "N", default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=64))]
    cosim_configs: u64,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (seconds, runs) = (a.seconds, a.runs);
    let base = a.seed.unwrap_or_else(|| {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(1)
    });
    say!("soak: base seed {base}, {seconds} s{}", runs.map(|r| format!(", at most {r} runs")).unwrap_or_default());
    let t0 = Instant::now();
    let limit = Duration::from_secs(seconds);
    let (mut n, mut tris, mut cycles, mut edits, mut failures) = (0u64, 0u64, 0u64, 0u64, 0u64);
    let mut cov = Coverage::default();
    let mut pool = a.cosim.then(|| testbench::cosim::Pool::new(Default::default()));
    let pool_configs: Vec<rtl_model::Config> =
        (0..a.cosim_configs).map(|k| testbench::stimulus::random_config(0xc051_0000 + k, 256)).collect();
    let (mut cosim_runs, mut cosim_cycles) = (0u64, 0u64);
    while t0.elapsed() < limit && runs.is_none_or(|r| n < r) {
        let s = base.wrapping_add(n);
        n += 1;
        let (mut run, v) = match testbench::soak::soak_one(s) {
            Ok(x) => x,
            Err(e) => {
                failures += 1;
                say!("run seed {s}: could not build the run: {e}");
                continue;
            }
        };
        tris += v.triangles;
        cycles += v.perf.cycles;
        edits += run.edits.len() as u64;
        cov.merge(&v.coverage);
        if let Some(pool) = pool.as_mut() {
            run.config = pool_configs[(s % pool_configs.len() as u64) as usize].clone();
            let w = testbench::cosim::workloads::Workload {
                name: format!("seed {s}"),
                config_name: String::new(),
                config: run.config.clone(),
                stream: run.stream.clone(),
                stimulus: run.stimulus,
            };
            let r = pool.run(&w, &Default::default()).map_err(|e| anyhow::anyhow!("cosim: {e}"))?;
            cosim_runs += 1;
            cosim_cycles += r.cycles;
            if let Some(d) = &r.first_divergence {
                failures += 1;
                say!("FAIL cosim seed {s}: {} size {}, {} edits: {d}", run.generator, run.size, run.edits.len());
                say!("  replay: cde soak --seconds 60 --runs 1 --cosim --seed {s} --cosim-configs {}", a.cosim_configs);
            }
        }
        if let Some(m) = &v.mismatch {
            failures += 1;
            say!(
                "FAIL run seed {s}: {} size {}, {} edits, status bits {}, format version {}: {m}",
                run.generator,
                run.size,
                run.edits.len(),
                run.status_bits,
                run.format_version
            );
            say!("  replay: cde soak --seconds 60 --runs 1 --seed {s}");
            if let Some(dir) = &a.vcd_on_fail {
                let p = write_failure_vcd(dir, &format!("soak-{s}"), &run.config, &run.stream, &run.stimulus, m)
                    .context("writing the failure's waveform")?;
                say!("  waveform: {}", p.display());
            }
        }
    }
    if a.cosim {
        say!("cosim: {cosim_runs} runs in lock-step on {} configurations, {cosim_cycles} cycles", pool_configs.len());
    }
    let hit = bin_names().iter().filter(|b| cov.bins.contains_key(*b)).count();
    say!(
        "soak: {n} runs in {:.1} s, {failures} failed; {tris} triangles, {cycles} cycles, {edits} edits; {hit} of {} coverage bins",
        t0.elapsed().as_secs_f64(),
        bin_names().len()
    );
    Ok(if failures == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
