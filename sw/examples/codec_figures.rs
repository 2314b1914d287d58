//! Codec figures for the write-up: compression and throughput of the BFT codec on four meshes, with
//! the `meshopt` crate's index codec (meshoptimizer) as the peer, printed as markdown tables.
//!
//! `cargo run --release -p cde-sw --example codec_figures`
//!
//! Every time is the best of 5 runs, measured with `std::time::Instant`. The peer is run as its
//! authors recommend: on the index buffer after `optimize_vertex_cache` and `optimize_vertex_fetch`
//! (vertices renumbered in first-use order, as the BFT stream does). Both codecs get the same
//! triangles: faces with a repeated vertex, which the BFT compressor drops, are dropped for meshopt.

use std::hint::black_box;
use std::io::Write;
use std::time::{Duration, Instant};
use sw::{Event, Mesh, Opcode};

const MESHES: [(&str, &str); 4] = [
    ("bun_zipper", "paper/bun_zipper.ply.gz"),
    ("horse", "paper/horse.ply.gz"),
    ("dragon_vrip", "paper/dragon_vrip.ply.gz"),
    ("turbineblade", "awkward/turbineblade.ply.gz"),
];

const RUNS: usize = 5;

/// The shortest of `RUNS` runs of `f`, and its last result.
fn best_of<T>(mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut best = Duration::MAX;
    let mut out = None;
    for _ in 0..RUNS {
        let t = Instant::now();
        let r = black_box(f());
        best = best.min(t.elapsed());
        out = Some(r);
    }
    (best, out.unwrap())
}

fn mtri_per_s(triangles: usize, d: Duration) -> f64 {
    triangles as f64 / d.as_secs_f64() / 1e6
}

/// The decoder's triangle throughput: the step loop, collecting triangles into a preallocated Vec.
fn decode_connectivity(bytes: &[u8], triangles: usize) -> Vec<[u32; 3]> {
    let mut d = sw::Decoder::new(bytes).expect("valid stream");
    let mut out = Vec::with_capacity(triangles);
    loop {
        match d.step().expect("valid stream") {
            Event::Triangle { v, .. } => out.push(v),
            Event::NullEdge { .. } => {}
            Event::Finished => break,
        }
    }
    out
}

/// A triangle rotated so its smallest index comes first (meshopt's codec may rotate triangles).
fn canonical(t: &[u32]) -> [u32; 3] {
    let r = (0..3).min_by_key(|&i| t[i]).unwrap();
    [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
}

fn deflated_len(bytes: &[u8]) -> usize {
    let mut e = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(bytes).unwrap();
    e.finish().unwrap().len()
}

struct Row {
    name: &'static str,
    stats: sw::encode::EncodeStats,
    stream_bytes: usize,
    encode: Duration,
    decode_conn: Duration,
    decode_full: Duration,
    meshopt_bytes: usize,
    meshopt_decode: Duration,
    /// meshopt bytes: as loaded, vertex-cache optimised only, and cache+fetch optimised then deflated.
    meshopt_raw_bytes: usize,
    meshopt_vcache_bytes: usize,
    meshopt_deflate_bytes: usize,
}

fn measure(name: &'static str, mesh: &Mesh) -> Row {
    let opts = sw::EncodeOptions::default();
    let (encode, enc) = best_of(|| sw::compress(mesh, &opts).expect("compress"));
    let stats = enc.stats.clone();
    let n = stats.triangles;

    let (decode_conn, tris) = best_of(|| decode_connectivity(&enc.bytes, n));
    assert_eq!(tris.len(), n, "{name}: connectivity decode");
    let (decode_full, full) = best_of(|| sw::decode_all(&enc.bytes).expect("decode_all"));
    assert_eq!(full.mesh.triangles.len(), n, "{name}: full decode");
    assert_eq!(full.mesh.positions.len(), stats.vertices, "{name}: full decode");

    // meshopt on the same (non-degenerate) triangles.
    let flat: Vec<u32> =
        mesh.triangles.iter().filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]).flatten().copied().collect();
    assert_eq!(flat.len(), 3 * n, "{name}: meshopt sees the same triangles");
    let nv = mesh.positions.len();
    let meshopt_raw_bytes = meshopt::encode_index_buffer(&flat, nv).unwrap().len();
    let mut idx = meshopt::optimize_vertex_cache(&flat, nv);
    let meshopt_vcache_bytes = meshopt::encode_index_buffer(&idx, nv).unwrap().len();
    let mut pos: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
    let used = meshopt::optimize_vertex_fetch_in_place(&mut idx, &mut pos);
    let packed = meshopt::encode_index_buffer(&idx, used).unwrap();
    let (meshopt_decode, back) =
        best_of(|| meshopt::decode_index_buffer::<u32>(&packed, idx.len()).expect("meshopt decode"));
    assert!(back.chunks(3).map(canonical).eq(idx.chunks(3).map(canonical)), "{name}: meshopt round trip");

    Row {
        name,
        stream_bytes: enc.bytes.len(),
        stats,
        encode,
        decode_conn,
        decode_full,
        meshopt_bytes: packed.len(),
        meshopt_decode,
        meshopt_raw_bytes,
        meshopt_vcache_bytes,
        meshopt_deflate_bytes: deflated_len(&packed),
    }
}

fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info
        .lines()
        .find_map(|l| l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, m)| m.trim()))
        .unwrap_or("unknown CPU")
        .to_owned();
    let logical = info.lines().filter(|l| l.starts_with("processor")).count();
    let avail = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0);
    format!("{model}, {logical} logical CPUs in /proc/cpuinfo, {avail} available to this process")
}

fn bpt(bytes: usize, tris: usize) -> f64 {
    bytes as f64 * 8.0 / tris as f64
}

fn main() {
    println!("# BFT codec figures\n");
    println!("- machine: {}", machine());
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("- load average at start: {}", load.split_whitespace().take(3).collect::<Vec<_>>().join(" "));
    }
    println!("- command: `cargo run --release -p cde-sw --example codec_figures`");
    println!("- times: best of {RUNS} runs each (std::time::Instant), single thread");
    println!(
        "- meshopt: `meshopt` crate 0.4 (meshoptimizer 0.22) index codec, run on the index buffer after \
         `optimize_vertex_cache` + `optimize_vertex_fetch`, as its authors recommend\n"
    );

    if sw::corpus::meshes_or_skip("examples/codec_figures").is_none() {
        return;
    }
    let mut rows = Vec::new();
    for (name, rel) in MESHES {
        let path = match sw::corpus::mesh_path(rel) {
            Ok(p) => p,
            Err(why) => {
                eprintln!("codec_figures: skipping {name}: {why}");
                continue;
            }
        };
        let loaded = sw::io::read_mesh_file(&path).unwrap_or_else(|e| panic!("{e}"));
        eprintln!("codec_figures: measuring {name} ...");
        rows.push(measure(name, &loaded.mesh));
    }
    if rows.is_empty() {
        return;
    }

    println!("## Compression and throughput\n");
    println!(
        "| mesh | triangles | vertices | BFT bits/tri | stream bytes | max frontier | components | \
         encode M tri/s | decode (connectivity) M tri/s | decode (full) M tri/s | \
         meshopt bits/tri | meshopt decode M tri/s |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        let s = &r.stats;
        let n = s.triangles;
        println!(
            "| {} | {} | {} | {:.3} | {} | {} | {} | {:.2} | {:.1} | {:.1} | {:.3} | {:.1} |",
            r.name,
            n,
            s.vertices,
            s.bits_per_triangle(),
            r.stream_bytes,
            s.max_frontier,
            s.components,
            mtri_per_s(n, r.encode),
            mtri_per_s(n, r.decode_conn),
            mtri_per_s(n, r.decode_full),
            bpt(r.meshopt_bytes, n),
            mtri_per_s(n, r.meshopt_decode),
        );
    }
    println!();
    for r in &rows {
        let s = &r.stats;
        if s.degenerate_dropped + s.unreferenced_dropped > 0 {
            println!(
                "- {}: input {} triangles / {} vertices; {} faces with a repeated vertex and {} unreferenced \
                 vertices dropped (from both codecs' input)",
                r.name, s.input_triangles, s.input_vertices, s.degenerate_dropped, s.unreferenced_dropped
            );
        }
    }
    println!(
        "- BFT bits/tri counts the command stream only; stream bytes is the whole stream (header, 16-bit \
         quantized vertex array, commands, CRC).\n"
    );

    println!("## meshopt index codec variants (bits/triangle)\n");
    println!("| mesh | as loaded | vertex cache | vertex cache + fetch | vertex cache + fetch, then deflate |");
    println!("|---|---:|---:|---:|---:|");
    for r in &rows {
        let n = r.stats.triangles;
        println!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r.name,
            bpt(r.meshopt_raw_bytes, n),
            bpt(r.meshopt_vcache_bytes, n),
            bpt(r.meshopt_bytes, n),
            bpt(r.meshopt_deflate_bytes, n),
        );
    }
    println!();

    println!("## Command histogram (count and share of all commands)\n");
    print!("| opcode |");
    for r in &rows {
        print!(" {} |", r.name);
    }
    println!();
    print!("|---|");
    for _ in &rows {
        print!("---:|");
    }
    println!();
    for op in Opcode::ALL {
        print!("| {} |", op.name());
        for r in &rows {
            let c = r.stats.histogram.get(&op).copied().unwrap_or(0);
            let total: u64 = r.stats.histogram.values().sum();
            print!(" {} ({:.2}%) |", c, 100.0 * c as f64 / total.max(1) as f64);
        }
        println!();
    }
    print!("| total |");
    for r in &rows {
        print!(" {} |", r.stats.histogram.values().sum::<u64>());
    }
    println!();
}
