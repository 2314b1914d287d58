//! The jump method of locating: follow each frontier entry of a vertex by its push number, resuming only
//! where that entry is touched.

use super::locate::Met;
use super::location_map::Checkpoint;
use super::window::{Step, Window, WindowBuffers};
use super::{EditError, Session};

/// Scratch of the jump method, kept between primitives so a delete allocates nothing in steady state.
#[derive(Clone, Debug, Default)]
pub(super) struct JumpScratch {
    /// Appearance windows: (location-map entry, command that introduces the vertex or 0).
    starts: Vec<(Checkpoint, u64)>,
    /// Push numbers of every entry of the vertex discovered so far, sorted.
    known: Vec<u64>,
    /// Entries whose turn at the head has been decoded.
    pop_done: Vec<u64>,
    /// (entry, first command, end command): intervals during which a window knew the entry.
    spans: Vec<(u64, u64, u64)>,
    /// REF commands already decoded.
    ref_done: Vec<u64>,
    /// Known entries none of whose REFs is pending any more.
    ref_clean: Vec<u64>,
    /// The REFs of one entry, from the side index.
    refs_of: Vec<u64>,
    /// Instances in appended components (START command indices).
    appended: Vec<u64>,
    /// Known entries standing on the frontier where the current window resumes.
    planted: Vec<u64>,
    /// (entry, command since which the current window knows it).
    since: Vec<(u64, u64)>,
    /// The window decoder's ring and log.
    pub(super) bufs: WindowBuffers,
}

impl JumpScratch {
    pub(super) fn clear(&mut self) {
        self.starts.clear();
        self.known.clear();
        self.pop_done.clear();
        self.spans.clear();
        self.ref_done.clear();
        self.ref_clean.clear();
        self.appended.clear();
    }
}

/// Where a jump window may stop.
#[derive(Clone, Copy, Debug)]
pub(super) enum JumpStop {
    /// Once this command has run.
    Command(u64),
    /// Once the entry with this push number has left the frontier.
    Popped(u64),
    /// Once the vertex has been pushed (its first appearance).
    Appeared,
}

impl Session {
    /// number. An entry takes part in faces only (a) right after its push, while it is the tail (NEW,
    /// REF or OLD that pushed it, CLOSE_LEFT), (b) when it and the two entries before it reach the head
    /// (as F[0], F[1] or F[2]), and (c) when a REF names it — so the editor resumes at the location-map
    /// entry just before each of those moments, with the known entries of `s` planted in the dummy
    /// frontier, and follows the entries those moments create.
    /// The faces go to `out` (empty on entry).
    pub(super) fn faces_of_jump(&mut self, s: u32, out: &mut Vec<Met>) -> Result<(), EditError> {
        let mut js = std::mem::take(&mut self.jump);
        js.clear();
        let r = self.faces_of_jump_in(s, &mut js, out);
        self.jump = js;
        r
    }

    pub(super) fn faces_of_jump_in(
        &mut self,
        s: u32,
        js: &mut JumpScratch,
        out: &mut Vec<Met>,
    ) -> Result<(), EditError> {
        if s < self.header.traversed_vertices() {
            js.starts.push((self.checkpoint_of_vertex(s), 0));
        }
        // An instance in an appended component is that component's one face, read from its START
        // without decoding (its frontier entries take part in no other face).
        for c in self.instances.of(s) {
            if self.tail.start_bit(c).is_some() {
                js.appended.push(c);
            } else {
                js.starts.push((self.checkpoint_of_command(c), c));
            }
        }
        // Appearance windows: until the command that introduces s has run.
        for i in 0..js.starts.len() {
            let (cp, until) = js.starts[i];
            let stop = if until == 0 { JumpStop::Appeared } else { JumpStop::Command(until) };
            self.jump_window(s, &cp, stop, js, out)?;
        }
        loop {
            // Entries whose turn at the head has not been decoded, oldest first; then REFs naming known
            // entries outside the windows that knew them.
            // Every discovered entry needs its turn at the head decoded, even one that a later
            // window saw leave the frontier (that window may have begun after e-2 was at the head).
            if let Some(&e) = js.known.iter().find(|e| !js.pop_done.contains(e)) {
                let cp = self.checkpoint_before_head(e);
                self.jump_window(s, &cp, JumpStop::Popped(e), js, out)?;
                js.pop_done.push(e);
                continue;
            }
            // An entry found with no pending REF stays so (REFs done and spans only grow), so each
            // entry's REFs are looked up in the side index until then only.
            let mut pending = None;
            'find: for &e in &js.known {
                if js.ref_clean.contains(&e) {
                    continue;
                }
                self.refs.of(e, || self.checkpoint_before_head(e).point.command, &mut js.refs_of);
                for &c in &js.refs_of {
                    if !js.ref_done.contains(&c) && !js.spans.iter().any(|&(x, a, b)| x == e && a <= c && c < b) {
                        pending = Some(c);
                        break 'find;
                    }
                }
                js.ref_clean.push(e);
            }
            let Some(c) = pending else { break };
            js.ref_done.push(c);
            let cp = self.checkpoint_of_command(c);
            self.jump_window(s, &cp, JumpStop::Command(c), js, out)?;
        }
        js.appended.sort_unstable();
        for &c in &js.appended {
            if !out.iter().any(|o| o.command == c) {
                out.push(self.appended_face(c)?);
            }
        }
        Ok(())
    }

    /// One resumed window of the jump method; see [`Self::faces_of_jump`].
    pub(super) fn jump_window(
        &mut self,
        s: u32,
        cp: &Checkpoint,
        stop: JumpStop,
        js: &mut JumpScratch,
        out: &mut Vec<Met>,
    ) -> Result<(), EditError> {
        let p = cp.point;
        let first_cmd = p.command;
        let start_pops = p.pops;
        let pushes0 = p.pops + p.frontier_len as u64;
        // Plant the known entries of s that stand on the frontier here: entry e stands on it exactly
        // while pops <= e < pushes. `known` holds every entry ever discovered.
        js.planted.clear();
        let lo = js.known.partition_point(|&e| e < p.pops);
        js.planted.extend(js.known[lo..].iter().copied().take_while(|&e| e < pushes0));
        js.since.clear();
        js.since.extend(js.planted.iter().map(|&e| (e, first_cmd)));
        let h = self.header;
        let exit_dead = self.exit_dead.as_raw_slice();
        let mut w = Window::resume(&h, self.command_bytes(), &p, cp.tail_dead, exit_dead, s, &js.planted, &mut js.bufs);
        let mut decoded = 0u64;
        let mut logged = 0usize;
        loop {
            let cmd_before = w.command_index();
            let step = w.step().map_err(|e| EditError::Stream(e.into()))?;
            decoded += 1;
            if let Step::Face { v, deleted, op, bit } = step {
                if v.contains(&s) && !out.iter().any(|o| o.command == cmd_before) {
                    out.push(Met {
                        v,
                        command: cmd_before,
                        deleted,
                        status_bit: bit + op.code_len() as u64,
                        from_instance: false,
                        unknown_below: p.next_vertex,
                    });
                }
            }
            let log = w.log();
            for &(e, popped) in &log[logged..] {
                if popped {
                    if let Some(i) = js.since.iter().position(|&(x, _)| x == e) {
                        let (_, a) = js.since.swap_remove(i);
                        js.spans.push((e, a, cmd_before + 1));
                    }
                    // Its turn at the head was decoded here if the window began early enough.
                    if start_pops + 2 <= e && !js.pop_done.contains(&e) {
                        js.pop_done.push(e);
                    }
                } else {
                    if let Err(i) = js.known.binary_search(&e) {
                        js.known.insert(i, e);
                    }
                    js.since.push((e, cmd_before));
                }
            }
            logged = log.len();
            if matches!(step, Step::End) {
                break;
            }
            let done = match stop {
                JumpStop::Command(c) => w.command_index() > c,
                JumpStop::Popped(e) => w.pops() > e,
                JumpStop::Appeared => w.s_pushes > 0,
            };
            // An entry of s pushed here stays interesting while it is the tail (CLOSE_LEFT).
            if done && !w.tail_is_s() {
                break;
            }
        }
        let end = w.command_index();
        for &(e, a) in &js.since {
            js.spans.push((e, a, end));
        }
        self.stats.commands_decoded += decoded;
        self.stats.resumes += 1;
        Ok(())
    }
}
