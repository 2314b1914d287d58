//! Writes the decode fuzz target's seed corpus into `fuzz/corpus/decode/seed-*` from compressed generated
//! meshes: whole streams (the target's mode 1) and parameter bytes + command body (modes 2 and 3).
//!
//! Also writes the edit target's seeds into `fuzz/corpus/edit/seed-*` (or a second directory argument):
//! raw-mode (stream, RON script) pairs and structured-mode inputs (see `fuzz_targets/edit.rs`).
//!
//! Run from `fuzz/`: `cargo run -p seedgen` (or pass the output directories).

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
    let edit_out = std::env::args().nth(2).unwrap_or_else(|| "corpus/edit".into());
    edit_seeds(&edit_out);
}

/// The edit target's seeds. Raw mode: byte 0 = 0, three option bytes, u16 stream length, stream, script.
/// Structured mode: byte 0 (mode and encoder flags), generator/size, seed, options, op bytes.
fn edit_seeds(out: &str) {
    std::fs::create_dir_all(out).unwrap();
    let mut n = 0;
    let scripts = [
        "[ DeleteVertex(v: 3), DeleteFace(v0: 0, v1: 1, v2: 2), AddFace(v0: 0, v1: 1, v2: 2), Undo ]",
        "[ MoveVertex(v: 1, to: (0.25, -0.5, 0.5)), DeleteEdge(v0: 0, v1: 1), DeleteVertex(v: 0), AddFace(v0: 2, v1: 1, v2: 0) ]",
        "[ DeleteVertex(v: 0), DeleteVertex(v: 0), DeleteVertex(v: 99999) ]",
        "[ AddFace(v0: 1, v1: 1, v2: 2), MoveVertex(v: 2, to: (1e300, 0.0, 0.0)), DeleteFace(v0: 2, v1: 1, v2: 0) ]",
        "[ DeleteVertex(v: 4), DeleteVertex(v: 5), DeleteVertex(v: 6), DeleteVertex(v: 7), DeleteEdge(v0: 8, v1: 9) ]",
    ];
    let meshes = [
        ("sphere", generate::sphere(3, 6), false),
        ("torus", generate::torus(8, 4), true),
        ("grid", generate::grid_with_holes(5, 5, 1, 3), false),
        ("soup", generate::random_soup(10, 20, 4), true),
    ];
    for (k, (name, mesh, status_bits)) in meshes.iter().enumerate() {
        let opts = EncodeOptions { status_bits: *status_bits, quant_bits: 10, keep_unreferenced: true, ..Default::default() };
        let bytes = compress(mesh, &opts).unwrap().bytes;
        for (j, script) in scripts.iter().enumerate().filter(|(j, _)| (j + k) % 2 == 0) {
            // Options: map interval 1 + 7 * (j + 1), Paper on odd j, recompress threshold 0.05 on j >= 2.
            let mut seed = vec![0u8, 7 * (j as u8 + 1), 0, (j as u8 & 1) | if j >= 2 { 2 << 1 | 5 << 3 } else { 0 }];
            seed.extend_from_slice(&(bytes.len() as u16).to_le_bytes());
            seed.extend_from_slice(&bytes);
            seed.extend_from_slice(script.as_bytes()); // script 0 does not parse ("Undo")
            std::fs::write(format!("{out}/seed-raw-{name}-{j}"), &seed).unwrap();
            n += 1;
        }
    }
    // Structured: every generator, a few flag combinations, ops cycling through every selector.
    for g in 0..5u8 {
        for (f, flags) in [1u8, 1 | 4 | 8, 2 | 16 | 3 << 5].into_iter().enumerate() {
            let size = 2 + 3 * f as u8;
            let mut seed = vec![flags, g + 5 * size, 17 * g + 1, f as u8, 13 + g, 0, (f as u8 & 1) | (2 * (g & 1)) << 1 | 4 << 3];
            for i in 0..24u8 {
                seed.extend_from_slice(&[i.wrapping_mul(29) ^ (i >> 3), i.wrapping_mul(53), g ^ i, 120 + i, 7 * i]);
            }
            std::fs::write(format!("{out}/seed-structured-{g}-{f}"), &seed).unwrap();
            n += 1;
        }
    }
    eprintln!("wrote {n} edit seeds to {out}");
}
