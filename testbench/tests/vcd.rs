//! The waveform half of the testbench (issue 5): VCDs of the cycle model's probe signals and GTKWave
//! save files.
//!
//! * Our checker (`vcd_check`) accepts every file, on hand-built streams and a compressed torus, with
//!   the downstream always ready and with back-pressure; the same input gives the same bytes; a
//!   windowed file starts at its window and is smaller.
//! * An independent reader, the `wellen` crate, reads back every variable at every cycle of a window:
//!   the model's own samples (recorded by the run) must come out.
//! * GTKWave itself: tests/gtkwave.rs.
//! * The writer's and the checker's error cases, and an exact small file.

use rtl_model::{signals, Config, Signal};
use std::collections::HashMap;
use std::io::Write;
use testbench::vcd_check::{check_bytes, check_file, CheckErrorKind};
use testbench::vcd_out::*;

mod common;
use common::waves::*;

// ---------------------------------------------------------------------------------------------------
// Our checker on real runs

#[test]
fn every_small_stream_passes_the_checker() {
    let sigs = signals();
    for (name, s) in streams() {
        for (pname, ready) in [("ready", always as fn(u64) -> (bool, bool)), ("pressure", pressure)] {
            let (bytes, r) = run(&s, ready, &RunOptions::default());
            let sum = check_bytes(&bytes).unwrap_or_else(|e| panic!("{name}/{pname}: {e}"));
            assert_eq!(sum.timescale, Some((1, "ns".to_string())));
            assert!(!sum.has_date && !sum.has_version, "{name}: nothing run-dependent");
            assert_eq!(sum.vars.len(), sigs.len() + derived_count() + 2, "{name}");
            assert_eq!(sum.max_depth, 3, "cde_decoder.fram.b0");
            // The reset prologue: $dumpvars at 0, cycle 0 at one period.
            assert_eq!(sum.dumpvars_time, Some(0));
            assert_eq!(sum.first_time, Some(0));
            // Every cycle of the run is in the file, the last one closed by a rising edge.
            let cycles = r.result.perf.cycles;
            assert_eq!(r.stats.cycles, cycles, "{name}/{pname}");
            assert_eq!(r.stats.first, Some(0));
            assert_eq!(r.stats.last, Some(cycles - 1));
            assert_eq!(sum.last_time, time_of(&VcdOptions::default(), cycles));
            // Hierarchical scopes, one per dotted prefix, under the top scope.
            let by_path: HashMap<&str, (&str, u32)> =
                sum.vars.iter().map(|v| (v.path.as_str(), (v.var_type.as_str(), v.width))).collect();
            for s in sigs {
                let p = format!("{TOP_SCOPE}.{}", s.name);
                assert_eq!(by_path.get(p.as_str()), Some(&("wire", s.width as u32)), "{p}");
            }
            assert_eq!(by_path.get("cde_decoder.fram.b0.rd_en"), Some(&("wire", 1)));
            assert_eq!(by_path.get("cde_decoder.frontier.head"), Some(&("wire", 24)));
            assert_eq!(by_path.get("cde_decoder.clk"), Some(&("wire", 1)));
            assert_eq!(by_path.get("cde_decoder.rst"), Some(&("wire", 1)));
            for d in
                ["dec.opcode_name", "fc.retire_opcode_name", "cmdq.head_opcode_name", "fc.stall_name", "err.code_name"]
            {
                assert_eq!(by_path.get(format!("{TOP_SCOPE}.{d}").as_str()).map(|x| x.0), Some("string"), "{d}");
            }
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.contains("$timescale 1 ns $end"));
            assert!(!text.contains("$date") && !text.contains("$version"));
        }
    }
}

#[test]
fn same_input_same_bytes() {
    let s = torus();
    let opts = RunOptions { record: Record::Signals(vec!["dec.opcode".into()]), ..RunOptions::default() };
    let (a, ra) = run(&s, pressure, &opts);
    let (b, rb) = run(&s, pressure, &opts);
    assert!(a == b, "two runs give byte-identical files");
    assert_eq!(ra.recorded, rb.recorded);
    let w = windowed(100, 180, Record::None);
    assert!(run(&s, pressure, &w).0 == run(&s, pressure, &w).0);
    // Another timescale and period: still valid, still deterministic.
    let o = RunOptions {
        vcd: VcdOptions {
            timescale: 100,
            unit: TimescaleUnit::PS,
            period: 2,
            reset_cycles: 3,
            ..VcdOptions::default()
        },
        ..RunOptions::default()
    };
    let (c, rc) = run(&s, always, &o);
    let sum = check_bytes(&c).unwrap();
    assert_eq!(sum.timescale, Some((100, "ps".to_string())));
    assert_eq!(sum.last_time, Some((rc.result.perf.cycles + 3) * 2));
    assert!(c == run(&s, always, &o).0);
}

#[test]
fn a_window_holds_only_its_cycles() {
    let s = torus();
    let (full, rf) = run(&s, pressure, &RunOptions::default());
    let n = rf.result.perf.cycles;
    let (from, to) = (n / 3, n / 3 + 40);
    let (win, rw) = run(&s, pressure, &windowed(from, to, Record::None));
    assert!(win.len() * 2 < full.len(), "windowed {} bytes, full {} bytes", win.len(), full.len());
    let sum = check_bytes(&win).unwrap();
    let o = VcdOptions::default();
    assert_eq!(sum.dumpvars_time, time_of(&o, from), "$dumpvars at the window's first cycle");
    assert_eq!(sum.first_time, time_of(&o, from));
    assert_eq!(sum.last_time, time_of(&o, to + 1));
    assert_eq!((rw.stats.first, rw.stats.last, rw.stats.cycles), (Some(from), Some(to), to - from + 1));
    // The run still went to the end.
    assert_eq!(rw.result.perf, rf.result.perf);
    // No reset prologue in a window that starts later: rst is low in $dumpvars.
    let text = String::from_utf8(win.clone()).unwrap();
    let dv = text.split("$dumpvars\n").nth(1).unwrap();
    let rst_id = sum.vars.iter().find(|v| v.path == "cde_decoder.rst").unwrap().id.clone();
    assert!(dv.lines().take_while(|l| *l != "$end").any(|l| *l == format!("0{rst_id}")));
    // Same values as the full file in every cycle of the window (read back by wellen).
    let a = WaveValues::read(full);
    let b = WaveValues::read(win);
    for c in from..=to {
        let t = time_of(&o, c).unwrap() + o.period / 2;
        for v in &sum.vars {
            assert_eq!(a.at(&v.path, t), b.at(&v.path, t), "{} in cycle {c}", v.path);
        }
    }
    // A window after the end of the run: a complete file that says so.
    let end = rf.result.perf.cycles;
    let (late, rl) = run(&s, pressure, &windowed(end + 10, end + 20, Record::None));
    let sum = check_bytes(&late).unwrap();
    assert_eq!(rl.stats.cycles, 0);
    assert_eq!(sum.dumpvars_time, time_of(&o, end + 10));
    assert!(String::from_utf8(late).unwrap().contains(&format!("the run ended at cycle {}", end - 1)));
}

// ---------------------------------------------------------------------------------------------------
// Read back by an independent parser (wellen)

#[test]
fn wellen_reads_back_the_model_samples() {
    let sigs = signals();
    let o = VcdOptions::default();
    for (name, s, window) in
        [("ref_ram", ref_ram(), None), ("deleted", deleted(), None), ("torus", torus(), Some((50, 170)))]
    {
        let opts = RunOptions {
            vcd: VcdOptions { window, ..VcdOptions::default() },
            record: Record::All,
            collect: false,
            max_cycles: None,
        };
        let (bytes, r) = run(&s, pressure, &opts);
        let from = window.map_or(0, |w| w.0);
        let rec = &r.recorded;
        assert_eq!(rec.names.len(), sigs.len());
        assert_eq!(rec.cycles.len() as u64, r.stats.cycles);
        let w = WaveValues::read(bytes);
        assert_eq!(w.vars.len(), sigs.len() + derived_count() + 2, "{name}: wellen sees every variable");
        let mut compared = 0usize;
        for (k, &c) in rec.cycles.iter().enumerate() {
            let t = time_of(&o, c).unwrap() + o.period / 2;
            for (path, want) in expected(sigs, rec.row(k)) {
                let got = match &want {
                    Val::Num(_) => w.num_at(&path, t).map(Val::Num),
                    Val::Str(_) => w.at(&path, t).map(Val::Str),
                };
                assert_eq!(got.as_ref(), Some(&want), "{name}: {path} in cycle {c}");
                compared += 1;
            }
            // The clock rises at the cycle's start.
            assert_eq!(w.num_at("cde_decoder.clk", time_of(&o, c).unwrap()), Some(1));
        }
        assert!(compared > 1000, "{name}: {compared} values compared");
        if from == 0 {
            // The reset cycle: rst high, the model's signals unknown.
            assert_eq!(w.num_at("cde_decoder.rst", 5), Some(1));
            assert_eq!(w.at("cde_decoder.frontier.head", 5).as_deref(), Some("x".repeat(24).as_str()));
            assert_eq!(w.at("cde_decoder.dec.opcode_name", 5).as_deref(), Some(NO_NAME));
            assert_eq!(w.num_at("cde_decoder.rst", 15), Some(0));
        }
        // The opcode names do appear (every opcode of the stream, by name).
        let names: std::collections::HashSet<String> = rec
            .cycles
            .iter()
            .filter_map(|&c| w.at("cde_decoder.fc.retire_opcode_name", time_of(&o, c).unwrap() + 5))
            .collect();
        assert!(names.contains("NEW"), "{name}: {names:?}");
    }
}

// ---------------------------------------------------------------------------------------------------
// The pure writer: exact output, errors

#[test]
fn exact_small_file() {
    let sigs = [Signal { name: "a.s", width: 1 }, Signal { name: "a.b.v", width: 5 }, Signal { name: "c", width: 64 }];
    let rows: [(u64, [u64; 3]); 3] = [(0, [0, 5, 1]), (1, [1, 5, 0]), (2, [1, 31, u64::MAX])];
    let mut out = Vec::new();
    let st = write_vcd(&sigs, rows.iter().map(|(c, v)| (*c, &v[..])), &VcdOptions::default(), &mut out).unwrap();
    assert_eq!(st, VcdStats { cycles: 3, first: Some(0), last: Some(2), changes: 4 });
    let want = format!(
        "$comment
    cde rtl_model probe signals, every cycle; cycle c starts at time (c + 1) * 10, clk rises there and falls at + 5
$end
$timescale 1 ns $end
$scope module cde_decoder $end
$var wire 1 ! clk $end
$var wire 1 \" rst $end
$scope module a $end
$var wire 1 # s $end
$scope module b $end
$var wire 5 $ v $end
$upscope $end
$upscope $end
$var wire 64 % c $end
$upscope $end
$enddefinitions $end
#0
$dumpvars
1!
1\"
x#
bx $
bx %
$end
#5
0!
#10
1!
0\"
0#
b101 $
b1 %
#15
0!
#20
1!
1#
b0 %
#25
0!
#30
1!
b11111 $
b{} %
#35
0!
#40
1!
",
        "1".repeat(64)
    );
    assert_eq!(String::from_utf8(out.clone()).unwrap(), want);
    check_bytes(&out).unwrap();
}

#[test]
fn writer_rejects_bad_input() {
    let sigs = [Signal { name: "a.x", width: 3 }];
    let o = VcdOptions::default();
    let new = |s: &[Signal], o: &VcdOptions| VcdWriter::new(Vec::new(), s, o).err();
    assert!(matches!(new(&sigs, &VcdOptions { timescale: 3, ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { period: 5, ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { period: 0, ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { window: Some((5, 3)), ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { window: Some((0, u64::MAX)), ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { top: "a b".into(), ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&[Signal { name: "a..b", width: 1 }], &o), Some(VcdError::BadName(_))));
    assert!(matches!(new(&[Signal { name: "a b", width: 1 }], &o), Some(VcdError::BadName(_))));
    assert!(matches!(new(&[Signal { name: "a", width: 0 }], &o), Some(VcdError::BadWidth { .. })));
    assert!(matches!(new(&[Signal { name: "a", width: 65 }], &o), Some(VcdError::BadWidth { .. })));
    assert!(matches!(new(&[sigs[0], sigs[0]], &o), Some(VcdError::Duplicate(_))));
    assert!(matches!(new(&[Signal { name: "clk", width: 1 }], &o), Some(VcdError::Duplicate(_))));
    let mut w = VcdWriter::new(Vec::new(), &sigs, &o).unwrap();
    assert!(matches!(w.sample(0, &[1, 2]), Err(VcdError::SampleLength { expected: 1, got: 2, .. })));
    assert!(matches!(w.sample(0, &[8]), Err(VcdError::ValueTooWide { width: 3, value: 8, .. })));
    assert!(w.sample(4, &[7]).unwrap());
    assert!(matches!(w.sample(4, &[7]), Err(VcdError::CycleOrder { prev: 4, got: 4 })));
    assert!(matches!(w.sample(u64::MAX, &[7]), Err(VcdError::TimeOverflow(_))));
    // After the first cycle (the per-cycle comparison's own check): refused, nothing of it written.
    let mut buf = Vec::new();
    let mut w2 = VcdWriter::new(&mut buf, &sigs, &o).unwrap();
    assert!(w2.sample(0, &[3]).unwrap());
    assert!(matches!(w2.sample(1, &[8]), Err(VcdError::ValueTooWide { width: 3, value: 8, .. })));
    assert!(w2.sample(2, &[5]).unwrap());
    w2.finish().unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.contains("b101 ") && !text.contains("b1000 "), "{text}");
    // A bad configuration is a typed error too, and an io::Error of kind InvalidInput through write_run_vcd.
    let cfg = Config { cmd_queue: 99, ..Config::default() };
    let e = write_run_vcd(&cfg, &tetra(), always, None, &mut Vec::new()).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    let e = run_with_vcd(
        &Config::default(),
        &tetra(),
        always,
        &RunOptions { record: Record::Signals(vec!["no.such".into()]), ..Default::default() },
        Vec::new(),
    )
    .unwrap_err();
    assert!(matches!(e, VcdError::UnknownSignal(_)));
    // A failing sink: the error comes back, no panic.
    struct Broken;
    impl Write for Broken {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::other("disk full"))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Err(std::io::Error::other("disk full"))
        }
    }
    let e = write_run_vcd(&Config::default(), &torus(), always, None, &mut Broken).unwrap_err();
    assert_eq!(e.to_string(), "disk full");
}

// ---------------------------------------------------------------------------------------------------
// The checker on broken files

#[test]
fn checker_reports_broken_files_with_line_numbers() {
    let good = "$timescale 1 ns $end\n$scope module t $end\n$var wire 1 ! a $end\n$var wire 4 \" b $end\n$var string 1 # s $end\n$upscope $end\n$enddefinitions $end\n#0\n$dumpvars\n0!\nb0 \"\nsNEW #\n$end\n#10\n1!\nb1010 \"\nsREF #\n";
    let sum = check_bytes(good.as_bytes()).unwrap();
    assert_eq!(sum.vars.len(), 3);
    assert_eq!(sum.vars[1].path, "t.b");
    assert_eq!((sum.first_time, sum.last_time, sum.timesteps, sum.changes), (Some(0), Some(10), 2, 6));
    let bad = |text: &str| check_bytes(text.as_bytes()).unwrap_err();
    let e = bad(&good.replace("1!\nb1010", "1%\nb1010"));
    assert_eq!((e.line, e.kind.clone()), (15, CheckErrorKind::UndeclaredId("%".into())));
    let e = bad(&good.replace("b1010 \"", "b11010 \""));
    assert_eq!(e.line, 16);
    assert!(matches!(e.kind, CheckErrorKind::TooWide { bits: 5, width: 4, .. }), "{e}");
    let e = bad(&good.replace("#10", "#10\n#5"));
    assert_eq!((e.line, e.kind), (15, CheckErrorKind::TimeBackwards { prev: 10, got: 5 }));
    let e = bad(&good.replace("$upscope $end\n", ""));
    assert_eq!((e.line, e.kind), (6, CheckErrorKind::UnclosedScopes(1)));
    let e = bad(&good.replace("$upscope $end\n", "$upscope $end\n$upscope $end\n"));
    assert_eq!((e.line, e.kind), (7, CheckErrorKind::UnbalancedUpscope));
    let e = bad(&good.replace("$enddefinitions $end\n", ""));
    assert_eq!(e.kind, CheckErrorKind::BodyInHeader("#0".into()));
    let e = bad(good.split("$enddefinitions").next().unwrap());
    assert_eq!(e.kind, CheckErrorKind::MissingEnddefinitions);
    let e = bad(&good.replace("b0 \"\n", ""));
    assert!(matches!(e.kind, CheckErrorKind::NotInitialised { ref name, .. } if name == "t.b"), "{e}");
    let e = bad(&good.replace("$dumpvars\n", "").replace("sNEW #\n$end\n", "sNEW #\n"));
    assert_eq!(e.kind, CheckErrorKind::MissingDumpvars);
    let e = bad(&good.replace("$timescale 1 ns", "$timescale 3 ns"));
    assert_eq!((e.line, e.kind), (1, CheckErrorKind::BadTimescale("3ns".into())));
    let e = bad(&good.replace("$var wire 4", "$var wire 0"));
    assert!(matches!(e.kind, CheckErrorKind::BadWidth { .. }));
    let e = bad(&good.replace("$var wire 1 ! a $end\n", "$var wire 1 ! a $end\n$var wire 1 $ a $end\n"));
    assert_eq!(e.kind, CheckErrorKind::DuplicateVar("t.a".into()));
    let e = bad(&good.replace("1!\nb1010", "1\"\nb1010"));
    assert!(matches!(e.kind, CheckErrorKind::KindMismatch { kind: "scalar", .. }), "{e}");
    let e = bad(&good.replace("sREF #", "b1 #"));
    assert!(matches!(e.kind, CheckErrorKind::KindMismatch { kind: "vector", .. }), "{e}");
    let e = bad(&good.replace("b1010 \"", "b10q0 \""));
    assert!(matches!(e.kind, CheckErrorKind::BadValue { .. }), "{e}");
    let e = bad(&good.replace("$scope module t $end", "$scope module t"));
    assert!(matches!(e.kind, CheckErrorKind::Malformed(_)), "{e}");
    let e = bad(&good.replace("#10", "#1x"));
    assert_eq!(e.kind, CheckErrorKind::BadTime("#1x".into()));
    let e = bad(&good.replace("#10", "$var wire 1 % z $end"));
    assert!(matches!(e.kind, CheckErrorKind::HeaderCommandInBody(_)));
    let e = bad("$comment never closed\n");
    assert_eq!((e.line, e.kind), (1, CheckErrorKind::Unterminated("$comment".into())));
    // `$var` outside a scope.
    let e = bad("$var wire 1 ! a $end\n$enddefinitions $end\n");
    assert_eq!((e.line, e.kind), (1, CheckErrorKind::VarOutsideScope("a".into())));
}

// ---------------------------------------------------------------------------------------------------
// Long runs stream

/// Counts bytes, keeps nothing.
#[derive(Default)]
struct Count(u64);

impl Write for Count {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0 += b.len() as u64;
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn mesh_stream(rel: &str) -> Option<Vec<u8>> {
    let p = match sw::corpus::mesh_path(rel) {
        Ok(p) => p,
        Err(why) => {
            if std::env::var("CI").as_deref() == Ok("true") {
                panic!("{rel}: {why}; CI=true requires the real mesh set");
            }
            eprintln!("skipped: {why}");
            return None;
        }
    };
    let mesh = sw::io::read_mesh_file(&p).expect("read mesh").mesh;
    Some(sw::compress(&mesh, &Default::default()).expect("compress").bytes)
}

/// A whole real run to a file: the checker streams through it; a window of the same run is small.
#[test]
fn whole_bun_zipper_run_streams() {
    let Some(s) = mesh_stream("paper/bun_zipper.ply.gz") else { return };
    let dir = scratch("bunny");
    let p = dir.join("bun.vcd");
    let f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    let mut f = f;
    let r = write_run_vcd(&Config::default(), &s, always, None, &mut f).unwrap();
    f.flush().unwrap();
    drop(f);
    assert!(r.result.done);
    assert_eq!(r.stats.cycles, r.result.perf.cycles);
    let sum = check_file(&p).unwrap();
    assert_eq!(sum.last_time, time_of(&VcdOptions::default(), r.result.perf.cycles));
    let size = std::fs::metadata(&p).unwrap().len();
    let mut c = Count::default();
    let rw = write_run_vcd(&Config::default(), &s, always, Some((30_000, 30_999)), &mut c).unwrap();
    assert_eq!(rw.stats.cycles, 1000);
    assert!(c.0 * 20 < size, "window {} bytes, whole run {size} bytes", c.0);
    eprintln!("bun_zipper: {} cycles, {size} bytes of VCD; a 1000-cycle window {} bytes", r.stats.cycles, c.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// dragon_vrip (~920k cycles) whole, into a byte counter: `cargo test -p testbench --test vcd -- --ignored`.
#[test]
#[ignore = "slow: compresses dragon_vrip and writes a VCD of its whole run (~1 GB of text, counted)"]
fn whole_dragon_vrip_run_streams() {
    let Some(s) = mesh_stream("paper/dragon_vrip.ply.gz") else { return };
    let t = std::time::Instant::now();
    let mut c = Count::default();
    let r = write_run_vcd(&Config::default(), &s, always, None, &mut c).unwrap();
    assert!(r.result.done);
    assert_eq!(r.stats.cycles, r.result.perf.cycles);
    eprintln!(
        "dragon_vrip: {} cycles, {} value changes, {} bytes of VCD in {:.1} s",
        r.stats.cycles,
        r.stats.changes,
        c.0,
        t.elapsed().as_secs_f64()
    );
}
