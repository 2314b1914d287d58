//! Encode and decode throughput (triangles/s) of the BFT codec on the paper meshes, with the
//! `meshopt` crate's index codec (meshoptimizer's `meshopt_decodeIndexBuffer`) as the peer.
//!
//! Run with `cargo bench -p cde-sw --bench codec`. Without the real meshes the benches print why and
//! skip (under `CI=true` they panic, as `sw::corpus::meshes_or_skip` does).
//!
//! The peer is benchmarked the way its authors recommend using it: on the index buffer after
//! `optimize_vertex_cache` and then `optimize_vertex_fetch` (vertices renumbered in first-use order,
//! which the BFT stream does too). Both codecs see the same triangles: faces with a repeated vertex,
//! which the BFT compressor drops, are dropped for meshopt as well.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;
use sw::{Event, Mesh};

const MESHES: [(&str, &str); 2] =
    [("bun_zipper", "paper/bun_zipper.ply.gz"), ("dragon_vrip", "paper/dragon_vrip.ply.gz")];

/// One benchmark mesh, loaded and prepared once.
struct Case {
    name: &'static str,
    mesh: Mesh,
    /// The BFT stream of `mesh` (default options).
    stream: Vec<u8>,
    /// Triangles in the stream (degenerate faces dropped).
    triangles: u64,
    /// meshopt: the encoded index buffer and its index count.
    meshopt: Vec<u8>,
    meshopt_indices: usize,
}

/// The non-degenerate triangles of `mesh`, vertex-cache then vertex-fetch optimised for meshopt.
/// Returns the flat index buffer and the number of vertices it uses.
fn meshopt_indices(mesh: &Mesh) -> (Vec<u32>, usize) {
    let flat: Vec<u32> =
        mesh.triangles.iter().filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]).flatten().copied().collect();
    let nv = mesh.positions.len();
    let mut idx = meshopt::optimize_vertex_cache(&flat, nv);
    let mut pos: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
    let used = meshopt::optimize_vertex_fetch_in_place(&mut idx, &mut pos);
    (idx, used)
}

fn load_cases() -> Option<Vec<Case>> {
    // Skips (or panics under CI=true) when the mesh directory is missing.
    sw::corpus::meshes_or_skip("benches/codec")?;
    let mut cases = Vec::new();
    for (name, rel) in MESHES {
        let path = match sw::corpus::mesh_path(rel) {
            Ok(p) => p,
            Err(why) => {
                if std::env::var("CI").as_deref() == Ok("true") {
                    panic!("benches/codec: {why}; CI=true requires the real mesh set");
                }
                eprintln!("benches/codec: skipping {name}: {why}");
                continue;
            }
        };
        let mesh = sw::io::read_mesh_file(&path).expect("read mesh").mesh;
        let enc = sw::compress(&mesh, &sw::EncodeOptions::default()).expect("compress");
        let triangles = enc.stats.triangles as u64;
        let (idx, used) = meshopt_indices(&mesh);
        assert_eq!(idx.len() as u64, 3 * triangles, "meshopt sees the same triangles");
        let meshopt = meshopt::encode_index_buffer(&idx, used).expect("meshopt encode");
        let back: Vec<u32> = meshopt::decode_index_buffer(&meshopt, idx.len()).expect("meshopt decode");
        assert_eq!(back.len(), idx.len());
        println!(
            "{name}: {triangles} triangles; BFT connectivity {:.3} bits/triangle ({} stream bytes); \
             meshopt index codec (vcache+vfetch optimised) {:.3} bits/triangle ({} bytes)",
            enc.stats.bits_per_triangle(),
            enc.bytes.len(),
            meshopt.len() as f64 * 8.0 / triangles as f64,
            meshopt.len(),
        );
        cases.push(Case { name, mesh, stream: enc.bytes, triangles, meshopt, meshopt_indices: idx.len() });
    }
    Some(cases)
}

/// The decoder's triangle throughput: its whole-stream loop (`run_with`), collecting triangles into a
/// preallocated Vec.
fn decode_connectivity(bytes: &[u8], triangles: usize) -> Vec<[u32; 3]> {
    let mut d = sw::Decoder::new(bytes).expect("valid stream");
    let mut out = Vec::with_capacity(triangles);
    d.run_with(|op, v, _| {
        if op != sw::Opcode::Null {
            out.push(v)
        }
    })
    .expect("valid stream");
    out
}

/// The same through the per-command API (`step()`, one typed event each).
fn decode_connectivity_steps(bytes: &[u8], triangles: usize) -> Vec<[u32; 3]> {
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

fn benches(c: &mut Criterion) {
    let Some(cases) = load_cases() else { return };
    if cases.is_empty() {
        return;
    }

    let mut g = c.benchmark_group("encode");
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(4));
    for case in &cases {
        g.throughput(Throughput::Elements(case.triangles));
        let opts = sw::EncodeOptions::default();
        g.bench_function(format!("compress/{}", case.name), |b| {
            b.iter(|| black_box(sw::compress(black_box(&case.mesh), &opts).unwrap()))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("decode");
    g.sample_size(15).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(5));
    for case in &cases {
        g.throughput(Throughput::Elements(case.triangles));
        let n = case.triangles as usize;
        g.bench_function(format!("connectivity/{}", case.name), |b| {
            b.iter(|| black_box(decode_connectivity(black_box(&case.stream), n)))
        });
        g.bench_function(format!("connectivity_step/{}", case.name), |b| {
            b.iter(|| black_box(decode_connectivity_steps(black_box(&case.stream), n)))
        });
        g.bench_function(format!("full/{}", case.name), |b| {
            b.iter(|| black_box(sw::decode_all(black_box(&case.stream)).unwrap()))
        });
        g.bench_function(format!("meshopt_index/{}", case.name), |b| {
            b.iter(|| {
                let v: Vec<u32> = meshopt::decode_index_buffer(black_box(&case.meshopt), case.meshopt_indices).unwrap();
                black_box(v)
            })
        });
    }
    g.finish();
}

criterion_group!(codec, benches);
criterion_main!(codec);
