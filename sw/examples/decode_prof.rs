fn main() {
    let path = std::env::args().nth(1).expect("mesh path");
    let m = sw::io::read_mesh_file(std::path::Path::new(&path)).unwrap().mesh;
    let enc = sw::compress(&m, &Default::default()).unwrap();
    let t = std::time::Instant::now();
    let mut n = 0u64;
    for _ in 0..30 {
        let mut dec = sw::Decoder::new(&enc.bytes).unwrap();
        loop { match dec.step().unwrap() { sw::Event::Triangle{..} => n += 1, sw::Event::Finished => break, _ => {} } }
    }
    let el = t.elapsed();
    eprintln!("step loop {:.1} Mtri/s", n as f64 / el.as_secs_f64() / 1e6);
    let t = std::time::Instant::now();
    let mut n = 0u64;
    for _ in 0..10 { n += sw::decode_all(&enc.bytes).unwrap().faces.len() as u64; }
    let el = t.elapsed();
    eprintln!("decode_all {:.1} Mtri/s", n as f64 / el.as_secs_f64() / 1e6);
}
