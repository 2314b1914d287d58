//! The report's Figure 7 at today's scale: each editor in its own process (`cde bench-editor`) under a
//! memory cap, on dragon_vrip grown by midpoint subdivision.

use anyhow::Result;
use std::path::Path;
use std::process::Command;

use crate::progress::with_spinner;

/// Delete-vertex ops per editor and scale (random vertices, each undone): issue 12's "over 10,000
/// random vertices".
pub const OPS: &str = "10000";

/// Processes per editor and scale: the row is the one with the median mean latency. On a shared
/// machine single runs of the same binary move by up to 60% from one minute to the next (dragon_vrip
/// x1: 3.3 to 5.5 µs), which decides a target set as a ratio of two such runs.
pub const RUNS: usize = 3;

/// One editor process of Figure 7, under a memory cap.
pub struct Fig7 {
    /// Midpoint subdivision levels (x4 triangles each).
    pub level: u32,
    /// `cde`, `adjacency` or `halfedge`.
    pub editor: &'static str,
    pub triangles: Option<u64>,
    /// Peak resident bytes of the process (VmHWM).
    pub peak: Option<u64>,
    /// The editor's counted data bytes.
    pub data: Option<u64>,
    pub mean_us: Option<f64>,
    pub p99_us: Option<f64>,
    pub open_s: Option<f64>,
    /// Why the process gave no result (e.g. out of memory under the cap).
    pub failure: Option<String>,
}

/// Runs `cde ARGS` under `ulimit -v CAP`: its last JSON line, or why there is none.
fn run_capped(cde: &Path, args: &[String], cap_gib: u64) -> (Option<serde_json::Value>, String) {
    let exe = cde.display().to_string();
    let quoted: Vec<String> = args.iter().map(|a| format!("'{}'", a.replace('\'', "'\\''"))).collect();
    let script = format!("ulimit -v {}; exec '{}' {}", cap_gib * 1024 * 1024, exe, quoted.join(" "));
    match Command::new("bash").arg("-c").arg(&script).output() {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            match text.lines().rev().find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok()) {
                Some(v) => (Some(v), String::new()),
                None => (None, format!("no result ({})", text.trim())),
            }
        }
        Ok(o) => {
            let err = String::from_utf8_lossy(&o.stderr);
            let why = if err.contains("memory allocation")
                || err.contains("allocation failed")
                || err.contains("Cannot allocate")
            {
                format!("out of memory under the {cap_gib} GiB cap")
            } else {
                format!("{} ({})", o.status, err.lines().last().unwrap_or("").trim())
            };
            (None, why)
        }
        Err(e) => (None, format!("cannot run bash: {e}")),
    }
}

/// The run with the median mean latency of `runs` (the lower middle one of an even count), or the
/// first failure when one failed.
fn median_run(mut runs: Vec<(Option<serde_json::Value>, String)>) -> (Option<serde_json::Value>, String) {
    if let Some(i) = runs.iter().position(|(v, _)| v.is_none()) {
        return runs.swap_remove(i);
    }
    let mean = |r: &(Option<serde_json::Value>, String)| {
        r.0.as_ref().and_then(|v| v["mean_us"].as_f64()).unwrap_or(f64::INFINITY)
    };
    runs.sort_by(|a, b| mean(a).total_cmp(&mean(b)));
    let mid = (runs.len() - 1) / 2;
    runs.swap_remove(mid)
}

/// Runs the three editors on `dragon` subdivided 0..=`levels` times, each in its own capped process
/// (streams are prepared in `tmp`). `cde` is the path of the `cde` binary.
pub fn measure(cde: &Path, dragon: &Path, levels: u32, cap_gib: u64, tmp: &Path) -> Result<Vec<Fig7>> {
    let mut rows = Vec::new();
    for level in 0..=levels {
        let bft = tmp.join(format!("dragon_x{}.bft", 1u64 << (2 * level)));
        let prep = with_spinner(format!("figure 7: compressing dragon_vrip x{}", 1u64 << (2 * level)), || {
            Command::new(cde)
                .args(["bench-editor", "--prepare"])
                .arg(&bft)
                .arg("--input")
                .arg(dragon)
                .args(["--subdivide", &level.to_string()])
                .output()
        })?;
        if !prep.status.success() {
            anyhow::bail!("preparing the subdivided dragon failed: {}", String::from_utf8_lossy(&prep.stderr));
        }
        for editor in ["cde", "adjacency", "halfedge"] {
            let input = if editor == "cde" { bft.display().to_string() } else { dragon.display().to_string() };
            let args: Vec<String> = [
                "bench-editor",
                "--editor",
                editor,
                "--input",
                &input,
                "--subdivide",
                &level.to_string(),
                "--ops",
                OPS,
            ]
            .iter()
            .map(|s| s.to_string())
            .collect();
            let mut runs = Vec::new();
            for run in 1..=RUNS {
                let (v, why) = with_spinner(
                    format!(
                        "figure 7: {editor} on dragon_vrip x{} under {cap_gib} GiB (run {run} of {RUNS})",
                        1u64 << (2 * level)
                    ),
                    || run_capped(cde, &args, cap_gib),
                );
                let failed = v.is_none();
                runs.push((v, why));
                if failed {
                    break; // out of memory, say: the next runs would fail the same way
                }
            }
            let (v, why) = median_run(runs);
            let g = |k: &str| v.as_ref().and_then(|v| v[k].as_f64());
            rows.push(Fig7 {
                level,
                editor,
                triangles: v.as_ref().and_then(|v| v["triangles"].as_u64()),
                peak: v.as_ref().and_then(|v| v["peak_rss_bytes"].as_u64()),
                data: v.as_ref().and_then(|v| v["data_bytes"].as_u64()),
                mean_us: g("mean_us"),
                p99_us: g("p99_us"),
                open_s: g("open_seconds"),
                failure: v.is_none().then_some(why),
            });
        }
        let _ = std::fs::remove_file(&bft);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(mean: f64) -> (Option<serde_json::Value>, String) {
        (Some(serde_json::json!({ "mean_us": mean })), String::new())
    }

    #[test]
    fn the_row_is_the_median_run_or_the_failure() {
        let pick = |runs| median_run(runs).0.and_then(|v| v["mean_us"].as_f64());
        assert_eq!(pick(vec![run(5.5), run(3.3), run(3.9)]), Some(3.9));
        assert_eq!(pick(vec![run(3.3), run(5.5)]), Some(3.3));
        assert_eq!(pick(vec![run(4.0)]), Some(4.0));
        let (v, why) = median_run(vec![run(3.0), (None, "out of memory under the 3 GiB cap".into())]);
        assert!(v.is_none() && why.contains("out of memory"));
    }
}
