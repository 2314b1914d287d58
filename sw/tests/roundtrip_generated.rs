use sw::{compress, decode_all, generate, EncodeOptions};

fn round_trip(name: &str, mesh: &sw::Mesh, opts: &EncodeOptions) -> sw::encode::EncodeStats {
    let enc = compress(mesh, opts).unwrap_or_else(|e| panic!("{name}: {e}"));
    let dec = decode_all(&enc.bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
    sw::verify::check_round_trip(mesh, &enc, &dec, opts.quant_bits).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(dec.stats.max_frontier as usize, enc.stats.max_frontier, "{name}");
    enc.stats
}

#[test]
fn generated_meshes_round_trip() {
    for status_bits in [false, true] {
        let opts = EncodeOptions { status_bits, ..Default::default() };
        for name in generate::GENERATORS {
            for size in [1u32, 2, 3, 5, 8, 20, 60] {
                for seed in 0..3 {
                    let mesh = generate::by_name(name, size, seed).unwrap();
                    let s = round_trip(&format!("{name}/{size}/{seed}"), &mesh, &opts);
                    if size == 60 && seed == 0 && !status_bits {
                        eprintln!(
                            "{name}: {} tris {:.3} bits/tri, max frontier {}, comps {}, hist {:?}",
                            s.triangles,
                            s.bits_per_triangle(),
                            s.max_frontier,
                            s.components,
                            s.histogram
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn frontier_limit_is_respected() {
    let mesh = generate::torus_with_holes(120, 60, 5, 3);
    for max in [3usize, 4, 5, 8, 16, 50, 100] {
        let opts = EncodeOptions { max_frontier: max, ..Default::default() };
        let s = round_trip(&format!("limit {max}"), &mesh, &opts);
        assert!(s.max_frontier <= max, "max {max}: reached {}", s.max_frontier);
        assert!(s.forced_nulls > 0 || max >= 100, "max {max}: no forced nulls");
    }
}

#[test]
fn empty_mesh_round_trips() {
    let mesh = sw::Mesh::default();
    round_trip("empty", &mesh, &EncodeOptions::default());
    let degenerate = sw::Mesh { positions: vec![[0.0; 3]; 3], colors: None, triangles: vec![[0, 0, 1], [2, 2, 2]] };
    let s = round_trip("degenerate", &degenerate, &EncodeOptions::default());
    assert_eq!((s.degenerate_dropped, s.unreferenced_dropped, s.triangles), (2, 3, 0));
}
