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
use testbench::scoreboard::{verify_bounded, Golden, GoldenEnd, Mismatch, Stimulus};

use crate::output::write_bytes_atomic;
use crate::{cannot, say};

/// Cycles of waveform kept before and after a mismatch.
const VCD_BEFORE: u64 = 400;
const VCD_AFTER: u64 = 40;

pub fn load_config(config: Option<&Path>) -> Result<rtl_model::Config> {
    Ok(match config {
        Some(p) => {
            let text = crate::input::read_text(p, crate::input::MAX_CONFIG_BYTES).map_err(|e| cannot("read", p, e))?;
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
    crate::wave::write_vcd_files(cfg, bytes, stim, Some((from, to)), None, &vcd, Some(&dir.join(format!("{name}.gtkw"))))?;
    Ok(vcd)
}

/// `cde verify`'s options besides the input and the configuration.
pub struct VerifyArgs {
    pub seed: Option<u64>,
    pub coverage: bool,
    pub vcd_on_fail: Option<PathBuf>,
    pub json: bool,
    /// The error code both decoders must reject the stream with.
    pub expect_error: Option<String>,
    pub max_cycles: Option<u64>,
    pub verbose: bool,
    pub fault: Option<usize>,
}

/// The golden decoder's reason for rejecting a stream, if it does.
fn golden_rejects(g: &Golden) -> Option<&str> {
    match &g.end {
        GoldenEnd::Decoded => None,
        GoldenEnd::Rejected(m) | GoldenEnd::Integrity(m) => Some(m),
        GoldenEnd::Command { message, .. } => Some(message),
    }
}

/// Runs the model against the golden decoder. The verdict: PASS when both decode the stream alike;
/// when both reject it, a failure ("both reject: REASON") unless `--expect-error` names that code.
/// Failures are one line on stderr; `--verbose` adds the details on stdout, `--json` prints them all.
pub fn cmd_verify(input: &Path, config: Option<&Path>, a: &VerifyArgs) -> Result<ExitCode> {
    if let Some(code) = &a.expect_error {
        if !testbench::vcd_out::ERRORS.iter().skip(1).any(|e| e.name() == code) {
            let names: Vec<&str> = testbench::vcd_out::ERRORS.iter().skip(1).map(|e| e.name()).collect();
            anyhow::bail!("--expect-error {code}: not an error code (one of {})", names.join(", "));
        }
    }
    let stim = match a.seed {
        Some(s) => Stimulus::random(s),
        None => Stimulus::ALWAYS_READY,
    };
    let stem = input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "stream".into());
    let fail_name = format!("{stem}-seed{}", stim.seed);
    let fail_files: Vec<PathBuf> = match &a.vcd_on_fail {
        Some(dir) => {
            let gtkw = dir.join(format!("{fail_name}.gtkw"));
            let mut v = vec![dir.join(format!("{fail_name}.vcd")), gtkw.clone()];
            v.extend(crate::wave::filter_paths(&gtkw));
            v
        }
        None => Vec::new(),
    };
    let outs: Vec<(Option<&Path>, &str)> = fail_files.iter().map(|p| (Some(p.as_path()), "a --vcd-on-fail output")).collect();
    crate::check_paths(&[(Some(input), "the input"), (config, "the --config file")], &outs, &[])?;
    let cfg = load_config(config)?;
    let bytes = crate::read_stream_lenient(input)?;
    let mut g = Golden::decode(&bytes);
    if let Some(n) = a.fault {
        let count = g.live.len();
        let t = g.live.get_mut(n).ok_or_else(|| anyhow::anyhow!("--inject-golden-fault {n}: the stream has {count} live triangles"))?;
        t.v.swap(0, 1);
    }
    let max_cycles = a.max_cycles.unwrap_or(u64::MAX);
    let mut prog = crate::progress::SimProgress::new(format!("verifying {}", input.display()));
    let v = verify_bounded(&cfg, &bytes, &g, &stim, false, max_cycles, &mut |c| prog.tick(c, 0))
        .map_err(|e| cannot("read", config.unwrap_or(input), e))?;
    prog.finish();
    let replay = format!(
        "cde verify {}{}{}",
        input.display(),
        config.map(|c| format!(" --config {}", c.display())).unwrap_or_default(),
        a.seed.map(|s| format!(" --seed {s}")).unwrap_or_default()
    );
    let unfinished = v.mismatch.is_none() && !v.done && v.error.is_none();
    // Both decoders reject the stream alike (the scoreboard saw the model fail where the golden did).
    let rejection = match (&v.mismatch, v.error, golden_rejects(&g)) {
        (None, Some(e), Some(reason)) => Some((e, reason)),
        _ => None,
    };
    let expected_rejection = matches!((&rejection, &a.expect_error), (Some((e, _)), Some(code)) if e.code.name() == code);
    // The one-line verdict of a failure.
    let failure: Option<String> = if let Some(m) = &v.mismatch {
        Some(format!("FAIL (seed {}): {m}", stim.seed))
    } else if unfinished {
        Some(format!("stopped at --max-cycles {max_cycles} before the stream ended"))
    } else if let Some((e, reason)) = &rejection {
        let what = format!("both reject: {reason} ({} at cycle {})", e.code.name(), e.cycle.0);
        match &a.expect_error {
            Some(code) if code == e.code.name() => None,
            Some(code) => Some(format!("expected error {code}, but {what}")),
            None => Some(what),
        }
    } else {
        a.expect_error.as_ref().map(|code| format!("expected error {code}, but both decoders accept the stream"))
    };
    let mut vcd = None;
    if let (Some(m), Some(dir)) = (&v.mismatch, &a.vcd_on_fail) {
        vcd = Some(write_failure_vcd(dir, &fail_name, &cfg, &bytes, &stim, m)?);
    }
    if a.json {
        let o = serde_json::json!({
            "pass": failure.is_none(),
            "scoreboard_pass": v.passed(),
            "both_reject": rejection.is_some(),
            "expected_error": a.expect_error,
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
        match (&failure, &rejection) {
            (None, Some((e, _))) if expected_rejection => say!(
                "verify {}: PASS: both reject as expected: {} at cycle {}, seed {}",
                input.display(),
                e.code.name(),
                e.cycle.0,
                stim.seed
            ),
            (None, _) => say!(
                "verify {}: PASS: {} triangles, {} suppressed, {} cycles, checksum {:#010x}, seed {}",
                input.display(),
                v.triangles,
                v.perf.suppressed,
                v.perf.cycles,
                v.checksum,
                stim.seed
            ),
            (Some(_), _) if a.verbose => {
                say!("verify {}: FAIL (seed {})", input.display(), stim.seed);
                if let Some(m) = &v.mismatch {
                    say!("  first mismatch: {m}");
                }
                say!("  replay: {replay}");
                if let Some(p) = &vcd {
                    say!("  waveform: {} (gtkwave {})", p.display(), p.with_extension("gtkw").display());
                }
            }
            _ => {}
        }
        if a.coverage {
            say!("{}", v.coverage.table());
        }
    }
    match failure {
        None => Ok(ExitCode::SUCCESS),
        Some(f) => {
            let wave = vcd.as_ref().map(|p| format!("; waveform {}", p.display())).unwrap_or_default();
            eprintln!("cde: verify {}: {f}{wave}", input.display());
            Ok(ExitCode::FAILURE)
        }
    }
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
        let text = crate::input::read_text(path, crate::input::MAX_CONFIG_BYTES).map_err(|e| cannot("read", path, e))?;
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
    let bytes = crate::read_stream_lenient(input)?;
    let v = testbench::vectors::vectors(&bytes, &cfg).map_err(|e| cannot("make vectors of", input, e))?;
    let paths: Vec<PathBuf> = v.files.iter().map(|(name, _)| out.join(name)).collect();
    let outs: Vec<(Option<&Path>, &str)> = paths.iter().map(|p| (Some(p.as_path()), "a vectors output")).collect();
    crate::check_paths(&[(Some(input), "the input"), (config, "the --config file")], &outs, &[])?;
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
