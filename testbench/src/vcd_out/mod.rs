//! VCD (and FST) output of the cycle model's probe signals (docs/rtl.md section 8), for GTKWave and
//! other waveform viewers.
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
//! # FST
//!
//! [`FstWaveWriter`] writes the same waveform as FST (GTKWave's compressed binary format, through the
//! `fst-writer` crate): the same scopes, names, widths, times, clock edges, reset prologue and window,
//! but no `string` name variables (FST has none; [`crate::gtkw`]'s translate filters name the
//! enumerated buses) and no `$comment`. It keeps at most one value-change block in memory (see
//! [`DEFAULT_FLUSH_BOUND`]). Its header's version and date are fixed strings: the same samples give
//! the same bytes.
//!
//! # Entry points
//!
//! * [`VcdWriter`]: the pure writer: header from a signal list, then one [`VcdWriter::sample`] per cycle.
//! * [`write_vcd`]: samples from an iterator.
//! * [`run_with_vcd`] / [`write_run_vcd`]: run a [`Model`] to the end on a stream while writing the VCD.
//! * [`FstWaveWriter`], [`write_fst`], [`run_with_fst`]: the same for FST.
//! * [`WaveSink`], [`run_with_sink`]: the run loop over any writer, or a pair of them (one run writing
//!   a VCD and an FST).

mod fst;
mod run;
mod threaded;
mod writer;

pub use fst::{write_fst, FstWaveWriter, DEFAULT_FLUSH_BOUND, FST_DATE, FST_VERSION, MAX_FLUSH_BOUND};
pub use run::{
    run_with_fst, run_with_sink, run_with_vcd, write_run_vcd, write_run_vcd_bounded, Record, Recorded, RunOptions,
    VcdRun, WaveSink,
};
pub use threaded::run_with_sink_threaded;
pub use writer::{write_vcd, VarInfo, VcdStats, VcdWriter};

use rtl_model::{ConfigError, ErrorCode, Op, Stall};
use std::io;
use thiserror::Error;

pub use vcd::TimescaleUnit;

/// The default name of the top scope.
pub const TOP_SCOPE: &str = "cde_decoder";
/// The name of the clock variable in the top scope.
pub const CLK: &str = "clk";
/// The name of the reset variable in the top scope.
pub const RST: &str = "rst";
/// The value of a name variable when the value it names is not valid (and during reset).
pub const NO_NAME: &str = "-";

/// A waveform file format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WaveFormat {
    /// Value change dump, text ([`VcdWriter`]).
    #[default]
    Vcd,
    /// GTKWave's fast signal trace, compressed binary ([`FstWaveWriter`]).
    Fst,
}

impl WaveFormat {
    /// The file name extension, without the dot: `vcd` or `fst`.
    pub fn extension(self) -> &'static str {
        match self {
            WaveFormat::Vcd => "vcd",
            WaveFormat::Fst => "fst",
        }
    }

    /// Whether the format has the `string` name variables of [`DERIVED`] (only VCD).
    pub fn has_names(self) -> bool {
        self == WaveFormat::Vcd
    }
}

/// How the VCD (or the FST: the same layout, [`VcdOptions::names`] aside) is laid out. [`Default`] gives `1 ns`, 10 units a cycle, one reset cycle, the whole run,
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
        if last
            .checked_add(self.reset_cycles)
            .and_then(|c| c.checked_add(2))
            .and_then(|c| c.checked_mul(self.period))
            .is_none()
        {
            return bad("window end, reset cycles and period overflow the 64-bit time".to_string());
        }
        Ok(())
    }

    /// The last cycle whose end time fits in 64 bits (the end a window open on the right can have).
    pub fn last_cycle(&self) -> u64 {
        (u64::MAX / self.period.max(1)).saturating_sub(self.reset_cycles).saturating_sub(2)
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
    /// An error of the FST writer other than I/O.
    #[error("cannot write the FST: {0}")]
    Fst(String),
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
        Op::New
        | Op::CloseRight
        | Op::CloseLeft
        | Op::Ref
        | Op::Null
        | Op::Old
        | Op::CloseBoth
        | Op::Start
        | Op::End
        | Op::Fault => {}
    }
}

/// Every code of the error register, `None` first (kept complete by `errors_listed`).
pub const ERRORS: [ErrorCode; 15] = [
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
    ErrorCode::VertexInvalid,
];

/// Does not compile when `ErrorCode` gains a variant: add it to `ERRORS` too.
#[allow(dead_code)]
fn errors_listed(e: ErrorCode) {
    use ErrorCode::*;
    match e {
        None | HeaderInvalid | Integrity | Truncated | MalformedCode | RefOutOfRange | FrontierOverflow
        | FrontierUnderflow | VertexRange | Sequence | DegenerateSeed | CountMismatch | TrailingBits | Watchdog
        | VertexInvalid => {}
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

/// A dotted signal name: every part valid.
pub(crate) fn valid_name(s: &str) -> bool {
    s.split('.').all(valid_component)
}
