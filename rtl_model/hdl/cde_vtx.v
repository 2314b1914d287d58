// VTX: the vertex channel (rtl_model/src/output.rs, VertexChannel): a 256-bit MSB-first aligner fed
// with the vertex array's bytes of VFIFO's words, the record unpacker (one record a cycle) and the
// output FIFO of VTX_OUT_FIFO records whose read side is the vertex port. Format version 2 adds the
// unpacker of rtl_model/src/vsection.rs (V2Unpacker): block widths and residuals, the prediction from
// the window RAM and the introductions FC's faces announce, and the override records from RFIFO.
`default_nettype none
`include "cde_defs.vh"

module cde_vtx #(
    parameter WORD_BYTES   = 8,               // mem.word_bytes (1, 2, 4, 8, 16)
    parameter VTX_OUT_FIFO = 8,               // vtx_out_fifo: output FIFO depth (2..1024)
    parameter WINDOW_BITS  = 12               // vertex_window_bits: the window RAM holds 2^N records
) (
    input  wire                clk,
    input  wire                rst,
    input  wire                hdr_ok,            // VtxIn::hdr is Some
    // Only flags bit 1, quant_bits[4:0], id_bits[4:0] and window_bits[4:0] are read (the bundle keeps
    // cde_defs.vh's widths).
    /* verilator lint_off UNUSEDSIGNAL */
    input  wire [15:0]         hdr_flags,         // Hdr::flags (FLAG_COLOURS = bit 1)
    input  wire [7:0]          hdr_quant_bits,    // Hdr::quant_bits (1..16)
    input  wire [31:0]         hdr_id_bits,       // Hdr::id_bits (1..31)
    input  wire [7:0]          hdr_window_bits,   // Hdr::window_bits (version 2: 1..WINDOW_BITS)
    /* verilator lint_on UNUSEDSIGNAL */
    input  wire                hdr_v2,            // Hdr::v2
    input  wire [31:0]         hdr_vertex_count,  // Hdr::vertex_count
    input  wire [31:0]         hdr_traversed,     // Hdr::traversed (records introduced by faces)
    input  wire [31:0]         hdr_record_bits,   // Hdr::record_bits (3 quant_bits [+ 16] <= 64)
    input  wire [63:0]         hdr_vtx_off,       // Hdr::vtx_off (96, or 112 in version 2)
    input  wire [63:0]         hdr_cmd_off,       // Hdr::cmd_off (end of the vertex array)
    input  wire [63:0]         hdr_vertex_bits,   // Hdr::vertex_bits (version 2)
    input  wire [31:0]         hdr_override_count, // Hdr::override_count (version 2)
    input  wire [63:0]         hdr_ovr_off,       // Hdr::ovr_off
    input  wire [31:0]         hdr_ovr_bits,      // Hdr::ovr_bits (id_bits + 3 quant_bits <= 79)
    input  wire                halted,            // VtxIn::halted (CTL)
    input  wire                vtx_ready,         // VtxIn::vtx_ready (top)
    input  wire                vfifo_valid,       // VtxIn::vfifo is Some
    input  wire [31:0]         vfifo_addr,        //   word address
    input  wire [127:0]        vfifo_data,        //   word data, MSB-aligned
    input  wire                rfifo_valid,       // VtxIn::rfifo is Some (version 2's override stream)
    input  wire [31:0]         rfifo_addr,
    input  wire [127:0]        rfifo_data,
    input  wire                intro_valid,       // edge: VtxIn::intro is Some (FC's face of the cycle)
    /* verilator lint_off UNUSEDSIGNAL */
    input  wire [`TRI_W-1:0]   intro_face,        //   its v0, v1, v2 and op
    /* verilator lint_on UNUSEDSIGNAL */
    output wire                take,              // VtxOut::take (vfifo.pop)
    output wire                take_ovr,          // VtxOut::take_ovr (rfifo.pop)
    output wire                record_valid,      // VtxOut::record is Some
    output wire [`VREC_W-1:0]  record,            //   the record unpacked (0 when none)
    output wire                valid,             // VtxOut::valid (vtx.valid)
    output wire                fire,              // VtxOut::fire (vtx.valid && vtx.ready)
    output wire [`VREC_W-1:0]  head,              // VertexChannel::front, 0 when empty (vtx_index/x/y/z/colour)
    output wire [31:0]         delivered,         // VertexChannel::delivered (<= vertex_count < 2^31)
    output wire [10:0]         fifo_count,        // VertexChannel::fifo_len
    output wire                error_valid,       // VtxOut::error is Some (code vertex_invalid)
    output wire [63:0]         error_detail,      //   the vertex index, or the override's id
    output wire                busy,              // VtxOut::busy (vtx.busy: holds done)
    output wire                intro_room         // VertexChannel::intro_room (into FC's asm_ready)
);
    localparam PW = $clog2(VTX_OUT_FIFO);
    localparam integer WDEPTH = 1 << WINDOW_BITS;
    // The parameter at 64 bits (waiver: an override comes at whatever width the instantiation gives).
    /* verilator lint_off WIDTH */
    localparam [63:0] WB64 = WORD_BYTES;
    /* verilator lint_on WIDTH */

    // ---------------------------------------------------------------- registers
    reg [255:0]       abuf;                   // BitBuf: valid bits MSB first, the rest zero
    reg [8:0]         unpack_bits;            // BitBuf::len (probe vtx.unpack_bits)
    reg [31:0]        produced;               // records unpacked (probe vtx.produced)
    reg [31:0]        delivered_q;            // records delivered
    reg [`VREC_W-1:0] fifo_q [0:VTX_OUT_FIFO-1];
    reg [PW-1:0]      head_q;
    reg [PW-1:0]      tail_q;                 // wrap(head + len)
    reg [10:0]        len_q;
    // Version 2 (V2Unpacker).
    reg [4:0]         w_q [0:5];              // the block's residual widths (vtx.w_x ...)
    reg [3:0]         block_left;             // records left in the block (0: widths come next)
    reg [63:0]        bits_used;              // vertex-section bits consumed
    reg [64:0]        intro_q [0:7];          // introductions: {edge, a, b} (edge 0: Last)
    reg [2:0]         ihead;
    reg [3:0]         ilen;
    reg [31:0]        introduced;             // ids introduced so far
    reg [62:0]        window [0:WDEPTH-1];    // the window RAM: {b, g, r, z, y, x} by id mod depth
    reg [62:0]        last_q;                 // the last record decoded
    // The window RAM's read side: registered reads (block RAM) of the head introduction's a and b, and
    // the forward of a record written in the cycle of the read.
    reg [62:0]        ram_a, ram_b;
    reg               fwd_a, fwd_b;
    reg [62:0]        fwd_v;
    wire [62:0]       qa, qb_r;
    reg [255:0]       obuf;                   // the override stream's aligner
    reg [8:0]         obits;
    reg [31:0]        ovr_parsed;
    reg               pend_v;                 // an override record parsed and not yet used
    reg [31:0]        pend_id;
    reg [47:0]        pend_q;                 // {z, y, x}
    reg               last_ovr_v;
    reg [31:0]        last_ovr;

    assign delivered  = delivered_q;
    assign fifo_count = len_q;
    wire [`VREC_W-1:0] front = fifo_q[head_q];
    assign head = (len_q != 11'd0) ? front : {`VREC_W{1'b0}};

    wire active = hdr_ok & ~halted;
    wire v2 = hdr_ok & hdr_v2;
    wire room = {21'd0, len_q} < VTX_OUT_FIFO;
    wire [127:0] px = abuf[255:128];           // BitBuf::peek
    wire [5:0]  qbits = {1'b0, hdr_quant_bits[4:0]};     // 1..16 in a checked header

    // ---------------------------------------------------------------- version 1: VertexChannel::comb
    // A record when one is left, its bits are in the aligner and the FIFO has room.
    wire rec1 = active && (produced < hdr_vertex_count) && ({23'd0, unpack_bits} >= hdr_record_bits) && room;
    // Its fields are all in the aligner's top 64 bits: field(at, w) = (x << at) >> (64 - w).
    // Here: the 16 bits at `at` shifted down to w = qb bits (at <= 48, so they are all inside).
    wire [63:0] top64 = abuf[255:192];
    wire [5:0]  sh = 6'd16 - qbits;
    wire [15:0] fx = top64[63 -: 16] >> sh;
    wire [15:0] fy = top64[6'd63 - qbits -: 16] >> sh;
    wire [15:0] fz = top64[6'd63 - (qbits + qbits) -: 16] >> sh;
    wire [15:0] fc = top64[6'd63 - (qbits + qbits + qbits) -: 16];
    wire [15:0] rec_colour = hdr_flags[1] ? fc : 16'd0;
`ifdef CDE_BUG_12
    wire [`VREC_W-1:0] record1 = {rec_colour, fy, fz, fx, produced};   // BUG 12: y and z swapped
`else
    wire [`VREC_W-1:0] record1 = {rec_colour, fz, fy, fx, produced};
`endif

    // ---------------------------------------------------------------- version 2: V2Unpacker::comb
    wire colours = hdr_flags[1];
    wire [4:0] idb = hdr_id_bits[4:0];
    // The override unpacker: the next record, once the pending one is used.
    wire [127:0] ox = obuf[255:128];
    wire can_parse = !pend_v && (ovr_parsed < hdr_override_count) && ({23'd0, obits} >= hdr_ovr_bits);
    wire [31:0]  o_id = ox[127:96] >> (6'd32 - {1'b0, idb});
    wire [127:0] ox0 = ox << idb;
    wire [127:0] ox1 = ox0 << qbits;
    /* verilator lint_off UNUSEDSIGNAL */
    wire [127:0] ox2 = ox1 << qbits;           // its top 16 bits
    /* verilator lint_on UNUSEDSIGNAL */
    wire [15:0]  o_x = ox0[127:112] >> sh;
    wire [15:0]  o_y = ox1[127:112] >> sh;
    wire [15:0]  o_z = ox2[127:112] >> sh;
    wire ovr_bad = can_parse && (o_id >= hdr_vertex_count || (last_ovr_v && o_id <= last_ovr));
    wire parsed  = can_parse && !ovr_bad;

    wire at_end  = produced >= hdr_vertex_count;
    wire end_bad = bits_used != hdr_vertex_bits;
    // Whether vertex `produced` has an override is known: the pending record, or none left.
    wire known = pend_v || ovr_parsed >= hdr_override_count;
    wire traversed = produced < hdr_traversed;
    wire [64:0] ihead_e = intro_q[ihead];
    wire go = room && known && (!traversed || ilen != 4'd0);
    wire edge_pred = traversed && ihead_e[64];
    wire [31:0] pa = ihead_e[63:32], pb = ihead_e[31:0];

    // The block's widths (parsed from the aligner in the cycle of its first record).
    wire first = block_left == 4'd0;
    wire [6:0] hb = colours ? 7'd30 : 7'd15;
    wire hdr_short = first && ({1'b0, unpack_bits} < {3'd0, hb});
    wire e_hdr = hdr_short && (bits_used + {57'd0, hb} > hdr_vertex_bits);
    wire [4:0] pw0 = px[127:123], pw1 = px[122:118], pw2 = px[117:113];
    wire [4:0] pw3 = px[112:108], pw4 = px[107:103], pw5 = px[102:98];
    wire [4:0] maxq = qbits[4:0] + 5'd1;
    wire width_bad = pw0 > maxq || pw1 > maxq || pw2 > maxq
                     || (colours && (pw3 > 5'd6 || pw4 > 5'd6 || pw5 > 5'd6));
    wire [4:0] w0 = first ? pw0 : w_q[0];
    wire [4:0] w1 = first ? pw1 : w_q[1];
    wire [4:0] w2 = first ? pw2 : w_q[2];
    wire [4:0] w3 = colours ? (first ? pw3 : w_q[3]) : 5'd0;
    wire [4:0] w4 = colours ? (first ? pw4 : w_q[4]) : 5'd0;
    wire [4:0] w5 = colours ? (first ? pw5 : w_q[5]) : 5'd0;
    wire [6:0] at0 = first ? hb : 7'd0;
    wire [6:0] o1 = at0 + {2'd0, w0};
    wire [6:0] o2 = o1 + {2'd0, w1};
    wire [6:0] o3 = o2 + {2'd0, w2};
    wire [6:0] o4 = o3 + {2'd0, w3};
    wire [6:0] o5 = o4 + {2'd0, w4};
    wire [6:0] consume = o5 + {2'd0, w5};       // <= 30 + 51 + 18 = 99
    wire stage2 = !hdr_short && !(first && width_bad);
    wire e_width = first && !hdr_short && width_bad;
    wire len_bad = bits_used + {57'd0, consume} > hdr_vertex_bits;
    wire e_len = stage2 && len_bad;
    wire have = stage2 && !len_bad && ({2'd0, unpack_bits} >= {4'd0, consume});

    // The prediction: the midpoint of a and b when both are in the window, else the one inside, else
    // the last record. inside(i) = i < w && w - i <= 2^window_bits.
    wire [32:0] win = 33'd1 << hdr_window_bits[4:0];
    wire [31:0] da = produced - pa, db = produced - pb;
    wire in_a = pa < produced && {1'b0, da} <= win;
    wire in_b = pb < produced && {1'b0, db} <= win;
    /* verilator lint_off UNUSEDSIGNAL */
    function [62:0] mid(input [62:0] a, input [62:0] b);   // (the sums' low bits are shifted out)
        reg [16:0] t0, t1, t2;
        reg [5:0]  t3, t4, t5;
        begin
            t0 = {1'b0, a[15:0]} + {1'b0, b[15:0]};
            t1 = {1'b0, a[31:16]} + {1'b0, b[31:16]};
            t2 = {1'b0, a[47:32]} + {1'b0, b[47:32]};
            t3 = {1'b0, a[52:48]} + {1'b0, b[52:48]};
            t4 = {1'b0, a[57:53]} + {1'b0, b[57:53]};
            t5 = {1'b0, a[62:58]} + {1'b0, b[62:58]};
            mid = {t5[5:1], t4[5:1], t3[5:1], t2[16:1], t1[16:1], t0[16:1]};
        end
    endfunction
    /* verilator lint_on UNUSEDSIGNAL */
    wire [62:0] pred = !edge_pred ? last_q
                     : (in_a && in_b) ? mid(qa, qb_r) : in_a ? qa : in_b ? qb_r : last_q;

    // A channel's value: the prediction plus the residual of w bits at offset o (sign-extended);
    // {bad, value}: bad when off the grid (0 ..= max).
    /* verilator lint_off UNUSEDSIGNAL */
    function [16:0] chan(input [127:0] buf_x, input [6:0] o, input [4:0] w, input [15:0] p, input [16:0] max);
        reg [127:0] s;
        reg signed [31:0] r;
        reg signed [31:0] v;
        begin
            s = buf_x << o;
            r = (w == 5'd0) ? 32'sd0 : ($signed(s[127:96]) >>> (6'd32 - {1'b0, w}));
            v = $signed({16'd0, p}) + r;
            chan = (v < 0 || v > $signed({15'd0, max})) ? {1'b1, 16'd0} : {1'b0, v[15:0]};
        end
    endfunction
    wire [16:0] qmax = (17'd1 << qbits) - 17'd1;
    wire [16:0] c0 = chan(px, at0, w0, pred[15:0], qmax);
    wire [16:0] c1 = chan(px, o1, w1, pred[31:16], qmax);
    wire [16:0] c2 = chan(px, o2, w2, pred[47:32], qmax);
    wire [16:0] c3 = chan(px, o3, w3, {11'd0, pred[52:48]}, 17'd31);
    wire [16:0] c4 = chan(px, o4, w4, {11'd0, pred[57:53]}, 17'd31);
    wire [16:0] c5 = chan(px, o5, w5, {11'd0, pred[62:58]}, 17'd31);
    /* verilator lint_on UNUSEDSIGNAL */
    wire range_bad = c0[16] || c1[16] || c2[16] || (colours && (c3[16] || c4[16] || c5[16]));
    // The record's coded value (the colour channels 0 without colours).
    wire [62:0] value = colours ? {c5[4:0], c4[4:0], c3[4:0], c2[15:0], c1[15:0], c0[15:0]}
                                : {15'd0, c2[15:0], c1[15:0], c0[15:0]};
    wire e_range = have && range_bad;
    wire step = active && v2 && !at_end && go && have && !range_bad && !ovr_bad;

    wire rec_err = go && (e_hdr || e_width || e_len || e_range);
    assign error_valid = active && v2 && (ovr_bad || (at_end ? end_bad : rec_err));
    assign error_detail = ovr_bad ? {32'd0, o_id} : {32'd0, produced};
    assign busy = active && v2 && (ovr_parsed < hdr_override_count || pend_v || (produced == hdr_vertex_count
                                                                              && end_bad));
    wire err = error_valid;

    wire ovr_match = pend_v && pend_id == produced;
    wire [15:0] colour2 = colours ? {1'b0, value[52:48], value[57:53], value[62:58]} : 16'd0;
    wire [`VREC_W-1:0] record2 = ovr_match ? {colour2, pend_q, produced}
                                           : {colour2, value[47:32], value[31:16], value[15:0], produced};

    // ---------------------------------------------------------------- the channel's outputs
    assign record_valid = v2 ? step : rec1;
    assign record = record_valid ? (v2 ? record2 : record1) : {`VREC_W{1'b0}};
    wire [8:0] used = v2 ? (step ? {2'd0, consume} : 9'd0) : (rec1 ? hdr_record_bits[8:0] : 9'd0);
    // The word is taken while at most 128 bits stay in the aligner after this cycle's record.
    assign take  = active & !err & vfifo_valid & ((unpack_bits - used) <= 9'd128);
    wire [8:0] oused = parsed ? hdr_ovr_bits[8:0] : 9'd0;
    wire do_parse = active && v2 && parsed && !err;
    assign take_ovr = active & v2 & !err & rfifo_valid & ((obits - oused) <= 9'd128);
    assign valid = active & !err & (len_q != 11'd0);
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

    // ---------------------------------------------------------------- VertexChannel::next: word windows
    // The word's bytes in [from, to), MSB-aligned, and how many bits they are.
    function [135:0] window_of(input [31:0] addr, input [127:0] data, input [63:0] from, input [63:0] to);
        reg [63:0] base, lo, wend, hi;
        reg [3:0] skip;
        reg [4:0] nby;
        reg [7:0] nb;
        begin
            base = {32'd0, addr} * WB64;
            lo   = (base > from) ? base : from;
            wend = base + WB64;
            hi   = (wend < to) ? wend : to;
            skip = lo[3:0] - base[3:0];   // lo - base < WORD_BYTES <= 16
            nby  = hi[4:0] - lo[4:0];     // hi - lo <= WORD_BYTES when hi > lo
            nb   = {nby, 3'b000};         // bits loaded, <= 128
            window_of = (hi > lo) ? {(data << {skip, 3'b000}) & ~({128{1'b1}} >> nb), nb} : 136'd0;
        end
    endfunction
    wire [135:0] vwin = window_of(vfifo_addr, vfifo_data, hdr_vtx_off, hdr_cmd_off);
    wire [255:0] load  = take ? {vwin[135:8], 128'd0} : 256'd0;
    wire [8:0]   nbits = take ? {1'b0, vwin[7:0]} : 9'd0;
    wire [63:0]  ovr_prod = {32'd0, hdr_override_count} * {32'd0, hdr_ovr_bits};
    wire [63:0]  ovr_end = hdr_ovr_off + (ovr_prod >> 3) + {63'd0, |ovr_prod[2:0]};
    wire [135:0] owin = window_of(rfifo_addr, rfifo_data, hdr_ovr_off, ovr_end);
    wire [255:0] oload  = take_ovr ? {owin[135:8], 128'd0} : 256'd0;
    wire [8:0]   onbits = take_ovr ? {1'b0, owin[7:0]} : 9'd0;

    // ---------------------------------------------------------------- the introductions
    // A NEW introduces Edge(v0, v1); a START each corner whose id is the next one (all Last).
    wire [3:0]  iop = intro_face[`TRI_OP];
    wire [31:0] iv0 = intro_face[`TRI_V0], iv1 = intro_face[`TRI_V1], iv2 = intro_face[`TRI_V2];
    wire intro_on = v2 && intro_valid && (iop == `OP_NEW || iop == `OP_START);
    wire is_new = iop == `OP_NEW;
    wire h0 = iv0 == introduced;
    wire h1 = iv1 == introduced + {31'd0, h0};
    wire h2 = iv2 == introduced + {31'd0, h0} + {31'd0, h1};
    wire [1:0] n_intro = !intro_on ? 2'd0 : is_new ? 2'd1 : {1'b0, h0} + {1'b0, h1} + {1'b0, h2};
    wire [64:0] push_e = is_new ? {1'b1, iv0, iv1} : 65'd0;
    assign intro_room = !v2 || ilen <= 4'd5;

    // ---------------------------------------------------------------- commit
    wire [8:0]   kept  = unpack_bits - used;
    wire [255:0] abuf_next = (abuf << used) | (load >> kept);
    wire [8:0]   okept = obits - (do_parse ? oused : 9'd0);
    wire [255:0] obuf_next = (obuf << (do_parse ? oused : 9'd0)) | (oload >> okept);
    wire         pop     = fire;              // fire implies len > 0
    wire [10:0]  len_pop = len_q - {10'd0, pop};
    wire         do_push = record_valid & ({21'd0, len_pop} < VTX_OUT_FIFO);
    wire [PW-1:0] head_inc = ({{(32-PW){1'b0}}, head_q} == VTX_OUT_FIFO - 1) ? {PW{1'b0}} : head_q + 1'b1;
    wire [PW-1:0] tail_inc = ({{(32-PW){1'b0}}, tail_q} == VTX_OUT_FIFO - 1) ? {PW{1'b0}} : tail_q + 1'b1;
    // The introduction FIFO: the step pops, the face pushes (behind what is left).
    wire         ipop = step && traversed && ilen != 4'd0;
    wire [3:0]   ilen_pop = ilen - {3'd0, ipop};
    wire [2:0]   ihead_n = ihead + {2'd0, ipop};
    // The window RAM is read at the next cycle's head introduction (the one left, else the one pushed
    // now), and this cycle's record is forwarded: the RAM as the next cycle sees it.
    /* verilator lint_off UNUSEDSIGNAL */
    wire [64:0]  nhead_e = (ilen_pop != 4'd0) ? intro_q[ihead_n] : push_e;   // a and b mod the depth
    /* verilator lint_on UNUSEDSIGNAL */
    wire [WINDOW_BITS-1:0] wa = produced[WINDOW_BITS-1:0];
    wire [WINDOW_BITS-1:0] ra = nhead_e[32 +: WINDOW_BITS], rb = nhead_e[0 +: WINDOW_BITS];

    integer k;
    always @(posedge clk) begin
        if (rst) begin
            abuf        <= 256'd0;
            unpack_bits <= 9'd0;
            produced    <= 32'd0;
            delivered_q <= 32'd0;
            head_q      <= {PW{1'b0}};
            tail_q      <= {PW{1'b0}};
            len_q       <= 11'd0;
            for (k = 0; k < 6; k = k + 1) w_q[k] <= 5'd0;
            for (k = 0; k < 8; k = k + 1) intro_q[k] <= 65'd0;
            block_left  <= 4'd0;
            bits_used   <= 64'd0;
            ihead       <= 3'd0;
            ilen        <= 4'd0;
            introduced  <= 32'd0;
            last_q      <= 63'd0;
            fwd_a       <= 1'b0;
            fwd_b       <= 1'b0;
            fwd_v       <= 63'd0;
            obuf        <= 256'd0;
            obits       <= 9'd0;
            ovr_parsed  <= 32'd0;
            pend_v      <= 1'b0;
            pend_id     <= 32'd0;
            pend_q      <= 48'd0;
            last_ovr_v  <= 1'b0;
            last_ovr    <= 32'd0;
        end else begin
            abuf        <= abuf_next;
            unpack_bits <= kept + nbits;
            produced    <= produced + {31'd0, record_valid};
            delivered_q <= delivered_q + {31'd0, pop};
            if (pop) head_q <= head_inc;
            if (do_push) tail_q <= tail_inc;
            len_q <= len_pop + {10'd0, do_push};
            // V2Unpacker::commit
            if (step) begin
                bits_used <= bits_used + {57'd0, consume};
                w_q[0] <= w0; w_q[1] <= w1; w_q[2] <= w2; w_q[3] <= w3; w_q[4] <= w4; w_q[5] <= w5;
                block_left <= block_left - 4'd1;       // 0 -> 15: BLOCK - 1
                last_q <= value;
                if (ovr_match) pend_v <= 1'b0;
            end
            ihead <= ihead_n;
            for (k = 0; k < 3; k = k + 1)
                if (k < n_intro && {28'd0, ilen_pop} + k < 8)
                    intro_q[ihead_n + ilen_pop[2:0] + k[2:0]] <= push_e;
            ilen <= ilen_pop + {2'd0, n_intro};
            introduced <= introduced + {30'd0, n_intro};
            if (do_parse) begin
                ovr_parsed <= ovr_parsed + 32'd1;
                pend_v     <= 1'b1;
                pend_id    <= o_id;
                pend_q     <= {o_z, o_y, o_x};
                last_ovr_v <= 1'b1;
                last_ovr   <= o_id;
            end
            obuf  <= obuf_next;
            obits <= okept + onbits;
            fwd_a <= step && wa == ra;
            fwd_b <= step && wa == rb;
            fwd_v <= value;
        end
    end
    // The output FIFO's and the window RAM's storage (no reset: an entry is read only after it was
    // written; a window entry only while its record is inside the window).
    always @(posedge clk) begin
        if (!rst && do_push) fifo_q[tail_q] <= record;
        if (!rst && step) window[wa] <= value;
        ram_a <= window[ra];
        ram_b <= window[rb];
    end
`ifdef CDE_BUG_15
    assign qa   = ram_a;                 // BUG 15: no forward of the record written in the same cycle
    assign qb_r = ram_b;
    wire _unused_bug15 = &{1'b0, fwd_a, fwd_b, fwd_v};
`else
    assign qa   = fwd_a ? fwd_v : ram_a;
    assign qb_r = fwd_b ? fwd_v : ram_b;
`endif
endmodule
`default_nettype wire
