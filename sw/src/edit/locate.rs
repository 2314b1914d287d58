//! Locating the faces of a vertex by incremental decompression: the dispatch between the paper's method
//! ([`super::paper`]) and the jump method ([`super::jump`]), faces of appended components, and resolving
//! corners a window met on the dummy frontier.

use super::{corrupt, EditError, Locate, Session};
use crate::command::{parse_command, CodeContext, Command, Corner, Opcode};
use crate::decode::Event;
use crate::frontier::{DummyBuffer, UNKNOWN};

/// A face met by incremental decompression.
#[derive(Clone, Copy, Debug)]
pub(super) struct Met {
    pub(super) v: [u32; 3],
    /// Index of the command that enumerated it.
    pub(super) command: u64,
    /// Met in a window opened at an explicit instance: its unknown corners may be any vertex. (In a
    /// first-appearance window of v, unknown corners predate v and so have smaller ids.)
    pub(super) from_instance: bool,
    pub(super) deleted: bool,
    /// Absolute position of the status bit in the command stream.
    pub(super) status_bit: u64,
    /// `next_vertex` where the window resumed: an unknown corner is a vertex of its dummy frontier,
    /// introduced before that point, so by NEW (an id below this) or by an explicit instance (which
    /// names an id below it too, or one of the faceless range at `traversed_vertices` and above).
    pub(super) unknown_below: u32,
}

impl Met {
    /// Whether stream vertex `o` may be one of the face's corners.
    pub(super) fn may_hold(&self, o: u32, traversed: u32) -> bool {
        self.v.contains(&o) || (self.v.contains(&UNKNOWN) && (o < self.unknown_below || o >= traversed))
    }
}

impl Session {
    /// Every face that uses stream vertex `s` (live and deleted), by incremental decompression: from
    /// its first appearance until it has left the frontier, and likewise from each explicit instance.
    pub(super) fn faces_of(&mut self, targets: &[u32]) -> Result<Vec<Met>, EditError> {
        let mut out = Vec::new();
        self.faces_of_into(targets, &mut out)?;
        Ok(out)
    }

    /// [`Self::faces_of`] into `out` (cleared first), so that a caller can reuse its allocation.
    pub(super) fn faces_of_into(&mut self, targets: &[u32], out: &mut Vec<Met>) -> Result<(), EditError> {
        out.clear();
        if self.opts.locate == Locate::Jump && targets.len() == 1 {
            self.faces_of_jump(targets[0], out)?;
            if self.opts.cross_check {
                let paper = self.faces_of_paper(targets)?;
                let mut a: Vec<u64> = out.iter().map(|m| m.command).collect();
                let mut b: Vec<u64> = paper.iter().map(|m| m.command).collect();
                a.sort_unstable();
                b.sort_unstable();
                if a != b {
                    return Err(corrupt(format!(
                        "locate methods disagree on vertex {}: jump {a:?}, paper {b:?}",
                        targets[0]
                    )));
                }
            }
            return Ok(());
        }
        *out = self.faces_of_paper(targets)?;
        Ok(())
    }

    /// The face of the appended component whose START is command `c` (in the appended region), read
    /// from the START's corners.
    pub(super) fn appended_face(&self, c: u64) -> Result<Met, EditError> {
        let bit = self.tail.start_bit(c).ok_or_else(|| corrupt(format!("command {c} starts no appended component")))?;
        let ctx = CodeContext { status_bits: true, vertex_id_bits: self.header.vertex_id_bits() };
        let mut r = crate::bits::BitReader::at(self.command_bytes(), self.header.command_bits, bit);
        match parse_command(&mut r, &ctx) {
            Ok(Command::Start { status, corners: [Corner::Old(a), Corner::Old(b), Corner::Old(d)] }) => Ok(Met {
                v: [a, b, d],
                command: c,
                from_instance: true,
                deleted: status,
                status_bit: bit + Opcode::Start.code_len() as u64,
                unknown_below: 0,
            }),
            other => Err(corrupt(format!(
                "appended component at command {c} does not start with START(OLD, OLD, OLD): {other:?}"
            ))),
        }
    }

    /// Gives faces met in instance windows with corners on the dummy frontier their real vertices, by decoding from the
    /// start of their component (where the frontier is empty, so every vertex is known).
    pub(super) fn resolve(&mut self, met: &mut [Met]) -> Result<(), EditError> {
        for m in met.iter_mut().filter(|m| m.from_instance && m.v.contains(&UNKNOWN)) {
            let cs = self.entry(self.entry_of_command(m.command)).component_start;
            let mut d = self.resume_at(self.entry_of_command(cs), DummyBuffer::new())?;
            let mut decoded = 0;
            loop {
                let ev = d.step().map_err(|e| EditError::Stream(e.into()))?;
                decoded += 1;
                match ev {
                    Event::Triangle { v, command, .. } if command == m.command => {
                        m.v = v;
                        break;
                    }
                    Event::Finished => return Err(corrupt("face vanished while resolving its corners")),
                    _ => {}
                }
            }
            drop(d);
            self.stats.commands_decoded += decoded;
            self.stats.resumes += 1;
        }
        Ok(())
    }

    /// Live faces using `target` whose corners are all known (resolving the others).
    /// Live faces that use every vertex of `all` (stream ids), with those vertices known: the paper's
    /// method decodes from the smallest one's first appearance (the others come later, so they are
    /// known); jumps follow each vertex and join the faces they meet by command index.
    pub(super) fn live_faces_with(&mut self, all: &[u32]) -> Result<Vec<Met>, EditError> {
        let target = *all.iter().min().expect("at least one vertex");
        if self.opts.locate == Locate::Paper {
            let mut met: Vec<Met> = self.faces_of(&[target])?.into_iter().filter(|m| !m.deleted).collect();
            self.resolve(&mut met)?;
            return Ok(met.into_iter().filter(|m| all.iter().all(|x| m.v.contains(x))).collect());
        }
        let mut met: Vec<Met> = self.faces_of(&[target])?.into_iter().filter(|m| !m.deleted).collect();
        let mut others: Vec<u32> = all.iter().copied().filter(|&x| x != target).collect();
        others.sort_unstable();
        others.dedup();
        // A face that cannot hold one of the others is not among that vertex's faces; when every face
        // left holds all of them as known corners, their lookups would change nothing. (So a duplicate
        // check of a face of three unrelated vertices pays one lookup, not three.)
        let traversed = self.header.traversed_vertices();
        met.retain(|m| others.iter().all(|&o| m.may_hold(o, traversed)));
        if met.iter().all(|m| !m.v.contains(&UNKNOWN)) {
            return Ok(met);
        }
        for o in others {
            let theirs = self.faces_of(&[o])?;
            met.retain_mut(|m| match theirs.iter().find(|t| t.command == m.command) {
                Some(t) => {
                    for i in 0..3 {
                        if m.v[i] == UNKNOWN {
                            m.v[i] = t.v[i];
                        }
                    }
                    true
                }
                None => false,
            });
        }
        Ok(met)
    }
}
