// Reads the test vectors `cde vectors IN.bft -o DIR` writes (docs/vectors.md) and prints what it read:
// the skeleton of an HDL testbench that feeds stream.hex to a decoder and compares its outputs with
// triangles.hex / vertices.hex. Run it in DIR: iverilog -o tb read_vectors.v && vvp tb
`timescale 1ns / 1ps
module read_vectors;
  parameter MAX_BYTES = 1 << 22;
  parameter MAX_TRIS  = 1 << 20;
  parameter MAX_VERTS = 1 << 20;

  reg [63:0] counts [0:6];  // bytes, triangles, suppressed, vertices, commands, cycles, checksum
  reg [7:0]  stream [0:MAX_BYTES-1];
  reg [95:0] tris   [0:MAX_TRIS-1];   // {v0, v1, v2}
  reg [63:0] verts  [0:MAX_VERTS-1];  // {x, y, z, colour}
  reg [31:0] byte_sum, tri_sum, vert_sum;
  integer i;

  initial begin
    $readmemh("counts.hex", counts);
    $readmemh("stream.hex", stream, 0, counts[0] - 1);
    if (counts[1] > 0) $readmemh("triangles.hex", tris, 0, counts[1] - 1);
    if (counts[3] > 0) $readmemh("vertices.hex", verts, 0, counts[3] - 1);
    byte_sum = 0;
    for (i = 0; i < counts[0]; i = i + 1) byte_sum = byte_sum + stream[i];
    tri_sum = 0;
    for (i = 0; i < counts[1]; i = i + 1) tri_sum = tri_sum + tris[i][95:64] + tris[i][63:32] + tris[i][31:0];
    vert_sum = 0;
    for (i = 0; i < counts[3]; i = i + 1) vert_sum = vert_sum + verts[i][63:48] + verts[i][47:32] + verts[i][31:16];
    $display("magic %s", {stream[0], stream[1], stream[2], stream[3]});
    $display("bytes %0d triangles %0d suppressed %0d vertices %0d commands %0d cycles %0d checksum %08h",
             counts[0], counts[1], counts[2], counts[3], counts[4], counts[5], counts[6][31:0]);
    $display("sums %0d %0d %0d", byte_sum, tri_sum, vert_sum);
    $finish;
  end
endmodule
