fn main() {
    let path = std::env::args().nth(1).expect("mesh path");
    let t = std::time::Instant::now();
    let m = sw::io::read_mesh_file(std::path::Path::new(&path)).unwrap().mesh;
    eprintln!("load {:?}", t.elapsed());
    let t = std::time::Instant::now();
    let enc = sw::compress(&m, &Default::default()).unwrap();
    eprintln!("encode {:?}  {:.3} b/t", t.elapsed(), enc.stats.bits_per_triangle());
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let d = sw::decode_all(&enc.bytes).unwrap();
        let el = t.elapsed();
        eprintln!("decode_all {:?} {:.1} Mtri/s", el, d.faces.len() as f64 / el.as_secs_f64() / 1e6);
        let t = std::time::Instant::now();
        let mut dec = sw::Decoder::new(&enc.bytes).unwrap();
        let mut n = 0u64;
        loop { match dec.step().unwrap() { sw::Event::Triangle{..} => n += 1, sw::Event::Finished => break, _ => {} } }
        let el = t.elapsed();
        eprintln!("step loop {:?} {:.1} Mtri/s", el, n as f64 / el.as_secs_f64() / 1e6);
    }
}
