//! GTKWave itself reads the model's VCDs and FSTs (`xvfb-run -a gtkwave -S tests/gtkwave/probe.tcl`): the values
//! at marker times, and the save file with its groups, formats and translate filters (opcodes by name).
//! Without `gtkwave` or `xvfb-run` the test is skipped with a reason, except under `CI=true`. The save
//! files' text is checked here too.

use rtl_model::signals;
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;
use testbench::gtkw::{fac_name, gtkw_files, translate_filter, write_gtkw, Filters, GtkwOptions};
use testbench::vcd_check::check_bytes;
use testbench::vcd_out::*;

mod common;
use common::waves::*;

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
        let want_name =
            if row[idx("fc.retire")] == 1 { op_name(row[idx("fc.retire_opcode")]).unwrap() } else { NO_NAME };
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

/// GTKWave on the FST of the same runs: every facility and value without a save file, then a window
/// with the save file made for an FST (no name variables; the translate filters name the buses).
#[test]
fn gtkwave_reads_the_fst_and_its_save_file() {
    if !gtkwave_or_skip("gtkwave_reads_the_fst_and_its_save_file") {
        return;
    }
    let sigs = signals();
    let o = VcdOptions::default();
    let dir = scratch("gtkwave-fst");
    let s = ref_ram();
    let fst_run = |opts: &RunOptions| {
        let mut out = Vec::new();
        let r =
            run_with_fst(&rtl_model::Config::default(), &s, pressure, opts, std::io::Cursor::new(&mut out)).unwrap();
        (out, r)
    };
    // 1. The whole run, every facility, values at mid-cycle markers.
    let (bytes, r) = fst_run(&RunOptions { record: Record::All, ..RunOptions::default() });
    let fst = dir.join("ref_ram.fst");
    std::fs::write(&fst, &bytes).unwrap();
    let rec = &r.recorded;
    let cycles: Vec<u64> = rec.cycles.iter().copied().step_by(7).chain(rec.cycles.last().copied()).collect();
    let mut times: Vec<u64> = cycles.iter().map(|&c| time_of(&o, c).unwrap() + o.period / 2).collect();
    times.push(o.period / 2);
    let p = gtkwave_probe(&fst, None, &times, None);
    assert_eq!(p.facs.len(), sigs.len() + 2, "GTKWave sees every signal, clk and rst: {:?}", p.facs);
    let mut compared = 0;
    for &c in &cycles {
        let want = expected(sigs, rec.row(rec.cycles.binary_search(&c).unwrap()));
        let t = time_of(&o, c).unwrap() + o.period / 2;
        for fac in &p.facs {
            let got = p.vals.get(&(t, fac.clone())).unwrap_or_else(|| panic!("no value of {fac} at {t}"));
            let Some(Val::Num(w)) = want.get(strip_range(fac)) else { panic!("unexpected facility {fac}") };
            let g = u64::from_str_radix(got, 16).unwrap_or_else(|_| panic!("{fac} at {t}: {got:?}"));
            assert_eq!(g, *w, "{fac} in cycle {c} (GTKWave shows {got})");
            compared += 1;
        }
    }
    assert!(compared > 1000, "{compared} values compared");
    let t = o.period / 2;
    assert_eq!(p.vals[&(t, "cde_decoder.rst".to_string())], "1");
    assert!(p.vals[&(t, "cde_decoder.frontier.head[23:0]".to_string())].chars().all(|c| c == 'x'));
    eprintln!(
        "gtkwave fst: {} facilities, {} markers, {compared} values equal to the model's",
        p.facs.len(),
        cycles.len()
    );

    // 2. A window with the FST's save file and translate filters.
    let (from, to) = (40, 130);
    let (wbytes, wr) = fst_run(&windowed(from, to, Record::All));
    let wfst = dir.join("window.fst");
    std::fs::write(&wfst, &wbytes).unwrap();
    let gpath = dir.join("window.gtkw");
    let vopts = VcdOptions { names: false, ..windowed(from, to, Record::None).vcd };
    let files = gtkw_files(&wfst, &gpath, sigs, &vopts);
    std::fs::write(&gpath, &files.gtkw).unwrap();
    for (fp, text) in &files.filters {
        std::fs::write(fp, text).unwrap();
    }
    let names: Vec<String> =
        [("dec.opcode", 4), ("cmdq.head_opcode", 4), ("err.code", 4), ("fc.stall_cause", 3), ("frontier.len", 25)]
            .iter()
            .map(|(n, w)| fac_name(&format!("{TOP_SCOPE}.{n}"), *w))
            .collect();
    let rec = &wr.recorded;
    let wcycles: Vec<u64> = rec.cycles.iter().copied().step_by(3).collect();
    let times: Vec<u64> = wcycles.iter().map(|&c| time_of(&o, c).unwrap() + o.period / 2).collect();
    let p = gtkwave_probe(&wfst, Some(&gpath), &times, Some(&names));
    assert_eq!(p.start, time_of(&o, from).unwrap(), "[timestart] is the window's first cycle");
    // Traces: one per signal (no name variables), clk, rst, two blank traces per stage group. GTKWave
    // 3.3.118 does not restore `cde_decoder.clk.cycle` from a save file on an FST (a scope and a
    // variable both named `clk` under the top scope; it also fails on a save file it wrote itself),
    // though the facility is there (part 1 reads it).
    let stages: std::collections::BTreeSet<&str> =
        sigs.iter().filter(|x| x.name != "clk.cycle").map(|x| x.name.split('.').next().unwrap()).collect();
    let want = sigs.len() + 2 + 2 * stages.len();
    // clk.cycle's trace comes right after clk and rst (err.cycle shows by the same name in its group).
    let has_cycle = p.traces.get(2).is_some_and(|(n, _)| n == "cycle[63:0]");
    assert_eq!(p.traces.len() + usize::from(!has_cycle), want, "{:?}", p.traces);
    let flags: HashMap<&str, u64> = p.traces.iter().map(|(n, f)| (n.as_str(), *f)).collect();
    assert_eq!(flags.get("opcode[3:0]"), Some(&0x2022), "dec.opcode through the translate filter");
    assert!(!p.traces.iter().any(|(n, _)| n.ends_with("_name")), "no name variables");
    let idx = |n: &str| sigs.iter().position(|x| x.name == n).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    for (&c, &t) in wcycles.iter().zip(&times) {
        let row = rec.row(rec.cycles.binary_search(&c).unwrap());
        let get = |n: &str, w: u32| p.vals[&(t, fac_name(&format!("{TOP_SCOPE}.{n}"), w))].clone();
        for n in ["dec.opcode", "cmdq.head_opcode"] {
            let want = op_name(row[idx(n)]).unwrap();
            assert_eq!(get(n, 4), want, "{n} by name in cycle {c}");
            seen.insert(want);
        }
        assert_eq!(get("err.code", 4), error_name(row[idx("err.code")]).unwrap());
        assert_eq!(get("fc.stall_cause", 3), stall_name(row[idx("fc.stall_cause")]).unwrap());
        assert_eq!(get("frontier.len", 25), row[idx("frontier.len")].to_string(), "decimal");
    }
    assert!(seen.contains("NEW") && seen.len() >= 2, "{seen:?}");
    eprintln!(
        "gtkwave fst save file: {} traces{}, opcode names seen on the buses: {seen:?}",
        p.traces.len(),
        if has_cycle { "" } else { " (clk.cycle not restored by this GTKWave)" }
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
