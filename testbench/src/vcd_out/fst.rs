//! The streaming FST writer: the same file as [`super::VcdWriter`] writes (scopes, names, widths,
//! clock edges, times, reset prologue, window) in GTKWave's compressed binary format, through the
//! `fst-writer` crate, without the `string` name variables (FST has none; the `.gtkw` save file's
//! translate filters show the enumerated buses by name instead).
//!
//! `fst-writer` keeps the value changes of the current block in memory until it is flushed: the
//! writer flushes a block (an FST value-change section) whenever that buffer passes
//! [`DEFAULT_FLUSH_BOUND`] (or the bound set by [`FstWaveWriter::set_flush_bound`]), always right
//! before a new time step, so a long run needs bounded memory.
//!
//! Every input the crate would panic on is refused first with a [`VcdError`]: values are written with
//! exactly their signal's width (after the same range check as the VCD writer's), a block is flushed
//! only before a time step that advances time, the output must start at position 0, and names are
//! checked for FST's 512-byte limit.

use rtl_model::Signal;
use std::io::{BufWriter, Seek, Write};

use fst_writer::{
    FstBodyWriter, FstFileType, FstHeaderWriter, FstInfo, FstScopeType, FstSignalId, FstSignalType,
    FstValueCompression, FstVarDirection, FstVarType, FstWriteError,
};

use super::writer::{layout, Item, Node};
use super::{time_of, TimescaleUnit, VarInfo, VcdError, VcdOptions, VcdStats, CLK, RST};

/// The value-change buffer size at which [`FstWaveWriter`] writes a block out: 32 MiB.
pub const DEFAULT_FLUSH_BOUND: usize = 32 << 20;

/// How each block's value changes are packed: zlib at level 3 (GTKWave's own pack type), which takes
/// the FST to about a tenth of the VCD's size (LZ4, the crate's default, to a sixth), at a small cost
/// in writing time against LZ4.
pub const VALUE_COMPRESSION: FstValueCompression = FstValueCompression::Zlib { level: 3 };

/// The largest flush bound [`FstWaveWriter::set_flush_bound`] accepts: `fst-writer` addresses its
/// buffer with 32-bit offsets.
pub const MAX_FLUSH_BOUND: usize = 1 << 30;

/// The fixed `version` and `date` strings of the FST header: nothing run-dependent, so the same
/// samples give the same bytes.
pub const FST_VERSION: &str = "cde rtl_model probe signals";
pub const FST_DATE: &str = "-";

/// The longest scope or variable name FST readers accept.
const FST_NAME_MAX: usize = 512;

fn fst_err(e: FstWriteError) -> VcdError {
    match e {
        FstWriteError::Io(e) => VcdError::Io(e),
        other => VcdError::Fst(other.to_string()),
    }
}

/// The FST timescale: all times in units of `10^exponent` s.
fn timescale_exponent(opts: &VcdOptions) -> i8 {
    let unit: i8 = match opts.unit {
        TimescaleUnit::S => 0,
        TimescaleUnit::MS => -3,
        TimescaleUnit::US => -6,
        TimescaleUnit::NS => -9,
        TimescaleUnit::PS => -12,
        TimescaleUnit::FS => -15,
    };
    let mag: i8 = match opts.timescale {
        10 => 1,
        100 => 2,
        _ => 0, // 1 (validate() allows only 1, 10 and 100)
    };
    unit + mag
}

/// Streaming FST writer for probe samples, with [`super::VcdWriter`]'s interface and semantics:
/// [`FstWaveWriter::new`] writes the header (the hierarchy), each [`FstWaveWriter::sample`] one cycle,
/// [`FstWaveWriter::finish`] closes the last cycle and writes the last block. [`VcdOptions::names`] is
/// ignored (no `string` variables in FST). Output goes through a [`BufWriter`]; the sink must be at
/// position 0 (a new file, an empty cursor): FST patches its header at the end.
pub struct FstWaveWriter<W: Write + Seek> {
    body: FstBodyWriter<BufWriter<W>>,
    opts: VcdOptions,
    signals: Vec<Signal>,
    /// The FST handle of each signal, in signal order, and its number (1, 2: clk, rst).
    ids: Vec<FstSignalId>,
    handles: Vec<u32>,
    clk: FstSignalId,
    rst: FstSignalId,
    /// The values written last, per signal.
    cur: Vec<u64>,
    started: bool,
    last_seen: Option<u64>,
    stats: VcdStats,
    /// The time of the last time step begun (the crate starts at 0).
    time: u64,
    /// Whether a time step after `time` 0 or after the last flush has begun (only then may the crate flush).
    advanced: bool,
    flush_bound: usize,
    /// Value-change sections written so far (blocks flushed).
    blocks: u64,
    /// A value as ASCII bits, exactly its signal's width.
    bits: Vec<u8>,
}

impl<W: Write + Seek> FstWaveWriter<W> {
    /// Validates the options and the signal list as [`super::VcdWriter::new`] does and writes the header
    /// and the hierarchy: the top scope holding `clk` and `rst`, then a scope per dotted prefix.
    pub fn new(out: W, signals: &[Signal], opts: &VcdOptions) -> Result<FstWaveWriter<W>, VcdError> {
        opts.validate()?;
        let (cols, root) = layout(signals, false)?;
        if let Some(c) = cols.iter().find(|c| c.name.split('.').any(|p| p.len() >= FST_NAME_MAX)) {
            return Err(VcdError::BadName(c.name.clone()));
        }
        if opts.top.len() >= FST_NAME_MAX {
            return Err(VcdError::Options(format!("top scope name of {} bytes", opts.top.len())));
        }
        let mut out = BufWriter::with_capacity(1 << 16, out);
        if out.stream_position()? != 0 {
            return Err(VcdError::Options("an FST must start at the beginning of its output".to_string()));
        }
        let info = FstInfo {
            start_time: 0,
            timescale_exponent: timescale_exponent(opts),
            version: FST_VERSION.to_string(),
            date: FST_DATE.to_string(),
            file_type: FstFileType::Verilog,
        };
        let mut h = FstHeaderWriter::new(out, &info).map_err(fst_err)?;
        h.scope(&opts.top, "", FstScopeType::Module).map_err(fst_err)?;
        let bit = FstSignalType::bit_vec(1);
        let clk = h.var(CLK, bit, FstVarType::Wire, FstVarDirection::Implicit, None).map_err(fst_err)?;
        let rst = h.var(RST, bit, FstVarType::Wire, FstVarDirection::Implicit, None).map_err(fst_err)?;
        // Handles in declaration order; the columns are the signals (no name variables), so column i
        // is signal i.
        let mut ids: Vec<Option<(FstSignalId, u32)>> = vec![None; cols.len()];
        let mut next = 3;
        write_node(&mut h, &root, &cols, &mut ids, &mut next)?;
        h.up_scope().map_err(fst_err)?;
        let mut body = h.finish().map_err(fst_err)?;
        body.set_value_compression(VALUE_COMPRESSION);
        // `sample` writes a signal only when its value changed, so the crate need not compare again.
        body.set_deduplicate(false);
        let (ids, handles): (Vec<FstSignalId>, Vec<u32>) =
            ids.into_iter().map(|i| i.expect("every column is a leaf of the tree")).unzip();
        Ok(FstWaveWriter {
            body,
            opts: opts.clone(),
            signals: signals.to_vec(),
            ids,
            handles,
            clk,
            rst,
            cur: vec![0; cols.len()],
            started: false,
            last_seen: None,
            stats: VcdStats::default(),
            time: 0,
            advanced: false,
            flush_bound: DEFAULT_FLUSH_BOUND,
            blocks: 0,
            bits: Vec::with_capacity(64),
        })
    }

    /// Sets the value-change buffer size at which a block is written out (at least 1 byte, at most
    /// [`MAX_FLUSH_BOUND`]; clamped). A small bound gives many blocks (tests), a large one fewer and
    /// better compressed ones.
    pub fn set_flush_bound(&mut self, bytes: usize) {
        self.flush_bound = bytes.clamp(1, MAX_FLUSH_BOUND);
    }

    /// Value-change blocks written so far (the last one is written by [`FstWaveWriter::finish`]).
    pub fn blocks_written(&self) -> u64 {
        self.blocks
    }

    /// Whether cycle `c` is in the window (a caller may skip sampling the others).
    pub fn wants(&self, c: u64) -> bool {
        self.opts.in_window(c)
    }

    /// The options in force.
    pub fn options(&self) -> &VcdOptions {
        &self.opts
    }

    /// Every variable: `clk`, `rst`, then the signals in signal order (`id`: the FST handle, numbered
    /// from 1 in declaration order).
    pub fn variables(&self) -> Vec<VarInfo> {
        let top = &self.opts.top;
        let mut v = vec![
            VarInfo { path: format!("{top}.{CLK}"), id: "1".into(), width: 1, is_string: false, signal: None },
            VarInfo { path: format!("{top}.{RST}"), id: "2".into(), width: 1, is_string: false, signal: None },
        ];
        for (i, s) in self.signals.iter().enumerate() {
            v.push(VarInfo {
                path: format!("{top}.{}", s.name),
                id: self.handles[i].to_string(),
                width: s.width as u32,
                is_string: false,
                signal: Some(i),
            });
        }
        v
    }

    /// Notes that cycle `cycle`, outside the window, ran without being sampled (as
    /// [`super::VcdWriter::skip`]).
    pub fn skip(&mut self, cycle: u64) -> Result<(), VcdError> {
        if let Some(prev) = self.last_seen {
            if cycle <= prev {
                return Err(VcdError::CycleOrder { prev, got: cycle });
            }
        }
        if self.opts.in_window(cycle) {
            return Err(VcdError::Options(format!("cycle {cycle} is in the window: sample it")));
        }
        self.last_seen = Some(cycle);
        Ok(())
    }

    /// Writes cycle `cycle` with the model's sample `values` (in the order of the signal list), if it
    /// is in the window; returns whether it was written (as [`super::VcdWriter::sample`]).
    pub fn sample(&mut self, cycle: u64, values: &[u64]) -> Result<bool, VcdError> {
        if values.len() != self.signals.len() {
            return Err(VcdError::SampleLength { cycle, expected: self.signals.len(), got: values.len() });
        }
        if let Some(prev) = self.last_seen {
            if cycle <= prev {
                return Err(VcdError::CycleOrder { prev, got: cycle });
            }
        }
        self.last_seen = Some(cycle);
        if !self.opts.in_window(cycle) {
            return Ok(false);
        }
        for (s, &v) in self.signals.iter().zip(values) {
            if s.width < 64 && v >> s.width != 0 {
                return Err(VcdError::ValueTooWide { cycle, name: s.name.to_string(), value: v, width: s.width });
            }
        }
        let t = time_of(&self.opts, cycle).ok_or(VcdError::TimeOverflow(cycle))?;
        let half = self.opts.period / 2;
        let th = t.checked_add(half).ok_or(VcdError::TimeOverflow(cycle))?;
        if !self.started {
            self.started = true;
            self.stats.first = Some(cycle);
            if cycle == 0 && self.opts.reset_cycles > 0 {
                // Reset prologue from time 0: rst high, every signal unknown.
                self.step(0)?;
                self.put_bit(self.clk, true)?;
                self.put_bit(self.rst, true)?;
                for i in 0..self.ids.len() {
                    self.put_unknown(i)?;
                }
                for r in 0..self.opts.reset_cycles {
                    if r > 0 {
                        self.step(r * self.opts.period)?;
                        self.put_bit(self.clk, true)?;
                    }
                    self.step(r * self.opts.period + half)?;
                    self.put_bit(self.clk, false)?;
                }
            }
            self.step(t)?;
            self.put_bit(self.clk, true)?;
            self.put_bit(self.rst, false)?;
            for (i, &v) in values.iter().enumerate() {
                self.cur[i] = v;
                self.put(i)?;
            }
        } else {
            self.step(t)?;
            self.put_bit(self.clk, true)?;
            for (i, &v) in values.iter().enumerate() {
                if v != self.cur[i] {
                    self.cur[i] = v;
                    self.put(i)?;
                    self.stats.changes += 1;
                }
            }
        }
        self.step(th)?;
        self.put_bit(self.clk, false)?;
        self.stats.cycles += 1;
        self.stats.last = Some(cycle);
        Ok(true)
    }

    /// Closes the last cycle (a final rising clock edge at its end), writes the last block and the
    /// header's counts, and flushes. A file whose window saw no cycle gets every signal unknown at
    /// the window's start (clk and rst low), so that it is still complete. To get the sink back, pass
    /// `&mut sink` to [`FstWaveWriter::new`].
    pub fn finish(mut self) -> Result<VcdStats, VcdError> {
        match self.stats.last {
            Some(last) => {
                let t = time_of(&self.opts, last + 1).ok_or(VcdError::TimeOverflow(last + 1))?;
                self.step(t)?;
                self.put_bit(self.clk, true)?;
            }
            None => {
                let from = self.opts.window.map_or(0, |(a, _)| a);
                let t = time_of(&self.opts, from).ok_or(VcdError::TimeOverflow(from))?;
                self.step(t)?;
                self.put_bit(self.clk, false)?;
                self.put_bit(self.rst, false)?;
                for i in 0..self.ids.len() {
                    self.put_unknown(i)?;
                }
            }
        }
        let mut out = self.body.finish().map_err(fst_err)?;
        out.flush()?;
        Ok(self.stats)
    }

    /// Begins the time step `t` (not before the current one), writing the buffered block out first
    /// when it has passed the bound. The crate can flush only right before a step that advances time
    /// in a block that has one already; both hold here.
    fn step(&mut self, t: u64) -> Result<(), VcdError> {
        if t > self.time {
            if self.advanced && self.body.size() >= self.flush_bound {
                self.body.flush().map_err(fst_err)?;
                self.blocks += 1;
            }
            self.advanced = true;
        }
        self.body.time_change(t).map_err(fst_err)?;
        self.time = self.time.max(t);
        Ok(())
    }

    fn put_bit(&mut self, id: FstSignalId, v: bool) -> Result<(), VcdError> {
        self.body.signal_change(id, if v { b"1" } else { b"0" }).map_err(fst_err)
    }

    /// Writes signal `i`'s current value, exactly its width in ASCII bits (range-checked by `sample`).
    fn put(&mut self, i: usize) -> Result<(), VcdError> {
        let (v, w) = (self.cur[i], self.signals[i].width as usize);
        // All 64 bits a byte at a time from the table, most significant first; the value is the last
        // `w` of them.
        let mut all = [0u8; 64];
        for (k, chunk) in all.chunks_exact_mut(8).enumerate() {
            chunk.copy_from_slice(&super::writer::BINARY[((v >> (56 - 8 * k)) & 0xff) as usize]);
        }
        self.body.signal_change(self.ids[i], &all[64 - w.min(64)..]).map_err(fst_err)
    }

    fn put_unknown(&mut self, i: usize) -> Result<(), VcdError> {
        self.bits.clear();
        self.bits.resize(self.signals[i].width as usize, b'x');
        self.body.signal_change(self.ids[i], &self.bits).map_err(fst_err)
    }
}

fn write_node<W: Write + Seek>(
    h: &mut FstHeaderWriter<W>,
    node: &Node,
    cols: &[super::writer::Column],
    ids: &mut [Option<(FstSignalId, u32)>],
    next: &mut u32,
) -> Result<(), VcdError> {
    for item in &node.items {
        match item {
            Item::Var(i) => {
                let c = &cols[*i];
                let leaf = c.name.rsplit('.').next().unwrap_or(&c.name);
                let ty = FstSignalType::bit_vec(c.width as u32);
                let id = h.var(leaf, ty, FstVarType::Wire, FstVarDirection::Implicit, None).map_err(fst_err)?;
                ids[*i] = Some((id, *next));
                *next += 1;
            }
            Item::Scope(n) => {
                h.scope(&n.name, "", FstScopeType::Module).map_err(fst_err)?;
                write_node(h, n, cols, ids, next)?;
                h.up_scope().map_err(fst_err)?;
            }
        }
    }
    Ok(())
}

/// Writes a whole FST from `samples` (`(cycle, values)` in increasing cycle order) to `out`.
pub fn write_fst<'a, W: Write + Seek>(
    signals: &[Signal],
    samples: impl IntoIterator<Item = (u64, &'a [u64])>,
    opts: &VcdOptions,
    out: W,
) -> Result<VcdStats, VcdError> {
    let mut w = FstWaveWriter::new(out, signals, opts)?;
    for (c, v) in samples {
        w.sample(c, v)?;
    }
    w.finish()
}
