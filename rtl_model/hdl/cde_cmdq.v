// CMDQ: decoded commands waiting for the execute stage (rtl_model/src/frontier/cmdq.rs). A ring of
// CMD_QUEUE entries; the pop (FC's retire) and the push (DEC's command) are sampled at the clock edge
// (CmdQueue::commit_push: pop first, then push). The Rust keeps 8 slots and accepts a push while fewer
// than 8 are held; here the ring has CMD_QUEUE slots: DEC pushes only when count < CMD_QUEUE (its
// ready, computed in the top as in model.rs dec_in), so count never exceeds CMD_QUEUE and the entries
// seen at the head are the same.
`default_nettype none
`include "cde_defs.vh"

module cde_cmdq #(
    parameter CMD_QUEUE = 4
) (
    input  wire               clk,
    input  wire               rst,
    // edge: CmdqIn
    input  wire               push_valid,   // CmdqIn.push (DEC's dec.valid)
    input  wire [`CMD_W-1:0]  push_cmd,
    input  wire               pop,          // CmdqIn.pop (FC's pop_cmd)
    // registered outputs
    output wire [3:0]         count,        // CmdQueue::len, 0..CMD_QUEUE
    output wire               head_valid,   // get(0).is_some()
    output wire [`CMD_W-1:0]  head_cmd,     // get(0) (zero when empty)
    output wire               next_valid,   // get(1).is_some()
    output wire [`CMD_W-1:0]  next_cmd      // get(1) (zero when fewer than two)
);

    localparam PW = (CMD_QUEUE > 1) ? $clog2(CMD_QUEUE) : 1;
    localparam [PW:0] DEPTH_P = CMD_QUEUE[PW:0];

    reg [`CMD_W-1:0] q [0:CMD_QUEUE-1];
    reg [PW-1:0]     head;
    reg [3:0]        n;

    // ring index i + j (i < CMD_QUEUE, j <= CMD_QUEUE) mod CMD_QUEUE
    // (s - CMD_QUEUE < 2^PW, so the low PW bits of the difference are exact)
    function [PW-1:0] wrap;
        input [PW:0] s;
        begin
            wrap = (s >= DEPTH_P) ? s[PW-1:0] - DEPTH_P[PW-1:0] : s[PW-1:0];
        end
    endfunction

    wire [PW-1:0] head1 = wrap({1'b0, head} + {{PW{1'b0}}, 1'b1});

    assign count      = n;
    assign head_valid = (n != 4'd0);
    assign next_valid = (n >= 4'd2);
    assign head_cmd   = head_valid ? q[head] : {`CMD_W{1'b0}};
    assign next_cmd   = next_valid ? q[head1] : {`CMD_W{1'b0}};

    // ---- Probes (read by the harness by hierarchical name only) ----
    /* verilator lint_off UNUSEDSIGNAL */
    wire [3:0]  head_opcode = head_cmd[`CMD_OP];
    wire [31:0] head_index  = head_cmd[`CMD_INDEX];
    /* verilator lint_on UNUSEDSIGNAL */

    // commit_push: pop first, then push behind the remaining entries
    wire          do_pop  = pop && (n != 4'd0);
    wire [PW-1:0] head_p  = do_pop ? head1 : head;
    wire [3:0]    n_p     = do_pop ? n - 4'd1 : n;
    wire          do_push = push_valid && (n_p < CMD_QUEUE[3:0]);
    wire [PW-1:0] wr      = wrap({1'b0, head_p} + n_p[PW:0]);

    integer i;
    always @(posedge clk) begin
        if (rst) begin
            head <= {PW{1'b0}};
            n <= 4'd0;
            for (i = 0; i < CMD_QUEUE; i = i + 1) q[i] <= {`CMD_W{1'b0}};
        end else begin
            head <= head_p;
            n <= do_push ? n_p + 4'd1 : n_p;
            if (do_push) q[wr] <= push_cmd;
        end
    end

endmodule

`default_nettype wire
