//! The testbench library, shared by the `cde` binary and the integration tests.
//!
//! * [`vcd_out`]: VCD writer for the model's probe signals, and a run-to-the-end driver writing one.
//! * [`gtkw`]: GTKWave save files (signal groups per stage, formats, translate filters) for those VCDs.
//! * [`vcd_check`]: an independent VCD checker (declarations, widths, time order, `$dumpvars`).
//! * [`scoreboard`], [`coverage`], [`regress`], [`soak`]: the model against the golden decoder event by
//!   event, functional coverage, golden-trace regression cases, soak runs.
//! * [`vectors`]: test vectors for an external HDL testbench.
//! * [`demo`]: the demo's built-in edit script. [`measure`]: the paper's editing tables, measured.

pub mod coverage;
pub mod demo;
pub mod gtkw;
pub mod measure;
pub mod regress;
pub mod scoreboard;
pub mod soak;
pub mod vcd_check;
pub mod vcd_out;
pub mod vectors;
pub mod render;
