`default_nettype none
`include "cde_defs.vh"
// CFIFO / VFIFO (rtl_model/src/fetch.rs, struct WordFifo): a ring of DEPTH_WORDS (address, data) words
// pushed from the memory responses of stream STREAM, popped by the consumer (DEC / VTX).
module cde_word_fifo #(
    parameter DEPTH_WORDS = 16,              // cmd_fifo_words / vtx_fifo_words, 2..1024
    parameter STREAM = 1                     // its StreamId (1 command, 2 vertex)
) (
    input  wire         clk,
    input  wire         rst,
    input  wire         rsp_valid,    // edge: FifoIn.rsp is Some
    input  wire [1:0]   rsp_stream,   // edge
    input  wire [31:0]  rsp_addr,     // edge
    input  wire [127:0] rsp_data,     // edge
    input  wire         take,         // edge: FifoIn.pop (the consumer's take; `pop` is the probe)
    output wire [10:0]  count /*verilator public_flat_rd*/,        // FifoOut.count (probe cfifo.count)
    output wire         front_valid,  // FifoOut.front is Some
    output wire [31:0]  front_addr,   // 0 when !front_valid
    output wire [127:0] front_data    // 0 when !front_valid
);
    localparam integer HW = $clog2(DEPTH_WORDS);
    localparam integer CAP_I = DEPTH_WORDS;
    localparam [11:0]  CAP = CAP_I[11:0];
    localparam integer STREAM_I = STREAM;
    localparam [1:0]   SID = STREAM_I[1:0];

    reg [HW-1:0] head;
    reg [10:0]   len;
    reg [159:0]  buf_q [0:DEPTH_WORDS-1];   // {addr, data}; not reset (never read while empty)

    // Probes.
    wire valid /*verilator public_flat_rd*/ = len != 11'd0;
    wire pop /*verilator public_flat_rd*/ = take && valid;             // probe.rs: take && !empty

    // WordFifo::commit_push: pop first, then push if the (popped) FIFO has room.
    wire [11:0] len_after = {1'b0, len} - {11'd0, pop};
    wire push = rsp_valid && rsp_stream == SID && len_after < CAP;
    wire [11:0] tail_sum = {{(12 - HW){1'b0}}, head} + {1'b0, len};   // head + len < 2 cap
    wire [11:0] tail_w   = tail_sum >= CAP ? tail_sum - CAP : tail_sum;
    wire [HW-1:0] tail   = tail_w[HW-1:0];
    wire [HW-1:0] head_inc = ({{(12 - HW){1'b0}}, head} + 12'd1 == CAP) ? {HW{1'b0}} : head + 1'b1;

    wire [159:0] front = buf_q[head];
    assign count       = len;
    assign front_valid = valid;
    assign front_addr  = valid ? front[159:128] : 32'd0;
    assign front_data  = valid ? front[127:0] : 128'd0;

    always @(posedge clk) begin
        if (rst) begin
            head <= {HW{1'b0}};
            len  <= 11'd0;
        end else begin
            if (pop) head <= head_inc;
            len <= len_after[10:0] + {10'd0, push};
        end
    end
    always @(posedge clk) begin
        if (!rst && push) buf_q[tail] <= {rsp_addr, rsp_data};
    end

    wire _unused_ok = &{1'b0, tail_w[11:HW]};
endmodule
`default_nettype wire
