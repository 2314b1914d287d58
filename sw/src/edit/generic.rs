//! The paper's "generic" editor: an indexed triangle list with vertex-to-face adjacency, applying the
//! same primitives with the same semantics and errors. It is the oracle for the compression-domain
//! editor and the baseline of the measurements.

use super::{same_oriented, EditError, EditOp};
use crate::mesh::Mesh;

#[derive(Clone, Debug)]
/// A plain indexed-mesh editor with the same primitives and errors as [`crate::edit::Session`] (the oracle
/// and baseline of the tests and benches).
pub struct GenericEditor {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Faces, deleted ones included.
    pub faces: Vec<[u32; 3]>,
    /// Whether each face is live.
    pub alive: Vec<bool>,
    /// Faces of each vertex (live and dead).
    pub adjacency: Vec<Vec<u32>>,
    /// Moves must land inside this box (the stream's quantization box).
    pub bounds: ([f64; 3], [f64; 3]),
    undo: Vec<GenUndo>,
}

#[derive(Clone, Debug)]
enum GenUndo {
    Deleted(Vec<u32>),
    Added(u32),
    Moved(u32, [f64; 3]),
}

impl GenericEditor {
    /// An editor over `mesh`, with the quantization box `bounds` (min, max) for moves.
    pub fn new(mesh: &Mesh, bounds: ([f64; 3], [f64; 3])) -> Self {
        let mut adjacency = vec![Vec::new(); mesh.positions.len()];
        for (f, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                adjacency[v as usize].push(f as u32);
            }
        }
        GenericEditor {
            positions: mesh.positions.clone(),
            faces: mesh.triangles.clone(),
            alive: vec![true; mesh.triangles.len()],
            adjacency,
            bounds,
            undo: Vec::new(),
        }
    }

    fn check(&self, v: u32) -> Result<(), EditError> {
        if v as usize >= self.positions.len() {
            return Err(EditError::VertexOutOfRange { v, count: self.positions.len() as u32 });
        }
        Ok(())
    }

    fn live_faces_of(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.adjacency[v as usize].iter().copied().filter(|&f| self.alive[f as usize])
    }

    fn delete(&mut self, fs: Vec<u32>) {
        for &f in &fs {
            self.alive[f as usize] = false;
        }
        self.undo.push(GenUndo::Deleted(fs));
    }

    /// Applies one primitive; on error nothing has changed.
    pub fn apply(&mut self, op: &EditOp) -> Result<(), EditError> {
        match *op {
            EditOp::MoveVertex { v, to } => {
                self.check(v)?;
                let to = [to.0, to.1, to.2];
                let (lo, hi) = self.bounds;
                if !(0..3).all(|i| to[i].is_finite() && to[i] >= lo[i] && to[i] <= hi[i]) {
                    return Err(EditError::OutsideBox { x: to[0], y: to[1], z: to[2], min: lo, max: hi });
                }
                self.undo.push(GenUndo::Moved(v, self.positions[v as usize]));
                self.positions[v as usize] = to;
            }
            EditOp::DeleteVertex { v } => {
                self.check(v)?;
                let fs: Vec<u32> = self.live_faces_of(v).collect();
                if fs.is_empty() {
                    return Err(EditError::NoLiveFace { v });
                }
                self.delete(fs);
            }
            EditOp::DeleteEdge { v0, v1 } => {
                self.check(v0)?;
                self.check(v1)?;
                let fs: Vec<u32> =
                    self.live_faces_of(v0).filter(|&f| v0 != v1 && self.faces[f as usize].contains(&v1)).collect();
                if fs.is_empty() {
                    return Err(EditError::NoSuchEdge { v0, v1 });
                }
                self.delete(fs);
            }
            EditOp::DeleteFace { v0, v1, v2 } => {
                for v in [v0, v1, v2] {
                    self.check(v)?;
                }
                let t = [v0, v1, v2];
                let f = self.live_faces_of(v0).find(|&f| same_oriented(self.faces[f as usize], t));
                let Some(f) = f else { return Err(EditError::NoSuchFace { v0, v1, v2 }) };
                self.delete(vec![f]);
            }
            EditOp::AddFace { v0, v1, v2 } => {
                for v in [v0, v1, v2] {
                    self.check(v)?;
                }
                let t = [v0, v1, v2];
                if v0 == v1 || v1 == v2 || v0 == v2 {
                    return Err(EditError::RepeatedVertex { v0, v1, v2 });
                }
                if self.live_faces_of(v0).any(|f| same_oriented(self.faces[f as usize], t)) {
                    return Err(EditError::DuplicateFace { v0, v1, v2 });
                }
                let f = self.faces.len() as u32;
                self.faces.push(t);
                self.alive.push(true);
                for v in t {
                    self.adjacency[v as usize].push(f);
                }
                self.undo.push(GenUndo::Added(f));
            }
        }
        Ok(())
    }

    /// Undoes the last primitive; false when there is nothing to undo.
    pub fn undo(&mut self) -> bool {
        match self.undo.pop() {
            None => false,
            Some(GenUndo::Deleted(fs)) => {
                for f in fs {
                    self.alive[f as usize] = true;
                }
                true
            }
            Some(GenUndo::Added(f)) => {
                self.alive[f as usize] = false;
                true
            }
            Some(GenUndo::Moved(v, p)) => {
                self.positions[v as usize] = p;
                true
            }
        }
    }

    /// Live triangles.
    pub fn live_triangles(&self) -> Vec<[u32; 3]> {
        self.faces.iter().zip(&self.alive).filter(|(_, &a)| a).map(|(t, _)| *t).collect()
    }

    /// Data bytes held: positions (as f32, as an editor of this kind stores them), triangles, flags and
    /// adjacency lists, counted from the structures' lengths.
    pub fn data_bytes(&self) -> usize {
        self.positions.len() * 12
            + self.faces.len() * 12
            + self.alive.len()
            + self.adjacency.iter().map(|a| a.len() * 4 + std::mem::size_of::<Vec<u32>>()).sum::<usize>()
    }
}
