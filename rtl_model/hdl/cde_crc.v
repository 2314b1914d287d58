`default_nettype none
`include "cde_defs.vh"
// CRC (rtl_model/src/crc.rs, struct CrcUnit): engine V over the header and the vertex array from the
// init value, engine C over the command stream from 0, then V over |C| zero bytes (one word a cycle;
// format version 2: 256 bytes a cycle while at least 256 are left); result = V ^ C ^ 0xFFFFFFFF once
// every byte is in. Also collects the stored CRC (the last 4 bytes).
module cde_crc #(
    parameter WORD_BYTES = 8
) (
    input  wire         clk,
    input  wire         rst,
    input  wire         hdr_ok,        // CrcIn.hdr is Some
    input  wire         hdr_v2,        // Hdr::v2 (format version 2)
    input  wire [63:0]  hdr_cmd_off,   // hdr.cmd_off
    input  wire [63:0]  hdr_len,       // hdr.len
    input  wire         rsp_valid,     // edge: CrcIn.rsp is Some
    input  wire [1:0]   rsp_stream,    // edge
    input  wire [31:0]  rsp_addr,      // edge
    input  wire [127:0] rsp_data,      // edge
    output wire         result_valid,  // CrcOut.result is Some
    output wire [31:0]  result,        // its value (0 when !result_valid)
    output wire [31:0]  stored /*verilator public_flat_rd*/,        // CrcOut.stored (probe crc.stored)
    output wire         zero_feed      // CrcOut.zero_feed
);
    localparam integer WB_LOG = $clog2(WORD_BYTES);
    localparam integer WB_I = WORD_BYTES;
    localparam [63:0]  WB64 = {59'd0, WB_I[4:0]};

    // Registers (CrcUnit). Byte counts are u64 in Rust, kept 64 bits.
    reg [31:0] v /*verilator public_flat_rd*/, c /*verilator public_flat_rd*/;   // probes crc.v, crc.c
    reg [63:0] v_bytes, c_bytes;
    reg [63:0] zeros_left_q;
    reg        v_complete;
    reg [31:0] stored_q;
    reg [3:0]  stored_bytes;         // <= 4: each of the last 4 stream bytes arrives once
    wire [31:0] zeros_left /*verilator public_flat_rd*/ = zeros_left_q[31:0];   // probe crc.zeros_left (32 bits)
    assign stored = stored_q;

    wire [63:0] c_total = hdr_len - 64'd4 - hdr_cmd_off;
    assign result_valid = hdr_ok && v_complete && zeros_left_q == 64'd0 && c_bytes == c_total
                          && stored_bytes == 4'd4;
    assign result    = result_valid ? (v ^ c ^ 32'hffff_ffff) : 32'd0;
    assign zero_feed = v_complete && zeros_left_q != 64'd0;

    // One byte of the reflected CRC-32 (0xEDB88320): TABLE[(s ^ b) & 0xff] ^ (s >> 8), bitwise.
    function [31:0] crc_byte(input [31:0] s, input [7:0] b);
        integer k;
        reg [31:0] x;
        begin
            x = s ^ {24'd0, b};
            for (k = 0; k < 8; k = k + 1)
                x = x[0] ? ((x >> 1) ^ 32'hedb8_8320) : (x >> 1);
            crc_byte = x;
        end
    endfunction
    // format::update_word: the word's bytes [from, to) (offsets, first byte in bits 127:120).
    function [31:0] upd_word(input [31:0] s, input [127:0] d, input [4:0] from, input [4:0] to);
        integer i;
        reg [31:0] x;
        begin
            x = s;
`ifdef CDE_BUG_5
            // BUG 5: the word's bytes enter the CRC last byte first
            for (i = WORD_BYTES - 1; i >= 0; i = i - 1)
`else
            for (i = 0; i < WORD_BYTES; i = i + 1)
`endif
                if (i >= from && i < to) x = crc_byte(x, d[127 - 8 * i -: 8]);
            upd_word = x;
        end
    endfunction
    // format::update_zeros over k <= WORD_BYTES bytes.
    function [31:0] upd_zeros(input [31:0] s, input [4:0] k);
        integer i;
        reg [31:0] x;
        begin
            x = s;
            for (i = 0; i < WORD_BYTES; i = i + 1)
                if (i < k) x = crc_byte(x, 8'd0);
            upd_zeros = x;
        end
    endfunction
    // Version 2's zero feed: 256 zero bytes are a fixed linear map of the register (GF(2), no constant
    // term), column k the register after 256 zero bytes from bit k alone (format::update_zeros(1 << k,
    // 256); generated, and checked by the co-simulation on every version 2 stream).
    localparam [1023:0] Z256 = {
        32'hec44_7f11, 32'h9b9a_bca8, 32'h4dcd_5e54, 32'h26e6_af2a,
        32'h1373_5795, 32'he401_28ea, 32'h7200_9475, 32'hd4b8_c91a,
        32'h6a5c_648d, 32'hd896_b166, 32'h6c4b_58b3, 32'hdb9d_2f79,
        32'h8076_149c, 32'h403b_0a4e, 32'h201d_8527, 32'hfdb6_41b3,
        32'h9363_a3f9, 32'ha409_52dc, 32'h5204_a96e, 32'h2902_54b7,
        32'hf939_a97b, 32'h9124_579d, 32'ha52a_a8ee, 32'h5295_5477,
        32'hc4f2_291b, 32'h8fc1_97ad, 32'haa58_48f6, 32'h552c_247b,
        32'hc72e_911d, 32'h8e2f_cbae, 32'h4717_e5d7, 32'hce33_71cb};
    function [31:0] zeros256(input [31:0] s);
        integer k;
        reg [31:0] x;
        begin
            x = 32'd0;
            for (k = 0; k < 32; k = k + 1)
                if (s[k]) x = x ^ Z256[32 * k +: 32];
            zeros256 = x;
        end
    endfunction
    // CrcUnit::next's clip: the word [base, base + wb) cut to [from, to), as offsets {lo, hi}.
    function [9:0] clip(input [63:0] base, input [63:0] from, input [63:0] to);
        reg [63:0] lo, hi, e;
        begin
            e  = base + WB64;
            lo = from > base ? from : base;
            lo = lo < e ? lo : e;
            hi = to < e ? to : e;
            hi = hi > lo ? hi : lo;
            lo = lo - base;
            hi = hi - base;
            clip = {lo[4:0], hi[4:0]};
        end
    endfunction

    wire [63:0] base = {32'd0, rsp_addr} << WB_LOG;
    wire [63:0] len4 = hdr_len - 64'd4;
    wire [9:0]  cl_h = clip(base, 64'd0, 64'd96);          // header bytes
    wire [9:0]  cl_v = clip(base, 64'd96, hdr_cmd_off);    // vertex array bytes
    wire [9:0]  cl_c = clip(base, hdr_cmd_off, len4);      // command stream bytes
    wire [9:0]  cl_s = clip(base, len4, hdr_len);          // stored CRC bytes
    wire [4:0]  h_a = cl_h[9:5], h_b = cl_h[4:0];
    wire [4:0]  v_a = cl_v[9:5], v_b = cl_v[4:0];
    wire [4:0]  c_a = cl_c[9:5], c_b = cl_c[4:0];
    wire [4:0]  s_a = cl_s[9:5], s_b = cl_s[4:0];

    wire rsp_h = rsp_valid && rsp_stream == `STREAM_HEADER;
    wire rsp_v = rsp_valid && rsp_stream == `STREAM_VERTEX && hdr_ok;
    wire rsp_c = rsp_valid && rsp_stream == `STREAM_COMMAND && hdr_ok;

    // Engine V from the response (header or vertex word), engine C from a command word.
    wire [4:0]  vw_a = rsp_h ? h_a : v_a;
    wire [4:0]  vw_b = rsp_h ? h_b : v_b;
    wire [31:0] v_rsp = upd_word(v, rsp_data, vw_a, vw_b);
    wire [31:0] c_rsp = upd_word(c, rsp_data, c_a, c_b);

    // The stored CRC's bytes in this word: byte i goes to bits 8 (base + i + 4 - len) (0..3, mod 4 exact).
    reg [31:0] stored_or;
    reg [1:0]  sh;
    reg [4:0]  bi;
    integer i;
    always @* begin
        stored_or = 32'd0;
        sh = 2'd0;
        for (i = 0; i < WORD_BYTES; i = i + 1) begin
            bi = i[4:0];
            sh = base[1:0] + bi[1:0] - hdr_len[1:0];
            if (bi >= s_a && bi < s_b)
                stored_or = stored_or | ({24'd0, rsp_data[127 - 8 * i -: 8]} << {sh, 3'b000});
        end
    end

    wire zero_work = v_complete && zeros_left_q != 64'd0;
    wire completes = !v_complete && hdr_ok && v_bytes == hdr_cmd_off;
    wire        big = hdr_v2 && zeros_left_q >= 64'd256;              // ZERO_FEED_V2
    wire [63:0] zk = big ? 64'd256 : (zeros_left_q < WB64 ? zeros_left_q : WB64);   // min(zeros_left, step)

    always @(posedge clk) begin
        if (rst) begin
            v <= 32'hffff_ffff;
            c <= 32'd0;
            v_bytes <= 64'd0;
            c_bytes <= 64'd0;
            zeros_left_q <= 64'd0;
            v_complete <= 1'b0;
            stored_q <= 32'd0;
            stored_bytes <= 4'd0;
        end else begin
            if (rsp_h || rsp_v) v_bytes <= v_bytes + {59'd0, vw_b - vw_a};
            if (rsp_c) begin
                c <= c_rsp;
                c_bytes <= c_bytes + {59'd0, c_b - c_a};
                stored_q <= stored_q | stored_or;
                stored_bytes <= stored_bytes + (s_b[3:0] - s_a[3:0]);
            end
            // The zero feed reads V's register (not the response's update), as the Rust does.
            if (hdr_ok && !completes && zero_work) begin
                v <= big ? zeros256(v) : upd_zeros(v, zk[4:0]);
                zeros_left_q <= zeros_left_q - zk;
            end else if (rsp_h || rsp_v) begin
                v <= v_rsp;
            end
            if (hdr_ok && completes) begin
                v_complete <= 1'b1;
                zeros_left_q <= c_total;
            end
        end
    end
endmodule
`default_nettype wire
