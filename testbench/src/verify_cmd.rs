//! `cde verify`, `cde regress` and `cde soak`: the model against the golden decoder, from the command
//! line. The scoring itself is in the library (scoreboard, regress, soak); this module reads files,
//! prints, and writes the VCD of a failure.

use anyhow::{Context as _, Result};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use testbench::coverage::Coverage;
use testbench::regress::{case_files, diff, run_case, Case};
use testbench::scoreboard::{verify, Golden, Mismatch, Stimulus};

use crate::output::write_bytes_atomic;
use crate::{cannot, say};

/// Cycles of waveform kept before and after a mismatch.
const VCD_BEFORE: u64 = 400;
const VCD_AFTER: u64 = 40;

pub fn load_config(config: Option<&Path>) -> Result<rtl_model::Config> {
    Ok(match config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| cannot("read", p, e))?;
            rtl_model::Config::from_ron(&text).map_err(|e| cannot("read", p, e))?
        }
        None => rtl_model::Config::default(),
    })
}

/// Writes `DIR/NAME.vcd` and `DIR/NAME.gtkw` around a mismatch, replaying the run.
fn write_failure_vcd(dir: &Path, name: &str, cfg: &rtl_model::Config, bytes: &[u8], stim: &Stimulus, m: &Mismatch) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|e| cannot("create", dir, e))?;
    let vcd = dir.join(format!("{name}.vcd"));
    let from = m.cycle.saturating_sub(VCD_BEFORE);
    let to = m.cycle + VCD_AFTER;
    crate::wave::write_vcd_files(cfg, bytes, stim, Some((from, to)), &vcd, Some(&dir.join(format!("{name}.gtkw"))))?;
    Ok(vcd)
}

pub fn cmd_verify(
    input: &Path,
    config: Option<&Path>,
    seed: Option<u64>,
    coverage: bool,
    vcd_on_fail: Option<&Path>,
    json: bool,
    fault: Option<usize>,
) -> Result<ExitCode> {
    let cfg = load_config(config)?;
    let bytes = crate::progress::read_file(input).map_err(|e| cannot("read", input, e))?;
    let stim = match seed {
        Some(s) => Stimulus::random(s),
        None => Stimulus::ALWAYS_READY,
    };
    let mut g = Golden::decode(&bytes);
    if let Some(n) = fault {
        let count = g.live.len();
        let t = g.live.get_mut(n).ok_or_else(|| anyhow::anyhow!("--inject-golden-fault {n}: the stream has {count} live triangles"))?;
        t.v.swap(0, 1);
    }
    let v = verify(&cfg, &bytes, &g, &stim, false).map_err(|e| cannot("read", config.unwrap_or(input), e))?;
    let replay = format!(
        "cde verify {}{}{}",
        input.display(),
        config.map(|c| format!(" --config {}", c.display())).unwrap_or_default(),
        seed.map(|s| format!(" --seed {s}")).unwrap_or_default()
    );
    let mut vcd = None;
    if let (Some(m), Some(dir)) = (&v.mismatch, vcd_on_fail) {
        let stem = input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "stream".into());
        vcd = Some(write_failure_vcd(dir, &format!("{stem}-seed{}", stim.seed), &cfg, &bytes, &stim, m)?);
    }
    if json {
        let o = serde_json::json!({
            "pass": v.passed(),
            "seed": stim.seed,
            "stimulus": stim,
            "cycles": v.perf.cycles,
            "triangles": v.triangles,
            "suppressed": v.perf.suppressed,
            "checksum": v.checksum,
            "outcome": v.error.map(|e| e.code.name()).unwrap_or(if v.done { "done" } else { "stopped" }),
            "mismatch": v.mismatch,
            "coverage": v.coverage.bins,
            "vcd": vcd.as_ref().map(|p| p.display().to_string()),
            "replay": replay,
        });
        say!("{}", serde_json::to_string_pretty(&o)?);
    } else {
        match &v.mismatch {
            None => say!(
                "verify {}: PASS: {} triangles, {} suppressed, {} cycles, checksum {:#010x}, seed {}",
                input.display(),
                v.triangles,
                v.perf.suppressed,
                v.perf.cycles,
                v.checksum,
                stim.seed
            ),
            Some(m) => {
                say!("verify {}: FAIL (seed {})", input.display(), stim.seed);
                say!("  first mismatch: {m}");
                say!("  replay: {replay}");
                if let Some(p) = &vcd {
                    say!("  waveform: {} (gtkwave {})", p.display(), p.with_extension("gtkw").display());
                }
            }
        }
        if coverage {
            say!("{}", v.coverage.table());
        }
    }
    Ok(if v.passed() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

fn configs_dir_for(cases: &Path) -> PathBuf {
    // traces/cases -> traces/configs
    let parent = cases.parent().unwrap_or(Path::new("."));
    let c = parent.join("configs");
    if c.is_dir() {
        c
    } else {
        cases.join("configs")
    }
}

pub fn cmd_regress(dir: &Path, bless: bool, coverage: bool) -> Result<ExitCode> {
    let configs = configs_dir_for(dir);
    let files = case_files(dir)?;
    if files.is_empty() {
        anyhow::bail!("no regression cases (*.ron) in {}", dir.display());
    }
    let mut failed = 0;
    let mut total = Coverage::default();
    for path in &files {
        let text = std::fs::read_to_string(path).map_err(|e| cannot("read", path, e))?;
        let case = Case::parse(path, &text)?;
        let out = run_case(path, &case, &configs)?;
        total.merge(&out.verdict.coverage);
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        if bless {
            let blessed = Case { expect: Some(out.got.clone()), ..case.clone() };
            if blessed != case {
                write_bytes_atomic(path, blessed.to_ron().as_bytes()).map_err(|e| cannot("write", path, e))?;
                say!("blessed {name}: {} {}, {} cycles", out.got.scoreboard, out.got.outcome, out.got.cycles);
            } else {
                say!("unchanged {name}");
            }
            continue;
        }
        let problems = match &case.expect {
            None => vec!["no expectations recorded (run `cde regress --bless`)".to_string()],
            Some(want) => diff(want, &out.got),
        };
        if problems.is_empty() {
            say!("ok    {name}: {} {}, {} triangles, {} cycles", out.got.scoreboard, out.got.outcome, out.got.triangles, out.got.cycles);
        } else {
            failed += 1;
            say!("FAIL  {name}");
            for p in problems {
                say!("      {p}");
            }
        }
    }
    if coverage || !bless {
        let missing = total.missing();
        if coverage {
            say!("{}", total.table());
        } else if !missing.is_empty() {
            say!("coverage bins not hit by the suite: {}", missing.join(", "));
        }
    }
    if bless {
        return Ok(ExitCode::SUCCESS);
    }
    say!("{} of {} cases passed", files.len() - failed, files.len());
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

pub fn cmd_soak(seconds: u64, seed: Option<u64>, runs: Option<u64>, vcd_on_fail: Option<&Path>) -> Result<ExitCode> {
    let base = seed.unwrap_or_else(|| {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(1)
    });
    say!("soak: base seed {base}, {seconds} s{}", runs.map(|r| format!(", at most {r} runs")).unwrap_or_default());
    let t0 = Instant::now();
    let limit = Duration::from_secs(seconds);
    let (mut n, mut tris, mut cycles, mut edits, mut failures) = (0u64, 0u64, 0u64, 0u64, 0u64);
    let mut cov = Coverage::default();
    while t0.elapsed() < limit && runs.is_none_or(|r| n < r) {
        let s = base.wrapping_add(n);
        n += 1;
        let (run, v) = match testbench::soak::soak_one(s) {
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
        if let Some(m) = &v.mismatch {
            failures += 1;
            say!(
                "FAIL run seed {s}: {} size {}, {} edits, status bits {}: {m}",
                run.generator,
                run.size,
                run.edits.len(),
                run.status_bits
            );
            say!("  replay: cde soak --seconds 60 --runs 1 --seed {s}");
            if let Some(dir) = vcd_on_fail {
                let p = write_failure_vcd(dir, &format!("soak-{s}"), &run.config, &run.stream, &run.stimulus, m)
                    .context("writing the failure's waveform")?;
                say!("  waveform: {}", p.display());
            }
        }
    }
    let hit = testbench::coverage::bin_names().iter().filter(|b| cov.bins.contains_key(*b)).count();
    say!(
        "soak: {n} runs in {:.1} s, {failures} failed; {tris} triangles, {cycles} cycles, {edits} edits; {hit} of {} coverage bins",
        t0.elapsed().as_secs_f64(),
        testbench::coverage::bin_names().len()
    );
    Ok(if failures == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

pub fn cmd_vectors(input: &Path, out: &Path, config: Option<&Path>) -> Result<ExitCode> {
    let cfg = load_config(config)?;
    let bytes = crate::progress::read_file(input).map_err(|e| cannot("read", input, e))?;
    let v = testbench::vectors::vectors(&bytes, &cfg).map_err(|e| cannot("make vectors of", input, e))?;
    std::fs::create_dir_all(out).map_err(|e| cannot("create", out, e))?;
    for (name, text) in &v.files {
        let p = out.join(name);
        write_bytes_atomic(&p, text.as_bytes()).map_err(|e| cannot("write", &p, e))?;
    }
    let s = v.summary;
    say!(
        "{}: {} bytes, {} triangles, {} suppressed, {} vertices, {} cycles, checksum {:08x} -> {}",
        input.display(),
        s.bytes,
        s.triangles,
        s.suppressed,
        s.vertices,
        s.cycles,
        s.checksum,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}
