//! A half-edge editor: the role of the paper's winged-edge baseline (§5.1, Table 2). It applies the same
//! primitives with the same semantics and errors as [`GenericEditor`](super::generic::GenericEditor),
//! and it takes the real, dirty meshes as they are: non-manifold edges, duplicated faces, degenerate
//! faces and inconsistent orientation.
//!
//! Representation:
//! - `half_edges`: three per face, each with `origin`, `next`, `twin` and `face` (all `u32`, 16 bytes).
//!   Two half-edges are twins exactly when they run in opposite directions along an edge that carries
//!   exactly those two live half-edges and no other (one a->b and one b->a). Every other half-edge
//!   (boundary, non-manifold edge, inconsistently oriented pair, degenerate a->a) has no twin.
//! - `face_edge`: one half-edge per face (its first corner), and a live flag per face.
//! - per vertex, the live outgoing half-edges fall into *fans* (maximal runs linked by twins, rotating
//!   h -> twin(prev(h))). `vertex_out` holds one outgoing half-edge of the vertex's only fan, or, for a
//!   vertex with several fans (non-manifold, or a fan split by a deleted face), an index into the
//!   fallback lists `fans` with one half-edge per fan. Every live corner lies in exactly one fan.
//! - positions as `f32`, as an editor of this kind stores them (the move bounds are checked in `f64`
//!   first, exactly as the generic editor does).
//!
//! A delete unlinks its faces (twins are recomputed on the edges they touch, the fans of their corners
//! are rebuilt locally); undo links them again. Nothing is rebuilt globally after construction.

use super::{same_oriented, EditError, EditOp};
use crate::mesh::Mesh;

/// "No half-edge" (no twin, or a vertex with no live face).
pub const NONE: u32 = u32::MAX;
/// Tag on `vertex_out` entries that index the fallback fan lists.
const LIST: u32 = 1 << 31;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// One directed half-edge.
pub struct HalfEdge {
    /// The vertex it leaves.
    pub origin: u32,
    /// The next half-edge of its face.
    pub next: u32,
    /// The opposite half-edge on the same edge, or [`NONE`].
    pub twin: u32,
    /// The face it belongs to.
    pub face: u32,
}

impl HalfEdge {
    /// The opposite half-edge, if any.
    pub fn twin(&self) -> Option<u32> {
        (self.twin != NONE).then_some(self.twin)
    }
}

#[derive(Clone, Debug)]
/// A half-edge editor with the same primitives and errors as [`crate::edit::Session`] (a baseline).
pub struct HalfEdgeEditor {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Three half-edges per face, deleted faces included.
    pub half_edges: Vec<HalfEdge>,
    /// One half-edge per face: the one leaving the face's first vertex.
    pub face_edge: Vec<u32>,
    /// Whether each face is live.
    pub alive: Vec<bool>,
    /// Per vertex: [`NONE`], an outgoing half-edge of its only fan, or `LIST | i` for `fans[i]`.
    vertex_out: Vec<u32>,
    /// Fallback lists: one outgoing half-edge per fan, for vertices with two or more fans.
    fans: Vec<Vec<u32>>,
    /// Free slots of `fans`.
    free_fans: Vec<u32>,
    /// Moves must land inside this box.
    pub bounds: ([f64; 3], [f64; 3]),
    undo: Vec<HeUndo>,
}

#[derive(Clone, Debug)]
enum HeUndo {
    Deleted(Vec<u32>),
    Added(u32),
    Moved(u32, [f32; 3]),
}

impl HalfEdgeEditor {
    /// An editor over `mesh`, with the quantization box `bounds` (min, max) for moves.
    pub fn new(mesh: &Mesh, bounds: ([f64; 3], [f64; 3])) -> Self {
        let nf = mesh.triangles.len();
        assert!(3 * nf < LIST as usize, "too many faces for 31-bit half-edge ids");
        let mut half_edges = Vec::with_capacity(3 * nf);
        for (f, t) in mesh.triangles.iter().enumerate() {
            let base = 3 * f as u32;
            for (i, &v) in t.iter().enumerate() {
                half_edges.push(HalfEdge { origin: v, next: base + (i as u32 + 1) % 3, twin: NONE, face: f as u32 });
            }
        }
        let mut e = HalfEdgeEditor {
            positions: mesh.positions.iter().map(|p| p.map(|x| x as f32)).collect(),
            half_edges,
            face_edge: (0..nf as u32).map(|f| 3 * f).collect(),
            alive: vec![true; nf],
            vertex_out: vec![NONE; mesh.positions.len()],
            fans: Vec::new(),
            free_fans: Vec::new(),
            bounds,
            undo: Vec::new(),
        };
        e.pair_all();
        e.build_fans();
        e
    }

    /// Pairs twins over the whole mesh: edges sorted by their vertex pair.
    fn pair_all(&mut self) {
        let mut keys: Vec<(u64, u32)> = Vec::with_capacity(self.half_edges.len());
        for h in 0..self.half_edges.len() as u32 {
            if !self.alive[self.half_edges[h as usize].face as usize] {
                continue;
            }
            let (a, b) = (self.origin(h), self.dest(h));
            if a != b {
                keys.push(((a.min(b) as u64) << 32 | a.max(b) as u64, h));
            }
        }
        keys.sort_unstable();
        let mut i = 0;
        while i < keys.len() {
            let mut j = i + 1;
            while j < keys.len() && keys[j].0 == keys[i].0 {
                j += 1;
            }
            if j - i == 2 {
                let (h, g) = (keys[i].1, keys[i + 1].1);
                if self.origin(h) != self.origin(g) {
                    self.half_edges[h as usize].twin = g;
                    self.half_edges[g as usize].twin = h;
                }
            }
            i = j;
        }
    }

    /// Finds every vertex's fans from scratch.
    fn build_fans(&mut self) {
        let nv = self.vertex_out.len();
        let mut start = vec![0u32; nv + 1];
        for he in &self.half_edges {
            if self.alive[he.face as usize] {
                start[he.origin as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut corners = vec![0u32; start[nv] as usize];
        for (h, he) in self.half_edges.iter().enumerate() {
            if self.alive[he.face as usize] {
                corners[fill[he.origin as usize] as usize] = h as u32;
                fill[he.origin as usize] += 1;
            }
        }
        let mut seen = vec![false; self.half_edges.len()];
        let mut reps = Vec::new();
        for v in 0..nv {
            reps.clear();
            for &c in &corners[start[v] as usize..start[v + 1] as usize] {
                if !seen[c as usize] {
                    reps.push(c);
                    self.walk_fan(c, |h| seen[h as usize] = true);
                }
            }
            self.set_reps(v as u32, &reps);
        }
    }

    // ---- navigation ------------------------------------------------------------------------------

    fn origin(&self, h: u32) -> u32 {
        self.half_edges[h as usize].origin
    }
    fn next(&self, h: u32) -> u32 {
        self.half_edges[h as usize].next
    }
    fn prev(&self, h: u32) -> u32 {
        self.next(self.next(h))
    }
    fn dest(&self, h: u32) -> u32 {
        self.origin(self.next(h))
    }
    fn face(&self, h: u32) -> u32 {
        self.half_edges[h as usize].face
    }
    fn twin(&self, h: u32) -> u32 {
        self.half_edges[h as usize].twin
    }

    /// The face's vertices in its stored order.
    pub fn triangle(&self, f: u32) -> [u32; 3] {
        let h = self.face_edge[f as usize];
        [self.origin(h), self.origin(self.next(h)), self.origin(self.prev(h))]
    }

    /// One outgoing half-edge per fan of `v`.
    fn reps(&self, v: u32) -> &[u32] {
        let x = &self.vertex_out[v as usize];
        if *x == NONE {
            &[]
        } else if *x & LIST != 0 {
            &self.fans[(*x & !LIST) as usize]
        } else {
            std::slice::from_ref(x)
        }
    }

    fn set_reps(&mut self, v: u32, reps: &[u32]) {
        let old = self.vertex_out[v as usize];
        if old != NONE && old & LIST != 0 {
            let slot = old & !LIST;
            if reps.len() >= 2 {
                let l = &mut self.fans[slot as usize];
                l.clear();
                l.extend_from_slice(reps);
                return;
            }
            self.fans[slot as usize] = Vec::new();
            self.free_fans.push(slot);
        }
        self.vertex_out[v as usize] = match reps.len() {
            0 => NONE,
            1 => reps[0],
            _ => {
                let slot = match self.free_fans.pop() {
                    Some(s) => {
                        self.fans[s as usize] = reps.to_vec();
                        s
                    }
                    None => {
                        self.fans.push(reps.to_vec());
                        (self.fans.len() - 1) as u32
                    }
                };
                LIST | slot
            }
        };
    }

    /// Calls `f` once on every outgoing half-edge of the fan of corner `start`: rotating
    /// h -> twin(prev(h)) until the fan closes or ends, then the other way from `start`.
    fn walk_fan(&self, start: u32, mut f: impl FnMut(u32)) {
        let mut h = start;
        loop {
            f(h);
            let t = self.twin(self.prev(h));
            if t == start {
                return;
            }
            if t == NONE {
                break;
            }
            h = t;
        }
        let mut h = start;
        loop {
            let t = self.twin(h);
            if t == NONE {
                return;
            }
            h = self.next(t);
            f(h);
        }
    }

    /// Every live outgoing half-edge of `v` (one per corner of `v` in a live face).
    fn corners(&self, v: u32) -> Vec<u32> {
        let mut out = Vec::new();
        for &r in self.reps(v) {
            self.walk_fan(r, |h| out.push(h));
        }
        out
    }

    /// One outgoing half-edge per fan, for a vertex whose live corners are `corners`.
    fn fans_of(&self, corners: &mut [u32]) -> Vec<u32> {
        corners.sort_unstable();
        let mut seen = vec![false; corners.len()];
        let mut reps = Vec::new();
        for i in 0..corners.len() {
            if !seen[i] {
                reps.push(corners[i]);
                self.walk_fan(corners[i], |h| {
                    let j = corners.binary_search(&h).expect("a fan stays among the vertex's live corners");
                    seen[j] = true;
                });
            }
        }
        reps
    }

    /// Removes the faces `removed` (live) and links the faces `added` (dead, with records in place):
    /// re-pairs the twins of every edge they touch and rebuilds the fans of their corners.
    fn relink(&mut self, removed: &[u32], added: &[u32]) {
        let mut verts: Vec<u32> = Vec::new();
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for &f in removed.iter().chain(added) {
            let t = self.triangle(f);
            verts.extend_from_slice(&t);
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                if a != b {
                    edges.push((a.min(b), a.max(b)));
                }
            }
        }
        verts.sort_unstable();
        verts.dedup();
        edges.sort_unstable();
        edges.dedup();
        let mut sets: Vec<Vec<u32>> = verts.iter().map(|&u| self.corners(u)).collect();
        for &f in removed {
            debug_assert!(self.alive[f as usize]);
            self.alive[f as usize] = false;
            let h0 = self.face_edge[f as usize];
            for h in [h0, self.next(h0), self.prev(h0)] {
                self.half_edges[h as usize].twin = NONE;
            }
        }
        for &f in added {
            debug_assert!(!self.alive[f as usize]);
            self.alive[f as usize] = true;
        }
        for s in &mut sets {
            s.retain(|&h| self.alive[self.half_edges[h as usize].face as usize]);
        }
        for &f in added {
            let h0 = self.face_edge[f as usize];
            for h in [h0, self.next(h0), self.prev(h0)] {
                let i = verts.binary_search(&self.origin(h)).expect("corner vertex listed");
                sets[i].push(h);
            }
        }
        // Twins: on each touched edge, exactly one live a->b and one live b->a pair up.
        let (mut ab, mut ba) = (Vec::new(), Vec::new());
        for &(a, b) in &edges {
            ab.clear();
            ba.clear();
            let i = verts.binary_search(&a).expect("edge vertex listed");
            for &h in &sets[i] {
                if self.dest(h) == b {
                    ab.push(h);
                }
                let p = self.prev(h);
                if self.origin(p) == b {
                    ba.push(p);
                }
            }
            for &h in ab.iter().chain(&ba) {
                self.half_edges[h as usize].twin = NONE;
            }
            if ab.len() == 1 && ba.len() == 1 {
                self.half_edges[ab[0] as usize].twin = ba[0];
                self.half_edges[ba[0] as usize].twin = ab[0];
            }
        }
        for (i, &u) in verts.iter().enumerate() {
            let reps = self.fans_of(&mut sets[i]);
            self.set_reps(u, &reps);
        }
    }

    // ---- the primitives --------------------------------------------------------------------------

    fn check(&self, v: u32) -> Result<(), EditError> {
        if v as usize >= self.positions.len() {
            return Err(EditError::VertexOutOfRange { v, count: self.positions.len() as u32 });
        }
        Ok(())
    }

    /// Live faces using `v` (each once).
    fn live_faces_of(&self, v: u32) -> Vec<u32> {
        let mut fs: Vec<u32> = self.corners(v).into_iter().map(|h| self.face(h)).collect();
        fs.sort_unstable();
        fs.dedup();
        fs
    }

    fn delete(&mut self, fs: Vec<u32>) {
        self.relink(&fs, &[]);
        self.undo.push(HeUndo::Deleted(fs));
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
                self.undo.push(HeUndo::Moved(v, self.positions[v as usize]));
                self.positions[v as usize] = to.map(|x| x as f32);
            }
            EditOp::DeleteVertex { v } => {
                self.check(v)?;
                let fs = self.live_faces_of(v);
                if fs.is_empty() {
                    return Err(EditError::NoLiveFace { v });
                }
                self.delete(fs);
            }
            EditOp::DeleteEdge { v0, v1 } => {
                self.check(v0)?;
                self.check(v1)?;
                let fs: Vec<u32> = if v0 == v1 {
                    Vec::new()
                } else {
                    self.live_faces_of(v0).into_iter().filter(|&f| self.triangle(f).contains(&v1)).collect()
                };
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
                let f =
                    self.corners(v0).into_iter().map(|h| self.face(h)).find(|&f| same_oriented(self.triangle(f), t));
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
                if self.corners(v0).into_iter().any(|h| same_oriented(self.triangle(self.face(h)), t)) {
                    return Err(EditError::DuplicateFace { v0, v1, v2 });
                }
                let f = self.face_edge.len() as u32;
                let base = self.half_edges.len() as u32;
                assert!(base + 3 < LIST, "too many half-edges for 31-bit ids");
                for (i, v) in t.into_iter().enumerate() {
                    self.half_edges.push(HalfEdge { origin: v, next: base + (i as u32 + 1) % 3, twin: NONE, face: f });
                }
                self.face_edge.push(base);
                self.alive.push(false);
                self.relink(&[], &[f]);
                self.undo.push(HeUndo::Added(f));
            }
        }
        Ok(())
    }

    /// Undoes the last primitive; false when there is nothing to undo.
    pub fn undo(&mut self) -> bool {
        match self.undo.pop() {
            None => false,
            Some(HeUndo::Deleted(fs)) => {
                self.relink(&[], &fs);
                true
            }
            Some(HeUndo::Added(f)) => {
                self.relink(&[f], &[]);
                // Undo is last-in first-out, so the face is the last record: drop it.
                debug_assert_eq!(f as usize + 1, self.face_edge.len());
                let base = self.face_edge[f as usize] as usize;
                self.face_edge.truncate(f as usize);
                self.alive.truncate(f as usize);
                self.half_edges.truncate(base);
                true
            }
            Some(HeUndo::Moved(v, p)) => {
                self.positions[v as usize] = p;
                true
            }
        }
    }

    /// Whether there is a primitive to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Live triangles, each in its stored vertex order.
    pub fn live_triangles(&self) -> Vec<[u32; 3]> {
        (0..self.face_edge.len() as u32).filter(|&f| self.alive[f as usize]).map(|f| self.triangle(f)).collect()
    }

    /// Vertices with two or more fans at present (the ones that use the fallback lists).
    pub fn multi_fan_vertices(&self) -> usize {
        self.vertex_out.iter().filter(|&&x| x != NONE && x & LIST != 0).count()
    }

    /// Data bytes held, counted from the structures' lengths: positions (3 x f32), half-edges (origin,
    /// next, twin, face: 16 bytes each), one half-edge id and one live flag per face, one `vertex_out`
    /// per vertex, and the fallback fan lists (a `Vec` header per slot, 4 bytes per entry, 4 per free
    /// slot). The undo log is not counted (nor is the generic editor's).
    pub fn data_bytes(&self) -> usize {
        self.positions.len() * 12
            + self.half_edges.len() * std::mem::size_of::<HalfEdge>()
            + self.face_edge.len() * 4
            + self.alive.len()
            + self.vertex_out.len() * 4
            + self.fan_list_bytes()
    }

    /// The part of [`data_bytes`](Self::data_bytes) beyond an indexed triangle list (the `origin`
    /// fields, 12 bytes per face), the positions and the live flags: the `next`, `twin` and `face`
    /// fields, `face_edge`, `vertex_out` and the fallback fan lists.
    pub fn auxiliary_bytes(&self) -> usize {
        self.half_edges.len() * 12 + self.face_edge.len() * 4 + self.vertex_out.len() * 4 + self.fan_list_bytes()
    }

    fn fan_list_bytes(&self) -> usize {
        self.fans.len() * std::mem::size_of::<Vec<u32>>()
            + self.fans.iter().map(|l| l.len() * 4).sum::<usize>()
            + self.free_fans.len() * 4
    }

    /// Checks the structure against its definition: face cycles, twins exactly as the pairing rule
    /// gives them, and fans covering every live corner exactly once. O(faces log faces); for tests.
    pub fn validate(&self) -> Result<(), String> {
        let nh = self.half_edges.len();
        if nh != 3 * self.face_edge.len() || self.alive.len() != self.face_edge.len() {
            return Err(format!("{nh} half-edges for {} faces", self.face_edge.len()));
        }
        for f in 0..self.face_edge.len() as u32 {
            let h0 = self.face_edge[f as usize];
            let hs = [h0, self.next(h0), self.prev(h0)];
            if self.next(hs[2]) != h0 || hs.iter().any(|&h| self.face(h) != f) {
                return Err(format!("face {f}: its half-edges are not a 3-cycle of that face"));
            }
            if !self.alive[f as usize] && hs.iter().any(|&h| self.twin(h) != NONE) {
                return Err(format!("dead face {f} keeps a twin"));
            }
        }
        // Twins as the rule gives them.
        let mut want = vec![NONE; nh];
        let mut keys: Vec<(u64, u32)> = Vec::new();
        for h in 0..nh as u32 {
            let (a, b) = (self.origin(h), self.dest(h));
            if self.alive[self.face(h) as usize] && a != b {
                keys.push(((a.min(b) as u64) << 32 | a.max(b) as u64, h));
            }
        }
        keys.sort_unstable();
        for g in keys.chunk_by(|x, y| x.0 == y.0) {
            if g.len() == 2 && self.origin(g[0].1) != self.origin(g[1].1) {
                want[g[0].1 as usize] = g[1].1;
                want[g[1].1 as usize] = g[0].1;
            }
        }
        for (h, (he, &w)) in self.half_edges.iter().zip(&want).enumerate() {
            if he.twin != w {
                return Err(format!("half-edge {h}: twin {} but the rule gives {w}", he.twin));
            }
        }
        // Fans cover every live corner exactly once, from the right vertex.
        let mut count = vec![0u32; nh];
        for v in 0..self.vertex_out.len() as u32 {
            for &r in self.reps(v) {
                if !self.alive[self.face(r) as usize] || self.origin(r) != v {
                    return Err(format!("vertex {v}: fan half-edge {r} is dead or leaves another vertex"));
                }
                self.walk_fan(r, |h| count[h as usize] += 1);
            }
        }
        for h in 0..nh as u32 {
            let live = self.alive[self.face(h) as usize] as u32;
            if count[h as usize] != live {
                return Err(format!("half-edge {h} (live {live}) lies in {} fans", count[h as usize]));
            }
        }
        let mut used = vec![0u8; self.fans.len()];
        for &x in &self.vertex_out {
            if x != NONE && x & LIST != 0 {
                used[(x & !LIST) as usize] += 1;
            }
        }
        for &s in &self.free_fans {
            used[s as usize] += 2;
        }
        for (i, l) in self.fans.iter().enumerate() {
            let ok = (used[i] == 1 && l.len() >= 2) || (used[i] == 2 && l.is_empty());
            if !ok {
                return Err(format!("fan list slot {i}: inconsistent ({} entries, use code {})", l.len(), used[i]));
            }
        }
        Ok(())
    }
}
