`default_nettype none
// One bank of FRAM (rtl_model/src/frontier/ram.rs, FrontierRam::commit for one b): DEPTH/2 x 32 bits,
// a simple dual-port block RAM (port A write, port B read, one clock, READ_FIRST), the collision
// bypass in front of the read data register, and the tag (the position read) beside it.
// The array has no reset (the model clears it at reset, but no read ever sees an entry not written
// since reset: the controller reads only positions in [rf, wp), each written back before it got there).
module cde_fram_bank #(
    parameter DEPTH = 4096              // the whole RAM's depth (both banks)
) (
    input  wire        clk,
    input  wire        rst,
    input  wire        rd_en,           // RamPorts::rd[b] is Some
    input  wire [31:0] rd_pos,          //   its position
    input  wire        wr_en,           // RamPorts::wr[b] is Some
    input  wire [31:0] wr_pos,          //   its position
    input  wire [31:0] wr_din,          //   its data
    output wire        q_valid,         // RamQ::valid
    output wire [31:0] q_pos,           // RamQ::pos (the tag)
    output wire [31:0] q_data,          // RamQ::data
    output wire        q_bypass         // RamQ::bypass
);
    localparam AW = $clog2(DEPTH) - 1;  // word address bits (DEPTH >= 8: AW >= 2)

    // FrontierRam::addr: (pos mod depth) >> 1
    wire [AW-1:0] ra = rd_pos[AW:1];
    wire [AW-1:0] wa = wr_pos[AW:1];

    // no reset: block RAM. no_rw_check: the primitive's value on a same-address read and write need
    // not be emulated (Yosys would add collision logic around the DP16KD), because the bypass below
    // substitutes the written data in exactly that case; simulators ignore the attribute.
    (* no_rw_check *)
    reg [31:0] mem [0:DEPTH/2-1];
    reg [31:0] rdata;                   // the primitive's read register (READ_FIRST: old data)
    reg [31:0] wdata_r;                 // the data written in the read's cycle
    reg        byp_r, qv_r;
    reg [31:0] qpos_r;

    // Port A, port B (the model does no RAM operation in a reset cycle)
    always @(posedge clk) begin
        if (wr_en && !rst)
            mem[wa] <= wr_din;
        if (rst)
            rdata <= 32'd0;
        else if (rd_en)
            rdata <= mem[ra];
    end
    // Tag, valid and the registered collision compare (RamQ: data, pos and bypass hold without a read)
    always @(posedge clk) begin
        if (rst) begin
            qv_r <= 1'b0; qpos_r <= 32'd0; byp_r <= 1'b0; wdata_r <= 32'd0;
        end else begin
            qv_r <= rd_en;
            if (rd_en) begin
                qpos_r  <= rd_pos;
`ifdef CDE_BUG_3
                byp_r   <= 1'b0;        // BUG 3: no read-after-write bypass (READ_FIRST returns the old data)
`else
                byp_r   <= wr_en && wa == ra;
`endif
                wdata_r <= wr_din;
            end
        end
    end
    assign q_valid  = qv_r;
    assign q_pos    = qpos_r;
    assign q_data   = byp_r ? wdata_r : rdata;
    assign q_bypass = byp_r;

    // Probes fram.bN.* (probe.rs visit_frontier): addresses and data 0 when the port is idle
    wire [23:0] rd_addr = rd_en ? {{(24 - AW){1'b0}}, ra} : 24'd0;
    wire [23:0] wr_addr = wr_en ? {{(24 - AW){1'b0}}, wa} : 24'd0;
    wire [31:0] wr_data = wr_en ? wr_din : 32'd0;
    wire [31:0] q       = q_data;
    wire        bypass  = q_bypass;

    // rd_pos and wr_pos above bit AW select no word (positions are taken mod depth); the probes
    // are read through the harness only.
    wire _unused_ok = &{1'b0, rd_pos[31:AW+1], rd_pos[0], wr_pos[31:AW+1], wr_pos[0],
                        rd_addr, wr_addr, wr_data, q, bypass};
endmodule
`default_nettype wire
