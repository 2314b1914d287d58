//! The frontier controller: the command queue, the frontier RAM (two banks of a simple dual-port block
//! RAM) and the execute stage with its register windows. See docs/rtl.md for the timing.
//!
//! One unit a file: [`cmdq`] (CMDQ, the command queue), [`ram`] (FRAM, the two-bank frontier RAM),
//! [`ctl`] (FC, the execute stage's registers and phase A). FC's parts: `view` (the entries X sees and a
//! cycle's effect on them), `exec` (one function per command kind, and the implicit steps),
//! `bookkeeping` (window, tail buffer, write-back and RAM reads after the command).

mod bookkeeping;
pub mod cmdq;
pub mod ctl;
mod exec;
pub mod ram;
mod view;

pub use cmdq::{CmdQueue, CmdQueueNext};
pub use ctl::{FcPlan, FcRegs, FrontierCtl};
pub use exec::ref_k;
pub use ram::{FrontierRam, RamPorts, RamQ};

/// The dead-edge flag of a frontier entry (the edge from it to the next entry has no unvisited face).
pub const DEAD: u32 = 1 << 31;
/// The vertex id of a frontier entry (the low 31 bits).
pub const ID: u32 = DEAD - 1;
/// Register arrays are 16 entries; the configured window and buffer use a prefix of them.
const RING: u32 = 16;
const RMASK: u32 = RING - 1;
