//! The location map (paper §4.1): one decoder state per K commands, taken in the one indexing pass that
//! also records every frontier entry's exit dead flag, the vertex instance table and the REF side
//! index; plus the jump method's finer resume points, and the lookups and resumes that use them.

use super::packed::{LocationMapBuilder, RefIndex};
use super::{AppendedRegion, EditError, InstanceTable, Session};
use crate::bits::BitWriter;
use crate::command::{parse_command, write_command, CodeContext, Command, Corner, Opcode};
use crate::decode::{Decoder, Event, ResumePoint};
use crate::format::{self, Header, StreamError, CRC_LEN, FLAG_STATUS_BITS};
use crate::frontier::{DummyBuffer, Frontier};

/// One location-map entry: the decoder's state before command `point.command`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapEntry {
    /// The decoder's state before the entry's command.
    pub point: ResumePoint,
    /// Command index of the START of the component the point lies in (resuming there gives a frontier
    /// with every vertex known).
    pub component_start: u64,
    /// The tail entry's dead flag at that point (the only flag of a dummy frontier that is not the
    /// entry's flag when it reaches the head).
    pub tail_dead: bool,
}

/// Where a window resumes: a location-map entry or a fine point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Checkpoint {
    pub(super) point: ResumePoint,
    pub(super) tail_dead: bool,
}

/// Re-serializes a stream's commands with a status bit per face command (all clear).
pub(super) fn with_status_bits(bytes: &[u8]) -> Result<Vec<u8>, StreamError> {
    let mut d = Decoder::new(bytes)?;
    let h = *d.header();
    if h.status_bits() {
        return Ok(bytes.to_vec());
    }
    let ctx = CodeContext { status_bits: false, vertex_id_bits: h.vertex_id_bits() };
    let out_ctx = CodeContext { status_bits: true, ..ctx };
    let cmds = &bytes[h.command_offset()..h.override_offset()];
    // Validate the whole stream with the golden decoder first, then re-serialize command by command.
    while d.step()? != Event::Finished {}
    let mut r = crate::bits::BitReader::new(cmds, h.command_bits);
    let mut w = BitWriter::new();
    loop {
        let cmd = parse_command(&mut r, &ctx)
            .map_err(|kind| StreamError::Command(format::CommandError { bit: r.pos(), command: 0, kind }))?;
        write_command(&mut w, &out_ctx, &cmd);
        if cmd == Command::End {
            break;
        }
    }
    let (cbytes, cbits) = w.finish();
    let nh = Header { flags: h.flags | FLAG_STATUS_BITS, command_bits: cbits, ..h };
    let overrides = &bytes[h.override_offset()..bytes.len() - CRC_LEN];
    Ok(assemble(&nh, &bytes[h.vertex_array_offset()..h.command_offset()], &cbytes, overrides))
}

/// A stream from its sections (the override section is empty in version 1).
pub(super) fn assemble(h: &Header, varray: &[u8], cmds: &[u8], overrides: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(h.header_len() + varray.len() + cmds.len() + overrides.len() + CRC_LEN);
    out.extend_from_slice(&h.to_vec());
    out.extend_from_slice(varray);
    out.extend_from_slice(cmds);
    out.extend_from_slice(overrides);
    let crc = format::stream_crc(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

impl Session {
    /// The one pass that builds the location map, exit flags and instance table.
    pub(super) fn index(&mut self) -> Result<(), StreamError> {
        let k = self.opts.map_interval.max(1) as u64;
        let jf = self.opts.jump_interval as u64;
        let fine_interval = if jf > 0 && jf < k && k.is_multiple_of(jf) { jf } else { k };
        let mut d = Decoder::new(&self.bytes)?;
        d.frontier_mut().log_pops();
        let mut map = LocationMapBuilder::new(k, fine_interval);
        let mut instances = Vec::new();
        let mut deleted = 0;
        let end_bit;
        let end_state;
        let mut refs = Vec::new();
        let ctx = CodeContext { status_bits: true, vertex_id_bits: self.header.vertex_id_bits() };
        loop {
            d.settle();
            let p = d.resume_point();
            if p.command % fine_interval == 0 {
                let f = d.frontier();
                let tail_dead = !f.is_empty() && f.tail_dead();
                map.push(&p, tail_dead);
            }
            let ev = d.step()?;
            match ev {
                Event::Triangle { deleted: del, op, bit, command, .. } => {
                    deleted += del as u64;
                    if op == Opcode::Start {
                        map.start(command);
                    }
                    if matches!(op, Opcode::Old | Opcode::Start | Opcode::Ref) {
                        let cmds = self.command_bytes();
                        let mut r = crate::bits::BitReader::at(cmds, self.header.command_bits, bit);
                        match parse_command(&mut r, &ctx) {
                            Ok(Command::Old { vertex, .. }) => instances.push((vertex, command)),
                            Ok(Command::Ref { offset, .. }) => {
                                let k = crate::frontier::offset_from_signed(offset, p.frontier_len as usize)
                                    .expect("the decoder accepted this REF");
                                refs.push((p.pops + k as u64, command));
                            }
                            Ok(Command::Start { corners, .. }) => {
                                for c in corners {
                                    if let Corner::Old(v) = c {
                                        instances.push((v, command));
                                    }
                                }
                            }
                            _ => {}
                        }
                    }
                }
                Event::Finished => {
                    end_bit = p.bit;
                    let f = d.frontier();
                    end_state = (p, !f.is_empty() && f.tail_dead());
                    break;
                }
                Event::NullEdge { .. } => {}
            }
        }
        // Entries still on the frontier at END never reach the head again; log them as they are.
        let f = d.frontier_mut();
        while !f.is_empty() {
            f.pop();
        }
        let (base, log) = f.take_pop_log().expect("pop log enabled above");
        debug_assert_eq!(base, 0);
        self.map = map.finish();
        self.exit_dead = log;
        self.instances = InstanceTable::indexed(instances);
        self.tail = AppendedRegion::new(end_state.0, end_state.1);
        // The jump method decodes every entry's turn at the head from `checkpoint_before_head(e)` on,
        // knowing e all the way to its pop, so a REF at or after that checkpoint is always decoded
        // anyway: only the REFs before it need the side index (on the paper meshes, about half).
        // An entry still on the frontier at END reaches the head in the appended region, whose
        // checkpoints add-face moves: its REFs are kept as they are.
        // (In place: on a 56-M-triangle mesh the REFs alone are about 100 MB while the index is built.)
        let end_pops = end_state.0.pops;
        let mut late = Vec::new();
        let mut early = refs;
        early.retain_mut(|r| {
            let (e, c) = *r;
            if e >= end_pops {
                late.push(*r);
                return false;
            }
            let h = self.checkpoint_before_head(e).point.command;
            r.1 = h.saturating_sub(c);
            c < h
        });
        early.sort_unstable();
        self.refs = RefIndex::new(&early, late);
        self.deleted_faces = deleted;
        self.end_bit = end_bit;
        self.prefix_len = self.header.command_offset() + (end_bit / 8) as usize;
        self.prefix_crc = crc32fast::hash(&self.bytes[..self.prefix_len]);
        self.retail();
        Ok(())
    }

    pub(super) fn command_bytes(&self) -> &[u8] {
        &self.bytes[self.header.command_offset()..self.bytes.len() - CRC_LEN]
    }

    // ---- incremental decompression ---------------------------------------------------------------

    /// Location entries: the location map's (one per `map_interval` commands of the indexed stream),
    /// then one per appended component (computed, see [`AppendedRegion`]).
    pub(super) fn entries(&self) -> usize {
        self.map.len() + self.tail.count() as usize
    }

    /// Location entry `j` (see [`Self::entries`]).
    pub(super) fn entry(&self, j: usize) -> MapEntry {
        match j.checked_sub(self.map.len()) {
            None => self.map.get(j),
            Some(i) => self.tail.entry(i as u64),
        }
    }

    /// A decoder resumed at location entry `j` on a dummy frontier with the right dead flags.
    pub(super) fn resume_at(&self, j: usize, buf: DummyBuffer) -> Result<Decoder<'_>, EditError> {
        let e = self.entry(j);
        let p = e.point;
        let f = Frontier::dummy(p.pops, p.frontier_len as usize, self.exit_dead.as_raw_slice(), e.tail_dead, buf);
        Decoder::resume(&self.bytes, &p, f).map_err(|e| EditError::Stream(e.into()))
    }

    /// The latest checkpoint at or after location entry `j` (and before entry `j + 1`) that `ok`
    /// accepts, the entry itself when no fine point does.
    pub(super) fn latest_checkpoint(&self, j: usize, ok: impl Fn(&ResumePoint) -> bool) -> Checkpoint {
        if j < self.map.len() {
            let (point, tail_dead) = self.map.latest(j, ok);
            return Checkpoint { point, tail_dead };
        }
        let e = self.entry(j);
        Checkpoint { point: e.point, tail_dead: e.tail_dead }
    }

    /// The latest checkpoint before stream vertex `s` first appears.
    pub(super) fn checkpoint_of_vertex(&self, s: u32) -> Checkpoint {
        self.latest_checkpoint(self.entry_of_vertex(s), |p| p.next_vertex <= s)
    }

    /// The latest checkpoint at or before command `c`.
    pub(super) fn checkpoint_of_command(&self, c: u64) -> Checkpoint {
        self.latest_checkpoint(self.entry_of_command(c), |p| p.command <= c)
    }

    /// The latest checkpoint from which the entry with push number `e` and the two before it all reach
    /// the head (pops + 2 <= e).
    pub(super) fn checkpoint_before_head(&self, e: u64) -> Checkpoint {
        let j = match self.tail.last_where(|m| m.point.pops + 2 <= e) {
            Some(i) => self.map.len() + i as usize,
            None => match e.checked_sub(2) {
                Some(x) => self.map.count_pops_at_most(x).saturating_sub(1),
                None => 0,
            },
        };
        self.latest_checkpoint(j, |p| p.pops + 2 <= e)
    }

    /// Location-map entry of the substream holding stream vertex `s`'s first appearance (`s` below
    /// the traversed vertices, so never in the appended region, which introduces no vertex).
    pub(super) fn entry_of_vertex(&self, s: u32) -> usize {
        self.map.count_vertex_at_most(s).saturating_sub(1)
    }

    /// Location entry of the substream (or appended component) holding command `c`.
    pub(super) fn entry_of_command(&self, c: u64) -> usize {
        match self.tail.last_where(|e| e.point.command <= c) {
            Some(i) => self.map.len() + i as usize,
            None => self.map.partition_by_command(|x| x <= c).saturating_sub(1),
        }
    }
}
