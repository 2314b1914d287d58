//! Hardware parameters, read from a RON file (`traces/configs/*.ron`). Unknown fields are an error.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The external memory the stream is fetched from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemConfig {
    /// Bus width in bytes: 1, 2, 4, 8 or 16.
    pub word_bytes: u32,
    /// Cycles from a request to its data (>= 1).
    pub read_latency: u32,
    /// Requests in flight at most (>= 1).
    pub max_outstanding: u32,
}

/// The frontier RAM and its register windows.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontierConfig {
    /// Entries the RAM holds (a power of two, 8 ..= 2^24); two banks of depth/2.
    pub depth: u32,
    /// Head window registers (F[0], F[1], ...): 4 ..= 16.
    pub head_window: u32,
    /// Tail buffer registers (the newest pushes before they are written to RAM): 6 ..= 16.
    pub tail_buffer: u32,
    /// Entries the tail buffer keeps in registers (never written back): 1 ..= tail_buffer - 3.
    pub tail_keep: u32,
    /// Implicit steps (dead-head skips) the controller performs in one cycle: 1 ..= 16.
    pub max_skip: u32,
}

/// The hardware parameters (`traces/configs/*.ron`; docs/rtl.md section 7).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The memory port.
    pub mem: MemConfig,
    /// Command-stream word FIFO depth (words).
    pub cmd_fifo_words: u32,
    /// Vertex-array word FIFO depth (words).
    pub vtx_fifo_words: u32,
    /// Decoded-command queue between the decoder and the frontier controller (2 ..= 8).
    pub cmd_queue: u32,
    /// The frontier RAM and the controller's register windows.
    pub frontier: FrontierConfig,
    /// Triangle output FIFO depth (2 ..= 1024).
    pub out_fifo: u32,
    /// Vertex output FIFO depth (2 ..= 1024).
    pub vtx_out_fifo: u32,
    /// Hold a triangle at the output until the records of its three vertices have been delivered.
    pub vertex_before_triangle: bool,
    /// Cycles without any progress after which the watchdog fires (>= 1024).
    pub watchdog_idle_cycles: u64,
    /// Format version 2: the vertex channel's window RAM holds the last `2^vertex_window_bits` records
    /// (1 ..= 24); a stream declaring a larger window is refused.
    #[serde(default = "default_window_bits")]
    pub vertex_window_bits: u32,
    /// Format version 2: override-section word FIFO depth (words, 2 ..= 1024).
    #[serde(default = "default_ovr_fifo_words")]
    pub ovr_fifo_words: u32,
}

fn default_window_bits() -> u32 {
    12
}
fn default_ovr_fifo_words() -> u32 {
    4
}

impl Default for Config {
    /// The same parameters as `traces/configs/default.ron`.
    fn default() -> Self {
        Config {
            mem: MemConfig { word_bytes: 8, read_latency: 16, max_outstanding: 16 },
            cmd_fifo_words: 16,
            vtx_fifo_words: 32,
            cmd_queue: 4,
            frontier: FrontierConfig { depth: 4096, head_window: 16, tail_buffer: 16, tail_keep: 4, max_skip: 4 },
            out_fifo: 8,
            vtx_out_fifo: 8,
            vertex_before_triangle: true,
            watchdog_idle_cycles: 1 << 20,
            vertex_window_bits: default_window_bits(),
            ovr_fifo_words: default_ovr_fifo_words(),
        }
    }
}

/// A configuration that cannot be read or breaks a range of docs/rtl.md section 7.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The RON text does not parse (or names an unknown field).
    #[error("cannot parse the configuration: {0}")]
    Parse(String),
    /// A field outside its range.
    #[error("configuration field {field} = {value}: {rule}")]
    Invalid {
        /// The field's name (`frontier.depth`).
        field: &'static str,
        /// Its value.
        value: u64,
        /// The rule it breaks.
        rule: &'static str,
    },
}

fn check(field: &'static str, value: u64, ok: bool, rule: &'static str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid { field, value, rule })
    }
}

impl Config {
    /// Parses and validates a RON configuration.
    pub fn from_ron(text: &str) -> Result<Config, ConfigError> {
        let c: Config = ron::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }

    /// The configuration as pretty-printed RON (the format [`Config::from_ron`] reads).
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).unwrap_or_default()
    }

    /// Checks every field's range (docs/rtl.md section 7).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let m = &self.mem;
        let f = &self.frontier;
        check(
            "mem.word_bytes",
            m.word_bytes as u64,
            matches!(m.word_bytes, 1 | 2 | 4 | 8 | 16),
            "one of 1, 2, 4, 8, 16",
        )?;
        check("mem.read_latency", m.read_latency as u64, (1..=4096).contains(&m.read_latency), "1 ..= 4096")?;
        check("mem.max_outstanding", m.max_outstanding as u64, (1..=256).contains(&m.max_outstanding), "1 ..= 256")?;
        check("cmd_fifo_words", self.cmd_fifo_words as u64, (2..=1024).contains(&self.cmd_fifo_words), "2 ..= 1024")?;
        check("vtx_fifo_words", self.vtx_fifo_words as u64, (2..=1024).contains(&self.vtx_fifo_words), "2 ..= 1024")?;
        check("cmd_queue", self.cmd_queue as u64, (2..=8).contains(&self.cmd_queue), "2 ..= 8")?;
        check(
            "frontier.depth",
            f.depth as u64,
            f.depth.is_power_of_two() && (8..=1 << 24).contains(&f.depth),
            "a power of two, 8 ..= 2^24",
        )?;
        check("frontier.head_window", f.head_window as u64, (4..=16).contains(&f.head_window), "4 ..= 16")?;
        check("frontier.tail_buffer", f.tail_buffer as u64, (6..=16).contains(&f.tail_buffer), "6 ..= 16")?;
        check(
            "frontier.tail_keep",
            f.tail_keep as u64,
            f.tail_keep >= 1 && f.tail_keep + 3 <= f.tail_buffer,
            "1 ..= tail_buffer - 3",
        )?;
        check("frontier.max_skip", f.max_skip as u64, (1..=16).contains(&f.max_skip), "1 ..= 16")?;
        check("out_fifo", self.out_fifo as u64, (2..=1024).contains(&self.out_fifo), "2 ..= 1024")?;
        check("vtx_out_fifo", self.vtx_out_fifo as u64, (2..=1024).contains(&self.vtx_out_fifo), "2 ..= 1024")?;
        check("watchdog_idle_cycles", self.watchdog_idle_cycles, self.watchdog_idle_cycles >= 1024, ">= 1024")?;
        check(
            "vertex_window_bits",
            self.vertex_window_bits as u64,
            (1..=24).contains(&self.vertex_window_bits),
            "1 ..= 24",
        )?;
        check("ovr_fifo_words", self.ovr_fifo_words as u64, (2..=1024).contains(&self.ovr_fifo_words), "2 ..= 1024")?;
        Ok(())
    }
}
