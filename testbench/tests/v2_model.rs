//! The cycle model on format version 2 streams against the golden decoder: malformed vertex and
//! override sections (every bit flipped) end as the golden decoder says, under random configurations
//! and back-pressure; the window RAM's limit; and the throughput on the paper meshes.

use rtl_model::{Config, ErrorCode};
use sw::edit::{EditOp, EditOptions, Session};
use sw::{generate, EncodeOptions, Header};
use testbench::scoreboard::{random_config, verify, Golden, Stimulus};

fn fix_crc(b: &mut [u8]) {
    let n = b.len() - 4;
    let crc = crc32fast::hash(&b[..n]);
    b[n..].copy_from_slice(&crc.to_le_bytes());
}

/// Small version 2 streams: colours, status bits with isolated vertices, OLD-heavy soup, overrides.
fn samples() -> Vec<(&'static str, Vec<u8>)> {
    let v2 = |status_bits, keep| EncodeOptions {
        format_version: 2,
        status_bits,
        keep_unreferenced: keep,
        ..Default::default()
    };
    let mut coloured = generate::sphere(6, 10);
    coloured.colors = Some((0..coloured.positions.len()).map(|i| [(7 * i) as u8, 200, (3 * i) as u8]).collect());
    let mut isolated = generate::torus_with_holes(10, 6, 3, 2);
    isolated.positions.push([0.25, 0.5, 0.75]);
    let moved = sw::compress(&coloured, &v2(true, false)).unwrap().bytes;
    let mut s = Session::open(&moved, EditOptions::default()).unwrap();
    let h = *s.header();
    for v in [2, 30, 11, 5] {
        s.apply(&EditOp::MoveVertex { v, to: (h.bbox_min[0], h.bbox_max[1], h.bbox_min[2]) }).unwrap();
    }
    s.apply(&EditOp::DeleteVertex { v: 7 }).unwrap();
    vec![
        ("coloured", sw::compress(&coloured, &v2(false, false)).unwrap().bytes),
        ("isolated+status", sw::compress(&isolated, &v2(true, true)).unwrap().bytes),
        ("soup", sw::compress(&generate::random_soup(40, 80, 9), &v2(false, false)).unwrap().bytes),
        ("moved", s.bytes().to_vec()),
    ]
}

#[test]
fn version2_samples_pass_on_random_configs() {
    for (name, b) in samples() {
        assert_eq!(Header::parse(&b).unwrap().version, 2);
        let g = Golden::decode(&b);
        for seed in 0..24u64 {
            let cfg = random_config(seed, 64);
            let stim = Stimulus::random(seed);
            let v = verify(&cfg, &b, &g, &stim, false).unwrap();
            assert!(v.passed() && v.done, "{name} seed {seed}: {:?} {:?}", v.mismatch, v.error);
        }
    }
}

#[test]
fn flipped_vertex_and_override_bits_end_as_the_golden_decoder_says() {
    let mut vertex_invalid = 0;
    let mut runs = 0;
    for (name, b) in samples() {
        let h = Header::parse(&b).unwrap();
        let ranges = [(h.vertex_array_offset(), h.command_offset()), (h.override_offset(), b.len() - 4)];
        for (lo, hi) in ranges {
            for bit in lo * 8..hi * 8 {
                let mut x = b.clone();
                x[bit / 8] ^= 0x80 >> (bit % 8);
                fix_crc(&mut x);
                let g = Golden::decode(&x);
                let seed = bit as u64;
                let cfg = if bit % 3 == 0 { Config::default() } else { random_config(seed, 64) };
                let v = verify(&cfg, &x, &g, &Stimulus::random(seed), false).unwrap();
                assert!(v.passed(), "{name} bit {bit}: {} (golden: {})", v.mismatch.unwrap(), g.end);
                vertex_invalid += v.error.is_some_and(|e| e.code == ErrorCode::VertexInvalid) as u32;
                runs += 1;
            }
        }
    }
    eprintln!("{runs} runs, {vertex_invalid} ended in vertex_invalid");
    assert!(vertex_invalid > 200, "{vertex_invalid} of {runs}");
}

#[test]
fn a_window_beyond_the_ram_is_refused() {
    let mesh = generate::torus(8, 6);
    let b =
        sw::compress(&mesh, &EncodeOptions { format_version: 2, window_bits: 13, ..Default::default() }).unwrap().bytes;
    let cfg = Config { vertex_window_bits: 12, ..Config::default() };
    let r = rtl_model::simulate(&cfg, &b, false).unwrap();
    let e = r.error.expect("refused");
    assert_eq!((e.code, e.detail), (ErrorCode::HeaderInvalid, rtl_model::types::HeaderCheck::Window as u64));
    let cfg = Config { vertex_window_bits: 13, ..Config::default() };
    assert!(rtl_model::simulate(&cfg, &b, false).unwrap().done);
}

/// Issue 14: at least 0.95 commands a cycle on default.ron for the paper meshes in version 2 (cycle
/// counts, not time: deterministic).
#[test]
fn paper_meshes_decode_near_a_command_a_cycle_in_version2() {
    let Some(files) = sw::corpus::meshes_or_skip("paper_meshes_decode_near_a_command_a_cycle_in_version2") else {
        return;
    };
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../traces/configs/default.ron")).unwrap();
    let cfg = Config::from_ron(&text).unwrap();
    let mut seen = 0;
    for path in files.iter().filter(|p| {
        let n = p.to_string_lossy();
        ["bun_zipper", "horse", "dragon_vrip"].iter().any(|m| n.contains(&format!("paper/{m}.")))
    }) {
        let mesh = sw::io::read_mesh_file(path).unwrap().mesh;
        let b = sw::compress(&mesh, &EncodeOptions { format_version: 2, ..Default::default() }).unwrap().bytes;
        let r = rtl_model::simulate(&cfg, &b, false).unwrap();
        assert!(r.done, "{}: {:?}", path.display(), r.error);
        let rate = r.perf.commands as f64 / r.perf.cycles as f64;
        eprintln!("{}: {} commands in {} cycles = {rate:.3} a cycle", path.display(), r.perf.commands, r.perf.cycles);
        assert!(rate >= 0.95, "{}: {rate:.3} commands a cycle", path.display());
        seen += 1;
    }
    assert_eq!(seen, 3);
}
