// OFIFO: the triangle output FIFO and the triangle port, with the vertex-before-triangle hold
// (rtl_model/src/output.rs, TriFifo).
`default_nettype none
`include "cde_defs.vh"

module cde_ofifo #(
    parameter OUT_FIFO               = 8,     // out_fifo: depth (2..1024)
    parameter VERTEX_BEFORE_TRIANGLE = 1      // vertex_before_triangle
) (
    input  wire                clk,
    input  wire                rst,
    input  wire                halted,        // OfifoIn::halted (CTL)
    input  wire                tri_ready,     // OfifoIn::tri_ready (top, out.ready)
    input  wire [31:0]         vtx_delivered, // OfifoIn::vtx_delivered (VTX; <= vertex_count < 2^31)
    input  wire                push_valid,    // edge OfifoEdgeIn::push: ASM's emit
    input  wire [`TRI_W-1:0]   push,          //   ASM's register (the face)
    output reg                 valid,         // OutPort::valid (out.valid)
    output reg                 vertex_wait,   // OutPort::vertex_wait (out.vertex_wait)
    output reg                 fire,          // OutPort::fire (out.valid && out.ready)
    output wire [10:0]         count,         // TriFifo::len (ofifo.count)
    output wire [`TRI_W-1:0]   head           // TriFifo::front, 0 when empty (out.tri_v0..2)
);
    localparam PW = $clog2(OUT_FIFO);
`ifdef CDE_BUG_7
    localparam integer CNT_MASK_I = (1 << PW) - 1;
    localparam [10:0]  CNT_MASK   = CNT_MASK_I[10:0];   // the count register's bits: $clog2(depth)
`endif

    reg [`TRI_W-1:0] buf_q [0:OUT_FIFO-1];
    reg [PW-1:0]     head_q;
    reg [10:0]       len_q;
    reg [PW-1:0]     tail_q;                  // wrap(head + len): where the next push goes

    assign count = len_q;
    wire [`TRI_W-1:0] front = buf_q[head_q];
    assign head = (len_q != 11'd0) ? front : {`TRI_W{1'b0}};

    // TriFifo::comb.
    wire [31:0] v0 = front[`TRI_V0];
    wire [31:0] v1 = front[`TRI_V1];
    wire [31:0] v2 = front[`TRI_V2];
    wire [31:0] m01  = (v0 > v1) ? v0 : v1;
    wire [31:0] maxv = (m01 > v2) ? m01 : v2;
    always @* begin
        valid       = 1'b0;
        vertex_wait = 1'b0;
        fire        = 1'b0;
        if (!halted && len_q != 11'd0) begin
            if (VERTEX_BEFORE_TRIANGLE != 0 && maxv >= vtx_delivered) begin
                vertex_wait = 1'b1;
            end else begin
                valid = 1'b1;
                fire  = tri_ready;
            end
        end
    end

    // TriFifo::commit: pop the head when it fired, then push ASM's face if there is room.
    wire        pop      = fire & (len_q != 11'd0);
    wire [10:0] len_pop  = len_q - {10'd0, pop};
    wire        do_push  = push_valid & ({21'd0, len_pop} < OUT_FIFO);
    wire [PW-1:0] head_inc = ({{(32-PW){1'b0}}, head_q} == OUT_FIFO - 1) ? {PW{1'b0}} : head_q + 1'b1;
    wire [PW-1:0] tail_inc = ({{(32-PW){1'b0}}, tail_q} == OUT_FIFO - 1) ? {PW{1'b0}} : tail_q + 1'b1;

    always @(posedge clk) begin
        if (rst) begin
            head_q <= {PW{1'b0}};
            tail_q <= {PW{1'b0}};
            len_q  <= 11'd0;
        end else begin
            if (pop) head_q <= head_inc;
            if (do_push) tail_q <= tail_inc;
`ifdef CDE_BUG_7
            len_q <= (len_pop + {10'd0, do_push}) & CNT_MASK;   // BUG 7: a $clog2(depth)-bit count
`else
            len_q <= len_pop + {10'd0, do_push};
`endif
        end
    end
    // The storage (no reset: an entry is read only after it was written).
    always @(posedge clk) begin
        if (!rst && do_push) buf_q[tail_q] <= push;
    end
endmodule
`default_nettype wire
