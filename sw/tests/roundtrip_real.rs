//! Round trip of every real mesh in ../shared/meshes (or $CDE_MESHES).
use sw::{compress, decode_all, EncodeOptions};

#[test]
fn every_real_mesh_round_trips() {
    let Some(files) = sw::corpus::meshes_or_skip("every_real_mesh_round_trips") else { return };
    assert!(files.len() >= 32, "expected the 32-file set, found {}", files.len());
    for path in &files {
        let name = path.display().to_string();
        let loaded = sw::io::read_mesh_file(path).unwrap_or_else(|e| panic!("{e}"));
        for status_bits in [false, true] {
            // Version 1, checked against the input; version 2 is then checked against it.
            let opts = EncodeOptions { status_bits, format_version: 1, ..Default::default() };
            let enc = compress(&loaded.mesh, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
            let dec = decode_all(&enc.bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
            sw::verify::check_round_trip(&loaded.mesh, &enc, &dec, 16).unwrap_or_else(|e| panic!("{name}: {e}"));
            // Version 2, with the default window and a tiny one (most predictions fall back): exactly
            // what version 1 decodes to.
            for window_bits in [sw::positions::DEFAULT_WINDOW_BITS, 2] {
                let o2 = EncodeOptions { format_version: 2, window_bits, ..opts.clone() };
                let enc2 = compress(&loaded.mesh, &o2).unwrap_or_else(|e| panic!("{name}: {e}"));
                let dec2 = decode_all(&enc2.bytes).unwrap_or_else(|e| panic!("{name} v2: {e}"));
                assert!(
                    dec2.mesh == dec.mesh && dec2.faces == dec.faces,
                    "{name}: v2 (window 2^{window_bits}) decodes differently"
                );
                // Beyond the 16 more header bytes, a block header costs less than the bits it saves.
                if window_bits == sw::positions::DEFAULT_WINDOW_BITS && dec.mesh.positions.len() >= 256 {
                    assert!(enc2.bytes.len() < enc.bytes.len(), "{name}: v2 larger than v1");
                }
            }
            if !status_bits {
                let s = &enc.stats;
                eprintln!(
                    "{:40} {:>8} tris {:>6.3} b/t  frontier {:>5}  comps {:>4}  degen {:>3} unref {:>5}  {:?}",
                    path.file_name().unwrap().to_string_lossy(),
                    s.triangles,
                    s.bits_per_triangle(),
                    s.max_frontier,
                    s.components,
                    s.degenerate_dropped,
                    s.unreferenced_dropped,
                    s.histogram
                );
            }
        }
    }
}
