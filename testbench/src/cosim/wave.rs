//! Waveforms of a divergence (`cde cosim --vcd-on-fail DIR`): the probe values of both simulators
//! over the cycles around it, as `model.vcd`, `rtl.vcd` (the same probes, the design's values) and
//! `cosim.vcd` holding both side by side, with `cosim.gtkw` showing the diverging signal of each first,
//! then every probe pair. With `--fst`, the same as `model.fst`, `rtl.fst` and `cosim.fst` (these
//! files have no name variables either way).

use anyhow::Result;
use rtl_model::{signals, Signal};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::CosimResult;
use crate::files::cannot;
use crate::gtkw::fac_name;
use crate::output::{write_atomic, write_bytes_atomic};
use crate::vcd_out::{FstWaveWriter, VcdOptions, VcdWriter, WaveFormat};

fn leak(s: String) -> &'static str {
    // A failure's waveform is written once per process: the names live as long as it anyway.
    Box::leak(s.into_boxed_str())
}

fn write_wave(
    path: &Path,
    sigs: &[Signal],
    rows: &[(u64, Vec<u64>)],
    opts: &VcdOptions,
    format: WaveFormat,
) -> Result<()> {
    write_atomic(path, |w| {
        match format {
            WaveFormat::Vcd => {
                let mut vw = VcdWriter::new(w, sigs, opts).map_err(std::io::Error::from)?;
                for (c, v) in rows {
                    vw.sample(*c, v).map_err(std::io::Error::from)?;
                }
                vw.finish().map_err(std::io::Error::from)?;
            }
            WaveFormat::Fst => {
                let mut fw = FstWaveWriter::new(w, sigs, opts).map_err(std::io::Error::from)?;
                for (c, v) in rows {
                    fw.sample(*c, v).map_err(std::io::Error::from)?;
                }
                fw.finish().map_err(std::io::Error::from)?;
            }
        }
        Ok(())
    })
    .map_err(|e| cannot("write", path, e))
}

/// The save-file lines of one probe on both sides: hex for buses, binary for single bits.
fn pair(g: &mut String, s: &Signal) {
    g.push_str(if s.width > 1 { "@22\n" } else { "@28\n" });
    for side in ["model", "rtl"] {
        let _ = writeln!(g, "{}", fac_name(&format!("cosim.{side}.{}", s.name), s.width as u32));
    }
}

/// Writes the failure's waveforms into `dir`; returns the paths written. `present` names the probes
/// the design has (in the order of `res.window`'s design rows).
pub fn write_failure(dir: &Path, res: &CosimResult, present: &[&'static str]) -> Result<Vec<PathBuf>> {
    write_failure_as(dir, res, present, WaveFormat::Vcd)
}

/// [`write_failure`] in `format` (`model.fst`, `rtl.fst`, `cosim.fst` and a `cosim.gtkw` naming
/// `cosim.fst` with FST).
pub fn write_failure_as(
    dir: &Path,
    res: &CosimResult,
    present: &[&'static str],
    format: WaveFormat,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| cannot("create", dir, e))?;
    let all = signals();
    let (Some(first), Some(last)) = (res.window.first(), res.window.last()) else { return Ok(vec![]) };
    let window = Some((first.0, last.0));
    let idx: Vec<usize> = present.iter().filter_map(|n| all.iter().position(|s| s.name == *n)).collect();
    let present_sigs: Vec<Signal> = idx.iter().map(|&i| all[i]).collect();
    let model_rows: Vec<(u64, Vec<u64>)> = res.window.iter().map(|(c, m, _)| (*c, m.clone())).collect();
    let rtl_rows: Vec<(u64, Vec<u64>)> = res.window.iter().map(|(c, _, r)| (*c, r.clone())).collect();
    let ext = format.extension();
    let model_vcd = dir.join(format!("model.{ext}"));
    let rtl_vcd = dir.join(format!("rtl.{ext}"));
    let both_vcd = dir.join(format!("cosim.{ext}"));
    let gtkw = dir.join("cosim.gtkw");
    let opts = |top: &str| VcdOptions { top: top.into(), window, names: false, ..Default::default() };
    write_wave(&model_vcd, all, &model_rows, &opts("model"), format)?;
    write_wave(&rtl_vcd, &present_sigs, &rtl_rows, &opts("rtl"), format)?;
    // Both: every present probe twice, `model.<name>` then `rtl.<name>`.
    let mut both = Vec::new();
    for s in &present_sigs {
        both.push(Signal { name: leak(format!("model.{}", s.name)), width: s.width });
        both.push(Signal { name: leak(format!("rtl.{}", s.name)), width: s.width });
    }
    let both_rows: Vec<(u64, Vec<u64>)> = res
        .window
        .iter()
        .map(|(c, m, r)| {
            let mut v = Vec::with_capacity(2 * idx.len());
            for (j, &i) in idx.iter().enumerate() {
                v.push(m[i]);
                v.push(r[j]);
            }
            (*c, v)
        })
        .collect();
    write_wave(&both_vcd, &both, &both_rows, &opts("cosim"), format)?;
    // The save file: the diverging signal's pair first (when it is a probe), then every pair.
    let abs = std::path::absolute(&both_vcd).unwrap_or(both_vcd.clone());
    let mut g = String::new();
    g.push_str("[*] cde cosim: the design (rtl.*) and the model (model.*) around the first divergence\n");
    let _ = writeln!(g, "[dumpfile] \"{}\"", abs.to_string_lossy().replace('"', "_"));
    g.push_str("[size] 1400 900\n");
    let div = res.first_divergence.as_ref().map(|d| d.signal.clone()).unwrap_or_default();
    if let Some(s) = present_sigs.iter().find(|s| s.name == div) {
        g.push_str("@800200\n-first divergence\n");
        pair(&mut g, s);
        g.push_str("@1000200\n-first divergence\n");
    }
    for s in &present_sigs {
        pair(&mut g, s);
    }
    write_bytes_atomic(&gtkw, g.as_bytes()).map_err(|e| cannot("write", &gtkw, e))?;
    Ok(vec![model_vcd, rtl_vcd, both_vcd, gtkw])
}
