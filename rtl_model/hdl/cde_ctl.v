// CTL: the error register, done, the performance counters, the watchdog and the cycle counter
// (rtl_model/src/control.rs, Control; Model::budget; the model's `cycle`). Every input is sampled at
// the clock edge (CtlIn); the outputs are registers.
`default_nettype none
`include "cde_defs.vh"

module cde_ctl #(
    parameter READ_LATENCY           = 16,        // mem.read_latency (the pre-header budget)
    parameter WORD_BYTES             = 8,         // mem.word_bytes (the pre-header budget)
    parameter WATCHDOG_IDLE_CYCLES   = 1048576,   // watchdog_idle_cycles (>= 1024; u64: up to 64 bits)
    parameter VERTEX_BEFORE_TRIANGLE = 1          // vertex_before_triangle (the stall accounting)
) (
    input  wire         clk,
    input  wire         rst,
    // CtlIn::inp
    input  wire         tri_ready,
    input  wire         vtx_ready,
    input  wire         mem_ready,
    input  wire         mem_req,              // CtlIn::mem_req (FETCH req_valid: a request accepted)
    input  wire         mem_rsp,              // CtlIn::mem_rsp (MEM rsp_valid)
    // CtlIn::hdr (HdrOut) and Model::budget
    input  wire         hdr_ok,               // hdr.hdr is Some
    input  wire [31:0]  hdr_vertex_count,     // Hdr::vertex_count (done)
    input  wire [63:0]  hdr_budget,           // Hdr::budget
    input  wire         hdr_error_valid,      // hdr.error is Some
    input  wire [3:0]   hdr_error_code,
    input  wire [63:0]  hdr_error_detail,
    input  wire         hdr_active,           // hdr.active
    // CtlIn::crc (CrcOut)
    input  wire         crc_result_valid,
    input  wire [31:0]  crc_result,
    input  wire [31:0]  crc_stored,
    input  wire         crc_zero_feed,
    // CtlIn::dec, dec_pos
    input  wire         dec_push_valid,       // DecOut::push is Some (the pushed Cmd is not read)
    input  wire [39:0]  dec_pos,              // dec.bitpos
    // CtlIn::fc (FcOut), fc_cmds, fc_ended
    input  wire [2:0]   fc_stall,             // FcOut::stall (fc.stall_cause)
    input  wire         fc_error_valid,       // FcOut::error is Some: (code, command, bit, detail)
    input  wire [3:0]   fc_error_code,
    input  wire [31:0]  fc_error_command,
    input  wire [39:0]  fc_error_bit,
    input  wire [63:0]  fc_error_detail,
    input  wire [4:0]   fc_rotations,         // FcOut::rotations (<= max_skip <= 16)
    input  wire [4:0]   fc_compactions,       // FcOut::compactions (<= max_skip <= 16)
    input  wire         fc_ref_ram,
    input  wire         fc_ref_wait,
    input  wire [24:0]  fc_len_after_cmd,     // FcOut::len_after_cmd (25 bits as docs/rtl.md)
    input  wire [31:0]  fc_cmds,              // FC's cmds register (<= command_count < 2^32)
    input  wire         fc_ended,             // FC's ended register
    // CtlIn::asm (AsmOut), asm_empty
    input  wire         asm_emit,
    input  wire         asm_suppress,
    input  wire         asm_empty,            // asm.valid low
    // CtlIn::out (OutPort), ofifo_empty
    input  wire         out_valid,
    input  wire         out_vertex_wait,
    input  wire         out_fire,
    input  wire         ofifo_empty,          // ofifo.count == 0
    // CtlIn::vtx (VtxOut), vtx_delivered, vtx_fifo_count
    input  wire         vtx_record_valid,     // VtxOut::record is Some
    input  wire         vtx_valid,
    input  wire         vtx_fire,
    input  wire [31:0]  vtx_delivered,        // <= vertex_count < 2^31
    input  wire [10:0]  vtx_fifo_count,
    input  wire         vtx_error_valid,      // VtxOut::error is Some (version 2: vertex_invalid)
    input  wire [63:0]  vtx_error_detail,
    input  wire         vtx_busy,             // VtxOut::busy (holds done)
    // CtlOut
    output wire         halted,
    output wire         done,
    output wire         error,
    // The model's cycle counter (clk.cycle) and the error register (ErrorInfo)
    output reg  [63:0]  cycle,
    output reg  [3:0]   err_code,
    output reg  [63:0]  err_cycle,
    output reg  [31:0]  err_command,
    output reg  [39:0]  err_bit,
    output reg  [63:0]  err_detail,
    // Perf
    output reg  [63:0]  perf_cycles,
    output reg  [63:0]  perf_commands,
    output reg  [63:0]  perf_triangles,
    output reg  [63:0]  perf_suppressed,
    output reg  [63:0]  perf_stall_input_starvation,
    output reg  [63:0]  perf_stall_output_backpressure,
    output reg  [63:0]  perf_stall_frontier_hazard,
    output reg  [63:0]  perf_stall_implicit_step,
    output reg  [63:0]  perf_stall_vertex_wait,
    output reg  [63:0]  perf_stall_other,
    output reg  [63:0]  perf_implicit_steps,
    output reg  [63:0]  perf_rotations,
    output reg  [63:0]  perf_compactions,
    output reg  [63:0]  perf_ref_ram_reads,
    output reg  [63:0]  perf_ref_ram_waits,
    output reg  [63:0]  perf_mem_requests,
    output reg  [63:0]  perf_vertices,
    output reg  [63:0]  perf_max_frontier,
    output reg  [63:0]  perf_vertex_wait_cycles
);
    // Model::budget before the header is checked: 4096 + (L + 4) (96 / W + 4).
    // The parameters at 64 bits (waiver: an override comes at whatever width the instantiation gives).
    /* verilator lint_off WIDTH */
    localparam [63:0] L64 = READ_LATENCY;
    localparam [63:0] W64 = WORD_BYTES;
    localparam [63:0] IDLE_MAX = WATCHDOG_IDLE_CYCLES;
    /* verilator lint_on WIDTH */
    localparam [63:0] PRE_BUDGET = 64'd4096 + (L64 + 64'd4) * (64'd96 / W64 + 64'd4);

    reg        done_q;
    reg [63:0] idle;                      // Control::idle
    reg [63:0] charged;                   // Control::charged

    assign error  = (err_code != `ERR_NONE);
    assign done   = done_q;
    assign halted = done_q | error;

    wire [63:0] budget = hdr_ok ? hdr_budget : PRE_BUDGET;

    // ---- Control::next ----
    wire [5:0] steps = {1'b0, fc_rotations} + {1'b0, fc_compactions};
    wire progress = mem_rsp | dec_push_valid | (fc_stall == `STALL_NONE) | (steps != 6'd0)
                  | asm_emit | asm_suppress | out_fire | vtx_record_valid | vtx_fire
                  | crc_zero_feed | hdr_active;
    wire [63:0] idle_n    = progress ? 64'd0 : idle + 64'd1;
    wire pressured = (out_valid & ~tri_ready) | (vtx_valid & ~vtx_ready) | ~mem_ready;
    wire [63:0] charged_n = pressured ? charged : charged + 64'd1;

    // The error source, in control.rs's priority order; done only on a good CRC after END.
    reg        set;
    reg [3:0]  n_code;
    reg [31:0] n_command;
    reg [39:0] n_bit;
    reg [63:0] n_detail;
    reg        n_done;
    always @* begin
        set = 1'b0; n_code = `ERR_NONE; n_command = 32'd0; n_bit = 40'd0; n_detail = 64'd0; n_done = 1'b0;
        if (hdr_error_valid) begin
            set = 1'b1; n_code = hdr_error_code; n_detail = hdr_error_detail;
        end else if (fc_error_valid) begin
            set = 1'b1; n_code = fc_error_code; n_command = fc_error_command; n_bit = fc_error_bit;
            n_detail = fc_error_detail;
        end else if (vtx_error_valid) begin
            set = 1'b1; n_code = `ERR_VERTEX_INVALID; n_command = fc_cmds; n_bit = dec_pos;
            n_detail = vtx_error_detail;
        end else if (idle_n > IDLE_MAX || charged_n > budget) begin
            set = 1'b1; n_code = `ERR_WATCHDOG; n_command = fc_cmds; n_bit = dec_pos; n_detail = charged_n;
        end else if (fc_ended && hdr_ok && crc_result_valid) begin
            if (crc_result != crc_stored) begin
                set = 1'b1; n_code = `ERR_INTEGRITY; n_command = fc_cmds; n_bit = dec_pos;
                n_detail = {crc_result, crc_stored};
            end else begin
                // END retired, CRC good, every triangle and vertex record delivered.
                n_done = asm_empty & ofifo_empty & ~asm_emit & (vtx_delivered == hdr_vertex_count)
                       & (vtx_fifo_count == 11'd0) & ~vtx_busy;
            end
        end
    end

    // ---- count: the counters' increments of the cycle ----
    wire st_none  = (fc_stall == `STALL_NONE);
    wire bp_vwait = out_vertex_wait | (tri_ready & (VERTEX_BEFORE_TRIANGLE != 0));
    wire drain_bp = fc_ended & ((out_valid & ~tri_ready) | (vtx_valid & ~vtx_ready));
    wire inc_starve = (fc_stall == `STALL_INPUT_STARVATION);
    wire inc_bp     = ((fc_stall == `STALL_OUTPUT_BACKPRESSURE) & ~bp_vwait)
                    | ((fc_stall == `STALL_OTHER) & drain_bp);
    wire inc_vwait  = ((fc_stall == `STALL_OUTPUT_BACKPRESSURE) & bp_vwait)
                    | (fc_stall == `STALL_VERTEX_WAIT);
    wire inc_hazard = (fc_stall == `STALL_FRONTIER_HAZARD);
    wire inc_step   = (fc_stall == `STALL_IMPLICIT_STEP);
    wire inc_other  = (fc_stall == `STALL_OTHER) & ~drain_bp;
    wire [63:0] len_after = {39'd0, fc_len_after_cmd};

    // ---- Control::commit (and the model's cycle counter, which runs on when halted) ----
    always @(posedge clk) begin
        if (rst) begin
            cycle       <= 64'd0;
            err_code    <= `ERR_NONE;
            err_cycle   <= 64'd0;
            err_command <= 32'd0;
            err_bit     <= 40'd0;
            err_detail  <= 64'd0;
            done_q      <= 1'b0;
            idle        <= 64'd0;
            charged     <= 64'd0;
            perf_cycles                    <= 64'd0;
            perf_commands                  <= 64'd0;
            perf_triangles                 <= 64'd0;
            perf_suppressed                <= 64'd0;
            perf_stall_input_starvation    <= 64'd0;
            perf_stall_output_backpressure <= 64'd0;
            perf_stall_frontier_hazard     <= 64'd0;
            perf_stall_implicit_step       <= 64'd0;
            perf_stall_vertex_wait         <= 64'd0;
            perf_stall_other               <= 64'd0;
            perf_implicit_steps            <= 64'd0;
            perf_rotations                 <= 64'd0;
            perf_compactions               <= 64'd0;
            perf_ref_ram_reads             <= 64'd0;
            perf_ref_ram_waits             <= 64'd0;
            perf_mem_requests              <= 64'd0;
            perf_vertices                  <= 64'd0;
            perf_max_frontier              <= 64'd0;
            perf_vertex_wait_cycles        <= 64'd0;
        end else begin
            cycle <= cycle + 64'd1;
            if (!halted) begin
                idle    <= idle_n;
                charged <= charged_n;
                done_q  <= n_done;
                if (set) begin
                    err_code    <= n_code;
`ifdef CDE_BUG_11
                    err_cycle   <= cycle + 64'd1;   // BUG 11: stamped with the counter's next value
`else
                    err_cycle   <= cycle;
`endif
                    err_command <= n_command;
                    err_bit     <= n_bit;
                    err_detail  <= n_detail;
                end
                perf_cycles                    <= perf_cycles + 64'd1;
                perf_commands                  <= perf_commands + {63'd0, st_none};
                perf_stall_input_starvation    <= perf_stall_input_starvation + {63'd0, inc_starve};
                perf_stall_output_backpressure <= perf_stall_output_backpressure + {63'd0, inc_bp};
                perf_stall_frontier_hazard     <= perf_stall_frontier_hazard + {63'd0, inc_hazard};
                perf_stall_implicit_step       <= perf_stall_implicit_step + {63'd0, inc_step};
                perf_stall_vertex_wait         <= perf_stall_vertex_wait + {63'd0, inc_vwait};
                perf_stall_other               <= perf_stall_other + {63'd0, inc_other};
                perf_implicit_steps            <= perf_implicit_steps + {58'd0, steps};
                perf_rotations                 <= perf_rotations + {59'd0, fc_rotations};
                perf_compactions               <= perf_compactions + {59'd0, fc_compactions};
                perf_ref_ram_reads             <= perf_ref_ram_reads + {63'd0, st_none & fc_ref_ram};
                perf_ref_ram_waits             <= perf_ref_ram_waits + {63'd0, fc_ref_wait};
                perf_triangles                 <= perf_triangles + {63'd0, asm_emit};
                perf_suppressed                <= perf_suppressed + {63'd0, asm_suppress};
                perf_mem_requests              <= perf_mem_requests + {63'd0, mem_req};
                perf_vertices                  <= perf_vertices + {63'd0, vtx_fire};
                perf_vertex_wait_cycles        <= perf_vertex_wait_cycles + {63'd0, out_vertex_wait};
                if (len_after > perf_max_frontier) perf_max_frontier <= len_after;
            end
        end
    end
endmodule
`default_nettype wire
