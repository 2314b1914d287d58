//! The waveform half of the testbench (issue 5): VCDs of the cycle model's probe signals and GTKWave
//! save files.
//!
//! * Our checker (`vcd_check`) accepts every file, on hand-built streams and a compressed torus, with
//!   the downstream always ready and with back-pressure; the same input gives the same bytes; a
//!   windowed file starts at its window and is smaller.
//! * An independent reader, the `wellen` crate, reads back every variable at every cycle of a window:
//!   the model's own samples (recorded by the run) must come out.
//! * GTKWave itself (`xvfb-run -a gtkwave -S tests/gtkwave/probe.tcl`) reads the values at marker
//!   times, and loads the save file with its groups, formats and translate filters (opcodes by name).
//!   Without `gtkwave` or `xvfb-run` the test is skipped with a reason, except under `CI=true`.
//! * The writer's and the checker's error cases, and an exact small file.

use rtl_model::stream::{build, RefForm, Spec, C};
use rtl_model::{signals, Config, Signal};
use std::collections::HashMap;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::process::Command;
use testbench::gtkw::{fac_name, gtkw_files, translate_filter, write_gtkw, Filters, GtkwOptions};
use testbench::vcd_check::{check_bytes, check_file, CheckErrorKind};
use testbench::vcd_out::*;

// ---------------------------------------------------------------------------------------------------
// Streams and runs

fn tetra() -> Vec<u8> {
    build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End])
}

fn close_right() -> Vec<u8> {
    let mut c = vec![C::start(), C::new(), C::new(), C::new(), C::cr(), C::cl()];
    c.extend(std::iter::repeat_n(C::Null, 4));
    c.push(C::End);
    build(&Spec::plain(6), &c)
}

/// A REF whose target sits in the frontier RAM: exercises the RAM ports and the read-ahead.
fn ref_ram() -> Vec<u8> {
    let mut c = vec![C::start()];
    c.extend(std::iter::repeat_n(C::new(), 40));
    c.push(C::Ref { d: 20, kr: true, kl: true, st: false, form: RefForm::General });
    c.extend(std::iter::repeat_n(C::Null, 40));
    c.push(C::End);
    build(&Spec::plain(43), &c)
}

fn deleted() -> Vec<u8> {
    let mut sp = Spec::plain(4);
    sp.status_bits = true;
    build(&sp, &[C::start(), C::New { st: true }, C::cl(), C::CloseBoth { st: true }, C::End])
}

fn torus() -> Vec<u8> {
    sw::compress(&sw::generate::torus(8, 5), &Default::default()).expect("compress the torus").bytes
}

fn streams() -> Vec<(&'static str, Vec<u8>)> {
    vec![("tetra", tetra()), ("close_right", close_right()), ("ref_ram", ref_ram()), ("deleted", deleted()), ("torus", torus())]
}

/// A fixed back-pressure pattern on both output ports.
fn pressure(c: u64) -> (bool, bool) {
    (c % 7 != 3 && c % 11 != 5, c % 5 != 1)
}

fn always(_: u64) -> (bool, bool) {
    (true, true)
}

fn run(stream: &[u8], ready: fn(u64) -> (bool, bool), opts: &RunOptions) -> (Vec<u8>, VcdRun) {
    let mut out = Vec::new();
    let r = run_with_vcd(&Config::default(), stream, ready, opts, &mut out).expect("run with VCD");
    assert!(r.result.done, "the run ends done: {:?}", r.result.error);
    (out, r)
}

fn windowed(from: u64, to: u64, record: Record) -> RunOptions {
    RunOptions { vcd: VcdOptions { window: Some((from, to)), ..VcdOptions::default() }, record, collect: false, max_cycles: None }
}

/// Number of `string` variables the default layout adds (every source and gate exists in the model).
fn derived_count() -> usize {
    DERIVED
        .iter()
        .filter(|d| {
            signals().iter().any(|s| s.name == d.source) && d.gate.is_none_or(|g| signals().iter().any(|s| s.name == g))
        })
        .count()
}

/// The expected value of every variable of the file in a cycle, from the model's samples: numbers for
/// buses and bits, names for the `string` variables.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Val {
    Num(u64),
    Str(String),
}

fn expected(sigs: &[Signal], row: &[u64]) -> HashMap<String, Val> {
    let mut m = HashMap::new();
    let idx = |n: &str| sigs.iter().position(|s| s.name == n);
    for (s, &v) in sigs.iter().zip(row) {
        m.insert(format!("{TOP_SCOPE}.{}", s.name), Val::Num(v));
    }
    for d in DERIVED {
        let Some(si) = idx(d.source) else { continue };
        let on = match d.gate {
            Some(g) => match idx(g) {
                Some(gi) => row[gi] != 0,
                None => continue,
            },
            None => true,
        };
        let name = if on { d.table.name(row[si]).unwrap_or("?").to_string() } else { NO_NAME.to_string() };
        m.insert(format!("{TOP_SCOPE}.{}", d.name), Val::Str(name));
    }
    m.insert(format!("{TOP_SCOPE}.{CLK}"), Val::Num(0)); // mid-cycle: the clock is low
    m.insert(format!("{TOP_SCOPE}.{RST}"), Val::Num(0));
    m
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cde-vcd-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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
            for d in ["dec.opcode_name", "fc.retire_opcode_name", "cmdq.head_opcode_name", "fc.stall_name", "err.code_name"] {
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
        vcd: VcdOptions { timescale: 100, unit: TimescaleUnit::PS, period: 2, reset_cycles: 3, ..VcdOptions::default() },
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

/// A VCD loaded by wellen, every signal.
struct WaveValues {
    wave: wellen::simple::Waveform,
    vars: HashMap<String, wellen::SignalRef>,
}

impl WaveValues {
    fn read(bytes: Vec<u8>) -> WaveValues {
        let mut wave = wellen::simple::read_from_reader(Cursor::new(bytes)).expect("wellen reads the VCD");
        let h = wave.hierarchy();
        let vars: HashMap<String, wellen::SignalRef> =
            h.all_vars().map(|r| (h[r].full_name(h), h[r].signal_ref())).collect();
        let refs: Vec<wellen::SignalRef> = vars.values().copied().collect();
        wave.load_signals(&refs);
        WaveValues { wave, vars }
    }

    /// The value of `path` at time `t` as text: a bit string for bit vectors, the text for strings.
    fn at(&self, path: &str, t: u64) -> Option<String> {
        let r = *self.vars.get(path)?;
        let tt = self.wave.time_table();
        let idx = tt.partition_point(|&x| x <= t).checked_sub(1)?;
        let sig = self.wave.get_signal(r)?;
        let off = sig.get_offset(idx as wellen::TimeTableIdx)?;
        match sig.get_value_at(&off, off.elements - 1) {
            wellen::SignalValueRef::BitVec(b) => Some(b.bit_string()),
            wellen::SignalValueRef::String(s) => Some(s.to_string()),
            other => Some(format!("{other:?}")),
        }
    }

    fn num_at(&self, path: &str, t: u64) -> Option<u64> {
        u64::from_str_radix(&self.at(path, t)?, 2).ok()
    }
}

#[test]
fn wellen_reads_back_the_model_samples() {
    let sigs = signals();
    let o = VcdOptions::default();
    for (name, s, window) in
        [("ref_ram", ref_ram(), None), ("deleted", deleted(), None), ("torus", torus(), Some((50, 170)))]
    {
        let opts = RunOptions { vcd: VcdOptions { window, ..VcdOptions::default() }, record: Record::All, collect: false, max_cycles: None };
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
        let names: std::collections::HashSet<String> =
            rec.cycles.iter().filter_map(|&c| w.at("cde_decoder.fc.retire_opcode_name", time_of(&o, c).unwrap() + 5)).collect();
        assert!(names.contains("NEW"), "{name}: {names:?}");
    }
}

// ---------------------------------------------------------------------------------------------------
// GTKWave

/// Whether GTKWave can run headless here; skips with a reason (fails under CI=true) when not.
fn gtkwave_or_skip(test: &str) -> bool {
    let have = |c: &str| {
        Command::new("sh").arg("-c").arg(format!("command -v {c} >/dev/null")).status().is_ok_and(|s| s.success())
    };
    let missing: Vec<&str> = ["gtkwave", "xvfb-run"].into_iter().filter(|c| !have(c)).collect();
    if missing.is_empty() {
        return true;
    }
    let why = format!("{} not installed (apt-get install gtkwave xvfb)", missing.join(" and "));
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{test}: {why}; CI=true requires it (.ci/run installs it)");
    }
    eprintln!("{test}: skipped: {why}");
    false
}

struct Probe {
    facs: Vec<String>,
    traces: Vec<(String, u64)>,
    start: u64,
    /// (time, name) -> value as GTKWave shows it.
    vals: HashMap<(u64, String), String>,
}

/// Runs `tests/gtkwave/probe.tcl` in GTKWave under a virtual X server on `vcd` (and `gtkw`).
fn gtkwave_probe(vcd: &Path, gtkw: Option<&Path>, times: &[u64], names: Option<&[String]>) -> Probe {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gtkwave/probe.tcl");
    let mut cmd = Command::new("timeout");
    cmd.args(["300", "xvfb-run", "-a", "gtkwave", "-S"]).arg(&script).arg(vcd);
    if let Some(g) = gtkw {
        cmd.arg(g);
    }
    cmd.env("CDE_PROBE_TIMES", times.iter().map(u64::to_string).collect::<Vec<_>>().join(" "));
    if let Some(n) = names {
        cmd.env("CDE_PROBE_NAMES", n.join(" "));
    }
    let out = cmd.output().expect("run xvfb-run gtkwave");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        stdout.lines().any(|l| l == "END"),
        "gtkwave did not finish the script (status {:?})\nstdout:\n{stdout}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let mut p = Probe { facs: Vec::new(), traces: Vec::new(), start: u64::MAX, vals: HashMap::new() };
    for l in stdout.lines() {
        let f: Vec<&str> = l.splitn(4, ' ').collect();
        match f.as_slice() {
            ["FAC", n] => p.facs.push(n.to_string()),
            ["TRACE", _, n, fl] => p.traces.push((n.to_string(), fl.parse().unwrap())),
            ["START", t] => p.start = t.parse().unwrap(),
            ["VAL", t, n, v] => {
                p.vals.insert((t.parse().unwrap(), n.to_string()), v.to_string());
            }
            ["VAL", t, n] => {
                p.vals.insert((t.parse().unwrap(), n.to_string()), String::new());
            }
            _ => {}
        }
    }
    p
}

/// GTKWave's facility name -> our variable path (`cde_decoder.dec.opcode[3:0]` -> `cde_decoder.dec.opcode`).
fn strip_range(fac: &str) -> &str {
    match fac.find('[') {
        Some(i) => &fac[..i],
        None => fac,
    }
}

#[test]
fn gtkwave_reads_the_model_values() {
    if !gtkwave_or_skip("gtkwave_reads_the_model_values") {
        return;
    }
    let sigs = signals();
    let o = VcdOptions::default();
    let dir = scratch("gtkwave");
    let s = ref_ram();
    // 1. The whole run, every facility added by the script, values at mid-cycle markers.
    let (bytes, r) = run(&s, pressure, &RunOptions { record: Record::All, ..RunOptions::default() });
    let vcd = dir.join("ref_ram.vcd");
    std::fs::write(&vcd, &bytes).unwrap();
    let rec = &r.recorded;
    let retire = sigs.iter().position(|x| x.name == "fc.retire").unwrap();
    let mut cycles: Vec<u64> = vec![0, 1, 30];
    // Every cycle that retires a command, up to a few dozen, and the last one.
    cycles.extend(rec.cycles.iter().enumerate().filter(|(k, _)| rec.row(*k)[retire] == 1).map(|(_, &c)| c).take(40));
    cycles.push(*rec.cycles.last().unwrap());
    cycles.sort_unstable();
    cycles.dedup();
    let mut times: Vec<u64> = cycles.iter().map(|&c| time_of(&o, c).unwrap() + o.period / 2).collect();
    times.push(o.period / 2); // the reset cycle
    let p = gtkwave_probe(&vcd, None, &times, None);
    assert_eq!(p.facs.len(), sigs.len() + derived_count() + 2, "GTKWave sees every variable: {:?}", p.facs);
    let mut compared = 0;
    for &c in &cycles {
        let k = rec.cycles.binary_search(&c).unwrap();
        let want = expected(sigs, rec.row(k));
        let t = time_of(&o, c).unwrap() + o.period / 2;
        for fac in &p.facs {
            let got = p.vals.get(&(t, fac.clone())).unwrap_or_else(|| panic!("no value of {fac} at {t}"));
            let w = want.get(strip_range(fac)).unwrap_or_else(|| panic!("unexpected facility {fac}"));
            match w {
                Val::Num(v) => {
                    let g = u64::from_str_radix(got, 16).unwrap_or_else(|_| panic!("{fac} at {t}: {got:?}"));
                    assert_eq!(g, *v, "{fac} in cycle {c} (GTKWave shows {got})");
                }
                Val::Str(v) => assert_eq!(got, v, "{fac} in cycle {c}"),
            }
            compared += 1;
        }
    }
    assert!(compared > 1000, "{compared} values compared");
    let t = o.period / 2;
    assert_eq!(p.vals[&(t, "cde_decoder.rst".to_string())], "1");
    assert!(p.vals[&(t, "cde_decoder.frontier.head[23:0]".to_string())].chars().all(|c| c == 'x'));
    eprintln!("gtkwave: {} facilities, {} markers, {compared} values equal to the model's", p.facs.len(), cycles.len());

    // 2. A window with its save file and translate filters: groups, formats, names on the buses.
    let (from, to) = (40, 130);
    let (wbytes, wr) = run(&s, pressure, &windowed(from, to, Record::All));
    let wvcd = dir.join("window.vcd");
    std::fs::write(&wvcd, &wbytes).unwrap();
    let gpath = dir.join("window.gtkw");
    let files = gtkw_files(&wvcd, &gpath, sigs, &windowed(from, to, Record::None).vcd);
    std::fs::write(&gpath, &files.gtkw).unwrap();
    assert_eq!(files.filters.len(), 3);
    for (fp, text) in &files.filters {
        std::fs::write(fp, text).unwrap();
    }
    let names: Vec<String> = [
        ("dec.opcode", 4),
        ("fc.retire_opcode", 4),
        ("cmdq.head_opcode", 4),
        ("err.code", 4),
        ("fc.stall_cause", 3),
        ("fc.retire_opcode_name", 1),
        ("frontier.len", 25),
        ("clk.cycle", 64),
    ]
    .iter()
    .map(|(n, w)| fac_name(&format!("{TOP_SCOPE}.{n}"), *w))
    .collect();
    let rec = &wr.recorded;
    let wcycles: Vec<u64> = rec.cycles.iter().copied().step_by(3).collect();
    let times: Vec<u64> = wcycles.iter().map(|&c| time_of(&o, c).unwrap() + o.period / 2).collect();
    let p = gtkwave_probe(&wvcd, Some(&gpath), &times, Some(&names));
    assert_eq!(p.start, time_of(&o, from).unwrap(), "[timestart] is the window's first cycle");
    // Traces: one per signal and name variable, plus two blank traces per stage group.
    let stages: std::collections::BTreeSet<&str> =
        sigs.iter().filter(|x| x.name != "clk.cycle").map(|x| x.name.split('.').next().unwrap()).collect();
    assert_eq!(p.traces.len(), sigs.len() + derived_count() + 2 + 2 * stages.len());
    let flags: HashMap<&str, u64> = p.traces.iter().map(|(n, f)| (n.as_str(), *f)).collect();
    assert_eq!(flags.get("opcode[3:0]"), Some(&0x2022), "dec.opcode through the translate filter");
    assert_eq!(flags.get("clk"), Some(&0x28));
    assert_eq!(p.traces.iter().filter(|(n, f)| n == "dec" && *f == 0x80_0200).count(), 1, "dec group begin");
    assert_eq!(p.traces.iter().filter(|(n, f)| n == "fram" && *f == 0xC0_0200).count(), 1, "fram group, closed");
    assert_eq!(p.traces.iter().filter(|(_, f)| *f == 0x100_0200).count(), stages.len(), "group ends");
    let idx = |n: &str| sigs.iter().position(|x| x.name == n).unwrap();
    let mut seen_names = std::collections::HashSet::new();
    for (&c, &t) in wcycles.iter().zip(&times) {
        let row = rec.row(rec.cycles.binary_search(&c).unwrap());
        let get = |n: &str, w: u32| p.vals[&(t, fac_name(&format!("{TOP_SCOPE}.{n}"), w))].clone();
        for n in ["dec.opcode", "fc.retire_opcode", "cmdq.head_opcode"] {
            let want = op_name(row[idx(n)]).unwrap();
            assert_eq!(get(n, 4), want, "{n} by name in cycle {c}");
            seen_names.insert(want);
        }
        assert_eq!(get("err.code", 4), error_name(row[idx("err.code")]).unwrap());
        assert_eq!(get("fc.stall_cause", 3), stall_name(row[idx("fc.stall_cause")]).unwrap());
        let want_name = if row[idx("fc.retire")] == 1 { op_name(row[idx("fc.retire_opcode")]).unwrap() } else { NO_NAME };
        assert_eq!(get("fc.retire_opcode_name", 1), want_name);
        assert_eq!(get("frontier.len", 25), row[idx("frontier.len")].to_string(), "decimal");
        assert_eq!(get("clk.cycle", 64), c.to_string(), "decimal");
    }
    assert!(seen_names.contains("NEW") && seen_names.len() >= 2, "{seen_names:?}");
    eprintln!(
        "gtkwave save file: {} traces, window from #{}, opcode names seen on the buses: {:?}",
        p.traces.len(),
        p.start,
        {
            let mut v: Vec<_> = seen_names.into_iter().collect();
            v.sort();
            v
        }
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------------
// GTKWave save files and filters (text only)

#[test]
fn save_file_is_deterministic_and_names_only_real_facilities() {
    let sigs = signals();
    let (bytes, _) = run(&tetra(), always, &windowed(10, 40, Record::None));
    let sum = check_bytes(&bytes).unwrap();
    let facs: std::collections::HashSet<String> = sum.vars.iter().map(|v| fac_name(&v.path, v.width)).collect();
    let opts = GtkwOptions {
        vcd: windowed(10, 40, Record::None).vcd,
        filters: Filters { op: Some("/f/op.txt".into()), error: Some("/f/err.txt".into()), stall: None },
        ..GtkwOptions::default()
    };
    let g = write_gtkw(Path::new("/x/run.vcd"), sigs, &opts);
    assert_eq!(g, write_gtkw(Path::new("/x/run.vcd"), sigs, &opts));
    assert!(g.contains("[dumpfile] \"/x/run.vcd\"\n"));
    assert!(g.contains(&format!("[timestart] {}\n", time_of(&opts.vcd, 10).unwrap())));
    assert!(g.contains("^1 /f/op.txt\n@2022\ncde_decoder.dec.opcode[3:0]\n"), "{g}");
    assert!(g.contains("^2 /f/err.txt\n"));
    assert!(g.contains("@800200\n-dec\n"));
    assert!(g.contains("@1000200\n-dec\n"));
    assert!(g.contains("@c00200\n-fram\n"));
    assert!(!g.contains("GTKWave Analyzer"), "no version");
    let (mut begins, mut ends) = (0, 0);
    let mut prev_flag = "";
    for l in g.lines() {
        if let Some(f) = l.strip_prefix('@') {
            prev_flag = f;
            continue;
        }
        if l.starts_with('[') || l.starts_with('*') || l.starts_with('^') {
            continue;
        }
        if let Some(_grp) = l.strip_prefix('-') {
            match prev_flag {
                "800200" | "c00200" => begins += 1,
                "1000200" => ends += 1,
                other => panic!("blank trace {l} with flags {other}"),
            }
            continue;
        }
        assert!(facs.contains(l), "{l} is not a facility of the VCD");
    }
    assert_eq!(begins, ends);
    assert!(begins >= 10);

    let f = translate_filter(NameTable::Op, 4);
    assert!(f.starts_with('#'));
    for line in ["0 NEW", "1 CLOSE_RIGHT", "3 REF", "7 START", "8 END", "F FAULT"] {
        assert!(f.lines().any(|l| l == line), "{line} in\n{f}");
    }
    let e = translate_filter(NameTable::Error, 8);
    assert!(e.lines().any(|l| l == "02 integrity"), "{e}");
    assert!(e.lines().any(|l| l == "0D watchdog"), "{e}");
    let st = translate_filter(NameTable::Stall, 3);
    assert!(st.lines().any(|l| l == "3 frontier_hazard"), "{st}");
    assert_eq!(op_name(3), Some("REF"));
    assert_eq!(op_name(9), None);
    assert_eq!(error_name(2), Some("integrity"));
    assert_eq!(stall_name(1), Some("input_starvation"));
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
