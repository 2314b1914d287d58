//! Golden-trace regression cases (`traces/cases/*.ron`): how to build the stream (a named generator
//! and seed, or a hand-written command list), the edit script, damage to apply, the hardware config and
//! the stimulus; and the results expected of the model under the scoreboard. `cde regress` replays them
//! and reports every difference; `cde regress --bless` rewrites the expectations on purpose.

use crate::coverage::Coverage;
use crate::golden::Golden;
use crate::scoreboard::{verify, Verdict};
use crate::stimulus::Stimulus;
use rtl_model::stream::{RefForm, Spec, C};
use rtl_model::Config;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sw::edit::{EditOp, EditOptions, Session};

/// A command of a hand-written stream (docs/format.md section 2); `st` is the status bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum CaseCmd {
    New {
        st: bool,
    },
    CloseRight {
        st: bool,
    },
    CloseLeft {
        st: bool,
    },
    /// `d`: signed frontier offset; `kr`, `kl`: twin kills; `general`: force the general form.
    Ref {
        d: i64,
        kr: bool,
        kl: bool,
        st: bool,
        general: bool,
    },
    Null,
    Old {
        id: u32,
        st: bool,
    },
    CloseBoth {
        st: bool,
    },
    /// Corners: None = NEW, Some(id) = OLD.
    Start {
        corners: [Option<u32>; 3],
        st: bool,
    },
    End,
}

impl CaseCmd {
    fn to_model(self) -> C {
        match self {
            CaseCmd::New { st } => C::New { st },
            CaseCmd::CloseRight { st } => C::CloseRight { st },
            CaseCmd::CloseLeft { st } => C::CloseLeft { st },
            CaseCmd::Ref { d, kr, kl, st, general } => {
                C::Ref { d, kr, kl, st, form: if general { RefForm::General } else { RefForm::Auto } }
            }
            CaseCmd::Null => C::Null,
            CaseCmd::Old { id, st } => C::Old { id, st },
            CaseCmd::CloseBoth { st } => C::CloseBoth { st },
            CaseCmd::Start { corners, st } => C::Start { corners, st },
            CaseCmd::End => C::End,
        }
    }
}

/// Where a case's stream comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Source {
    /// A mesh from `sw::generate` compressed with the default settings (and status bits, and a frontier
    /// limit — the encoder's forced NULLs — if asked; `format_version` when given, else the encoder's
    /// default, `sw::format::VERSION`: 2 since 2026-12-18; a case that must stay version 1 says `Some(1)`).
    Mesh {
        generator: String,
        size: u32,
        seed: u64,
        status_bits: bool,
        max_frontier: Option<u32>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        format_version: Option<u16>,
    },
    /// Hand-written commands over `vertices` vertex records (a stream the encoder would not write).
    Commands { vertices: u32, status_bits: bool, max_frontier: Option<u32>, commands: Vec<CaseCmd> },
}

/// Damage applied to the (edited) stream, in order.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Damage {
    /// Flip bit `bit` of the command stream (MSB first), then recompute the CRC if `fix_crc`.
    FlipCommandBit { bit: u64, fix_crc: bool },
    /// Flip bit `bit` of the vertex array or (version 2) section, CRC recomputed.
    FlipVertexBit { bit: u64 },
    /// Set byte `at` of the stream, then recompute the CRC if `fix_crc`.
    SetByte { at: usize, value: u8, fix_crc: bool },
    /// Append bytes before the CRC (the header's lengths no longer match), CRC recomputed.
    PadCommands { bytes: usize },
    /// Set the status bit of every face command whose index among the face commands is `offset` modulo
    /// `every` (the stream must carry status bits), CRC recomputed: deleted faces without the editor.
    SetStatusBits { every: u64, offset: u64 },
    /// Grow the header's command_bits by `bits` zero bits past END (padding bytes added as needed),
    /// CRC recomputed: bits after END.
    ExtendCommandBits { bits: u64 },
}

/// What a run gave; what a case expects.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// "pass" or the scoreboard's mismatch.
    pub scoreboard: String,
    /// "done" or the error register's code name.
    pub outcome: String,
    pub triangles: u64,
    pub checksum: u32,
    pub cycles: u64,
    /// Every performance counter by name.
    pub counters: BTreeMap<String, u64>,
    /// Coverage bins hit (with counts).
    pub coverage: BTreeMap<String, u64>,
}

/// One regression case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// What the case is for.
    pub about: String,
    pub source: Source,
    /// Applied with the compression-domain editor (the stream keeps its status bits).
    #[serde(default)]
    pub edits: Vec<EditOp>,
    #[serde(default)]
    pub damage: Vec<Damage>,
    /// A config under `traces/configs/` by name (without `.ron`).
    pub config: String,
    pub stimulus: Stimulus,
    /// The model may stop on a hardware limit the golden decoder has not (RAM too small, a watchdog
    /// shorter than the memory latency); the triangles before the stop must still match.
    #[serde(default)]
    pub hardware_limit: bool,
    /// Filled by `--bless`.
    pub expect: Option<Expect>,
}

#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("{path}: {msg}")]
    Invalid { path: PathBuf, msg: String },
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
}

fn invalid(path: &Path, msg: impl std::fmt::Display) -> CaseError {
    CaseError::Invalid { path: path.to_path_buf(), msg: msg.to_string() }
}

fn fix_crc(b: &mut [u8]) {
    rtl_model::stream::fix_crc(b);
}

impl Case {
    pub fn parse(path: &Path, text: &str) -> Result<Case, CaseError> {
        ron::from_str(text).map_err(|e| invalid(path, format!("not a regression case: {e}")))
    }

    pub fn to_ron(&self) -> String {
        let pc = ron::ser::PrettyConfig::default().struct_names(false).depth_limit(4);
        ron::ser::to_string_pretty(self, pc).expect("a case serializes") + "\n"
    }

    /// Builds the case's stream: source, then edits, then damage. Pure.
    pub fn stream(&self) -> Result<Vec<u8>, String> {
        let mut bytes = match &self.source {
            Source::Mesh { generator, size, seed, status_bits, max_frontier, format_version } => {
                let mesh = sw::generate::by_name(generator, *size, *seed)
                    .ok_or_else(|| format!("unknown generator {generator}"))?;
                let mut opts = sw::EncodeOptions {
                    status_bits: *status_bits,
                    format_version: format_version.unwrap_or(sw::format::VERSION),
                    ..Default::default()
                };
                if let Some(m) = max_frontier {
                    opts.max_frontier = *m as usize;
                }
                sw::compress(&mesh, &opts).map_err(|e| format!("compress: {e}"))?.bytes
            }
            Source::Commands { vertices, status_bits, max_frontier, commands } => {
                let mut spec = Spec::plain(*vertices);
                spec.status_bits = *status_bits;
                spec.max_frontier = *max_frontier;
                let cmds: Vec<C> = commands.iter().map(|c| c.to_model()).collect();
                rtl_model::stream::build(&spec, &cmds)
            }
        };
        if !self.edits.is_empty() {
            let mut s = Session::open(&bytes, EditOptions::default()).map_err(|e| format!("open for editing: {e}"))?;
            s.apply_script(&self.edits).map_err(|e| format!("edit script: {e}"))?;
            bytes = s.bytes().to_vec();
        }
        for d in &self.damage {
            match *d {
                Damage::FlipCommandBit { bit, fix_crc: fix } => {
                    let h = sw::Header::parse(&bytes).map_err(|e| format!("damage needs a header: {e}"))?;
                    let at = h.command_offset() + (bit / 8) as usize;
                    if at + 4 >= bytes.len() {
                        return Err(format!("command bit {bit} lies beyond the command stream"));
                    }
                    bytes[at] ^= 0x80 >> (bit % 8);
                    if fix {
                        fix_crc(&mut bytes);
                    }
                }
                Damage::FlipVertexBit { bit } => {
                    let h = sw::Header::parse(&bytes).map_err(|e| format!("damage needs a header: {e}"))?;
                    let at = h.vertex_array_offset() + (bit / 8) as usize;
                    if at >= h.command_offset() {
                        return Err(format!("vertex bit {bit} lies beyond the vertex section"));
                    }
                    bytes[at] ^= 0x80 >> (bit % 8);
                    fix_crc(&mut bytes);
                }
                Damage::SetByte { at, value, fix_crc: fix } => {
                    let b = bytes.get_mut(at).ok_or_else(|| format!("byte {at} lies beyond the stream"))?;
                    *b = value;
                    if fix {
                        fix_crc(&mut bytes);
                    }
                }
                Damage::PadCommands { bytes: n } => {
                    let at = bytes.len().saturating_sub(4);
                    bytes.splice(at..at, std::iter::repeat_n(0u8, n));
                    fix_crc(&mut bytes);
                }
                Damage::SetStatusBits { every, offset } => {
                    let h = sw::Header::parse(&bytes).map_err(|e| format!("damage needs a header: {e}"))?;
                    if !h.status_bits() || every == 0 {
                        return Err("SetStatusBits needs a stream with status bits and every >= 1".into());
                    }
                    let mut dec = sw::Decoder::new(&bytes).map_err(|e| e.to_string())?;
                    let mut k = 0u64;
                    let mut bits = Vec::new();
                    loop {
                        match dec.step().map_err(|e| e.to_string())? {
                            sw::Event::Triangle { op, bit, .. } => {
                                if k % every == offset {
                                    bits.push(bit + op.code_len() as u64);
                                }
                                k += 1;
                            }
                            sw::Event::NullEdge { .. } => {}
                            sw::Event::Finished => break,
                        }
                    }
                    for b in bits {
                        bytes[h.command_offset() + (b / 8) as usize] |= 0x80 >> (b % 8);
                    }
                    fix_crc(&mut bytes);
                }
                Damage::ExtendCommandBits { bits } => {
                    let mut h = sw::Header::parse(&bytes).map_err(|e| format!("damage needs a header: {e}"))?;
                    let old_bytes = h.command_bits.div_ceil(8);
                    h.command_bits += bits;
                    let add = (h.command_bits.div_ceil(8) - old_bytes) as usize;
                    // Before a version 2 stream's override section (the CRC in version 1).
                    let at = h.command_offset() + old_bytes as usize;
                    bytes.splice(at..at, std::iter::repeat_n(0u8, add));
                    let head = h.to_vec();
                    bytes[..head.len()].copy_from_slice(&head);
                    fix_crc(&mut bytes);
                }
            }
        }
        Ok(bytes)
    }
}

/// The expectations a verdict gives.
pub fn expect_of(v: &Verdict) -> Expect {
    let counters = match serde_json::to_value(v.perf) {
        Ok(serde_json::Value::Object(m)) => m.into_iter().filter_map(|(k, x)| x.as_u64().map(|x| (k, x))).collect(),
        _ => BTreeMap::new(),
    };
    Expect {
        scoreboard: v.mismatch.as_ref().map_or("pass".to_string(), |m| m.to_string()),
        outcome: match v.error {
            Some(e) => e.code.name().to_string(),
            None if v.done => "done".into(),
            None => "stopped".into(),
        },
        triangles: v.triangles,
        checksum: v.checksum,
        cycles: v.perf.cycles,
        counters,
        coverage: v.coverage.bins.clone(),
    }
}

/// Differences between what a case expects and what it got, one line each.
pub fn diff(want: &Expect, got: &Expect) -> Vec<String> {
    let mut d = Vec::new();
    let mut field = |name: &str, a: String, b: String| {
        if a != b {
            d.push(format!("{name}: expected {a}, got {b}"));
        }
    };
    field("scoreboard", want.scoreboard.clone(), got.scoreboard.clone());
    field("outcome", want.outcome.clone(), got.outcome.clone());
    field("triangles", want.triangles.to_string(), got.triangles.to_string());
    field("checksum", format!("{:#010x}", want.checksum), format!("{:#010x}", got.checksum));
    field("cycles", want.cycles.to_string(), got.cycles.to_string());
    let keys: std::collections::BTreeSet<&String> = want.counters.keys().chain(got.counters.keys()).collect();
    for k in keys {
        let (a, b) = (want.counters.get(k), got.counters.get(k));
        if a != b {
            d.push(format!("counter {k}: expected {a:?}, got {b:?}"));
        }
    }
    let keys: std::collections::BTreeSet<&String> = want.coverage.keys().chain(got.coverage.keys()).collect();
    for k in keys {
        let (a, b) = (want.coverage.get(k), got.coverage.get(k));
        if a != b {
            d.push(format!("coverage {k}: expected {a:?}, got {b:?}"));
        }
    }
    d
}

/// A case run: its verdict and the expectations it gives.
pub struct Outcome {
    pub verdict: Verdict,
    pub got: Expect,
}

/// The configuration a case names, from `configs` (a directory of `NAME.ron`).
pub fn case_config(case: &Case, configs: &Path) -> Result<Config, CaseError> {
    let cfg_path = configs.join(format!("{}.ron", case.config));
    let text = std::fs::read_to_string(&cfg_path).map_err(|e| CaseError::Io { path: cfg_path.clone(), source: e })?;
    Config::from_ron(&text).map_err(|e| invalid(&cfg_path, e))
}

/// Runs one case with the configs in `configs` (a directory of `NAME.ron`).
pub fn run_case(path: &Path, case: &Case, configs: &Path) -> Result<Outcome, CaseError> {
    let cfg = case_config(case, configs)?;
    if case.stimulus.tri_ready == 0 || case.stimulus.vtx_ready == 0 || case.stimulus.mem_ready == 0 {
        return Err(invalid(path, "stimulus: a port that is never ready would stall the run forever"));
    }
    let bytes = case.stream().map_err(|e| invalid(path, e))?;
    let g = Golden::decode(&bytes);
    let verdict = verify(&cfg, &bytes, &g, &case.stimulus, case.hardware_limit).map_err(|e| invalid(path, e))?;
    let got = expect_of(&verdict);
    Ok(Outcome { verdict, got })
}

/// Every `*.ron` case under `dir`, sorted by path.
pub fn case_files(dir: &Path) -> Result<Vec<PathBuf>, CaseError> {
    let rd = std::fs::read_dir(dir).map_err(|e| CaseError::Io { path: dir.to_path_buf(), source: e })?;
    let mut v: Vec<PathBuf> =
        rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "ron")).collect();
    v.sort();
    Ok(v)
}

/// Union of the coverage of several runs.
pub fn total_coverage<'a>(runs: impl IntoIterator<Item = &'a Coverage>) -> Coverage {
    let mut c = Coverage::default();
    for r in runs {
        c.merge(r);
    }
    c
}
