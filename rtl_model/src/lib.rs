//! Cycle-accurate model of the FPGA BFT decoder (issue 4). Independent of `sw` by design.
