//! Invariants of the performance counters and the watchdog that no golden record pins down
//! (docs/results-recorded.md, "Mutation testing of the cycle model"): every cycle either retires a
//! command or is charged to exactly one stall cause; the budget before the header is the header
//! fetch's.

mod common;

use common::Pattern;
use rtl_model::stream::{build, Spec, C};
use rtl_model::{Config, Inputs, Model};

/// Streams with every command kind, deleted faces and an appended component.
fn streams() -> Vec<Vec<u8>> {
    let tetra = [C::start(), C::new(), C::cl(), C::cb(), C::End];
    let mut sb = Spec::plain(6);
    sb.status_bits = true;
    let long = [
        C::start(),
        C::New { st: true },
        C::new(),
        C::cl(),
        C::New { st: true },
        C::cl(),
        C::cl(),
        C::cb(),
        C::Start { corners: [Some(0), Some(1), Some(2)], st: false },
        C::Null,
        C::Null,
        C::Null,
        C::End,
    ];
    vec![build(&Spec::plain(4), &tetra), build(&sb, &long)]
}

fn configs() -> Vec<Config> {
    let mut narrow = Config::default();
    narrow.mem.word_bytes = 1;
    narrow.mem.read_latency = 9;
    let small = Config { cmd_queue: 2, out_fifo: 2, vtx_out_fifo: 2, ..Config::default() };
    vec![Config::default(), narrow, small]
}

#[test]
fn every_cycle_retires_a_command_or_has_one_stall_cause() {
    for cfg in configs() {
        for s in streams() {
            // Always ready, then two seeded stall patterns on the three ready inputs.
            for (seed, p) in [(1u64, 256u64), (0x9e37_79b9, 160), (0x1234_5678, 90)] {
                let mut pat = Pattern(seed);
                let mut m = Model::new(&cfg, &s).unwrap();
                let mut c = 0u64;
                loop {
                    let (tri_ready, vtx_ready, mem_ready) = (pat.bit(p), pat.bit(p), pat.bit(p));
                    let o = m.clock(Inputs { rst: false, tri_ready, vtx_ready, mem_ready });
                    c += 1;
                    assert!(!o.error, "{:?}", m.error());
                    if o.done {
                        break;
                    }
                    assert!(c < 1_000_000, "no end");
                }
                let p = m.perf();
                assert!(p.commands > 0 && p.stalls() > 0);
                assert_eq!(p.cycles, p.commands + p.stalls(), "{p:?}");
                let parts = [
                    p.stall_input_starvation,
                    p.stall_output_backpressure,
                    p.stall_frontier_hazard,
                    p.stall_implicit_step,
                    p.stall_vertex_wait,
                    p.stall_other,
                ];
                assert_eq!(p.stalls(), parts.iter().sum::<u64>());
            }
        }
    }
}

#[test]
fn before_the_header_the_budget_is_the_header_fetch() {
    // docs/rtl.md section 5: 4096 + (L + 4) (96 / W + 4) cycles until the header is checked.
    let s = &streams()[0];
    for (l, w) in [(16u32, 8u32), (1, 1), (64, 16), (7, 2), (4096, 1)] {
        let mut cfg = Config::default();
        cfg.mem.read_latency = l;
        cfg.mem.word_bytes = w;
        let mut m = Model::new(&cfg, s).unwrap();
        let want = 4096 + (l as u64 + 4) * (96 / w as u64 + 4);
        assert_eq!(m.budget(), want, "L {l} W {w}");
        // Still the fetch's budget while the header streams in; the header's after its check.
        m.clock(Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: true });
        assert_eq!(m.budget(), want, "L {l} W {w}");
        let mut c = 0;
        while !m.clock(Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: true }).done {
            c += 1;
            assert!(c < 10_000_000);
        }
        assert_ne!(m.budget(), want, "the header's budget after the check");
    }
}
