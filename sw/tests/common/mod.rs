//! Helpers shared by several test files (each test file is its own crate and uses only some of them).
// Each test binary compiles all of this module but calls only part of it: the rest is dead code there.
#![allow(dead_code)]

pub mod mesh_io;
pub mod readers;
pub mod streams;
