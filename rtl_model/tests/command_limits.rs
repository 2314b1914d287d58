//! Whole streams and commands at their limits (docs/results-recorded.md, "Mutation testing of the cycle
//! model"): isolated vertices, `max_frontier` exactly reached and one short (also at the RAM depth),
//! CLOSE and OLD on the smallest frontiers, REF at the edges of its canonical range and of the gamma
//! code, OLD ids and START corners at the edges of the vertex array, the integrity error's detail; and
//! the small pure functions of the public types.

use rtl_model::stream::{build, RefForm, Spec, C};
use rtl_model::types::HeaderCheck;
use rtl_model::{Config, ErrorCode, Inputs, Model};

/// Runs a stream to the end with everything ready; the error code, if any.
fn outcome(cfg: &Config, s: &[u8]) -> Result<u64, (ErrorCode, u64)> {
    let mut m = Model::new(cfg, s).unwrap();
    for _ in 0..200_000 {
        let o = m.clock(Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: true });
        if o.done {
            return Ok(m.perf().triangles);
        }
        if o.error {
            let e = m.error().unwrap();
            return Err((e.code, e.detail));
        }
    }
    panic!("no end");
}

#[test]
fn whole_streams_at_the_limits() {
    let cfg = Config::default();
    // Every vertex isolated: END alone; the records are still delivered.
    let mut spec = Spec::plain(5);
    spec.isolated = 5;
    let s = build(&spec, &[C::End]);
    let mut m = Model::new(&cfg, &s).unwrap();
    let r = m.run(|_| (true, true), true);
    assert!(r.done, "{:?}", r.error);
    assert_eq!((r.perf.vertices, r.perf.triangles, r.perf.commands), (5, 0, 1));
    // One isolated vertex more than there are: rejected at the header.
    spec.isolated = 6;
    let s = build(&spec, &[C::End]);
    assert_eq!(outcome(&cfg, &s), Err((ErrorCode::HeaderInvalid, HeaderCheck::Isolated as u64)));

    // A frontier reaching exactly the header's max_frontier decodes; one entry less overflows at the
    // NEW that reaches it. The seed alone needs 3.
    let cmds = [C::start(), C::new(), C::new(), C::Null, C::Null, C::Null, C::Null, C::Null, C::End];
    for (mf, want) in [(5u32, Ok(3)), (6, Ok(3)), (4, Err((ErrorCode::FrontierOverflow, (5 << 32) | 4)))] {
        let mut spec = Spec::plain(5);
        spec.max_frontier = Some(mf);
        assert_eq!(outcome(&cfg, &build(&spec, &cmds)), want, "max_frontier {mf}");
    }
    let seed = [C::start(), C::Null, C::Null, C::Null, C::End];
    for (mf, want) in [(3u32, Ok(1)), (2, Err((ErrorCode::FrontierOverflow, (3 << 32) | 2)))] {
        let mut spec = Spec::plain(3);
        spec.max_frontier = Some(mf);
        assert_eq!(outcome(&cfg, &build(&spec, &seed)), want, "max_frontier {mf}");
    }
    // max_frontier equal to the RAM depth (small_frontier: 512) decodes; 513 overflows at the header.
    let mut small = Config::default();
    small.frontier.depth = 512;
    small.frontier.head_window = 8;
    small.frontier.tail_buffer = 8;
    small.frontier.tail_keep = 2;
    small.frontier.max_skip = 2;
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 509));
    cmds.extend(std::iter::repeat_n(C::Null, 512));
    cmds.push(C::End);
    let spec = Spec::plain(512);
    assert_eq!(outcome(&small, &build(&spec, &cmds)), Ok(510));
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 510));
    cmds.extend(std::iter::repeat_n(C::Null, 513));
    cmds.push(C::End);
    assert_eq!(
        outcome(&small, &build(&Spec::plain(513), &cmds)),
        Err((ErrorCode::FrontierOverflow, (513 << 32) | 512))
    );
    // A REF at the exact edge of the canonical range (d = n/2, and -(n - n/2 - 1)), far in the RAM.
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 97)); // n = 100
    cmds.push(C::rf(50));
    cmds.push(C::rf(-49)); // n = 101: k = 52 > 50
    cmds.extend(std::iter::repeat_n(C::Null, 102));
    cmds.push(C::End);
    assert_eq!(outcome(&cfg, &build(&Spec::plain(100), &cmds)), Ok(100));
    for (i, d) in [(98, 51i64), (99, -51)] {
        let mut c = cmds.clone();
        c[i] = C::Ref { d, kr: false, kl: false, st: false, form: RefForm::General };
        let e = outcome(&cfg, &build(&Spec::plain(100), &c));
        assert_eq!(e, Err((ErrorCode::RefOutOfRange, d as u64)), "d {d}");
    }
}

#[test]
fn closes_and_old_at_their_limits() {
    let cfg = Config::default();
    // CLOSE_RIGHT and CLOSE_LEFT on exactly three entries are fine; on two they underflow.
    for c in [C::cr(), C::cl()] {
        let s = build(&Spec::plain(3), &[C::start(), c, C::Null, C::Null, C::End]);
        assert_eq!(outcome(&cfg, &s), Ok(2), "{c:?}");
        let s = build(&Spec::plain(3), &[C::start(), C::cr(), c, C::End]);
        assert_eq!(outcome(&cfg, &s), Err((ErrorCode::FrontierUnderflow, 2)), "{c:?}");
    }
    // OLD on a frontier well below its limit (with max_frontier 3 the first component's NEW already
    // overflows; OLD itself at the limit: `old_growing_past_the_limit_fails_at_the_old`).
    let mut cmds = vec![C::start(), C::new(), C::cl(), C::cb()];
    cmds.push(C::Start { corners: [Some(0), Some(1), None], st: false });
    cmds.push(C::Old { id: 2, st: false });
    cmds.extend(std::iter::repeat_n(C::Null, 4));
    cmds.push(C::End);
    for (mf, want) in [(Some(10), Ok(6)), (None, Ok(6)), (Some(3), Err((ErrorCode::FrontierOverflow, (4 << 32) | 3)))] {
        let mut spec = Spec::plain(5);
        spec.max_frontier = mf;
        assert_eq!(outcome(&cfg, &build(&spec, &cmds)), want, "max_frontier {mf:?}");
    }
}

#[test]
fn ref_growing_to_the_limit() {
    // START then REF -1: four entries; max_frontier 4 decodes, 3 overflows at the REF.
    let cfg = Config::default();
    let cmds = [C::start(), C::rf(-1), C::Null, C::Null, C::Null, C::Null, C::End];
    for (mf, want) in [(4u32, Ok(2)), (3, Err((ErrorCode::FrontierOverflow, (4 << 32) | 3)))] {
        let mut spec = Spec::plain(3);
        spec.max_frontier = Some(mf);
        assert_eq!(outcome(&cfg, &build(&spec, &cmds)), want, "max_frontier {mf}");
    }
}

#[test]
fn ref_magnitude_at_the_gamma_limit() {
    // General-form REF magnitudes: 2^31 is a code (out of range here), 2^31 + 1 is malformed.
    let cfg = Config::default();
    for (d, want) in [
        (-(1i64 << 31), ErrorCode::RefOutOfRange),
        (-(1i64 << 31) - 1, ErrorCode::MalformedCode),
        (1 << 31 | 2, ErrorCode::MalformedCode),
    ] {
        let cmds = [
            C::start(),
            C::Ref { d, kr: false, kl: false, st: false, form: RefForm::General },
            C::Null,
            C::Null,
            C::Null,
            C::Null,
            C::End,
        ];
        let e = outcome(&cfg, &build(&Spec::plain(3), &cmds)).unwrap_err();
        assert_eq!(e.0, want, "d {d}");
        if want == ErrorCode::MalformedCode {
            assert_eq!(e.1, (1u64 << 31) + 1, "d {d}");
        }
    }
}

#[test]
fn small_pure_functions() {
    use rtl_model::{Cycle, ErrorInfo, Op, Perf};
    assert_eq!(Perf::default().commands_per_cycle(), 0.0);
    let p = Perf { cycles: 8, commands: 2, ..Default::default() };
    assert_eq!(p.commands_per_cycle(), 0.25);
    assert_eq!(Cycle(1234).to_string(), "1234");
    let e = ErrorInfo { code: ErrorCode::RefOutOfRange, cycle: Cycle(77), command: 5, bit: 123, detail: 0x2a };
    let shown = e.to_string();
    assert!(
        shown.starts_with("error ref_out_of_range (code 5) at cycle 77, command 5, bit 123, detail 0x2a"),
        "{shown}"
    );
    let names = [
        Op::New,
        Op::CloseRight,
        Op::CloseLeft,
        Op::Ref,
        Op::Null,
        Op::Old,
        Op::CloseBoth,
        Op::Start,
        Op::End,
        Op::Fault,
    ]
    .map(Op::name);
    assert_eq!(
        names,
        ["NEW", "CLOSE_RIGHT", "CLOSE_LEFT", "REF", "NULL", "OLD", "CLOSE_BOTH", "START", "END", "FAULT"]
    );
    for (t, v, mm) in [(true, false, false), (false, true, false), (false, false, true), (true, true, true)] {
        let i = Inputs::from((t, v, mm));
        assert_eq!((i.rst, i.tri_ready, i.vtx_ready, i.mem_ready), (false, t, v, mm));
    }
    // The two-port form leaves the memory always ready.
    for (t, v) in [(true, false), (false, true), (false, false)] {
        let i = Inputs::from((t, v));
        assert_eq!((i.rst, i.tri_ready, i.vtx_ready, i.mem_ready), (false, t, v, true));
    }
}

#[test]
fn old_may_name_an_isolated_vertex_but_not_one_past_the_array() {
    let cfg = Config::default();
    // Six records, the last two isolated: the traversal introduces 0..4, OLD may name 4 or 5.
    let mut spec = Spec::plain(6);
    spec.isolated = 2;
    let with_old = |id: u32| {
        let mut cmds = vec![C::start(), C::new(), C::cl(), C::cb()];
        cmds.push(C::Start { corners: [Some(0), Some(1), Some(2)], st: false });
        cmds.push(C::Old { id, st: false });
        cmds.extend(std::iter::repeat_n(C::Null, 4));
        cmds.push(C::End);
        build(&spec, &cmds)
    };
    for id in [3, 4, 5] {
        assert!(outcome(&cfg, &with_old(id)).is_ok(), "OLD {id}: {:?}", outcome(&cfg, &with_old(id)));
    }
    assert_eq!(outcome(&cfg, &with_old(6)), Err((ErrorCode::VertexRange, 6)));
}

#[test]
fn a_start_corner_must_be_an_introduced_or_isolated_vertex() {
    // After the tetrahedron (vertices 0..3 introduced), an appended START may name 0..3 and the
    // isolated 4, not 5 = vertex_count.
    let cfg = Config::default();
    let mut spec = Spec::plain(5);
    spec.isolated = 1;
    let with_corner = |id: u32| {
        let mut cmds = vec![C::start(), C::new(), C::cl(), C::cb()];
        cmds.push(C::Start { corners: [Some(0), Some(1), Some(id)], st: false });
        cmds.extend([C::Null, C::Null, C::Null, C::End]);
        build(&spec, &cmds)
    };
    assert_eq!(outcome(&cfg, &with_corner(3)), Ok(5));
    assert_eq!(outcome(&cfg, &with_corner(4)), Ok(5));
    assert_eq!(outcome(&cfg, &with_corner(5)), Err((ErrorCode::VertexRange, 5)));
    // Without isolated vertices, 4 is the next vertex the traversal would introduce: not yet a corner.
    spec.isolated = 0;
    let s = build(
        &spec,
        &[C::start(), C::new(), C::cl(), C::cb(), C::Start { corners: [Some(0), Some(1), Some(4)], st: false }],
    );
    assert_eq!(outcome(&cfg, &s), Err((ErrorCode::VertexRange, 4)));
}

#[test]
fn a_stale_crc_reports_the_computed_and_the_stored_value() {
    // docs/rtl.md section 5: `integrity`, detail computed << 32 | stored.
    let cfg = Config::default();
    let mut s = build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End]);
    let n = s.len();
    let computed = rtl_model::crc::crc32(&s[..n - 4]);
    s[n - 1] ^= 0x5a;
    let stored = u32::from_le_bytes(s[n - 4..].try_into().unwrap());
    assert_ne!(computed, stored);
    assert_eq!(outcome(&cfg, &s), Err((ErrorCode::Integrity, ((computed as u64) << 32) | stored as u64)));
}

#[test]
fn old_growing_past_the_limit_fails_at_the_old() {
    // START fills a 3-entry frontier; the OLD after it would make four: with max_frontier 3 the OLD
    // (command 1) is the one that overflows, with the length it would have had.
    let cfg = Config::default();
    let cmds = [C::start(), C::Old { id: 0, st: false }, C::Null, C::Null, C::Null, C::Null, C::End];
    let mut spec = Spec::plain(3);
    spec.max_frontier = Some(3);
    let s = build(&spec, &cmds);
    assert_eq!(outcome(&cfg, &s), Err((ErrorCode::FrontierOverflow, (4 << 32) | 3)));
    let mut m = Model::new(&cfg, &s).unwrap();
    while !m.clock(Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: true }).error {}
    assert_eq!(m.error().unwrap().command, 1, "the OLD overflows");
    spec.max_frontier = Some(4);
    assert!(outcome(&cfg, &build(&spec, &cmds)).is_ok(), "{:?}", outcome(&cfg, &build(&spec, &cmds)));
}

#[test]
fn ref_k_never_names_the_current_edge_or_past_the_tail() {
    // d = 0 would be F[n] (no gamma code gives it; ref_k refuses it anyway); d = -1 is the tail F[n-1].
    for n in 2..12u64 {
        assert_eq!(rtl_model::frontier::ref_k(0, n), None, "n {n}");
        assert_eq!(rtl_model::frontier::ref_k(-1, n), (n >= 3).then_some(n - 1), "n {n}");
        assert_eq!(rtl_model::frontier::ref_k(n as i64, n), None, "n {n}");
    }
}
