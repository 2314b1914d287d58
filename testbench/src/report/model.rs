//! The report's section 5: the cycle model on every mesh and shipped configuration, stall cycles by
//! cause, and the model's speed.

use anyhow::{anyhow, Result};
use std::path::Path;

use crate::files::{cannot, read_text};
use crate::input::MAX_CONFIG_BYTES;
use crate::progress::with_spinner;
use crate::report::compression::best_of;

/// The configurations of `traces/configs` the report runs.
pub const CONFIGS: [&str; 4] = ["default", "small_frontier", "slow_memory", "narrow_bus"];

/// One run: a mesh's plain stream on one configuration, downstream always ready, untraced.
pub struct SimRow {
    pub mesh: String,
    pub config: &'static str,
    pub perf: rtl_model::Perf,
    /// `done`, or the error register's code with a word on why.
    pub outcome: String,
}

/// All runs, and the untraced speed on dragon_vrip with default.ron (cycles, best seconds of 5).
pub struct ModelTable {
    pub rows: Vec<SimRow>,
    pub speed: Option<(u64, f64)>,
    /// `cde sim` writing every probe of dragon_vrip's version 1 run as VCD, then as FST.
    pub traced: Option<Traced>,
}

/// One traced run of `cde sim STREAM --vcd OUT --json` and one of `--fst OUT --json`: what the
/// command printed as `sim_cycles_per_s`, its wall time (the file written and closed), and the file.
#[derive(Clone, Debug)]
pub struct Traced {
    pub cycles: u64,
    pub vcd_cycles_per_s: f64,
    pub vcd_seconds: f64,
    pub vcd_bytes: u64,
    pub fst_cycles_per_s: f64,
    pub fst_seconds: f64,
    pub fst_bytes: u64,
}

/// Runs `cde sim` on `stream` twice, writing the VCD and then the FST into `tmp` (each removed after).
pub fn traced(cde: &Path, stream: &[u8], tmp: &Path) -> Result<Traced> {
    let bft = tmp.join("traced.bft");
    std::fs::write(&bft, stream).map_err(|e| cannot("write", &bft, e))?;
    let run = |flag: &str, out: &Path| -> Result<(u64, f64, f64, u64)> {
        let t = std::time::Instant::now();
        let o = std::process::Command::new(cde)
            .arg("sim")
            .arg(&bft)
            .arg(flag)
            .arg(out)
            .arg("--json")
            .output()
            .map_err(|e| cannot("run", cde, e))?;
        let secs = t.elapsed().as_secs_f64();
        if !o.status.success() {
            anyhow::bail!("cde sim {flag} failed: {}", String::from_utf8_lossy(&o.stderr).trim());
        }
        let v: serde_json::Value = serde_json::from_slice(&o.stdout)?;
        let cycles = v["cycles"].as_u64().ok_or_else(|| anyhow!("cde sim --json: no cycles"))?;
        let speed = v["sim_cycles_per_s"].as_f64().ok_or_else(|| anyhow!("cde sim --json: no sim_cycles_per_s"))?;
        let bytes = std::fs::metadata(out).map_err(|e| cannot("read", out, e))?.len();
        let _ = std::fs::remove_file(out);
        Ok((cycles, speed, secs, bytes))
    };
    let (vcd_out, fst_out) = (tmp.join("traced.vcd"), tmp.join("traced.fst"));
    let (cycles, vcd_cycles_per_s, vcd_seconds, vcd_bytes) =
        with_spinner("cde sim --vcd on dragon_vrip".to_string(), || run("--vcd", &vcd_out))?;
    let (fst_cycles, fst_cycles_per_s, fst_seconds, fst_bytes) =
        with_spinner("cde sim --fst on dragon_vrip".to_string(), || run("--fst", &fst_out))?;
    if fst_cycles != cycles {
        anyhow::bail!("the VCD run took {cycles} cycles, the FST run {fst_cycles}");
    }
    let _ = std::fs::remove_file(&bft);
    Ok(Traced { cycles, vcd_cycles_per_s, vcd_seconds, vcd_bytes, fst_cycles_per_s, fst_seconds, fst_bytes })
}

/// Runs every (mesh, config) pair; `streams` holds (name, stream bytes).
pub fn measure<'a>(streams: impl IntoIterator<Item = (&'a str, &'a [u8])>, cfg_dir: &Path) -> Result<ModelTable> {
    let mut rows = Vec::new();
    let mut speed = None;
    for (name, bytes) in streams {
        for c in CONFIGS {
            let p = cfg_dir.join(format!("{c}.ron"));
            let text = read_text(&p, MAX_CONFIG_BYTES)?;
            let cfg = rtl_model::Config::from_ron(&text).map_err(|e| cannot("read", &p, e))?;
            let reps = if c == "default" { 5 } else { 1 };
            let (t, r) = with_spinner(format!("simulating {name} on {c}"), || {
                best_of(reps, || rtl_model::simulate(&cfg, bytes, false))
            });
            let r = r.map_err(|e| anyhow!("{c}: {e}"))?;
            if c == "default" && name == "dragon_vrip" {
                speed = Some((r.perf.cycles, t));
            }
            let outcome = match r.error {
                None => "done".to_string(),
                Some(e) => {
                    let why = if e.code == rtl_model::ErrorCode::FrontierOverflow {
                        "frontier deeper than the RAM"
                    } else {
                        "error"
                    };
                    format!("{} ({why})", e.code.name())
                }
            };
            rows.push(SimRow { mesh: name.to_string(), config: c, perf: r.perf, outcome });
        }
    }
    Ok(ModelTable { rows, speed, traced: None })
}

/// The synthesis records in `dir` (`CONFIG.json` as `synth.sh --json` writes them), sorted by name;
/// a file that does not parse is left out with a note on stderr (the report still runs).
pub fn fpga_records(dir: &Path) -> Vec<(String, serde_json::Value)> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else { return out };
    for e in rd.flatten() {
        let p = e.path();
        if p.extension().and_then(|x| x.to_str()) != Some("json") {
            continue;
        }
        let Some(name) = p.file_stem().and_then(|x| x.to_str()).map(str::to_string) else { continue };
        match read_text(&p, MAX_CONFIG_BYTES)
            .map_err(|e| e.to_string())
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).map_err(|e| e.to_string()))
        {
            Ok(v) => out.push((name, v)),
            Err(why) => eprintln!("cde report: leaving out {}: {why}", p.display()),
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}
