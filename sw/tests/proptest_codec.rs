//! Property tests: random meshes (soups with non-manifold edges, duplicates, flips and degenerate
//! faces; and random subsets of regular meshes) round-trip under random options.
use proptest::prelude::*;
use sw::{compress, decode_all, generate, EncodeOptions, Mesh};

fn soup() -> impl Strategy<Value = Mesh> {
    (1u32..40).prop_flat_map(|nv| {
        let tri = prop::array::uniform3(0..nv);
        let pos = prop::collection::vec(prop::array::uniform3(-100.0f64..100.0), nv as usize);
        (pos, prop::collection::vec(tri, 0..120)).prop_map(|(positions, triangles)| Mesh {
            positions,
            colors: None,
            triangles,
        })
    })
}

/// A regular mesh with a random subset of faces removed and some faces flipped or duplicated.
fn damaged_regular() -> impl Strategy<Value = Mesh> {
    (0usize..4, 2u32..12, any::<u64>()).prop_map(|(kind, size, seed)| {
        let name = ["sphere", "torus", "torus_holes", "grid"][kind];
        let mut m = generate::by_name(name, size, seed).unwrap();
        let mut rng = generate::SplitMix64(seed);
        let mut out = Vec::new();
        for t in &m.triangles {
            match rng.below(10) {
                0 => {}
                1 => out.push([t[0], t[2], t[1]]),
                2 => {
                    out.push(*t);
                    out.push(*t);
                }
                _ => out.push(*t),
            }
        }
        m.triangles = out;
        m
    })
}

/// Round trip in format version 1, then version 2 (with `window_bits`, and colours when `colours`):
/// version 2 decodes to exactly what version 1 does.
fn check(
    mesh: &Mesh,
    quant_bits: u8,
    max_frontier: usize,
    status_bits: bool,
    window_bits: u8,
    colours: bool,
) -> Result<(), TestCaseError> {
    let mut mesh = mesh.clone();
    if colours {
        let mut rng = generate::SplitMix64(mesh.positions.len() as u64);
        mesh.colors =
            Some((0..mesh.positions.len()).map(|_| [rng.next_u64() as u8, rng.next_u64() as u8, 7]).collect());
    }
    let mesh = &mesh;
    let keep_unreferenced = max_frontier % 2 == 1;
    // Version 1, checked against the input; version 2 (below) against it.
    let opts = EncodeOptions {
        quant_bits,
        max_frontier,
        status_bits,
        keep_unreferenced,
        format_version: 1,
        ..Default::default()
    };
    let enc = compress(mesh, &opts).map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert!(enc.stats.max_frontier <= max_frontier);
    let dec = decode_all(&enc.bytes).map_err(|e| TestCaseError::fail(e.to_string()))?;
    sw::verify::check_round_trip(mesh, &enc, &dec, quant_bits).map_err(TestCaseError::fail)?;
    // Determinism: the same input gives the same bytes.
    prop_assert_eq!(compress(mesh, &opts).unwrap().bytes, enc.bytes);
    let opts2 = EncodeOptions { format_version: 2, window_bits, ..opts };
    let enc2 = compress(mesh, &opts2).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let dec2 = decode_all(&enc2.bytes).map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert_eq!(&dec2.mesh, &dec.mesh);
    prop_assert_eq!(&dec2.faces, &dec.faces);
    prop_assert_eq!(&enc2.index_map, &enc.index_map);
    prop_assert_eq!(compress(mesh, &opts2).unwrap().bytes, enc2.bytes);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn random_soups_round_trip(mesh in soup(), q in 1u8..=16, maxf in 3usize..40, status in any::<bool>(), window in 1u8..=24, colours in any::<bool>()) {
        check(&mesh, q, maxf, status, window, colours)?;
    }

    #[test]
    fn damaged_regular_meshes_round_trip(mesh in damaged_regular(), q in 1u8..=16, maxf in prop_oneof![3usize..20, Just(1usize << 20)], status in any::<bool>(), window in prop_oneof![1u8..=4, Just(12u8)], colours in any::<bool>()) {
        check(&mesh, q, maxf, status, window, colours)?;
    }
}
