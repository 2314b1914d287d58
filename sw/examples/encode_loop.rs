//! `encode_loop MESH [N] [VERSION]`: the mesh loaded once, then encoded N times (for profiles of the encoder alone).
#[path = "common/faults.rs"]
mod faults;
use faults::minor_faults;

fn main() {
    let path = std::env::args().nth(1).expect("mesh");
    let n: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(10);
    let version: u32 = std::env::args().nth(3).map(|s| s.parse().unwrap()).unwrap_or(sw::format::VERSION as u32);
    let m = sw::io::read_mesh_file(std::path::Path::new(&path)).unwrap().mesh;
    let opts = sw::EncodeOptions { format_version: version as _, ..Default::default() };
    let mut best = f64::INFINITY;
    let mut first = None;
    // FNV-1a of the stream, so two builds can be compared for identical output.
    let mut digest = 0u64;
    let mut first_faults = 0;
    for _ in 0..n {
        let f0 = minor_faults();
        let t = std::time::Instant::now();
        let e = sw::compress(&m, &opts).unwrap();
        let took = t.elapsed().as_secs_f64();
        best = best.min(took);
        if first.is_none() {
            first = Some(took);
            first_faults = minor_faults() - f0;
        }
        digest = e.bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3));
        std::hint::black_box(e);
    }
    println!(
        "{path}: {} triangles, first (cold) {:.1} ms ({first_faults} page faults), best of {n}: {:.1} ms, {:.0} ns/triangle, stream fnv {digest:016x}",
        m.triangles.len(),
        first.unwrap_or(0.0) * 1e3,
        best * 1e3,
        best * 1e9 / m.triangles.len() as f64
    );
}
