//! `sw`: the BFT stream format, the compressor, the golden decoder and (later) the compression-domain editor.
//! Pure: no file or terminal I/O except in [`io`], which reads and writes mesh files.

#![warn(missing_docs)]

pub mod bits;
pub mod command;
pub mod corpus;
pub mod crc;
pub mod decode;
pub mod edit;
pub mod encode;
pub mod format;
pub mod frontier;
pub mod generate;
pub mod hugepage;
pub mod io;
pub mod mesh;
pub mod positions;
pub mod prefetch;
pub mod verify;

pub use command::{Command, Opcode};
pub use decode::{decode_all, decode_mesh, Decoded, Decoder, Event};
pub use encode::{compress, EncodeOptions, Encoded};
pub use format::{FormatError, Header, StreamError};
pub use mesh::Mesh;
