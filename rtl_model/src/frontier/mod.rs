//! The frontier controller: the command queue, the frontier RAM (two banks of a simple dual-port block
//! RAM) and the execute stage with its register windows. See docs/rtl.md for the timing.
//!
//! One unit a file: [`cmdq`] (CMDQ, the command queue), [`ram`] (FRAM, the two-bank frontier RAM),
//! [`ctl`] (FC, the execute stage's registers and phase A). FC's parts are in `ctl/`: `view.rs` (the
//! entries X sees and a cycle's effect on them), `exec.rs` (one function per command kind, and the
//! implicit steps), `bookkeeping.rs` (window, tail buffer, write-back and RAM reads after the command).

pub mod cmdq;
pub mod ctl;
pub mod ram;

pub use cmdq::{CmdQueue, CmdQueueNext};
pub use ctl::{ref_k, FcPlan, FcRegs, FrontierCtl};
pub use ram::{FrontierRam, RamPorts, RamQ};

pub use crate::ports::{DEAD, ID};
