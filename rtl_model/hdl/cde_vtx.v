// VTX: the vertex channel (rtl_model/src/output.rs, VertexChannel): a 256-bit MSB-first aligner fed
// with the vertex array's bytes of VFIFO's words, the record unpacker (one record a cycle) and the
// output FIFO of VTX_OUT_FIFO records whose read side is the vertex port.
`default_nettype none
`include "cde_defs.vh"

module cde_vtx #(
    parameter WORD_BYTES   = 8,               // mem.word_bytes (1, 2, 4, 8, 16)
    parameter VTX_OUT_FIFO = 8                // vtx_out_fifo: output FIFO depth (2..1024)
) (
    input  wire                clk,
    input  wire                rst,
    input  wire                hdr_ok,            // VtxIn::hdr is Some
    // Only flags bit 1 and quant_bits[4:0] are read (the bundle keeps cde_defs.vh's widths).
    /* verilator lint_off UNUSEDSIGNAL */
    input  wire [15:0]         hdr_flags,         // Hdr::flags (FLAG_COLOURS = bit 1)
    input  wire [7:0]          hdr_quant_bits,    // Hdr::quant_bits (1..16)
    /* verilator lint_on UNUSEDSIGNAL */
    input  wire [31:0]         hdr_vertex_count,  // Hdr::vertex_count
    input  wire [31:0]         hdr_record_bits,   // Hdr::record_bits (3 quant_bits [+ 16] <= 64)
    input  wire [63:0]         hdr_cmd_off,       // Hdr::cmd_off (end of the vertex array)
    input  wire                halted,            // VtxIn::halted (CTL)
    input  wire                vtx_ready,         // VtxIn::vtx_ready (top)
    input  wire                vfifo_valid,       // VtxIn::vfifo is Some
    input  wire [31:0]         vfifo_addr,        //   word address
    input  wire [127:0]        vfifo_data,        //   word data, MSB-aligned
    output wire                take,              // VtxOut::take (vfifo.pop)
    output wire                record_valid,      // VtxOut::record is Some
    output wire [`VREC_W-1:0]  record,            //   the record unpacked (0 when none)
    output wire                valid,             // VtxOut::valid (vtx.valid)
    output wire                fire,              // VtxOut::fire (vtx.valid && vtx.ready)
    output wire [`VREC_W-1:0]  head,              // VertexChannel::front, 0 when empty (vtx_index/x/y/z/colour)
    output wire [31:0]         delivered,         // VertexChannel::delivered (<= vertex_count < 2^31)
    output wire [10:0]         fifo_count         // VertexChannel::fifo_len
);
    localparam PW = $clog2(VTX_OUT_FIFO);
    // The parameter at 64 bits (waiver: an override comes at whatever width the instantiation gives).
    /* verilator lint_off WIDTH */
    localparam [63:0] WB64 = WORD_BYTES;
    /* verilator lint_on WIDTH */

    // Registers.
    reg [255:0]       abuf;                   // BitBuf: valid bits MSB first, the rest zero
    reg [8:0]         unpack_bits;            // BitBuf::len (probe vtx.unpack_bits)
    reg [31:0]        produced;               // records unpacked (probe vtx.produced)
    reg [31:0]        delivered_q;            // records delivered
    reg [`VREC_W-1:0] fifo_q [0:VTX_OUT_FIFO-1];
    reg [PW-1:0]      head_q;
    reg [PW-1:0]      tail_q;                 // wrap(head + len)
    reg [10:0]        len_q;

    assign delivered  = delivered_q;
    assign fifo_count = len_q;
    wire [`VREC_W-1:0] front = fifo_q[head_q];
    assign head = (len_q != 11'd0) ? front : {`VREC_W{1'b0}};

    // ---- VertexChannel::comb ----
    wire active = hdr_ok & ~halted;
    // A record when one is left, its bits are in the aligner and the FIFO has room.
    wire rec = active && (produced < hdr_vertex_count) && ({23'd0, unpack_bits} >= hdr_record_bits)
               && ({21'd0, len_q} < VTX_OUT_FIFO);
    // Its fields are all in the aligner's top 64 bits: field(at, w) = (x << at) >> (64 - w).
    // Here: the 16 bits at `at` shifted down to w = qb bits (at <= 48, so they are all inside).
    wire [63:0] top64 = abuf[255:192];
    wire [5:0]  qb = {1'b0, hdr_quant_bits[4:0]};     // 1..16 in a checked header
    wire [5:0]  sh = 6'd16 - qb;
    wire [15:0] fx = top64[63 -: 16] >> sh;
    wire [15:0] fy = top64[6'd63 - qb -: 16] >> sh;
    wire [15:0] fz = top64[6'd63 - (qb + qb) -: 16] >> sh;
    wire [15:0] fc = top64[6'd63 - (qb + qb + qb) -: 16];
    wire [15:0] rec_colour = hdr_flags[1] ? fc : 16'd0;
    assign record_valid = rec;
`ifdef CDE_BUG_12
    assign record = rec ? {rec_colour, fy, fz, fx, produced} : {`VREC_W{1'b0}};   // BUG 12: y and z swapped
`else
    assign record = rec ? {rec_colour, fz, fy, fx, produced} : {`VREC_W{1'b0}};
`endif
    wire [8:0] used = rec ? hdr_record_bits[8:0] : 9'd0;
    // The word is taken while at most 128 bits stay in the aligner after this cycle's record.
    assign take  = active & vfifo_valid & ((unpack_bits - used) <= 9'd128);
    assign valid = active & (len_q != 11'd0);
    assign fire  = valid & vtx_ready;
    // (The model's early return once the array is delivered and VFIFO empty gives the same zeros.)

    // Probes vtx.ready and the record delivered (vtx.index/x/y/z/colour: the head when it fires).
    /* verilator lint_off UNUSEDSIGNAL */
    wire        ready  = vtx_ready;
    wire [31:0] index  = fire ? front[`VREC_INDEX]  : 32'd0;
    wire [15:0] x      = fire ? front[`VREC_X]      : 16'd0;
    wire [15:0] y      = fire ? front[`VREC_Y]      : 16'd0;
    wire [15:0] z      = fire ? front[`VREC_Z]      : 16'd0;
    wire [15:0] colour = fire ? front[`VREC_COLOUR] : 16'd0;
    /* verilator lint_on UNUSEDSIGNAL */

    // ---- VertexChannel::next: the word's vertex-array bytes [lo, hi) ----
    wire [63:0] base = {32'd0, vfifo_addr} * WB64;
    wire [63:0] lo   = (base > 64'd96) ? base : 64'd96;
    wire [63:0] wend = base + WB64;
    wire [63:0] hi   = (wend < hdr_cmd_off) ? wend : hdr_cmd_off;
    wire        has  = take & (hi > lo);
    wire [3:0]  skip = lo[3:0] - base[3:0];   // lo - base < WORD_BYTES <= 16
    wire [4:0]  nby  = hi[4:0] - lo[4:0];     // hi - lo <= WORD_BYTES when has
    wire [7:0]  nb   = {nby, 3'b000};         // bits loaded, <= 128
    wire [127:0] shifted = vfifo_data << {skip, 3'b000};
    wire [127:0] lmask   = ~({128{1'b1}} >> nb);    // the top nb bits (all for nb = 128)
    wire [255:0] load    = has ? {shifted & lmask, 128'd0} : 256'd0;
    wire [8:0]   nbits   = has ? {1'b0, nb} : 9'd0;

    // ---- VertexChannel::commit ----
    wire [8:0]   kept  = unpack_bits - used;
    wire [255:0] abuf_next = (abuf << used) | (load >> kept);
    wire         pop     = fire;              // fire implies len > 0
    wire [10:0]  len_pop = len_q - {10'd0, pop};
    wire         do_push = rec & ({21'd0, len_pop} < VTX_OUT_FIFO);
    wire [PW-1:0] head_inc = ({{(32-PW){1'b0}}, head_q} == VTX_OUT_FIFO - 1) ? {PW{1'b0}} : head_q + 1'b1;
    wire [PW-1:0] tail_inc = ({{(32-PW){1'b0}}, tail_q} == VTX_OUT_FIFO - 1) ? {PW{1'b0}} : tail_q + 1'b1;

    always @(posedge clk) begin
        if (rst) begin
            abuf        <= 256'd0;
            unpack_bits <= 9'd0;
            produced    <= 32'd0;
            delivered_q <= 32'd0;
            head_q      <= {PW{1'b0}};
            tail_q      <= {PW{1'b0}};
            len_q       <= 11'd0;
        end else begin
            abuf        <= abuf_next;
            unpack_bits <= kept + nbits;
            produced    <= produced + {31'd0, rec};
            delivered_q <= delivered_q + {31'd0, pop};
            if (pop) head_q <= head_inc;
            if (do_push) tail_q <= tail_inc;
            len_q <= len_pop + {10'd0, do_push};
        end
    end
    // The output FIFO's storage (no reset: an entry is read only after it was written).
    always @(posedge clk) begin
        if (!rst && do_push) fifo_q[tail_q] <= record;
    end
endmodule
`default_nettype wire
