//! glTF 2.0: `.gltf` (JSON, its buffers embedded as base64 `data:` URIs or in files beside it) and
//! `.glb` (the binary container), read and written through the `gltf` crate.
//!
//! Reading. The crate splits the GLB container and deserializes the JSON
//! (`Gltf::from_slice_without_validation`); before that the GLB header is checked here (the crate
//! trusts its length field), and after it, in this order: the required extensions
//! (`KHR_draco_mesh_compression` is refused with its own message, `KHR_mesh_quantization` is read,
//! any other required extension is refused by name), then the crate's validation (indices in range,
//! enums known, POSITION's `min`/`max` present). Then, from the document model:
//! - The scene: the default scene's nodes, or the roots of every scene when there is no default one
//!   (each once), or, without scenes, every mesh once untransformed. Nodes are walked depth first,
//!   children in order; a node reached twice (a cycle, a node with two parents) is an error. Each
//!   node's world matrix (its parent chain's, TRS or `matrix`) is composed in `f64` and applied to
//!   its mesh's positions; a mirroring matrix (negative determinant) also reverses the triangles so
//!   they stay counter-clockwise.
//! - Every primitive of mode TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN (strips and fans become
//!   triangles as the specification numbers them), with indices (`u8`, `u16`, `u32`) or without
//!   (sequential). Primitives are concatenated, each vertex array appended once per node (two
//!   primitives of one node sharing a POSITION accessor share the vertices). POINTS and LINES
//!   primitives are skipped and counted ([`LoadedMesh::primitives_skipped`]).
//! - POSITION as `f32`, or, as `KHR_mesh_quantization` allows, 8/16-bit integers (normalized or
//!   not); sparse accessors with a buffer view are applied. COLOR_0 (VEC3 or VEC4 of `f32` or
//!   normalized `u8`/`u16`) becomes the mesh's 8-bit colours when every primitive read has one;
//!   its values are taken as they are (no linear-to-sRGB conversion) and alpha is dropped. Every
//!   other attribute (NORMAL, TEXCOORD_n, TANGENT, JOINTS_n, WEIGHTS_n, `_CUSTOM`), and morph
//!   targets, are not kept: their names are listed in [`LoadedMesh::dropped_attributes`].
//! - Buffers: the GLB's BIN chunk, base64 `data:` URIs, and relative file names beside the `.gltf`
//!   (only when reading a file, [`super::read_mesh_from_path`]; each read bounded by what is left of
//!   the input cap). Other URIs (`http:`, `file:`, absolute paths) are refused.
//!
//! Every offset, stride and count is checked against its buffer view and buffer before anything is
//! read or sized from it; the mesh the scene's instances make is checked against 4 × the input cap
//! before it is allocated. Truncated or garbled input is an error, never a panic.
//!
//! Writing ([`write_glb`], [`write_gltf`]): one scene, one node, one mesh, one primitive with
//! POSITION (`f32` VEC3 with its `min`/`max`: sw's `f64` positions are rounded to `f32`), COLOR_0
//! when the mesh has colours (normalized `u8` VEC3, each element padded to 4 bytes), and `u16`
//! indices when the vertex count allows, else `u32`. The JSON is built from the crate's `gltf::json`
//! types; every buffer view starts on a 4-byte boundary; the GLB's JSON chunk is padded with spaces
//! and its BIN chunk with zeros. A mesh without triangles becomes a POINTS primitive (which this
//! reader skips), a mesh without vertices an asset without scenes.
//!
//! [`LoadedMesh::primitives_skipped`]: super::LoadedMesh::primitives_skipped
//! [`LoadedMesh::dropped_attributes`]: super::LoadedMesh::dropped_attributes

use std::borrow::Cow;
use std::collections::{BTreeSet, HashMap, HashSet};
use std::fs;
use std::io::{self, Read, Write};
use std::path::Path;

use base64::Engine as _;
use gltf::accessor::{DataType, Dimensions};
use gltf::json;
use gltf::mesh::Mode;

use super::{check_finite, check_mesh_for_writing, fail, lex, show_cap, FaceSink, Fail, MeshFormat, Parsed};
use super::{MAX_INPUT_OPTION, MAX_VERTICES};
use crate::mesh::Mesh;

/// The first 4 bytes of a GLB file.
pub(super) const GLB_MAGIC: &[u8; 4] = b"glTF";

/// The GLB header: magic, version, length.
const GLB_HEADER: usize = 12;

/// A GLB chunk header: length, type.
const CHUNK_HEADER: usize = 8;

const DRACO: &str = "KHR_draco_mesh_compression";

/// Required extensions this reader handles.
const QUANTIZATION: &str = "KHR_mesh_quantization";

const BOM: &[u8] = b"\xef\xbb\xbf";

/// The mesh the scene may make, in bytes (24 per vertex, 3 more with colours, 12 per triangle), is
/// at most this many times the input cap.
pub(super) const MESH_BYTES_PER_INPUT_BYTE: u64 = 4;

/// Where a `.gltf` file's external buffers are read from.
pub(super) struct External<'a> {
    /// The `.gltf` file's directory; `None` when reading bytes that are not a file's.
    pub dir: Option<&'a Path>,
    /// Bytes the external buffers may add up to (what the file itself left of the input cap).
    pub budget: u64,
    /// The input cap, for the error.
    pub max_bytes: u64,
}

/// What [`read`] found beyond the mesh.
pub(super) struct Loaded {
    pub parsed: Parsed,
    /// [`MeshFormat::Glb`] for the binary container, [`MeshFormat::Gltf`] for JSON, whatever the name.
    pub format: MeshFormat,
}

/// The message for Draco-compressed geometry, which this reader does not decode.
fn draco_refusal(what: &str) -> Fail {
    Fail::Unsupported(format!(
        "{what} uses {DRACO} (Draco-compressed geometry), which cde does not decode; export it without Draco compression"
    ))
}

/// A message from elsewhere (serde, the crate) cut to one readable line.
fn clip(msg: impl std::fmt::Display) -> String {
    const MAX: usize = 160;
    let s = msg.to_string().replace(['\n', '\r'], " ");
    if s.chars().count() > MAX {
        format!("{}...", s.chars().take(MAX).collect::<String>())
    } else {
        s
    }
}

/// Reads a glTF or GLB file's bytes (see the module documentation).
pub(super) fn read(data: &[u8], external: External<'_>) -> Result<Loaded, Fail> {
    let glb = data.starts_with(GLB_MAGIC);
    let gltf = if glb {
        check_glb(data)?;
        gltf::Gltf::from_slice_without_validation(data).map_err(|e| fail(format!("not a valid GLB: {}", clip(e))))?
    } else {
        let json = data.strip_prefix(BOM).unwrap_or(data);
        gltf::Gltf::from_slice_without_validation(json).map_err(|e| json_error(json, e))?
    };
    let gltf::Gltf { document, blob } = gltf;
    let root = document.as_json();
    check_extensions(root)?;
    check_position_indices(root)?;
    validate(root)?;
    let max_mesh_bytes = external.max_bytes.saturating_mul(MESH_BYTES_PER_INPUT_BYTE);
    let mut buffers = Buffers { document: &document, blob, data: vec![None; root.buffers.len()], external, used: 0 };
    let parsed = build(&document, &mut buffers, max_mesh_bytes)?;
    Ok(Loaded { parsed, format: if glb { MeshFormat::Glb } else { MeshFormat::Gltf } })
}

/// The error for JSON the crate could not deserialize; a glTF 1.0 file is named as such.
fn json_error(json: &[u8], e: gltf::Error) -> Fail {
    if let Ok(value) = json::deserialize::from_slice::<json::Value>(json) {
        if let Some(v) = value.get("asset").and_then(|a| a.get("version")).and_then(|v| v.as_str()) {
            if !v.starts_with("2.") {
                return Fail::Unsupported(format!("glTF version {} (only glTF 2.0 is read)", lex::show(v.as_bytes())));
            }
        }
        return fail(format!("not a glTF 2.0 document: {}", clip(e)));
    }
    fail(format!("not valid glTF JSON: {}", clip(e)))
}

fn le32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Checks the GLB header and its first chunk's header (the crate subtracts without checking).
fn check_glb(data: &[u8]) -> Result<(), Fail> {
    let n = data.len();
    if n < GLB_HEADER {
        return Err(fail(format!("truncated GLB: {n} bytes, shorter than its {GLB_HEADER}-byte header")));
    }
    let version = le32(data, 4);
    if version != 2 {
        return Err(Fail::Unsupported(format!("GLB version {version} (only glTF 2.0 is read)")));
    }
    let length = le32(data, 8) as usize;
    if length < GLB_HEADER + CHUNK_HEADER {
        return Err(fail(format!("GLB header declares {length} bytes, too few for a header and a JSON chunk")));
    }
    if length > n {
        return Err(fail(format!("truncated GLB: its header declares {length} bytes but there are {n}")));
    }
    if length < n {
        return Err(fail(format!("{} bytes after the {length} bytes the GLB header declares", n - length)));
    }
    let json_len = le32(data, GLB_HEADER) as usize;
    if &data[GLB_HEADER + 4..GLB_HEADER + 8] != b"JSON" {
        return Err(fail("the GLB's first chunk is not its JSON chunk"));
    }
    let json_end = GLB_HEADER + CHUNK_HEADER + json_len;
    if json_end > n {
        return Err(fail(format!("truncated GLB: its {json_len}-byte JSON chunk goes past the end ({n} bytes)")));
    }
    if json_end < n {
        if n - json_end < CHUNK_HEADER {
            return Err(fail(format!(
                "truncated GLB: {} bytes after the JSON chunk, not a chunk header",
                n - json_end
            )));
        }
        let bin_len = le32(data, json_end) as usize;
        if bin_len > n - json_end - CHUNK_HEADER {
            return Err(fail(format!("truncated GLB: its {bin_len}-byte BIN chunk goes past the end ({n} bytes)")));
        }
    }
    Ok(())
}

/// Refuses Draco geometry and required extensions other than `KHR_mesh_quantization`.
fn check_extensions(root: &json::Root) -> Result<(), Fail> {
    for ext in &root.extensions_required {
        match ext.as_str() {
            DRACO => return Err(draco_refusal("the file")),
            QUANTIZATION => {}
            other => {
                return Err(Fail::Unsupported(format!(
                    "the file requires the glTF extension {}, which cde does not support",
                    lex::show(other.as_bytes())
                )))
            }
        }
    }
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if prim.extensions.as_ref().is_some_and(|e| e.others.contains_key(DRACO)) {
                return Err(draco_refusal(&format!("mesh {m} primitive {p}")));
            }
        }
    }
    Ok(())
}

/// The crate's validation of a primitive looks up its POSITION accessor before checking the index.
fn check_position_indices(root: &json::Root) -> Result<(), Fail> {
    let key = json::validation::Checked::Valid(gltf::Semantic::Positions);
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&key) {
                if a.value() >= root.accessors.len() {
                    return Err(fail(format!(
                        "mesh {m} primitive {p}: POSITION is accessor {} but there are {} accessors",
                        a.value(),
                        root.accessors.len()
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The crate's validation; its report on required extensions is [`check_extensions`]'s business.
fn validate(root: &json::Root) -> Result<(), Fail> {
    use json::validation::{Error, Validate};
    let mut first = None;
    let mut count = 0usize;
    root.validate(root, json::Path::new, &mut |path: &dyn Fn() -> json::Path, error: Error| {
        if error == Error::Unsupported {
            return;
        }
        count += 1;
        if first.is_none() {
            first = Some(format!("{}: {error}", clip(path())));
        }
    });
    match first {
        None => Ok(()),
        Some(f) if count == 1 => Err(fail(format!("invalid glTF: {f}"))),
        Some(f) => Err(fail(format!("invalid glTF: {f} (and {} more)", count - 1))),
    }
}

/// The buffers' bytes, loaded when first needed, each cut to its `byteLength`.
struct Buffers<'a> {
    document: &'a gltf::Document,
    blob: Option<Vec<u8>>,
    data: Vec<Option<Vec<u8>>>,
    external: External<'a>,
    /// External bytes read so far.
    used: u64,
}

impl Buffers<'_> {
    /// Loads every buffer `acc` reads (its view's, its sparse views').
    fn load_for(&mut self, acc: &gltf::Accessor) -> Result<(), Fail> {
        if let Some(v) = acc.view() {
            self.load(v.buffer().index())?;
        }
        if let Some(s) = acc.sparse() {
            self.load(s.indices().view().buffer().index())?;
            self.load(s.values().view().buffer().index())?;
        }
        Ok(())
    }

    fn load(&mut self, i: usize) -> Result<(), Fail> {
        if self.data[i].is_some() {
            return Ok(());
        }
        let buffer = self.document.buffers().nth(i).expect("validated buffer index");
        let length = buffer.length();
        let mut bytes = match buffer.source() {
            gltf::buffer::Source::Bin => match (i, self.blob.take()) {
                (0, Some(b)) => b,
                _ => return Err(fail(format!("buffer {i} has no uri and is not the GLB's BIN chunk"))),
            },
            gltf::buffer::Source::Uri(uri) => match uri.strip_prefix("data:") {
                Some(rest) => decode_data_uri(i, rest)?,
                None => self.read_file(i, uri, length)?,
            },
        };
        if bytes.len() < length {
            return Err(fail(format!("buffer {i} holds {} bytes, fewer than its byteLength {length}", bytes.len())));
        }
        bytes.truncate(length);
        self.data[i] = Some(bytes);
        Ok(())
    }

    /// A buffer in a file beside the `.gltf`: exactly `length` bytes of it, within the budget.
    fn read_file(&mut self, i: usize, uri: &str, length: usize) -> Result<Vec<u8>, Fail> {
        let shown = lex::show(uri.as_bytes());
        let scheme = uri.split_once(':').is_some_and(|(s, _)| !s.contains(['/', '\\']));
        if scheme || uri.starts_with(['/', '\\']) {
            return Err(Fail::Unsupported(format!(
                "buffer {i} is at {shown}; only embedded (data:) buffers and relative file names are read"
            )));
        }
        let Some(rel) = percent_decode(uri) else {
            return Err(fail(format!("buffer {i}: bad percent-encoding in its uri {shown}")));
        };
        let Some(dir) = self.external.dir else {
            return Err(Fail::Unsupported(format!(
                "buffer {i} is in the file {shown}, which is read only when reading the .gltf from a file"
            )));
        };
        if length as u64 > self.external.budget.saturating_sub(self.used) {
            return Err(Fail::TooLarge { max_bytes: self.external.max_bytes });
        }
        let path = dir.join(rel);
        let io_fail =
            |e: io::Error| Fail::Io(io::Error::new(e.kind(), format!("buffer {i} ({}): {e}", path.display())));
        let file = fs::File::open(&path).map_err(io_fail)?;
        let mut bytes = Vec::new();
        file.take(length as u64).read_to_end(&mut bytes).map_err(io_fail)?;
        if bytes.len() < length {
            return Err(fail(format!(
                "buffer {i}: {} has {} bytes, fewer than its byteLength {length}",
                path.display(),
                bytes.len()
            )));
        }
        self.used += length as u64;
        Ok(bytes)
    }

    fn get(&self, i: usize) -> &[u8] {
        self.data[i].as_deref().expect("buffer loaded before use")
    }
}

/// Decodes a `data:` URI's payload (`rest` is what follows `data:`); only base64 ones are buffers.
fn decode_data_uri(i: usize, rest: &str) -> Result<Vec<u8>, Fail> {
    let Some((meta, payload)) = rest.split_once(',') else {
        return Err(fail(format!("buffer {i}: a data URI without a ','")));
    };
    if !meta.ends_with(";base64") {
        return Err(Fail::Unsupported(format!("buffer {i}: a data URI that is not base64")));
    }
    let engine = base64::engine::GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        base64::engine::GeneralPurposeConfig::new()
            .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
    );
    engine.decode(payload).map_err(|e| fail(format!("buffer {i}: bad base64 in its data URI: {e}")))
}

/// Decodes `%XX` escapes; `None` if one is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// An affine transform, row-major: `p' = A[..][0..3] · p + A[..][3]`.
type Affine = [[f64; 4]; 3];

fn compose(a: &Affine, b: &Affine) -> Affine {
    let mut m = [[0.0; 4]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[r][k] * b[k][c]).sum::<f64>() + if c == 3 { a[r][3] } else { 0.0 };
        }
    }
    m
}

fn apply(m: &Affine, p: [f64; 3]) -> [f64; 3] {
    let row = |r: &[f64; 4]| r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + r[3];
    [row(&m[0]), row(&m[1]), row(&m[2])]
}

fn determinant(m: &Affine) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// A node's own transform, `None` for the identity.
fn local_transform(node: &gltf::Node) -> Result<Option<Affine>, Fail> {
    let m: Affine = match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            // Column-major: matrix[column][row].
            let f = |r: usize, c: usize| f64::from(matrix[c][r]);
            if [f(3, 0), f(3, 1), f(3, 2), f(3, 3)] != [0.0, 0.0, 0.0, 1.0] {
                return Err(fail(format!("node {}: its matrix is not affine (last row not 0 0 0 1)", node.index())));
            }
            [0, 1, 2].map(|r| [f(r, 0), f(r, 1), f(r, 2), f(r, 3)])
        }
        gltf::scene::Transform::Decomposed { translation: t, rotation: q, scale: s } => {
            let [x, y, z, w] = q.map(f64::from);
            let rot = [
                [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
                [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
                [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
            ];
            [0, 1, 2].map(|r| {
                [rot[r][0] * f64::from(s[0]), rot[r][1] * f64::from(s[1]), rot[r][2] * f64::from(s[2]), f64::from(t[r])]
            })
        }
    };
    const IDENTITY: Affine = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]];
    Ok((m != IDENTITY).then_some(m))
}

/// A mesh placed by a node: its world transform (`None`: the identity).
struct Instance {
    mesh: usize,
    transform: Option<Affine>,
}

/// The meshes the scene places (see the module documentation).
fn instances(doc: &gltf::Document) -> Result<Vec<Instance>, Fail> {
    let mut roots: Vec<usize> = match doc.default_scene() {
        Some(s) => s.nodes().map(|n| n.index()).collect(),
        None if doc.scenes().len() > 0 => doc.scenes().flat_map(|s| s.nodes().map(|n| n.index())).collect(),
        None => return Ok(doc.meshes().map(|m| Instance { mesh: m.index(), transform: None }).collect()),
    };
    let mut listed = vec![false; doc.nodes().len()];
    roots.retain(|&r| !std::mem::replace(&mut listed[r], true));
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let mut seen = vec![false; nodes.len()];
    let mut out = Vec::new();
    let mut stack: Vec<(usize, Option<Affine>)> = roots.iter().rev().map(|&r| (r, None)).collect();
    while let Some((i, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[i], true) {
            return Err(fail(format!("node {i} is reached twice from the scene (the node hierarchy must be a tree)")));
        }
        let node = &nodes[i];
        let world = match (parent, local_transform(node)?) {
            (Some(p), Some(l)) => Some(compose(&p, &l)),
            (p, l) => p.or(l),
        };
        if let Some(m) = node.mesh() {
            out.push(Instance { mesh: m.index(), transform: world });
        }
        stack.extend(node.children().map(|c| (c.index(), world)).collect::<Vec<_>>().into_iter().rev());
    }
    Ok(out)
}

/// Where an accessor's elements are: element `i`, component `c` at
/// `start + i * stride + c * component size` of buffer `buffer` (checked to be inside it).
#[derive(Clone, Copy)]
struct Layout {
    buffer: usize,
    start: usize,
    stride: usize,
    count: usize,
    ty: DataType,
    components: usize,
    normalized: bool,
}

impl Layout {
    /// Checks `count` elements of `components` × `ty` from `offset` in `view`, `stride` apart
    /// (tightly packed when `None`), against the view and its buffer.
    #[allow(clippy::too_many_arguments)]
    fn new(
        what: &dyn Fn() -> String,
        view: &gltf::buffer::View,
        offset: usize,
        stride: Option<usize>,
        count: usize,
        ty: DataType,
        components: usize,
        normalized: bool,
    ) -> Result<Layout, Fail> {
        let elem = ty.size() * components;
        let stride = stride.unwrap_or(elem);
        if offset > view.length() {
            return Err(fail(format!(
                "{}: byteOffset {offset} is past the end of buffer view {}",
                what(),
                view.index()
            )));
        }
        if stride < elem {
            return Err(fail(format!("{}: byteStride {stride} is less than its {elem}-byte elements", what())));
        }
        let buffer = view.buffer();
        let view_end = view.offset() as u128 + view.length() as u128;
        if view_end > buffer.length() as u128 {
            return Err(fail(format!(
                "buffer view {} (bytes {}..{view_end}) goes past the end of buffer {} ({} bytes)",
                view.index(),
                view.offset(),
                buffer.index(),
                buffer.length()
            )));
        }
        if count > 0 {
            let end = offset as u128 + (count as u128 - 1) * stride as u128 + elem as u128;
            if end > view.length() as u128 {
                return Err(fail(format!(
                    "{}: {count} elements of {elem} bytes from byte {offset}, {stride} apart, go past the end of buffer view {} ({} bytes)",
                    what(),
                    view.index(),
                    view.length()
                )));
            }
        }
        Ok(Layout { buffer: buffer.index(), start: view.offset() + offset, stride, count, ty, components, normalized })
    }

    /// Component `c` of element `i`, normalized to 0..1 or -1..1 if the accessor says so.
    fn value(&self, data: &[u8], i: usize, c: usize) -> f64 {
        let at = self.start + i * self.stride + c * self.ty.size();
        let b = &data[at..at + self.ty.size()];
        let n = self.normalized;
        match self.ty {
            DataType::I8 => {
                let v = f64::from(b[0] as i8);
                if n {
                    (v / 127.0).max(-1.0)
                } else {
                    v
                }
            }
            DataType::U8 => f64::from(b[0]) / if n { 255.0 } else { 1.0 },
            DataType::I16 => {
                let v = f64::from(i16::from_le_bytes([b[0], b[1]]));
                if n {
                    (v / 32767.0).max(-1.0)
                } else {
                    v
                }
            }
            DataType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])) / if n { 65535.0 } else { 1.0 },
            DataType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            DataType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        }
    }
}

/// The accessor's layout, checked: its buffer view, offset, stride and count.
fn layout(acc: &gltf::Accessor, what: &dyn Fn() -> String) -> Result<Layout, Fail> {
    let Some(view) = acc.view() else {
        return Err(Fail::Unsupported(format!("{}: a sparse accessor without a bufferView", what())));
    };
    let dims = acc.dimensions().multiplicity();
    Layout::new(what, &view, acc.offset(), view.stride(), acc.count(), acc.data_type(), dims, acc.normalized())
}

/// Reads an accessor of `N` components per element as `f64` (normalized if it says so), with its
/// sparse substitutions. The caller has checked its type and loaded its buffers.
fn read_accessor<const N: usize>(
    acc: &gltf::Accessor,
    buffers: &Buffers,
    what: &dyn Fn() -> String,
) -> Result<Vec<[f64; N]>, Fail> {
    let lay = layout(acc, what)?;
    debug_assert_eq!(lay.components, N);
    let data = buffers.get(lay.buffer);
    let mut out: Vec<[f64; N]> = (0..lay.count).map(|i| std::array::from_fn(|c| lay.value(data, i, c))).collect();
    if let Some(sparse) = acc.sparse() {
        let k = sparse.count();
        let (iv, vv) = (sparse.indices(), sparse.values());
        let ity = match iv.index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let sparse_what = || format!("{} (sparse indices)", what());
        let idx = Layout::new(&sparse_what, &iv.view(), iv.offset(), None, k, ity, 1, false)?;
        let values_what = || format!("{} (sparse values)", what());
        let vals = Layout::new(&values_what, &vv.view(), vv.offset(), None, k, lay.ty, N, lay.normalized)?;
        let (idata, vdata) = (buffers.get(idx.buffer), buffers.get(vals.buffer));
        let mut previous = None;
        for j in 0..k {
            let target = idx.value(idata, j, 0) as usize;
            if target >= out.len() || previous.is_some_and(|p| target <= p) {
                return Err(fail(format!(
                    "{}: sparse index {target} is out of range or not increasing ({} elements)",
                    what(),
                    out.len()
                )));
            }
            previous = Some(target);
            out[target] = std::array::from_fn(|c| vals.value(vdata, j, c));
        }
    }
    Ok(out)
}

/// A primitive that is read: which instance, which primitive of which mesh, its accessors.
struct Piece<'a> {
    instance: usize,
    mesh: usize,
    primitive: usize,
    mode: Mode,
    positions: gltf::Accessor<'a>,
    colors: Option<gltf::Accessor<'a>>,
    indices: Option<gltf::Accessor<'a>>,
}

impl Piece<'_> {
    /// The primitive, for messages.
    fn label(&self) -> String {
        format!("mesh {} primitive {}", self.mesh, self.primitive)
    }

    /// Corners: the index count, or the vertex count without indices.
    fn corners(&self) -> usize {
        self.indices.as_ref().unwrap_or(&self.positions).count()
    }

    fn triangles(&self) -> Result<usize, Fail> {
        let n = self.corners();
        match self.mode {
            Mode::Triangles if !n.is_multiple_of(3) => {
                Err(fail(format!("{}: {n} indices for TRIANGLES, not a multiple of 3", self.label())))
            }
            Mode::Triangles => Ok(n / 3),
            _ => Ok(n.saturating_sub(2)),
        }
    }

    /// The key of its vertex array within a node.
    fn vertex_key(&self, with_colors: bool) -> (usize, Option<usize>) {
        (self.positions.index(), if with_colors { self.colors.as_ref().map(|c| c.index()) } else { None })
    }
}

fn check_positions_type(acc: &gltf::Accessor, label: &str) -> Result<(), Fail> {
    if acc.dimensions() != Dimensions::Vec3 {
        return Err(fail(format!("{label}: POSITION accessor {} is {:?}, not VEC3", acc.index(), acc.dimensions())));
    }
    if acc.data_type() == DataType::U32 {
        return Err(fail(format!("{label}: POSITION accessor {} has 32-bit integer components", acc.index())));
    }
    Ok(())
}

/// Whether COLOR_0 can become 8-bit RGB: VEC3/VEC4 of f32 or normalized u8/u16.
fn color_type_ok(acc: &gltf::Accessor) -> bool {
    matches!(acc.dimensions(), Dimensions::Vec3 | Dimensions::Vec4)
        && match acc.data_type() {
            DataType::F32 => true,
            DataType::U8 | DataType::U16 => acc.normalized(),
            _ => false,
        }
}

/// Builds the mesh from the scene's instances.
fn build(doc: &gltf::Document, buffers: &mut Buffers, max_mesh_bytes: u64) -> Result<Parsed, Fail> {
    let instances = instances(doc)?;
    let meshes: Vec<gltf::Mesh> = doc.meshes().collect();
    let mut pieces = Vec::new();
    let mut primitives_skipped = 0;
    let mut dropped = BTreeSet::new();
    for (k, inst) in instances.iter().enumerate() {
        for prim in meshes[inst.mesh].primitives() {
            // Nodes × primitives can be far more than the file's bytes: each counts against the cap.
            if (pieces.len() as u64 + 1).saturating_mul(PIECE_BYTES) > max_mesh_bytes {
                return Err(too_big(pieces.len() as u64, "primitives placed", max_mesh_bytes));
            }
            let label = format!("mesh {} primitive {}", inst.mesh, prim.index());
            let mode = prim.mode();
            if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                primitives_skipped += 1;
                continue;
            }
            let positions = prim.get(&gltf::Semantic::Positions).expect("validated: POSITION present");
            check_positions_type(&positions, &label)?;
            if let Some(ix) = prim.indices() {
                if ix.dimensions() != Dimensions::Scalar
                    || !matches!(ix.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
                {
                    return Err(fail(format!(
                        "{label}: indices accessor {} is not unsigned integer SCALAR",
                        ix.index()
                    )));
                }
            }
            for (semantic, _) in prim.attributes() {
                if semantic != gltf::Semantic::Positions {
                    dropped.insert(semantic.to_string());
                }
            }
            if prim.morph_targets().next().is_some() {
                dropped.insert("morph targets".to_string());
            }
            let colors = prim.get(&gltf::Semantic::Colors(0));
            let (mesh, primitive, indices) = (inst.mesh, prim.index(), prim.indices());
            pieces.push(Piece { instance: k, mesh, primitive, mode, positions, colors, indices });
        }
    }
    // Colours when every primitive read has a usable COLOR_0.
    let with_colors = !pieces.is_empty() && pieces.iter().all(|p| p.colors.as_ref().is_some_and(color_type_ok));
    if with_colors {
        dropped.remove("COLOR_0");
        for p in &pieces {
            let (c, n) = (p.colors.as_ref().map_or(0, |c| c.count()), p.positions.count());
            if c != n {
                return Err(fail(format!("{}: COLOR_0 has {c} elements but POSITION has {n}", p.label())));
            }
        }
    }

    // Sizes first, from checked layouts: nothing is allocated for what the input does not hold.
    let (mut vertices, mut triangles) = (0u64, 0u64);
    let mut blocks = HashSet::new();
    let vertex_bytes = if with_colors { 27 } else { 24 };
    for p in &pieces {
        let what = || format!("{}: POSITION accessor {}", p.label(), p.positions.index());
        layout(&p.positions, &what)?;
        if let Some(ix) = &p.indices {
            layout(ix, &|| format!("{}: indices accessor {}", p.label(), ix.index()))?;
        }
        if let (true, Some(c)) = (with_colors, &p.colors) {
            layout(c, &|| format!("{}: COLOR_0 accessor {}", p.label(), c.index()))?;
        }
        if blocks.insert((p.instance, p.vertex_key(with_colors))) {
            vertices += p.positions.count() as u64;
        }
        triangles += p.triangles()? as u64;
        let mesh_bytes = vertices.saturating_mul(vertex_bytes).saturating_add(triangles.saturating_mul(12));
        if vertices > MAX_VERTICES {
            return Err(Fail::Unsupported(format!("the scene makes a mesh of more than {MAX_VERTICES} vertices")));
        }
        if mesh_bytes > max_mesh_bytes {
            return Err(too_big(mesh_bytes, "bytes of mesh", max_mesh_bytes));
        }
    }

    let mut positions: Vec<[f64; 3]> = Vec::with_capacity(vertices as usize);
    let mut colors: Option<Vec<[u8; 3]>> = with_colors.then(|| Vec::with_capacity(vertices as usize));
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(triangles as usize);
    let mut decoded: HashMap<usize, Vec<[f64; 3]>> = HashMap::new();
    let mut base_of: HashMap<(usize, (usize, Option<usize>)), u32> = HashMap::new();
    for p in &pieces {
        let inst = &instances[p.instance];
        let key = (p.instance, p.vertex_key(with_colors));
        let base = match base_of.get(&key) {
            Some(&b) => b,
            None => {
                let b = positions.len() as u32;
                let pa = &p.positions;
                let src = match decoded.entry(pa.index()) {
                    std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                    std::collections::hash_map::Entry::Vacant(e) => {
                        buffers.load_for(pa)?;
                        let what = || format!("{}: POSITION accessor {}", p.label(), pa.index());
                        e.insert(read_accessor::<3>(pa, buffers, &what)?)
                    }
                };
                match &inst.transform {
                    Some(m) => positions.extend(src.iter().map(|&q| apply(m, q))),
                    None => positions.extend_from_slice(src),
                }
                if let (Some(out), Some(ca)) = (colors.as_mut(), &p.colors) {
                    buffers.load_for(ca)?;
                    let what = || format!("{}: COLOR_0 accessor {}", p.label(), ca.index());
                    match ca.dimensions() {
                        Dimensions::Vec3 => {
                            out.extend(read_accessor::<3>(ca, buffers, &what)?.iter().map(|c| to_rgb8(&c[..])))
                        }
                        _ => out.extend(read_accessor::<4>(ca, buffers, &what)?.iter().map(|c| to_rgb8(&c[..3]))),
                    }
                }
                base_of.insert(key, b);
                b
            }
        };
        let vertex_count = p.positions.count();
        let corners: Vec<u32> = match &p.indices {
            Some(ix) => {
                buffers.load_for(ix)?;
                let what = || format!("{}: indices accessor {}", p.label(), ix.index());
                read_accessor::<1>(ix, buffers, &what)?.into_iter().map(|[v]| v as u32).collect()
            }
            None => (0..vertex_count as u32).collect(),
        };
        let flip = inst.transform.as_ref().is_some_and(|m| determinant(m) < 0.0);
        let first_face = tris.len();
        for t in 0..p.triangles()? {
            let [a, b, c] = match p.mode {
                Mode::Triangles => [3 * t, 3 * t + 1, 3 * t + 2],
                Mode::TriangleStrip if t % 2 == 0 => [t, t + 1, t + 2],
                Mode::TriangleStrip => [t, t + 2, t + 1],
                _ => [t + 1, t + 2, 0],
            };
            let mut tri = [corners[a], corners[b], corners[c]];
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= vertex_count) {
                return Err(Fail::FaceIndex { face: first_face + t, vertex: i64::from(v), vertex_count });
            }
            if flip {
                tri.swap(1, 2);
            }
            tris.push(tri.map(|v| v + base));
        }
    }
    check_finite(&positions)?;
    let faces = FaceSink { faces_read: tris.len(), triangles: tris, ..FaceSink::default() };
    let mut parsed = Parsed::new(positions, colors, faces);
    parsed.dropped_attributes = dropped.into_iter().collect();
    parsed.primitives_skipped = primitives_skipped;
    Ok(parsed)
}

/// What one placed primitive costs against the cap, beyond its vertices and triangles.
const PIECE_BYTES: u64 = 64;

/// The scene makes more than the cap allows.
fn too_big(n: u64, what: &str, max_mesh_bytes: u64) -> Fail {
    Fail::Unsupported(format!(
        "the scene makes {n} or more {what}, more than {MESH_BYTES_PER_INPUT_BYTE} × the {} input cap allows (raise it with {MAX_INPUT_OPTION})",
        show_cap(max_mesh_bytes / MESH_BYTES_PER_INPUT_BYTE)
    ))
}

fn to_rgb8(c: &[f64]) -> [u8; 3] {
    [0, 1, 2].map(|k| (c[k].clamp(0.0, 1.0) * 255.0).round() as u8)
}

// ---------------------------------------------------------------------------------------------
// Writing.

fn invalid(msg: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg.into())
}

fn pad4(bin: &mut Vec<u8>) {
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
}

/// The document and its one buffer's bytes, which `embed` puts in the buffer's `data:` URI too.
fn document(mesh: &Mesh, embed: bool) -> io::Result<(json::Root, Vec<u8>)> {
    use json::accessor::{ComponentType, GenericComponentType, Type};
    use json::validation::{Checked::Valid, USize64};

    check_mesh_for_writing(mesh)?;
    let n = mesh.positions.len();
    if n as u64 >= u32::MAX as u64 {
        return Err(invalid(format!("{n} vertices: glTF's 32-bit indices allow fewer than {}", u32::MAX)));
    }
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("cde-sw {}", env!("CARGO_PKG_VERSION"))),
            version: "2.0".to_string(),
            copyright: None,
            extensions: None,
            extras: Default::default(),
            min_version: None,
        },
        ..Default::default()
    };
    if n == 0 {
        // Nothing to place: the asset alone (a scene needs at least one node).
        return Ok((root, Vec::new()));
    }

    let mut bin = Vec::with_capacity(n * 16 + mesh.triangles.len() * 12 + 8);
    let buffer = json::Index::new(0);
    let view = |root: &mut json::Root, bin: &mut Vec<u8>, start: usize, stride: Option<usize>, target| {
        pad4(bin);
        root.push(json::buffer::View {
            buffer,
            byte_length: USize64::from(bin.len() - start),
            byte_offset: Some(USize64::from(start)),
            byte_stride: stride.map(json::buffer::Stride),
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: Default::default(),
        })
    };
    let accessor =
        |view, count: usize, ty, comp, normalized, min: Option<json::Value>, max: Option<json::Value>| json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(GenericComponentType(comp)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(ty),
            min,
            max,
            name: None,
            normalized,
            sparse: None,
        };

    // POSITION: f32, with the bounds of the values as written.
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for (i, p) in mesh.positions.iter().enumerate() {
        for k in 0..3 {
            let c = p[k] as f32;
            if !c.is_finite() {
                return Err(invalid(format!("vertex {i} coordinate {} does not fit in a 32-bit float", p[k])));
            }
            lo[k] = lo[k].min(c);
            hi[k] = hi[k].max(c);
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let pos_view = view(&mut root, &mut bin, 0, None, json::buffer::Target::ArrayBuffer);
    let bounds = |b: [f32; 3]| json::Value::from(b.iter().map(|&v| json::Value::from(v)).collect::<Vec<_>>());
    let pos =
        root.push(accessor(pos_view, n, Type::Vec3, ComponentType::F32, false, Some(bounds(lo)), Some(bounds(hi))));
    let mut attributes = std::collections::BTreeMap::new();
    attributes.insert(Valid(gltf::Semantic::Positions), pos);

    // COLOR_0: normalized u8 RGB, each element padded to 4 bytes (vertex attribute alignment).
    if let Some(colors) = &mesh.colors {
        let start = bin.len();
        for c in colors {
            bin.extend_from_slice(&[c[0], c[1], c[2], 0]);
        }
        let v = view(&mut root, &mut bin, start, Some(4), json::buffer::Target::ArrayBuffer);
        let a = root.push(accessor(v, n, Type::Vec3, ComponentType::U8, true, None, None));
        attributes.insert(Valid(gltf::Semantic::Colors(0)), a);
    }

    // Indices: u16 when every index is below 65535 (the restart value is not allowed), else u32.
    let indices = if mesh.triangles.is_empty() {
        None
    } else {
        let start = bin.len();
        let short = n <= u16::MAX as usize;
        for &v in mesh.triangles.iter().flatten() {
            if short {
                bin.extend_from_slice(&(v as u16).to_le_bytes());
            } else {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
        let v = view(&mut root, &mut bin, start, None, json::buffer::Target::ElementArrayBuffer);
        let comp = if short { ComponentType::U16 } else { ComponentType::U32 };
        Some(root.push(accessor(v, mesh.triangles.len() * 3, Type::Scalar, comp, false, None, None)))
    };

    root.buffers.push(json::Buffer {
        byte_length: USize64::from(bin.len()),
        name: None,
        uri: embed.then(|| {
            format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin))
        }),
        extensions: None,
        extras: Default::default(),
    });
    let primitive = json::mesh::Primitive {
        attributes,
        extensions: None,
        extras: Default::default(),
        indices,
        material: None,
        // A mesh without triangles keeps its vertices as points.
        mode: Valid(if indices.is_some() { Mode::Triangles } else { Mode::Points }),
        targets: None,
    };
    let mesh_index = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: None,
        primitives: vec![primitive],
        weights: None,
    });
    let node = root.push(json::Node { mesh: Some(mesh_index), ..Default::default() });
    let scene = json::Scene { extensions: None, extras: Default::default(), name: None, nodes: vec![node] };
    root.scene = Some(root.push(scene));
    Ok((root, bin))
}

/// Writes `mesh` as a binary glTF 2.0 file (GLB): see the module documentation. Positions are
/// rounded from `f64` to `f32`; a coordinate beyond `f32`'s range is an error.
pub fn write_glb(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    let (root, bin) = document(mesh, false)?;
    let json = json::serialize::to_vec(&root).map_err(io::Error::other)?;
    let total = GLB_HEADER as u64 + CHUNK_HEADER as u64 * 2 + json.len() as u64 + 3 + bin.len() as u64;
    if total > u32::MAX as u64 {
        return Err(invalid(format!("{total} bytes: a GLB file is limited to 4 GiB")));
    }
    let glb = gltf::Glb {
        header: gltf::binary::Header { magic: *GLB_MAGIC, version: 2, length: 0 },
        json: Cow::Owned(json),
        bin: (!bin.is_empty()).then_some(Cow::Owned(bin)),
    };
    let mut w = io::BufWriter::new(out);
    glb.to_writer(&mut w).map_err(|e| match e {
        gltf::Error::Io(e) => e,
        other => io::Error::other(other.to_string()),
    })?;
    w.flush()
}

/// Writes `mesh` as a glTF 2.0 JSON file with its buffer embedded as a base64 `data:` URI (about a
/// third larger than [`write_glb`]'s); otherwise the same document.
pub fn write_gltf(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    let (root, _) = document(mesh, true)?;
    let mut w = io::BufWriter::new(out);
    json::serialize::to_writer_pretty(&mut w, &root).map_err(io::Error::other)?;
    w.write_all(b"\n")?;
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("plain.bin").as_deref(), Some("plain.bin"));
        assert_eq!(percent_decode("bad%2"), None);
        assert_eq!(percent_decode("bad%zz"), None);
    }

    #[test]
    fn trs_matches_the_crate() {
        let node = json::Node {
            translation: Some([1.0, -2.0, 3.0]),
            rotation: Some(json::scene::UnitQuaternion([0.0, 0.382_683_43, 0.0, 0.923_879_5])),
            scale: Some([2.0, 3.0, -1.0]),
            ..Default::default()
        };
        let root = json::Root { nodes: vec![node], ..Default::default() };
        let doc = gltf::Document::from_json_without_validation(root);
        let n = doc.nodes().next().unwrap();
        let ours = local_transform(&n).unwrap().unwrap();
        let theirs = n.transform().matrix();
        for r in 0..3 {
            for c in 0..4 {
                assert!((ours[r][c] - f64::from(theirs[c][r])).abs() < 1e-6, "{r} {c}");
            }
        }
        assert!(determinant(&ours) < 0.0);
    }
}
