//! Running the model while writing its VCD: a window of cycles probed and written, the rest run at
//! full speed; optionally some signals kept in memory.

use rtl_model::{Config, Inputs, Model, RunResult};
use std::io::{self, Write};

use super::{VcdError, VcdOptions, VcdStats, VcdWriter};

/// Which model signals a run also keeps in memory, per cycle of the window (for tests: the
/// model's own record to compare a VCD reader's values with).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Record {
    /// Nothing.
    #[default]
    None,
    /// Every signal (`signals().len()` values a cycle: keep the window small).
    All,
    /// These signals, by name.
    Signals(Vec<String>),
}

/// Samples a run kept: `values[k * names.len() + j]` is signal `names[j]` in cycle `cycles[k]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Recorded {
    pub names: Vec<&'static str>,
    /// Indices of `names` in [`rtl_model::signals`].
    pub indices: Vec<usize>,
    pub cycles: Vec<u64>,
    pub values: Vec<u64>,
}

impl Recorded {
    /// The values of the `k`-th recorded cycle, in `names` order.
    pub fn row(&self, k: usize) -> &[u64] {
        let n = self.names.len();
        &self.values[k * n..(k + 1) * n]
    }

    /// Signal `name` in cycle `cycle`, if both were recorded.
    pub fn value(&self, name: &str, cycle: u64) -> Option<u64> {
        let j = self.names.iter().position(|n| *n == name)?;
        let k = self.cycles.binary_search(&cycle).ok()?;
        Some(self.values[k * self.names.len() + j])
    }
}

/// How [`run_with_vcd`] runs.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// The file's layout and window.
    pub vcd: VcdOptions,
    /// Samples to keep in memory (cycles of the window only).
    pub record: Record,
    /// Collect the triangles, suppressed faces and vertex records in the [`RunResult`].
    pub collect: bool,
    /// Stop after this many cycles (the result is then neither done nor an error).
    pub max_cycles: Option<u64>,
}

/// What [`run_with_vcd`] returns.
#[derive(Clone, Debug, Default)]
pub struct VcdRun {
    /// The model's result, as [`Model::run`] gives it.
    pub result: RunResult,
    /// What the VCD holds.
    pub stats: VcdStats,
    /// The samples kept by [`RunOptions::record`].
    pub recorded: Recorded,
}

/// Runs a model with configuration `cfg` on `stream` from reset until `done` or `error` (the
/// watchdog bounds every run), with the downstream's readiness `ready(cycle) -> (tri_ready,
/// vtx_ready)` or `(tri_ready, vtx_ready, mem_ready)` (anything that converts into [`Inputs`]; reset
/// is never asserted), writing the probe signals of the cycles in the window to
/// `out` as VCD. Cycles outside the window run unprobed (at full model speed), so a small window of a
/// long run costs little; the file is streamed, so a whole long run (dragon_vrip: ~920k cycles) needs
/// no memory beyond [`Record`]'s.
pub fn run_with_vcd<W: Write, I: Into<Inputs>>(
    cfg: &Config,
    stream: &[u8],
    mut ready: impl FnMut(u64) -> I,
    opts: &RunOptions,
    out: W,
) -> Result<VcdRun, VcdError> {
    let sigs = rtl_model::signals();
    let mut m = Model::new(cfg, stream)?;
    let mut w = VcdWriter::new(out, sigs, &opts.vcd)?;
    let mut rec = Recorded::default();
    match &opts.record {
        Record::None => {}
        Record::All => {
            rec.names = sigs.iter().map(|s| s.name).collect();
            rec.indices = (0..sigs.len()).collect();
        }
        Record::Signals(names) => {
            for n in names {
                let i = sigs.iter().position(|s| s.name == n).ok_or_else(|| VcdError::UnknownSignal(n.clone()))?;
                rec.names.push(sigs[i].name);
                rec.indices.push(i);
            }
        }
    }
    let mut res = RunResult::default();
    let max_cycles = opts.max_cycles.unwrap_or(u64::MAX);
    loop {
        let c = m.cycle().0;
        if c >= max_cycles {
            break;
        }
        let mut inp: Inputs = ready(c).into();
        inp.rst = false;
        let o = if w.wants(c) {
            let mut status: Result<(), VcdError> = Ok(());
            let o = m.clock_probed(inp, &mut |cy, vals| {
                if status.is_err() {
                    return;
                }
                status = w.sample(cy.0, vals).map(|_| ());
                if !rec.indices.is_empty() {
                    rec.cycles.push(cy.0);
                    rec.values.extend(rec.indices.iter().map(|&i| vals[i]));
                }
            });
            status?;
            o
        } else {
            w.skip(c)?;
            m.clock(inp)
        };
        if opts.collect {
            if let Some(t) = o.tri {
                res.triangles.push(t);
            }
            if let Some(t) = o.suppressed {
                res.suppressed.push(t);
            }
            if let Some(v) = o.vtx {
                res.vertices.push(v);
            }
        }
        if o.done || o.error {
            break;
        }
    }
    res.perf = *m.perf();
    res.error = m.error();
    res.done = m.done();
    let stats = w.finish()?;
    Ok(VcdRun { result: res, stats, recorded: rec })
}

/// [`run_with_vcd`] with the default layout ([`VcdOptions::default`]: `1 ns`, 10 ns a cycle, one reset
/// cycle, name variables), the cycles `window = Some((from, to))` (inclusive) or all, nothing
/// recorded or collected. Errors are `io::Error`s (an invalid `cfg` or window is `InvalidInput`).
/// For the CLI: `cde sim IN.bft --vcd OUT.vcd [--from-cycle A --to-cycle B]`.
pub fn write_run_vcd<I: Into<Inputs>>(
    cfg: &Config,
    stream: &[u8],
    ready: impl FnMut(u64) -> I,
    window: Option<(u64, u64)>,
    vcd: &mut dyn Write,
) -> io::Result<VcdRun> {
    write_run_vcd_bounded(cfg, stream, ready, window, None, vcd)
}

/// [`write_run_vcd`] that stops after `max_cycles` cycles when given.
pub fn write_run_vcd_bounded<I: Into<Inputs>>(
    cfg: &Config,
    stream: &[u8],
    ready: impl FnMut(u64) -> I,
    window: Option<(u64, u64)>,
    max_cycles: Option<u64>,
    vcd: &mut dyn Write,
) -> io::Result<VcdRun> {
    let opts = RunOptions { vcd: VcdOptions { window, ..VcdOptions::default() }, max_cycles, ..RunOptions::default() };
    Ok(run_with_vcd(cfg, stream, ready, &opts, vcd)?)
}
