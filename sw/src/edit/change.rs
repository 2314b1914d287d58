//! Applying and undoing changes in place: status bits flipped for deletes, one-face components appended
//! for add-face, vertex records rewritten for moves, the CRC-32 updated from the changed bytes only.

use super::locate::Met;
use super::{corrupt, same_oriented, EditError, EditOp, Session};
use crate::bits::BitWriter;
use crate::command::{write_command, CodeContext, Command, Corner, Opcode};
use crate::format::{self, Header, CRC_LEN};

/// What the undo of one primitive needs.
#[derive(Clone, Debug)]
pub(super) enum Undo {
    /// Status bits set by a delete (absolute bit positions in the command stream), valid in `epoch`.
    Deleted { bits: Vec<u64>, faces: Vec<[u32; 3]>, epoch: u32 },
    /// A face appended by add-face: its status bit, valid in `epoch`.
    Added { bit: u64, face: [u32; 3], epoch: u32 },
    /// A vertex record before a move (version 1).
    Moved { v: u32, record: ([u32; 3], u16) },
    /// A version 2 move: the vertex's override before it (`prev`, None when it had none), valid in
    /// `epoch`, and its position before the move (`before`; filled in by a recompression, which folds
    /// the override into the vertex section).
    Overridden { v: u32, prev: Option<[u32; 3]>, before: Option<[u32; 3]>, epoch: u32 },
}

pub(super) fn is_degenerate(t: [u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

impl Session {
    // ---- in-place changes --------------------------------------------------------------------------

    /// Flips the status bit at absolute command-stream bit `bit`, updating the CRC.
    /// Flips several status bits with one CRC update.
    pub(super) fn flip_status_many(&mut self, bits: &[u64]) {
        let coff = self.header.command_offset();
        let mut changes = std::mem::take(&mut self.crc_changes);
        changes.clear();
        let mut tail_touched = false;
        for &bit in bits {
            let at = coff + (bit / 8) as usize;
            let mask = 0x80u8 >> (bit % 8);
            if self.bytes[at] & mask != 0 {
                self.deleted_faces -= 1;
            } else {
                self.deleted_faces += 1;
            }
            self.bytes[at] ^= mask;
            if at < self.prefix_len {
                changes.push((at as u64, mask));
            } else {
                tail_touched = true;
            }
        }
        changes.sort_unstable_by_key(|c| c.0);
        self.prefix_crc ^= crate::crc::carry::delta_many(self.prefix_len as u64, &changes);
        self.crc_changes = changes;
        if tail_touched {
            self.retail();
        }
        self.write_crc();
    }

    pub(super) fn flip_status(&mut self, bit: u64) {
        let at = self.header.command_offset() + (bit / 8) as usize;
        let mask = 0x80u8 >> (bit % 8);
        let was = self.bytes[at] & mask != 0;
        self.bytes[at] ^= mask;
        if was {
            self.deleted_faces -= 1;
        } else {
            self.deleted_faces += 1;
        }
        self.patched(at, mask);
    }

    /// Bookkeeping after byte `at` was XORed with `x`.
    pub(super) fn patched(&mut self, at: usize, x: u8) {
        if at < self.prefix_len {
            self.prefix_crc ^= crate::crc::delta(self.prefix_len as u64, at as u64, x);
        } else {
            self.retail();
        }
        self.write_crc();
    }

    /// Recomputes the tail's CRC after the bytes past the prefix changed.
    pub(super) fn retail(&mut self) {
        let end = self.bytes.len() - CRC_LEN;
        self.tail_crc = crc32fast::hash(&self.bytes[self.prefix_len..end]);
    }

    pub(super) fn write_crc(&mut self) {
        let end = self.bytes.len() - CRC_LEN;
        let crc = crate::crc::carry::shift(self.prefix_crc, (end - self.prefix_len) as u64) ^ self.tail_crc;
        self.bytes[end..].copy_from_slice(&crc.to_le_bytes());
    }

    /// Writes a header field range and updates the CRC.
    pub(super) fn set_header(&mut self, h: Header) {
        let nb = h.to_vec();
        for (i, &b) in nb.iter().enumerate() {
            let x = self.bytes[i] ^ b;
            if x != 0 {
                self.bytes[i] = b;
                self.prefix_crc ^= crate::crc::delta(self.prefix_len as u64, i as u64, x);
            }
        }
        self.header = h;
    }

    // ---- the primitives ----------------------------------------------------------------------------

    /// Applies one primitive; on error nothing has changed.
    pub fn apply(&mut self, op: &EditOp) -> Result<(), EditError> {
        self.apply_in_place(op)?;
        self.maybe_recompress()
    }

    /// [`Self::apply`] without the automatic recompression.
    pub(crate) fn apply_in_place(&mut self, op: &EditOp) -> Result<(), EditError> {
        match *op {
            EditOp::MoveVertex { v, to } => self.move_vertex(v, [to.0, to.1, to.2]),
            EditOp::DeleteVertex { v } => self.delete_vertex(v),
            EditOp::DeleteEdge { v0, v1 } => self.delete_edge(v0, v1),
            EditOp::DeleteFace { v0, v1, v2 } => self.delete_face(v0, v1, v2),
            EditOp::AddFace { v0, v1, v2 } => self.add_face(v0, v1, v2),
        }
    }

    /// Undo steps recorded so far.
    pub(crate) fn undo_depth(&self) -> usize {
        self.undo.len()
    }

    /// Recompresses if the overhead passed the threshold.
    pub(crate) fn recompress_if_due(&mut self) -> Result<(), EditError> {
        self.maybe_recompress()
    }

    pub(super) fn delete_met(&mut self, met: &[Met]) {
        let bits: Vec<u64> = met.iter().map(|m| m.status_bit).collect();
        let faces = met.iter().map(|m| m.v.map(|x| self.session_id(x))).collect();
        self.flip_status_many(&bits);
        self.undo.push(Undo::Deleted { bits, faces, epoch: self.epoch });
    }

    /// Deletes every live face of vertex `v`.
    pub fn delete_vertex(&mut self, v: u32) -> Result<(), EditError> {
        let s = self.stream_id(v)?;
        // The faces go to a buffer the session keeps, so a delete allocates only its undo record.
        let mut met = std::mem::take(&mut self.met);
        let found = self.faces_of_into(&[s], &mut met);
        met.retain(|m| !m.deleted && m.v.contains(&s));
        let r = match found {
            Ok(()) if met.is_empty() => Err(EditError::NoLiveFace { v }),
            Ok(()) => {
                self.delete_met(&met);
                Ok(())
            }
            Err(e) => Err(e),
        };
        self.met = met;
        r
    }

    /// Deletes vertices one after another (each an undo step) after locating all of them in one shared
    /// window, without the automatic recompression. On error returns the index of the failing vertex;
    /// earlier ones stay applied (the batch layer undoes them).
    pub fn delete_vertices(&mut self, vs: &[u32]) -> Result<(), (usize, EditError)> {
        // Ids are checked in order, as a script would meet them: an out-of-range id fails at its own op.
        let ss: Vec<Result<u32, EditError>> = vs.iter().map(|&v| self.stream_id(v)).collect();
        let mut targets: Vec<u32> = ss.iter().filter_map(|r| r.as_ref().ok().copied()).collect();
        targets.sort_unstable();
        targets.dedup();
        let met = if targets.is_empty() { Vec::new() } else { self.faces_of_paper(&targets).map_err(|e| (0, e))? };
        let mut taken = vec![false; met.len()];
        for (k, r) in ss.into_iter().enumerate() {
            let s = r.map_err(|e| (k, e))?;
            let mine: Vec<usize> =
                (0..met.len()).filter(|&i| !taken[i] && !met[i].deleted && met[i].v.contains(&s)).collect();
            if mine.is_empty() {
                return Err((k, EditError::NoLiveFace { v: vs[k] }));
            }
            for &i in &mine {
                taken[i] = true;
            }
            self.delete_met(&mine.into_iter().map(|i| met[i]).collect::<Vec<Met>>());
        }
        Ok(())
    }

    /// Deletes every live face with the edge `v0`-`v1` (either direction).
    pub fn delete_edge(&mut self, v0: u32, v1: u32) -> Result<(), EditError> {
        let (s0, s1) = (self.stream_id(v0)?, self.stream_id(v1)?);
        let met: Vec<Met> =
            self.live_faces_with(&[s0, s1])?.into_iter().filter(|m| m.v.contains(&s0) && m.v.contains(&s1)).collect();
        if met.is_empty() || s0 == s1 {
            return Err(EditError::NoSuchEdge { v0, v1 });
        }
        self.delete_met(&met);
        Ok(())
    }

    /// The live faces equal to (s0, s1, s2) with that orientation.
    pub(super) fn find_face(&mut self, t: [u32; 3]) -> Result<Vec<Met>, EditError> {
        Ok(self.live_faces_with(&t)?.into_iter().filter(|m| same_oriented(m.v, t)).collect())
    }

    /// Deletes one live face (`v0`, `v1`, `v2`) with that orientation.
    pub fn delete_face(&mut self, v0: u32, v1: u32, v2: u32) -> Result<(), EditError> {
        let t = [self.stream_id(v0)?, self.stream_id(v1)?, self.stream_id(v2)?];
        let mut met = self.find_face(t)?;
        if met.is_empty() {
            return Err(EditError::NoSuchFace { v0, v1, v2 });
        }
        met.truncate(1);
        self.delete_met(&met);
        Ok(())
    }

    /// Adds the face (`v0`, `v1`, `v2`) as an appended one-face component.
    pub fn add_face(&mut self, v0: u32, v1: u32, v2: u32) -> Result<(), EditError> {
        let t = [self.stream_id(v0)?, self.stream_id(v1)?, self.stream_id(v2)?];
        if is_degenerate(t) {
            return Err(EditError::RepeatedVertex { v0, v1, v2 });
        }
        if !self.find_face(t)?.is_empty() {
            return Err(EditError::DuplicateFace { v0, v1, v2 });
        }
        let bit = self.append_face(t)?;
        self.undo.push(Undo::Added { bit, face: [v0, v1, v2], epoch: self.epoch });
        Ok(())
    }

    /// Appends START(OLD t0, OLD t1, OLD t2) and three NULLs before END; returns the status bit's position.
    pub(super) fn append_face(&mut self, t: [u32; 3]) -> Result<u64, EditError> {
        let h = self.header;
        let ctx = CodeContext { status_bits: true, vertex_id_bits: h.vertex_id_bits() };
        let start = Command::Start { status: false, corners: t.map(Corner::Old) };
        let mut w = BitWriter::new();
        // Re-write the partial byte where END starts, then START and END.
        let e = self.end_bit;
        let coff = h.command_offset();
        let first = coff + (e / 8) as usize;
        let keep = (e % 8) as u32;
        if keep > 0 {
            w.write((self.bytes[first] >> (8 - keep)) as u64, keep);
        }
        // A one-face component: its seed, then a NULL for each of the three frontier edges.
        write_command(&mut w, &ctx, &start);
        for _ in 0..3 {
            write_command(&mut w, &ctx, &Command::Null);
        }
        let new_end = e + w.bit_len() - keep as u64;
        let width = new_end - e;
        if !self.tail.fits(width) {
            return Err(corrupt("appended components differ in length"));
        }
        write_command(&mut w, &ctx, &Command::End);
        let (tail, _) = w.finish();
        let status_bit = e + Opcode::Start.code_len() as u64;
        let nh = Header {
            triangle_count: h.triangle_count + 1,
            command_count: h.command_count + 4,
            component_count: h.component_count + 1,
            command_bits: new_end + Opcode::End.code_len() as u64,
            max_frontier: h.max_frontier.max(3),
            ..h
        };
        if nh.triangle_count == u32::MAX || nh.stream_len().is_none() {
            return Err(corrupt("stream too large to append to"));
        }
        // Version 2's override section follows the command stream: it moves along.
        let overrides = self.bytes[h.override_offset()..self.bytes.len() - CRC_LEN].to_vec();
        self.set_header(nh);
        self.bytes.truncate(first);
        self.bytes.extend_from_slice(&tail);
        debug_assert_eq!(self.bytes.len(), nh.override_offset());
        self.bytes.extend_from_slice(&overrides);
        self.bytes.extend_from_slice(&[0; CRC_LEN]);
        // The prefix CRC now extends over the bytes before the new END.
        let new_prefix = coff + (new_end / 8) as usize;
        let add = crc32fast::hash(&self.bytes[self.prefix_len..new_prefix]);
        self.prefix_crc = crate::crc::combine(self.prefix_crc, add, (new_prefix - self.prefix_len) as u64);
        self.prefix_len = new_prefix;
        self.end_bit = new_end;
        self.retail();
        self.write_crc();
        // The appended START is a new instance of each corner, and a new location entry.
        let c = (h.command_count - 1) as u64; // the START took END's index
        debug_assert_eq!(self.tail.entry(self.tail.count()).point.command, c);
        debug_assert_eq!(self.tail.entry(self.tail.count()).point.bit, e);
        for v in t {
            self.instances.insert_appended(v, c);
        }
        // Exit flags of its six entries (the seed's three leave live under the NULLs, which push them
        // back dead), so that a dummy frontier at a later START reads them.
        debug_assert_eq!(self.exit_dead.len() as u64, self.tail.pushes_at_end());
        self.exit_dead.extend([false, false, false, true, true, true]);
        self.tail.push(width);
        Ok(status_bit)
    }

    /// Moves vertex `v` to `to` (inside the stream's quantization box).
    pub fn move_vertex(&mut self, v: u32, to: [f64; 3]) -> Result<(), EditError> {
        let s = self.stream_id(v)?;
        let h = self.header;
        let step = h.step();
        let span = step * ((1u64 << h.quant_bits) - 1) as f64;
        // The quantization box: every axis spans min .. min + (2^bits - 1) * step.
        let inside = |i: usize| to[i].is_finite() && to[i] >= h.bbox_min[i] && to[i] <= h.bbox_min[i] + span;
        if !(0..3).all(inside) {
            let max = [0, 1, 2].map(|i| h.bbox_min[i] + span);
            return Err(EditError::OutsideBox { x: to[0], y: to[1], z: to[2], min: h.bbox_min, max });
        }
        let q = [0, 1, 2].map(|i| format::quantize(to[i], h.bbox_min[i], step, h.quant_bits));
        if h.version >= 2 {
            // The coded position predicts other vertices: it stays, and an override record says where
            // the vertex is now.
            let prev = self.set_override(s, Some(q));
            self.undo.push(Undo::Overridden { v, prev, before: prev, epoch: self.epoch });
            return Ok(());
        }
        let old = self.record(s);
        self.write_record(s, (q, old.1));
        self.undo.push(Undo::Moved { v, record: old });
        Ok(())
    }

    /// Sets (or, with None, removes) the override of stream vertex `s` and rewrites the override section;
    /// returns the override it had.
    pub(super) fn set_override(&mut self, s: u32, q: Option<[u32; 3]>) -> Option<[u32; 3]> {
        use crate::positions::Override;
        let prev = match (self.overrides.binary_search_by_key(&s, |o| o.id), q) {
            (Ok(k), Some(q)) => Some(std::mem::replace(&mut self.overrides[k].q, q)),
            (Ok(k), None) => Some(self.overrides.remove(k).q),
            (Err(k), Some(q)) => {
                self.overrides.insert(k, Override { id: s, q });
                None
            }
            (Err(_), None) => None,
        };
        let nh = Header { override_count: self.overrides.len() as u32, ..self.header };
        self.set_header(nh);
        self.bytes.truncate(nh.override_offset());
        self.bytes.extend_from_slice(&crate::positions::encode_overrides(&nh, &self.overrides));
        self.bytes.extend_from_slice(&[0; CRC_LEN]);
        self.retail();
        self.write_crc();
        prev
    }

    /// Reads a version 2 stream's override section into the session.
    pub(super) fn load_overrides(&mut self) -> Result<(), crate::format::StreamError> {
        let h = self.header;
        self.overrides = if h.version >= 2 {
            crate::positions::decode_overrides(&h, crate::positions::override_section(&h, &self.bytes))?
        } else {
            Vec::new()
        };
        Ok(())
    }

    pub(super) fn record(&self, s: u32) -> ([u32; 3], u16) {
        let h = &self.header;
        crate::decode::read_vertex_record(h, &self.bytes[h.vertex_array_offset()..h.command_offset()], s)
            .expect("vertex id checked")
    }

    pub(super) fn write_record(&mut self, s: u32, rec: ([u32; 3], u16)) {
        let h = self.header;
        let qb = h.quant_bits as u32;
        let base = (h.vertex_array_offset() as u64) * 8 + s as u64 * h.vertex_record_bits();
        let mut w = BitWriter::new();
        for q in rec.0 {
            w.write(q as u64, qb);
        }
        if h.colours() {
            w.write(rec.1 as u64, 16);
        }
        let (bits, n) = w.finish();
        let (first, last) = ((base / 8) as usize, ((base + n - 1) / 8) as usize);
        let old: Vec<u8> = self.bytes[first..=last].to_vec();
        for i in 0..n {
            let b = (bits[(i / 8) as usize] >> (7 - i % 8)) & 1;
            let p = base + i;
            let mask = 0x80u8 >> (p % 8);
            let at = (p / 8) as usize;
            self.bytes[at] = if b != 0 { self.bytes[at] | mask } else { self.bytes[at] & !mask };
        }
        for (i, o) in old.iter().enumerate() {
            let x = o ^ self.bytes[first + i];
            if x != 0 {
                self.prefix_crc ^= crate::crc::delta(self.prefix_len as u64, (first + i) as u64, x);
            }
        }
        self.write_crc();
    }

    // ---- undo ------------------------------------------------------------------------------------

    /// Undoes the last primitive; false when there is nothing to undo.
    pub fn undo(&mut self) -> Result<bool, EditError> {
        let Some(u) = self.undo.pop() else { return Ok(false) };
        match u {
            Undo::Deleted { bits, faces, epoch } => {
                if epoch == self.epoch {
                    self.flip_status_many(&bits);
                } else {
                    // The stream was recompressed since: put the faces back as appended components.
                    for f in faces {
                        let t = [self.stream_id(f[0])?, self.stream_id(f[1])?, self.stream_id(f[2])?];
                        self.append_face(t)?;
                    }
                }
            }
            Undo::Added { bit, face, epoch } => {
                if epoch == self.epoch {
                    self.flip_status(bit);
                } else {
                    let t = [self.stream_id(face[0])?, self.stream_id(face[1])?, self.stream_id(face[2])?];
                    let met = self.find_face(t)?;
                    if let Some(m) = met.first() {
                        self.flip_status(m.status_bit);
                    }
                }
            }
            Undo::Moved { v, record } => {
                let s = self.stream_id(v)?;
                self.write_record(s, record);
            }
            Undo::Overridden { v, prev, before, epoch } => {
                let s = self.stream_id(v)?;
                if epoch == self.epoch {
                    self.set_override(s, prev);
                } else {
                    let q = before.ok_or_else(|| corrupt("a move's earlier position was not kept"))?;
                    self.set_override(s, Some(q));
                }
            }
        }
        Ok(true)
    }

    /// Whether there is a primitive to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }
}
