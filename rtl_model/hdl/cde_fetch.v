`default_nettype none
`include "cde_defs.vh"
// FETCH (rtl_model/src/fetch.rs, struct Fetch): the header, command, vertex and (format version 2)
// override address generators, credit flow control into CFIFO / VFIFO / RFIFO and the round-robin of
// the three data streams onto the memory port.
module cde_fetch #(
    parameter WORD_BYTES      = 8,
    parameter MAX_OUTSTANDING = 16,
    parameter CMD_FIFO_WORDS  = 16,
    parameter VTX_FIFO_WORDS  = 32,
    parameter OVR_FIFO_WORDS  = 4
) (
    input  wire        clk,
    input  wire        rst,
    input  wire        halted,       // FetchIn.halted (CTL)
    input  wire        mem_ready,    // FetchIn.mem_ready (top ARREADY)
    input  wire        hdr_ok,       // FetchIn.hdr is Some
    input  wire [63:0] hdr_cmd_off,  // hdr.cmd_off
    input  wire [63:0] hdr_len,      // hdr.len
    input  wire [63:0] hdr_ovr_off,  // hdr.ovr_off
    input  wire [31:0] hdr_override_count, // hdr.override_count
    input  wire        hdr_more,     // FetchIn.hdr_more (HDR: a version 2 header's last 16 bytes)
    input  wire [10:0] cfifo_count,  // FetchIn.cfifo_count
    input  wire [10:0] vfifo_count,  // FetchIn.vfifo_count
    input  wire [10:0] rfifo_count,  // FetchIn.rfifo_count
    input  wire        rsp_valid,    // edge: FetchEdgeIn.rsp_stream is Some
    input  wire [1:0]  rsp_stream,   // edge: its stream
    output wire        req_valid,    // FetchOut.req is Some (mem_ready included)
    output wire [1:0]  req_stream,   // 0 when !req_valid (as probe mem.req_stream)
    output wire [31:0] req_addr,     // 0 when !req_valid (as probe mem.req_addr)
    output wire [15:0] outstanding   // Fetch.in_flight == Memory::in_flight (probe mem.outstanding)
);
    localparam integer WB_LOG = $clog2(WORD_BYTES);
    localparam integer HDR_WORDS_I = 96 / WORD_BYTES;
    localparam integer HDR2_WORDS_I = 112 / WORD_BYTES;
    localparam integer OVR_WORDS_I = OVR_FIFO_WORDS;
    localparam integer WB_MASK_I = WORD_BYTES - 1;
    localparam integer MAX_OUT_I = MAX_OUTSTANDING;
    localparam integer CMD_WORDS_I = CMD_FIFO_WORDS;
    localparam integer VTX_WORDS_I = VTX_FIFO_WORDS;
    localparam [6:0]   HDR_END = HDR_WORDS_I[6:0];          // Fetch.hdr_end (constant after reset)
    localparam [6:0]   HDR2_END = HDR2_WORDS_I[6:0];        // Fetch::hdr_end with hdr_more
    localparam [11:0]  OVR_WORDS = OVR_WORDS_I[11:0];
    localparam [63:0]  VTX_START = {57'd0, HDR_WORDS_I[6:0]};
    localparam [63:0]  WB_MASK = {59'd0, WB_MASK_I[4:0]};
    localparam [9:0]   MAX_OUT = MAX_OUT_I[9:0];
    localparam [11:0]  CMD_WORDS = CMD_WORDS_I[11:0];
    localparam [11:0]  VTX_WORDS = VTX_WORDS_I[11:0];

    // Registers (Fetch). Addresses are u64 in Rust: kept 64 bits so the compares are exact.
    reg  [6:0]  hdr_next;       // <= 112
    reg         started /*verilator public_flat_rd*/;
    reg  [63:0] cmd_next, cmd_end, vtx_next, vtx_end, ovr_next, ovr_end;
    reg  [8:0]  in_flight;      // <= max_outstanding <= 256
    reg  [8:0]  in_flight_cmd;  // <= in_flight
    reg  [8:0]  in_flight_vtx;
    reg  [8:0]  in_flight_ovr;
    reg         rr_vtx;
    reg         rr_ovr;

    // Probes (also `started`; public for the co-simulation harness).
    wire [31:0] cmd_addr /*verilator public_flat_rd*/ = cmd_next[31:0];
    wire [31:0] vtx_addr /*verilator public_flat_rd*/ = vtx_next[31:0];

    // Fetch::request / Fetch::comb.
    wire can     = !halted && ({1'b0, in_flight} < MAX_OUT);
    wire [6:0] hdr_end = (hdr_more && HDR2_END > HDR_END) ? HDR2_END : HDR_END;
    wire hdr_req = hdr_next < hdr_end;
    wire cmd_ok  = (cmd_next < cmd_end) && (({1'b0, cfifo_count} + {3'b0, in_flight_cmd}) < CMD_WORDS);
    wire vtx_ok  = (vtx_next < vtx_end) && (({1'b0, vfifo_count} + {3'b0, in_flight_vtx}) < VTX_WORDS);
    wire ovr_ok  = (ovr_next < ovr_end) && (({1'b0, rfifo_count} + {3'b0, in_flight_ovr}) < OVR_WORDS);
    // Round robin: after the command stream the vertex stream, then the override stream, then the
    // command stream again (with no override stream, the command and vertex streams alternate).
`ifdef CDE_BUG_8
    wire pick_vtx = vtx_ok && !cmd_ok;                // BUG 8: the command stream always wins a tie
    wire pick_ovr = ovr_ok && !cmd_ok && !vtx_ok;
    wire _unused_bug8 = &{1'b0, rr_vtx, rr_ovr};
`else
    wire pick_ovr = ovr_ok && (rr_ovr ? (!cmd_ok && !vtx_ok) : rr_vtx ? 1'b1 : !vtx_ok);
    wire pick_vtx = !pick_ovr && vtx_ok && (rr_ovr ? !cmd_ok : !rr_vtx || !cmd_ok);
`endif
    assign req_valid = mem_ready && can && (hdr_req || (started && (cmd_ok || vtx_ok || ovr_ok)));
    wire [1:0]  sel_stream = hdr_req ? `STREAM_HEADER : pick_ovr ? `STREAM_OVERRIDE
                           : (pick_vtx ? `STREAM_VERTEX : `STREAM_COMMAND);
    wire [31:0] sel_addr   = hdr_req ? {25'd0, hdr_next} : pick_ovr ? ovr_next[31:0]
                           : (pick_vtx ? vtx_next[31:0] : cmd_next[31:0]);
    assign req_stream = req_valid ? sel_stream : 2'd0;
    assign req_addr   = req_valid ? sel_addr : 32'd0;
    assign outstanding = {7'd0, in_flight};

    // Fetch::next: the stream set-up once the header has checked (div_ceil without overflow).
    wire        setup     = !started && hdr_ok;
    wire [63:0] s_vtx_end = (hdr_cmd_off > 64'd96)
                            ? ((hdr_cmd_off >> WB_LOG) + {63'd0, |(hdr_cmd_off & WB_MASK)}) : VTX_START;
    wire [63:0] s_cmd_next = hdr_cmd_off >> WB_LOG;
    wire [63:0] s_cmd_end  = (hdr_len >> WB_LOG) + {63'd0, |(hdr_len & WB_MASK)};
    wire [63:0] len4       = hdr_len - 64'd4;
    wire [63:0] s_ovr_next = hdr_ovr_off >> WB_LOG;
`ifdef CDE_BUG_16
    // BUG 16: the override stream's end rounded down, its last partial word never fetched
    wire [63:0] s_ovr_end  = (hdr_override_count != 32'd0) ? (len4 >> WB_LOG) : s_ovr_next;
`else
    wire [63:0] s_ovr_end  = (hdr_override_count != 32'd0)
                             ? ((len4 >> WB_LOG) + {63'd0, |(len4 & WB_MASK)}) : s_ovr_next;
`endif

    wire iss_hdr = req_valid && sel_stream == `STREAM_HEADER;
    wire iss_cmd = req_valid && sel_stream == `STREAM_COMMAND;
    wire iss_vtx = req_valid && sel_stream == `STREAM_VERTEX;
    wire iss_ovr = req_valid && sel_stream == `STREAM_OVERRIDE;
    wire ret_cmd = rsp_valid && rsp_stream == `STREAM_COMMAND;
    wire ret_vtx = rsp_valid && rsp_stream == `STREAM_VERTEX;
    wire ret_ovr = rsp_valid && rsp_stream == `STREAM_OVERRIDE;

    // Fetch::commit.
    always @(posedge clk) begin
        if (rst) begin
            hdr_next      <= 7'd0;
            started       <= 1'b0;
            cmd_next      <= 64'd0;
            cmd_end       <= 64'd0;
            vtx_next      <= 64'd0;
            vtx_end       <= 64'd0;
            ovr_next      <= 64'd0;
            ovr_end       <= 64'd0;
            in_flight     <= 9'd0;
            in_flight_cmd <= 9'd0;
            in_flight_vtx <= 9'd0;
            in_flight_ovr <= 9'd0;
            rr_vtx        <= 1'b1;  // the command stream wins the first tie
            rr_ovr        <= 1'b0;
        end else begin
            if (setup) begin
                started <= 1'b1;
                vtx_end <= s_vtx_end;
                cmd_end <= s_cmd_end;
                ovr_end <= s_ovr_end;
            end
            // (no command / vertex request can issue while !started)
            cmd_next <= (setup ? s_cmd_next : cmd_next) + {63'd0, iss_cmd};
            vtx_next <= (setup ? VTX_START : vtx_next) + {63'd0, iss_vtx};
            ovr_next <= (setup ? s_ovr_next : ovr_next) + {63'd0, iss_ovr};
            if (iss_hdr) hdr_next <= hdr_next + 7'd1;
            if (iss_cmd) begin rr_vtx <= 1'b0; rr_ovr <= 1'b0; end
            if (iss_vtx) begin rr_vtx <= 1'b1; rr_ovr <= 1'b0; end
            if (iss_ovr) begin rr_vtx <= 1'b0; rr_ovr <= 1'b1; end
            in_flight     <= in_flight + {8'd0, req_valid} - {8'd0, rsp_valid};
            in_flight_cmd <= in_flight_cmd + {8'd0, iss_cmd} - {8'd0, ret_cmd};
            in_flight_vtx <= in_flight_vtx + {8'd0, iss_vtx} - {8'd0, ret_vtx};
            in_flight_ovr <= in_flight_ovr + {8'd0, iss_ovr} - {8'd0, ret_ovr};
        end
    end
endmodule
`default_nettype wire
