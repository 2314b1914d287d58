//! The bug zoo: realistic mistakes an RTL designer could make in the reference decoder, each behind a
//! define (`CDE_BUG_<N>`) in `rtl_model/hdl`. Co-simulation must catch every one (`cde cosim --bug N`,
//! `cde cosim --list-bugs`; the test `cosim_bug_zoo` runs them all). docs/cosim.md lists, per bug, the
//! check and the cycle that caught it.

/// One bug of the zoo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bug {
    /// Its number (`--bug N`, define `CDE_BUG_<N>`).
    pub number: u32,
    /// The module it is in.
    pub module: &'static str,
    /// What the designer got wrong.
    pub what: &'static str,
}

/// Every bug, by number.
pub const BUGS: &[Bug] = &[
    Bug { number: 1, module: "cde_dec", what: "aligner refill off by one: a word is loaded only while fewer than 128 bits (not at most 128) stay after the command" },
    Bug { number: 2, module: "cde_fram", what: "wrong bank select: writes pick the bank from position bit 1 instead of bit 0" },
    Bug { number: 3, module: "cde_fram_bank", what: "missing read-after-write bypass: a read of the address written in the same cycle returns the old data" },
    Bug { number: 4, module: "cde_asm", what: "ready ignored on one handshake: the assembly register emits into a full output FIFO" },
    Bug { number: 5, module: "cde_crc", what: "CRC byte order: the bytes of a word enter the CRC last byte first" },
    Bug { number: 6, module: "cde_asm", what: "status-bit filter inverted for CLOSE_LEFT: deleted CLOSE_LEFT faces are emitted, live ones dropped" },
    Bug { number: 7, module: "cde_ofifo", what: "a counter that wraps: the output FIFO's count is $clog2(depth) bits, so a full FIFO reads as empty" },
    Bug { number: 8, module: "cde_fetch", what: "round-robin lost: the command stream always wins a tie for the memory port" },
    Bug { number: 9, module: "cde_fc", what: "REF read-ahead looks at the queue head instead of the entry behind it when the head retires" },
    Bug { number: 10, module: "cde_hdr", what: "header limit check off by one: max_frontier == depth is rejected" },
    Bug { number: 11, module: "cde_ctl", what: "error register stamped one late: err_cycle takes the cycle counter's next value (cycle + 1) instead of the cycle of the error" },
    Bug { number: 12, module: "cde_vtx", what: "vertex record unpacked with y and z swapped" },
    Bug { number: 13, module: "cde_dec", what: "Elias-gamma zero-run limit 31 instead of 32: a long zero run is malformed one bit early" },
    Bug { number: 14, module: "cde_fc", what: "tail-buffer write-back: the odd-position branch drives bank 0's write port (copy-paste), so of two entries written back both go to bank 0" },
    Bug { number: 15, module: "cde_vtx", what: "format version 2's window RAM read without the forward of the record written in the same cycle: a vertex predicted from the one just unpacked reads the stale entry" },
    Bug { number: 16, module: "cde_fetch", what: "format version 2's override stream end rounded down: the override section's last partial word is never fetched" },
];

/// The bug numbered `n`.
pub fn bug(n: u32) -> Option<&'static Bug> {
    BUGS.iter().find(|b| b.number == n)
}
