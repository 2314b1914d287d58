//! VCD output of the cycle model's probe signals (docs/rtl.md section 8), for GTKWave and other
//! waveform viewers.
//!
//! # What the file looks like
//!
//! * `$timescale` [`VcdOptions::timescale`] [`VcdOptions::unit`] (default `1 ns`); one model cycle lasts
//!   [`VcdOptions::period`] units (default 10). With `R` = [`VcdOptions::reset_cycles`] (default 1), cycle
//!   `c` occupies `[(c + R) * period, (c + R + 1) * period)`: see [`time_of`]. Its values are written at
//!   its start, together with the rising edge of `clk`; `clk` falls in the middle of the cycle. So
//!   the value a viewer shows at `time_of(c) + period / 2` is the model's value *during* cycle `c`
//!   (registers before the edge that ends it, wires as computed in it).
//! * Scopes: a top `$scope module` [`VcdOptions::top`] (default [`TOP_SCOPE`]) holding `clk` and `rst`,
//!   then one `$scope module` per dotted prefix of the model's signal names: `frontier.head` is
//!   `cde_decoder.frontier.head`, `fram.b0.rd_en` is `cde_decoder.fram.b0.rd_en`.
//! * Reset: when the file starts at cycle 0, it starts with `R` reset cycles: `rst` high, every model
//!   signal `x` (its register has not been reset yet), names `-`. The model itself is created in its
//!   reset state, so cycle 0 is the first cycle after the reset (as docs/rtl.md section 2 says).
//! * Names: next to the numeric signals, `string` variables ([`VcdOptions::names`]) carry the names of
//!   enumerated values: `dec.opcode_name`, `cmdq.head_opcode_name` and `fc.retire_opcode_name`
//!   ([`Op::name`], `-` when the opcode is not valid that cycle), `fc.stall_name` (the stall causes of
//!   docs/rtl.md section 6, `none` when a command retired) and `err.code_name` ([`ErrorCode::name`]).
//!   See [`DERIVED`].
//! * `$dumpvars` holds the initial value of every variable; after it, a timestep lists only the
//!   variables that changed. Vectors are written without leading zeros (`b101`, zero-extended by the
//!   reader); 1-bit signals as scalars.
//! * Nothing run-dependent: no `$date`, no `$version`; the same samples give the same bytes.
//! * A cycle window ([`VcdOptions::window`]): only cycles `from ..= to` are written; `$dumpvars` then
//!   holds the values of cycle `from` (at `time_of(from)`).
//!
//! The writer streams: it keeps one sample (the previous cycle's values), whatever the run's length.
//!
//! # Entry points
//!
//! * [`VcdWriter`]: the pure writer: header from a signal list, then one [`VcdWriter::sample`] per cycle.
//! * [`write_vcd`]: samples from an iterator.
//! * [`run_with_vcd`] / [`write_run_vcd`]: run a [`Model`] to the end on a stream while writing the VCD.

use rtl_model::{Config, ConfigError, ErrorCode, Inputs, Model, Op, RunResult, Signal, Stall};
use std::borrow::Cow;
use std::io::{self, BufWriter, Write};
use thiserror::Error;
use vcd::{IdCode, SimulationCommand, Value, VarType};

pub use vcd::TimescaleUnit;

/// The default name of the top scope.
pub const TOP_SCOPE: &str = "cde_decoder";
/// The name of the clock variable in the top scope.
pub const CLK: &str = "clk";
/// The name of the reset variable in the top scope.
pub const RST: &str = "rst";
/// The value of a name variable when the value it names is not valid (and during reset).
pub const NO_NAME: &str = "-";

/// How the VCD is laid out. [`Default`] gives `1 ns`, 10 units a cycle, one reset cycle, the whole run,
/// name variables on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VcdOptions {
    /// Name of the top scope (no whitespace, no dots).
    pub top: String,
    /// `$timescale` magnitude: 1, 10 or 100.
    pub timescale: u32,
    /// `$timescale` unit.
    pub unit: TimescaleUnit,
    /// Time units per model cycle: even, at least 2 (the clock falls at `period / 2`).
    pub period: u64,
    /// Reset cycles written before cycle 0 (when cycle 0 is in the window); they also shift every
    /// cycle's time (see [`time_of`]), with or without a window, so times agree between files.
    pub reset_cycles: u64,
    /// Write only the cycles in `from ..= to` (inclusive); `None`: every cycle.
    pub window: Option<(u64, u64)>,
    /// Add the `string` variables of [`DERIVED`] (opcode, stall and error names).
    pub names: bool,
}

impl Default for VcdOptions {
    fn default() -> Self {
        VcdOptions {
            top: TOP_SCOPE.to_string(),
            timescale: 1,
            unit: TimescaleUnit::NS,
            period: 10,
            reset_cycles: 1,
            window: None,
            names: true,
        }
    }
}

impl VcdOptions {
    /// Checks the options (also done by [`VcdWriter::new`]).
    pub fn validate(&self) -> Result<(), VcdError> {
        let bad = |m: String| Err(VcdError::Options(m));
        if !matches!(self.timescale, 1 | 10 | 100) {
            return bad(format!("timescale {} (must be 1, 10 or 100)", self.timescale));
        }
        if self.period < 2 || !self.period.is_multiple_of(2) {
            return bad(format!("period {} (must be even and at least 2)", self.period));
        }
        if !valid_component(&self.top) {
            return bad(format!("top scope name {:?}", self.top));
        }
        if let Some((a, b)) = self.window {
            if a > b {
                return bad(format!("window {a}..={b} is empty"));
            }
        }
        // With a window, the latest time the file can need (the end of its last cycle) must fit; without
        // one, a sample whose time overflows is an error when it comes.
        let last = self.window.map_or(0, |(_, b)| b);
        if last.checked_add(self.reset_cycles).and_then(|c| c.checked_add(2)).and_then(|c| c.checked_mul(self.period)).is_none() {
            return bad("window end, reset cycles and period overflow the 64-bit time".to_string());
        }
        Ok(())
    }

    /// Whether cycle `c` is written.
    pub fn in_window(&self, c: u64) -> bool {
        self.window.is_none_or(|(a, b)| (a..=b).contains(&c))
    }
}

/// The VCD time at which cycle `cycle` starts: `(cycle + reset_cycles) * period` (`None` on overflow).
/// A viewer shows the cycle's values from there to `time_of(cycle + 1)`; its middle,
/// `time_of(cycle) + period / 2`, is where the clock falls and the safe point to sample.
pub fn time_of(opts: &VcdOptions, cycle: u64) -> Option<u64> {
    cycle.checked_add(opts.reset_cycles)?.checked_mul(opts.period)
}

/// What went wrong while writing a VCD.
#[derive(Debug, Error)]
pub enum VcdError {
    #[error("cannot write the VCD: {0}")]
    Io(#[from] io::Error),
    #[error("invalid hardware configuration: {0}")]
    Config(#[from] ConfigError),
    #[error("invalid VCD options: {0}")]
    Options(String),
    #[error("invalid signal name {0:?} (dotted, non-empty parts, printable ASCII without spaces)")]
    BadName(String),
    #[error("signal {name:?} has width {width}, outside 1..=64")]
    BadWidth { name: String, width: u8 },
    #[error("signal {0:?} is declared twice")]
    Duplicate(String),
    #[error("no signal named {0:?}")]
    UnknownSignal(String),
    #[error("cycle {cycle}: {got} values for {expected} signals")]
    SampleLength { cycle: u64, expected: usize, got: usize },
    #[error("cycle {cycle}: value {value:#x} of {name} does not fit in {width} bits")]
    ValueTooWide { cycle: u64, name: String, value: u64, width: u8 },
    #[error("cycle {got} sampled after cycle {prev}: cycles must increase")]
    CycleOrder { prev: u64, got: u64 },
    #[error("cycle {0}: its time overflows 64 bits")]
    TimeOverflow(u64),
}

impl From<VcdError> for io::Error {
    fn from(e: VcdError) -> io::Error {
        match e {
            VcdError::Io(e) => e,
            VcdError::Config(_) | VcdError::Options(_) | VcdError::UnknownSignal(_) => {
                io::Error::new(io::ErrorKind::InvalidInput, e)
            }
            other => io::Error::new(io::ErrorKind::InvalidData, other),
        }
    }
}

/// Which value set a name variable uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NameTable {
    /// [`Op::name`].
    Op,
    /// [`ErrorCode::name`].
    Error,
    /// [`stall_name`].
    Stall,
}

impl NameTable {
    /// The name of `value`, `None` if no value of the enumeration has it.
    pub fn name(self, value: u64) -> Option<&'static str> {
        match self {
            NameTable::Op => op_name(value),
            NameTable::Error => error_name(value),
            NameTable::Stall => stall_name(value),
        }
    }

    /// Every `(value, name)` pair, in value order (for translate filters).
    pub fn entries(self) -> Vec<(u64, &'static str)> {
        let mut v: Vec<(u64, &'static str)> = match self {
            NameTable::Op => OPS.iter().map(|&o| (o as u64, o.name())).collect(),
            NameTable::Error => ERRORS.iter().map(|&e| (e as u64, e.name())).collect(),
            NameTable::Stall => STALLS.iter().map(|&s| (s as u64, stall_label(s))).collect(),
        };
        v.sort_unstable();
        v
    }
}

/// A `string` variable derived from a numeric signal: its value is the name of the source's value
/// while the gate signal (if any) is non-zero, [`NO_NAME`] otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Derived {
    pub name: &'static str,
    pub source: &'static str,
    pub gate: Option<&'static str>,
    pub table: NameTable,
}

/// The name variables added next to their sources (when both exist in the signal list).
pub const DERIVED: &[Derived] = &[
    Derived { name: "dec.opcode_name", source: "dec.opcode", gate: Some("dec.valid"), table: NameTable::Op },
    Derived {
        name: "cmdq.head_opcode_name",
        source: "cmdq.head_opcode",
        gate: Some("cmdq.count"),
        table: NameTable::Op,
    },
    Derived {
        name: "fc.retire_opcode_name",
        source: "fc.retire_opcode",
        gate: Some("fc.retire"),
        table: NameTable::Op,
    },
    Derived { name: "fc.stall_name", source: "fc.stall_cause", gate: None, table: NameTable::Stall },
    Derived { name: "err.code_name", source: "err.code", gate: None, table: NameTable::Error },
];

const OPS: [Op; 10] =
    [Op::New, Op::CloseRight, Op::CloseLeft, Op::Ref, Op::Null, Op::Old, Op::CloseBoth, Op::Start, Op::End, Op::Fault];

/// Does not compile when `Op` gains a variant: add it to `OPS` too.
#[allow(dead_code)]
fn ops_listed(o: Op) {
    match o {
        Op::New | Op::CloseRight | Op::CloseLeft | Op::Ref | Op::Null | Op::Old | Op::CloseBoth | Op::Start | Op::End | Op::Fault => {}
    }
}

/// Every code of the error register, `None` first (kept complete by `errors_listed`).
pub const ERRORS: [ErrorCode; 14] = [
    ErrorCode::None,
    ErrorCode::HeaderInvalid,
    ErrorCode::Integrity,
    ErrorCode::Truncated,
    ErrorCode::MalformedCode,
    ErrorCode::RefOutOfRange,
    ErrorCode::FrontierOverflow,
    ErrorCode::FrontierUnderflow,
    ErrorCode::VertexRange,
    ErrorCode::Sequence,
    ErrorCode::DegenerateSeed,
    ErrorCode::CountMismatch,
    ErrorCode::TrailingBits,
    ErrorCode::Watchdog,
];

/// Does not compile when `ErrorCode` gains a variant: add it to `ERRORS` too.
#[allow(dead_code)]
fn errors_listed(e: ErrorCode) {
    use ErrorCode::*;
    match e {
        None | HeaderInvalid | Integrity | Truncated | MalformedCode | RefOutOfRange | FrontierOverflow
        | FrontierUnderflow | VertexRange | Sequence | DegenerateSeed | CountMismatch | TrailingBits | Watchdog => {}
    }
}

const STALLS: [Stall; 7] = [
    Stall::None,
    Stall::InputStarvation,
    Stall::OutputBackpressure,
    Stall::FrontierHazard,
    Stall::ImplicitStep,
    Stall::Other,
    Stall::VertexWait,
];

/// The stall causes' names, as in docs/rtl.md section 6 (`none`: a command retired).
fn stall_label(s: Stall) -> &'static str {
    match s {
        Stall::None => "none",
        Stall::InputStarvation => "input_starvation",
        Stall::OutputBackpressure => "output_backpressure",
        Stall::FrontierHazard => "frontier_hazard",
        Stall::ImplicitStep => "implicit_step",
        Stall::Other => "other",
        Stall::VertexWait => "vertex_wait",
    }
}

/// The opcode with value `v` (as `dec.opcode` carries it), by [`Op::name`].
pub fn op_name(v: u64) -> Option<&'static str> {
    OPS.iter().find(|&&o| o as u64 == v).map(|o| o.name())
}

/// The error code with value `v` (as `err.code` carries it), by [`ErrorCode::name`].
pub fn error_name(v: u64) -> Option<&'static str> {
    ERRORS.iter().find(|&&e| e as u64 == v).map(|e| e.name())
}

/// The stall cause with value `v` (as `fc.stall_cause` carries it).
pub fn stall_name(v: u64) -> Option<&'static str> {
    STALLS.iter().find(|&&s| s as u64 == v).map(|&s| stall_label(s))
}

/// A dotted name's part: printable ASCII, no whitespace, no dot, non-empty.
fn valid_component(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_graphic() && b != b'.')
}

fn valid_name(s: &str) -> bool {
    s.split('.').all(valid_component)
}

/// One variable of the file (besides `clk` and `rst`).
#[derive(Clone, Debug)]
enum ColKind {
    /// The model signal at this index of the sample.
    Wire { src: usize },
    /// A name variable.
    Name { src: usize, gate: Option<usize>, table: NameTable },
}

#[derive(Clone, Debug)]
struct Column {
    /// Full dotted name under the top scope.
    name: String,
    width: u8,
    kind: ColKind,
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
struct Node {
    name: String,
    items: Vec<Item>,
}

enum Item {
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
    bits: Vec<Value>,
}

impl<W: Write> VcdWriter<W> {
    /// Validates the options and the signal list (names as [`rtl_model::signals`] gives them, widths
    /// 1..=64, no duplicates) and writes the header up to `$enddefinitions`.
    pub fn new(out: W, signals: &[Signal], opts: &VcdOptions) -> Result<VcdWriter<W>, VcdError> {
        opts.validate()?;
        let find = |n: &str| signals.iter().position(|s| s.name == n);
        let mut cols = Vec::new();
        for (i, s) in signals.iter().enumerate() {
            if !valid_name(s.name) {
                return Err(VcdError::BadName(s.name.to_string()));
            }
            if !(1..=64).contains(&s.width) {
                return Err(VcdError::BadWidth { name: s.name.to_string(), width: s.width });
            }
            cols.push(Column { name: s.name.to_string(), width: s.width, kind: ColKind::Wire { src: i }, id: IdCode::FIRST });
            if opts.names {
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
        // Identifier codes: clk, rst, then the columns in signal order.
        let clk = IdCode::from(0u64);
        let rst = IdCode::from(1u64);
        for (i, c) in cols.iter_mut().enumerate() {
            c.id = IdCode::from(i as u64 + 2);
        }
        let mut root = Node::default();
        for (i, c) in cols.iter().enumerate() {
            let parts: Vec<&str> = c.name.split('.').collect();
            // Every part but the last is a scope (split yields at least one part).
            root.insert(&parts[..parts.len() - 1], i);
        }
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
            bits: Vec::with_capacity(64),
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
            VarInfo { path: format!("{top}.{CLK}"), id: self.clk.to_string(), width: 1, is_string: false, signal: None },
            VarInfo { path: format!("{top}.{RST}"), id: self.rst.to_string(), width: 1, is_string: false, signal: None },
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
                self.w.timestamp(0)?;
                self.w.begin(SimulationCommand::Dumpvars)?;
                self.w.change_scalar(self.clk, Value::V1)?;
                self.w.change_scalar(self.rst, Value::V1)?;
                for i in 0..self.cols.len() {
                    self.write_unknown(i)?;
                }
                self.w.end()?;
                for r in 0..self.opts.reset_cycles {
                    if r > 0 {
                        self.w.timestamp(r * self.opts.period)?;
                        self.w.change_scalar(self.clk, Value::V1)?;
                    }
                    self.w.timestamp(r * self.opts.period + half)?;
                    self.w.change_scalar(self.clk, Value::V0)?;
                }
                self.w.timestamp(t)?;
                self.w.change_scalar(self.clk, Value::V1)?;
                self.w.change_scalar(self.rst, Value::V0)?;
                for i in 0..self.cols.len() {
                    self.cur[i] = self.col_value(i, values);
                    self.write_col(i)?;
                }
            } else {
                self.w.timestamp(t)?;
                self.w.begin(SimulationCommand::Dumpvars)?;
                self.w.change_scalar(self.clk, Value::V1)?;
                self.w.change_scalar(self.rst, Value::V0)?;
                for i in 0..self.cols.len() {
                    self.cur[i] = self.col_value(i, values);
                    self.write_col(i)?;
                }
                self.w.end()?;
            }
        } else {
            self.w.timestamp(t)?;
            self.w.change_scalar(self.clk, Value::V1)?;
            for i in 0..self.cols.len() {
                let v = self.col_value(i, values);
                if v != self.cur[i] {
                    self.cur[i] = v;
                    self.write_col(i)?;
                    self.stats.changes += 1;
                }
            }
        }
        self.w.timestamp(th)?;
        self.w.change_scalar(self.clk, Value::V0)?;
        self.stats.cycles += 1;
        self.stats.last = Some(cycle);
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
                self.w.timestamp(t)?;
                self.w.change_scalar(self.clk, Value::V1)?;
            }
            None => {
                let from = self.opts.window.map_or(0, |(a, _)| a);
                let t = time_of(&self.opts, from).ok_or(VcdError::TimeOverflow(from))?;
                let msg = match self.last_seen {
                    Some(c) => format!("no cycle in the window: the run ended at cycle {c}"),
                    None => "no cycle in the window: nothing was sampled".to_string(),
                };
                self.w.comment(&msg)?;
                self.w.timestamp(t)?;
                self.w.begin(SimulationCommand::Dumpvars)?;
                self.w.change_scalar(self.clk, Value::V0)?;
                self.w.change_scalar(self.rst, Value::V0)?;
                for i in 0..self.cols.len() {
                    self.write_unknown(i)?;
                }
                self.w.end()?;
            }
        }
        self.w.flush()?;
        Ok(self.stats)
    }

    /// A column's value in a sample: the signal's value, or for a name column the source's value
    /// (`u64::MAX` while the gate is zero).
    #[inline]
    fn col_value(&self, i: usize, values: &[u64]) -> u64 {
        match self.cols[i].kind {
            ColKind::Wire { src } => values[src],
            ColKind::Name { src, gate, .. } => match gate {
                Some(g) if values[g] == 0 => u64::MAX,
                _ => values[src],
            },
        }
    }

    fn write_col(&mut self, i: usize) -> io::Result<()> {
        let c = &self.cols[i];
        let v = self.cur[i];
        match c.kind {
            ColKind::Wire { .. } if c.width == 1 => {
                self.w.change_scalar(c.id, if v & 1 == 1 { Value::V1 } else { Value::V0 })
            }
            ColKind::Wire { .. } => {
                let n = (64 - v.leading_zeros()).max(1);
                self.bits.clear();
                self.bits.extend((0..n).rev().map(|b| if (v >> b) & 1 == 1 { Value::V1 } else { Value::V0 }));
                self.w.change_vector(c.id, self.bits.iter().copied())
            }
            ColKind::Name { table, .. } => {
                let s: Cow<'static, str> = if v == u64::MAX {
                    Cow::Borrowed(NO_NAME)
                } else {
                    match table.name(v) {
                        Some(n) => Cow::Borrowed(n),
                        None => Cow::Owned(format!("?{v}")),
                    }
                };
                self.w.change_string(c.id, &s)
            }
        }
    }

    fn write_unknown(&mut self, i: usize) -> io::Result<()> {
        let c = &self.cols[i];
        match c.kind {
            ColKind::Wire { .. } if c.width == 1 => self.w.change_scalar(c.id, Value::X),
            ColKind::Wire { .. } => self.w.change_vector(c.id, [Value::X]),
            ColKind::Name { .. } => self.w.change_string(c.id, NO_NAME),
        }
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
