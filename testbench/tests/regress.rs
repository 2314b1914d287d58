//! The golden regression suite (traces/cases): every case replays exactly as blessed, the scoreboard
//! passes on each, and together they hit every functional coverage bin.

use std::path::Path;
use testbench::coverage::Coverage;
use testbench::regress::{case_files, diff, run_case, Case};

fn traces() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces")
}

#[test]
fn regression_cases_replay_as_blessed_and_cover_every_bin() {
    let dir = traces().join("cases");
    let files = case_files(&dir).unwrap();
    assert!(files.len() >= 15, "only {} cases", files.len());
    let mut total = Coverage::default();
    let mut problems = Vec::new();
    for path in &files {
        let case = Case::parse(path, &std::fs::read_to_string(path).unwrap()).unwrap();
        let out = run_case(path, &case, &traces().join("configs")).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        eprintln!(
            "{name}: {} / {} / {} triangles / {} cycles",
            out.got.scoreboard, out.got.outcome, out.got.triangles, out.got.cycles
        );
        if out.got.scoreboard != "pass" {
            problems.push(format!("{name}: scoreboard: {}", out.got.scoreboard));
        }
        match &case.expect {
            None => problems.push(format!("{name}: not blessed")),
            Some(want) => problems.extend(diff(want, &out.got).into_iter().map(|d| format!("{name}: {d}"))),
        }
        total.merge(&out.verdict.coverage);
    }
    let missing = total.missing();
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(missing.is_empty(), "coverage bins the suite does not hit: {missing:?}\n{}", total.table());
}

#[test]
fn a_case_file_round_trips_through_ron() {
    let dir = traces().join("cases");
    for path in case_files(&dir).unwrap() {
        let text = std::fs::read_to_string(&path).unwrap();
        let case = Case::parse(&path, &text).unwrap();
        assert_eq!(Case::parse(&path, &case.to_ron()).unwrap(), case, "{}", path.display());
    }
}

#[test]
fn unknown_fields_in_a_case_are_errors() {
    let bad = "(about: \"x\", source: Mesh(generator: \"sphere\", size: 3, seed: 0, status_bits: false, max_frontier: None), config: \"default\", stimulus: (seed: 0, tri_ready: 256, vtx_ready: 256, burst: 1), colour: 3, expect: None)";
    let e = Case::parse(Path::new("bad.ron"), bad).unwrap_err().to_string();
    assert!(e.starts_with("bad.ron: ") && e.contains("colour"), "{e}");
}

#[test]
fn soak_runs_pass_the_scoreboard() {
    let mut edits = 0;
    let mut limited = 0;
    for seed in 0..300u64 {
        let (run, v) = testbench::soak::soak_one(seed).unwrap();
        assert!(v.passed(), "seed {seed}: {}", v.mismatch.unwrap());
        edits += run.edits.len();
        limited += (run.stimulus.tri_ready < 256) as usize;
    }
    assert!(edits > 500 && limited > 100, "{edits} edits, {limited} back-pressured runs");
}

/// The scoreboard is not a rubber stamp: a golden record with one triangle changed, one deleted face
/// missing or one vertex record off is reported at that event, with its cycle, command and bit.
#[test]
fn the_scoreboard_reports_the_first_difference() {
    use testbench::regress::{Damage, Source};
    use testbench::scoreboard::{verify, Channel, Golden, Stimulus};
    // A stream with every fifth face deleted, so the suppressed channel is exercised.
    let case = Case {
        about: String::new(),
        source: Source::Mesh {
            generator: "torus_holes".into(),
            size: 10,
            seed: 2,
            status_bits: true,
            max_frontier: None,
            format_version: None,
        },
        edits: vec![],
        damage: vec![Damage::SetStatusBits { every: 5, offset: 0 }],
        config: "default".into(),
        stimulus: Stimulus::ALWAYS_READY,
        hardware_limit: false,
        expect: None,
    };
    let bytes = case.stream().unwrap();
    let cfg = rtl_model::Config::default();
    let g = Golden::decode(&bytes);
    assert!(!g.suppressed.is_empty());
    let stim = Stimulus::random(9);
    assert!(verify(&cfg, &bytes, &g, &stim, false).unwrap().passed());

    let mut bad = g.clone();
    bad.live[37].v.swap(0, 1);
    let m = verify(&cfg, &bytes, &bad, &stim, false).unwrap().mismatch.expect("a changed triangle is caught");
    assert_eq!((m.channel, m.index, m.command), (Channel::Triangle, 37, Some(g.live[37].command)));
    assert_eq!(m.bit, Some(g.commands[g.live[37].command as usize].bit));
    assert!(m.cycle > 0);

    let mut bad = g.clone();
    bad.suppressed.remove(2);
    let m = verify(&cfg, &bytes, &bad, &stim, false).unwrap().mismatch.expect("a missing deleted face is caught");
    assert_eq!((m.channel, m.index), (Channel::Suppressed, 2));

    let mut bad = g.clone();
    bad.vertices[11].q[2] ^= 1;
    let m = verify(&cfg, &bytes, &bad, &stim, false).unwrap().mismatch.expect("a vertex record is caught");
    assert_eq!((m.channel, m.index), (Channel::Vertex, 11));

    let mut bad = g.clone();
    bad.live.pop();
    let m = verify(&cfg, &bytes, &bad, &stim, false).unwrap().mismatch.expect("an extra triangle is caught");
    assert_eq!(m.channel, Channel::Triangle);
    assert_eq!(m.expected, "no more triangles");
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let (a, va) = testbench::soak::soak_one(77).unwrap();
    let (b, vb) = testbench::soak::soak_one(77).unwrap();
    assert_eq!(a.stream, b.stream);
    assert_eq!(va.perf, vb.perf);
    assert_eq!(va.checksum, vb.checksum);
}

#[test]
fn a_bounded_verify_reports_its_progress_and_stops_where_asked() {
    // A torus on a one-byte bus runs past 2^20 cycles: the progress callback sees the cycle and the
    // commands retired so far (what `cde verify` shows on a terminal), and max_cycles stops the run.
    let mesh = sw::generate::torus(160, 120);
    // Version 1: its raw vertex records keep a byte-wide bus busy past 2^20 cycles.
    let bytes = sw::compress(&mesh, &sw::EncodeOptions { format_version: 1, ..Default::default() }).unwrap().bytes;
    let g = testbench::golden::Golden::decode(&bytes);
    let mut cfg = rtl_model::Config::default();
    cfg.mem.word_bytes = 1;
    cfg.mem.read_latency = 8;
    cfg.mem.max_outstanding = 1;
    let stim = testbench::stimulus::Stimulus::ALWAYS_READY;
    let mut ticks = Vec::new();
    let v =
        testbench::scoreboard::verify_bounded(&cfg, &bytes, &g, &stim, false, u64::MAX, &mut |c, n| ticks.push((c, n)))
            .unwrap();
    assert!(v.passed() && v.done, "{:?}", v.mismatch);
    assert!(v.perf.cycles > 1 << 20, "{} cycles", v.perf.cycles);
    assert_eq!(
        ticks.iter().map(|t| t.0).collect::<Vec<_>>(),
        (1..=(v.perf.cycles - 1) >> 20).map(|k| k << 20).collect::<Vec<_>>()
    );
    assert!(
        ticks.windows(2).all(|w| w[0].1 < w[1].1) && ticks[0].1 > 0 && ticks.last().unwrap().1 < v.perf.commands,
        "{ticks:?}"
    );
    let stop = (1 << 20) + 5;
    let s = testbench::scoreboard::verify_bounded(&cfg, &bytes, &g, &stim, false, stop, &mut |_, _| {}).unwrap();
    assert!(!s.done && s.error.is_none() && s.mismatch.is_none());
    assert_eq!(s.perf.cycles, stop);
}
