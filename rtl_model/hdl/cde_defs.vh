// Shared constants and bundle layouts of the reference RTL (docs/rtl.md, rtl_model/src/types.rs and
// ports.rs). Every module includes this file; the layouts are the contract between the modules.
`ifndef CDE_DEFS_VH
`define CDE_DEFS_VH

// ---- Opcodes (rtl_model::types::Op), 4 bits ----
`define OP_NEW         4'd0
`define OP_CLOSE_RIGHT 4'd1
`define OP_CLOSE_LEFT  4'd2
`define OP_REF         4'd3
`define OP_NULL        4'd4
`define OP_OLD         4'd5
`define OP_CLOSE_BOTH  4'd6
`define OP_START       4'd7
`define OP_END         4'd8
`define OP_FAULT       4'd15

// ---- Command flag bits (rtl_model::types::cmdflag), in CMD_FLAGS ----
`define FLAG_STATUS     0
`define FLAG_KILL_RIGHT 1
`define FLAG_KILL_LEFT  2
`define FLAG_CORNER_OLD0 3   // START: corner i is OLD at bit 3 + i

// ---- Error codes (rtl_model::types::ErrorCode), 4 bits ----
`define ERR_NONE               4'd0
`define ERR_HEADER_INVALID     4'd1
`define ERR_INTEGRITY          4'd2
`define ERR_TRUNCATED          4'd3
`define ERR_MALFORMED_CODE     4'd4
`define ERR_REF_OUT_OF_RANGE   4'd5
`define ERR_FRONTIER_OVERFLOW  4'd6
`define ERR_FRONTIER_UNDERFLOW 4'd7
`define ERR_VERTEX_RANGE       4'd8
`define ERR_SEQUENCE           4'd9
`define ERR_DEGENERATE_SEED    4'd10
`define ERR_COUNT_MISMATCH     4'd11
`define ERR_TRAILING_BITS      4'd12
`define ERR_WATCHDOG           4'd13
`define ERR_VERTEX_INVALID     4'd14   // format version 2 (VTX)

// ---- Stall causes (rtl_model::types::Stall), 3 bits ----
`define STALL_NONE                3'd0
`define STALL_INPUT_STARVATION    3'd1
`define STALL_OUTPUT_BACKPRESSURE 3'd2
`define STALL_FRONTIER_HAZARD     3'd3
`define STALL_IMPLICIT_STEP       3'd4
`define STALL_OTHER               3'd5
`define STALL_VERTEX_WAIT         3'd6

// ---- Memory stream ids (rtl_model::ports::StreamId), 2 bits ----
`define STREAM_HEADER  2'd0
`define STREAM_COMMAND 2'd1
`define STREAM_VERTEX  2'd2
`define STREAM_OVERRIDE 2'd3   // format version 2: the override section, into RFIFO

// ---- hdr.state, 2 bits ----
`define HDR_COLLECT 2'd0
`define HDR_CHECK   2'd1
`define HDR_OK      2'd2
`define HDR_BAD     2'd3

// Memory words: 128 bits, MSB-aligned (the first byte of the word in bits 127:120, whatever
// word_bytes is; bits below the word are 0). Word addresses are byte address / word_bytes, 32 bits.
`define WORD_W 128
`define ADDR_W 32

// ---- Cmd bundle (rtl_model::types::Cmd, one command-queue entry), packed ----
// index: command index (32 bits: commands are counted in 32 bits by the header);
// bit: bit offset in the command stream (40 bits: the stream sits in a 32-bit word address space);
// d: REF signed distance / END bits left after it / fault detail (64-bit two's complement).
`define CMD_OP     3:0
`define CMD_FLAGS  11:4
`define CMD_LEN    19:12
`define CMD_FAULT  23:20
`define CMD_INDEX  55:24
`define CMD_BIT    95:56
`define CMD_D      159:96
`define CMD_ID0    191:160
`define CMD_ID1    223:192
`define CMD_ID2    255:224
`define CMD_W      256

// ---- Triangle bundle (rtl_model::types::Triangle: FC -> ASM -> OFIFO), packed ----
`define TRI_V0      31:0
`define TRI_V1      63:32
`define TRI_V2      95:64
`define TRI_OP      99:96
`define TRI_COMMAND 131:100
`define TRI_DELETED 132
`define TRI_W       133

// ---- Vertex record bundle (rtl_model::types::VertexRecord), packed ----
`define VREC_INDEX  31:0
`define VREC_X      47:32
`define VREC_Y      63:48
`define VREC_Z      79:64
`define VREC_COLOUR 95:80
`define VREC_W      96

// ---- The checked header (rtl_model::ports::Hdr): the `hdr_*` ports HDR drives and the stages read ----
// hdr_ok            1   hdr.state == ok (the fields below are meaningful only then)
// hdr_version      16   1 or 2
// hdr_window_bits   8   version 2 (0 in version 1)
// hdr_vertex_bits  64   version 2: the vertex section's bits
// hdr_override_count 32 version 2: override records
// hdr_vtx_off      64   96, or 112 in version 2
// hdr_ovr_off      64   the override section's byte offset
// hdr_ovr_bits     32   id_bits + 3 quant_bits
// hdr_flags        16
// hdr_quant_bits    8
// hdr_vertex_count 32
// hdr_triangle_count 32
// hdr_command_count  32
// hdr_component_count 32
// hdr_max_frontier 32
// hdr_isolated     32
// hdr_command_bits 64
// hdr_record_bits  32
// hdr_cmd_off      64
// hdr_len          64
// hdr_id_bits      32
// hdr_traversed    32
// hdr_limit        64
// hdr_budget       64

`endif
