`default_nettype none
// FRAM: the frontier RAM (rtl_model/src/frontier/ram.rs; docs/rtl.md section 3 "FRAM"): two banks of
// DEPTH/2 x 32 bits, bank 0 the even positions, bank 1 the odd ones, word address (pos mod DEPTH) >> 1.
// Instances b0 and b1 hold the fram.b0.* and fram.b1.* probes.
module cde_fram #(
    parameter DEPTH = 4096
) (
    input  wire        clk,
    input  wire        rst,
    // FramIn (FC's ports): per bank one read, one write
    input  wire        ports_rd0_en,
    input  wire [31:0] ports_rd0_pos,
    input  wire        ports_wr0_en,
    input  wire [31:0] ports_wr0_pos,
    input  wire [31:0] ports_wr0_data,
    input  wire        ports_rd1_en,
    input  wire [31:0] ports_rd1_pos,
    input  wire        ports_wr1_en,
    input  wire [31:0] ports_wr1_pos,
    input  wire [31:0] ports_wr1_data,
    // FramOut: the banks' read registers
    output wire        q0_valid,
    output wire [31:0] q0_pos,
    output wire [31:0] q0_data,
    output wire        q0_bypass,
    output wire        q1_valid,
    output wire [31:0] q1_pos,
    output wire [31:0] q1_data,
    output wire        q1_bypass
);
`ifdef CDE_BUG_2
    // BUG 2: the write crossbar steers each write to the bank of its position's bit 1 (should be
    // bit 0); when both pick the same bank, port 0's wins.
    wire        w0_b1 = ports_wr0_pos[1];
    wire        w1_b1 = ports_wr1_pos[1];
    wire        b0_wr0 = ports_wr0_en && !w0_b1;
    wire        b1_wr0 = ports_wr0_en && w0_b1;
    wire        b0_wr_en   = b0_wr0 || (ports_wr1_en && !w1_b1);
    wire [31:0] b0_wr_pos  = b0_wr0 ? ports_wr0_pos : ports_wr1_pos;
    wire [31:0] b0_wr_data = b0_wr0 ? ports_wr0_data : ports_wr1_data;
    wire        b1_wr_en   = b1_wr0 || (ports_wr1_en && w1_b1);
    wire [31:0] b1_wr_pos  = b1_wr0 ? ports_wr0_pos : ports_wr1_pos;
    wire [31:0] b1_wr_data = b1_wr0 ? ports_wr0_data : ports_wr1_data;
`else
    wire        b0_wr_en   = ports_wr0_en;
    wire [31:0] b0_wr_pos  = ports_wr0_pos;
    wire [31:0] b0_wr_data = ports_wr0_data;
    wire        b1_wr_en   = ports_wr1_en;
    wire [31:0] b1_wr_pos  = ports_wr1_pos;
    wire [31:0] b1_wr_data = ports_wr1_data;
`endif
    cde_fram_bank #(.DEPTH(DEPTH)) b0 (
        .clk(clk), .rst(rst),
        .rd_en(ports_rd0_en), .rd_pos(ports_rd0_pos),
        .wr_en(b0_wr_en), .wr_pos(b0_wr_pos), .wr_din(b0_wr_data),
        .q_valid(q0_valid), .q_pos(q0_pos), .q_data(q0_data), .q_bypass(q0_bypass)
    );
    cde_fram_bank #(.DEPTH(DEPTH)) b1 (
        .clk(clk), .rst(rst),
        .rd_en(ports_rd1_en), .rd_pos(ports_rd1_pos),
        .wr_en(b1_wr_en), .wr_pos(b1_wr_pos), .wr_din(b1_wr_data),
        .q_valid(q1_valid), .q_pos(q1_pos), .q_data(q1_data), .q_bypass(q1_bypass)
    );
endmodule
`default_nettype wire
