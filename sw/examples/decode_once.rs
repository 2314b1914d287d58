//! Decodes a stream file N times with the step loop (for profilers).
fn main() {
    let path = std::env::args().nth(1).expect("mesh");
    let reps: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(1);
    let m = sw::io::read_mesh_file(std::path::Path::new(&path)).unwrap().mesh;
    let enc = sw::compress(&m, &Default::default()).unwrap();
    std::fs::write("/tmp/prof.bft", &enc.bytes).unwrap();
    let bytes = std::fs::read("/tmp/prof.bft").unwrap();
    let mut n = 0u64;
    for _ in 0..reps {
        let mut d = sw::Decoder::new(&bytes).unwrap();
        let mut out = Vec::with_capacity(d.header().triangle_count as usize);
        loop {
            match d.step().unwrap() {
                sw::Event::Triangle { v, .. } => out.push(v),
                sw::Event::Finished => break,
                _ => {}
            }
        }
        n += out.len() as u64;
    }
    println!("{n}");
}
