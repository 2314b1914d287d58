//! Latency of delete-vertex applied to every STRIDE-th vertex (each undone right after), default locate
//! method (jumps): `edit_latency MESH [STRIDE] [K]` with K commands per location-map entry. STRIDE 0:
//! as many ops on random vertices (seeded), in the order `cde bench-editor` takes them.
use sw::edit::{EditOp, EditOptions, Session};
fn main() {
    let path = std::env::args().nth(1).expect("mesh");
    let stride: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(1);
    let k: usize = std::env::args().nth(3).map(|s| s.parse().unwrap()).unwrap_or(EditOptions::default().map_interval);
    let m = sw::io::read_mesh_file(std::path::Path::new(&path)).unwrap().mesh;
    let enc = sw::compress(&m, &Default::default()).unwrap();
    let mut s =
        Session::open(&enc.bytes, EditOptions { recompress_threshold: None, map_interval: k, ..Default::default() })
            .unwrap();
    let n = s.vertex_count();
    let mut lat = Vec::new();
    let c0 = s.stats.commands_decoded;
    let r0 = s.stats.resumes;
    let order: Vec<u32> = if stride == 0 {
        let mut r = sw::generate::SplitMix64(1);
        (0..n).map(|_| r.below(n as u64) as u32).collect()
    } else {
        (0..n).step_by(stride).collect()
    };
    for v in order {
        let t = std::time::Instant::now();
        let r = s.apply(&EditOp::DeleteVertex { v });
        lat.push(t.elapsed().as_secs_f64() * 1e6);
        if r.is_ok() {
            s.undo().unwrap();
        }
    }
    lat.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let q = |p: f64| lat[((lat.len() - 1) as f64 * p) as usize];
    let avg: f64 = lat.iter().sum::<f64>() / lat.len() as f64;
    println!("{path}: {} ops, avg {avg:.1} us, p50 {:.1}, p99 {:.1}, p99.9 {:.1}, max {:.1}; commands decoded per op {:.0}, windows per op {:.2}; aux bytes {}",
        lat.len(), q(0.5), q(0.99), q(0.999), lat[lat.len() - 1], (s.stats.commands_decoded - c0) as f64 / lat.len() as f64, (s.stats.resumes - r0) as f64 / lat.len() as f64, s.auxiliary_bytes());
}
