//! Running the model while writing its VCD: a window of cycles probed and written, the rest run at
//! full speed; optionally some signals kept in memory.

use rtl_model::{Config, Inputs, Model, RunResult};
use std::io::{self, Seek, Write};

use super::{FstWaveWriter, VcdError, VcdOptions, VcdStats, VcdWriter};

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

/// What the run loop drives: a waveform writer ([`VcdWriter`], [`FstWaveWriter`]), or several at once
/// (`(A, B)`: both; `Option<S>`: `None` writes nothing), with the writers' cycle protocol.
pub trait WaveSink {
    /// Whether cycle `c` is sampled (the run probes the model only then).
    fn wants(&self, c: u64) -> bool;
    /// Cycle `c` ran unsampled (called only when `wants(c)` is false).
    fn skip(&mut self, c: u64) -> Result<(), VcdError>;
    /// Cycle `c`'s sample; returns whether it was written.
    fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError>;
    /// [`WaveSink::sample`] with a hint: bit `i % 64` of `changed[i / 64]` is set exactly when
    /// `values[i]` differs from its value in the previous `sample` or `sample_changed` call on this
    /// sink. A sink may use it instead of comparing; the default ignores it.
    fn sample_changed(&mut self, c: u64, values: &[u64], changed: &[u64]) -> Result<bool, VcdError> {
        let _ = changed;
        self.sample(c, values)
    }
}

impl<W: Write> WaveSink for VcdWriter<W> {
    fn wants(&self, c: u64) -> bool {
        VcdWriter::wants(self, c)
    }
    fn skip(&mut self, c: u64) -> Result<(), VcdError> {
        VcdWriter::skip(self, c)
    }
    fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError> {
        VcdWriter::sample(self, c, values)
    }
    fn sample_changed(&mut self, c: u64, values: &[u64], changed: &[u64]) -> Result<bool, VcdError> {
        VcdWriter::sample_changed(self, c, values, changed)
    }
}

impl<W: Write + Seek> WaveSink for FstWaveWriter<W> {
    fn wants(&self, c: u64) -> bool {
        FstWaveWriter::wants(self, c)
    }
    fn skip(&mut self, c: u64) -> Result<(), VcdError> {
        FstWaveWriter::skip(self, c)
    }
    fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError> {
        FstWaveWriter::sample(self, c, values)
    }
}

impl<S: WaveSink + ?Sized> WaveSink for &mut S {
    fn wants(&self, c: u64) -> bool {
        (**self).wants(c)
    }
    fn skip(&mut self, c: u64) -> Result<(), VcdError> {
        (**self).skip(c)
    }
    fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError> {
        (**self).sample(c, values)
    }
    fn sample_changed(&mut self, c: u64, values: &[u64], changed: &[u64]) -> Result<bool, VcdError> {
        (**self).sample_changed(c, values, changed)
    }
}

impl<S: WaveSink> WaveSink for Option<S> {
    fn wants(&self, c: u64) -> bool {
        self.as_ref().is_some_and(|s| s.wants(c))
    }
    fn skip(&mut self, c: u64) -> Result<(), VcdError> {
        self.as_mut().map_or(Ok(()), |s| s.skip(c))
    }
    fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError> {
        self.as_mut().map_or(Ok(false), |s| s.sample(c, values))
    }
    fn sample_changed(&mut self, c: u64, values: &[u64], changed: &[u64]) -> Result<bool, VcdError> {
        self.as_mut().map_or(Ok(false), |s| s.sample_changed(c, values, changed))
    }
}

/// Both writers: a cycle either wants is sampled by both (the other ignores it if it is outside its
/// window, as a writer does), the others skipped by both.
impl<A: WaveSink, B: WaveSink> WaveSink for (A, B) {
    fn wants(&self, c: u64) -> bool {
        self.0.wants(c) || self.1.wants(c)
    }
    fn skip(&mut self, c: u64) -> Result<(), VcdError> {
        self.0.skip(c)?;
        self.1.skip(c)
    }
    fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError> {
        let a = self.0.sample(c, values)?;
        let b = self.1.sample(c, values)?;
        Ok(a || b)
    }
    fn sample_changed(&mut self, c: u64, values: &[u64], changed: &[u64]) -> Result<bool, VcdError> {
        let a = self.0.sample_changed(c, values, changed)?;
        let b = self.1.sample_changed(c, values, changed)?;
        Ok(a || b)
    }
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
    ready: impl FnMut(u64) -> I,
    opts: &RunOptions,
    out: W,
) -> Result<VcdRun, VcdError> {
    let mut m = Model::new(cfg, stream)?;
    let mut w = VcdWriter::new(out, rtl_model::signals(), &opts.vcd)?;
    let (result, recorded) = drive(&mut m, ready, opts, &mut w)?;
    let stats = w.finish()?;
    Ok(VcdRun { result, stats, recorded })
}

/// [`run_with_vcd`] writing FST ([`FstWaveWriter`], default flush bound) to `out`, which must be at
/// position 0 (a new file, an empty [`std::io::Cursor`]).
pub fn run_with_fst<W: Write + Seek, I: Into<Inputs>>(
    cfg: &Config,
    stream: &[u8],
    ready: impl FnMut(u64) -> I,
    opts: &RunOptions,
    out: W,
) -> Result<VcdRun, VcdError> {
    let mut m = Model::new(cfg, stream)?;
    let mut w = FstWaveWriter::new(out, rtl_model::signals(), &opts.vcd)?;
    let (result, recorded) = drive(&mut m, ready, opts, &mut w)?;
    let stats = w.finish()?;
    Ok(VcdRun { result, stats, recorded })
}

/// The run loop of [`run_with_vcd`] over any [`WaveSink`] made for [`rtl_model::signals`] (its own
/// options decide the window; `opts.vcd` is not used): returns the model's result and the recorded
/// samples. The caller finishes its writers.
pub fn run_with_sink<S: WaveSink + ?Sized, I: Into<Inputs>>(
    cfg: &Config,
    stream: &[u8],
    ready: impl FnMut(u64) -> I,
    opts: &RunOptions,
    sink: &mut S,
) -> Result<(RunResult, Recorded), VcdError> {
    let mut m = Model::new(cfg, stream)?;
    drive(&mut m, ready, opts, sink)
}

pub(super) fn drive<S: WaveSink + ?Sized, I: Into<Inputs>>(
    m: &mut Model,
    mut ready: impl FnMut(u64) -> I,
    opts: &RunOptions,
    w: &mut S,
) -> Result<(RunResult, Recorded), VcdError> {
    let sigs = rtl_model::signals();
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
    Ok((res, rec))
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
