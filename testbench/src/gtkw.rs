//! GTKWave save files (`.gtkw`) for the VCDs of [`crate::vcd_out`], and the translate filter files
//! that show opcodes, error codes and stall causes by name.
//!
//! A save file names the dump (`[dumpfile]`), the first time shown (`[timestart]`: the window's first
//! cycle), and the traces: `clk`, `rst` and `clk.cycle` first, then one group per stage (the first part
//! of the signal name: `dec`, `frontier`, `fram`, ...) in the order of the signal list, each signal
//! followed by its name variable if it has one (`dec.opcode_name`, see [`crate::vcd_out::DERIVED`]).
//! Groups are written as GTKWave writes them: a blank trace `@800200` (group begin; `@c00200` when the
//! group starts closed) named `-stage`, the traces, then `@1000200` / `-stage` (group end).
//!
//! Formats: 1-bit signals binary (`@28`); buses decimal (`@24`) except addresses, data words and CRCs
//! in hex (`@22`); the opcode, error-code and stall-cause buses in hex through a translate filter file
//! (`^N FILE` then `@2022`) when one is given, so GTKWave shows `REF`, `CLOSE_LEFT`, `integrity` on the
//! numeric bus; the `string` name variables need no filter. The text is deterministic: no date, no
//! version, no file sizes or times.

use crate::vcd_out::{time_of, NameTable, VcdOptions, CLK, DERIVED, RST};
use rtl_model::Signal;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// GTKWave trace flags (`TR_*` of GTKWave's source), as written after `@` in hex.
mod flag {
    pub const HEX: u32 = 0x2;
    pub const DEC: u32 = 0x4;
    pub const BIN: u32 = 0x8;
    pub const RJUSTIFY: u32 = 0x20;
    pub const BLANK: u32 = 0x200;
    pub const FTRANSLATED: u32 = 0x2000;
    pub const CLOSED: u32 = 0x40_0000;
    pub const GRP_BEGIN: u32 = 0x80_0000;
    pub const GRP_END: u32 = 0x100_0000;
}

/// Translate filter files for the numeric buses, by value set. Paths are written into the save file
/// as given (GTKWave opens them relative to its working directory unless absolute).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Filters {
    /// Opcodes ([`NameTable::Op`]): `dec.opcode`, `cmdq.head_opcode`, `fc.retire_opcode`.
    pub op: Option<PathBuf>,
    /// Error codes ([`NameTable::Error`]): `err.code`.
    pub error: Option<PathBuf>,
    /// Stall causes ([`NameTable::Stall`]): `fc.stall_cause`.
    pub stall: Option<PathBuf>,
}

impl Filters {
    fn get(&self, t: NameTable) -> Option<&Path> {
        match t {
            NameTable::Op => self.op.as_deref(),
            NameTable::Error => self.error.as_deref(),
            NameTable::Stall => self.stall.as_deref(),
        }
    }
}

/// What a save file shows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GtkwOptions {
    /// The layout of the VCD it goes with (top scope, times, window, name variables).
    pub vcd: VcdOptions,
    /// Translate filters for the numeric opcode / error / stall buses (none: plain hex).
    pub filters: Filters,
    /// Stages whose group starts closed.
    pub closed: Vec<String>,
}

/// The stages closed by default: the memory side and the RAM ports (many signals, rarely looked at first).
pub const DEFAULT_CLOSED: &[&str] = &["mem", "fetch", "crc", "cfifo", "vfifo", "fram", "perf"];

impl Default for GtkwOptions {
    fn default() -> Self {
        GtkwOptions {
            vcd: VcdOptions::default(),
            filters: Filters::default(),
            closed: DEFAULT_CLOSED.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// GTKWave's name for a VCD variable: `scope.name` for 1-bit and `string` variables,
/// `scope.name[w-1:0]` for buses.
pub fn fac_name(path: &str, width: u32) -> String {
    if width > 1 {
        format!("{path}[{}:0]", width - 1)
    } else {
        path.to_string()
    }
}

/// Hex digits GTKWave shows for a `width`-bit bus (it pads to the full width).
fn hex_digits(width: u8) -> usize {
    (width as usize).div_ceil(4).max(1)
}

/// A translate filter file for the value set `table` on a `width`-bit bus shown in hex: one line
/// `VALUE NAME` per value (VALUE in hex, padded as GTKWave shows it), after a `#` comment.
pub fn translate_filter(table: NameTable, width: u8) -> String {
    let d = hex_digits(width);
    let mut s =
        format!("# cde: {} names for a {width}-bit bus shown in hex (GTKWave translate filter)\n", table_label(table));
    for (v, name) in table.entries() {
        if width >= 64 || v >> width == 0 {
            let _ = writeln!(s, "{v:0d$X} {name}");
        }
    }
    s
}

fn table_label(t: NameTable) -> &'static str {
    match t {
        NameTable::Op => "opcode",
        NameTable::Error => "error code",
        NameTable::Stall => "stall cause",
    }
}

/// The translate filter files a save file for `signals` can use, with the file names
/// [`gtkw_files`] gives them: `(table, width, suggested file suffix)`. One per value set; the width
/// is that of the first source bus of the set (all opcode buses are 4 bits wide).
fn filter_widths(signals: &[Signal]) -> Vec<(NameTable, u8, &'static str)> {
    let mut v: Vec<(NameTable, u8, &'static str)> = Vec::new();
    for d in DERIVED {
        if v.iter().any(|x| x.0 == d.table) {
            continue;
        }
        if let Some(s) = signals.iter().find(|s| s.name == d.source) {
            let suffix = match d.table {
                NameTable::Op => "opcodes.txt",
                NameTable::Error => "errors.txt",
                NameTable::Stall => "stalls.txt",
            };
            v.push((d.table, s.width, suffix));
        }
    }
    v
}

/// Display flags of a bus by its name: hex for addresses, data words and CRCs, decimal otherwise.
fn bus_is_hex(name: &str) -> bool {
    let leaf = name.rsplit('.').next().unwrap_or(name);
    leaf.contains("addr")
        || leaf.contains("data")
        || leaf == "q"
        || matches!(name, "crc.v" | "crc.c" | "crc.stored" | "err.detail")
}

/// The save file for the VCD at `vcd_path` (written into `[dumpfile]` as given) holding `signals`
/// (as [`rtl_model::signals`] lists them) laid out by `opts.vcd`. Deterministic.
pub fn write_gtkw(vcd_path: &Path, signals: &[Signal], opts: &GtkwOptions) -> String {
    let v = &opts.vcd;
    let top = &v.top;
    let mut s = String::new();
    s.push_str("[*]\n[*] cde: GTKWave save file for a cde_decoder VCD\n[*]\n");
    let _ = writeln!(s, "[dumpfile] \"{}\"", vcd_path.to_string_lossy().replace('"', "_"));
    let from = v.window.map_or(0, |(a, _)| a);
    let start = if from == 0 { 0 } else { time_of(v, from).unwrap_or(0) };
    let _ = writeln!(s, "[timestart] {start}");
    s.push_str("[size] 1400 900\n[pos] -1 -1\n");
    // Zoom so that about 64 cycles fill the wave pane (GTKWave: 2^zoom pixels per time unit).
    let shown = v.window.map_or(64, |(a, b)| (b - a + 1).min(64)).max(8);
    let units = (shown * v.period) as f64;
    let zoom = (1100.0 / units).log2();
    let _ = write!(s, "*{zoom:.6} -1");
    for _ in 0..26 {
        s.push_str(" -1");
    }
    s.push('\n');
    let _ = writeln!(s, "[treeopen] {top}.");
    s.push_str("[sst_width] 240\n[signals_width] 260\n[sst_expanded] 1\n[sst_vpaned_height] 300\n");

    let mut cur_flags: Option<u32> = None;
    let mut emit = |s: &mut String, flags: u32, line: &str| {
        if cur_flags != Some(flags) {
            let _ = writeln!(s, "@{flags:x}");
            cur_flags = Some(flags);
        }
        s.push_str(line);
        s.push('\n');
    };
    let filters = filter_widths(signals);
    let trace = |s: &mut String, emit: &mut dyn FnMut(&mut String, u32, &str), sig: &Signal| {
        let path = format!("{top}.{}", sig.name);
        let derived = DERIVED.iter().filter(|d| d.source == sig.name);
        let table = DERIVED.iter().find(|d| d.source == sig.name).map(|d| d.table);
        if sig.width == 1 {
            emit(s, flag::BIN | flag::RJUSTIFY, &path);
        } else {
            let filt = table.and_then(|t| {
                let fw = filters.iter().find(|f| f.0 == t)?.1;
                let f = opts.filters.get(t)?;
                (hex_digits(fw) == hex_digits(sig.width)).then_some((t, f))
            });
            match filt {
                Some((t, f)) => {
                    let n = match t {
                        NameTable::Op => 1,
                        NameTable::Error => 2,
                        NameTable::Stall => 3,
                    };
                    let _ = writeln!(s, "^{n} {}", f.to_string_lossy());
                    emit(s, flag::FTRANSLATED | flag::HEX | flag::RJUSTIFY, &fac_name(&path, sig.width as u32));
                }
                None if table.is_some() || bus_is_hex(sig.name) => {
                    emit(s, flag::HEX | flag::RJUSTIFY, &fac_name(&path, sig.width as u32))
                }
                None => emit(s, flag::DEC | flag::RJUSTIFY, &fac_name(&path, sig.width as u32)),
            }
        }
        if v.names {
            for d in derived {
                let gate_ok = d.gate.is_none_or(|g| signals.iter().any(|x| x.name == g));
                if gate_ok {
                    emit(s, flag::BIN | flag::RJUSTIFY, &format!("{top}.{}", d.name));
                }
            }
        }
    };

    emit(&mut s, flag::BIN | flag::RJUSTIFY, &format!("{top}.{CLK}"));
    emit(&mut s, flag::BIN | flag::RJUSTIFY, &format!("{top}.{RST}"));
    for sig in signals.iter().filter(|x| x.name == "clk.cycle") {
        trace(&mut s, &mut emit, sig);
    }
    // Stages in first-appearance order.
    let mut stages: Vec<&str> = Vec::new();
    for sig in signals {
        let st = sig.name.split('.').next().unwrap_or(sig.name);
        if sig.name != "clk.cycle" && !stages.contains(&st) {
            stages.push(st);
        }
    }
    for st in stages {
        let closed = opts.closed.iter().any(|c| c == st);
        let begin = flag::GRP_BEGIN | flag::BLANK | if closed { flag::CLOSED } else { 0 };
        emit(&mut s, begin, &format!("-{st}"));
        for sig in signals.iter().filter(|x| x.name.split('.').next() == Some(st) && x.name != "clk.cycle") {
            trace(&mut s, &mut emit, sig);
        }
        emit(&mut s, flag::GRP_END | flag::BLANK, &format!("-{st}"));
    }
    s.push_str("[pattern_trace] 1\n[pattern_trace] 0\n");
    s
}

/// A save file and its translate filters, ready to be written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GtkwFiles {
    /// The save file's text.
    pub gtkw: String,
    /// `(path, contents)` of each translate filter file the save file names.
    pub filters: Vec<(PathBuf, String)>,
}

/// The save file `gtkw_path` for the VCD `vcd_path`, with translate filters next to it
/// (`STEM.opcodes.txt`, `STEM.errors.txt`, `STEM.stalls.txt` in `gtkw_path`'s directory; named in the
/// save file by those paths, so pass absolute paths, or run GTKWave from the directory the relative
/// paths start at). Nothing is written: the caller writes `gtkw` to `gtkw_path` and each filter.
/// For the CLI: `cde sim IN.bft --vcd OUT.vcd --gtkw OUT.gtkw`.
pub fn gtkw_files(vcd_path: &Path, gtkw_path: &Path, signals: &[Signal], vcd: &VcdOptions) -> GtkwFiles {
    let stem = gtkw_path.file_stem().map_or_else(|| "cde".into(), |s| s.to_string_lossy().into_owned());
    let dir = gtkw_path.parent().unwrap_or(Path::new(""));
    let mut out = Vec::new();
    let mut filters = Filters::default();
    for (table, width, suffix) in filter_widths(signals) {
        let p = dir.join(format!("{stem}.{suffix}"));
        out.push((p.clone(), translate_filter(table, width)));
        match table {
            NameTable::Op => filters.op = Some(p),
            NameTable::Error => filters.error = Some(p),
            NameTable::Stall => filters.stall = Some(p),
        }
    }
    let opts = GtkwOptions { vcd: vcd.clone(), filters, ..GtkwOptions::default() };
    GtkwFiles { gtkw: write_gtkw(vcd_path, signals, &opts), filters: out }
}
