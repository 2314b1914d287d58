//! Streams, runs and expected values shared by the waveform tests (vcd.rs, gtkwave.rs).

use rtl_model::stream::{build, RefForm, Spec, C};
use rtl_model::{signals, Config, Signal};
use std::collections::HashMap;
use std::io::Cursor;
use std::path::PathBuf;
use testbench::vcd_out::*;

pub fn tetra() -> Vec<u8> {
    build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End])
}

pub fn close_right() -> Vec<u8> {
    let mut c = vec![C::start(), C::new(), C::new(), C::new(), C::cr(), C::cl()];
    c.extend(std::iter::repeat_n(C::Null, 4));
    c.push(C::End);
    build(&Spec::plain(6), &c)
}

/// A REF whose target sits in the frontier RAM: exercises the RAM ports and the read-ahead.
pub fn ref_ram() -> Vec<u8> {
    let mut c = vec![C::start()];
    c.extend(std::iter::repeat_n(C::new(), 40));
    c.push(C::Ref { d: 20, kr: true, kl: true, st: false, form: RefForm::General });
    c.extend(std::iter::repeat_n(C::Null, 40));
    c.push(C::End);
    build(&Spec::plain(43), &c)
}

pub fn deleted() -> Vec<u8> {
    let mut sp = Spec::plain(4);
    sp.status_bits = true;
    build(&sp, &[C::start(), C::New { st: true }, C::cl(), C::CloseBoth { st: true }, C::End])
}

pub fn torus() -> Vec<u8> {
    sw::compress(&sw::generate::torus(8, 5), &Default::default()).expect("compress the torus").bytes
}

pub fn streams() -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("tetra", tetra()),
        ("close_right", close_right()),
        ("ref_ram", ref_ram()),
        ("deleted", deleted()),
        ("torus", torus()),
    ]
}

/// A fixed back-pressure pattern on both output ports.
pub fn pressure(c: u64) -> (bool, bool) {
    (c % 7 != 3 && c % 11 != 5, c % 5 != 1)
}

pub fn always(_: u64) -> (bool, bool) {
    (true, true)
}

pub fn run(stream: &[u8], ready: fn(u64) -> (bool, bool), opts: &RunOptions) -> (Vec<u8>, VcdRun) {
    let mut out = Vec::new();
    let r = run_with_vcd(&Config::default(), stream, ready, opts, &mut out).expect("run with VCD");
    assert!(r.result.done, "the run ends done: {:?}", r.result.error);
    (out, r)
}

pub fn windowed(from: u64, to: u64, record: Record) -> RunOptions {
    RunOptions {
        vcd: VcdOptions { window: Some((from, to)), ..VcdOptions::default() },
        record,
        collect: false,
        max_cycles: None,
    }
}

/// Number of `string` variables the default layout adds (every source and gate exists in the model).
pub fn derived_count() -> usize {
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
pub enum Val {
    Num(u64),
    Str(String),
}

pub fn expected(sigs: &[Signal], row: &[u64]) -> HashMap<String, Val> {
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

pub fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cde-vcd-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A VCD or an FST loaded by wellen, every signal.
pub struct WaveValues {
    pub wave: wellen::simple::Waveform,
    pub vars: HashMap<String, wellen::SignalRef>,
}

impl WaveValues {
    pub fn read(bytes: Vec<u8>) -> WaveValues {
        let mut wave = wellen::simple::read_from_reader(Cursor::new(bytes)).expect("wellen reads the file");
        let h = wave.hierarchy();
        let vars: HashMap<String, wellen::SignalRef> =
            h.all_vars().map(|r| (h[r].full_name(h), h[r].signal_ref())).collect();
        let refs: Vec<wellen::SignalRef> = vars.values().copied().collect();
        wave.load_signals(&refs);
        WaveValues { wave, vars }
    }

    /// The value of `path` at time `t` as text: a bit string for bit vectors, the text for strings.
    pub fn at(&self, path: &str, t: u64) -> Option<String> {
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

    pub fn num_at(&self, path: &str, t: u64) -> Option<u64> {
        u64::from_str_radix(&self.at(path, t)?, 2).ok()
    }
}
