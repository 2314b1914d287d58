//! PLY: ascii, binary little endian and binary big endian, by a small hand-written reader.
//!
//! The header: the magic line `ply`, one `format ascii|binary_little_endian|binary_big_endian 1.0`
//! line, `comment` and `obj_info` lines, `element <name> <count>` lines each followed by its
//! `property <type> <name>` and `property list <count type> <item type> <name>` lines, and
//! `end_header`. Types: `char uchar short ushort int uint float double` and their sized names
//! (`int8 uint8 int16 uint16 int32 uint32 float32 float64`). Anything else in the header is an error.
//!
//! The `vertex` element needs scalar `x`, `y`, `z` (any numeric type); `red`, `green`, `blue` (or
//! `diffuse_red`, ...) give colours. The `face` element needs an integer list `vertex_indices` (or
//! `vertex_index`). Other elements and properties are read (and so checked) and ignored.
//!
//! The body holds exactly what the header declares:
//! - ascii: one record per line, with exactly one value per scalar property and, for a list, the
//!   count followed by exactly that many values; each value must parse as its property's type
//!   (`float` values are read as `f32`, like a binary file's). After the last record only
//!   whitespace may follow.
//! - binary: records back to back; after the last one nothing may follow except one line end
//!   (`\n` or `\r\n`), which some writers add.
//!
//! Counts in the header are checked against the bytes after it before anything is sized from them.
//!
//! Files: the header in `header`, the body's records (ascii or binary) in `records`, the writer in
//! `write`; the types they share here.

mod header;
mod records;
mod write;

pub(super) use header::{magic_len, HeaderParser};
pub(super) use records::read;
pub use write::write_ply;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Encoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(tok: &[u8]) -> Option<Scalar> {
        Some(match tok {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }

    /// An ascii value of this type, as `f64` (exact for every type; `float` goes through `f32`).
    fn parse_ascii(self, tok: &[u8]) -> Option<f64> {
        let t = std::str::from_utf8(tok).ok()?;
        Some(match self {
            Scalar::I8 => t.parse::<i8>().ok()?.into(),
            Scalar::U8 => t.parse::<u8>().ok()?.into(),
            Scalar::I16 => t.parse::<i16>().ok()?.into(),
            Scalar::U16 => t.parse::<u16>().ok()?.into(),
            Scalar::I32 => t.parse::<i32>().ok()?.into(),
            Scalar::U32 => t.parse::<u32>().ok()?.into(),
            Scalar::F32 => t.parse::<f32>().ok()?.into(),
            Scalar::F64 => t.parse::<f64>().ok()?,
        })
    }

    /// A binary value of this type from exactly `self.size()` bytes.
    fn decode(self, b: &[u8], big_endian: bool) -> f64 {
        macro_rules! get {
            ($t:ty) => {{
                let a = b.try_into().expect("caller passes size() bytes");
                if big_endian {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }
            }};
        }
        match self {
            Scalar::I8 => (b[0] as i8).into(),
            Scalar::U8 => b[0].into(),
            Scalar::I16 => get!(i16).into(),
            Scalar::U16 => get!(u16).into(),
            Scalar::I32 => get!(i32).into(),
            Scalar::U32 => get!(u32).into(),
            Scalar::F32 => get!(f32).into(),
            Scalar::F64 => get!(f64),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct PropertyDef {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct ElementDef {
    name: String,
    count: u64,
    properties: Vec<PropertyDef>,
}

impl ElementDef {
    fn property(&self, name: &str) -> Option<(usize, &PropertyDef)> {
        self.properties.iter().enumerate().find(|(_, p)| p.name == name)
    }

    /// The fewest bytes one record can take.
    fn min_record_bytes(&self, encoding: Encoding) -> u64 {
        match encoding {
            // One line per record; a value needs at least one digit and a separator.
            Encoding::Ascii => 2 * self.properties.len() as u64,
            Encoding::BinaryBigEndian | Encoding::BinaryLittleEndian => self
                .properties
                .iter()
                .map(|p| match p.kind {
                    Kind::Scalar(s) => s.size() as u64,
                    Kind::List { count, .. } => count.size() as u64,
                })
                .sum(),
        }
    }
}

#[derive(Clone, Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<ElementDef>,
}
