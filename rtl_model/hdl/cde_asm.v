// ASM: the triangle assembly register and the status-bit filter (rtl_model/src/output.rs, Assembly).
`default_nettype none
`include "cde_defs.vh"

module cde_asm #(
    parameter OUT_FIFO = 8                    // out_fifo: OFIFO's depth (2..1024)
) (
    input  wire                clk,
    input  wire                rst,
    input  wire [10:0]         ofifo_count,   // AsmIn::ofifo_count (OFIFO's count register)
    input  wire                load_valid,    // edge AsmEdgeIn::load: FC's face (tri_valid)
    input  wire [`TRI_W-1:0]   load,          //   its Triangle, packed
    output wire                emit,          // AsmOut::emit: the face goes into OFIFO this cycle
    output wire                suppress,      // AsmOut::suppress (asm.suppress): dropped by the filter
    output wire                ready,         // AsmOut::ready (asm.ready, to FC; from registers only)
    output wire                slot_valid,    // Assembly::slot.is_some() (asm.valid)
    output wire [`TRI_W-1:0]   slot           // the register's face (0 when empty): OFIFO's push data
);
    reg               slot_q;                 // slot is Some
    reg [`TRI_W-1:0]  slot_d;                 // slot's face

    // Probes asm.valid, asm.deleted (read only by the harness, hence the waiver).
    /* verilator lint_off UNUSEDSIGNAL */
    wire valid   = slot_q;
    wire deleted = slot_q & slot_d[`TRI_DELETED];
    /* verilator lint_on UNUSEDSIGNAL */

    // Assembly::moves: the slot empties this cycle.
`ifdef CDE_BUG_4
    // BUG 4: OFIFO's ready (count < depth) ignored on the emit handshake
    wire moves = slot_q;
    wire _unused_bug4 = &{1'b0, ofifo_count, OUT_FIFO[0]};
`else
    wire moves = slot_q & (slot_d[`TRI_DELETED] | ({21'd0, ofifo_count} < OUT_FIFO));
`endif

`ifdef CDE_BUG_6
    // BUG 6: the status bit read inverted for CLOSE_LEFT faces
    wire del = slot_d[`TRI_DELETED] ^ (slot_d[`TRI_OP] == `OP_CLOSE_LEFT);
    assign emit       = moves & ~del;
    assign suppress   = moves & del;
`else
    assign emit       = moves & ~slot_d[`TRI_DELETED];
    assign suppress   = moves & slot_d[`TRI_DELETED];
`endif
    assign ready      = ~slot_q | moves;
    assign slot_valid = slot_q;
    assign slot       = slot_q ? slot_d : {`TRI_W{1'b0}};

    // Assembly::next + commit: load FC's face, clear when it moved on, else hold.
    always @(posedge clk) begin
        if (rst) begin
            slot_q <= 1'b0;
            slot_d <= {`TRI_W{1'b0}};
        end else if (load_valid) begin
            slot_q <= 1'b1;
            slot_d <= load;
        end else if (moves) begin
            slot_q <= 1'b0;
        end
    end
endmodule
`default_nettype wire
