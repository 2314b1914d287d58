`default_nettype none
`include "cde_defs.vh"
// HDR (rtl_model/src/header.rs, struct HeaderUnit): collects the 96 header bytes from the header
// stream's responses (Collect; 112 for format version 2, whose last 16 it asks FETCH for with `more`
// once it has seen the version), checks them in one cycle (Check: check_header, combinational), then
// holds the checked fields (Ok) or the error (Bad).
module cde_hdr #(
    parameter [31:0] WORD_BYTES   = 32'd8,
    parameter [31:0] DEPTH        = 32'd4096,
    parameter [31:0] READ_LATENCY = 32'd16,
    parameter [31:0] WINDOW_BITS  = 32'd12         // vertex_window_bits: version 2's window RAM (1..24)
) (
    input  wire         clk,
    input  wire         rst,
    input  wire         rsp_valid,      // edge: HdrIn.rsp is Some
    input  wire [1:0]   rsp_stream,     // edge
    input  wire [31:0]  rsp_addr,       // edge
    input  wire [127:0] rsp_data,       // edge
    input  wire [63:0]  stream_len,     // HdrIn.stream_len (DMA descriptor length)
    output wire         hdr_ok,         // HdrOut.hdr is Some (state == ok); fields below 0 otherwise
    output reg  [15:0]  hdr_version,    // 1 or 2
    output reg  [7:0]   hdr_window_bits,    // version 2 (0 in version 1)
    output reg  [63:0]  hdr_vertex_bits,    // version 2: bits of the vertex section
    output reg  [31:0]  hdr_override_count, // version 2: override records
    output reg  [63:0]  hdr_vtx_off,    // the vertex array's (96) or section's (112) byte offset
    output reg  [63:0]  hdr_ovr_off,    // the override section's byte offset
    output reg  [31:0]  hdr_ovr_bits,   // id_bits + 3 quant_bits
    output reg  [15:0]  hdr_flags,
    output reg  [7:0]   hdr_quant_bits,
    output reg  [31:0]  hdr_vertex_count,
    output reg  [31:0]  hdr_triangle_count,
    output reg  [31:0]  hdr_command_count,
    output reg  [31:0]  hdr_component_count,
    output reg  [31:0]  hdr_max_frontier,
    output reg  [31:0]  hdr_isolated,
    output reg  [63:0]  hdr_command_bits,
    output reg  [31:0]  hdr_record_bits,
    output reg  [63:0]  hdr_cmd_off,
    output reg  [63:0]  hdr_len,
    output reg  [31:0]  hdr_id_bits,
    output reg  [31:0]  hdr_traversed,
    output reg  [63:0]  hdr_limit,
    output reg  [63:0]  hdr_budget,
    output wire         error_valid,    // HdrOut.error is Some (state == bad)
    output reg  [3:0]   error_code,
    output reg  [63:0]  error_detail,
    output wire         active,         // HdrOut.active: state is check or bad
    output wire         more            // HeaderUnit::more (hdr.more): FETCH goes on to byte 112
);
    localparam [31:0] LAT32   = 32'd2 * (READ_LATENCY + 32'd4);
    localparam [31:0] DEPTH32 = DEPTH;
    // DEPTH zero-extended to 64 bits. Verilator 5.006 calls a concatenation with a parameter the top
    // overrides unsized (WIDTHCONCAT) although it has a range: waived here, the width is exact.
    /* verilator lint_off WIDTHCONCAT */
    localparam [63:0] DEPTH64 = {32'd0, DEPTH32};
    /* verilator lint_on WIDTHCONCAT */
    localparam [63:0] LAT4x2  = {32'd0, LAT32};
    localparam [8:0]  WB9     = WORD_BYTES[8:0];
    localparam integer WB_LOG = $clog2(WORD_BYTES);

    // Registers (HeaderUnit). Probes: state, bytes (= got, <= 112).
    reg [1:0]   state /*verilator public_flat_rd*/;
    reg [7:0]   bytes /*verilator public_flat_rd*/;
    reg [895:0] hbuf;        // HeaderUnit.bytes: byte j at hbuf[8j +: 8]

    assign hdr_ok      = state == `HDR_OK;
    assign error_valid = state == `HDR_BAD;
    assign active      = state == `HDR_CHECK || state == `HDR_BAD;
    assign more        = state == `HDR_COLLECT && bytes >= 8'd96 && le16(hbuf, 4) == 16'd2;

    // Little-endian fields of the header bytes (the vector passed in, for @* sensitivity).
    function [7:0] hb(input [895:0] v, input integer j);
        hb = v[8 * j +: 8];
    endfunction
    function [15:0] le16(input [895:0] v, input integer o);
        le16 = {v[8 * (o + 1) +: 8], v[8 * o +: 8]};
    endfunction
    function [31:0] le32(input [895:0] v, input integer o);
        le32 = {le16(v, o + 2), le16(v, o)};
    endfunction
    function [63:0] le64(input [895:0] v, input integer o);
        le64 = {le32(v, o + 4), le32(v, o)};
    endfunction

    // f64 `a < b` as Rust computes it: false if either is NaN; -0.0 == +0.0.
    function f64_lt(input [63:0] a, input [63:0] b);
        reg [63:0] a0, b0, ka, kb;
        begin
            a0 = (a == 64'h8000_0000_0000_0000) ? 64'd0 : a;
            b0 = (b == 64'h8000_0000_0000_0000) ? 64'd0 : b;
            ka = a0[63] ? ~a0 : (a0 ^ 64'h8000_0000_0000_0000);
            kb = b0[63] ? ~b0 : (b0 ^ 64'h8000_0000_0000_0000);
            f64_lt = (a[62:52] == 11'h7ff && a[51:0] != 52'd0) || (b[62:52] == 11'h7ff && b[51:0] != 52'd0)
                     ? 1'b0 : (ka < kb);
        end
    endfunction
    function [63:0] sat_add(input [63:0] a, input [63:0] b);
        reg [64:0] s;
        begin
            s = {1'b0, a} + {1'b0, b};
            sat_add = s[64] ? 64'hffff_ffff_ffff_ffff : s[63:0];
        end
    endfunction
    // format::id_bits: max(1, ceil(log2 n)) = bit length of n - 1 for n > 2.
    function [31:0] id_bits_f(input [31:0] n);
        reg [31:0] m;
        integer k;
        begin
            m = n - 32'd1;
            id_bits_f = 32'd1;
            if (n > 32'd2)
                for (k = 0; k < 32; k = k + 1)
                    if (m[k]) id_bits_f = k + 1;
        end
    endfunction

    // ---- check_header (combinational over the registered bytes) ----
    wire [15:0] f_flags  = le16(hbuf, 6);
    wire [7:0]  f_quant  = hb(hbuf, 8);
    wire [31:0] f_vc     = le32(hbuf, 64);
    wire [31:0] f_tc     = le32(hbuf, 68);
    wire [31:0] f_cc     = le32(hbuf, 72);
    wire [31:0] f_comp   = le32(hbuf, 76);
    wire [31:0] f_mf     = le32(hbuf, 80);
    wire [31:0] f_iso    = le32(hbuf, 84);
    wire [63:0] f_cbits  = le64(hbuf, 88);
    wire [31:0] f_magic  = {hb(hbuf, 0), hb(hbuf, 1), hb(hbuf, 2), hb(hbuf, 3)};   // "CDEB" in order
    wire [15:0] f_version = le16(hbuf, 4);
    wire [63:0] bb0 = le64(hbuf, 16), bb1 = le64(hbuf, 24), bb2 = le64(hbuf, 32);  // bbox min
    wire [63:0] bb3 = le64(hbuf, 40), bb4 = le64(hbuf, 48), bb5 = le64(hbuf, 56);  // bbox max

    // f64::is_finite: exponent not all ones.
    wire bbox_nonfinite = &bb0[62:52] || &bb1[62:52] || &bb2[62:52] || &bb3[62:52] || &bb4[62:52]
                          || &bb5[62:52];
    wire bbox_order = f64_lt(bb3, bb0) || f64_lt(bb4, bb1) || f64_lt(bb5, bb2);

    wire        v2       = f_version == 16'd2;
    wire [7:0]  f_window = hb(hbuf, 9);
    wire [63:0] f_vbits  = v2 ? le64(hbuf, 96) : 64'd0;
    wire [31:0] f_ovrc   = v2 ? le32(hbuf, 104) : 32'd0;   // (0 in version 1, as the Rust)
    wire [47:0] f_res_lo = hbuf[8 * 16 - 1 : 8 * 10];                              // bytes 10..16
    wire [31:0] f_res_v2 = hbuf[8 * 112 - 1 : 8 * 108];                            // bytes 108..112
    wire        reserved_bad = (!v2 && f_window != 8'd0) || f_res_lo != 48'd0 || (v2 && f_res_v2 != 32'd0);
    wire        colours = f_flags[1];
    wire [31:0] ids = id_bits_f(f_vc);

    wire [31:0] record_bits = 32'd3 * {24'd0, f_quant} + (colours ? 32'd16 : 32'd0);
    wire [63:0] va_prod  = {32'd0, f_vc} * {32'd0, record_bits};      // < 2^37: no overflow
    wire [63:0] va1_bytes = (va_prod >> 3) + {63'd0, |va_prod[2:0]};
    // Version 2: the fewest and most bits vertex_count records can take (block widths alone, every
    // residual at its channel's widest): ceil(vc / 16) 5 ch and + vc (3 (q + 1) [+ 18]); < 2^39.
    wire [63:0] blocks  = {32'd0, 4'd0, f_vc[31:4]} + {63'd0, |f_vc[3:0]};
    wire [63:0] heads   = blocks * (colours ? 64'd30 : 64'd15);
    wire [63:0] widest  = 64'd3 * ({56'd0, f_quant} + 64'd1) + (colours ? 64'd18 : 64'd0);
    wire [63:0] vb_max  = heads + {32'd0, f_vc} * widest;
    wire        vbits_bad = f_vbits < heads || f_vbits > vb_max;
    wire [63:0] va2_bytes = (f_vbits >> 3) + {63'd0, |f_vbits[2:0]};
    wire [63:0] va_bytes = v2 ? va2_bytes : va1_bytes;
    wire [63:0] head_len = v2 ? 64'd112 : 64'd96;
    wire [63:0] cmd_bytes = (f_cbits >> 3) + {63'd0, |f_cbits[2:0]};
    wire [31:0] ovr_bits = ids + 32'd3 * {24'd0, f_quant};
    wire [63:0] ovr_prod = {32'd0, f_ovrc} * {32'd0, ovr_bits};        // < 2^38 once override_count <= vc
    wire [63:0] ovr_bytes = (ovr_prod >> 3) + {63'd0, |ovr_prod[2:0]};
    // head + va + cmd + ovr + 4 < 2^62 whenever the checks before the length's hold: the Rust u128 sum
    // fits 64 bits.
    wire [63:0] expected = head_len + va_bytes + cmd_bytes + ovr_bytes + 64'd4;
    wire [63:0] cmd_off  = head_len + va_bytes;
    // budget: 65536 +sat 2(L+4)(len/wb + 16) (a plain u64 product, wrapping) +sat command_bits *sat 32
    // +sat 2 vertex_count.
    wire [63:0] lat_term = LAT4x2 * ((stream_len >> WB_LOG) + 64'd16);
    wire [63:0] cb32     = (f_cbits[63:59] != 5'd0) ? 64'hffff_ffff_ffff_ffff : {f_cbits[58:0], 5'd0};
    wire [63:0] budget   = sat_add(sat_add(sat_add(64'd65536, lat_term), cb32), {31'd0, f_vc, 1'b0});

    reg        chk_ok;
    reg [3:0]  chk_code;
    reg [63:0] chk_detail;
    always @* begin
        chk_ok = 1'b0;
        chk_code = `ERR_HEADER_INVALID;
        chk_detail = 64'd0;
        if (stream_len < 64'd100)                               chk_detail = 64'd1;
        else if (f_magic != "CDEB")                            chk_detail = 64'd2;
        else if (f_version != 16'd1 && !v2)                    chk_detail = 64'd3;
        else if (v2 && stream_len < 64'd116)                   chk_detail = 64'd1;
        else if ((f_flags & ~16'd3) != 16'd0)                   chk_detail = 64'd4;
        else if (f_quant < 8'd1 || f_quant > 8'd16)             chk_detail = 64'd5;
        else if (reserved_bad)                                  chk_detail = 64'd6;
        else if (v2 && (f_window < 8'd1 || f_window > 8'd24))   chk_detail = 64'd16;
        else if (bbox_nonfinite)                                chk_detail = 64'd7;
        else if (bbox_order)                                    chk_detail = 64'd8;
        else if (f_vc > 32'h7fff_fffe)                          chk_detail = 64'd9;
        else if (f_iso > f_vc)                                  chk_detail = 64'd10;
        else if ({32'd0, f_cc} > f_cbits)                       chk_detail = 64'd11;
        else if (f_tc > f_cc)                                   chk_detail = 64'd12;
        else if (f_comp > f_tc)                                 chk_detail = 64'd13;
        else if ({1'b0, f_mf} > {1'b0, f_cc} + 33'd3)           chk_detail = 64'd14;
        else if (f_ovrc > f_vc)                                 chk_detail = 64'd17;
        else if (v2 && vbits_bad)                               chk_detail = 64'd18;
        else if (expected != stream_len)                        chk_detail = 64'd15;
        else if (v2 && {24'd0, f_window} > WINDOW_BITS)         chk_detail = 64'd16;
`ifdef CDE_BUG_10
        else if ({32'd0, f_mf} >= DEPTH64) begin         // BUG 10: max_frontier == depth rejected
`else
        else if ({32'd0, f_mf} > DEPTH64) begin
`endif
            chk_code = `ERR_FRONTIER_OVERFLOW;
            chk_detail = {f_mf, DEPTH64[31:0]};
        end else begin
            chk_ok = 1'b1;
            chk_code = `ERR_NONE;
        end
    end

    // Collect: which header bytes this response writes (byte j is byte j % wb of word j / wb).
    wire hdr_rsp = rsp_valid && rsp_stream == `STREAM_HEADER;
    wire [8:0] got_next = {1'b0, bytes} + WB9;
    // The bytes with this response's written (the version bytes may be in it).
    reg [895:0] hbuf_next;
    integer j;
    always @* begin
        hbuf_next = hbuf;
        for (j = 0; j < 112; j = j + 1)
            if (rsp_addr == j / WORD_BYTES)
                hbuf_next[8 * j +: 8] = rsp_data[127 - 8 * (j % WORD_BYTES) -: 8];
    end
    // Version 1 is checked after 96 bytes, version 2 after 112.
    wire [8:0] need = (le16(hbuf_next, 4) == 16'd2) ? 9'd112 : 9'd96;

    always @(posedge clk) begin
        if (rst) begin
            state <= `HDR_COLLECT;
            bytes <= 8'd0;
            hbuf  <= 896'd0;
            hdr_version <= 16'd0; hdr_window_bits <= 8'd0; hdr_vertex_bits <= 64'd0; hdr_override_count <= 32'd0;
            hdr_vtx_off <= 64'd0; hdr_ovr_off <= 64'd0; hdr_ovr_bits <= 32'd0;
            hdr_flags <= 16'd0; hdr_quant_bits <= 8'd0; hdr_vertex_count <= 32'd0;
            hdr_triangle_count <= 32'd0; hdr_command_count <= 32'd0; hdr_component_count <= 32'd0;
            hdr_max_frontier <= 32'd0; hdr_isolated <= 32'd0; hdr_command_bits <= 64'd0;
            hdr_record_bits <= 32'd0; hdr_cmd_off <= 64'd0; hdr_len <= 64'd0; hdr_id_bits <= 32'd0;
            hdr_traversed <= 32'd0; hdr_limit <= 64'd0; hdr_budget <= 64'd0;
            error_code <= `ERR_NONE;
            error_detail <= 64'd0;
        end else if (state == `HDR_COLLECT) begin
            if (hdr_rsp) begin
                hbuf  <= hbuf_next;
                bytes <= got_next[7:0];
                if (got_next >= need) state <= `HDR_CHECK;
            end
        end else if (state == `HDR_CHECK) begin
            if (chk_ok) begin
                state <= `HDR_OK;
                hdr_version <= f_version;
                hdr_window_bits <= v2 ? f_window : 8'd0;
                hdr_vertex_bits <= f_vbits;
                hdr_override_count <= f_ovrc;
                hdr_vtx_off <= head_len;
                hdr_ovr_off <= cmd_off + cmd_bytes;
                hdr_ovr_bits <= ovr_bits;
                hdr_flags <= f_flags;
                hdr_quant_bits <= f_quant;
                hdr_vertex_count <= f_vc;
                hdr_triangle_count <= f_tc;
                hdr_command_count <= f_cc;
                hdr_component_count <= f_comp;
                hdr_max_frontier <= f_mf;
                hdr_isolated <= f_iso;
                hdr_command_bits <= f_cbits;
                hdr_record_bits <= record_bits;
                hdr_cmd_off <= cmd_off;
                hdr_len <= stream_len;
                hdr_id_bits <= ids;
                hdr_traversed <= f_vc - f_iso;
                hdr_limit <= ({32'd0, f_mf} < DEPTH64) ? {32'd0, f_mf} : DEPTH64;
                hdr_budget <= budget;
            end else begin
                state <= `HDR_BAD;
                error_code <= chk_code;
                error_detail <= chk_detail;
            end
        end
    end
    wire _unused_ok = &{1'b0, rsp_data};   // the bytes past WORD_BYTES
endmodule
`default_nettype wire
