//! Times `decode_mesh` on a stream file: the first call in the process (cold: the output's pages
//! are first touched) and the best of N more (warm), with the connectivity-only loop beside it.
//! `cargo run --release -p cde-sw --example decode_time -- STREAM.bft [N]`
use std::time::Instant;
#[path = "common/faults.rs"]
mod faults;
use faults::minor_faults;

fn main() {
    let path = std::env::args().nth(1).expect("usage: decode_time STREAM.bft [N]");
    let reps: usize = std::env::args().nth(2).map(|s| s.parse().expect("N")).unwrap_or(5);
    let bytes = std::fs::read(&path).expect("read stream");
    let f0 = minor_faults();
    let t = Instant::now();
    let d = sw::decode_mesh(&bytes).expect("decode");
    let cold = t.elapsed();
    let cold_faults = minor_faults() - f0;
    let tris = d.mesh.triangles.len();
    drop(d);
    let mut warm = f64::MAX;
    let mut conn = f64::MAX;
    for _ in 0..reps {
        let t = Instant::now();
        let d = sw::decode_mesh(&bytes).expect("decode");
        warm = warm.min(t.elapsed().as_secs_f64());
        std::hint::black_box(&d);
        let t = Instant::now();
        let mut dec = sw::Decoder::new(&bytes).expect("decode");
        let mut out = Vec::with_capacity(dec.header().triangle_count as usize);
        dec.run_with(|op, v, _| {
            if op != sw::Opcode::Null {
                out.push(v)
            }
        })
        .expect("decode");
        conn = conn.min(t.elapsed().as_secs_f64());
        std::hint::black_box(&out);
    }
    let mut count_only = f64::MAX;
    for _ in 0..reps {
        let t = Instant::now();
        let n = count_only_pass(&bytes);
        count_only = count_only.min(t.elapsed().as_secs_f64());
        std::hint::black_box(n);
    }
    println!("connectivity without the output array: best {:.1} ms", count_only * 1e3);
    println!(
        "{tris} triangles: cold {:.1} ms ({cold_faults} page faults), warm best {:.1} ms, connectivity best {:.1} ms ({:.1} M tri/s)",
        cold.as_secs_f64() * 1e3,
        warm * 1e3,
        conn * 1e3,
        tris as f64 / conn / 1e6
    );
}

/// The connectivity loop with a callback that only sums (no output array).
#[inline(never)]
fn count_only_pass(bytes: &[u8]) -> u64 {
    let mut dec = sw::Decoder::new(bytes).expect("decode");
    let mut n = 0u64;
    dec.run_with(|op, v, _| {
        n = n.wrapping_add((op != sw::Opcode::Null) as u64 + v[2] as u64);
    })
    .expect("decode");
    n
}
