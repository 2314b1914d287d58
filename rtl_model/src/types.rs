//! Values that cross stage boundaries, the error register and the performance counters.

use serde::Serialize;
use std::fmt;

/// A clock cycle number, counted from the first cycle after reset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct Cycle(pub u64);

impl fmt::Display for Cycle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Opcodes as the decoder issues them (the rank of the unary code), plus a fault token.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[repr(u8)]
pub enum Op {
    /// NEW: a face with a new vertex (`next_vertex`).
    #[default]
    New = 0,
    /// CLOSE_RIGHT: the face (F[0], F[1], F[2]).
    CloseRight = 1,
    /// CLOSE_LEFT: the face (F[0], F[1], F[n-1]).
    CloseLeft = 2,
    /// REF: the face (F[0], F[1], F[k]) with a vertex further along the frontier.
    Ref = 3,
    /// NULL: no face; the edge F[0] is dead (rotated to the tail).
    Null = 4,
    /// OLD: a face with an already introduced (or isolated) vertex.
    Old = 5,
    /// CLOSE_BOTH: the last face of a three-entry frontier.
    CloseBoth = 6,
    /// START: a new component's seed triangle.
    Start = 7,
    /// END: the end of the command stream.
    End = 8,
    /// Not a command: the decoder met an error at this command and passes it down in order.
    Fault = 15,
}

impl Op {
    /// The opcode of a unary code of rank `r` (a leading-ones count; 8 and above: END).
    #[inline]
    pub fn from_rank(r: u32) -> Op {
        const BY_RANK: [Op; 9] =
            [Op::New, Op::CloseRight, Op::CloseLeft, Op::Ref, Op::Null, Op::Old, Op::CloseBoth, Op::Start, Op::End];
        BY_RANK[r.min(8) as usize]
    }
    /// The command has a payload after its opcode (and status bit): REF, OLD, START, END.
    #[inline]
    pub fn has_payload(self) -> bool {
        const MASK: u32 = 1 << Op::Ref as u32 | 1 << Op::Old as u32 | 1 << Op::Start as u32 | 1 << Op::End as u32;
        (MASK >> (self as u32 & 31)) & 1 != 0
    }
    /// Face-enumerating commands carry a status bit (with STATUS_BITS) and produce a triangle.
    #[inline]
    pub fn is_face(self) -> bool {
        !matches!(self, Op::Null | Op::End | Op::Fault)
    }
    /// The opcode's name as docs/format.md writes it (`CLOSE_RIGHT`).
    pub fn name(self) -> &'static str {
        match self {
            Op::New => "NEW",
            Op::CloseRight => "CLOSE_RIGHT",
            Op::CloseLeft => "CLOSE_LEFT",
            Op::Ref => "REF",
            Op::Null => "NULL",
            Op::Old => "OLD",
            Op::CloseBoth => "CLOSE_BOTH",
            Op::Start => "START",
            Op::End => "END",
            Op::Fault => "FAULT",
        }
    }
}

/// Flag bits of a decoded command.
pub mod cmdflag {
    /// The status bit (deleted face).
    pub const STATUS: u8 = 1;
    /// REF: kill_right.
    pub const KILL_RIGHT: u8 = 2;
    /// REF: kill_left.
    pub const KILL_LEFT: u8 = 4;
    /// START: corner i is OLD (bit 3 + i); clear = NEW.
    pub const CORNER_OLD0: u8 = 8;
}

/// One decoded command, as it sits in the command queue.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Cmd {
    /// The opcode.
    pub op: Op,
    /// Flag bits ([`cmdflag`]).
    pub flags: u8,
    /// Bits the command occupies.
    pub len: u8,
    /// Fault tokens: the error code.
    pub fault: ErrorCode,
    /// Command index (0-based; implicit steps are not commands).
    pub index: u64,
    /// Bit offset of the command in the command stream.
    pub bit: u64,
    /// REF: signed distance d. END: bits left after it. Fault: detail.
    pub d: i64,
    /// OLD: ids[0]; START: the three corners' ids (OLD corners only).
    pub ids: [u32; 3],
}

impl Cmd {
    /// The status bit (STATUS_BITS): the face is deleted.
    #[inline]
    pub fn status(&self) -> bool {
        self.flags & cmdflag::STATUS != 0
    }
}

/// A face as the model emits it (or suppresses it, when its status bit is set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub struct Triangle {
    /// The vertex ids.
    pub v: [u32; 3],
    /// The opcode of the command that enumerated it.
    pub op: Op,
    /// Index of the command that enumerated it.
    pub command: u64,
    /// The status bit was set: a deleted face (suppressed, not emitted).
    pub deleted: bool,
}

/// One vertex record from the vertex array, in first-appearance order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub struct VertexRecord {
    /// The record's index in the vertex array (its vertex id).
    pub index: u32,
    /// Quantized x, y, z.
    pub q: [u32; 3],
    /// `0 r5 g5 b5` when the stream has colours, else 0.
    pub colour: u16,
}

/// The error register's codes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[repr(u8)]
pub enum ErrorCode {
    /// No error.
    #[default]
    None = 0,
    /// The header fails a rule of docs/format.md section 1 (detail: which check, see [`HeaderCheck`]).
    HeaderInvalid = 1,
    /// The stored CRC-32 differs from the one computed over the stream (detail: computed << 32 | stored).
    Integrity = 2,
    /// A command runs past the end of the command stream, or the stream ends without END (detail: bits needed, 0 = END missing).
    Truncated = 3,
    /// A code no command has (an Elias-gamma magnitude of 0 or above 2^31).
    MalformedCode = 4,
    /// A REF offset outside 2 ..= n-1 or not canonical (detail: d).
    RefOutOfRange = 5,
    /// The frontier would grow beyond the RAM depth or the header's max_frontier (detail: length << 32 | limit).
    FrontierOverflow = 6,
    /// A CLOSE on a frontier too short for it (detail: length).
    FrontierUnderflow = 7,
    /// NEW past the vertex array, or OLD naming a vertex not yet introduced and not isolated (detail: id).
    VertexRange = 8,
    /// START or END while the frontier has a live edge, or a face/NULL outside a component.
    Sequence = 9,
    /// A START whose corners repeat a vertex (detail: the id).
    DegenerateSeed = 10,
    /// END with counts that differ from the header's (detail: which: 1 vertices, 2 triangles, 3 commands, 4 components).
    CountMismatch = 11,
    /// Bits after END (detail: how many).
    TrailingBits = 12,
    /// No progress for `watchdog_idle_cycles`, or the cycle budget derived from the stream length ran out.
    Watchdog = 13,
    /// Format version 2: a malformed vertex or override section (a residual width beyond its channel, a
    /// value off the grid, the section ending inside a record or bits left after it, override ids not
    /// increasing or out of range; detail: the vertex index, or the override's id).
    VertexInvalid = 14,
}

impl ErrorCode {
    /// The code's name as docs/rtl.md section 5 writes it (`ref_out_of_range`).
    pub fn name(self) -> &'static str {
        match self {
            ErrorCode::None => "none",
            ErrorCode::HeaderInvalid => "header_invalid",
            ErrorCode::Integrity => "integrity",
            ErrorCode::Truncated => "truncated",
            ErrorCode::MalformedCode => "malformed_code",
            ErrorCode::RefOutOfRange => "ref_out_of_range",
            ErrorCode::FrontierOverflow => "frontier_overflow",
            ErrorCode::FrontierUnderflow => "frontier_underflow",
            ErrorCode::VertexRange => "vertex_range",
            ErrorCode::Sequence => "sequence",
            ErrorCode::DegenerateSeed => "degenerate_seed",
            ErrorCode::CountMismatch => "count_mismatch",
            ErrorCode::TrailingBits => "trailing_bits",
            ErrorCode::Watchdog => "watchdog",
            ErrorCode::VertexInvalid => "vertex_invalid",
        }
    }
}

/// Which header check failed (the detail of [`ErrorCode::HeaderInvalid`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum HeaderCheck {
    /// Fewer than 96 bytes.
    TooShort = 1,
    /// The magic is not `CDEB`.
    Magic = 2,
    /// An unsupported version.
    Version = 3,
    /// Unknown flag bits.
    Flags = 4,
    /// `quant_bits` outside 1..=16.
    QuantBits = 5,
    /// Reserved bytes not zero.
    Reserved = 6,
    /// A bounding-box coordinate is not finite.
    BboxNotFinite = 7,
    /// The bounding box's minimum exceeds its maximum.
    BboxOrder = 8,
    /// `vertex_count` above 2^31 - 2.
    VertexCount = 9,
    /// `isolated` above `vertex_count`.
    Isolated = 10,
    /// `command_count` above `command_bits` (every command takes at least one bit).
    CommandCount = 11,
    /// `triangle_count` above `command_count`.
    TriangleCount = 12,
    /// `component_count` above `triangle_count`.
    ComponentCount = 13,
    /// `max_frontier` above `command_count + 3`.
    MaxFrontier = 14,
    /// The stream length differs from the header's (the DMA descriptor's length).
    Length = 15,
    /// Version 2: `window_bits` outside 1..=24, or beyond the hardware's window RAM
    /// (`vertex_window_bits`).
    Window = 16,
    /// Version 2: `override_count` above `vertex_count`.
    OverrideCount = 17,
    /// Version 2: `vertex_bits` outside what `vertex_count` records can take.
    VertexBits = 18,
}

/// The sticky error register.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ErrorInfo {
    /// The error code (the first error wins).
    pub code: ErrorCode,
    /// Cycle in which the fault was detected.
    pub cycle: Cycle,
    /// Index of the command that failed (0 for header faults).
    pub command: u64,
    /// Bit offset of that command in the command stream.
    pub bit: u64,
    /// Code-specific detail (docs/rtl.md section 5).
    pub detail: u64,
}

impl fmt::Display for ErrorInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "error {} (code {}) at cycle {}, command {}, bit {}, detail {:#x}",
            self.code.name(),
            self.code as u8,
            self.cycle,
            self.command,
            self.bit,
            self.detail
        )
    }
}

/// Why the frontier controller retired no command in a cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[repr(u8)]
pub enum Stall {
    /// A command retired: not a stall.
    #[default]
    None = 0,
    /// No decoded command available (memory latency or bandwidth, decoder waiting for bits).
    InputStarvation = 1,
    /// The triangle output is full: the downstream (or the vertex-before-triangle rule) holds it.
    OutputBackpressure = 2,
    /// An entry the command needs is still in the RAM (window refill, REF read) or the tail buffer is full.
    FrontierHazard = 3,
    /// The cycle went to implicit dead-head steps only.
    ImplicitStep = 4,
    /// Header fetch and check, pipeline fill, the end-of-stream CRC check and output drain.
    Other = 5,
    /// The triangle output is full because its head waits for its vertices' records (the vertex
    /// channel, i.e. the vertex array's share of the memory bandwidth, is behind).
    VertexWait = 6,
}

/// The performance counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Perf {
    /// Cycles from reset to `done` or `error`, inclusive.
    pub cycles: u64,
    /// Commands retired.
    pub commands: u64,
    /// Triangles emitted.
    pub triangles: u64,
    /// Deleted faces dropped by the status-bit filter.
    pub suppressed: u64,
    /// Stall cycles: no decoded command.
    pub stall_input_starvation: u64,
    /// Stall cycles: the face cannot enter ASM.
    pub stall_output_backpressure: u64,
    /// Stall cycles: an entry still in the RAM, or the tail buffer full.
    pub stall_frontier_hazard: u64,
    /// Stall cycles: implicit steps only.
    pub stall_implicit_step: u64,
    /// Stall cycles: the output FIFO waits for its head's vertex records.
    pub stall_vertex_wait: u64,
    /// Stall cycles: header, pipeline fill, CRC zero feed, drain.
    pub stall_other: u64,
    /// Implicit steps performed (rotations + compactions), fused into command cycles or not.
    pub implicit_steps: u64,
    /// Implicit steps that rotated a dead head to the tail.
    pub rotations: u64,
    /// Implicit steps that compacted a dead head away.
    pub compactions: u64,
    /// REFs whose target (or killed neighbour) came from the RAM.
    pub ref_ram_reads: u64,
    /// Cycles a REF waited for its target to be read from the RAM (part of the frontier hazard stalls).
    pub ref_ram_waits: u64,
    /// Memory read requests issued.
    pub mem_requests: u64,
    /// Vertex records delivered.
    pub vertices: u64,
    /// Largest frontier length reached.
    pub max_frontier: u64,
    /// Cycles the triangle output held a triangle back for its vertices' records.
    pub vertex_wait_cycles: u64,
}

impl Perf {
    /// Stall cycles of every cause (`cycles = commands + stalls`).
    pub fn stalls(&self) -> u64 {
        self.stall_input_starvation
            + self.stall_output_backpressure
            + self.stall_frontier_hazard
            + self.stall_implicit_step
            + self.stall_vertex_wait
            + self.stall_other
    }
    /// Commands retired per cycle (0 before the first cycle).
    pub fn commands_per_cycle(&self) -> f64 {
        if self.cycles == 0 {
            0.0
        } else {
            self.commands as f64 / self.cycles as f64
        }
    }
}

/// The model's inputs in one cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Inputs {
    /// Synchronous reset: every register takes its reset value at the end of the cycle.
    pub rst: bool,
    /// The downstream accepts a triangle this cycle.
    pub tri_ready: bool,
    /// The downstream accepts a vertex record this cycle.
    pub vtx_ready: bool,
    /// The memory accepts a read request this cycle (its ARREADY): low cycles are the memory busy
    /// with others (arbitration, refresh), which the decoder sees as latency jitter. A request is
    /// issued when the fetch unit's `mem.req_valid` and this are both high.
    pub mem_ready: bool,
}

/// `(tri_ready, vtx_ready)`: the downstream's readiness, the memory always ready, no reset.
impl From<(bool, bool)> for Inputs {
    fn from((tri_ready, vtx_ready): (bool, bool)) -> Self {
        Inputs { rst: false, tri_ready, vtx_ready, mem_ready: true }
    }
}

/// `(tri_ready, vtx_ready, mem_ready)`, no reset.
impl From<(bool, bool, bool)> for Inputs {
    fn from((tri_ready, vtx_ready, mem_ready): (bool, bool, bool)) -> Self {
        Inputs { rst: false, tri_ready, vtx_ready, mem_ready }
    }
}

impl Default for Inputs {
    fn default() -> Self {
        Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: true }
    }
}

/// What happened at the model's ports in one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outputs {
    /// A triangle transferred to the downstream.
    pub tri: Option<Triangle>,
    /// A vertex record transferred to the downstream.
    pub vtx: Option<VertexRecord>,
    /// Debug port: a deleted face dropped by the status-bit filter.
    pub suppressed: Option<Triangle>,
    /// Debug port: the command the frontier controller retired.
    pub retired: Option<(u64, Op)>,
    /// `done` (registered): the stream decoded, checked and delivered.
    pub done: bool,
    /// `error` (registered): the error register is set.
    pub error: bool,
}
