//! Writes the decode fuzz target's seed corpus into `fuzz/corpus/decode/seed-*` from compressed generated
//! meshes: whole streams (the target's mode 1) and parameter bytes + command body (modes 2 and 3).
//!
//! Run from `fuzz/`: `cargo run -p seedgen` (or pass the output directory).

use sw::{compress, generate, EncodeOptions, Header, Mesh};

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "corpus/decode".into());
    std::fs::create_dir_all(&out).unwrap();
    let mut coloured = generate::sphere(3, 5);
    coloured.colors = Some((0..coloured.positions.len()).map(|i| [(i * 37) as u8, (i * 91) as u8, 7]).collect());
    let mut isolated = generate::sphere(3, 5);
    isolated.positions.extend([[0.25, 0.5, 0.75], [2.0, -1.0, 0.0]]);
    let meshes: Vec<(&str, Mesh, bool, usize)> = vec![
        ("empty", Mesh::default(), false, 1 << 20),
        ("sphere", generate::sphere(3, 5), true, 1 << 20),
        ("sphere8", generate::sphere(8, 16), false, 1 << 20),
        ("torus", generate::torus(6, 3), false, 1 << 20),
        ("torus_holes", generate::torus_with_holes(16, 8, 3, 2), true, 1 << 20),
        ("torus_frontier5", generate::torus_with_holes(12, 6, 1, 2), false, 5),
        ("grid_holes", generate::grid_with_holes(6, 6, 2, 7), false, 1 << 20),
        ("soup", generate::random_soup(12, 24, 1), false, 1 << 20),
        ("soup_status", generate::random_soup(40, 80, 2), true, 1 << 20),
        ("coloured", coloured, false, 1 << 20),
        ("isolated", isolated, true, 1 << 20),
    ];
    let mut total = 0;
    for (name, mesh, status_bits, max_frontier) in meshes {
        let opts = EncodeOptions { status_bits, max_frontier, quant_bits: 10, keep_unreferenced: true, ..Default::default() };
        let bytes = compress(&mesh, &opts).unwrap().bytes;
        let h = Header::parse(&bytes).unwrap();
        assert!(h.vertex_count < 4096, "{name}: too many vertices for the parameter bytes");
        assert!(h.isolated_vertices < 8, "{name}: too many isolated vertices for the parameter bytes");
        // Mode 2/3 parameters: flags, pad, vertex count, quant bits, max_frontier 0 (= loosest).
        let body = &bytes[h.command_offset()..bytes.len() - 4];
        let pad = body.len() as u64 * 8 - h.command_bits;
        let params = [
            (h.flags as u8 & 3) | (pad as u8) << 2 | (h.isolated_vertices as u8) << 5,
            h.vertex_count as u8,
            (h.quant_bits - 1) | ((h.vertex_count >> 8) as u8) << 4,
            0,
        ];
        let mut seed = params.to_vec();
        seed.extend_from_slice(body);
        for (kind, data) in [("stream", &bytes), ("body", &seed)] {
            let path = format!("{out}/seed-{kind}-{name}");
            std::fs::write(&path, data).unwrap();
            total += data.len();
        }
    }
    // Mode 3 (structured commands, one selector byte each, see the target): a seed triangle, a few NEWs,
    // closes, a NULL and a REF, behind status bits and 8 vertices.
    let structured = [1u8, 8, 15, 0, 0x0a, 0x00, 0x80, 0x00, 0x03, 0x00, 0x04, 0x06, 0x07, 0x01, 0x00, 0x05, 0x0b];
    std::fs::write(format!("{out}/seed-structured-fan"), structured).unwrap();
    total += structured.len();
    eprintln!("wrote 23 seeds, {total} bytes, to {out}");
}
