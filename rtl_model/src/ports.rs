//! The stages' ports: for each stage of docs/rtl.md its input (`XxxIn`: what it reads from outside
//! itself in a cycle, the configuration parameters it needs included) and output (`XxxOut`: what it
//! drives) as plain structs, and the plain values that travel on them. A leaf module: the stage files
//! import only this, `types`, `config`, `bits` and `format`, never each other or `model`, which alone
//! wires outputs to inputs.
//!
//! Conventions, which the Verilog port lists follow: a field is a port (or a bundle of ports with the
//! field's name as prefix, `req` = `req_valid`, `req_stream`, `req_addr`); an `Option` is a valid
//! signal with its payload (`None`: valid low); a `&` is a bundle read in place (no copy in the model).
//! `XxxIn` holds what the stage's phase A reads: registers of other stages, top-level inputs and
//! parameters. Inputs that are another stage's combinational outputs of the same cycle are only
//! sampled at the clock edge (phase B) and sit in a separate `XxxEdgeIn`, so that no phase A reads
//! another's phase A (docs/rtl.md section 2).

use crate::config::FrontierConfig;
use crate::format::{FLAG_COLOURS, FLAG_STATUS_BITS};
use crate::types::{Cmd, Cycle, ErrorCode, Inputs, Op, Stall, Triangle, VertexRecord};

/// The dead-edge flag of a frontier entry (the edge from it to the next entry has no unvisited face).
pub const DEAD: u32 = 1 << 31;
/// The vertex id of a frontier entry (the low 31 bits).
pub const ID: u32 = DEAD - 1;

/// Which read stream a memory request belongs to (`req_stream`, `rsp_stream`: 2 bits).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum StreamId {
    /// The 96 header bytes.
    #[default]
    Header = 0,
    /// The command stream (`cmd_off .. len`, the CRC included).
    Command = 1,
    /// The vertex array (`96 .. cmd_off`; in version 2 the header's last 16 bytes, then the vertex
    /// section).
    Vertex = 2,
    /// Version 2: the override section (`ovr_off .. len - 4`), for the vertex channel only (the command
    /// stream's words carry the same bytes to the CRC).
    Override = 3,
}

/// A memory read request (one word).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemReq {
    /// The stream that issued it.
    pub stream: StreamId,
    /// Word address (byte address / word_bytes).
    pub addr: u64,
}

/// A memory read response, `read_latency` cycles after its request.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemRsp {
    /// The stream that issued the request.
    pub stream: StreamId,
    /// Word address (byte address / word_bytes).
    pub addr: u64,
    /// The word's bytes, first byte in the top 8 bits (MSB-aligned); bytes past the image read as 0.
    pub data: u128,
}

/// A word in a word FIFO: `(address, data)`, the data MSB-aligned as in [`MemRsp`].
pub type Word = (u64, u128);

/// The parsed and checked header, with the values the stages derive from it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Hdr {
    /// Format version (1 or 2).
    pub version: u16,
    /// Version 2: predictions reach back `2^window_bits` records.
    pub window_bits: u8,
    /// Version 2: bits of the vertex section.
    pub vertex_bits: u64,
    /// Version 2: override records.
    pub override_count: u32,
    /// Byte offset of the vertex array (96) or section (112).
    pub vtx_off: u64,
    /// Byte offset of the override section (the command stream's end in version 1).
    pub ovr_off: u64,
    /// Bits of an override record: `id_bits + 3 * quant_bits`.
    pub ovr_bits: u32,
    /// Header flags (`FLAG_STATUS_BITS`, `FLAG_COLOURS`).
    pub flags: u16,
    /// Bits per quantized coordinate (1..=16).
    pub quant_bits: u8,
    /// Vertices in the vertex array, isolated ones included.
    pub vertex_count: u32,
    /// Triangles the command stream enumerates.
    pub triangle_count: u32,
    /// Commands, END included.
    pub command_count: u32,
    /// Components (START commands).
    pub component_count: u32,
    /// The largest frontier length the stream reaches.
    pub max_frontier: u32,
    /// Isolated vertices (the last records of the array, in no triangle).
    pub isolated: u32,
    /// Bits of the command stream.
    pub command_bits: u64,
    /// Bits per vertex record.
    pub record_bits: u32,
    /// Byte offset of the command stream.
    pub cmd_off: u64,
    /// Stream length in bytes.
    pub len: u64,
    /// Bits of an OLD id: max(1, ceil(log2 vertex_count)).
    pub id_bits: u32,
    /// Vertices NEW introduces: vertex_count - isolated.
    pub traversed: u32,
    /// Frontier limit: min(RAM depth, max_frontier).
    pub limit: u64,
    /// Watchdog budget in cycles (see docs/rtl.md).
    pub budget: u64,
}

impl Hdr {
    /// Faces carry a status bit.
    #[inline]
    pub fn status_bits(&self) -> bool {
        self.flags & FLAG_STATUS_BITS != 0
    }
    /// Vertex records carry a colour.
    #[inline]
    pub fn colours(&self) -> bool {
        self.flags & FLAG_COLOURS != 0
    }
    /// Format version 2: the predicted vertex section and the override section.
    #[inline]
    pub fn v2(&self) -> bool {
        self.version >= 2
    }
}

/// A frontier RAM bank's read data register (FRAM's output to FC).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RamQ {
    /// The register holds a read's data (`fram.bN.q_valid`).
    pub valid: bool,
    /// Frontier position (push number) the read was for: the tag the controller matches.
    pub pos: u64,
    /// The entry read (`fram.bN.q`).
    pub data: u32,
    /// The read collided with a write to the same address and took the written data.
    pub bypass: bool,
}

/// This cycle's frontier RAM port operations (FC's output to FRAM): per bank one read (port B) and one
/// write (port A).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RamPorts {
    /// Port B: the position read, per bank (`fram.bN.rd_en`, `rd_addr`).
    pub rd: [Option<u64>; 2],
    /// Port A: the position written and its data, per bank (`fram.bN.wr_en`, `wr_addr`, `wr_data`).
    pub wr: [Option<(u64, u32)>; 2],
}

/// FRAM's input: the port operations FC drives this cycle.
pub type FramIn = RamPorts;
/// FRAM's output: the two banks' read data registers.
pub type FramOut = [RamQ; 2];

/// MEM (the external memory) in phase A: its contents and bus width.
#[derive(Clone, Copy, Debug)]
pub struct MemIn<'a> {
    /// The memory image (the stream at address 0).
    pub image: &'a [u8],
    /// Parameter `mem.word_bytes`: the bus width in bytes.
    pub word_bytes: u32,
}

/// MEM at the clock edge: the request the bus accepts (`mem.req_valid && mem.req_ready`).
#[derive(Clone, Copy, Debug, Default)]
pub struct MemEdgeIn {
    /// The accepted request (`req_stream`, `req_addr`).
    pub req: Option<MemReq>,
}

/// MEM's output: the read response of the request accepted `read_latency` cycles ago.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemOut {
    /// `mem.rsp_valid`, `rsp_stream`, `rsp_addr`, `rsp_data`.
    pub rsp: Option<MemRsp>,
}

/// FETCH's inputs.
#[derive(Clone, Copy, Debug)]
pub struct FetchIn<'a> {
    /// CTL: `done` or an error register set; everything halts.
    pub halted: bool,
    /// Top input `mem_ready` (the bus's ARREADY).
    pub mem_ready: bool,
    /// HDR: the checked header (`hdr.state == ok`), to set up the command and vertex streams.
    pub hdr: Option<&'a Hdr>,
    /// CFIFO: words held (`cfifo.count`).
    pub cfifo_count: u32,
    /// VFIFO: words held (`vfifo.count`).
    pub vfifo_count: u32,
    /// RFIFO: words held (`rfifo.count`, the override stream's FIFO).
    pub rfifo_count: u32,
    /// HDR: `hdr.more`, a version 2 header needs its last 16 bytes fetched.
    pub hdr_more: bool,
    /// Parameter `mem.word_bytes`.
    pub word_bytes: u32,
    /// Parameter `mem.max_outstanding`.
    pub max_outstanding: u32,
    /// Parameter `cmd_fifo_words`.
    pub cmd_fifo_words: u32,
    /// Parameter `vtx_fifo_words`.
    pub vtx_fifo_words: u32,
    /// Parameter `ovr_fifo_words`.
    pub ovr_fifo_words: u32,
}

/// FETCH at the clock edge: the stream of the response MEM returns (its credit comes back).
#[derive(Clone, Copy, Debug, Default)]
pub struct FetchEdgeIn {
    /// `mem.rsp_valid` and `mem.rsp_stream`.
    pub rsp_stream: Option<StreamId>,
}

/// FETCH's output: the memory request (already qualified by `mem_ready`: a request here is accepted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FetchOut {
    /// `mem.req_valid && mem.req_ready`, `req_stream`, `req_addr`.
    pub req: Option<MemReq>,
}

/// HDR's inputs (HDR has no combinational outputs: everything it reads is sampled at the edge).
#[derive(Clone, Copy, Debug)]
pub struct HdrIn<'a> {
    /// MEM's response (HDR takes the header stream's words).
    pub rsp: Option<&'a MemRsp>,
    /// The stream length in bytes (the DMA descriptor's length).
    pub stream_len: u64,
    /// Parameter `mem.word_bytes`.
    pub word_bytes: u32,
    /// Parameter `frontier.depth` (the RAM depth check).
    pub depth: u32,
    /// Parameter `mem.read_latency` (the watchdog budget).
    pub read_latency: u32,
    /// Parameter `vertex_window_bits` (the window RAM check).
    pub window_bits: u32,
}

/// HDR's outputs (registered).
#[derive(Clone, Copy, Debug, Default)]
pub struct HdrOut<'a> {
    /// `hdr.state == ok`: the checked header's fields and the values derived from them.
    pub hdr: Option<&'a Hdr>,
    /// `hdr.state == bad`: (code, detail) for the error register.
    pub error: Option<(ErrorCode, u64)>,
    /// `hdr.state` is `check` or `bad` (counts as progress for the watchdog).
    pub active: bool,
}

/// CRC's inputs (all sampled at the clock edge).
#[derive(Clone, Copy, Debug)]
pub struct CrcIn<'a> {
    /// HDR: the checked header (stream layout: `cmd_off`, `len`).
    pub hdr: Option<&'a Hdr>,
    /// MEM's response (every word of every stream).
    pub rsp: Option<&'a MemRsp>,
    /// Parameter `mem.word_bytes`.
    pub word_bytes: u32,
}

/// CRC's outputs (registered).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CrcOut {
    /// `crc.done` and the computed CRC-32, once every byte has been seen and combined.
    pub result: Option<u32>,
    /// `crc.stored`: the stored CRC-32 (the stream's last four bytes).
    pub stored: u32,
    /// Engine V is running over zero bytes (counts as progress for the watchdog).
    pub zero_feed: bool,
}

/// A word FIFO's (CFIFO, VFIFO) inputs, sampled at the clock edge.
#[derive(Clone, Copy, Debug, Default)]
pub struct FifoIn<'a> {
    /// MEM's response: pushed when it belongs to the FIFO's stream.
    pub rsp: Option<&'a MemRsp>,
    /// The consumer (DEC, VTX) takes the front word (`cfifo.pop`).
    pub pop: bool,
}

/// A word FIFO's outputs (registered).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FifoOut {
    /// `count`: words held.
    pub count: u32,
    /// `valid` and the front word (`addr`, `data`).
    pub front: Option<Word>,
}

/// DEC's inputs.
#[derive(Clone, Copy, Debug)]
pub struct DecIn<'a> {
    /// HDR: the checked header (`command_bits`, `cmd_off`, `status_bits`, `id_bits`).
    pub hdr: Option<&'a Hdr>,
    /// CTL: halted.
    pub halted: bool,
    /// CMDQ: `dec.ready`, the queue has room (`cmdq.count < cmd_queue`).
    pub cmdq_ready: bool,
    /// CFIFO: `cfifo.valid` and the front word.
    pub cfifo: Option<&'a Word>,
    /// Parameter `mem.word_bytes`.
    pub word_bytes: u32,
}

/// DEC's outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecOut {
    /// `dec.valid` and the command (or fault token) pushed into the command queue this cycle.
    pub push: Option<Cmd>,
    /// `cfifo.pop`: the decoder takes the FIFO's front word this cycle.
    pub take: bool,
    /// `dec.starved`: waiting for bits (the command at the top of the aligner is incomplete).
    pub starved: bool,
}

/// CMDQ's inputs, sampled at the clock edge.
#[derive(Clone, Copy, Debug, Default)]
pub struct CmdqIn<'a> {
    /// DEC: `dec.valid` and the command pushed.
    pub push: Option<&'a Cmd>,
    /// FC: the head command retires (pop).
    pub pop: bool,
}

/// FC's inputs.
#[derive(Clone, Copy, Debug)]
pub struct FcIn<'a> {
    /// HDR: the checked header (counts and limits for the checks).
    pub hdr: Option<&'a Hdr>,
    /// CTL: halted.
    pub halted: bool,
    /// CMDQ: the head entry (`cmdq.head_*`), the command X attempts.
    pub cmd: Option<&'a Cmd>,
    /// CMDQ: the entry behind the head (its REF target is read ahead when the head retires).
    pub cmd_next: Option<&'a Cmd>,
    /// FRAM: the two banks' read data registers.
    pub ram_q: &'a FramOut,
    /// ASM: `asm.ready`, the assembly register can take a face.
    pub asm_ready: bool,
    /// Parameters `frontier.*`.
    pub cfg: &'a FrontierConfig,
}

/// FC's outputs this cycle (its next registers are not outputs: see `frontier::FcPlan`).
#[derive(Clone, Copy, Debug)]
pub struct FcOut {
    /// The frontier RAM's port operations this cycle (`fram.bN.rd_*`, `wr_*`).
    pub ports: RamPorts,
    /// The command at the queue's head retires: pop it.
    pub pop_cmd: bool,
    /// `fc.retire`, `fc.retire_opcode`: debug port, the command retired (index, opcode).
    pub retired: Option<(u64, Op)>,
    /// The face sent to the assembly register (`asm` load).
    pub tri: Option<Triangle>,
    /// `fc.stall_cause` (`Stall::None` when a command retired).
    pub stall: Stall,
    /// An error for the error register: (code, command index, bit, detail).
    pub error: Option<(ErrorCode, u64, u64, u64)>,
    /// Implicit steps that rotated a dead head to the tail this cycle.
    pub rotations: u8,
    /// `fc.compact`: implicit steps that compacted a dead head away this cycle.
    pub compactions: u8,
    /// The retired REF's target came from the RAM (read a cycle ahead).
    pub ref_ram: bool,
    /// `fc.ref_wait`: the REF waits for its target to be read from the RAM.
    pub ref_wait: bool,
    /// Frontier length after the retired command, before implicit steps (for `max_frontier`).
    pub len_after_cmd: u64,
}

impl FcOut {
    /// The outputs of a cycle in which nothing happens.
    pub const IDLE: FcOut = FcOut {
        ports: RamPorts { rd: [None; 2], wr: [None; 2] },
        pop_cmd: false,
        retired: None,
        tri: None,
        stall: Stall::Other,
        error: None,
        rotations: 0,
        compactions: 0,
        ref_ram: false,
        ref_wait: false,
        len_after_cmd: 0,
    };
}

/// ASM's inputs.
#[derive(Clone, Copy, Debug)]
pub struct AsmIn {
    /// OFIFO: triangles held (`ofifo.count`).
    pub ofifo_count: u32,
    /// Parameter `out_fifo`: OFIFO's depth.
    pub out_fifo: u32,
}

/// ASM at the clock edge: FC's face.
#[derive(Clone, Copy, Debug, Default)]
pub struct AsmEdgeIn<'a> {
    /// The face FC sends this cycle (loaded into the register).
    pub load: Option<&'a Triangle>,
}

/// ASM's outputs. The face itself is the register's content (`asm.valid`, `asm.deleted`, the ids):
/// the flags say where it goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AsmOut {
    /// The register's face goes into the output FIFO this cycle (OFIFO push).
    pub emit: bool,
    /// `asm.suppress`: the register's face is dropped by the status-bit filter this cycle.
    pub suppress: bool,
    /// `asm.ready` towards FC (from registers only, so FC may read it in the same cycle).
    pub ready: bool,
}

/// OFIFO's inputs.
#[derive(Clone, Copy, Debug)]
pub struct OfifoIn {
    /// CTL: halted.
    pub halted: bool,
    /// Top input `tri_ready` (`out.ready`).
    pub tri_ready: bool,
    /// VTX: records delivered downstream (the vertex-before-triangle rule).
    pub vtx_delivered: u64,
    /// Parameter `vertex_before_triangle`.
    pub vertex_before_triangle: bool,
}

/// OFIFO at the clock edge: ASM's face.
#[derive(Clone, Copy, Debug, Default)]
pub struct OfifoEdgeIn<'a> {
    /// The face ASM emits this cycle (pushed).
    pub push: Option<&'a Triangle>,
}

/// OFIFO's outputs: the triangle port (its data, `out.tri_*`, is the FIFO's head register).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OutPort {
    /// `out.valid`: a triangle at the head, its vertices delivered.
    pub valid: bool,
    /// `out.vertex_wait`: the head waits for its vertices' records.
    pub vertex_wait: bool,
    /// The head transfers this cycle (`out.valid && out.ready`).
    pub fire: bool,
}

/// OFIFO's output port, by the stage's name.
pub type OfifoOut = OutPort;

/// VTX's inputs.
#[derive(Clone, Copy, Debug)]
pub struct VtxIn<'a> {
    /// HDR: the checked header (`vertex_count`, `quant_bits`, colours, `cmd_off`).
    pub hdr: Option<&'a Hdr>,
    /// CTL: halted.
    pub halted: bool,
    /// Top input `vtx_ready`.
    pub vtx_ready: bool,
    /// VFIFO: `vfifo.valid` and the front word.
    pub vfifo: Option<&'a Word>,
    /// RFIFO: `rfifo.valid` and the front word (version 2's override stream).
    pub rfifo: Option<&'a Word>,
    /// FC: the face sent to the assembly register this cycle (version 2: a NEW or START introduces
    /// vertices, whose predictions it names), sampled at the edge.
    pub intro: Option<&'a crate::types::Triangle>,
    /// Parameter `mem.word_bytes`.
    pub word_bytes: u32,
}

/// VTX's outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VtxOut {
    /// `vfifo.pop`: the unpacker takes the vertex FIFO's front word.
    pub take: bool,
    /// A record unpacked this cycle (into the channel's output FIFO).
    pub record: Option<VertexRecord>,
    /// `vtx.valid`.
    pub valid: bool,
    /// The head record transfers this cycle (`vtx.valid && vtx.ready`).
    pub fire: bool,
    /// Version 2: `rfifo.pop`, the override unpacker takes the override FIFO's front word.
    pub take_ovr: bool,
    /// Version 2: the step the vertex unpacker makes this cycle (block widths, residuals, override).
    pub v2: Option<crate::output::V2Step>,
    /// Version 2: an override record parsed this cycle: its bits and (id, coordinates).
    pub ovr_parse: Option<(u32, u32, [u32; 3])>,
    /// Version 2: `vtx.error`, a malformed vertex or override section (detail: the vertex or id).
    pub error: Option<(crate::types::ErrorCode, u64)>,
    /// Version 2: `vtx.busy`, override records or the section's end still to check.
    pub busy: bool,
}

/// CTL's inputs (all sampled at the clock edge): the other stages' outputs and the registers the
/// error register, `done` and the watchdog look at.
#[derive(Clone, Copy, Debug)]
pub struct CtlIn<'a> {
    /// The top-level inputs (`tri_ready`, `vtx_ready`, `mem_ready`).
    pub inp: Inputs,
    /// `clk.cycle`: the cycle counter (stamped into the error register).
    pub cycle: Cycle,
    /// FETCH: a request accepted.
    pub mem_req: bool,
    /// MEM: a response returned.
    pub mem_rsp: bool,
    /// HDR's outputs.
    pub hdr: HdrOut<'a>,
    /// CRC's outputs.
    pub crc: CrcOut,
    /// DEC's outputs.
    pub dec: &'a DecOut,
    /// DEC: `dec.bitpos` (stamped into the error register).
    pub dec_pos: u64,
    /// FC's outputs.
    pub fc: &'a FcOut,
    /// FC: commands retired (stamped into the error register).
    pub fc_cmds: u64,
    /// FC: END has retired.
    pub fc_ended: bool,
    /// ASM's outputs.
    pub asm: &'a AsmOut,
    /// ASM: `asm.valid` is low.
    pub asm_empty: bool,
    /// OFIFO's outputs.
    pub out: &'a OutPort,
    /// OFIFO: `ofifo.count == 0`.
    pub ofifo_empty: bool,
    /// VTX's outputs.
    pub vtx: &'a VtxOut,
    /// VTX: records delivered downstream.
    pub vtx_delivered: u64,
    /// VTX: records in its output FIFO.
    pub vtx_fifo_count: u32,
    /// The watchdog's cycle budget (from the header, or the header fetch's before it).
    pub budget: u64,
    /// Parameter `watchdog_idle_cycles`.
    pub watchdog_idle_cycles: u64,
    /// Parameter `vertex_before_triangle` (the stall accounting).
    pub vertex_before_triangle: bool,
}

/// CTL's outputs (registered).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CtlOut {
    /// `done` or the error register set: every stage halts.
    pub halted: bool,
    /// `top.done`.
    pub done: bool,
    /// `top.error`: the error register is set.
    pub error: bool,
}
