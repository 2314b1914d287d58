// cde_decoder: the top of the reference RTL of the BFT decoder (docs/rtl.md). It is the netlist of
// rtl_model/src/model.rs: it instantiates one module per stage and wires their ports exactly as
// `Model::step` builds each stage's inputs from the other stages' outputs. Its ports are the model's
// `Inputs` / `Outputs` and the memory port (docs/cosim.md). Parameters come from `cde_cfg.vh`, which
// `cde hdl-params CONFIG.ron` writes: the RON configuration is the one source of truth.
`default_nettype none
`include "cde_defs.vh"
`include "cde_cfg.vh"

module cde_decoder #(
    parameter WORD_BYTES             = `CDE_WORD_BYTES,
    parameter READ_LATENCY           = `CDE_READ_LATENCY,
    parameter MAX_OUTSTANDING        = `CDE_MAX_OUTSTANDING,
    parameter CMD_FIFO_WORDS         = `CDE_CMD_FIFO_WORDS,
    parameter VTX_FIFO_WORDS         = `CDE_VTX_FIFO_WORDS,
    parameter OVR_FIFO_WORDS         = `CDE_OVR_FIFO_WORDS,
    parameter VERTEX_WINDOW_BITS     = `CDE_VERTEX_WINDOW_BITS,
    parameter CMD_QUEUE              = `CDE_CMD_QUEUE,
    parameter DEPTH                  = `CDE_DEPTH,
    parameter HEAD_WINDOW            = `CDE_HEAD_WINDOW,
    parameter TAIL_BUFFER            = `CDE_TAIL_BUFFER,
    parameter TAIL_KEEP              = `CDE_TAIL_KEEP,
    parameter MAX_SKIP               = `CDE_MAX_SKIP,
    parameter OUT_FIFO               = `CDE_OUT_FIFO,
    parameter VTX_OUT_FIFO           = `CDE_VTX_OUT_FIFO,
    parameter VERTEX_BEFORE_TRIANGLE = `CDE_VERTEX_BEFORE_TRIANGLE,
    parameter [63:0] WATCHDOG_IDLE_CYCLES = `CDE_WATCHDOG_IDLE_CYCLES
) (
    input  wire                clk,
    input  wire                rst,            // Inputs::rst (synchronous)
    input  wire                tri_ready,      // Inputs::tri_ready (out.ready)
    input  wire                vtx_ready,      // Inputs::vtx_ready
    input  wire                mem_ready,      // Inputs::mem_ready (the memory's ARREADY)
    input  wire [63:0]         stream_len,     // the DMA descriptor's length in bytes
    // memory port: a request issues when mem_req_valid is high (it already includes mem_ready)
    output wire                mem_req_valid,
    output wire [1:0]          mem_req_stream,
    output wire [`ADDR_W-1:0]  mem_req_addr,
    input  wire                mem_rsp_valid,
    input  wire [1:0]          mem_rsp_stream,
    input  wire [`ADDR_W-1:0]  mem_rsp_addr,
    input  wire [`WORD_W-1:0]  mem_rsp_data,
    // Outputs::tri: the triangle port (a transfer is tri_valid && tri_ready)
    output wire                tri_valid,
    output wire [31:0]         tri_v0,
    output wire [31:0]         tri_v1,
    output wire [31:0]         tri_v2,
    output wire [3:0]          tri_op,
    output wire [31:0]         tri_command,
    // Outputs::vtx: the vertex port (a transfer is vtx_valid && vtx_ready)
    output wire                vtx_valid,
    output wire [31:0]         vtx_index,
    output wire [15:0]         vtx_x,
    output wire [15:0]         vtx_y,
    output wire [15:0]         vtx_z,
    output wire [15:0]         vtx_colour,
    // Outputs::suppressed (debug): a deleted face the status-bit filter dropped this cycle
    output wire                suppressed_valid,
    output wire [31:0]         suppressed_v0,
    output wire [31:0]         suppressed_v1,
    output wire [31:0]         suppressed_v2,
    output wire [3:0]          suppressed_op,
    output wire [31:0]         suppressed_command,
    // Outputs::retired (debug): the command the frontier controller retired this cycle
    output wire                retired_valid,
    output wire [31:0]         retired_index,
    output wire [3:0]          retired_op,
    // Outputs::done / error (registered)
    output wire                done,
    output wire                error
);
    // ---------------------------------------------------------------- CTL's registered outputs
    wire halted;
    wire vtx_intro_room;   // VTX's: FC may send a face (version 2's introduction FIFO has room)

    // ---------------------------------------------------------------- HDR
    // The checked header's fields are all brought out (debug, probes); two have no reader here.
    /* verilator lint_off UNUSEDSIGNAL */
    wire [31:0] hdr_max_frontier, hdr_isolated;
    /* verilator lint_on UNUSEDSIGNAL */
    wire        hdr_ok;
    wire [15:0] hdr_flags;
    wire [7:0]  hdr_quant_bits;
    wire [31:0] hdr_vertex_count, hdr_triangle_count, hdr_command_count, hdr_component_count;
    wire [31:0] hdr_record_bits, hdr_id_bits, hdr_traversed;
    wire [63:0] hdr_command_bits, hdr_cmd_off, hdr_len, hdr_limit, hdr_budget;
    wire        hdr_error_valid, hdr_active;
    wire [3:0]  hdr_error_code;
    wire [63:0] hdr_error_detail;
    wire [15:0] hdr_version;
    wire [7:0]  hdr_window_bits;
    wire [63:0] hdr_vertex_bits, hdr_vtx_off, hdr_ovr_off;
    wire [31:0] hdr_override_count, hdr_ovr_bits;
    wire        hdr_more;
    wire        hdr_v2 = hdr_version == 16'd2;

    cde_hdr #(.WORD_BYTES(WORD_BYTES), .DEPTH(DEPTH), .READ_LATENCY(READ_LATENCY),
              .WINDOW_BITS(VERTEX_WINDOW_BITS)) hdr (
        .clk(clk), .rst(rst),
        .rsp_valid(mem_rsp_valid), .rsp_stream(mem_rsp_stream), .rsp_addr(mem_rsp_addr), .rsp_data(mem_rsp_data),
        .stream_len(stream_len),
        .hdr_ok(hdr_ok), .hdr_version(hdr_version), .hdr_window_bits(hdr_window_bits),
        .hdr_vertex_bits(hdr_vertex_bits), .hdr_override_count(hdr_override_count), .hdr_vtx_off(hdr_vtx_off),
        .hdr_ovr_off(hdr_ovr_off), .hdr_ovr_bits(hdr_ovr_bits), .hdr_flags(hdr_flags), .hdr_quant_bits(hdr_quant_bits),
        .hdr_vertex_count(hdr_vertex_count), .hdr_triangle_count(hdr_triangle_count),
        .hdr_command_count(hdr_command_count), .hdr_component_count(hdr_component_count),
        .hdr_max_frontier(hdr_max_frontier), .hdr_isolated(hdr_isolated), .hdr_command_bits(hdr_command_bits),
        .hdr_record_bits(hdr_record_bits), .hdr_cmd_off(hdr_cmd_off), .hdr_len(hdr_len), .hdr_id_bits(hdr_id_bits),
        .hdr_traversed(hdr_traversed), .hdr_limit(hdr_limit), .hdr_budget(hdr_budget),
        .error_valid(hdr_error_valid), .error_code(hdr_error_code), .error_detail(hdr_error_detail),
        .active(hdr_active), .more(hdr_more)
    );

    // ---------------------------------------------------------------- FETCH, CFIFO, VFIFO, RFIFO
    wire [10:0] cfifo_count, vfifo_count, rfifo_count;
    wire [15:0] fetch_outstanding;
    cde_fetch #(.WORD_BYTES(WORD_BYTES), .MAX_OUTSTANDING(MAX_OUTSTANDING), .CMD_FIFO_WORDS(CMD_FIFO_WORDS),
                .VTX_FIFO_WORDS(VTX_FIFO_WORDS), .OVR_FIFO_WORDS(OVR_FIFO_WORDS)) fetch (
        .clk(clk), .rst(rst), .halted(halted), .mem_ready(mem_ready),
        .hdr_ok(hdr_ok), .hdr_cmd_off(hdr_cmd_off), .hdr_len(hdr_len), .hdr_ovr_off(hdr_ovr_off),
        .hdr_override_count(hdr_override_count), .hdr_more(hdr_more),
        .cfifo_count(cfifo_count), .vfifo_count(vfifo_count), .rfifo_count(rfifo_count),
        .rsp_valid(mem_rsp_valid), .rsp_stream(mem_rsp_stream),
        .req_valid(mem_req_valid), .req_stream(mem_req_stream), .req_addr(mem_req_addr),
        .outstanding(fetch_outstanding)
    );

    wire                dec_take, vtx_take, vtx_take_ovr;
    wire                cfifo_valid, vfifo_valid, rfifo_valid;
    wire [`ADDR_W-1:0]  cfifo_addr, vfifo_addr, rfifo_addr;
    wire [`WORD_W-1:0]  cfifo_data, vfifo_data, rfifo_data;
    cde_word_fifo #(.DEPTH_WORDS(CMD_FIFO_WORDS), .STREAM(1)  /* `STREAM_COMMAND, as the integer the FIFO takes */) cfifo (
        .clk(clk), .rst(rst),
        .rsp_valid(mem_rsp_valid), .rsp_stream(mem_rsp_stream), .rsp_addr(mem_rsp_addr), .rsp_data(mem_rsp_data),
        .take(dec_take),
        .count(cfifo_count), .front_valid(cfifo_valid), .front_addr(cfifo_addr), .front_data(cfifo_data)
    );
    cde_word_fifo #(.DEPTH_WORDS(VTX_FIFO_WORDS), .STREAM(2)  /* `STREAM_VERTEX */) vfifo (
        .clk(clk), .rst(rst),
        .rsp_valid(mem_rsp_valid), .rsp_stream(mem_rsp_stream), .rsp_addr(mem_rsp_addr), .rsp_data(mem_rsp_data),
        .take(vtx_take),
        .count(vfifo_count), .front_valid(vfifo_valid), .front_addr(vfifo_addr), .front_data(vfifo_data)
    );
    cde_word_fifo #(.DEPTH_WORDS(OVR_FIFO_WORDS), .STREAM(3)  /* `STREAM_OVERRIDE */) rfifo (
        .clk(clk), .rst(rst),
        .rsp_valid(mem_rsp_valid), .rsp_stream(mem_rsp_stream), .rsp_addr(mem_rsp_addr), .rsp_data(mem_rsp_data),
        .take(vtx_take_ovr),
        .count(rfifo_count), .front_valid(rfifo_valid), .front_addr(rfifo_addr), .front_data(rfifo_data)
    );

    // ---------------------------------------------------------------- CRC
    wire        crc_result_valid, crc_zero_feed;
    wire [31:0] crc_result, crc_stored;
    cde_crc #(.WORD_BYTES(WORD_BYTES)) crc (
        .clk(clk), .rst(rst),
        .hdr_ok(hdr_ok), .hdr_v2(hdr_v2), .hdr_cmd_off(hdr_cmd_off), .hdr_len(hdr_len),
        .rsp_valid(mem_rsp_valid), .rsp_stream(mem_rsp_stream), .rsp_addr(mem_rsp_addr), .rsp_data(mem_rsp_data),
        .result_valid(crc_result_valid), .result(crc_result), .stored(crc_stored), .zero_feed(crc_zero_feed)
    );

    // ---------------------------------------------------------------- DEC, CMDQ
    wire [3:0]          cmdq_count;
    wire                dec_push_valid;
    /* verilator lint_off UNUSEDSIGNAL */
    wire                dec_starved;        // dec.starved: a probe of DEC's (CTL does not read it)
    /* verilator lint_on UNUSEDSIGNAL */
    wire [39:0]         dec_pos;
    wire [`CMD_W-1:0]   dec_push_cmd;
    wire                fc_pop_cmd;
    wire                cmdq_head_valid, cmdq_next_valid;
    wire [`CMD_W-1:0]   cmdq_head_cmd, cmdq_next_cmd;
    /* verilator lint_off WIDTH */
    wire cmdq_ready = cmdq_count < CMD_QUEUE;   // dec.ready: the queue has room (from its register)
    /* verilator lint_on WIDTH */
    cde_dec #(.WORD_BYTES(WORD_BYTES)) dec (
        .clk(clk), .rst(rst),
        .hdr_ok(hdr_ok), .hdr_flags(hdr_flags), .hdr_id_bits(hdr_id_bits), .hdr_command_bits(hdr_command_bits),
        .hdr_cmd_off(hdr_cmd_off),
        .halted(halted), .cmdq_ready(cmdq_ready),
        .cfifo_valid(cfifo_valid), .cfifo_addr(cfifo_addr), .cfifo_data(cfifo_data),
        .push_valid(dec_push_valid), .push_cmd(dec_push_cmd), .take(dec_take), .starved(dec_starved),
        .pos_out(dec_pos)
    );
    cde_cmdq #(.CMD_QUEUE(CMD_QUEUE)) cmdq (
        .clk(clk), .rst(rst),
        .push_valid(dec_push_valid), .push_cmd(dec_push_cmd), .pop(fc_pop_cmd),
        .count(cmdq_count), .head_valid(cmdq_head_valid), .head_cmd(cmdq_head_cmd),
        .next_valid(cmdq_next_valid), .next_cmd(cmdq_next_cmd)
    );

    // ---------------------------------------------------------------- FC, FRAM
    wire               ram_q0_valid, ram_q0_bypass, ram_q1_valid, ram_q1_bypass;
    wire [31:0]        ram_q0_pos, ram_q0_data, ram_q1_pos, ram_q1_data;
    wire               rd0_en, rd1_en, wr0_en, wr1_en;
    wire [31:0]        rd0_pos, rd1_pos, wr0_pos, wr1_pos, wr0_data, wr1_data;
    wire               asm_ready;
    wire               fc_retired_valid, fc_tri_valid, fc_error_valid, fc_ref_ram, fc_ref_wait, fc_ended;
    wire [31:0]        fc_retired_index, fc_error_command, fc_cmds;
    wire [3:0]         fc_retired_op, fc_error_code;
    wire [`TRI_W-1:0]  fc_tri;
    wire [2:0]         fc_stall;
    wire [39:0]        fc_error_bit;
    wire [63:0]        fc_error_detail;
    wire [4:0]         fc_rotations, fc_compactions;
    /* verilator lint_off UNUSEDSIGNAL */
    wire [31:0]        fc_len_after_cmd;   // CTL takes the 25 bits a frontier length needs
    /* verilator lint_on UNUSEDSIGNAL */
    // The frontier.* probes (docs/rtl.md section 8), driven by FC: read by the co-simulation harness
    // and waveform viewers by name, not by logic.
    /* verilator lint_off UNUSEDSIGNAL */
    wire [23:0]        frontier_head, frontier_tail, frontier_refill_ptr, frontier_wb_ptr;
    wire [24:0]        frontier_len, frontier_live;
    wire [31:0]        frontier_next_vertex;
    wire [30:0]        frontier_f0, frontier_f1, frontier_f2, frontier_ft;
    wire               frontier_f0_dead, frontier_f1_dead, frontier_f2_dead, frontier_ft_dead;
    wire               frontier_f0_valid, frontier_f1_valid, frontier_f2_valid;
    wire [5:0]         frontier_win_count, frontier_tb_count;
    /* verilator lint_on UNUSEDSIGNAL */

    cde_fc #(.DEPTH(DEPTH), .HEAD_WINDOW(HEAD_WINDOW), .TAIL_BUFFER(TAIL_BUFFER), .TAIL_KEEP(TAIL_KEEP),
             .MAX_SKIP(MAX_SKIP)) fc (
        .clk(clk), .rst(rst),
        .hdr_ok(hdr_ok), .hdr_vertex_count(hdr_vertex_count),
        .hdr_triangle_count(hdr_triangle_count), .hdr_command_count(hdr_command_count),
        .hdr_component_count(hdr_component_count), .hdr_traversed(hdr_traversed), .hdr_limit(hdr_limit),
        .halted(halted),
        .cmd_valid(cmdq_head_valid), .cmd(cmdq_head_cmd), .cmd_next_valid(cmdq_next_valid), .cmd_next(cmdq_next_cmd),
        .ram_q0_valid(ram_q0_valid), .ram_q0_pos(ram_q0_pos), .ram_q0_data(ram_q0_data), .ram_q0_bypass(ram_q0_bypass),
        .ram_q1_valid(ram_q1_valid), .ram_q1_pos(ram_q1_pos), .ram_q1_data(ram_q1_data), .ram_q1_bypass(ram_q1_bypass),
        .asm_ready(asm_ready & vtx_intro_room),   // version 2: room for the face's introductions
        .ports_rd0_en(rd0_en), .ports_rd0_pos(rd0_pos), .ports_wr0_en(wr0_en), .ports_wr0_pos(wr0_pos),
        .ports_wr0_data(wr0_data),
        .ports_rd1_en(rd1_en), .ports_rd1_pos(rd1_pos), .ports_wr1_en(wr1_en), .ports_wr1_pos(wr1_pos),
        .ports_wr1_data(wr1_data),
        .pop_cmd(fc_pop_cmd),
        .retired_valid(fc_retired_valid), .retired_index(fc_retired_index), .retired_op(fc_retired_op),
        .tri_valid(fc_tri_valid), .tri_face(fc_tri), .stall(fc_stall),
        .error_valid(fc_error_valid), .error_code(fc_error_code), .error_command(fc_error_command),
        .error_bit(fc_error_bit), .error_detail(fc_error_detail),
        .rotations(fc_rotations), .compactions(fc_compactions), .ref_ram(fc_ref_ram), .ref_wait(fc_ref_wait),
        .len_after_cmd(fc_len_after_cmd), .cmds(fc_cmds), .ended(fc_ended),
        .frontier_head(frontier_head), .frontier_tail(frontier_tail), .frontier_len(frontier_len),
        .frontier_live(frontier_live), .frontier_next_vertex(frontier_next_vertex),
        .frontier_f0(frontier_f0), .frontier_f0_dead(frontier_f0_dead), .frontier_f0_valid(frontier_f0_valid),
        .frontier_f1(frontier_f1), .frontier_f1_dead(frontier_f1_dead), .frontier_f1_valid(frontier_f1_valid),
        .frontier_f2(frontier_f2), .frontier_f2_dead(frontier_f2_dead), .frontier_f2_valid(frontier_f2_valid),
        .frontier_ft(frontier_ft), .frontier_ft_dead(frontier_ft_dead),
        .frontier_win_count(frontier_win_count), .frontier_tb_count(frontier_tb_count),
        .frontier_refill_ptr(frontier_refill_ptr), .frontier_wb_ptr(frontier_wb_ptr)
    );

    cde_fram #(.DEPTH(DEPTH)) fram (
        .clk(clk), .rst(rst),
        .ports_rd0_en(rd0_en), .ports_rd0_pos(rd0_pos), .ports_wr0_en(wr0_en), .ports_wr0_pos(wr0_pos),
        .ports_wr0_data(wr0_data),
        .ports_rd1_en(rd1_en), .ports_rd1_pos(rd1_pos), .ports_wr1_en(wr1_en), .ports_wr1_pos(wr1_pos),
        .ports_wr1_data(wr1_data),
        .q0_valid(ram_q0_valid), .q0_pos(ram_q0_pos), .q0_data(ram_q0_data), .q0_bypass(ram_q0_bypass),
        .q1_valid(ram_q1_valid), .q1_pos(ram_q1_pos), .q1_data(ram_q1_data), .q1_bypass(ram_q1_bypass)
    );

    // ---------------------------------------------------------------- ASM, OFIFO
    wire [10:0]        ofifo_count;
    wire               asm_emit, asm_suppress, asm_slot_valid;
    wire [`TRI_W-1:0]  asm_slot;
    cde_asm #(.OUT_FIFO(OUT_FIFO)) asm (
        .clk(clk), .rst(rst), .ofifo_count(ofifo_count),
        .load_valid(fc_tri_valid), .load(fc_tri),
        .emit(asm_emit), .suppress(asm_suppress), .ready(asm_ready), .slot_valid(asm_slot_valid), .slot(asm_slot)
    );

    wire [31:0]        vtx_delivered;
    wire               out_valid, out_vertex_wait, out_fire;
    /* verilator lint_off UNUSEDSIGNAL */
    wire [`TRI_W-1:0]  ofifo_head;   // its deleted bit is always 0 (ASM drops deleted faces)
    /* verilator lint_on UNUSEDSIGNAL */
    cde_ofifo #(.OUT_FIFO(OUT_FIFO), .VERTEX_BEFORE_TRIANGLE(VERTEX_BEFORE_TRIANGLE)) ofifo (
        .clk(clk), .rst(rst), .halted(halted), .tri_ready(tri_ready), .vtx_delivered(vtx_delivered),
        .push_valid(asm_emit), .push(asm_slot),
        .valid(out_valid), .vertex_wait(out_vertex_wait), .fire(out_fire), .count(ofifo_count), .head(ofifo_head)
    );

    // ---------------------------------------------------------------- VTX
    wire               vtx_record_valid, vtx_chan_valid, vtx_fire;
    wire [`VREC_W-1:0] vtx_head;
    /* verilator lint_off UNUSEDSIGNAL */
    wire [`VREC_W-1:0] vtx_record;   // VtxOut::record: CTL counts it by its valid only
    /* verilator lint_on UNUSEDSIGNAL */
    wire [10:0]        vtx_fifo_count;
    wire               vtx_error_valid, vtx_busy;
    wire [63:0]        vtx_error_detail;
    cde_vtx #(.WORD_BYTES(WORD_BYTES), .VTX_OUT_FIFO(VTX_OUT_FIFO), .WINDOW_BITS(VERTEX_WINDOW_BITS)) vtx (
        .clk(clk), .rst(rst),
        .hdr_ok(hdr_ok), .hdr_flags(hdr_flags), .hdr_quant_bits(hdr_quant_bits), .hdr_id_bits(hdr_id_bits),
        .hdr_window_bits(hdr_window_bits), .hdr_v2(hdr_v2), .hdr_vertex_count(hdr_vertex_count),
        .hdr_traversed(hdr_traversed), .hdr_record_bits(hdr_record_bits), .hdr_vtx_off(hdr_vtx_off),
        .hdr_cmd_off(hdr_cmd_off), .hdr_vertex_bits(hdr_vertex_bits), .hdr_override_count(hdr_override_count),
        .hdr_ovr_off(hdr_ovr_off), .hdr_ovr_bits(hdr_ovr_bits),
        .halted(halted), .vtx_ready(vtx_ready),
        .vfifo_valid(vfifo_valid), .vfifo_addr(vfifo_addr), .vfifo_data(vfifo_data),
        .rfifo_valid(rfifo_valid), .rfifo_addr(rfifo_addr), .rfifo_data(rfifo_data),
        .intro_valid(fc_tri_valid), .intro_face(fc_tri),
        .take(vtx_take), .take_ovr(vtx_take_ovr), .record_valid(vtx_record_valid), .record(vtx_record),
        .valid(vtx_chan_valid), .fire(vtx_fire), .head(vtx_head), .delivered(vtx_delivered),
        .fifo_count(vtx_fifo_count), .error_valid(vtx_error_valid), .error_detail(vtx_error_detail),
        .busy(vtx_busy), .intro_room(vtx_intro_room)
    );

    // ---------------------------------------------------------------- CTL
    // clk.cycle, the error register and the counters: probes and debug outputs, read by name.
    /* verilator lint_off UNUSEDSIGNAL */
    wire [63:0] clk_cycle;
    wire [3:0]  err_code;
    wire [63:0] err_cycle, err_detail;
    wire [31:0] err_command;
    wire [39:0] err_bit;
    wire [63:0] perf_cycles, perf_commands, perf_triangles, perf_suppressed;
    wire [63:0] perf_stall_input_starvation, perf_stall_output_backpressure, perf_stall_frontier_hazard;
    wire [63:0] perf_stall_implicit_step, perf_stall_vertex_wait, perf_stall_other;
    wire [63:0] perf_implicit_steps, perf_rotations, perf_compactions, perf_ref_ram_reads, perf_ref_ram_waits;
    wire [63:0] perf_mem_requests, perf_vertices, perf_max_frontier, perf_vertex_wait_cycles;
    /* verilator lint_on UNUSEDSIGNAL */
    cde_ctl #(.READ_LATENCY(READ_LATENCY), .WORD_BYTES(WORD_BYTES), .WATCHDOG_IDLE_CYCLES(WATCHDOG_IDLE_CYCLES),
              .VERTEX_BEFORE_TRIANGLE(VERTEX_BEFORE_TRIANGLE)) ctl (
        .clk(clk), .rst(rst),
        .tri_ready(tri_ready), .vtx_ready(vtx_ready), .mem_ready(mem_ready),
        .mem_req(mem_req_valid), .mem_rsp(mem_rsp_valid),
        .hdr_ok(hdr_ok), .hdr_vertex_count(hdr_vertex_count), .hdr_budget(hdr_budget),
        .hdr_error_valid(hdr_error_valid), .hdr_error_code(hdr_error_code), .hdr_error_detail(hdr_error_detail),
        .hdr_active(hdr_active),
        .crc_result_valid(crc_result_valid), .crc_result(crc_result), .crc_stored(crc_stored),
        .crc_zero_feed(crc_zero_feed),
        .dec_push_valid(dec_push_valid), .dec_pos(dec_pos),
        .fc_stall(fc_stall), .fc_error_valid(fc_error_valid), .fc_error_code(fc_error_code),
        .fc_error_command(fc_error_command), .fc_error_bit(fc_error_bit), .fc_error_detail(fc_error_detail),
        .fc_rotations(fc_rotations), .fc_compactions(fc_compactions), .fc_ref_ram(fc_ref_ram),
        .fc_ref_wait(fc_ref_wait), .fc_len_after_cmd(fc_len_after_cmd[24:0]), .fc_cmds(fc_cmds), .fc_ended(fc_ended),
        .asm_emit(asm_emit), .asm_suppress(asm_suppress), .asm_empty(!asm_slot_valid),
        .out_valid(out_valid), .out_vertex_wait(out_vertex_wait), .out_fire(out_fire),
        .ofifo_empty(ofifo_count == 11'd0),
        .vtx_record_valid(vtx_record_valid), .vtx_valid(vtx_chan_valid), .vtx_fire(vtx_fire),
        .vtx_delivered(vtx_delivered), .vtx_fifo_count(vtx_fifo_count),
        .vtx_error_valid(vtx_error_valid), .vtx_error_detail(vtx_error_detail), .vtx_busy(vtx_busy),
        .halted(halted), .done(done), .error(error), .cycle(clk_cycle),
        .err_code(err_code), .err_cycle(err_cycle), .err_command(err_command), .err_bit(err_bit),
        .err_detail(err_detail),
        .perf_cycles(perf_cycles), .perf_commands(perf_commands), .perf_triangles(perf_triangles),
        .perf_suppressed(perf_suppressed),
        .perf_stall_input_starvation(perf_stall_input_starvation),
        .perf_stall_output_backpressure(perf_stall_output_backpressure),
        .perf_stall_frontier_hazard(perf_stall_frontier_hazard), .perf_stall_implicit_step(perf_stall_implicit_step),
        .perf_stall_vertex_wait(perf_stall_vertex_wait), .perf_stall_other(perf_stall_other),
        .perf_implicit_steps(perf_implicit_steps), .perf_rotations(perf_rotations),
        .perf_compactions(perf_compactions), .perf_ref_ram_reads(perf_ref_ram_reads),
        .perf_ref_ram_waits(perf_ref_ram_waits), .perf_mem_requests(perf_mem_requests),
        .perf_vertices(perf_vertices), .perf_max_frontier(perf_max_frontier),
        .perf_vertex_wait_cycles(perf_vertex_wait_cycles)
    );

    // ---------------------------------------------------------------- the top-level probe scopes
    // (docs/rtl.md section 8: `top.*`, `mem.*`, `out.*` are signals of this module, `scope_name`)
    /* verilator lint_off UNUSEDSIGNAL */
    wire        top_done = done;
    wire        top_error = error;
    wire        mem_req_ready = mem_ready;
    wire [63:0] mem_rsp_data_hi = mem_rsp_data[127:64];
    wire [15:0] mem_outstanding = fetch_outstanding;
    wire        out_ready = tri_ready;
    wire [31:0] out_tri_v0 = ofifo_head[`TRI_V0];
    wire [31:0] out_tri_v1 = ofifo_head[`TRI_V1];
    wire [31:0] out_tri_v2 = ofifo_head[`TRI_V2];
    /* verilator lint_on UNUSEDSIGNAL */

    // ---------------------------------------------------------------- the ports
    assign tri_valid   = out_valid;
    assign tri_v0      = ofifo_head[`TRI_V0];
    assign tri_v1      = ofifo_head[`TRI_V1];
    assign tri_v2      = ofifo_head[`TRI_V2];
    assign tri_op      = ofifo_head[`TRI_OP];
    assign tri_command = ofifo_head[`TRI_COMMAND];

    assign vtx_valid   = vtx_chan_valid;
    assign vtx_index   = vtx_head[`VREC_INDEX];
    assign vtx_x       = vtx_head[`VREC_X];
    assign vtx_y       = vtx_head[`VREC_Y];
    assign vtx_z       = vtx_head[`VREC_Z];
    assign vtx_colour  = vtx_head[`VREC_COLOUR];

    assign suppressed_valid   = asm_suppress;
    assign suppressed_v0      = asm_slot[`TRI_V0];
    assign suppressed_v1      = asm_slot[`TRI_V1];
    assign suppressed_v2      = asm_slot[`TRI_V2];
    assign suppressed_op      = asm_slot[`TRI_OP];
    assign suppressed_command = asm_slot[`TRI_COMMAND];

    assign retired_valid = fc_retired_valid;
    assign retired_index = fc_retired_index;
    assign retired_op    = fc_retired_op;
endmodule
`default_nettype wire
