//! Writing a run's waveform (VCD, FST) and its GTKWave save file to files, atomically: a whole run, a window
//! of cycles, or the cycles around a scoreboard mismatch.

use anyhow::Result;
use std::path::{Path, PathBuf};

use crate::files::cannot;
use crate::output::{commit_together, write_bytes_atomic, StagedWriter};
use crate::scoreboard::Mismatch;
use crate::stimulus::Stimulus;
use crate::vcd_out::{
    run_with_sink, FstWaveWriter, Recorded, RunOptions, VcdError, VcdOptions, VcdRun, VcdStats, VcdWriter, WaveFormat,
};
use std::io::{Seek, Write};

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
    write_wave_files(cfg, bytes, stim, window, max_cycles, &WaveFiles { vcd: Some(vcd), fst: None, gtkw })
}

/// The waveform files of one run: a VCD, an FST (either or both) and a GTKWave save file.
#[derive(Clone, Copy, Debug, Default)]
pub struct WaveFiles<'a> {
    pub vcd: Option<&'a Path>,
    pub fst: Option<&'a Path>,
    /// The save file (with its translate filters beside it) for the VCD when there is one, else for
    /// the FST (then without the name variables, which FST does not have; the filters name the buses).
    pub gtkw: Option<&'a Path>,
}

impl WaveFiles<'_> {
    /// The file the save file names, and its format.
    pub fn dump(&self) -> Option<(&Path, WaveFormat)> {
        match (self.vcd, self.fst) {
            (Some(v), _) => Some((v, WaveFormat::Vcd)),
            (None, Some(f)) => Some((f, WaveFormat::Fst)),
            (None, None) => None,
        }
    }
}

/// Runs the model once on `bytes` under `stim`, writing the cycles of `window` (all when None) to the
/// VCD and the FST of `files` (same layout; each written atomically, both renamed into place only
/// when both are complete), then the save file and its filters. Returns the run (its stats: the
/// VCD's when there is one).
pub fn write_wave_files(
    cfg: &rtl_model::Config,
    bytes: &[u8],
    stim: &Stimulus,
    window: Option<(u64, u64)>,
    max_cycles: Option<u64>,
    files: &WaveFiles,
) -> Result<VcdRun> {
    let Some((primary, _)) = files.dump() else { anyhow::bail!("no waveform file to write") };
    let sigs = rtl_model::signals();
    let mut opts = VcdOptions { window, ..VcdOptions::default() };
    // `--from-cycle A` alone: to the last cycle a VCD time can hold, not to u64::MAX (whose time
    // overflows; validation would refuse the window).
    let last = opts.last_cycle();
    opts.window = opts.window.map(|(a, b)| (a, b.min(last)));
    let open = |p: Option<&Path>| p.map(|p| StagedWriter::open(p).map_err(|e| cannot("write", p, e))).transpose();
    let mut vcd_out = open(files.vcd)?;
    let mut fst_out = open(files.fst)?;
    let mut pat = stim.pattern();
    let (result, recorded, stats) = run_writers(
        cfg,
        bytes,
        |_| pat.next_cycle(),
        &RunOptions { vcd: opts.clone(), max_cycles, ..RunOptions::default() },
        vcd_out.as_mut().map(|o| o.writer()),
        fst_out.as_mut().map(|o| o.writer()),
    )
    .map_err(|(e, fst)| cannot("write", if fst { files.fst.unwrap_or(primary) } else { primary }, e))?;
    let mut staged = Vec::new();
    for (out, p) in [(vcd_out, files.vcd), (fst_out, files.fst)] {
        if let (Some(o), Some(p)) = (out, p) {
            staged.push(o.close().map_err(|e| cannot("write", p, e))?);
        }
    }
    commit_together(staged).map_err(|e| cannot("write", primary, e))?;
    if let (Some(g), Some((dump, format))) = (files.gtkw, files.dump()) {
        // Absolute paths in the save file, so GTKWave finds the dump and filters from any directory.
        let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        let dump_opts = VcdOptions { names: format.has_names(), ..opts };
        let gf = crate::gtkw::gtkw_files(&abs(dump), &abs(g), sigs, &dump_opts);
        for (path, text) in &gf.filters {
            write_bytes_atomic(path, text.as_bytes()).map_err(|e| cannot("write", path, e))?;
        }
        write_bytes_atomic(g, gf.gtkw.as_bytes()).map_err(|e| cannot("write", g, e))?;
    }
    Ok(VcdRun { result, stats, recorded })
}

/// One run into the writers given; an error says whether it is the FST's (creating or finishing it).
fn run_writers<W: Write + Seek, I: Into<rtl_model::Inputs>>(
    cfg: &rtl_model::Config,
    bytes: &[u8],
    ready: impl FnMut(u64) -> I,
    opts: &RunOptions,
    vcd: Option<W>,
    fst: Option<W>,
) -> std::result::Result<(rtl_model::RunResult, Recorded, VcdStats), (VcdError, bool)> {
    let sigs = rtl_model::signals();
    let vw = vcd.map(|o| VcdWriter::new(o, sigs, &opts.vcd)).transpose().map_err(|e| (e, false))?;
    let fw = fst.map(|o| FstWaveWriter::new(o, sigs, &opts.vcd)).transpose().map_err(|e| (e, true))?;
    let mut sink = (vw, fw);
    let (result, recorded) = run_with_sink(cfg, bytes, ready, opts, &mut sink).map_err(|e| (e, false))?;
    let (vw, fw) = sink;
    let vstats = vw.map(|w| w.finish()).transpose().map_err(|e| (e, false))?;
    let fstats = fw.map(|w| w.finish()).transpose().map_err(|e| (e, true))?;
    Ok((result, recorded, vstats.or(fstats).unwrap_or_default()))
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
