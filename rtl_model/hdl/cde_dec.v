// DEC: the command decoder (rtl_model/src/decoder.rs). A 256-bit MSB-first bit aligner fed one word a
// cycle from the command FIFO, and a prefix decoder issuing up to one command (or fault token) a cycle
// into the command queue. Phase A (`Decoder::comb_into` + `decode`) is the always @* block; phases B+C
// (`Decoder::next` + `commit`) the always @(posedge clk) block.
`default_nettype none
`include "cde_defs.vh"

module cde_dec #(
    parameter WORD_BYTES = 8
) (
    input  wire                clk,
    input  wire                rst,
    // HDR (DecIn.hdr): the checked header and the fields DEC reads
    input  wire                hdr_ok,
    /* verilator lint_off UNUSEDSIGNAL */
    // only bit 0 (FLAG_STATUS_BITS) is read; the port keeps the bundle's listed width
    input  wire [15:0]         hdr_flags,
    /* verilator lint_on UNUSEDSIGNAL */
    input  wire [31:0]         hdr_id_bits,
    input  wire [63:0]         hdr_command_bits,
    input  wire [63:0]         hdr_cmd_off,
    // CTL (DecIn.halted)
    input  wire                halted,
    // CMDQ (DecIn.cmdq_ready): cmdq.count < CMD_QUEUE
    input  wire                cmdq_ready,
    // CFIFO front word (DecIn.cfifo): word address and data, MSB-aligned
    input  wire                cfifo_valid,
    input  wire [`ADDR_W-1:0]  cfifo_addr,
    input  wire [`WORD_W-1:0]  cfifo_data,
    // DecOut
    output reg                 push_valid,
    output reg  [`CMD_W-1:0]   push_cmd,
    output reg                 take,
    output reg                 starved,
    output wire [39:0]         pos_out        // dec.bitpos, for CTL's error register (CtlIn::dec_pos)
);

    localparam [63:0] WB = 64'd1 * WORD_BYTES;

    // ---- Registers (Decoder) ----
    reg  [255:0] abuf;     // BitBuf: valid bits MSB first, the bits past them zero
    reg  [8:0]   nbits;    // BitBuf::len, 0..256
    reg  [63:0]  pos;      // Decoder::pos: stream bit offset of abuf's top bit
    reg  [31:0]  index;    // Decoder::index (u64 in Rust; every place it shows is 32 bits wide)
    reg          stopped;  // Decoder::stopped

    // ---- Probes (read by the harness by hierarchical name only) ----
    /* verilator lint_off UNUSEDSIGNAL */
    wire [8:0]   buf_bits = nbits;
    wire [39:0]  bitpos   = pos[39:0];
    assign pos_out = bitpos;
    wire         valid    = push_valid;
    wire         ready    = cmdq_ready;
    wire [3:0]   opcode   = push_valid ? push_cmd[`CMD_OP] : 4'd0;
    wire         status   = push_valid ? push_cmd[4 + `FLAG_STATUS] : 1'b0;
    wire [6:0]   len      = push_valid ? push_cmd[18:12] : 7'd0;   // Cmd.len <= 105
    /* verilator lint_on UNUSEDSIGNAL */

    wire [127:0] peek = abuf[255:128];
    wire         status_bits = hdr_flags[0];

    // ---- Helpers ----
    // (their temporaries are wider than the bits they keep)
    /* verilator lint_off UNUSEDSIGNAL */
    // bit p of v from the top ((v << p) >> 127)
    function bit_at;
        input [127:0] v;
        input [63:0]  p;
        reg   [127:0] t;
        begin
            t = v << p;
            bit_at = t[127];
        end
    endfunction

    // bits::top: the top k bits of v as an integer (k <= 64; k == 0: 0)
    function [63:0] top;
        input [127:0] v;
        input [63:0]  k;
        reg   [127:0] t;
        begin
            if (k == 64'd0) begin
                top = 64'd0;
            end else begin
                t = v >> (64'd128 - k);
                top = t[63:0];
            end
        end
    endfunction

    // u128::leading_zeros, as a log-depth tree (seven halving steps) rather than a 128-step priority
    // loop: the same function, and the deepest cone of the gamma decode (docs/results-recorded.md).
    function [7:0] clz128;
        input [127:0] v;
        reg   [127:0] t;
        reg   [7:0]   n;
        begin
            t = v;
            n = 8'd0;
            if (t[127:64] == 64'd0) begin n = n + 8'd64; t = t << 64; end
            if (t[127:96] == 32'd0) begin n = n + 8'd32; t = t << 32; end
            if (t[127:112] == 16'd0) begin n = n + 8'd16; t = t << 16; end
            if (t[127:120] == 8'd0) begin n = n + 8'd8; t = t << 8; end
            if (t[127:124] == 4'd0) begin n = n + 8'd4; t = t << 4; end
            if (t[127:126] == 2'd0) begin n = n + 8'd2; t = t << 2; end
            if (t[127] == 1'b0) n = n + 8'd1;
            // all zero: the steps add 127 and the last bit is still 0
            clz128 = (v == 128'd0) ? 8'd128 : n;
        end
    endfunction

    /* verilator lint_on UNUSEDSIGNAL */

    // ---- Phase A: decode() over the top 128 bits, then comb_into ----
    reg  [63:0]  remaining;  // command_bits - pos
    reg  [8:0]   avail;      // min(buf_len, remaining)
    reg          last;       // avail == remaining: nothing follows the available bits
    reg  [127:0] x;          // peek masked to the available bits
    reg          fin;        // decode() has returned (fault or wait)
    reg          dwait;      // ... with Decoded::Wait
    reg  [3:0]   c_op;
    reg  [7:0]   c_flags;
    reg  [3:0]   c_fault;
    reg  [63:0]  c_d;
    reg  [31:0]  c_id0, c_id1, c_id2;
    reg  [63:0]  p;          // bits decoded so far
    reg  [3:0]   ones;
    reg  [63:0]  k_op;       // opcode length
    reg  [2:0]   near_i;
    reg          g_r, g_l, g_s;
    reg  [127:0] rest;
    reg  [63:0]  z;
    reg  [63:0]  m;
    /* verilator lint_off UNUSEDSIGNAL */
    reg  [63:0]  tt;         // top()'s result before narrowing
    /* verilator lint_on UNUSEDSIGNAL */
    reg  [7:0]   c_len;
    reg  [8:0]   consumed;
    reg  [8:0]   left;       // nbits - consumed
    integer      ci;

    // decode()'s `fault(code, detail)`: a fault token, every other field default (index, bit set below)
`define DEC_FAULT(code, detail) \
    begin fin = 1'b1; c_op = `OP_FAULT; c_fault = (code); c_d = (detail); c_flags = 8'd0; \
          c_id0 = 32'd0; c_id1 = 32'd0; c_id2 = 32'd0; end
    // decode()'s `need!(k)`: the command needs k bits in all (k is 64 bits wide here)
`define DEC_NEED(k) \
    if (!fin && ((k) > {55'd0, avail})) begin \
        if (last) `DEC_FAULT(`ERR_TRUNCATED, (k)) \
        else begin fin = 1'b1; dwait = 1'b1; end \
    end

    always @* begin
        remaining = hdr_command_bits - pos;
        avail = (remaining < {55'd0, nbits}) ? remaining[8:0] : nbits;
        last = ({55'd0, avail} == remaining);
        x = (avail >= 9'd128) ? peek : (peek & ~({128{1'b1}} >> avail));
        fin = 1'b0;
        dwait = 1'b0;
        c_op = `OP_NEW;
        c_flags = 8'd0;
        c_fault = `ERR_NONE;
        c_d = 64'd0;
        c_id0 = 32'd0;
        c_id1 = 32'd0;
        c_id2 = 32'd0;
        p = 64'd0;
        near_i = 3'd0;
        g_r = 1'b0;
        g_l = 1'b0;
        g_s = 1'b0;
        rest = 128'd0;
        z = 64'd0;
        m = 64'd0;
        tt = 64'd0;

        if (avail == 9'd0 && last) `DEC_FAULT(`ERR_TRUNCATED, 64'd0)

        // Opcode: the leading-ones count of the top 8 bits (8: END).
        ones = 4'd8;
        for (ci = 7; ci >= 0; ci = ci - 1)
            if (!x[127 - ci]) ones = ci[3:0];
        k_op = (ones == 4'd8) ? 64'd8 : {60'd0, ones} + 64'd1;
        `DEC_NEED(k_op)
        if (!fin) begin
            c_op = ones;                 // Op::from_rank: the opcode equals the rank
            p = k_op;
        end
        // Status bit: faces (not NULL, END) with STATUS_BITS.
        if (!fin && c_op != `OP_NULL && c_op != `OP_END && status_bits) begin
            `DEC_NEED(p + 64'd1)
            if (!fin) begin
                if (bit_at(x, p)) c_flags = c_flags | 8'd1;
                p = p + 64'd1;
            end
        end
        // Payloads.
        if (!fin && c_op == `OP_REF) begin
            `DEC_NEED(p + 64'd1)
            if (!fin) begin
                if (!bit_at(x, p)) begin
                    // short form `0s`
                    `DEC_NEED(p + 64'd2)
                    if (!fin) begin
                        if (!bit_at(x, p + 64'd1)) begin
                            c_d = -64'sd2; c_flags = c_flags | 8'd2;      // (-2, kill_right)
                        end else begin
                            c_d = 64'd3;   c_flags = c_flags | 8'd4;      // (3, kill_left)
                        end
                        p = p + 64'd2;
                    end
                end else begin
                    `DEC_NEED(p + 64'd2)
                    if (!fin) begin
                        if (!bit_at(x, p + 64'd1)) begin
                            // near form `10nnn`
                            `DEC_NEED(p + 64'd5)
                            if (!fin) begin
                                tt = top(x << (p + 64'd2), 64'd3);
                                near_i = tt[2:0];
                                case (near_i)
                                    3'd0: c_d = 64'd3;
                                    3'd1: c_d = 64'd4;
                                    3'd2: begin c_d = -64'sd3; c_flags = c_flags | 8'd2; end
                                    3'd3: begin c_d = 64'd4;   c_flags = c_flags | 8'd4; end
                                    3'd4: begin c_d = 64'd5;   c_flags = c_flags | 8'd4; end
                                    3'd5: c_d = -64'sd3;
                                    3'd6: c_d = -64'sd2;
                                    default: c_d = 64'd5;
                                endcase
                                p = p + 64'd5;
                            end
                        end else begin
                            // general form `11 R L S gamma(m)`
                            `DEC_NEED(p + 64'd5)
                            if (!fin) begin
                                g_r = bit_at(x, p + 64'd2);
                                g_l = bit_at(x, p + 64'd3);
                                g_s = bit_at(x, p + 64'd4);
                                p = p + 64'd5;
                                rest = x << p;
                                z = {56'd0, clz128(rest)};
                                if (z > {55'd0, avail} - p) z = {55'd0, avail} - p;
`ifdef CDE_BUG_13
                                // BUG 13: zero-run limit 31 (should be 32)
                                if (z >= 64'd31) `DEC_FAULT(`ERR_MALFORMED_CODE, z)
`else
                                if (z >= 64'd32) `DEC_FAULT(`ERR_MALFORMED_CODE, z)
`endif
                                `DEC_NEED(p + (z << 1) + 64'd1)
                                if (!fin) begin
                                    m = top(rest << z, z + 64'd1);
                                    if (m == 64'd0 || m > 64'h8000_0000) `DEC_FAULT(`ERR_MALFORMED_CODE, m)
                                end
                                if (!fin) begin
                                    p = p + (z << 1) + 64'd1;
                                    c_d = g_s ? (64'd0 - m) : (m + 64'd1);
                                    c_flags = c_flags | {5'd0, g_l, g_r, 1'b0};
                                end
                            end
                        end
                    end
                end
            end
        end
        if (!fin && c_op == `OP_OLD) begin
            `DEC_NEED(p + {32'd0, hdr_id_bits})
            if (!fin) begin
                tt = top(x << p, {32'd0, hdr_id_bits});
                c_id0 = tt[31:0];
                p = p + {32'd0, hdr_id_bits};
            end
        end
        if (!fin && c_op == `OP_START) begin
            // corner 0
            `DEC_NEED(p + 64'd1)
            if (!fin) begin
                if (bit_at(x, p)) begin
                    `DEC_NEED(p + 64'd1 + {32'd0, hdr_id_bits})
                    if (!fin) begin
                        tt = top(x << (p + 64'd1), {32'd0, hdr_id_bits});
                        c_id0 = tt[31:0];
                        c_flags = c_flags | 8'h08;
                        p = p + 64'd1 + {32'd0, hdr_id_bits};
                    end
                end else begin
                    p = p + 64'd1;
                end
            end
            // corner 1
            `DEC_NEED(p + 64'd1)
            if (!fin) begin
                if (bit_at(x, p)) begin
                    `DEC_NEED(p + 64'd1 + {32'd0, hdr_id_bits})
                    if (!fin) begin
                        tt = top(x << (p + 64'd1), {32'd0, hdr_id_bits});
                        c_id1 = tt[31:0];
                        c_flags = c_flags | 8'h10;
                        p = p + 64'd1 + {32'd0, hdr_id_bits};
                    end
                end else begin
                    p = p + 64'd1;
                end
            end
            // corner 2
            `DEC_NEED(p + 64'd1)
            if (!fin) begin
                if (bit_at(x, p)) begin
                    `DEC_NEED(p + 64'd1 + {32'd0, hdr_id_bits})
                    if (!fin) begin
                        tt = top(x << (p + 64'd1), {32'd0, hdr_id_bits});
                        c_id2 = tt[31:0];
                        c_flags = c_flags | 8'h20;
                        p = p + 64'd1 + {32'd0, hdr_id_bits};
                    end
                end else begin
                    p = p + 64'd1;
                end
            end
        end
        if (!fin && c_op == `OP_END) begin
            c_d = remaining - p;        // the bits left after END
        end
        c_len = fin ? 8'd0 : p[7:0];    // fault tokens: len 0; a command is <= 105 bits

        // comb_into: push when the queue has room, take a word when it fits behind what stays.
        push_valid = 1'b0;
        push_cmd = {`CMD_W{1'b0}};
        take = 1'b0;
        starved = 1'b0;
        consumed = 9'd0;
        if (hdr_ok && !halted) begin
            if (!stopped && cmdq_ready) begin
                if (dwait) begin
                    starved = 1'b1;
                end else begin
                    push_valid = 1'b1;
                    consumed = {1'b0, c_len};
                    push_cmd[`CMD_OP]    = c_op;
                    push_cmd[`CMD_FLAGS] = c_flags;
                    push_cmd[`CMD_LEN]   = c_len;
                    push_cmd[`CMD_FAULT] = c_fault;
                    push_cmd[`CMD_INDEX] = index;
                    push_cmd[`CMD_BIT]   = pos[39:0];
                    push_cmd[`CMD_D]     = c_d;
                    push_cmd[`CMD_ID0]   = c_id0;
                    push_cmd[`CMD_ID1]   = c_id1;
                    push_cmd[`CMD_ID2]   = c_id2;
                end
            end
`ifdef CDE_BUG_1
            // BUG 1: refill only while fewer than 128 bits stay (should be at most 128)
            if (cfifo_valid && (stopped || (nbits - consumed) < 9'd128)) take = 1'b1;
`else
            if (cfifo_valid && (stopped || (nbits - consumed) <= 9'd128)) take = 1'b1;
`endif
        end
        left = nbits - consumed;
    end

`undef DEC_NEED
`undef DEC_FAULT

    // ---- Phase B: Decoder::next's load (the word's command bytes) ----
    wire [63:0]  base    = {32'd0, cfifo_addr} * WB;
    wire [63:0]  cmd_end = hdr_cmd_off + (hdr_command_bits >> 3) + {63'd0, |hdr_command_bits[2:0]};
    wire [63:0]  lo      = (hdr_cmd_off > base) ? hdr_cmd_off : base;
    wire [63:0]  hi      = (cmd_end < base + WB) ? cmd_end : base + WB;
    wire         do_load = take && !stopped && (hi > lo);
    // (the differences are < 64 when loading, so their low 6 bits are exact)
    wire [5:0]   skip    = lo[5:0] - base[5:0];   // lo - base < WORD_BYTES
    wire [5:0]   nbytes  = hi[5:0] - lo[5:0];     // hi - lo in 1..WORD_BYTES
    wire [8:0]   load_bits = {nbytes, 3'd0};
    wire [127:0] load_raw  = cfifo_data << {skip, 3'd0};
    wire [127:0] load      = load_raw & ~({128{1'b1}} >> load_bits);

    // ---- Phases B+C: Decoder::commit (drop the issued command's bits, then append the word's) ----
    wire [255:0] shifted  = abuf << consumed;
    wire [255:0] appended = shifted | ({load, 128'd0} >> left);

    always @(posedge clk) begin
        if (rst) begin
            abuf <= 256'd0;
            nbits <= 9'd0;
            pos <= 64'd0;
            index <= 32'd0;
            stopped <= 1'b0;
        end else begin
            if (push_valid) begin
                pos <= pos + {55'd0, consumed};
                index <= index + 32'd1;
                if (c_op == `OP_END || c_op == `OP_FAULT) stopped <= 1'b1;
            end
            if (do_load) begin
                abuf <= appended;
                nbits <= left + load_bits;
            end else begin
                abuf <= shifted;
                nbits <= left;
            end
        end
    end

endmodule

`default_nettype wire
