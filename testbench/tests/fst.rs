//! The FST output (`vcd_out::FstWaveWriter`, `cde sim --fst`): the same waveform as the VCD, read back
//! by an independent reader.
//!
//! * wellen reads the FST and the VCD of the same run: every numeric variable has the same value at
//!   every time either file lists (clock edges, reset prologue, every cycle), and the same as the
//!   model's own samples at mid-cycle; the FST has exactly the VCD's variables minus the `string`
//!   name variables, with the same widths and timescale.
//! * Windows (also one the run never reaches), many value-change blocks (a small flush bound),
//!   determinism, every bad input an error (never a panic, also on a failing sink), and the size of a
//!   real-size run against its VCD.
//! * The CLI: `cde sim --fst` (with `--gtkw`, a window, `--json`, and with `--vcd` in the same run).
//! * GTKWave itself on the FST: tests/gtkwave.rs.

use rtl_model::{signals, Config, Signal};
use std::collections::{BTreeSet, HashMap};
use std::io::{Cursor, Seek, SeekFrom, Write};
use testbench::vcd_out::*;

mod common;
use common::waves::*;
use common::{assert_ok, cde, stdout, write_obj, TempDir};

fn run_fst(stream: &[u8], ready: fn(u64) -> (bool, bool), opts: &RunOptions) -> (Vec<u8>, VcdRun) {
    let mut out = Vec::new();
    let r = run_with_fst(&Config::default(), stream, ready, opts, Cursor::new(&mut out)).expect("run with FST");
    assert!(r.result.done, "the run ends done: {:?}", r.result.error);
    (out, r)
}

/// The variables of a file by path: width (`None`: a string variable).
fn var_widths(w: &WaveValues) -> HashMap<String, Option<u32>> {
    let h = w.wave.hierarchy();
    h.all_vars().map(|r| (h[r].full_name(h), h[r].length(h))).collect()
}

/// A value as wellen gives it, with a vector of all-unknown bits written as one `x` (the VCD writes
/// `bx`, which readers extend; the FST writes every bit).
fn norm(v: Option<String>) -> Option<String> {
    v.map(|s| if !s.is_empty() && s.bytes().all(|b| b == b'x') { "x".to_string() } else { s })
}

/// Checks that the FST holds the VCD's numeric variables with the VCD's values at every time of
/// either file; returns the number of values compared.
fn assert_same_waves(name: &str, vcd: &[u8], fst: &[u8]) -> usize {
    let v = WaveValues::read(vcd.to_vec());
    let f = WaveValues::read(fst.to_vec());
    let (vh, fh) = (v.wave.hierarchy(), f.wave.hierarchy());
    assert_eq!(fh.file_format(), wellen::FileFormat::Fst, "{name}: wellen reads an FST");
    assert_eq!(vh.timescale(), fh.timescale(), "{name}: timescale");
    let vw = var_widths(&v);
    let fw = var_widths(&f);
    let numeric: HashMap<String, Option<u32>> =
        vw.iter().filter(|(_, w)| w.is_some()).map(|(k, w)| (k.clone(), *w)).collect();
    assert_eq!(vw.len() - numeric.len(), derived_count(), "{name}: the VCD's string variables");
    assert_eq!(fw, numeric, "{name}: the FST has the VCD's numeric variables, same widths, nothing else");
    // Every time of either file (the FST's may start with time 0, its initial frame, before a window).
    let times: BTreeSet<u64> = v.wave.time_table().iter().chain(f.wave.time_table()).copied().collect();
    let first = v.wave.time_table()[0];
    let mut compared = 0;
    for &t in times.iter().filter(|&&t| t >= first) {
        for path in numeric.keys() {
            assert_eq!(norm(f.at(path, t)), norm(v.at(path, t)), "{name}: {path} at time {t}");
            compared += 1;
        }
    }
    // The files end at the same time: the closing clock edge.
    assert_eq!(v.wave.time_table().last(), f.wave.time_table().last(), "{name}: last time");
    compared
}

#[test]
fn fst_holds_the_vcd_values_at_every_time() {
    let sigs = signals();
    let o = VcdOptions::default();
    let mut total = 0;
    for (name, s) in streams() {
        let opts = RunOptions { record: Record::All, ..RunOptions::default() };
        let (vcd, rv) = run(&s, pressure, &opts);
        let (fst, rf) = run_fst(&s, pressure, &opts);
        assert_eq!(rf.result.perf, rv.result.perf, "{name}: the same run");
        assert_eq!(rf.recorded, rv.recorded);
        assert_eq!((rf.stats.cycles, rf.stats.first, rf.stats.last), (rv.stats.cycles, rv.stats.first, rv.stats.last));
        assert!(rf.stats.changes <= rv.stats.changes, "no name variables to change");
        total += assert_same_waves(name, &vcd, &fst);
        // And the model's own samples at mid-cycle, every signal, every cycle; clk low, rst low.
        let w = WaveValues::read(fst);
        let rec = &rf.recorded;
        for (k, &c) in rec.cycles.iter().enumerate() {
            let t = time_of(&o, c).unwrap() + o.period / 2;
            for (path, want) in expected(sigs, rec.row(k)) {
                if let Val::Num(want) = want {
                    assert_eq!(w.num_at(&path, t), Some(want), "{name}: {path} in cycle {c}");
                }
            }
            // The clock rises at the cycle's start.
            assert_eq!(w.num_at("cde_decoder.clk", time_of(&o, c).unwrap()), Some(1), "{name}: clk in cycle {c}");
        }
        // The reset prologue: rst high, every signal unknown.
        assert_eq!(w.num_at("cde_decoder.rst", o.period / 2), Some(0b1));
        assert_eq!(w.num_at("cde_decoder.clk", 0), Some(1));
        assert_eq!(w.num_at("cde_decoder.clk", o.period / 2), Some(0));
        assert!(w.at("cde_decoder.frontier.head", o.period / 2).unwrap().bytes().all(|b| b == b'x'));
        assert_eq!(w.vars.len(), sigs.len() + 2, "{name}: every signal, clk and rst");
    }
    assert!(total > 100_000, "{total} values compared");
    // The writers list the same variables, the FST without the string ones; FST handles from 1.
    let fw = FstWaveWriter::new(Cursor::new(Vec::new()), sigs, &o).unwrap();
    let vw = VcdWriter::new(Vec::new(), sigs, &o).unwrap();
    let key = |v: &VarInfo| (v.path.clone(), v.width, v.signal);
    let fv: Vec<_> = fw.variables().iter().map(key).collect();
    let vv: Vec<_> = vw.variables().iter().filter(|v| !v.is_string).map(key).collect();
    assert_eq!(fv, vv);
    let mut ids: Vec<u32> = fw.variables().iter().map(|v| v.id.parse().unwrap()).collect();
    ids.sort_unstable();
    assert_eq!(ids, (1..=sigs.len() as u32 + 2).collect::<Vec<_>>());
    eprintln!("fst: {total} values equal to the VCD's (wellen reads both)");
}

#[test]
fn fst_window_holds_only_its_cycles() {
    let s = torus();
    let o = VcdOptions::default();
    let (full, rfull) = run_fst(&s, pressure, &RunOptions::default());
    let n = rfull.result.perf.cycles;
    let (from, to) = (n / 3, n / 3 + 40);
    let (vwin, _) = run(&s, pressure, &windowed(from, to, Record::All));
    let (fwin, rw) = run_fst(&s, pressure, &windowed(from, to, Record::All));
    assert_eq!((rw.stats.first, rw.stats.last, rw.stats.cycles), (Some(from), Some(to), to - from + 1));
    assert_eq!(rw.result.perf, rfull.result.perf, "the run still went to the end");
    assert!(fwin.len() < full.len(), "windowed {} bytes, full {} bytes", fwin.len(), full.len());
    assert_same_waves("window", &vwin, &fwin);
    let (a, b) = (WaveValues::read(full), WaveValues::read(fwin.clone()));
    let tt = b.wave.time_table();
    assert!(tt.len() <= 2 * 41 + 2, "two time steps a cycle of the window: {}", tt.len());
    assert!(tt.iter().all(|&t| t == 0 || t >= time_of(&o, from).unwrap()), "nothing before the window: {tt:?}");
    assert_eq!(tt.last().copied(), time_of(&o, to + 1));
    for c in from..=to {
        let t = time_of(&o, c).unwrap() + o.period / 2;
        for path in a.vars.keys() {
            assert_eq!(a.at(path, t), b.at(path, t), "{path} in cycle {c}");
        }
        assert_eq!(b.num_at("cde_decoder.rst", t), Some(0), "no reset prologue in a later window");
    }
    // A window after the end of the run: a complete file, every signal unknown at its start.
    let (late, rl) = run_fst(&s, pressure, &windowed(n + 10, n + 20, Record::None));
    assert_eq!(rl.stats.cycles, 0);
    let l = WaveValues::read(late);
    let t = time_of(&o, n + 10).unwrap();
    assert_eq!(l.wave.time_table().last().copied(), Some(t));
    assert_eq!(l.num_at("cde_decoder.rst", t), Some(0));
    assert!(l.at("cde_decoder.frontier.head", t).unwrap().bytes().all(|b| b == b'x'));
}

#[test]
fn fst_blocks_are_flushed_at_the_bound() {
    // A small bound: many value-change blocks, the same values as one block (and as the VCD).
    let s = ref_ram();
    let sigs = signals();
    let (vcd, _) = run(&s, pressure, &RunOptions::default());
    let (one, _) = run_fst(&s, pressure, &RunOptions::default());
    for bound in [1usize, 700, 4096] {
        let mut out = Vec::new();
        let mut w = FstWaveWriter::new(Cursor::new(&mut out), sigs, &VcdOptions::default()).unwrap();
        w.set_flush_bound(bound);
        let (res, _) =
            run_with_sink(&Config::default(), &s, pressure, &RunOptions::default(), &mut w).expect("run into the sink");
        assert!(res.done);
        let blocks = w.blocks_written();
        w.finish().unwrap();
        assert!(blocks >= 3, "bound {bound}: {blocks} blocks flushed");
        assert_same_waves(&format!("bound {bound}"), &vcd, &out);
        let (a, b) = (WaveValues::read(one.clone()), WaveValues::read(out.clone()));
        assert_eq!(a.wave.time_table(), b.wave.time_table(), "bound {bound}: the same time steps");
        eprintln!("bound {bound}: {blocks} blocks flushed + the last, {} bytes (one block: {})", out.len(), one.len());
    }
}

#[test]
fn fst_same_input_same_bytes() {
    let s = torus();
    let opts = RunOptions::default();
    let (a, _) = run_fst(&s, pressure, &opts);
    let (b, _) = run_fst(&s, pressure, &opts);
    assert!(a == b, "two runs give byte-identical files");
    let w = windowed(100, 180, Record::None);
    assert!(run_fst(&s, pressure, &w).0 == run_fst(&s, pressure, &w).0);
    // The header's version and date are fixed strings.
    let text = String::from_utf8_lossy(&a);
    assert!(text.contains(FST_VERSION));
    // Another timescale and period: the same times as the VCD's.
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
    let (c, rc) = run_fst(&s, always, &o);
    assert!(c == run_fst(&s, always, &o).0);
    let (v, _) = run(&s, always, &o);
    assert_same_waves("100 ps, period 2, 3 reset cycles", &v, &c);
    let w = WaveValues::read(c);
    assert_eq!(w.wave.time_table().last().copied(), Some((rc.result.perf.cycles + 3) * 2));
    let ts = w.wave.hierarchy().timescale().unwrap();
    assert_eq!((ts.factor, ts.unit), (100, wellen::TimescaleUnit::PicoSeconds));
}

/// A sink that fails once `cap` bytes have been written (a full disk).
struct Limited {
    cur: Cursor<Vec<u8>>,
    cap: u64,
}

impl Write for Limited {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        if self.cur.position() + b.len() as u64 > self.cap {
            return Err(std::io::Error::other("disk full"));
        }
        self.cur.write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Limited {
    fn seek(&mut self, p: SeekFrom) -> std::io::Result<u64> {
        self.cur.seek(p)
    }
}

#[test]
fn fst_writer_rejects_bad_input() {
    let sigs = [Signal { name: "a.x", width: 3 }, Signal { name: "a.w", width: 64 }];
    let o = VcdOptions::default();
    let new = |s: &[Signal], o: &VcdOptions| FstWaveWriter::new(Cursor::new(Vec::new()), s, o).err();
    assert!(matches!(new(&sigs, &VcdOptions { timescale: 3, ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { period: 5, ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { window: Some((5, 3)), ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { window: Some((0, u64::MAX)), ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { top: "a b".into(), ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&sigs, &VcdOptions { top: "t".repeat(600), ..o.clone() }), Some(VcdError::Options(_))));
    assert!(matches!(new(&[Signal { name: "a..b", width: 1 }], &o), Some(VcdError::BadName(_))));
    let long: &'static str = Box::leak(format!("a.{}", "n".repeat(600)).into_boxed_str());
    assert!(matches!(new(&[Signal { name: long, width: 1 }], &o), Some(VcdError::BadName(_))));
    assert!(matches!(new(&[Signal { name: "a", width: 0 }], &o), Some(VcdError::BadWidth { .. })));
    assert!(matches!(new(&[Signal { name: "a", width: 65 }], &o), Some(VcdError::BadWidth { .. })));
    assert!(matches!(new(&[sigs[0], sigs[0]], &o), Some(VcdError::Duplicate(_))));
    assert!(matches!(new(&[Signal { name: "rst", width: 1 }], &o), Some(VcdError::Duplicate(_))));
    // An output that does not start at 0 (FST patches its header at the start).
    let mut c = Cursor::new(vec![0u8; 10]);
    c.set_position(10);
    assert!(matches!(FstWaveWriter::new(c, &sigs, &o).err(), Some(VcdError::Options(_))));
    // Samples: wrong length, values wider than the signal, cycles out of order, time overflow.
    let mut out = Vec::new();
    let mut w = FstWaveWriter::new(Cursor::new(&mut out), &sigs, &o).unwrap();
    assert!(matches!(w.sample(0, &[1, 2, 3]), Err(VcdError::SampleLength { expected: 2, got: 3, .. })));
    assert!(matches!(w.sample(0, &[8, 0]), Err(VcdError::ValueTooWide { width: 3, value: 8, .. })));
    assert!(matches!(w.sample(1, &[u64::MAX, 0]), Err(VcdError::ValueTooWide { width: 3, .. })));
    assert!(w.sample(4, &[7, u64::MAX]).unwrap(), "64 bits: every value fits");
    assert!(matches!(w.sample(4, &[7, 0]), Err(VcdError::CycleOrder { prev: 4, got: 4 })));
    assert!(matches!(w.skip(3), Err(VcdError::CycleOrder { prev: 4, got: 3 })));
    assert!(matches!(w.skip(5), Err(VcdError::Options(_))), "a cycle in the window must be sampled");
    assert!(w.sample(9, &[0, 1]).unwrap(), "still usable after the errors");
    assert!(matches!(w.sample(u64::MAX, &[7, 0]), Err(VcdError::TimeOverflow(_))));
    let st = w.finish().unwrap();
    assert_eq!((st.cycles, st.first, st.last), (2, Some(4), Some(9)));
    let r = WaveValues::read(out);
    let t = |c: u64| time_of(&o, c).unwrap() + 5;
    assert_eq!(r.num_at("cde_decoder.a.x", t(4)), Some(7));
    assert_eq!(r.num_at("cde_decoder.a.w", t(4)), Some(u64::MAX));
    assert_eq!(r.num_at("cde_decoder.a.w", t(9)), Some(1));
    // Configuration and record errors through run_with_fst.
    let cfg = Config { cmd_queue: 99, ..Config::default() };
    let e = run_with_fst(&cfg, &tetra(), always, &RunOptions::default(), Cursor::new(Vec::new())).unwrap_err();
    assert!(matches!(e, VcdError::Config(_)));
    let opts = RunOptions { record: Record::Signals(vec!["no.such".into()]), ..Default::default() };
    let e = run_with_fst(&Config::default(), &tetra(), always, &opts, Cursor::new(Vec::new())).unwrap_err();
    assert!(matches!(e, VcdError::UnknownSignal(_)));
    // A sink that fills up anywhere in the file: an I/O error back, no panic.
    let (whole, _) = run_fst(&torus(), always, &RunOptions::default());
    let n = whole.len() as u64;
    for cap in [0, 1, 100, 400, n / 2, n - 1] {
        let sink = Limited { cur: Cursor::new(Vec::new()), cap };
        let e = run_with_fst(&Config::default(), &torus(), always, &RunOptions::default(), sink).unwrap_err();
        assert!(matches!(&e, VcdError::Io(io) if io.to_string() == "disk full"), "cap {cap}: {e}");
    }
    let sink = Limited { cur: Cursor::new(Vec::new()), cap: n };
    run_with_fst(&Config::default(), &torus(), always, &RunOptions::default(), sink).expect("exactly enough room");
}

/// Counts the bytes written.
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

/// A real-size run (a torus of about 40,000 triangles under back-pressure, some 51k cycles, every cycle
/// written): the FST against the VCD of the same run, both sizes printed. Byte counts, so the same on
/// every host: 10.3x smaller (26.4 MB of VCD, 2.57 MB of FST) with each signal's changes packed by
/// zlib at level 3 (GTKWave's own pack type; with the crate's LZ4 it was 5.7x), and issue 12's 10x is
/// asserted. Most of the decoder's probes (cycle and command counters, addresses, data words) change
/// every cycle, so the margin is small: a change to the probes or their widths shows here first.
#[test]
fn fst_of_a_real_size_run_is_smaller_than_its_vcd() {
    let mesh = sw::generate::torus_with_holes(200, 100, 12, 4);
    let s = sw::compress(&mesh, &Default::default()).expect("compress").bytes;
    let t = std::time::Instant::now();
    let mut c = Count::default();
    let rv = run_with_vcd(&Config::default(), &s, pressure, &RunOptions::default(), &mut c).unwrap();
    let tv = t.elapsed();
    let t = std::time::Instant::now();
    let (fst, rf) = run_fst(&s, pressure, &RunOptions::default());
    let tf = t.elapsed();
    assert!(rv.result.done);
    assert_eq!(rv.stats.cycles, rf.stats.cycles);
    let ratio = c.0 as f64 / fst.len() as f64;
    eprintln!(
        "real-size run: {} triangles, {} cycles: VCD {} bytes ({:.2} s), FST {} bytes ({:.2} s): {ratio:.1}x smaller",
        mesh.triangles.len(),
        rv.stats.cycles,
        c.0,
        tv.as_secs_f64(),
        fst.len(),
        tf.as_secs_f64()
    );
    assert!(rv.stats.cycles >= 50_000, "{} cycles", rv.stats.cycles);
    assert!(ratio >= 10.0, "FST only {ratio:.1}x smaller than the VCD");
}

// ---------------------------------------------------------------------------------------------------
// The CLI

#[test]
fn cli_sim_writes_fst_with_save_file_window_and_json() {
    let dir = TempDir::new("simfst");
    let obj = write_obj(&dir, "t.obj", &sw::generate::torus_with_holes(24, 12, 3, 2));
    let bft = dir.path("t.bft");
    assert_ok(&cde(&[&"compress", &obj, &"-o", &bft]));
    // --fst alone, a window, a save file, JSON.
    let (fst, gtkw) = (dir.path("t.fst"), dir.path("t.gtkw"));
    let o = cde(&[
        &"sim",
        &bft,
        &"--json",
        &"--fst",
        &fst,
        &"--gtkw",
        &gtkw,
        &"--from-cycle",
        &"100",
        &"--to-cycle",
        &"140",
    ]);
    assert_ok(&o);
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(j["sim_cycles_per_s"].as_f64().unwrap() > 0.0);
    let w = WaveValues::read(std::fs::read(&fst).unwrap());
    assert_eq!(w.wave.hierarchy().file_format(), wellen::FileFormat::Fst);
    let o = VcdOptions::default();
    assert_eq!(w.wave.time_table().last().copied(), time_of(&o, 141));
    assert_eq!(w.num_at("cde_decoder.clk.cycle", time_of(&o, 120).unwrap() + 5), Some(120));
    let g = std::fs::read_to_string(&gtkw).unwrap();
    assert!(g.contains("t.fst\"\n"), "{g}");
    assert!(g.contains("^1 ") && g.contains("@2022\ncde_decoder.dec.opcode[3:0]\n"), "the filters are attached: {g}");
    assert!(!g.contains("_name"), "no name variables in an FST's save file");
    for f in ["t.opcodes.txt", "t.errors.txt", "t.stalls.txt"] {
        assert!(dir.path(f).is_file(), "{f}");
    }
    // --vcd and --fst in one run: the same values; --gtkw then names the VCD.
    let (vcd2, fst2, g2) = (dir.path("b.vcd"), dir.path("b.fst"), dir.path("b.gtkw"));
    assert_ok(&cde(&[&"sim", &bft, &"--vcd", &vcd2, &"--fst", &fst2, &"--gtkw", &g2]));
    assert_same_waves("cli", &std::fs::read(&vcd2).unwrap(), &std::fs::read(&fst2).unwrap());
    assert!(std::fs::read_to_string(&g2).unwrap().contains("b.vcd\"\n"));
    // The same FST as --fst alone (one run feeding both writers changes nothing), and as the library's.
    let fst3 = dir.path("c.fst");
    assert_ok(&cde(&[&"sim", &bft, &"--fst", &fst3]));
    assert!(std::fs::read(&fst2).unwrap() == std::fs::read(&fst3).unwrap());
    let stream = std::fs::read(&bft).unwrap();
    let mut lib = Vec::new();
    run_with_fst(&Config::default(), &stream, always, &RunOptions::default(), Cursor::new(&mut lib)).unwrap();
    assert!(lib == std::fs::read(&fst3).unwrap(), "the CLI writes the library's bytes");
    // Both to the same file: refused before anything runs; --gtkw needs a waveform.
    let o = cde(&[&"sim", &bft, &"--vcd", &fst3, &"--fst", &fst3]);
    assert_eq!(o.status.code(), Some(1));
    let o = cde(&[&"sim", &bft, &"--gtkw", &g2]);
    assert_eq!(o.status.code(), Some(2), "clap usage error");
    // The demo's waveform as FST.
    let out = dir.path("demo");
    let mesh = write_obj(&dir, "m.obj", &sw::generate::torus_with_holes(40, 20, 3, 2));
    assert_ok(&cde(&[&"demo", &"--mesh", &mesh, &"--out", &out, &"--fst"]));
    assert!(out.join("edited.fst").is_file() && !out.join("edited.vcd").exists());
    let g = std::fs::read_to_string(out.join("edited.gtkw")).unwrap();
    assert!(g.contains("edited.fst\"\n") && !g.contains("_name"), "{g}");
    let w = WaveValues::read(std::fs::read(out.join("edited.fst")).unwrap());
    assert!(w.wave.time_table().len() > 1000);
}
