//! `cde verify`: the cycle model on a stream against the golden decoder, event by event. The scoring
//! is the library's ([`testbench::scoreboard`]); this file reads the files, decides the verdict,
//! prints, and writes the waveform of a failure.

use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use rtl_model::ErrorInfo;
use testbench::files::{cannot, check_paths, load_config, read_stream_lenient};
use testbench::golden::{Golden, GoldenEnd};
use testbench::progress::SimProgress;
use testbench::scoreboard::{verify_bounded, Verdict};
use testbench::stimulus::Stimulus;
use testbench::wave::{failure_paths, write_failure_vcd};

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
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
}

/// The golden decoder's reason for rejecting a stream, if it does.
fn golden_rejects(g: &Golden) -> Option<&str> {
    match &g.end {
        GoldenEnd::Decoded => None,
        GoldenEnd::Rejected(m) | GoldenEnd::Integrity(m) => Some(m),
        GoldenEnd::Command { message, .. } | GoldenEnd::Vertex { message, .. } => Some(message),
    }
}

/// The outcome of a run, as the verdict sees it.
struct Outcome<'a> {
    /// Both decoders reject the stream alike: the model's error and the golden decoder's reason.
    rejection: Option<(ErrorInfo, &'a str)>,
    /// That rejection is the one `--expect-error` names.
    expected_rejection: bool,
    /// The one-line verdict of a failure (None: PASS).
    failure: Option<String>,
}

/// The verdict: PASS when both decode the stream alike; when both reject it, a failure ("both
/// reject: REASON") unless `--expect-error` names that code.
fn outcome<'a>(a: &Args, v: &Verdict, g: &'a Golden, stim: &Stimulus, max_cycles: u64) -> Outcome<'a> {
    let unfinished = v.mismatch.is_none() && !v.done && v.error.is_none();
    let rejection = match (&v.mismatch, v.error, golden_rejects(g)) {
        (None, Some(e), Some(reason)) => Some((e, reason)),
        _ => None,
    };
    let expected_rejection =
        matches!((&rejection, &a.expect_error), (Some((e, _)), Some(code)) if e.code.name() == code);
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
    Outcome { rejection, expected_rejection, failure }
}

/// Runs the model against the golden decoder. Failures are one line on stderr; `--verbose` adds the
/// details on stdout, `--json` prints them all.
pub fn run(a: Args) -> Result<ExitCode> {
    let (input, config) = (a.input.as_path(), a.config.as_deref());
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
    let fail_files: Vec<PathBuf> =
        a.vcd_on_fail.as_deref().map(|dir| failure_paths(dir, &fail_name)).unwrap_or_default();
    let outs: Vec<(Option<&Path>, &str)> =
        fail_files.iter().map(|p| (Some(p.as_path()), "a --vcd-on-fail output")).collect();
    check_paths(&[(Some(input), "the input"), (config, "the --config file")], &outs, &[])?;
    let cfg = load_config(config)?;
    let bytes = read_stream_lenient(input)?;
    let mut g = Golden::decode(&bytes);
    if let Some(n) = a.inject_golden_fault {
        let count = g.live.len();
        let t = g
            .live
            .get_mut(n)
            .ok_or_else(|| anyhow::anyhow!("--inject-golden-fault {n}: the stream has {count} live triangles"))?;
        t.v.swap(0, 1);
    }
    let max_cycles = a.max_cycles.unwrap_or(u64::MAX);
    let mut prog = SimProgress::new(format!("verifying {}", input.display()));
    let v = verify_bounded(&cfg, &bytes, &g, &stim, false, max_cycles, &mut |c, n| prog.tick(c, n))
        .map_err(|e| cannot("read", config.unwrap_or(input), e))?;
    prog.finish();
    let replay = format!(
        "cde verify {}{}{}",
        input.display(),
        config.map(|c| format!(" --config {}", c.display())).unwrap_or_default(),
        a.seed.map(|s| format!(" --seed {s}")).unwrap_or_default()
    );
    let o = outcome(&a, &v, &g, &stim, max_cycles);
    let mut vcd = None;
    if let (Some(m), Some(dir)) = (&v.mismatch, &a.vcd_on_fail) {
        vcd = Some(write_failure_vcd(dir, &fail_name, &cfg, &bytes, &stim, m)?);
    }
    if a.json {
        print_json(&a, &v, &o, &stim, vcd.as_deref(), &replay)?;
    } else {
        print_text(&a, &v, &o, &stim, vcd.as_deref(), &replay);
    }
    match o.failure {
        None => Ok(ExitCode::SUCCESS),
        Some(f) => {
            let wave = vcd.as_ref().map(|p| format!("; waveform {}", p.display())).unwrap_or_default();
            eprintln!("cde: verify {}: {f}{wave}", input.display());
            Ok(ExitCode::FAILURE)
        }
    }
}

fn print_json(a: &Args, v: &Verdict, o: &Outcome, stim: &Stimulus, vcd: Option<&Path>, replay: &str) -> Result<()> {
    let j = serde_json::json!({
        "pass": o.failure.is_none(),
        "scoreboard_pass": v.passed(),
        "both_reject": o.rejection.is_some(),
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
        "vcd": vcd.map(|p| p.display().to_string()),
        "replay": replay,
    });
    say!("{}", serde_json::to_string_pretty(&j)?);
    Ok(())
}

fn print_text(a: &Args, v: &Verdict, o: &Outcome, stim: &Stimulus, vcd: Option<&Path>, replay: &str) {
    let input = a.input.display();
    match (&o.failure, &o.rejection) {
        (None, Some((e, _))) if o.expected_rejection => {
            say!(
                "verify {input}: PASS: both reject as expected: {} at cycle {}, seed {}",
                e.code.name(),
                e.cycle.0,
                stim.seed
            )
        }
        (None, _) => say!(
            "verify {input}: PASS: {} triangles, {} suppressed, {} cycles, checksum {:#010x}, seed {}",
            v.triangles,
            v.perf.suppressed,
            v.perf.cycles,
            v.checksum,
            stim.seed
        ),
        (Some(_), _) if a.verbose => {
            say!("verify {input}: FAIL (seed {})", stim.seed);
            if let Some(m) = &v.mismatch {
                say!("  first mismatch: {m}");
            }
            say!("  replay: {replay}");
            if let Some(p) = vcd {
                say!("  waveform: {} (gtkwave {})", p.display(), p.with_extension("gtkw").display());
            }
        }
        _ => {}
    }
    if a.coverage {
        say!("{}", v.coverage.table());
    }
}
