//! The testbench library: everything the `cde` binary does, without its command line. The binary
//! (`src/main.rs`, `src/cli/`) parses arguments, calls these modules and prints; nothing here depends
//! on it. docs/architecture.md draws the whole tree.
//!
//! Verification (the cycle model against the golden decoder):
//! * [`golden`]: the golden decoder's record of a stream, in the model's terms.
//! * [`stimulus`]: seeded back-pressure and memory jitter, random hardware configurations.
//! * [`scoreboard`]: the model's outputs against the golden record, event by event.
//! * [`coverage`]: functional coverage bins of a run.
//! * [`regress`], [`soak`]: golden-trace regression cases, random soak runs.
//! * [`vectors`]: test vectors for an external HDL testbench.
//! * [`cosim`]: the Verilated RTL (`rtl_model/hdl`) against the model, cycle by cycle; [`hdl_params`]:
//!   its parameter header from a configuration.
//!
//! Waveforms: [`vcd_out`] (the VCD writer of the model's probes), [`gtkw`] (GTKWave save files),
//! [`vcd_check`] (an independent VCD checker, for tests), [`wave`] (writing them to files).
//!
//! Measurements and pictures: [`stats`] (a stream's statistics, `cde stats`), [`report`] (the paper's
//! tables and `cde report`), [`bench_editor`] (one editor measured in its own process), [`render`] (a
//! software rasterizer of decoded triangles), [`demo`] (the product end to end on one mesh).
//!
//! Files: [`input`] (bounded reads), [`output`] (atomic writes, path checks), [`files`] (both, with
//! one-line errors), [`progress`] (progress bars on stderr).

pub mod bench_editor;
pub mod cosim;
pub mod coverage;
pub mod demo;
pub mod files;
pub mod golden;
pub mod gtkw;
pub mod hdl_params;
pub mod input;
pub mod output;
pub mod progress;
pub mod regress;
pub mod render;
pub mod report;
pub mod scoreboard;
pub mod soak;
pub mod stats;
pub mod stimulus;
pub mod timing;
pub mod vcd_check;
pub mod vcd_out;
pub mod vectors;
pub mod wave;
