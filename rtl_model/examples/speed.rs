//! `cargo run --release -p rtl_model --example speed -- STREAM.bft [N]`: untraced simulation speed.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bytes = match args.get(1) {
        Some(p) => std::fs::read(p).expect("read stream"),
        None => rtl_model::stream::synthetic_tetrahedra(50_000),
    };
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let cfg = rtl_model::Config::default();
    let mut best = f64::MAX;
    let mut cycles = 0;
    for _ in 0..n {
        let t = std::time::Instant::now();
        let r = rtl_model::simulate(&cfg, &bytes, false).expect("config");
        best = best.min(t.elapsed().as_secs_f64());
        cycles = r.perf.cycles;
        assert!(r.done, "{:?}", r.error);
    }
    println!("{cycles} cycles in {:.1} ms: {:.2} M cycles/s", best * 1e3, cycles as f64 / best / 1e6);
}
