//! Cycle-accurate model of the FPGA BFT decoder (issue 4). Independent of `sw` by design: it implements
//! docs/format.md on its own and is checked against the golden decoder by the testbench.
//!
//! Structure, timing and signal names follow docs/rtl.md. Entry points: [`Model`] (clock by clock, with
//! [`Model::clock`] / [`Model::clock_probed`]), [`simulate`] (run to the end), [`Config`] (RON).

#![warn(missing_docs)]

pub mod bits;
pub mod config;
pub mod control;
pub mod crc;
pub mod decoder;
pub mod fetch;
pub mod format;
pub mod frontier;
pub mod header;
pub mod model;
pub mod output;
pub mod ports;
pub mod probe;
pub mod stream;
pub mod types;
pub mod vsection;

pub use config::{Config, ConfigError};
pub use model::{simulate, Model, RunResult, STAGES};
pub use probe::{signals, Signal};
pub use types::{Cycle, ErrorCode, ErrorInfo, Inputs, Op, Outputs, Perf, Stall, Triangle, VertexRecord};
