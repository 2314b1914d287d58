//! Writing a run's waveform (VCD) and its GTKWave save file to files, atomically: a whole run, a window
//! of cycles, or the cycles around a scoreboard mismatch.

use anyhow::Result;
use std::path::{Path, PathBuf};

use crate::files::cannot;
use crate::output::{write_atomic, write_bytes_atomic};
use crate::scoreboard::Mismatch;
use crate::stimulus::Stimulus;

/// Cycles of waveform kept before and after a mismatch.
const VCD_BEFORE: u64 = 400;
const VCD_AFTER: u64 = 40;

/// Runs the model on `bytes` under `stim`, writing the cycles of `window` (all when None) to `vcd`,
/// and a GTKWave save file to `gtkw` when given. Returns the run.
pub fn write_vcd_files(
    cfg: &rtl_model::Config,
    bytes: &[u8],
    stim: &Stimulus,
    window: Option<(u64, u64)>,
    max_cycles: Option<u64>,
    vcd: &Path,
    gtkw: Option<&Path>,
) -> Result<crate::vcd_out::VcdRun> {
    let mut pat = stim.pattern();
    let mut run = None;
    let mut failure = None;
    write_atomic(vcd, |w| {
        match crate::vcd_out::write_run_vcd_bounded(cfg, bytes, |_| pat.next_cycle(), window, max_cycles, w) {
            Ok(r) => run = Some(r),
            Err(e) => {
                let msg = e.to_string();
                failure = Some(e);
                return Err(std::io::Error::other(msg));
            }
        }
        Ok(())
    })
    .map_err(|e| cannot("write", vcd, failure.map_or(e, |f| f)))?;
    let run = run.expect("set when the write succeeded");
    if let Some(g) = gtkw {
        // Absolute paths in the save file, so GTKWave finds the VCD and filters from any directory.
        let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        let vcd_opts = crate::vcd_out::VcdOptions { window, ..Default::default() };
        let files = crate::gtkw::gtkw_files(&abs(vcd), &abs(g), rtl_model::signals(), &vcd_opts);
        for (path, text) in &files.filters {
            write_bytes_atomic(path, text.as_bytes()).map_err(|e| cannot("write", path, e))?;
        }
        write_bytes_atomic(g, files.gtkw.as_bytes()).map_err(|e| cannot("write", g, e))?;
    }
    Ok(run)
}

/// The translate-filter files that a GTKWave save file at `gtkw` comes with (written next to it).
pub fn filter_paths(gtkw: &Path) -> Vec<std::path::PathBuf> {
    let vcd_opts = crate::vcd_out::VcdOptions::default();
    crate::gtkw::gtkw_files(gtkw, gtkw, rtl_model::signals(), &vcd_opts).filters.into_iter().map(|(p, _)| p).collect()
}

/// Writes `DIR/NAME.vcd` and `DIR/NAME.gtkw` around a mismatch, replaying the run.
pub fn write_failure_vcd(
    dir: &Path,
    name: &str,
    cfg: &rtl_model::Config,
    bytes: &[u8],
    stim: &Stimulus,
    m: &Mismatch,
) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|e| cannot("create", dir, e))?;
    let vcd = dir.join(format!("{name}.vcd"));
    let from = m.cycle.saturating_sub(VCD_BEFORE);
    let to = m.cycle + VCD_AFTER;
    write_vcd_files(cfg, bytes, stim, Some((from, to)), None, &vcd, Some(&dir.join(format!("{name}.gtkw"))))?;
    Ok(vcd)
}

/// The files `--vcd-on-fail DIR` may write for a failure named `name`: the VCD, its save file and
/// the save file's filters.
pub fn failure_paths(dir: &Path, name: &str) -> Vec<PathBuf> {
    let gtkw = dir.join(format!("{name}.gtkw"));
    let mut v = vec![dir.join(format!("{name}.vcd")), gtkw.clone()];
    v.extend(filter_paths(&gtkw));
    v
}
