//! Boundaries the other tests leave open (docs/results-recorded.md, "Mutation testing of the cycle
//! model"), against golden records (re-bless on purpose only:
//! `CDE_BLESS=1 cargo test -p rtl_model --test boundaries`):
//!
//! - frontiers far deeper than the head window (300+ entries against windows of 4 to 16), so that REF
//!   targets come from the RAM, dead runs are skipped through refilled entries and the tail buffer
//!   writes back under back-pressure: the triangles against an independent list-based frontier written
//!   from docs/format.md, and every cycle count and counter against `tests/data/deep_frontier_perf.ron`;
//! - the idle watchdog, on purpose: against `tests/data/watchdog_perf.ron`.
//!
//! Header fields at their limits are in `header_limits.rs`, whole streams and commands at their limits
//! in `command_limits.rs`.

mod common;

use std::collections::VecDeque;

use common::{check_golden, Pattern};
use rtl_model::crc::crc32;
use rtl_model::stream::{build, RefForm, Spec, C};
use rtl_model::{Config, ErrorCode, Inputs, Model};

// ---------------------------------------------------------------------------------------------------
// Deep frontiers

/// docs/format.md's frontier as a plain list: (vertex id, dead edge), F[0] first.
struct Frontier {
    f: VecDeque<(u32, bool)>,
    nv: u32,
    tris: Vec<[u32; 3]>,
}

impl Frontier {
    fn new() -> Frontier {
        Frontier { f: VecDeque::new(), nv: 0, tris: vec![] }
    }
    fn live(&self) -> usize {
        self.f.iter().filter(|e| !e.1).count()
    }
    fn len(&self) -> usize {
        self.f.len()
    }
    /// Applies one command (no checks: the streams below are built to be valid), then the implicit
    /// steps.
    fn exec(&mut self, c: &C) {
        let f = &mut self.f;
        match *c {
            C::Start { .. } => {
                let (a, b, w) = (self.nv, self.nv + 1, self.nv + 2);
                self.nv += 3;
                self.tris.push([a, b, w]);
                f.clear();
                f.extend([(a, false), (w, false), (b, false)]);
                return;
            }
            C::New { .. } => {
                let (a, b) = (f[0].0, f[1].0);
                let w = self.nv;
                self.nv += 1;
                self.tris.push([a, b, w]);
                f.pop_front();
                f.push_back((a, false));
                f.push_back((w, false));
            }
            C::CloseRight { .. } => {
                let (a, b, x) = (f[0].0, f[1].0, f[2].0);
                self.tris.push([a, b, x]);
                f.pop_front();
                f.pop_front();
                f.push_back((a, false));
            }
            C::CloseLeft { .. } => {
                let (a, b) = (f[0].0, f[1].0);
                let t = f.len() - 1;
                self.tris.push([a, b, f[t].0]);
                f[t].1 = false;
                f.pop_front();
            }
            C::Null => {
                let a = f.pop_front().unwrap().0;
                f.push_back((a, true));
            }
            C::Ref { d, kr, kl, .. } => {
                let n = f.len() as i64;
                let k = if d > 0 { d } else { n + d } as usize;
                let (a, b, x) = (f[0].0, f[1].0, f[k].0);
                self.tris.push([a, b, x]);
                if kr {
                    f[k].1 = true;
                }
                if kl {
                    f[k - 1].1 = true;
                }
                f.pop_front();
                f.push_back((a, kr));
                f.push_back((x, kl));
            }
            C::End => return,
            _ => unimplemented!(),
        }
        // Implicit steps: dead heads leave while a live edge exists; the first rotates to the tail
        // unless the tail is dead (then it is compacted away).
        while self.live() > 0 && self.f[0].1 {
            let e = self.f.pop_front().unwrap();
            if !self.f.back().unwrap().1 {
                self.f.push_back(e);
            }
        }
    }
}

/// A deep-frontier stream: the commands, closed with as many NULLs as there are live edges, END, and
/// the triangles the list frontier produces.
struct Case {
    name: &'static str,
    cmds: Vec<C>,
    tris: Vec<[u32; 3]>,
    vertices: u32,
    max_len: usize,
}

fn case(name: &'static str, body: &[C]) -> Case {
    let mut f = Frontier::new();
    let mut cmds = body.to_vec();
    let mut max_len = 0;
    for c in &cmds {
        f.exec(c);
        max_len = max_len.max(f.len());
    }
    while f.live() > 0 {
        cmds.push(C::Null);
        f.exec(&C::Null);
    }
    cmds.push(C::End);
    Case { name, cmds, tris: f.tris, vertices: f.nv, max_len }
}

fn r(d: i64, kr: bool, kl: bool) -> C {
    C::Ref { d, kr, kl, st: false, form: RefForm::Auto }
}

fn cases() -> Vec<Case> {
    let mut v = vec![];
    // REFs far into a 300-entry frontier, back to back and interleaved with NEWs, on both sides of the
    // window edge (16 and 8), with and without kills (killed pairs straddling window and RAM).
    let mut b = vec![C::start()];
    b.extend(std::iter::repeat_n(C::new(), 297));
    for (i, &(d, kr, kl)) in [
        (16i64, false, false),
        (17, true, false),
        (8, false, true),
        (9, true, true),
        (120, false, false),
        (121, true, true),
        (-100, false, false),
        (-140, true, false),
        (150, false, true),
        (4, false, false),
        (5, true, true),
        (-2, false, false),
        (60, true, true),
        (61, true, true),
        (62, false, false),
        (-30, true, true),
        (33, false, false),
        (34, true, false),
    ]
    .iter()
    .enumerate()
    {
        b.push(r(d, kr, kl));
        if i % 3 == 2 {
            b.push(C::new());
        }
    }
    v.push(case("deep_refs", &b));

    // Dead runs deep in the frontier: kills far out, then NULL runs, so that long runs of dead entries
    // come to the head through the RAM and the refill (rotations and compactions of RAM entries).
    let mut b = vec![C::start()];
    b.extend(std::iter::repeat_n(C::new(), 317));
    for d in [40i64, 42, 44, 46, 48, 50, 52, 54, 100, 101, 102, 103, 130, 140, 150] {
        b.push(r(d, true, true));
    }
    b.extend(std::iter::repeat_n(C::Null, 25));
    b.extend(std::iter::repeat_n(C::new(), 10));
    b.extend(std::iter::repeat_n(C::Null, 60));
    b.extend(std::iter::repeat_n(C::new(), 40));
    v.push(case("deep_dead_runs", &b));

    // Shrinking a deep frontier: CLOSE_RIGHT and CLOSE_LEFT pop the window faster than one entry a
    // cycle, so the refill from the RAM must keep up; REFs in between read from the draining RAM.
    let mut b = vec![C::start()];
    b.extend(std::iter::repeat_n(C::new(), 260));
    for i in 0..120 {
        b.push(match i % 6 {
            0 | 1 | 3 => C::cr(),
            2 => C::cl(),
            4 => r(20 + (i as i64 % 40), false, i % 12 == 4),
            _ => C::new(),
        });
    }
    v.push(case("deep_shrink", &b));
    v
}

fn configs() -> Vec<(&'static str, Config)> {
    let d = Config::default();
    let mut small = d.clone();
    small.frontier.depth = 512;
    small.frontier.head_window = 8;
    small.frontier.tail_buffer = 8;
    small.frontier.tail_keep = 2;
    small.frontier.max_skip = 2;
    let mut tiny = d.clone();
    tiny.frontier.depth = 512;
    tiny.frontier.head_window = 4;
    tiny.frontier.tail_buffer = 6;
    tiny.frontier.tail_keep = 1;
    tiny.frontier.max_skip = 1;
    tiny.cmd_queue = 2;
    tiny.cmd_fifo_words = 2;
    tiny.vtx_fifo_words = 2;
    tiny.out_fifo = 2;
    tiny.vtx_out_fifo = 2;
    tiny.mem.max_outstanding = 2;
    tiny.mem.read_latency = 3;
    let mut wide = d.clone();
    wide.frontier.head_window = 16;
    wide.frontier.tail_buffer = 6;
    wide.frontier.tail_keep = 3;
    wide.frontier.max_skip = 16;
    wide.mem.word_bytes = 2;
    wide.vertex_before_triangle = false;
    vec![("default", d), ("small_frontier", small), ("tiny", tiny), ("wide_window", wide)]
}

#[test]
fn deep_frontiers_decode_and_match_the_golden_timing() {
    let mut text = String::from(
        "// Generated by rtl_model/tests/boundaries.rs (deep_frontiers_decode_and_match_the_golden_timing);\n// re-bless on purpose with CDE_BLESS=1. (case, config, (tri, vtx, mem ready per 256), CRC-32 of the\n// (command, cycle) retire sequence, CRC-32 of the (triangle, cycle) output sequence, perf).\n[\n",
    );
    for c in cases() {
        assert!(c.max_len > 250, "{}: the frontier must be far deeper than any window", c.name);
        let s = build(&Spec::plain(c.vertices), &c.cmds);
        for (cname, cfg) in configs() {
            for (tri, vtx, mem) in [(256u64, 256u64, 256u64), (100, 180, 170), (220, 40, 256)] {
                let mut m = Model::new(&cfg, &s).unwrap();
                let mut p = Pattern(0xdee9 ^ tri ^ (vtx << 9) ^ (mem << 18));
                let (mut ret, mut out) = (Vec::new(), Vec::new());
                let mut tris = Vec::new();
                loop {
                    let cyc = m.cycle().0;
                    let o = m.clock(Inputs {
                        rst: false,
                        tri_ready: p.bit(tri),
                        vtx_ready: p.bit(vtx),
                        mem_ready: p.bit(mem),
                    });
                    if let Some((i, op)) = o.retired {
                        ret.extend_from_slice(&i.to_le_bytes());
                        ret.push(op as u8);
                        ret.extend_from_slice(&cyc.to_le_bytes());
                    }
                    if let Some(t) = o.tri {
                        tris.push(t.v);
                        for x in t.v {
                            out.extend_from_slice(&x.to_le_bytes());
                        }
                        out.extend_from_slice(&cyc.to_le_bytes());
                    }
                    if o.done || o.error {
                        break;
                    }
                    assert!(cyc < 1_000_000, "{} {cname}: no end", c.name);
                }
                assert!(m.done(), "{} {cname}: {:?}", c.name, m.error());
                assert_eq!(tris, c.tris, "{} {cname} {tri}/{vtx}/{mem}: triangles", c.name);
                let perf = m.perf();
                assert_eq!(perf.max_frontier, c.max_len as u64, "{} {cname}", c.name);
                assert_eq!(perf.vertices, c.vertices as u64, "{} {cname}", c.name);
                text.push_str(&format!(
                    "    (\"{}\", \"{cname}\", ({tri}, {vtx}, {mem}), 0x{:08x}, 0x{:08x}, {}),\n",
                    c.name,
                    crc32(&ret),
                    crc32(&out),
                    ron::to_string(perf).unwrap()
                ));
            }
        }
    }
    text.push_str("]\n");
    check_golden("deep_frontier_perf.ron", &text, "timing differs");
}

// ---------------------------------------------------------------------------------------------------
// The watchdog, on purpose

/// The environment stops one input for good at cycle `from`: the model hangs, and the idle watchdog
/// (1024 cycles) fires. The error register (cycle, command, bit, cycles charged) and every counter
/// depend on the exact cycle of the last progress, i.e. on each of the idle detector's progress terms
/// and on which cycles are charged; against the golden record `tests/data/watchdog_perf.ron`.
#[test]
fn watchdog_fires_at_the_golden_cycle_when_an_input_stops() {
    let mut text = String::from(
        "// Generated by rtl_model/tests/boundaries.rs (watchdog_fires_at_the_golden_cycle_when_an_input_stops);\n// re-bless on purpose with CDE_BLESS=1. (input stopped, from cycle, error register, perf).\n[\n",
    );
    let cfg = Config { watchdog_idle_cycles: 1024, out_fifo: 2, vtx_out_fifo: 2, ..Default::default() };
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 60));
    cmds.push(C::rf(30));
    cmds.extend(std::iter::repeat_n(C::Null, 64));
    cmds.push(C::End);
    let s = build(&Spec::plain(63), &cmds);
    for which in ["tri", "vtx", "mem", "tri+vtx"] {
        for from in [0u64, 12, 27, 29, 40, 47, 48, 49, 50, 52, 56, 64, 80, 100] {
            let mut m = Model::new(&cfg, &s).unwrap();
            loop {
                let c = m.cycle().0;
                let on = c < from;
                let inp = match which {
                    "tri" => Inputs { rst: false, tri_ready: on, vtx_ready: true, mem_ready: true },
                    "vtx" => Inputs { rst: false, tri_ready: true, vtx_ready: on, mem_ready: true },
                    "mem" => Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: on },
                    _ => Inputs { rst: false, tri_ready: on, vtx_ready: on, mem_ready: true },
                };
                let o = m.clock(inp);
                if o.done || o.error {
                    break;
                }
                assert!(c < 100_000, "{which} from {from}: no end");
            }
            let Some(e) = m.error() else {
                // The memory stopped after the whole stream was fetched.
                assert!(which == "mem" && from >= 64 && m.done(), "{which} from {from}: finished");
                text.push_str(&format!(
                    "    (\"{which}\", {from}, \"done\", {}),\n",
                    ron::to_string(m.perf()).unwrap()
                ));
                continue;
            };
            assert_eq!(e.code, ErrorCode::Watchdog, "{which} from {from}");
            let shown = e.to_string();
            assert!(shown.contains("watchdog") && shown.contains(&format!("cycle {}", e.cycle.0)), "{shown}");
            text.push_str(&format!(
                "    (\"{which}\", {from}, ({}, {}, {}, {}), {}),\n",
                e.cycle.0,
                e.command,
                e.bit,
                e.detail,
                ron::to_string(m.perf()).unwrap()
            ));
        }
    }
    text.push_str("]\n");
    check_golden("watchdog_perf.ron", &text, "watchdog timing differs");
}
