//! The streaming VCD writer: the header (scopes, variables, `$dumpvars`) from a signal list, then one
//! sample per cycle, only the variables that changed.

use rtl_model::Signal;
use std::io::{self, BufWriter, Write};
use vcd::{IdCode, SimulationCommand, VarType};

use super::{time_of, valid_name, NameTable, VcdError, VcdOptions, CLK, DERIVED, NO_NAME, RST};

/// One variable of the file (besides `clk` and `rst`).
#[derive(Clone, Debug)]
pub(super) enum ColKind {
    /// The model signal at this index of the sample.
    Wire { src: usize },
    /// A name variable.
    Name { src: usize, gate: Option<usize>, table: NameTable },
}

#[derive(Clone, Debug)]
pub(super) struct Column {
    /// Full dotted name under the top scope.
    pub(super) name: String,
    pub(super) width: u8,
    pub(super) kind: ColKind,
    id: IdCode,
}

/// A variable of the file, as [`VcdWriter::variables`] lists them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VarInfo {
    /// Full hierarchical name: `cde_decoder.frontier.head`.
    pub path: String,
    /// The VCD identifier code.
    pub id: String,
    /// Width in bits (1 for `string` variables).
    pub width: u32,
    /// A `string` variable (name of an enumerated value).
    pub is_string: bool,
    /// The index of the model signal it shows (the source, for a name variable); `None` for `clk`, `rst`.
    pub signal: Option<usize>,
}

/// The scope tree, in first-appearance order.
#[derive(Default)]
pub(super) struct Node {
    pub(super) name: String,
    pub(super) items: Vec<Item>,
}

pub(super) enum Item {
    Var(usize),
    Scope(Node),
}

impl Node {
    fn insert(&mut self, path: &[&str], col: usize) {
        match path {
            [] => self.items.push(Item::Var(col)),
            [first, rest @ ..] => {
                let pos = self.items.iter().position(|i| matches!(i, Item::Scope(n) if n.name == *first));
                let idx = match pos {
                    Some(p) => p,
                    None => {
                        self.items.push(Item::Scope(Node { name: first.to_string(), items: Vec::new() }));
                        self.items.len() - 1
                    }
                };
                if let Item::Scope(n) = &mut self.items[idx] {
                    n.insert(rest, col);
                }
            }
        }
    }
}

/// The variables of a file for `signals` (validated: names as [`rtl_model::signals`] gives them,
/// widths 1..=64, no duplicates, no `clk` or `rst`), each signal followed by its name variables when
/// `names`, and their scope tree (leaves: indices into the columns).
pub(super) fn layout(signals: &[Signal], names: bool) -> Result<(Vec<Column>, Node), VcdError> {
    let find = |n: &str| signals.iter().position(|s| s.name == n);
    let mut cols = Vec::new();
    for (i, s) in signals.iter().enumerate() {
        if !valid_name(s.name) {
            return Err(VcdError::BadName(s.name.to_string()));
        }
        if !(1..=64).contains(&s.width) {
            return Err(VcdError::BadWidth { name: s.name.to_string(), width: s.width });
        }
        cols.push(Column {
            name: s.name.to_string(),
            width: s.width,
            kind: ColKind::Wire { src: i },
            id: IdCode::FIRST,
        });
        if names {
            for d in DERIVED.iter().filter(|d| d.source == s.name) {
                let gate = match d.gate {
                    Some(g) => match find(g) {
                        Some(gi) => Some(gi),
                        None => continue,
                    },
                    None => None,
                };
                cols.push(Column {
                    name: d.name.to_string(),
                    width: 1,
                    kind: ColKind::Name { src: i, gate, table: d.table },
                    id: IdCode::FIRST,
                });
            }
        }
    }
    {
        let mut seen = std::collections::HashSet::new();
        for c in &cols {
            if c.name == CLK || c.name == RST || !seen.insert(c.name.as_str()) {
                return Err(VcdError::Duplicate(c.name.clone()));
            }
        }
    }
    // Identifier codes: clk (0), rst (1), then the columns in signal order.
    for (i, c) in cols.iter_mut().enumerate() {
        c.id = IdCode::from(i as u64 + 2);
    }
    let mut root = Node::default();
    for (i, c) in cols.iter().enumerate() {
        let parts: Vec<&str> = c.name.split('.').collect();
        // Every part but the last is a scope (split yields at least one part).
        root.insert(&parts[..parts.len() - 1], i);
    }
    Ok((cols, root))
}

/// Counters of what a [`VcdWriter`] wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VcdStats {
    /// Cycles written.
    pub cycles: u64,
    /// The first and last cycle written.
    pub first: Option<u64>,
    pub last: Option<u64>,
    /// Value changes written after `$dumpvars`.
    pub changes: u64,
}

/// Streaming VCD writer for probe samples. [`VcdWriter::new`] writes the header; each
/// [`VcdWriter::sample`] one cycle (cycles outside the window are skipped); [`VcdWriter::finish`] closes
/// the last cycle and flushes. Output goes through a [`BufWriter`].
pub struct VcdWriter<W: Write> {
    w: vcd::Writer<BufWriter<W>>,
    opts: VcdOptions,
    signals: Vec<Signal>,
    cols: Vec<Column>,
    clk: IdCode,
    rst: IdCode,
    /// The values written last, per column (name columns: the source value, or `u64::MAX` when gated off).
    cur: Vec<u64>,
    started: bool,
    last_seen: Option<u64>,
    stats: VcdStats,
    /// The identifier code of each column, and of clk and rst, as text and a newline in 16 bytes (see
    /// [`IdLine`]; formatted once).
    ids: Vec<IdLine>,
    clk_id: IdLine,
    rst_id: IdLine,
    /// The value-change text being built (`buf[..pos]`), written out in large pieces; `buf` is kept
    /// at least `max_line` bytes longer than `pos` before each change (every column's before a
    /// cycle's changes), so each change is written with fixed-size copies.
    buf: Vec<u8>,
    pos: usize,
    /// Per column, where its value comes from: the signal's index and the gate's ([`NO_GATE`] for
    /// none).
    sources: Vec<(u32, u32)>,
    /// Per signal, the bits above its width (for the per-cycle width check).
    above: Vec<u64>,
    /// The sample of the cycle written last (compared with the next, signal by signal).
    prev: Vec<u64>,
    /// `prev` is the sample of the last `sample` call (no call outside the window since): a caller's
    /// [`VcdWriter::sample_changed`] hint then says what changed from it.
    prev_is_last: bool,
    /// Per signal, the columns whose value it feeds (its wire column, name columns of it and name
    /// columns it gates) as a bit set over the columns in groups of 256: signal `i`'s group `g` is
    /// `affects[i * groups + g]`.
    affects: Vec<[u64; 4]>,
    groups: usize,
    /// Scratch bit sets: the signals that changed this cycle, and the columns they feed.
    sig_mask: Vec<u64>,
    col_mask: Vec<u64>,
    /// Per column, how its value change is written (dense, for the per-cycle loop).
    lines: Vec<LineKind>,
    /// The longest value-change line any column can take (with the stores' overhang).
    max_line: usize,
}

/// How a column's value change is written: `0ID`/`1ID`, `bDIGITS ID`, or `sNAME ID`.
#[derive(Clone, Copy, Debug)]
enum LineKind {
    Scalar,
    Vector,
    Name(NameTable),
}

/// A column without a gate (its value is its signal's).
const NO_GATE: u32 = u32::MAX;

/// Column `i`'s value in a sample, from its source (`sources[i]`): the signal's value, or for a name
/// column gated off (its gate signal zero) `u64::MAX`.
#[inline(always)]
fn column_value(sources: &[(u32, u32)], i: usize, values: &[u64]) -> u64 {
    let (src, gate) = sources[i];
    match values.get(gate as usize) {
        Some(0) => u64::MAX,
        _ => values[src as usize],
    }
}

/// The longest text one wire change takes (`b`, 64 digits, a space, an identifier and its newline in
/// their 16 bytes), plus the 8-byte stores' overhang.
const MAX_CHANGE: usize = 1 + 64 + 1 + 16 + 8;

/// Value-change text is written out once this much has been built (and before anything else writes).
const SPILL_AT: usize = 1 << 18;

/// An identifier code followed by a newline, zero-padded to 16 bytes (a code of any `u64` has at most
/// 10 characters), and the length of the two: written with one fixed-size store.
#[derive(Clone, Debug)]
struct IdLine {
    bytes: [u8; 16],
    len: usize,
}

impl IdLine {
    fn new(id: IdCode) -> IdLine {
        let text = id.to_string();
        let mut bytes = [0u8; 16];
        bytes[..text.len()].copy_from_slice(text.as_bytes());
        bytes[text.len()] = b'\n';
        IdLine { bytes, len: text.len() + 1 }
    }
}

impl<W: Write> VcdWriter<W> {
    /// Validates the options and the signal list (names as [`rtl_model::signals`] gives them, widths
    /// 1..=64, no duplicates) and writes the header up to `$enddefinitions`.
    pub fn new(out: W, signals: &[Signal], opts: &VcdOptions) -> Result<VcdWriter<W>, VcdError> {
        opts.validate()?;
        let (cols, root) = layout(signals, opts.names)?;
        let (clk, rst) = (IdCode::from(0u64), IdCode::from(1u64));
        let mut w = vcd::Writer::new(BufWriter::with_capacity(1 << 16, out));
        let window = match opts.window {
            Some((a, b)) => format!("cycles {a} to {b}"),
            None => "every cycle".to_string(),
        };
        w.comment(&format!(
            "cde rtl_model probe signals, {window}; cycle c starts at time (c + {}) * {}, clk rises there and falls at + {}",
            opts.reset_cycles,
            opts.period,
            opts.period / 2
        ))?;
        w.timescale(opts.timescale, opts.unit)?;
        w.add_module(&opts.top)?;
        w.var_def(VarType::Wire, 1, clk, CLK, None)?;
        w.var_def(VarType::Wire, 1, rst, RST, None)?;
        write_node(&mut w, &root, &cols)?;
        w.upscope()?;
        w.enddefinitions()?;
        let n = cols.len();
        let ids = cols.iter().map(|c| IdLine::new(c.id)).collect();
        let sources: Vec<(u32, u32)> = cols
            .iter()
            .map(|c| match c.kind {
                ColKind::Wire { src } => (src as u32, NO_GATE),
                ColKind::Name { src, gate, .. } => (src as u32, gate.map_or(NO_GATE, |g| g as u32)),
            })
            .collect();
        let above = signals.iter().map(|s| if s.width < 64 { u64::MAX << s.width } else { 0 }).collect();
        let groups = n.div_ceil(256);
        let mut affects = vec![[0u64; 4]; signals.len() * groups];
        for (c, &(src, gate)) in sources.iter().enumerate() {
            for sig in [src, gate] {
                if let Some(set) = affects.get_mut(sig as usize * groups + c / 256) {
                    set[c % 256 / 64] |= 1 << (c % 64);
                }
            }
        }
        let lines: Vec<LineKind> = cols
            .iter()
            .map(|c| match c.kind {
                ColKind::Wire { .. } if c.width == 1 => LineKind::Scalar,
                ColKind::Wire { .. } => LineKind::Vector,
                ColKind::Name { table, .. } => LineKind::Name(table),
            })
            .collect();
        // `s`, the longest name (or `?` and 20 digits for a value without one), ` `, the identifier.
        let longest_name = lines
            .iter()
            .filter_map(|l| match l {
                LineKind::Name(t) => t.entries().iter().map(|(_, n)| n.len()).max(),
                _ => None,
            })
            .max()
            .unwrap_or(0)
            .max(NO_NAME.len())
            .max(21);
        let max_line = MAX_CHANGE.max(1 + longest_name + 1 + 16);
        Ok(VcdWriter {
            w,
            opts: opts.clone(),
            signals: signals.to_vec(),
            cols,
            clk,
            rst,
            cur: vec![0; n],
            started: false,
            last_seen: None,
            stats: VcdStats::default(),
            ids,
            clk_id: IdLine::new(clk),
            rst_id: IdLine::new(rst),
            buf: vec![0; SPILL_AT + 4 * MAX_CHANGE],
            pos: 0,
            sources,
            above,
            prev: vec![0; signals.len()],
            prev_is_last: false,
            affects,
            groups,
            sig_mask: vec![0; signals.len().div_ceil(64)],
            col_mask: vec![0; groups * 4],
            lines,
            max_line,
        })
    }

    /// Whether cycle `c` is in the window (a caller may skip sampling the others).
    pub fn wants(&self, c: u64) -> bool {
        self.opts.in_window(c)
    }

    /// The options in force.
    pub fn options(&self) -> &VcdOptions {
        &self.opts
    }

    /// Every variable in declaration order: `clk`, `rst`, then the signals with their name variables.
    pub fn variables(&self) -> Vec<VarInfo> {
        let top = &self.opts.top;
        let mut v = vec![
            VarInfo {
                path: format!("{top}.{CLK}"),
                id: self.clk.to_string(),
                width: 1,
                is_string: false,
                signal: None,
            },
            VarInfo {
                path: format!("{top}.{RST}"),
                id: self.rst.to_string(),
                width: 1,
                is_string: false,
                signal: None,
            },
        ];
        for c in &self.cols {
            let (signal, is_string) = match c.kind {
                ColKind::Wire { src } => (src, false),
                ColKind::Name { src, .. } => (src, true),
            };
            v.push(VarInfo {
                path: format!("{top}.{}", c.name),
                id: c.id.to_string(),
                width: c.width as u32,
                is_string,
                signal: Some(signal),
            });
        }
        v
    }

    /// Notes that cycle `cycle`, outside the window, ran without being sampled (so that cycle order is
    /// still checked and a file whose window the run never reached can say where the run ended).
    /// A cycle inside the window must be [`VcdWriter::sample`]d instead.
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
    /// is in the window; returns whether it was written. Cycles must increase from call to call (gaps
    /// are allowed: the clock then stays low across them).
    pub fn sample(&mut self, cycle: u64, values: &[u64]) -> Result<bool, VcdError> {
        self.sample_with(cycle, values, None)
    }

    /// [`VcdWriter::sample`] with the signals that changed since the previous `sample` or
    /// `sample_changed` call (bit `i % 64` of `changed[i / 64]` for `values[i]`), so that the writer
    /// need not compare them itself. The file is the same as `sample`'s.
    pub fn sample_changed(&mut self, cycle: u64, values: &[u64], changed: &[u64]) -> Result<bool, VcdError> {
        self.sample_with(cycle, values, Some(changed))
    }

    fn sample_with(&mut self, cycle: u64, values: &[u64], changed: Option<&[u64]>) -> Result<bool, VcdError> {
        if values.len() != self.signals.len() {
            return Err(VcdError::SampleLength { cycle, expected: self.signals.len(), got: values.len() });
        }
        if let Some(prev) = self.last_seen {
            if cycle <= prev {
                return Err(VcdError::CycleOrder { prev, got: cycle });
            }
        }
        self.last_seen = Some(cycle);
        let hinted = std::mem::replace(&mut self.prev_is_last, false);
        if !self.opts.in_window(cycle) {
            return Ok(false);
        }
        // Every signal has one wire column, so the steady-state comparison below checks the widths too;
        // the first cycle written checks them here.
        if !self.started {
            self.check_widths(cycle, values)?;
        }
        let t = time_of(&self.opts, cycle).ok_or(VcdError::TimeOverflow(cycle))?;
        let half = self.opts.period / 2;
        let th = t.checked_add(half).ok_or(VcdError::TimeOverflow(cycle))?;
        if !self.started {
            self.started = true;
            self.stats.first = Some(cycle);
            self.prev.copy_from_slice(values);
            if cycle == 0 && self.opts.reset_cycles > 0 {
                // Reset prologue from time 0: rst high, every signal unknown.
                self.ts(0)?;
                self.spill()?;
                self.w.begin(SimulationCommand::Dumpvars)?;
                self.scalar_clk(b'1')?;
                self.scalar_rst(b'1')?;
                for i in 0..self.cols.len() {
                    self.write_unknown(i)?;
                }
                self.spill()?;
                self.w.end()?;
                for r in 0..self.opts.reset_cycles {
                    if r > 0 {
                        self.ts(r * self.opts.period)?;
                        self.scalar_clk(b'1')?;
                    }
                    self.ts(r * self.opts.period + half)?;
                    self.scalar_clk(b'0')?;
                }
                self.ts(t)?;
                self.scalar_clk(b'1')?;
                self.scalar_rst(b'0')?;
                for i in 0..self.cols.len() {
                    self.cur[i] = self.col_value(i, values);
                    self.write_col(i)?;
                }
            } else {
                self.ts(t)?;
                self.spill()?;
                self.w.begin(SimulationCommand::Dumpvars)?;
                self.scalar_clk(b'1')?;
                self.scalar_rst(b'0')?;
                for i in 0..self.cols.len() {
                    self.cur[i] = self.col_value(i, values);
                    self.write_col(i)?;
                }
                self.spill()?;
                self.w.end()?;
            }
        } else {
            // Any bit above a signal's width; the signals that changed (the caller's hint, or compared
            // here); then the columns they feed, in column order, each written if its value moved.
            let too_wide = values.iter().zip(&self.above).fold(0, |a, (&v, &m)| a | (v & m));
            if too_wide != 0 {
                self.check_widths(cycle, values)?;
            }
            match changed {
                Some(hint) if hinted && hint.len() == self.sig_mask.len() => self.sig_mask.copy_from_slice(hint),
                _ => changed_signals(&mut self.sig_mask, values, &self.prev),
            }
            // The union of the changed signals' column sets, a group at a time in registers.
            for g in 0..self.groups {
                let mut acc = [0u64; 4];
                for (k, &word) in self.sig_mask.iter().enumerate() {
                    let mut bits = word;
                    while bits != 0 {
                        let sig = k * 64 + bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        let set = &self.affects[sig * self.groups + g];
                        for (a, &x) in acc.iter_mut().zip(set) {
                            *a |= x;
                        }
                    }
                }
                self.col_mask[g * 4..g * 4 + 4].copy_from_slice(&acc);
            }
            self.prev.copy_from_slice(values);
            self.ts(t)?;
            self.scalar_clk(b'1')?;
            let n = self.write_changes(values);
            self.stats.changes += n;
        }
        self.prev_is_last = true;
        self.ts(th)?;
        self.scalar_clk(b'0')?;
        self.stats.cycles += 1;
        self.stats.last = Some(cycle);
        if self.pos >= SPILL_AT {
            self.spill()?;
        }
        Ok(true)
    }

    /// Closes the last cycle (a final rising clock edge at its end) and flushes. A file whose window
    /// saw no cycle (the run ended before it) gets a `$comment` saying so and a `$dumpvars` with every
    /// signal unknown at the window's start, so that it is still complete. To get the sink back, pass
    /// `&mut sink` to [`VcdWriter::new`].
    pub fn finish(mut self) -> Result<VcdStats, VcdError> {
        match self.stats.last {
            Some(last) => {
                let t = time_of(&self.opts, last + 1).ok_or(VcdError::TimeOverflow(last + 1))?;
                self.ts(t)?;
                self.scalar_clk(b'1')?;
            }
            None => {
                let from = self.opts.window.map_or(0, |(a, _)| a);
                let t = time_of(&self.opts, from).ok_or(VcdError::TimeOverflow(from))?;
                let msg = match self.last_seen {
                    Some(c) => format!("no cycle in the window: the run ended at cycle {c}"),
                    None => "no cycle in the window: nothing was sampled".to_string(),
                };
                self.spill()?;
                self.w.comment(&msg)?;
                self.ts(t)?;
                self.spill()?;
                self.w.begin(SimulationCommand::Dumpvars)?;
                self.scalar_clk(b'0')?;
                self.scalar_rst(b'0')?;
                for i in 0..self.cols.len() {
                    self.write_unknown(i)?;
                }
                self.spill()?;
                self.w.end()?;
            }
        }
        self.spill()?;
        self.w.flush()?;
        Ok(self.stats)
    }

    /// The first signal of `values` with a bit above its width, as the error.
    fn check_widths(&self, cycle: u64, values: &[u64]) -> Result<(), VcdError> {
        for (s, &v) in self.signals.iter().zip(values) {
            if s.width < 64 && v >> s.width != 0 {
                return Err(VcdError::ValueTooWide { cycle, name: s.name.to_string(), value: v, width: s.width });
            }
        }
        Ok(())
    }

    /// A column's value in a sample: the signal's value, or for a name column the source's value
    /// (`u64::MAX` while the gate is zero).
    #[inline]
    fn col_value(&self, i: usize, values: &[u64]) -> u64 {
        column_value(&self.sources, i, values)
    }

    // The value-change body is built here byte by byte, a cycle at a time, in exactly the text the `vcd` crate's
    // `timestamp`/`change_*` write (`#T`, `vID`, `bBITS ID`, `sTEXT ID`, one per line): its
    // `fmt`-based writer was 80% of the time of a traced run (every probe, every cycle). The header,
    // `$dumpvars`/`$end` and comments still go through the crate.

    /// Appends `bytes` (variable length: the rare and the long texts).
    fn put(&mut self, bytes: &[u8]) {
        put(&mut self.buf, &mut self.pos, bytes);
    }

    /// `#t`
    fn ts(&mut self, t: u64) -> io::Result<()> {
        let mut digits = itoa::Buffer::new();
        let text = digits.format(t).as_bytes();
        room(&mut self.buf, self.pos, text.len() + 2);
        let buf = &mut self.buf;
        buf[self.pos] = b'#';
        buf[self.pos + 1..self.pos + 1 + text.len()].copy_from_slice(text);
        buf[self.pos + 1 + text.len()] = b'\n';
        self.pos += text.len() + 2;
        Ok(())
    }

    fn scalar_clk(&mut self, v: u8) -> io::Result<()> {
        scalar_line(&mut self.buf, &mut self.pos, v, &self.clk_id);
        Ok(())
    }

    fn scalar_rst(&mut self, v: u8) -> io::Result<()> {
        scalar_line(&mut self.buf, &mut self.pos, v, &self.rst_id);
        Ok(())
    }

    fn write_col(&mut self, i: usize) -> io::Result<()> {
        room(&mut self.buf, self.pos, self.max_line);
        self.pos = put_line(&mut self.buf, self.pos, self.lines[i], self.cur[i], &self.ids[i]);
        Ok(())
    }

    /// Writes the line of each column of `col_mask` whose value moved from `cur` (updating it) and
    /// returns how many. Room for every column's longest line is made once, so that each line is a
    /// few fixed-size stores.
    fn write_changes(&mut self, values: &[u64]) -> u64 {
        room(&mut self.buf, self.pos, self.cols.len() * self.max_line);
        let VcdWriter { buf, pos, ids, cur, sources, col_mask, lines, .. } = self;
        let mut p = *pos;
        let mut n = 0;
        for (k, &word) in col_mask.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let i = k * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let v = column_value(sources, i, values);
                if v == cur[i] {
                    continue;
                }
                cur[i] = v;
                n += 1;
                p = put_line(buf, p, lines[i], v, &ids[i]);
            }
        }
        *pos = p;
        n
    }

    fn write_unknown(&mut self, i: usize) -> io::Result<()> {
        let c = &self.cols[i];
        match c.kind {
            ColKind::Wire { .. } if c.width == 1 => self.put(b"x"),
            ColKind::Wire { .. } => self.put(b"bx "),
            ColKind::Name { .. } => {
                self.put(b"s");
                self.put(NO_NAME.as_bytes());
                self.put(b" ");
            }
        }
        put_id(&mut self.buf, &mut self.pos, &self.ids[i]);
        Ok(())
    }

    /// Writes out what the emitters above built (before anything else writes, and in large pieces).
    fn spill(&mut self) -> io::Result<()> {
        if self.pos > 0 {
            self.w.writer().write_all(&self.buf[..self.pos])?;
            self.pos = 0;
        }
        Ok(())
    }
}

fn write_node<W: Write>(w: &mut vcd::Writer<W>, node: &Node, cols: &[Column]) -> io::Result<()> {
    for item in &node.items {
        match item {
            Item::Var(i) => {
                let c = &cols[*i];
                let leaf = c.name.rsplit('.').next().unwrap_or(&c.name);
                match c.kind {
                    ColKind::Wire { .. } => w.var_def(VarType::Wire, c.width as u32, c.id, leaf, None)?,
                    ColKind::Name { .. } => w.var_def(VarType::String, 1, c.id, leaf, None)?,
                }
            }
            Item::Scope(n) => {
                w.add_module(&n.name)?;
                write_node(w, n, cols)?;
                w.upscope()?;
            }
        }
    }
    Ok(())
}

/// Writes a whole VCD from `samples` (`(cycle, values)` in increasing cycle order) to `out`.
pub fn write_vcd<'a, W: Write>(
    signals: &[Signal],
    samples: impl IntoIterator<Item = (u64, &'a [u64])>,
    opts: &VcdOptions,
    out: W,
) -> Result<VcdStats, VcdError> {
    let mut w = VcdWriter::new(out, signals, opts)?;
    for (c, v) in samples {
        w.sample(c, v)?;
    }
    w.finish()
}

/// The signals whose values differ between two samples, as a bit set (bit `i % 64` of `mask[i / 64]`),
/// compared 64 at a time without a branch per signal (which changes is what a predictor cannot guess).
#[inline]
pub(super) fn changed_signals(mask: &mut [u64], values: &[u64], prev: &[u64]) {
    for ((m, v), p) in mask.iter_mut().zip(values.chunks(64)).zip(prev.chunks(64)) {
        *m = v.iter().zip(p).enumerate().fold(0, |m, (j, (a, b))| m | (((a != b) as u64) << j));
    }
}

/// Column value `v`'s line, written as `kind` says, at `p` (room for the writer's `max_line` bytes
/// there); returns the position after it.
#[inline(always)]
fn put_line(buf: &mut [u8], mut p: usize, kind: LineKind, v: u64, id: &IdLine) -> usize {
    match kind {
        LineKind::Scalar => {
            buf[p] = b'0' + (v & 1) as u8;
            p += 1;
        }
        LineKind::Vector => p = put_binary(buf, p, v),
        LineKind::Name(table) => p = put_name(buf, p, table, v),
    }
    buf[p..p + 16].copy_from_slice(&id.bytes);
    p + id.len
}

/// `b`, the binary digits of `v` without leading zeros (at least one) and ` ` at `p` (room for
/// [`MAX_CHANGE`] bytes there); returns the position after them. Each piece is an 8-byte store: the
/// top byte's digits shifted down to its `r` significant ones (the stores overhang into what the next
/// one overwrites).
#[inline(always)]
fn put_binary(buf: &mut [u8], mut p: usize, v: u64) -> usize {
    let n = (64 - v.leading_zeros()).max(1) as usize;
    let k = n.div_ceil(8);
    let r = n - 8 * (k - 1);
    buf[p] = b'b';
    p += 1;
    let top = u64::from_le_bytes(BINARY[(v >> (8 * (k - 1))) as u8 as usize]) >> (8 * (8 - r));
    buf[p..p + 8].copy_from_slice(&top.to_le_bytes());
    p += r;
    for j in (0..k - 1).rev() {
        buf[p..p + 8].copy_from_slice(&BINARY[(v >> (8 * j)) as u8 as usize]);
        p += 8;
    }
    buf[p] = b' ';
    p + 1
}

/// `s`, the name of `v` in `table` ([`NO_NAME`] for `u64::MAX`, the gate off; `?` and the value for
/// a value without a name) and ` ` at `p`; returns the position after them.
#[inline]
fn put_name(buf: &mut [u8], mut p: usize, table: NameTable, v: u64) -> usize {
    buf[p] = b's';
    p += 1;
    let name = if v == u64::MAX { Some(NO_NAME) } else { table.name(v) };
    match name {
        Some(s) => {
            buf[p..p + s.len()].copy_from_slice(s.as_bytes());
            p += s.len();
        }
        None => {
            let text = format!("?{v}");
            buf[p..p + text.len()].copy_from_slice(text.as_bytes());
            p += text.len();
        }
    }
    buf[p] = b' ';
    p + 1
}

/// Makes room for `n` more bytes at `pos` in `buf`.
#[inline]
fn room(buf: &mut Vec<u8>, pos: usize, n: usize) {
    if buf.len() < pos + n {
        buf.resize(pos + n, 0);
    }
}

/// Appends `bytes` at `pos`.
fn put(buf: &mut Vec<u8>, pos: &mut usize, bytes: &[u8]) {
    room(buf, *pos, bytes.len());
    buf[*pos..*pos + bytes.len()].copy_from_slice(bytes);
    *pos += bytes.len();
}

/// An identifier and its newline at `pos` (one 16-byte store).
#[inline]
fn put_id(buf: &mut Vec<u8>, pos: &mut usize, id: &IdLine) {
    room(buf, *pos, 16);
    buf[*pos..*pos + 16].copy_from_slice(&id.bytes);
    *pos += id.len;
}

/// `vID` and a newline: a 1-bit value change.
#[inline]
fn scalar_line(buf: &mut Vec<u8>, pos: &mut usize, v: u8, id: &IdLine) {
    room(buf, *pos, 1);
    buf[*pos] = v;
    *pos += 1;
    put_id(buf, pos, id);
}

/// Each byte as its eight binary digits, MSB first (ASCII: the VCD's digits and the FST writer's input).
pub(super) static BINARY: [[u8; 8]; 256] = {
    let mut t = [[b'0'; 8]; 256];
    let mut i = 0;
    while i < 256 {
        let mut b = 0;
        while b < 8 {
            if (i >> (7 - b)) & 1 == 1 {
                t[i][b] = b'1';
            }
            b += 1;
        }
        i += 1;
    }
    t
};

#[cfg(test)]
mod emit_tests {
    use super::*;

    #[test]
    fn every_identifier_code_is_written_with_its_newline() {
        for id in [IdCode::from(0u64), IdCode::from(93u64), IdCode::from(94u64 * 94), IdCode::from(u64::MAX)] {
            let line = IdLine::new(id);
            let (mut buf, mut pos) = (Vec::new(), 0);
            scalar_line(&mut buf, &mut pos, b'1', &line);
            assert_eq!(&buf[..pos], format!("1{id}\n").as_bytes());
        }
    }

    /// `sample_changed` with true hints writes the file `sample` writes, with the probe signals and
    /// their name variables, over a whole run and a window (the samples before it unwritten).
    #[test]
    fn hinted_samples_write_the_same_file() {
        let sigs = rtl_model::signals();
        let n = sigs.len();
        let mut r = 0x9e37_79b9_7f4a_7c15u64;
        let mut rows: Vec<Vec<u64>> = Vec::new();
        let mut row = vec![0u64; n];
        for _ in 0..200 {
            for (i, s) in sigs.iter().enumerate() {
                r ^= r << 13;
                r ^= r >> 7;
                r ^= r << 17;
                if r.is_multiple_of(3) {
                    row[i] = if s.width == 64 { r } else { (r >> 5) & ((1 << s.width) - 1) };
                }
            }
            rows.push(row.clone());
        }
        for window in [None, Some((50, 120))] {
            let opts = VcdOptions { window, ..VcdOptions::default() };
            let (mut plain, mut hinted) = (Vec::new(), Vec::new());
            let mut a = VcdWriter::new(&mut plain, sigs, &opts).unwrap();
            let mut b = VcdWriter::new(&mut hinted, sigs, &opts).unwrap();
            let mut mask = vec![0u64; n.div_ceil(64)];
            for (c, v) in rows.iter().enumerate() {
                a.sample(c as u64, v).unwrap();
                if c == 0 {
                    b.sample(0, v).unwrap();
                } else {
                    changed_signals(&mut mask, v, &rows[c - 1]);
                    b.sample_changed(c as u64, v, &mask).unwrap();
                }
            }
            a.finish().unwrap();
            b.finish().unwrap();
            assert!(plain.len() > 10_000);
            assert!(plain == hinted, "window {window:?}");
        }
    }
}
