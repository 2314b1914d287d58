//! FRAM: the frontier RAM, two banks of a simple dual-port block RAM. See docs/rtl.md section 3.

use crate::ports::{FramIn, FramOut};
pub use crate::ports::{RamPorts, RamQ};

/// Two banks (even and odd positions) of depth/2 entries of 32 bits `{dead, id[30:0]}`, each a simple
/// dual-port block RAM with a one-cycle read latency, READ_FIRST on a same-address collision, and a
/// collision bypass in front of the read data register (so the controller sees the new data).
#[derive(Clone, Debug)]
pub struct FrontierRam {
    banks: [Vec<u32>; 2],
    /// The banks' read data registers.
    pub q: FramOut,
    mask: u64,
}

impl FrontierRam {
    /// A RAM of `depth` entries (a power of two), all zero.
    pub fn new(depth: u32) -> FrontierRam {
        FrontierRam {
            banks: [vec![0; depth as usize / 2], vec![0; depth as usize / 2]],
            q: [RamQ::default(); 2],
            mask: depth as u64 - 1,
        }
    }
    /// The word address of a position within its bank.
    #[inline]
    pub fn addr(&self, pos: u64) -> usize {
        ((pos & self.mask) >> 1) as usize
    }
    /// The clock edge: port B reads (with the collision bypass), port A writes.
    #[inline]
    pub fn commit(&mut self, p: &FramIn) {
        for b in 0..2 {
            match p.rd[b] {
                Some(pos) => {
                    let a = self.addr(pos);
                    let mut data = self.banks[b][a];
                    let mut bypass = false;
                    if let Some((wpos, wd)) = p.wr[b] {
                        if self.addr(wpos) == a {
                            data = wd;
                            bypass = true;
                        }
                    }
                    self.q[b] = RamQ { valid: true, pos, data, bypass };
                }
                None => self.q[b].valid = false,
            }
            if let Some((wpos, wd)) = p.wr[b] {
                let a = self.addr(wpos);
                self.banks[b][a] = wd;
            }
        }
    }
    /// Clears the contents and the read registers.
    pub fn clear(&mut self) {
        for b in &mut self.banks {
            b.iter_mut().for_each(|x| *x = 0);
        }
        self.q = [RamQ::default(); 2];
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::ports::DEAD;

    #[test]
    fn ram_read_latency_and_collision_bypass() {
        let mut ram = FrontierRam::new(16);
        // Write positions 4 (bank 0) and 5 (bank 1).
        ram.commit(&RamPorts { rd: [None, None], wr: [Some((4, 40)), Some((5, 50))] });
        assert!(!ram.q[0].valid && !ram.q[1].valid);
        // Read both: data appears after the edge.
        ram.commit(&RamPorts { rd: [Some(4), Some(5)], wr: [None, None] });
        assert_eq!((ram.q[0].data, ram.q[1].data, ram.q[0].pos), (40, 50, 4));
        // Read and write the same address in one cycle: READ_FIRST plus bypass = the new data.
        ram.commit(&RamPorts { rd: [Some(4), None], wr: [Some((4, 41 | DEAD)), None] });
        assert_eq!(ram.q[0], RamQ { valid: true, pos: 4, data: 41 | DEAD, bypass: true });
        assert!(!ram.q[1].valid);
        // Positions 16 apart share an address (depth 16).
        ram.commit(&RamPorts { rd: [Some(20), None], wr: [None, None] });
        assert_eq!((ram.q[0].data, ram.q[0].pos, ram.q[0].bypass), (41 | DEAD, 20, false));
    }
}
