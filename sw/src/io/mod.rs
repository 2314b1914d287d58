//! Mesh files: reading PLY (ascii, binary little and big endian), Wavefront OBJ, OFF and glTF 2.0
//! (`.gltf`, `.glb`), each optionally gzip-compressed, and writing PLY, OBJ and glTF 2.0.
//!
//! Reading is bounded: [`read_mesh_from`] reads any [`Read`] in chunks, never holds more than
//! [`ReadLimits::max_bytes`] of (decompressed) input, and checks the bytes as they arrive, so an
//! input that cannot be the format its name says (`/dev/zero` named `.obj`, a `.ply` that does not
//! start with `ply`) is given up after its first chunk. [`read_mesh_file`] reads a file that way.
//! [`read_mesh_bytes`] is pure: it takes the file's name (which picks the format) and its bytes.
//! [`read_mesh_file`], [`read_mesh_file_with`], [`read_mesh_from_path`] (which read a `.gltf`'s
//! external buffer files beside it) and [`write_mesh_file`] are the only functions here that touch
//! the file system.
//!
//! The readers are strict: they accept only what the format allows (see each module: `ply`,
//! `obj`, `off`, `gltf`). Binary data in a text format is an error, and so is anything after the
//! data a header declares. OBJ statements this reader does not know are skipped and counted
//! ([`LoadedMesh::statements_skipped`]); glTF attributes other than positions (and colours) are
//! listed in [`LoadedMesh::dropped_attributes`]. A mesh without faces is an error unless
//! [`ReadLimits::allow_empty`].
//!
//! What a reader produces:
//! - Positions are the file's vertex records, in file order, all of them (also those no face uses).
//!   For OBJ that means one vertex per `v` line: vertices are never split by `vt`/`vn`.
//! - Every face record with at least 3 corners is kept as it is, including faces with a repeated
//!   vertex; polygons are fan-triangulated from their first corner with [`fan_triangulate`].
//!   Face records with fewer than 3 corners are dropped and counted in [`LoadedMesh::faces_skipped`].
//! - Colours: per-vertex RGB from PLY `red`/`green`/`blue` (uchar as is, float/double scaled from
//!   0..1), OFF `COFF` vertex colours, OBJ `v x y z r g b` and glTF `COLOR_0`, only when every
//!   vertex has one. Per-face colours are ignored.
//! - glTF is a scene, not a list of records: its triangle primitives, placed by their nodes'
//!   transforms, concatenated (see the `gltf` module).
//! - Non-finite coordinates, face indices out of range, truncated or garbled data are errors
//!   ([`MeshIoError`]), never panics. Counts in headers are checked against the input size before
//!   anything is allocated from them.
//!
//! [`fan_triangulate`]: crate::mesh::fan_triangulate

mod gltf;
mod lex;
mod obj;
mod off;
mod ply;
mod source;

use std::fs;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::mesh::{fan_triangulate, Mesh};

pub use gltf::{write_glb, write_gltf};
pub use obj::write_obj;
pub use ply::write_ply;

/// The default cap on a mesh input, after gzip decompression (4 GiB).
pub const DEFAULT_MAX_INPUT_BYTES: u64 = 4 << 30;

/// The CLI option that raises [`ReadLimits::max_bytes`], named in the error for a larger input.
pub const MAX_INPUT_OPTION: &str = "--max-input-mib";

/// The CLI option that sets [`ReadLimits::allow_empty`], named in the error for a faceless mesh.
pub const ALLOW_EMPTY_OPTION: &str = "--allow-empty";

/// What a mesh reader accepts beyond the format itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadLimits {
    /// Largest input, in bytes, after gzip decompression; the compressed bytes of a gzip file
    /// count against it too. Never more than this is held in memory.
    pub max_bytes: u64,
    /// Accept a mesh without faces (a point cloud, an empty file); otherwise it is an error.
    pub allow_empty: bool,
}

impl Default for ReadLimits {
    fn default() -> Self {
        ReadLimits { max_bytes: DEFAULT_MAX_INPUT_BYTES, allow_empty: false }
    }
}

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// PLY.
    Ply,
    /// Wavefront OBJ.
    Obj,
    /// OFF.
    Off,
    /// glTF 2.0 JSON (`.gltf`), buffers embedded or beside it.
    Gltf,
    /// glTF 2.0 binary (`.glb`). A file of either glTF name is read as what its bytes are: a GLB when
    /// it starts with the GLB magic `glTF`, JSON otherwise ([`LoadedMesh::format`] says which).
    Glb,
}

/// A mesh read from a file, with counts of what the reader did to the file's records.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedMesh {
    /// The mesh.
    pub mesh: Mesh,
    /// The format it was read from.
    pub format: MeshFormat,
    /// Whether the bytes were gzip-compressed.
    pub gzipped: bool,
    /// Bytes parsed (after gzip decompression).
    pub input_bytes: u64,
    /// Face records in the file, including skipped ones.
    pub faces_read: usize,
    /// Face records with fewer than 3 corners, which were dropped.
    pub faces_skipped: usize,
    /// Face records with more than 3 corners, which were fan-triangulated.
    pub polygons_fanned: usize,
    /// OBJ statements with a keyword this reader does not know (not `v`, `f` nor one of the
    /// specification's others, which are skipped uncounted), skipped; 0 for PLY and OFF.
    pub statements_skipped: usize,
    /// The first of those: its line number (from 1) and its keyword (cut short if long).
    pub first_skipped: Option<(usize, String)>,
    /// glTF: the vertex attributes of the primitives read that the mesh does not keep (`NORMAL`,
    /// `TEXCOORD_0`, ..., and `morph targets`), sorted; `COLOR_0` is kept when every primitive read
    /// has it. Empty for other formats.
    pub dropped_attributes: Vec<String>,
    /// glTF: primitives not made of triangles (POINTS, LINES, LINE_LOOP, LINE_STRIP), skipped, once
    /// per node that places them; 0 for other formats.
    pub primitives_skipped: usize,
}

/// Why a mesh file could not be read or written. Every message starts with the file's name.
#[derive(Debug, thiserror::Error)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum MeshIoError {
    #[error("{file}: {source}")]
    /// Reading or writing failed.
    Io {
        file: String,
        #[source]
        source: io::Error,
    },
    #[error("{file}: unsupported: {reason}")]
    /// The file uses something the reader does not support (`reason`).
    Unsupported { file: String, reason: String },
    #[error("{file}: {reason}")]
    /// The file is not valid in its format (`reason`).
    Malformed { file: String, reason: String },
    /// `face` counts face records from 0 in file order; `vertex` is the index as written in the
    /// file (1-based or negative for OBJ).
    #[error("{file}: face {face} refers to vertex {vertex} but there are {vertex_count} vertices")]
    FaceIndexOutOfRange { file: String, face: usize, vertex: i64, vertex_count: usize },
    /// The input (or what it decompresses to) goes beyond [`ReadLimits::max_bytes`].
    #[error(
        "{file}: {} is larger than the {} cap (raise it with {MAX_INPUT_OPTION})",
        if *.decompressed { "decompressed input" } else { "input" },
        show_cap(*.max_bytes)
    )]
    TooLarge {
        file: String,
        max_bytes: u64,
        /// Whether the decompressed data (rather than the file's own bytes) went beyond the cap.
        decompressed: bool,
    },
    /// The mesh has no face with 3 or more corners, and [`ReadLimits::allow_empty`] is off.
    #[error(
        "{file}: no faces{} (use {ALLOW_EMPTY_OPTION} to accept a mesh without faces)",
        if *.faces_skipped > 0 { format!(" with 3 or more corners ({} skipped)", .faces_skipped) } else { String::new() }
    )]
    Empty { file: String, faces_skipped: usize },
}

/// A cap for a message: in MiB when it is a whole number of them.
fn show_cap(bytes: u64) -> String {
    if bytes.is_multiple_of(1 << 20) {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{bytes}-byte")
    }
}

/// Reads a mesh from a file's bytes; the format comes from `name`'s extension (`.ply`, `.obj`,
/// `.off`, `.gltf`, `.glb`, each optionally followed by `.gz`). Gzip data is also recognised by its
/// magic bytes. A `.gltf` whose buffers are in files of their own is refused (see
/// [`read_mesh_from_path`]).
///
/// This is the permissive form, as it always was: a mesh without faces is accepted, and gzip data
/// may decompress to up to [`DEFAULT_MAX_INPUT_BYTES`]. See [`read_mesh_bytes_with`].
pub fn read_mesh_bytes(name: &str, bytes: &[u8]) -> Result<LoadedMesh, MeshIoError> {
    read_mesh_bytes_with(name, bytes, &ReadLimits { allow_empty: true, ..ReadLimits::default() })
}

/// As [`read_mesh_bytes`], under `limits`: `bytes` (and what they decompress to) must not be
/// longer than `limits.max_bytes`, and without `limits.allow_empty` a mesh must have a face.
pub fn read_mesh_bytes_with(name: &str, bytes: &[u8], limits: &ReadLimits) -> Result<LoadedMesh, MeshIoError> {
    let (format, named_gz) = format_of(name)?;
    if bytes.starts_with(&source::GZIP_MAGIC) || named_gz {
        return read_mesh_from(name, bytes, limits);
    }
    if bytes.len() as u64 > limits.max_bytes {
        return Err(MeshIoError::TooLarge { file: name.to_owned(), max_bytes: limits.max_bytes, decompressed: false });
    }
    let mut sniffer = source::Sniffer::new(format);
    sniffer.feed(bytes, true).map_err(|f| f.into_error(name))?;
    finish(name, format, false, bytes, limits, None)
}

/// Reads a mesh from `reader` in chunks, under `limits`; `name` picks the format as for
/// [`read_mesh_bytes`] and starts every error message. Gives up as soon as the bytes cannot be the
/// format (the first chunk of `/dev/zero` named `.obj`, say) or go beyond `limits.max_bytes`, so
/// memory stays within the cap whatever the input.
pub fn read_mesh_from(name: &str, reader: impl Read, limits: &ReadLimits) -> Result<LoadedMesh, MeshIoError> {
    let (format, named_gz) = format_of(name)?;
    let (data, gzipped) = source::collect(name, format, named_gz, reader, limits)?;
    finish(name, format, gzipped, &data, limits, None)
}

/// As [`read_mesh_from`], for `reader` reading the file at `path` (which names it in errors): a
/// `.gltf` file's external buffers (relative URIs) are read from `path`'s directory, each read
/// bounded, their bytes counted with the file's own against `limits.max_bytes`.
pub fn read_mesh_from_path(path: &Path, reader: impl Read, limits: &ReadLimits) -> Result<LoadedMesh, MeshIoError> {
    let name = path.to_string_lossy();
    let (format, named_gz) = format_of(&name)?;
    let (data, gzipped) = source::collect(&name, format, named_gz, reader, limits)?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    finish(&name, format, gzipped, &data, limits, Some(dir))
}

/// Reads a mesh file with the default [`ReadLimits`] (a 4 GiB cap; a mesh without faces is an
/// error); see [`read_mesh_from`].
pub fn read_mesh_file(path: &Path) -> Result<LoadedMesh, MeshIoError> {
    read_mesh_file_with(path, &ReadLimits::default())
}

/// Reads a mesh file under `limits`; see [`read_mesh_from_path`].
pub fn read_mesh_file_with(path: &Path, limits: &ReadLimits) -> Result<LoadedMesh, MeshIoError> {
    let name = path.to_string_lossy();
    // The name first: an unknown extension is an error before the file is opened.
    format_of(&name)?;
    let file = fs::File::open(path).map_err(|source| MeshIoError::Io { file: name.to_string(), source })?;
    read_mesh_from_path(path, file, limits)
}

fn format_of(name: &str) -> Result<(MeshFormat, bool), MeshIoError> {
    format_from_name(name).ok_or_else(|| MeshIoError::Unsupported {
        file: name.to_owned(),
        reason: "unknown file extension (expected .ply, .obj, .off, .gltf or .glb, optionally with .gz)".to_owned(),
    })
}

/// Parses the (decompressed) bytes and applies the limits on the result; `dir` is where a `.gltf`'s
/// external buffers are (`None`: they are refused).
fn finish(
    name: &str,
    format: MeshFormat,
    gzipped: bool,
    data: &[u8],
    limits: &ReadLimits,
    dir: Option<&Path>,
) -> Result<LoadedMesh, MeshIoError> {
    let (parsed, format) = match format {
        MeshFormat::Ply => ply::read(data).map(|p| (p, format)),
        MeshFormat::Obj => obj::read(data).map(|p| (p, format)),
        MeshFormat::Off => off::read(data).map(|p| (p, format)),
        MeshFormat::Gltf | MeshFormat::Glb => {
            let budget = limits.max_bytes.saturating_sub(data.len() as u64);
            let external = gltf::External { dir, budget, max_bytes: limits.max_bytes };
            gltf::read(data, external).map(|r| (r.parsed, r.format))
        }
    }
    .map_err(|f| f.into_error(name))?;
    let Parsed { positions, colors, faces, statements_skipped, first_skipped, dropped_attributes, primitives_skipped } =
        parsed;
    if faces.triangles.is_empty() && !limits.allow_empty {
        return Err(MeshIoError::Empty { file: name.to_owned(), faces_skipped: faces.faces_skipped });
    }
    Ok(LoadedMesh {
        mesh: Mesh { positions, colors, triangles: faces.triangles },
        format,
        gzipped,
        input_bytes: data.len() as u64,
        faces_read: faces.faces_read,
        faces_skipped: faces.faces_skipped,
        polygons_fanned: faces.polygons_fanned,
        statements_skipped,
        first_skipped,
        dropped_attributes,
        primitives_skipped,
    })
}

/// The offset of the first byte that has no place in a text file: a control character other than
/// tab, line feed, vertical tab, form feed and carriage return (NUL among them), or DEL. Bytes
/// from 0x80 up are text (Latin-1 or UTF-8 comments and names).
pub(super) fn first_binary(data: &[u8]) -> Option<usize> {
    data.iter().position(|&b| matches!(b, 0..=8 | 0x0e..=0x1f | 0x7f))
}

/// Writes `mesh` as binary PLY, ascii OBJ, GLB or glTF JSON with an embedded buffer, chosen by
/// `path`'s extension (`.ply`, `.obj`, `.glb`, `.gltf`, optionally followed by `.gz` for gzip). The
/// file is written to a temporary file in the same directory and renamed into place, so `path`
/// never holds a partial mesh.
pub fn write_mesh_file(mesh: &Mesh, path: &Path) -> Result<(), MeshIoError> {
    let name = path.to_string_lossy().into_owned();
    let (format, gz) = match format_from_name(&name) {
        Some((f @ (MeshFormat::Ply | MeshFormat::Obj | MeshFormat::Glb | MeshFormat::Gltf), gz)) => (f, gz),
        _ => {
            return Err(MeshIoError::Unsupported {
                file: name,
                reason: "can only write .ply, .obj, .glb or .gltf (optionally with .gz)".to_owned(),
            })
        }
    };
    let io_err = |source| MeshIoError::Io { file: name.clone(), source };
    let file_name =
        path.file_name().ok_or_else(|| io_err(io::Error::new(io::ErrorKind::InvalidInput, "path has no file name")))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".tmp-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed)));
    let tmp = dir.join(tmp_name);

    let write = || -> io::Result<()> {
        let file = fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut out = io::BufWriter::new(file);
        if gz {
            let mut enc = flate2::write::GzEncoder::new(&mut out, flate2::Compression::default());
            write_format(mesh, format, &mut enc)?;
            enc.finish()?;
        } else {
            write_format(mesh, format, &mut out)?;
        }
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = fs::remove_file(&tmp);
        io_err(e)
    })
}

fn write_format(mesh: &Mesh, format: MeshFormat, out: &mut impl Write) -> io::Result<()> {
    match format {
        MeshFormat::Ply => write_ply(mesh, out),
        MeshFormat::Obj => write_obj(mesh, out),
        MeshFormat::Glb => write_glb(mesh, out),
        MeshFormat::Gltf => write_gltf(mesh, out),
        MeshFormat::Off => unreachable!("write_mesh_file rejects .off before writing"),
    }
}

/// The format named by `name`'s extension, and whether it ends in `.gz`.
fn format_from_name(name: &str) -> Option<(MeshFormat, bool)> {
    let base = name.rsplit(['/', '\\']).next().unwrap_or(name).to_ascii_lowercase();
    let (base, gz) = match base.strip_suffix(".gz") {
        Some(b) => (b, true),
        None => (base.as_str(), false),
    };
    let format = match base.rsplit_once('.')?.1 {
        "ply" => MeshFormat::Ply,
        "obj" => MeshFormat::Obj,
        "off" => MeshFormat::Off,
        "gltf" => MeshFormat::Gltf,
        "glb" => MeshFormat::Glb,
        _ => return None,
    };
    Some((format, gz))
}

fn malformed(file: &str, reason: impl Into<String>) -> MeshIoError {
    MeshIoError::Malformed { file: file.to_owned(), reason: reason.into() }
}

/// What a format reader returns before the file name is attached.
struct Parsed {
    positions: Vec<[f64; 3]>,
    colors: Option<Vec<[u8; 3]>>,
    faces: FaceSink,
    /// OBJ: unknown statements skipped, and the first one (line, keyword).
    statements_skipped: usize,
    first_skipped: Option<(usize, String)>,
    /// glTF: attributes not kept, and non-triangle primitives skipped.
    dropped_attributes: Vec<String>,
    primitives_skipped: usize,
}

impl Parsed {
    /// What a reader without skipped statements (PLY, OFF) returns.
    fn new(positions: Vec<[f64; 3]>, colors: Option<Vec<[u8; 3]>>, faces: FaceSink) -> Self {
        Parsed {
            positions,
            colors,
            faces,
            statements_skipped: 0,
            first_skipped: None,
            dropped_attributes: Vec::new(),
            primitives_skipped: 0,
        }
    }
}

/// A format reader's failure, without the file name.
#[derive(Debug)]
enum Fail {
    Malformed(String),
    Unsupported(String),
    FaceIndex {
        face: usize,
        vertex: i64,
        vertex_count: usize,
    },
    /// Reading a file beside the input failed (a glTF's external buffer).
    Io(io::Error),
    /// The input and the files it refers to go beyond the cap.
    TooLarge {
        max_bytes: u64,
    },
}

impl Fail {
    fn into_error(self, file: &str) -> MeshIoError {
        let file = file.to_owned();
        match self {
            Fail::Malformed(reason) => MeshIoError::Malformed { file, reason },
            Fail::Unsupported(reason) => MeshIoError::Unsupported { file, reason },
            Fail::FaceIndex { face, vertex, vertex_count } => {
                MeshIoError::FaceIndexOutOfRange { file, face, vertex, vertex_count }
            }
            Fail::Io(source) => MeshIoError::Io { file, source },
            Fail::TooLarge { max_bytes } => MeshIoError::TooLarge { file, max_bytes, decompressed: false },
        }
    }
}

fn fail(reason: impl Into<String>) -> Fail {
    Fail::Malformed(reason.into())
}

/// Collects face records: keeps triangles, fans polygons, skips faces with fewer than 3 corners.
#[derive(Debug, Default)]
struct FaceSink {
    triangles: Vec<[u32; 3]>,
    faces_read: usize,
    faces_skipped: usize,
    polygons_fanned: usize,
}

impl FaceSink {
    fn with_capacity(triangles: usize) -> Self {
        FaceSink { triangles: Vec::with_capacity(triangles), ..Default::default() }
    }

    /// Index (from 0) the next face record will get.
    fn next_face(&self) -> usize {
        self.faces_read
    }

    fn push(&mut self, poly: &[u32]) {
        self.faces_read += 1;
        match poly.len() {
            0..=2 => self.faces_skipped += 1,
            3 => self.triangles.push([poly[0], poly[1], poly[2]]),
            _ => {
                self.polygons_fanned += 1;
                fan_triangulate(poly, &mut self.triangles);
            }
        }
    }
}

/// Checks that every coordinate is finite.
fn check_finite(positions: &[[f64; 3]]) -> Result<(), Fail> {
    match positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        Some(i) => Err(fail(format!("vertex {i} has a non-finite coordinate {:?}", positions[i]))),
        None => Ok(()),
    }
}

/// The largest vertex count whose indices fit in the mesh's `u32` triangles.
const MAX_VERTICES: u64 = u32::MAX as u64 + 1;

/// Checks a mesh before writing it: consistent colours, indices in range, finite coordinates.
fn check_mesh_for_writing(mesh: &Mesh) -> io::Result<()> {
    let invalid = |msg: String| Err(io::Error::new(io::ErrorKind::InvalidInput, msg));
    let n = mesh.positions.len();
    if let Some(c) = &mesh.colors {
        if c.len() != n {
            return invalid(format!("mesh has {} colours for {n} vertices", c.len()));
        }
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return invalid(format!("vertex {i} has a non-finite coordinate {:?}", mesh.positions[i]));
    }
    if let Some((t, tri)) = mesh.triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&v| v as usize >= n)) {
        return invalid(format!("triangle {t} {tri:?} refers to a vertex beyond the {n} vertices"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_from_name_cases() {
        assert_eq!(format_from_name("a/b/horse.PLY.gz"), Some((MeshFormat::Ply, true)));
        assert_eq!(format_from_name("x.obj"), Some((MeshFormat::Obj, false)));
        assert_eq!(format_from_name("C:\\m\\x.off"), Some((MeshFormat::Off, false)));
        assert_eq!(format_from_name("x.stl"), None);
        assert_eq!(format_from_name("d/Box.glTF"), Some((MeshFormat::Gltf, false)));
        assert_eq!(format_from_name("x.glb.gz"), Some((MeshFormat::Glb, true)));
        assert_eq!(format_from_name("ply"), None);
        assert_eq!(format_from_name("dir.ply/mesh"), None);
        assert_eq!(format_from_name(".gz"), None);
    }

    #[test]
    fn face_sink_fans_and_skips() {
        let mut s = FaceSink::default();
        s.push(&[0, 1]);
        s.push(&[0, 1, 2]);
        s.push(&[0, 1, 2, 3, 4]);
        assert_eq!((s.faces_read, s.faces_skipped, s.polygons_fanned), (3, 1, 1));
        assert_eq!(s.triangles, vec![[0, 1, 2], [0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    }
}
