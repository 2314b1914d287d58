`default_nettype none
`include "cde_defs.vh"
// FC: the frontier controller, execute stage X (rtl_model/src/frontier/ctl.rs and ctl/*.rs; docs/rtl.md
// section 3 "FC"). Phase A (FrontierCtl::comb_into: View, Exec, skip, apply, reads) is the always @*
// block below; the clock edge copies the next registers (FcRegs::copy_from).
//
// Positions (push numbers, u64 in Rust) are 32 bits here with modular arithmetic: every comparison is
// made on an offset from a head pointer (p - h), never on raw positions. The offsets are bounded by the
// frontier length, which never exceeds min(depth, max_frontier) <= 2^24 (+3 within a cycle), far below
// 2^31, so the 32-bit differences equal the Rust u64 ones; the RAM tags (q_pos) are one cycle old, so a
// 32-bit tag compare equals the u64 one. live, nv, tris, comps and cmds are 32 bits: live <= length,
// nv < 2^31, and the others count commands, whose index is 32 bits (CMD_INDEX).
module cde_fc #(
    parameter DEPTH       = 4096,
    parameter HEAD_WINDOW = 16,
    parameter TAIL_BUFFER = 16,
    parameter TAIL_KEEP   = 4,
    parameter MAX_SKIP    = 4
) (
    input  wire                clk,
    input  wire                rst,
    // HDR (FcIn::hdr): the fields the checks read
    input  wire                hdr_ok,
    input  wire [31:0]         hdr_vertex_count,
    input  wire [31:0]         hdr_triangle_count,
    input  wire [31:0]         hdr_command_count,
    input  wire [31:0]         hdr_component_count,
    input  wire [31:0]         hdr_traversed,
    input  wire [63:0]         hdr_limit,
    // CTL
    input  wire                halted,
    // CMDQ entries 0 and 1 (FcIn::cmd, cmd_next)
    input  wire                cmd_valid,
    input  wire [`CMD_W-1:0]   cmd,
    input  wire                cmd_next_valid,
    input  wire [`CMD_W-1:0]   cmd_next,
    // FRAM's read registers (FcIn::ram_q)
    input  wire                ram_q0_valid,
    input  wire [31:0]         ram_q0_pos,
    input  wire [31:0]         ram_q0_data,
    input  wire                ram_q0_bypass,
    input  wire                ram_q1_valid,
    input  wire [31:0]         ram_q1_pos,
    input  wire [31:0]         ram_q1_data,
    input  wire                ram_q1_bypass,
    // ASM
    input  wire                asm_ready,
    // FcOut::ports (positions; data and positions 0 when a port is idle)
    output reg                 ports_rd0_en,
    output reg  [31:0]         ports_rd0_pos,
    output reg                 ports_wr0_en,
    output reg  [31:0]         ports_wr0_pos,
    output reg  [31:0]         ports_wr0_data,
    output reg                 ports_rd1_en,
    output reg  [31:0]         ports_rd1_pos,
    output reg                 ports_wr1_en,
    output reg  [31:0]         ports_wr1_pos,
    output reg  [31:0]         ports_wr1_data,
    output reg                 pop_cmd,
    output reg                 retired_valid,
    output reg  [31:0]         retired_index,
    output reg  [3:0]          retired_op,
    // FcOut::tri (`tri` is a Verilog keyword: the payload is tri_face)
    output reg                 tri_valid,
    output reg  [`TRI_W-1:0]   tri_face,
    output reg  [2:0]          stall,
    output reg                 error_valid,
    output reg  [3:0]          error_code,
    output reg  [31:0]         error_command,
    output reg  [39:0]         error_bit,
    output reg  [63:0]         error_detail,
    output reg  [4:0]          rotations,
    output reg  [4:0]          compactions,
    output reg                 ref_ram,
    output reg                 ref_wait,
    output reg  [31:0]         len_after_cmd,
    // registers CTL reads (FcRegs::cmds, ended)
    output reg  [31:0]         cmds,
    output reg                 ended,
    // frontier.* probes (probe.rs visit_frontier)
    output wire [23:0]         frontier_head,
    output wire [23:0]         frontier_tail,
    output wire [24:0]         frontier_len,
    output wire [24:0]         frontier_live,
    output wire [31:0]         frontier_next_vertex,
    output wire [30:0]         frontier_f0,
    output wire                frontier_f0_dead,
    output wire                frontier_f0_valid,
    output wire [30:0]         frontier_f1,
    output wire                frontier_f1_dead,
    output wire                frontier_f1_valid,
    output wire [30:0]         frontier_f2,
    output wire                frontier_f2_dead,
    output wire                frontier_f2_valid,
    output wire [30:0]         frontier_ft,
    output wire                frontier_ft_dead,
    output wire [5:0]          frontier_win_count,
    output wire [5:0]          frontier_tb_count,
    output wire [23:0]         frontier_refill_ptr,
    output wire [23:0]         frontier_wb_ptr
);
    localparam [31:0] DEAD = 32'h8000_0000;
    localparam [31:0] ID   = 32'h7fff_ffff;
    localparam [31:0] PMASK32 = DEPTH - 1;
    localparam [31:0] WCAP32  = HEAD_WINDOW;
    localparam [31:0] TBUF32  = TAIL_BUFFER;
    localparam [31:0] TKEEP32 = TAIL_KEEP;
    localparam [23:0] PMASK = PMASK32[23:0];      // position mod depth, for the probes
    localparam [4:0]  WCAP  = WCAP32[4:0];        // 4..16
    localparam [4:0]  TBUF  = TBUF32[4:0];        // 6..16
    localparam [4:0]  TKEEP = TKEEP32[4:0];       // 1..13

    // ---------------- FcRegs ----------------
    reg [31:0]  h, t, rf, wp;
    reg [511:0] win;            // win[16] x 32, entry i at [32i +: 32]
    reg [3:0]   wh;
    reg [4:0]   wv;
    reg [511:0] tb;             // tb[16] x 32
    reg [3:0]   th;
    reg [4:0]   tl;
    reg [31:0]  live, nv, tris, comps;

    // ---------------- the View (view.rs) ----------------
    wire [31:0] len  = t - h;   // n
    wire [31:0] o_rf = rf - h;
    wire [31:0] o_wp = wp - h;
    // View::view_end, as an offset from h
    wire [31:0] o_end = (rf == wp) ? len : o_rf;

    // Entry i of a 16-entry x 32-bit register file packed in 512 bits. A case on the index is a 16:1
    // multiplexer per bit; the equivalent variable part-select (`v[{i, 5'd0} +: 32]`) makes Yosys build a
    // 512-bit shifter by a 9-bit amount, and a part-select write a shifted mask and data of 512 bits each
    // (most of FC's gates before these helpers).
    function [31:0] get16;
        input [511:0] v;
        input [3:0]   i;
        begin
            case (i)
                4'd0:  get16 = v[ 31:  0];  4'd1:  get16 = v[ 63: 32];
                4'd2:  get16 = v[ 95: 64];  4'd3:  get16 = v[127: 96];
                4'd4:  get16 = v[159:128];  4'd5:  get16 = v[191:160];
                4'd6:  get16 = v[223:192];  4'd7:  get16 = v[255:224];
                4'd8:  get16 = v[287:256];  4'd9:  get16 = v[319:288];
                4'd10: get16 = v[351:320];  4'd11: get16 = v[383:352];
                4'd12: get16 = v[415:384];  4'd13: get16 = v[447:416];
                4'd14: get16 = v[479:448];  default: get16 = v[511:480];
            endcase
        end
    endfunction
    // v rotated down by r entries: entry j of the result is entry (j + r) mod 16 of v (a 4-stage rotator)
    function [511:0] rot16;
        input [511:0] v;
        input [3:0]   r;
        reg   [511:0] x;
        begin
            x = v;
            if (r[0]) x = {x[ 31:0], x[511: 32]};
            if (r[1]) x = {x[ 63:0], x[511: 64]};
            if (r[2]) x = {x[127:0], x[511:128]};
            if (r[3]) x = {x[255:0], x[511:256]};
            rot16 = x;
        end
    endfunction
    // v with entry i replaced by x if en: one comparator per entry, constant slices (the enable is
    // folded into each entry's select, not wrapped around the call as a 512-bit multiplexer)
    function [511:0] put16;
        input [511:0] v;
        input [3:0]   i;
        input [31:0]  x;
        input         en;
        integer j;
        begin
            put16 = v;
            for (j = 0; j < 16; j = j + 1)
                if (en && i == j[3:0]) put16[32*j +: 32] = x;
        end
    endfunction

    // View::at(h + i): {visible, entry}. Pure function of its arguments (so that always @* sees them).
    function [32:0] vat;
        input [31:0]  i;
        input [31:0]  hh;
        input [31:0]  n;
        input [31:0]  owp;
        input [4:0]   v;
        input [3:0]   whh;
        input [3:0]   thh;
        input [511:0] w;
        input [511:0] b;
        input         q0v;
        input [31:0]  q0p;
        input [31:0]  q0d;
        input         q1v;
        input [31:0]  q1p;
        input [31:0]  q1d;
        reg   [31:0]  p;
        reg   [3:0]   j;
        begin
            p = hh + i;
            j = i[3:0] - owp[3:0];      // (i - owp) mod 16: the tail buffer ring offset
            if (i < {27'd0, v})
                vat = {1'b1, get16(w, whh + i[3:0])};
            else if (i >= n)
                vat = 33'd0;
            else if (i >= owp)
                vat = {1'b1, get16(b, thh + j)};
            else if (!p[0] && q0v && q0p == p)
                vat = {1'b1, q0d};
            else if (p[0] && q1v && q1p == p)
                vat = {1'b1, q1d};
            else
                vat = 33'd0;
        end
    endfunction
`define CDE_FC_VAT(i) vat((i), h, len, o_wp, wv, wh, th, win, tb, ram_q0_valid, ram_q0_pos, ram_q0_data, ram_q1_valid, ram_q1_pos, ram_q1_data)

    // ref_k (exec.rs): {ok, k} for a REF's signed distance d on a frontier of n entries.
    function [32:0] refk;
        input [63:0] d;
        input [31:0] n;
        reg signed [63:0] sd, sn, half, k;
        reg ok;
        begin
            sd = d;
            sn = {32'd0, n};
            half = {33'd0, n[31:1]};
            ok = 1'b1;
            if (sd > 64'sd0) begin
                k = sd;
                if (sd > half) ok = 1'b0;
            end else begin
                k = sn + sd;
                if (k <= half) ok = 1'b0;
            end
            if (k < 64'sd2 || k > sn - 64'sd1) ok = 1'b0;
            refk = {ok, k[31:0]};
        end
    endfunction

    // exec.rs introduced(): an id an OLD (corner) may name
    function introduced;
        input [31:0] id;
        input [31:0] nvv;
        input [31:0] trav;
        input [31:0] vcount;
        begin
            introduced = (id < nvv) || (id >= trav && id < vcount);
        end
    endfunction

    // Exec::tri: the packed face (a, b, w) of the command (op, index, status bit)
    function [`TRI_W-1:0] face;
        input [31:0] a;
        input [31:0] b;
        input [31:0] w;
        input [3:0]  op;
        input [31:0] index;
        input        status;
        begin
            face = {`TRI_W{1'b0}};
            face[`TRI_V0]      = a & ID;
            face[`TRI_V1]      = b & ID;
            face[`TRI_V2]      = w & ID;
            face[`TRI_OP]      = op;
            face[`TRI_COMMAND] = index;
            face[`TRI_DELETED] = status;
        end
    endfunction

    // The view at the constant offsets 0 .. MAX_SKIP + 2: F[0..2] for the command, and every entry the
    // implicit steps can reach (a command pops at most 3, then each step one), so that the step loop
    // selects among precomputed entries instead of looking the view up at a moving offset.
    localparam NVIEW = MAX_SKIP + 3;
    wire [33*NVIEW-1:0] vconst;
    genvar g;
    generate
        for (g = 0; g < NVIEW; g = g + 1) begin : view_at
            assign vconst[33*g +: 33] = `CDE_FC_VAT(g);
        end
    endgenerate
    wire [32:0] e0 = vconst[32:0];
    wire [32:0] e1 = vconst[65:33];
    wire [32:0] e2 = vconst[98:66];
    // View::tail (always in registers when the frontier is not empty)
    wire [3:0]  tail_ti = th + tl[3:0] - 4'd1;
    wire [3:0]  tail_wi = wh + wv[3:0] - 4'd1;
    wire [31:0] tail_e  = (tl != 5'd0) ? get16(tb, tail_ti) : get16(win, tail_wi);

    // The command X attempts (queue entry 0)
    wire [3:0]  c_op    = cmd[`CMD_OP];
    wire [7:0]  c_flags = cmd[`CMD_FLAGS];
    wire [3:0]  c_fault = cmd[`CMD_FAULT];
    wire [31:0] c_index = cmd[`CMD_INDEX];
    wire [39:0] c_bit   = cmd[`CMD_BIT];
    wire [63:0] c_d     = cmd[`CMD_D];
    wire [95:0] c_ids   = {cmd[`CMD_ID2], cmd[`CMD_ID1], cmd[`CMD_ID0]};
    wire        c_kr    = c_flags[`FLAG_KILL_RIGHT];
    wire        c_kl    = c_flags[`FLAG_KILL_LEFT];
    // REF target F[k], F[k-1] (exec.rs reference)
    wire [32:0] rk      = refk(c_d, len);
    wire [31:0] k       = rk[31:0];
    wire [32:0] ek      = `CDE_FC_VAT(k);
    wire [32:0] ekm1    = `CDE_FC_VAT(k - 32'd1);
    // check_grow: n + 1 <= limit
    wire        grow_ok = ({32'd0, len} + 64'd1) <= hdr_limit;
    wire [31:0] lim32   = (hdr_limit > 64'h0000_0000_ffff_ffff) ? 32'hffff_ffff : hdr_limit[31:0];
    wire [4:0]  tb_free = TBUF - tl;

    // The command behind (REF read-ahead: reads())
    wire [3:0]  cn_op   = cmd_next[`CMD_OP];
    wire        cn_kl   = cmd_next[4 + `FLAG_KILL_LEFT];
    wire [63:0] cn_d    = cmd_next[`CMD_D];

    // ---------------- phase A ----------------
    // next registers
    reg [31:0]  n_h, n_t, n_rf, n_wp;
    reg [511:0] n_win, n_tb;
    reg [3:0]   n_wh, n_th;
    reg [4:0]   n_wv, n_tl;
    reg [31:0]  n_live, n_nv, n_tris, n_comps, n_cmds;
    reg         n_ended;
    // Effect
    reg         ex_clear;
    reg [31:0]  ex_pops;
    reg         m0_v, m1_v;         // flag writes (mods), positions as offsets from h
    reg [31:0]  m0_off, m0_e, m1_off, m1_e;
    reg [95:0]  ex_push;
    reg [2:0]   ex_np;
    reg [4:0]   ex_rot, ex_comp;
    // ExecOut
    reg [31:0]  x_live, x_nv;
    reg         x_tri_v, x_start, x_ended, x_tail_dead, x_ref_ram;
    reg [31:0]  x_ta, x_tb, x_tc;   // Exec::tri's corners (one face() at the retire)
    // Halt: hk 0 ok, 1 stall (hs), 2 fault (fcode, fdet)
    reg [1:0]   hk;
    reg [2:0]   hs;
    reg [3:0]   fcode;
    reg [63:0]  fdet;
    // scratch
    reg         book, retired, do_skip, sk_td, stop, hd_valid, hd_dead, sf;
    reg [31:0]  sk_live, snv, sid, off, pos, nlen, nmin3, p, ork, owp, a_e, b_e, w_e;
    reg [95:0]  sv;
    reg [32:0]  ee, nrk;
    reg [31:0]  qd0, qd1;
    reg [4:0]   dw, dp;
    reg [3:0]   dt, rbase, rr;
    reg [4:0]   rc;
    reg [511:0] rot;
    reg         nc_valid;
    reg [3:0]   nc_op;
    reg         nc_kl;
    reg [63:0]  nc_d;
    integer     s, c;

    // Exec::room(face)
    task room;
        input       is_face;
        input [4:0] free;       // tb_free
        input       ardy;       // asm_ready
        begin
            if (free < 5'd3) begin
                hk = 2'd1; hs = `STALL_FRONTIER_HAZARD;
            end else if (is_face && !ardy) begin
                hk = 2'd1; hs = `STALL_OUTPUT_BACKPRESSURE;
            end
        end
    endtask
    task fault;
        input [3:0]  code;
        input [63:0] det;
        begin
            hk = 2'd2; fcode = code; fdet = det;
        end
    endtask
    task push;
        input [31:0] e;
        begin
            case (ex_np[1:0])
                2'd0:    ex_push[31:0]  = e;
                2'd1:    ex_push[63:32] = e;
                default: ex_push[95:64] = e;  // at most three pushes a cycle
            endcase
            ex_np = ex_np + 3'd1;
        end
    endtask
    task hazard;
        begin
            hk = 2'd1; hs = `STALL_FRONTIER_HAZARD;
        end
    endtask

    always @* begin
        // FcOut::IDLE, FcPlan::hold
        ports_rd0_en = 1'b0; ports_rd0_pos = 32'd0;
        ports_rd1_en = 1'b0; ports_rd1_pos = 32'd0;
        ports_wr0_en = 1'b0; ports_wr0_pos = 32'd0; ports_wr0_data = 32'd0;
        ports_wr1_en = 1'b0; ports_wr1_pos = 32'd0; ports_wr1_data = 32'd0;
        pop_cmd = 1'b0;
        retired_valid = 1'b0; retired_index = 32'd0; retired_op = 4'd0;
        tri_valid = 1'b0; tri_face = {`TRI_W{1'b0}};
        stall = `STALL_OTHER;
        error_valid = 1'b0; error_code = 4'd0; error_command = 32'd0; error_bit = 40'd0; error_detail = 64'd0;
        rotations = 5'd0; compactions = 5'd0;
        ref_ram = 1'b0; ref_wait = 1'b0; len_after_cmd = 32'd0;
        n_h = h; n_t = t; n_rf = rf; n_wp = wp;
        n_win = win; n_wh = wh; n_wv = wv; n_tb = tb; n_th = th; n_tl = tl;
        n_live = live; n_nv = nv; n_tris = tris; n_comps = comps; n_cmds = cmds; n_ended = ended;
        ex_clear = 1'b0; ex_pops = 32'd0;
        m0_v = 1'b0; m0_off = 32'd0; m0_e = 32'd0; m1_v = 1'b0; m1_off = 32'd0; m1_e = 32'd0;
        ex_push = 96'd0; ex_np = 3'd0; ex_rot = 5'd0; ex_comp = 5'd0;
        x_live = live; x_nv = nv; x_tri_v = 1'b0;
        x_start = 1'b0; x_ended = 1'b0; x_tail_dead = 1'b0; x_ref_ram = 1'b0;
        hk = 2'd0; hs = 3'd0; fcode = 4'd0; fdet = 64'd0;
        book = 1'b0; retired = 1'b0; do_skip = 1'b0; sk_td = 1'b0; sk_live = 32'd0; stop = 1'b0;
        hd_valid = 1'b0; hd_dead = 1'b0; sf = 1'b0; snv = 32'd0; sid = 32'd0; sv = 96'd0;
        off = 32'd0; pos = 32'd0; dt = 4'd0; rbase = 4'd0; rr = 4'd0; rc = 5'd0; rot = 512'd0; dp = 5'd0; nlen = 32'd0; nmin3 = 32'd0; p = 32'd0; ork = 32'd0; owp = 32'd0;
        a_e = e0[31:0]; b_e = e1[31:0]; w_e = 32'd0;
        x_ta = a_e; x_tb = b_e; x_tc = 32'd0;
        ee = 33'd0; nrk = 33'd0; qd0 = ram_q0_data; qd1 = ram_q1_data; dw = 5'd0;
        nc_valid = 1'b0; nc_op = 4'd0; nc_kl = 1'b0; nc_d = 64'd0;
        s = 0; c = 0;

        if (hdr_ok && !halted && !ended) begin
            book = 1'b1;
            // head_dead
            if (live != 32'd0) begin
                hd_valid = e0[32]; hd_dead = e0[31];
            end else begin
                hd_valid = 1'b1; hd_dead = 1'b0;
            end
            if (!hd_valid) begin
                stall = `STALL_FRONTIER_HAZARD;
            end else if (hd_dead) begin
                if (tb_free >= 5'd1) begin
                    do_skip = 1'b1; sk_td = tail_e[31]; sk_live = live;
                    stall = `STALL_IMPLICIT_STEP;
                end else begin
                    stall = `STALL_FRONTIER_HAZARD;
                end
            end else if (!cmd_valid) begin
                stall = `STALL_INPUT_STARVATION;
            end else begin
                // ---- Exec::run ----
                if (c_op == `OP_FAULT) begin
                    fault(c_fault, c_d);
                end else if (c_op == `OP_END) begin
                    // Exec::end
                    if (live != 32'd0)                                   fault(`ERR_SEQUENCE, {60'd0, `OP_END});
                    else if (nv != hdr_traversed)                        fault(`ERR_COUNT_MISMATCH, 64'd1);
                    else if (tris != hdr_triangle_count)                 fault(`ERR_COUNT_MISMATCH, 64'd2);
                    else if ({1'b0, cmds} + 33'd1 != {1'b0, hdr_command_count}) fault(`ERR_COUNT_MISMATCH, 64'd3);
                    else if (comps != hdr_component_count)               fault(`ERR_COUNT_MISMATCH, 64'd4);
                    else if (c_d != 64'd0)                               fault(`ERR_TRAILING_BITS, c_d);
                    else x_ended = 1'b1;
                end else if (c_op == `OP_START) begin
                    // Exec::start
                    if (live != 32'd0) begin
                        fault(`ERR_SEQUENCE, {60'd0, `OP_START});
                    end else begin
                        snv = nv;
                        for (s = 0; s < 3; s = s + 1) begin
                            if (!sf) begin
                                if (c_flags[`FLAG_CORNER_OLD0 + s]) begin
                                    sid = c_ids[32*s +: 32];
                                    if (!introduced(sid, snv, hdr_traversed, hdr_vertex_count)) begin
                                        sf = 1'b1; fault(`ERR_VERTEX_RANGE, {32'd0, sid});
                                    end else begin
                                        sv[32*s +: 32] = sid;
                                    end
                                end else begin
                                    if (snv >= hdr_traversed) begin
                                        sf = 1'b1; fault(`ERR_VERTEX_RANGE, {32'd0, snv});
                                    end else begin
                                        sv[32*s +: 32] = snv;
                                        snv = snv + 32'd1;
                                    end
                                end
                            end
                        end
                        if (!sf) begin
                            if (sv[31:0] == sv[63:32] || sv[31:0] == sv[95:64])
                                fault(`ERR_DEGENERATE_SEED, {32'd0, sv[31:0]});
                            else if (sv[63:32] == sv[95:64])
                                fault(`ERR_DEGENERATE_SEED, {32'd0, sv[63:32]});
                            else if (hdr_limit < 64'd3)
                                fault(`ERR_FRONTIER_OVERFLOW, {32'd3, lim32});
                            else if (!asm_ready) begin
                                hk = 2'd1; hs = `STALL_OUTPUT_BACKPRESSURE;
                            end else begin
                                ex_clear = 1'b1;
                                push(sv[31:0]);
                                push(sv[95:64]);
                                push(sv[63:32]);
                                x_nv = snv; x_live = 32'd3; x_start = 1'b1;
                                x_tri_v = 1'b1; x_ta = sv[31:0]; x_tb = sv[63:32]; x_tc = sv[95:64];
                            end
                        end
                    end
                end else if (live == 32'd0) begin
                    fault(`ERR_SEQUENCE, {60'd0, c_op});
                end else begin
                    case (c_op)
                        `OP_NEW, `OP_OLD: begin
                            // Exec::new_vertex / old_vertex, then grow_face
                            w_e = (c_op == `OP_NEW) ? nv : c_ids[31:0];
                            if (c_op == `OP_NEW && nv >= hdr_traversed)
                                fault(`ERR_VERTEX_RANGE, {32'd0, nv});
                            else if (c_op == `OP_OLD && !introduced(w_e, nv, hdr_traversed, hdr_vertex_count))
                                fault(`ERR_VERTEX_RANGE, {32'd0, w_e});
                            else if (!grow_ok)
                                fault(`ERR_FRONTIER_OVERFLOW, {len + 32'd1, lim32});
                            else if (!e0[32] || !e1[32])
                                hazard;
                            else begin
                                room(1'b1, tb_free, asm_ready);
                                if (hk == 2'd0) begin
                                    ex_pops = 32'd1;
                                    push(a_e & ID);
                                    push(w_e);
                                    x_live = live + 32'd1;
                                    x_nv = (c_op == `OP_NEW) ? nv + 32'd1 : nv;
                                    x_tri_v = 1'b1; x_tc = w_e;
                                end
                            end
                        end
                        `OP_CLOSE_RIGHT: begin
                            if (len < 32'd3)
                                fault(`ERR_FRONTIER_UNDERFLOW, {32'd0, len});
                            else if (!e0[32] || !e1[32] || !e2[32])
                                hazard;
                            else begin
                                room(1'b1, tb_free, asm_ready);
                                if (hk == 2'd0) begin
                                    ex_pops = 32'd2;
                                    push(a_e & ID);
                                    x_live = live - {31'd0, ~b_e[31]};
                                    x_tri_v = 1'b1; x_tc = e2[31:0];
                                end
                            end
                        end
                        `OP_CLOSE_LEFT: begin
                            if (len < 32'd3)
                                fault(`ERR_FRONTIER_UNDERFLOW, {32'd0, len});
                            else if (!e0[32] || !e1[32])
                                hazard;
                            else begin
                                room(1'b1, tb_free, asm_ready);
                                if (hk == 2'd0) begin
                                    ex_pops = 32'd1;
                                    if (tail_e[31]) begin
                                        m0_v = 1'b1; m0_off = len - 32'd1; m0_e = tail_e & ID;
                                    end
                                    x_live = live - 32'd1 + {31'd0, tail_e[31]};
                                    x_tri_v = 1'b1; x_tc = tail_e;
                                end
                            end
                        end
                        `OP_CLOSE_BOTH: begin
                            if (len != 32'd3)
                                fault(`ERR_FRONTIER_UNDERFLOW, {32'd0, len});
                            else if (!e0[32] || !e1[32] || !e2[32])
                                hazard;
                            else begin
                                room(1'b1, tb_free, asm_ready);
                                if (hk == 2'd0) begin
                                    ex_pops = 32'd3;
                                    x_live = live - 32'd1 - {31'd0, ~b_e[31]} - {31'd0, ~e2[31]};
                                    x_tri_v = 1'b1; x_tc = e2[31:0];
                                end
                            end
                        end
                        `OP_REF: begin
                            // Exec::reference
                            if (!rk[32])
                                fault(`ERR_REF_OUT_OF_RANGE, c_d);
                            else if (!grow_ok)
                                fault(`ERR_FRONTIER_OVERFLOW, {len + 32'd1, lim32});
                            else if (!e0[32] || !e1[32])
                                hazard;
                            else if (!ek[32] || (c_kl && !ekm1[32])) begin
                                ref_wait = 1'b1;
                                hazard;
                            end else begin
                                x_ref_ram = (k >= o_rf && k < o_wp) ||
                                            (c_kl && (k - 32'd1) >= o_rf && (k - 32'd1) < o_wp);
                                room(1'b1, tb_free, asm_ready);
                                if (hk == 2'd0) begin
                                    x_live = live;
                                    if (c_kr) begin
                                        if (!ek[31]) x_live = x_live - 32'd1;
                                        m0_v = 1'b1; m0_off = k; m0_e = ek[31:0] | DEAD;
                                    end
                                    if (c_kl) begin
                                        if (!ekm1[31]) x_live = x_live - 32'd1;
                                        m1_v = 1'b1; m1_off = k - 32'd1; m1_e = ekm1[31:0] | DEAD;
                                    end
                                    ex_pops = 32'd1;
                                    x_live = x_live - 32'd1;
                                    push((a_e & ID) | (c_kr ? DEAD : 32'd0));
                                    push((ek[31:0] & ID) | (c_kl ? DEAD : 32'd0));
                                    x_live = x_live + {31'd0, ~c_kr} + {31'd0, ~c_kl};
                                    x_tri_v = 1'b1; x_tc = ek[31:0];
                                    x_tail_dead = c_kl;
                                end
                            end
                        end
                        default: begin
                            // OP_NULL (opcodes 9..14 never leave the decoder; they take this path too)
                            if (!e0[32])
                                hazard;
                            else begin
                                room(1'b0, tb_free, asm_ready);
                                if (hk == 2'd0) begin
                                    ex_pops = 32'd1;
                                    push((a_e & ID) | DEAD);
                                    x_live = live - 32'd1;
                                    x_tail_dead = 1'b1;
                                end
                            end
                        end
                    endcase
                end
                // ---- the result (ctl.rs comb_into) ----
                if (hk == 2'd2) begin
                    error_valid = 1'b1; error_code = fcode; error_command = c_index; error_bit = c_bit;
                    error_detail = fdet;
                    stall = `STALL_OTHER;
                    book = 1'b0;            // the early return: no bookkeeping, no RAM operations
                end else if (hk == 2'd1) begin
                    stall = hs;
                end else begin
                    retired = 1'b1;
                    stall = `STALL_NONE;
                    pop_cmd = 1'b1;
                    retired_valid = 1'b1; retired_index = c_index; retired_op = c_op;
                    tri_valid = x_tri_v;
                    if (x_tri_v) tri_face = face(x_ta, x_tb, x_tc, c_op, c_index, c_flags[`FLAG_STATUS]);
                    ref_ram = x_ref_ram;
                    n_cmds = cmds + 32'd1;
                    n_nv = x_nv;
                    n_live = x_live;
                    if (x_tri_v) n_tris = tris + 32'd1;
                    if (x_start) n_comps = comps + 32'd1;
                    n_ended = x_ended;
                    len_after_cmd = ex_clear ? {29'd0, ex_np} : len + {29'd0, ex_np} - ex_pops;
                    if (!x_start && !x_ended) begin
                        do_skip = 1'b1;
                        sk_td = (ex_np != 3'd0) ? x_tail_dead : (tail_e[31] && c_op != `OP_CLOSE_LEFT);
                        sk_live = x_live;
                    end
                end
            end
            // ---- skip (exec.rs): implicit steps over visible dead heads ----
            if (do_skip && sk_live != 32'd0) begin
                for (s = 0; s < MAX_SKIP; s = s + 1) begin
                    if (!stop) begin
                        off = ex_pops;
                        if (off >= o_end) begin
                            stop = 1'b1;
                        end else begin
                            // Effect::entry: this cycle's flag writes first
                            if (m0_v && m0_off == off)      ee = {1'b1, m0_e};
                            else if (m1_v && m1_off == off) ee = {1'b1, m1_e};
                            else begin
                                // off = the exec's pops (0..3) + s: one of four precomputed entries
                                ee = vconst[33*s +: 33];
                                for (c = 1; c < 4; c = c + 1)
                                    if (off == s + c) ee = vconst[33*(s + c) +: 33];
                            end
                            if (!ee[32] || !ee[31]) begin
                                stop = 1'b1;
                            end else begin
                                if (sk_td) begin
                                    ex_comp = ex_comp + 5'd1;
                                end else begin
                                    push(ee[31:0]);
                                    ex_rot = ex_rot + 5'd1;
                                    sk_td = 1'b1;
                                end
                                ex_pops = ex_pops + 32'd1;
                            end
                        end
                    end
                end
            end
            rotations = ex_rot;
            compactions = ex_comp;
        end

        if (book) begin
            // ---- apply (bookkeeping.rs) ----
            if (ex_clear) begin
                n_h = t; n_rf = t; n_wp = t; n_wv = 5'd0; n_tl = 5'd0;
            end else begin
                // 1. flag writes: window, landing read, tail buffer, or the RAM
                pos = h + m0_off; dt = m0_off[3:0] - o_wp[3:0];
                n_win = put16(n_win, wh + m0_off[3:0], m0_e, m0_v && m0_off < {27'd0, wv});
                n_tb  = put16(n_tb, th + dt, m0_e,
                              m0_v && !(m0_off < {27'd0, wv}) && !(m0_off < o_rf) && m0_off >= o_wp);
                if (m0_v && !(m0_off < {27'd0, wv})) begin
                    if (m0_off < o_rf)         begin if (pos[0]) qd1 = m0_e; else qd0 = m0_e; end
                    else if (m0_off >= o_wp)   ;   // the tail buffer, above
                    else if (pos[0])           begin ports_wr1_en = 1'b1; ports_wr1_pos = pos; ports_wr1_data = m0_e; end
                    else                       begin ports_wr0_en = 1'b1; ports_wr0_pos = pos; ports_wr0_data = m0_e; end
                end
                pos = h + m1_off; dt = m1_off[3:0] - o_wp[3:0];
                n_win = put16(n_win, wh + m1_off[3:0], m1_e, m1_v && m1_off < {27'd0, wv});
                n_tb  = put16(n_tb, th + dt, m1_e,
                              m1_v && !(m1_off < {27'd0, wv}) && !(m1_off < o_rf) && m1_off >= o_wp);
                if (m1_v && !(m1_off < {27'd0, wv})) begin
                    if (m1_off < o_rf)         begin if (pos[0]) qd1 = m1_e; else qd0 = m1_e; end
                    else if (m1_off >= o_wp)   ;   // the tail buffer, above
                    else if (pos[0])           begin ports_wr1_en = 1'b1; ports_wr1_pos = pos; ports_wr1_data = m1_e; end
                    else                       begin ports_wr0_en = 1'b1; ports_wr0_pos = pos; ports_wr0_data = m1_e; end
                end
                // 2. pops
                dw = (ex_pops < {27'd0, wv}) ? ex_pops[4:0] : wv;
                n_wh = wh + dw[3:0];
                n_wv = wv - dw;
                // 3. landing reads [h+wv, rf) enter the window (at most 2: rf == h + wv after every
                //    apply, and reads() advances rf by at most 2)
                for (s = 0; s < 2; s = s + 1) begin
                    off = {27'd0, wv} + s;
                    pos = h + off;
                    n_win = put16(n_win, n_wh + n_wv[3:0], pos[0] ? qd1 : qd0, off < o_rf && off >= ex_pops);
                    if (off < o_rf && off >= ex_pops) n_wv = n_wv + 5'd1;
                end
                n_h = h + ex_pops;
                if (ex_pops > o_wp) begin
                    // pops reached into the tail buffer
                    dp = ex_pops[4:0] - o_wp[4:0];   // <= tl <= 16: exact in 5 bits
                    n_th = th + dp[3:0];
                    n_tl = tl - dp;
                    n_wp = n_h;
                end
                n_rf = (ex_pops > o_rf) ? n_h : rf;
                if (n_rf == n_wp) begin
                    // nothing in the RAM: the window takes entries straight from the tail buffer
                    // (the model's one-entry-at-a-time loop in closed form: rc = min(room, entries)
                    // entries move, window slot base + r taking tail-buffer entry th + r for r < rc,
                    // i.e. slot j takes entry j + (th - base) of the tail buffer rotated once)
                    rc = (n_tl < WCAP - n_wv) ? n_tl : WCAP - n_wv;
                    rbase = n_wh + n_wv[3:0];
                    rot = rot16(n_tb, n_th - rbase);
                    for (s = 0; s < 16; s = s + 1) begin
                        rr = s[3:0] - rbase;
                        if ({1'b0, rr} < rc) n_win[32*s +: 32] = rot[32*s +: 32];
                    end
                    n_wv = n_wv + rc;
                    n_th = n_th + rc[3:0];
                    n_tl = n_tl - rc;
                    n_wp = n_wp + {27'd0, rc};
                    n_rf = n_wp;
                end
            end
            // 4. pushes
            for (s = 0; s < 3; s = s + 1) begin
                n_tb = put16(n_tb, n_th + n_tl[3:0], ex_push[32*s +: 32], s < ex_np);
                if (s < ex_np) n_tl = n_tl + 5'd1;
            end
            n_t = t + {29'd0, ex_np};
            // 5. write-back beyond tail_keep, two a cycle, after the REF flag writes
            if (!(n_rf == n_wp && n_wv < WCAP)) begin
                stop = 1'b0;
                for (s = 0; s < 2; s = s + 1) begin
                    if (!stop) begin
                        if (n_tl > TKEEP && (n_wp[0] ? !ports_wr1_en : !ports_wr0_en)) begin
                            if (n_wp[0]) begin
`ifdef CDE_BUG_14
                                // BUG 14: copy-paste, the odd entry goes to bank 0's write port too
                                ports_wr0_en = 1'b1; ports_wr0_pos = n_wp; ports_wr0_data = get16(n_tb, n_th);
`else
                                ports_wr1_en = 1'b1; ports_wr1_pos = n_wp; ports_wr1_data = get16(n_tb, n_th);
`endif
                            end else begin
                                ports_wr0_en = 1'b1; ports_wr0_pos = n_wp; ports_wr0_data = get16(n_tb, n_th);
                            end
                            n_th = n_th + 4'd1;
                            n_tl = n_tl - 5'd1;
                            n_wp = n_wp + 32'd1;
                        end else begin
                            stop = 1'b1;
                        end
                    end
                end
            end
            // ---- reads (bookkeeping.rs): 6. REF read-ahead from the next state, then refills ----
`ifdef CDE_BUG_9
            // BUG 9: the read-ahead looks at the queue head even when it retires this cycle
            nc_valid = cmd_valid;
            nc_op    = c_op;
            nc_kl    = c_kl;
            nc_d     = c_d;
`else
            nc_valid = retired ? cmd_next_valid : cmd_valid;
            nc_op    = retired ? cn_op : c_op;
            nc_kl    = retired ? cn_kl : c_kl;
            nc_d     = retired ? cn_d : c_d;
`endif
            ork = n_rf - n_h;
            owp = n_wp - n_h;
            if (nc_valid && nc_op == `OP_REF) begin
                nlen = n_t - n_h;
                nmin3 = (nlen < 32'd3) ? nlen : 32'd3;
                if ({27'd0, n_wv} >= nmin3) begin
                    nrk = refk(nc_d, nlen);
                    if (nrk[32]) begin
                        p = n_h + nrk[31:0];
                        if (nrk[31:0] >= ork && nrk[31:0] < owp) begin
                            if (p[0]) begin ports_rd1_en = 1'b1; ports_rd1_pos = p; end
                            else      begin ports_rd0_en = 1'b1; ports_rd0_pos = p; end
                        end
                        if (nc_kl && nrk[31:0] > ork && (nrk[31:0] - 32'd1) < owp) begin
                            if (p[0]) begin ports_rd0_en = 1'b1; ports_rd0_pos = p - 32'd1; end
                            else      begin ports_rd1_en = 1'b1; ports_rd1_pos = p - 32'd1; end
                        end
                    end
                end
            end
            // window refills, in order, one per free bank, window + reads in flight within head_window
            pos = n_rf;
            stop = 1'b0;
            for (s = 0; s < 2; s = s + 1) begin
                off = pos - n_h;
                if (!stop && off < owp && off < {27'd0, WCAP}) begin
                    if (pos[0]) begin
                        if (!ports_rd1_en) begin ports_rd1_en = 1'b1; ports_rd1_pos = pos; end
                        else if (ports_rd1_pos != pos) stop = 1'b1;
                    end else begin
                        if (!ports_rd0_en) begin ports_rd0_en = 1'b1; ports_rd0_pos = pos; end
                        else if (ports_rd0_pos != pos) stop = 1'b1;
                    end
                    if (!stop) pos = pos + 32'd1;
                end else begin
                    stop = 1'b1;
                end
            end
            n_rf = pos;
        end
    end
`undef CDE_FC_VAT

    // ---------------- the clock edge (FrontierCtl::commit) ----------------
    always @(posedge clk) begin
        if (rst) begin
            h <= 32'd0; t <= 32'd0; rf <= 32'd0; wp <= 32'd0;
            win <= 512'd0; wh <= 4'd0; wv <= 5'd0;
            tb <= 512'd0; th <= 4'd0; tl <= 5'd0;
            live <= 32'd0; nv <= 32'd0; tris <= 32'd0; comps <= 32'd0; cmds <= 32'd0; ended <= 1'b0;
        end else begin
            h <= n_h; t <= n_t; rf <= n_rf; wp <= n_wp;
            win <= n_win; wh <= n_wh; wv <= n_wv;
            tb <= n_tb; th <= n_th; tl <= n_tl;
            live <= n_live; nv <= n_nv; tris <= n_tris; comps <= n_comps; cmds <= n_cmds; ended <= n_ended;
        end
    end

    // ---------------- probes ----------------
    // fc.* (probe.rs visit_frontier)
    wire        retire         = retired_valid;
    wire [3:0]  retire_opcode  = retired_op;
    wire [2:0]  stall_cause    = stall;
    wire [4:0]  steps          = rotations + compactions;
    wire        rotate         = rotations != 5'd0;
    wire [4:0]  compact        = compactions;
    // frontier.*
    assign frontier_head        = h[23:0] & PMASK;
    assign frontier_tail        = t[23:0] & PMASK;
    assign frontier_len         = len[24:0];
    assign frontier_live        = live[24:0];
    assign frontier_next_vertex = nv;
    assign frontier_f0          = e0[30:0];
    assign frontier_f0_dead     = e0[31];
    assign frontier_f0_valid    = e0[32];
    assign frontier_f1          = e1[30:0];
    assign frontier_f1_dead     = e1[31];
    assign frontier_f1_valid    = e1[32];
    assign frontier_f2          = e2[30:0];
    assign frontier_f2_dead     = e2[31];
    assign frontier_f2_valid    = e2[32];
    assign frontier_ft          = (t != h) ? tail_e[30:0] : 31'd0;
    assign frontier_ft_dead     = (t != h) ? tail_e[31] : 1'b0;
    assign frontier_win_count   = {1'b0, wv};
    assign frontier_tb_count    = {1'b0, tl};
    assign frontier_refill_ptr  = rf[23:0] & PMASK;
    assign frontier_wb_ptr      = wp[23:0] & PMASK;

    // Not read by FC (the bypass flag is FRAM's debug bit; CMD_LEN and the upper flag bits are the decoder's)
    wire _unused_ok = &{1'b0, ram_q0_bypass, ram_q1_bypass, cmd[`CMD_LEN], cmd_next[`CMD_LEN],
                        cmd_next[`CMD_FAULT], cmd_next[`CMD_INDEX], cmd_next[11:7], cmd_next[5:4], cmd_next[`CMD_BIT], cmd_next[`CMD_ID0],
                        cmd_next[`CMD_ID1], cmd_next[`CMD_ID2], retire, retire_opcode, stall_cause, steps,
                        rotate, compact};
`ifdef CDE_BUG_9
    wire _unused_bug9 = &{1'b0, retired, cmd_next_valid, cn_op, cn_kl, cn_d};
`endif
endmodule
`default_nettype wire
