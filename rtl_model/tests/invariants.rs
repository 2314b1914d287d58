//! Output values against the golden decoder's, recorded as constants (this crate must not depend on
//! `sw`), and structural invariants read off the probe signals under back-pressure and memory jitter:
//! no queue or FIFO above its configured depth, the memory's outstanding count consistent with the
//! requests and responses, and every configured limit reached.

mod common;

use common::{check_golden, Pattern};
use rtl_model::crc::crc32;
use rtl_model::{signals, Config, Inputs, Model};

const FIXTURE: &[u8] = include_bytes!("data/torus_holes.bft");
const FIXTURE_SB: &[u8] = include_bytes!("data/torus_holes_sb.bft");
/// CRC-32 of the fixture's live triangles' vertex ids in order (little-endian u32s) and of its vertex
/// records ({x, y, z, colour} as little-endian u64s), from the golden decoder (`cde vectors`).
const TRIANGLES_CRC: u32 = 0xc51a_be97;
const VERTICES_CRC: u32 = 0x4d50_d7ff;

fn configs() -> Vec<(String, Config)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces/configs");
    let mut v: Vec<(String, Config)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| (p.display().to_string(), Config::from_ron(&std::fs::read_to_string(&p).unwrap()).unwrap()))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

#[test]
fn outputs_match_the_golden_record_on_every_config_and_stall_pattern() {
    for (name, cfg) in configs() {
        for stream in [FIXTURE, FIXTURE_SB] {
            for (tri, vtx, mem) in [(256, 256, 256), (90, 256, 256), (256, 60, 200), (150, 150, 100)] {
                let mut m = Model::new(&cfg, stream).unwrap();
                let mut p = Pattern(0x9e37_79b9_7f4a_7c15 ^ tri ^ (vtx << 9) ^ (mem << 18));
                let (mut tb, mut vb) = (Vec::new(), Vec::new());
                loop {
                    let inp =
                        Inputs { rst: false, tri_ready: p.bit(tri), vtx_ready: p.bit(vtx), mem_ready: p.bit(mem) };
                    let o = m.clock(inp);
                    if let Some(t) = o.tri {
                        assert!(!t.deleted);
                        for v in t.v {
                            tb.extend_from_slice(&v.to_le_bytes());
                        }
                    }
                    if let Some(r) = o.vtx {
                        let w = (r.q[0] as u64) << 48 | (r.q[1] as u64) << 32 | (r.q[2] as u64) << 16 | r.colour as u64;
                        vb.extend_from_slice(&w.to_le_bytes());
                    }
                    assert!(o.suppressed.is_none(), "the fixtures have no status bit set");
                    if o.done || o.error {
                        break;
                    }
                }
                assert!(m.done(), "{name}: {:?}", m.error());
                assert_eq!((tb.len() / 12, crc32(&tb)), (572, TRIANGLES_CRC), "{name} {tri}/{vtx}/{mem}: triangles");
                assert_eq!((vb.len() / 8, crc32(&vb)), (291, VERTICES_CRC), "{name} {tri}/{vtx}/{mem}: vertex records");
            }
        }
    }
}

#[test]
fn queues_stay_within_their_depths_and_the_memory_count_adds_up() {
    let sigs = signals();
    let idx = |n: &str| sigs.iter().position(|s| s.name == n).unwrap_or_else(|| panic!("no probe {n}"));
    let (cmdq, cfifo, vfifo, ofifo, outst, req, rsp) = (
        idx("cmdq.count"),
        idx("cfifo.count"),
        idx("vfifo.count"),
        idx("ofifo.count"),
        idx("mem.outstanding"),
        idx("mem.req_valid"),
        idx("mem.rsp_valid"),
    );
    let mut small = Config { cmd_queue: 2, cmd_fifo_words: 3, vtx_fifo_words: 3, out_fifo: 2, ..Default::default() };
    small.mem.max_outstanding = 3;
    small.mem.read_latency = 5;
    let mut cases = configs();
    cases.push(("small queues".into(), small));
    for (name, cfg) in cases {
        let mut m = Model::new(&cfg, FIXTURE).unwrap();
        let mut p = Pattern(12345);
        let mut seen = [0u64; 5];
        let mut in_flight = 0i64;
        loop {
            let inp = Inputs { rst: false, tri_ready: p.bit(100), vtx_ready: p.bit(180), mem_ready: p.bit(170) };
            let mut bad = None;
            let o = m.clock_probed(inp, &mut |c, v| {
                let checks = [
                    (v[cmdq], cfg.cmd_queue as u64, "cmdq.count"),
                    (v[cfifo], cfg.cmd_fifo_words as u64, "cfifo.count"),
                    (v[vfifo], cfg.vtx_fifo_words as u64, "vfifo.count"),
                    (v[ofifo], cfg.out_fifo as u64, "ofifo.count"),
                    (v[outst], cfg.mem.max_outstanding as u64, "mem.outstanding"),
                ];
                for (k, &(x, cap, n)) in checks.iter().enumerate() {
                    seen[k] = seen[k].max(x);
                    if x > cap && bad.is_none() {
                        bad = Some(format!("cycle {}: {n} = {x} above its depth {cap}", c.0));
                    }
                }
                // The outstanding count is the requests issued before this cycle minus the responses.
                if v[outst] as i64 != in_flight && bad.is_none() {
                    bad = Some(format!(
                        "cycle {}: mem.outstanding = {}, requests - responses = {in_flight}",
                        c.0, v[outst]
                    ));
                }
                in_flight += v[req] as i64 - v[rsp] as i64;
            });
            assert!(bad.is_none(), "{name}: {}", bad.unwrap());
            if o.done || o.error {
                break;
            }
        }
        assert!(m.done(), "{name}: {:?}", m.error());
        // The limits are reached, so the checks above were not vacuous.
        assert_eq!(seen[0], cfg.cmd_queue as u64, "{name}: command queue never full");
        assert!(seen[4] > 1, "{name}: never more than one request in flight");
        if name == "small queues" {
            assert_eq!(seen[1], cfg.cmd_fifo_words as u64, "{name}: command FIFO never full");
            assert_eq!(seen[3], cfg.out_fifo as u64, "{name}: output FIFO never full");
            assert_eq!(seen[4], cfg.mem.max_outstanding as u64, "{name}: outstanding limit never reached");
        }
    }
}

/// Every performance counter, cycles included, of the fixtures on every config under three stimulus
/// patterns, against the golden record `tests/data/fixture_perf.ron` (text, reviewed in diffs). The
/// timing is the model's specification (docs/rtl.md); a change to it must be re-blessed on purpose:
/// `CDE_BLESS=1 cargo test -p rtl_model --test invariants`.
#[test]
fn counters_match_the_golden_record() {
    let mut text = String::from("// Generated by rtl_model/tests/invariants.rs (counters_match_the_golden_record); re-bless with CDE_BLESS=1.\n[\n");
    for (name, cfg) in configs() {
        let short = std::path::Path::new(&name).file_stem().unwrap().to_string_lossy().into_owned();
        for (fi, stream) in [FIXTURE, FIXTURE_SB].into_iter().enumerate() {
            for (tri, vtx, mem) in [(256, 256, 256), (100, 180, 170), (200, 60, 90)] {
                let mut m = Model::new(&cfg, stream).unwrap();
                let mut p = Pattern(0x5eed ^ tri ^ (vtx << 9) ^ (mem << 18));
                loop {
                    let o = m.clock(Inputs {
                        rst: false,
                        tri_ready: p.bit(tri),
                        vtx_ready: p.bit(vtx),
                        mem_ready: p.bit(mem),
                    });
                    if o.done || o.error {
                        break;
                    }
                }
                let perf = ron::to_string(m.perf()).unwrap();
                text.push_str(&format!("    (\"{short}\", {fi}, ({tri}, {vtx}, {mem}), {perf}),\n"));
            }
        }
    }
    text.push_str("]\n");
    check_golden("fixture_perf.ron", &text, "counters differ");
}
