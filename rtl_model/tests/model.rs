//! Whole-model tests: configuration files, evaluation order, reset, probes, fixtures, and malformed
//! streams (prefixes, bit flips, hostile headers) that must end in the error register.

use rtl_model::stream::{build, fix_crc, Spec, C};
use rtl_model::{signals, simulate, Config, ErrorCode, Inputs, Model, STAGES};

const FIXTURE: &[u8] = include_bytes!("data/torus_holes.bft");
const FIXTURE_SB: &[u8] = include_bytes!("data/torus_holes_sb.bft");

fn configs_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces/configs")
}

#[test]
fn default_ron_is_the_built_in_default() {
    let text = std::fs::read_to_string(configs_dir().join("default.ron")).unwrap();
    assert_eq!(Config::from_ron(&text).unwrap(), Config::default());
}

#[test]
fn every_config_file_parses_and_decodes_the_fixture() {
    for e in std::fs::read_dir(configs_dir()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ron") {
            let cfg = Config::from_ron(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let r = simulate(&cfg, FIXTURE, true).unwrap();
            assert!(r.done, "{}: {:?}", p.display(), r.error);
            assert_eq!(r.triangles.len(), 572);
        }
    }
}

#[test]
fn unknown_and_invalid_fields_are_errors() {
    let text = std::fs::read_to_string(configs_dir().join("default.ron")).unwrap();
    let unknown = text.replacen("cmd_queue: 4,", "cmd_queue: 4, turbo: true,", 1);
    assert!(matches!(Config::from_ron(&unknown), Err(rtl_model::ConfigError::Parse(_))));
    let nested = text.replacen("max_skip: 4,", "max_skip: 4, ports: 3,", 1);
    assert!(Config::from_ron(&nested).is_err());
    let missing = text.replacen("cmd_queue: 4,", "", 1);
    assert!(Config::from_ron(&missing).is_err());
    for (from, to) in [
        ("depth: 4096", "depth: 3000"),
        ("word_bytes: 8", "word_bytes: 3"),
        ("read_latency: 16", "read_latency: 0"),
        ("tail_keep: 4", "tail_keep: 14"),
        ("head_window: 16", "head_window: 2"),
    ] {
        let bad = text.replacen(from, to, 1);
        assert!(matches!(Config::from_ron(&bad), Err(rtl_model::ConfigError::Invalid { .. })), "{to}");
    }
    let round = Config::from_ron(&Config::default().to_ron()).unwrap();
    assert_eq!(round, Config::default());
}

/// A fingerprint of the model's visible state after a cycle.
fn fingerprint(m: &Model, o: &rtl_model::Outputs) -> String {
    format!("{:?} {:?} {:?}", o, m.perf(), m.error())
}

#[test]
fn stage_evaluation_order_does_not_matter() {
    let n = STAGES.len();
    let forward: Vec<usize> = (0..n).collect();
    let reverse: Vec<usize> = (0..n).rev().collect();
    let mut shuffled: Vec<usize> = (0..n).collect();
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for i in (1..n).rev() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        shuffled.swap(i, (x % (i as u64 + 1)) as usize);
    }
    for stream in [FIXTURE, FIXTURE_SB] {
        let mut models: Vec<Model> = (0..4).map(|_| Model::new(&Config::default(), stream).unwrap()).collect();
        let orders = [(&forward, &forward), (&reverse, &reverse), (&shuffled, &reverse), (&reverse, &shuffled)];
        let mut cycles = 0;
        loop {
            // Back-pressure on some cycles so that every path gets exercised.
            let ready = cycles % 7 != 3 && cycles % 11 != 5;
            let inp = Inputs { rst: false, tri_ready: ready, vtx_ready: cycles % 5 != 1, mem_ready: true };
            let reference = models[0].clock(inp);
            let want = fingerprint(&models[0], &reference);
            for (m, (a, b)) in models[1..].iter_mut().zip(&orders[1..]) {
                let o = m.clock_in_order(inp, a, b);
                assert_eq!(fingerprint(m, &o), want, "cycle {cycles}");
            }
            // The fixed order of clock() against clock_in_order() in the same fixed order, too.
            cycles += 1;
            if reference.done || reference.error {
                assert!(reference.done);
                break;
            }
            assert!(cycles < 100_000);
        }
        let mut m = Model::new(&Config::default(), stream).unwrap();
        let mut c = 0;
        loop {
            let o = m.clock_in_order(Inputs::default(), &forward, &forward);
            c += 1;
            if o.done {
                break;
            }
        }
        assert_eq!(m.perf().cycles, simulate(&Config::default(), stream, false).unwrap().perf.cycles);
        assert!(c > 0);
    }
}

#[test]
fn synchronous_reset_restarts_the_run() {
    let fresh = simulate(&Config::default(), FIXTURE, true).unwrap();
    let mut m = Model::new(&Config::default(), FIXTURE).unwrap();
    for _ in 0..300 {
        m.clock(Inputs::default());
    }
    assert!(m.perf().commands > 0);
    m.clock(Inputs { rst: true, ..Inputs::default() });
    assert_eq!(m.cycle().0, 0);
    assert_eq!(m.perf().commands, 0);
    let again = m.run(|_| (true, true), true);
    assert_eq!(again.triangles, fresh.triangles);
    assert_eq!(again.perf, fresh.perf);
}

#[test]
fn probe_signals_are_named_sized_and_sampled() {
    let sigs = signals();
    assert!(sigs.len() > 80);
    let mut names: Vec<&str> = sigs.iter().map(|s| s.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), sigs.len(), "unique names");
    for s in sigs {
        assert!((1..=64).contains(&s.width), "{}", s.name);
        assert!(s.name.contains('.') && !s.name.contains(' '), "{}", s.name);
    }
    for want in [
        "fetch.cmd_addr",
        "frontier.head",
        "frontier.f0",
        "out.tri_v0",
        "out.valid",
        "out.ready",
        "fram.b0.rd_addr",
        "err.code",
        "dec.opcode",
        "vtx.x",
    ] {
        assert!(names.contains(&want), "{want}");
    }
    let mut m = Model::new(&Config::default(), FIXTURE).unwrap();
    let mut samples = 0;
    let mut saw_retire = false;
    let retire = sigs.iter().position(|s| s.name == "fc.retire").unwrap();
    loop {
        let o = m.clock_probed(Inputs::default(), &mut |c, vals| {
            assert_eq!(vals.len(), sigs.len());
            assert_eq!(vals[0], c.0);
            for (v, s) in vals.iter().zip(sigs) {
                assert!(s.width == 64 || *v < 1u64 << s.width, "{} = {v}", s.name);
            }
            saw_retire |= vals[retire] == 1;
            samples += 1;
        });
        if o.done || o.error {
            assert!(o.done);
            break;
        }
    }
    assert!(saw_retire);
    assert_eq!(samples as u64, m.perf().cycles);
    // Probing does not change the run.
    assert_eq!(*m.perf(), simulate(&Config::default(), FIXTURE, false).unwrap().perf);
}

#[test]
fn fixtures_decode_with_the_header_counts() {
    for (s, deleted) in [(FIXTURE, false), (FIXTURE_SB, false)] {
        let r = simulate(&Config::default(), s, true).unwrap();
        assert!(r.done);
        let tri = u32::from_le_bytes(s[68..72].try_into().unwrap()) as usize;
        let cmds = u32::from_le_bytes(s[72..76].try_into().unwrap()) as u64;
        let vc = u32::from_le_bytes(s[64..68].try_into().unwrap()) as usize;
        assert_eq!(r.triangles.len() + r.suppressed.len(), tri);
        assert_eq!(r.suppressed.is_empty(), !deleted);
        assert_eq!(r.perf.commands, cmds);
        assert_eq!(r.vertices.len(), vc);
        assert!(r.vertices.iter().enumerate().all(|(i, v)| v.index as usize == i));
        assert_eq!(r.perf.cycles, r.perf.commands + r.perf.stalls());
    }
}

/// Runs a (possibly broken) stream to the end; panics only if the model hangs.
fn end_state(cfg: &Config, s: &[u8]) -> (bool, Option<rtl_model::ErrorInfo>, u64) {
    let mut m = Model::new(cfg, s).unwrap();
    let r = m.run(|_| (true, true), false);
    assert!(r.done != r.error.is_some());
    (r.done, r.error, r.perf.cycles)
}

#[test]
fn every_prefix_is_an_error() {
    let cfg = Config::default();
    for len in 0..FIXTURE.len() {
        let (done, err, _) = end_state(&cfg, &FIXTURE[..len]);
        assert!(!done, "prefix {len}");
        let code = err.unwrap().code;
        // A short file fails the length check (header invalid).
        assert_eq!(code, ErrorCode::HeaderInvalid, "prefix {len}");
    }
}

#[test]
fn truncated_command_streams_with_consistent_headers() {
    // Cut the command stream and fix the header (command_bits) and the CRC: the decoder runs out of bits.
    let cfg = Config::default();
    let s = FIXTURE;
    let cbits = u64::from_le_bytes(s[88..96].try_into().unwrap());
    let cmd_off = s.len() - 4 - cbits.div_ceil(8) as usize;
    for keep in [0u64, 1, 7, 8, 9, 100, cbits / 2, cbits - 9, cbits - 1] {
        let mut t = s[..cmd_off + keep.div_ceil(8) as usize].to_vec();
        t[88..96].copy_from_slice(&keep.to_le_bytes());
        t.extend_from_slice(&[0; 4]);
        fix_crc(&mut t);
        let (done, err, _) = end_state(&cfg, &t);
        assert!(!done);
        let e = err.unwrap();
        assert!(matches!(e.code, ErrorCode::Truncated | ErrorCode::HeaderInvalid), "{keep}: {e}");
    }
}

#[test]
fn bit_flips_end_in_the_error_register() {
    let cfg = Config::default();
    let mut x = 12345u64;
    let mut rnd = |n: u64| {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 33) % n
    };
    let mut errors = 0;
    for base in [FIXTURE, FIXTURE_SB] {
        for i in 0..400 {
            let mut t = base.to_vec();
            let bit = rnd(t.len() as u64 * 8);
            t[(bit / 8) as usize] ^= 0x80 >> (bit % 8);
            if i % 2 == 0 {
                fix_crc(&mut t); // reach the command checks
            }
            let (done, err, cycles) = end_state(&cfg, &t);
            if let Some(e) = err {
                errors += 1;
                assert!(e.code != ErrorCode::Watchdog, "{e}");
                if i % 2 == 1 && bit < (t.len() as u64 - 4) * 8 && e.code == ErrorCode::Integrity {
                    assert!(e.cycle.0 + 1 == cycles);
                }
            } else {
                // Flips in the vertex array (or a status bit) leave a valid stream when the CRC is fixed.
                assert!(done && i % 2 == 0);
            }
        }
    }
    assert!(errors > 400);
}

#[test]
fn hostile_headers_never_panic() {
    let cfg = Config::default();
    let mut x = 99u64;
    let mut rnd = |n: u64| {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 33) % n
    };
    // Field-sized extremes.
    let fields: [(usize, usize); 8] = [(64, 4), (68, 4), (72, 4), (76, 4), (80, 4), (84, 4), (88, 8), (8, 1)];
    for i in 0..2000 {
        let mut t = FIXTURE.to_vec();
        let (off, w) = fields[rnd(fields.len() as u64) as usize];
        let v: u64 = match rnd(4) {
            0 => 0,
            1 => u64::MAX,
            2 => rnd(1 << 20),
            _ => 1 << rnd(64),
        };
        t[off..off + w].copy_from_slice(&v.to_le_bytes()[..w]);
        if i % 3 == 0 {
            let b = rnd(96) as usize;
            t[b] = rnd(256) as u8;
        }
        fix_crc(&mut t);
        let (done, err, _) = end_state(&cfg, &t);
        if !done {
            assert_ne!(err.unwrap().code, ErrorCode::Watchdog);
        }
    }
    // Random garbage of every small length.
    for len in 0..300 {
        let mut t: Vec<u8> = (0..len).map(|_| rnd(256) as u8).collect();
        if len >= 4 {
            t[..4].copy_from_slice(b"CDEB");
        }
        let (done, _, _) = end_state(&cfg, &t);
        assert!(!done);
    }
}

#[test]
fn frontier_deeper_than_the_ram_is_rejected_at_the_header() {
    let text = std::fs::read_to_string(configs_dir().join("small_frontier.ron")).unwrap();
    let mut cfg = Config::from_ron(&text).unwrap();
    cfg.frontier.depth = 32;
    let (done, err, _) = end_state(&cfg, FIXTURE);
    assert!(!done);
    let e = err.unwrap();
    assert_eq!(e.code, ErrorCode::FrontierOverflow);
    assert_eq!(e.detail >> 32, u32::from_le_bytes(FIXTURE[80..84].try_into().unwrap()) as u64);
    assert_eq!(e.detail & 0xffff_ffff, 32);
}

#[test]
fn header_max_frontier_is_enforced_mid_stream() {
    // A header that understates max_frontier: the frontier outgrows it at a NEW.
    let mut spec = Spec::plain(6);
    spec.max_frontier = Some(5);
    let mut cmds = vec![C::start(), C::new(), C::new(), C::new()];
    cmds.extend(std::iter::repeat_n(C::Null, 6));
    cmds.push(C::End);
    let (done, err, _) = end_state(&Config::default(), &build(&spec, &cmds));
    assert!(!done);
    let e = err.unwrap();
    assert_eq!(e.code, ErrorCode::FrontierOverflow);
    assert_eq!(e.command, 3);
    assert_eq!(e.detail, (6 << 32) | 5);
}

#[test]
fn command_errors_carry_the_command_index() {
    let cases: Vec<(Vec<C>, u32, ErrorCode, u64)> = vec![
        (vec![C::new(), C::End], 1, ErrorCode::Sequence, 0),
        (vec![C::start(), C::start(), C::End], 6, ErrorCode::Sequence, 1),
        (vec![C::start(), C::cb(), C::End], 4, ErrorCode::CountMismatch, 2),
        (vec![C::start(), C::new(), C::cb(), C::End], 4, ErrorCode::FrontierUnderflow, 2),
        (vec![C::start(), C::rf(2), C::End], 4, ErrorCode::RefOutOfRange, 1),
        (vec![C::start(), C::new(), C::End], 3, ErrorCode::VertexRange, 1),
        (vec![C::Start { corners: [None, Some(0), None], st: false }, C::End], 3, ErrorCode::DegenerateSeed, 0),
        (vec![C::Start { corners: [Some(2), None, None], st: false }, C::End], 3, ErrorCode::VertexRange, 0),
        (vec![C::start(), C::Old { id: 3, st: false }, C::End], 4, ErrorCode::VertexRange, 1),
        (vec![C::start(), C::Null, C::Null, C::End], 3, ErrorCode::Sequence, 3),
    ];
    for (i, (cmds, vc, code, at)) in cases.into_iter().enumerate() {
        let s = build(&Spec::plain(vc), &cmds);
        let (done, err, _) = end_state(&Config::default(), &s);
        assert!(!done, "case {i}");
        let e = err.unwrap();
        assert_eq!((e.code, e.command), (code, at), "case {i}: {e}");
    }
    // Trailing bits after END, and END missing.
    let mut s = build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End, C::new()]);
    s[72..76].copy_from_slice(&5u32.to_le_bytes());
    s[68..72].copy_from_slice(&4u32.to_le_bytes());
    fix_crc(&mut s);
    let (_, err, _) = end_state(&Config::default(), &s);
    assert_eq!(err.unwrap().code, ErrorCode::TrailingBits);
    let s = build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb()]);
    let (_, err, _) = end_state(&Config::default(), &s);
    assert_eq!((err.unwrap().code, err.unwrap().command), (ErrorCode::Truncated, 4));
    // A gamma magnitude above 2^31.
    let mut w = rtl_model::stream::BitWriter::default();
    w.put(0b11111110, 8);
    w.put(0, 3);
    w.put(0b1110, 4);
    w.put(0b11, 2);
    w.put(0b001, 3);
    w.put(0, 32);
    w.put(1, 1);
    w.put(0, 32);
    let mut spec_s = build(&Spec::plain(3), &[C::start()]);
    let cmd_off = spec_s.len() - 4 - 2;
    spec_s.truncate(cmd_off);
    spec_s.extend_from_slice(&w.bytes);
    spec_s[88..96].copy_from_slice(&w.bits.to_le_bytes());
    spec_s[72..76].copy_from_slice(&2u32.to_le_bytes());
    spec_s[68..72].copy_from_slice(&2u32.to_le_bytes());
    spec_s.extend_from_slice(&[0; 4]);
    fix_crc(&mut spec_s);
    let (_, err, _) = end_state(&Config::default(), &spec_s);
    assert_eq!((err.unwrap().code, err.unwrap().command), (ErrorCode::MalformedCode, 1));
}

#[test]
fn crc_failure_is_reported_at_the_end() {
    let mut t = FIXTURE.to_vec();
    let n = t.len();
    t[n - 1] ^= 0x40; // the stored CRC itself
    let (done, err, cycles) = end_state(&Config::default(), &t);
    assert!(!done);
    let e = err.unwrap();
    assert_eq!(e.code, ErrorCode::Integrity);
    let good = simulate(&Config::default(), FIXTURE, false).unwrap().perf.cycles;
    assert!(cycles + 3 >= good, "checked at the end: {cycles} vs {good}");
    assert_eq!(e.command, u32::from_le_bytes(FIXTURE[72..76].try_into().unwrap()) as u64);
}

#[test]
fn stuck_downstream_trips_the_watchdog() {
    let cfg = Config { watchdog_idle_cycles: 5000, ..Config::default() };
    let mut m = Model::new(&cfg, FIXTURE).unwrap();
    let r = m.run(|_| (false, true), false);
    assert_eq!(r.error.unwrap().code, ErrorCode::Watchdog);
    assert!(r.perf.cycles < 10_000);
}
