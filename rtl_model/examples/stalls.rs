//! `cargo run --release -p rtl_model --example stalls -- STREAM.bft [CAUSE]`: the cycles in which the
//! execute stage stalled with the given cause (1 input, 2 output, 3 hazard, 4 implicit, 5 other, 6
//! vertex), with a few signals, to see where a stall comes from.
use rtl_model::{signals, Config, Inputs, Model};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let bytes = std::fs::read(&a[1]).expect("read");
    let cause: u64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let sigs = signals();
    let names = [
        "fc.stall_cause",
        "ofifo.count",
        "out.valid",
        "out.vertex_wait",
        "asm.valid",
        "vtx.produced",
        "vfifo.count",
        "cmdq.count",
    ];
    let idx: Vec<usize> = names.iter().map(|n| sigs.iter().position(|s| s.name == *n).unwrap()).collect();
    let mut m = Model::new(&Config::default(), &bytes).unwrap();
    let mut shown = 0;
    loop {
        let o = m.clock_probed(Inputs::default(), &mut |c, v| {
            if v[idx[0]] == cause && shown < 40 {
                shown += 1;
                let s: Vec<String> = names.iter().zip(&idx).map(|(n, &i)| format!("{n}={}", v[i])).collect();
                println!("{c}: {}", s.join(" "));
            }
        });
        if o.done || o.error {
            break;
        }
    }
}
