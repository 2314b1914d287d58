//! Simulation speed of the untraced model (cycles per second).
//!
//! Input: the stream at `$CDE_BENCH_STREAM` (e.g. dragon_vrip compressed with `cde compress`), else a
//! synthetic stream of tetrahedra. Run: `CDE_BENCH_STREAM=/tmp/dragon_vrip.bft cargo bench -p rtl_model`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rtl_model::{simulate, Config};

fn bench(c: &mut Criterion) {
    let (name, stream) = match std::env::var_os("CDE_BENCH_STREAM") {
        Some(p) => {
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.to_string_lossy()));
            (std::path::Path::new(&p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(), bytes)
        }
        None => ("synthetic_tetrahedra_50k".to_string(), rtl_model::stream::synthetic_tetrahedra(50_000)),
    };
    let cfg = Config::default();
    let probe = simulate(&cfg, &stream, false).expect("valid config");
    assert!(probe.done, "the bench stream must decode: {:?}", probe.error);
    let cycles = probe.perf.cycles;
    eprintln!(
        "{name}: {} cycles, {} commands, {:.3} commands/cycle",
        cycles,
        probe.perf.commands,
        probe.perf.commands_per_cycle()
    );
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    g.throughput(Throughput::Elements(cycles));
    g.bench_function(format!("{name}_untraced"), |b| {
        b.iter(|| {
            let r = simulate(&cfg, &stream, false).expect("valid config");
            assert_eq!(r.perf.cycles, cycles);
            r.perf.cycles
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
