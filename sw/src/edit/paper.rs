//! The paper's method of locating (§4.2): decode from the substream of the vertex's first appearance (and
//! of each explicit instance) until the vertex has left the frontier.

use super::locate::Met;
use super::{EditError, Session};
use crate::decode::Event;

impl Session {
    pub(super) fn faces_of_paper(&mut self, targets: &[u32]) -> Result<Vec<Met>, EditError> {
        // Sites: (location-map entry to resume at, command the window must get past): the first
        // appearance, and every explicit instance.
        let mut sites: Vec<(usize, u64)> = Vec::new();
        // Instances in appended components: their one face each, read without decoding.
        let mut appended: Vec<u64> = Vec::new();
        let traversed = self.header.traversed_vertices();
        for &s in targets {
            if s < traversed {
                sites.push((self.entry_of_vertex(s), 0));
            }
            for c in self.instances.of(s) {
                if self.tail.start_bit(c).is_some() {
                    appended.push(c);
                } else {
                    sites.push((self.entry_of_command(c), c));
                }
            }
        }
        sites.sort_unstable();
        appended.sort_unstable();
        appended.dedup();
        // Merge sites that lie close together into one window (a batch over a region shares one
        // decompression). A window must get past every merged site: an instance's command, or the end
        // of the substream holding a first appearance.
        let end_of = |j: usize| if j + 1 < self.entries() { self.entry(j + 1).point.command } else { u64::MAX };
        let gap = 4 * self.opts.map_interval.max(1) as u64;
        let mut windows: Vec<(usize, u64, bool)> = Vec::new();
        for &(j, c) in &sites {
            let (until, instance) = if c == 0 { (end_of(j), false) } else { (c, true) };
            match windows.last_mut() {
                Some(w) if self.entry(j).point.command <= w.1.saturating_add(gap) => {
                    w.1 = w.1.max(until);
                    w.2 |= instance;
                }
                _ => windows.push((j, until, instance)),
            }
        }
        let mut out: Vec<Met> = Vec::new();
        for (j, until, instance) in windows {
            let met = self.window(j, targets, until, instance)?;
            for m in met {
                if !out.iter().any(|o| o.status_bit == m.status_bit) {
                    out.push(m);
                }
            }
        }
        for c in appended {
            let m = self.appended_face(c)?;
            if !out.iter().any(|o| o.status_bit == m.status_bit) {
                out.push(m);
            }
        }
        Ok(out)
    }

    /// Decodes from entry `j`, past command `until`, until every target vertex that appeared has left
    /// the frontier again. Returns the faces using any target and the command index where it stopped.
    pub(super) fn window(
        &mut self,
        j: usize,
        targets: &[u32],
        until: u64,
        instance: bool,
    ) -> Result<Vec<Met>, EditError> {
        let buf = std::mem::take(&mut self.spare);
        let unknown_below = self.entry(j).point.next_vertex;
        let mut d = self.resume_at(j, buf)?;
        d.frontier_mut().set_watch(targets.to_vec());
        let mut met = Vec::new();
        let mut decoded = 0u64;
        let mut appeared = false;
        loop {
            let ev = d.step().map_err(|e| EditError::Stream(e.into()))?;
            decoded += 1;
            match ev {
                Event::Triangle { v, deleted, op, bit, command } => {
                    if v.iter().any(|x| targets.contains(x)) {
                        appeared = true;
                        met.push(Met {
                            v,
                            command,
                            deleted,
                            status_bit: bit + op.code_len() as u64,
                            from_instance: instance,
                            unknown_below,
                        });
                    }
                }
                Event::NullEdge { .. } => {}
                Event::Finished => break,
            }
            let f = d.frontier();
            if f.watch().expect("watch set above").pushes.iter().any(|&p| p > 0) {
                appeared = true;
            }
            if appeared && d.command_index() > until && !f.watched_live() {
                break;
            }
        }
        self.spare = d.into_frontier().into_dummy_buffer();
        self.stats.commands_decoded += decoded;
        self.stats.resumes += 1;
        Ok(met)
    }
}
