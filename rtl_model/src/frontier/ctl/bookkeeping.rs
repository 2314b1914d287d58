//! The execute stage's bookkeeping after the command and the implicit steps (docs/rtl.md section 3, "FC",
//! steps 1 to 6): flag writes, pops, window refill from landing reads or the tail buffer, pushes, the
//! tail buffer's write-back to the RAM, and the RAM reads for the next cycle (REF read-ahead first).

use super::exec::ref_k;
use super::regs::{FcRegs, RMASK};
use super::view::Effect;
use crate::config::FrontierConfig;
use crate::ports::{RamPorts, RamQ};
use crate::types::{cmdflag, Cmd, Op};

/// Window, tail buffer and RAM bookkeeping for one cycle's effect.
#[inline(always)]
pub(super) fn apply(
    r: &FcRegs,
    q: &[RamQ; 2],
    ex: &Effect,
    cfg: &FrontierConfig,
    n: &mut FcRegs,
    ports: &mut RamPorts,
) {
    let wcap = cfg.head_window;
    if ex.clear {
        n.h = r.t;
        n.rf = r.t;
        n.wp = r.t;
        n.wv = 0;
        n.tl = 0;
    } else {
        let mut qd = [q[0].data, q[1].data];
        let land_lo = r.h + r.wv as u64;
        let land_hi = r.rf;
        for &(pos, e) in &ex.mods[..ex.nm] {
            if pos < land_lo {
                n.win[((r.wh + (pos - r.h) as u32) & RMASK) as usize] = e;
            } else if pos < land_hi {
                qd[(pos & 1) as usize] = e;
            } else if pos >= r.wp {
                n.tb[((r.th + (pos - r.wp) as u32) & RMASK) as usize] = e;
            } else {
                // An entry read from the RAM for a REF: write the new flag back.
                ports.wr[(pos & 1) as usize] = Some((pos, e));
            }
        }
        let nh = r.h + ex.pops;
        let dw = (ex.pops.min(r.wv as u64)) as u32;
        n.wh = (r.wh + dw) & RMASK;
        n.wv = r.wv - dw;
        for pos in land_lo..land_hi {
            if pos >= nh {
                n.win[((n.wh + n.wv) & RMASK) as usize] = qd[(pos & 1) as usize];
                n.wv += 1;
            }
        }
        n.h = nh;
        if nh > r.wp {
            // Pops reached into the tail buffer (a short frontier, all in registers).
            let d = (nh - r.wp) as u32;
            n.th = (r.th + d) & RMASK;
            n.tl = r.tl - d;
            n.wp = nh;
        }
        n.rf = r.rf.max(nh);
        if n.rf == n.wp {
            // Nothing in the RAM: the window takes entries straight from the tail buffer.
            while n.wv < wcap && n.tl > 0 {
                n.win[((n.wh + n.wv) & RMASK) as usize] = n.tb[n.th as usize];
                n.wv += 1;
                n.th = (n.th + 1) & RMASK;
                n.tl -= 1;
                n.wp += 1;
            }
            n.rf = n.wp;
        }
    }
    for &e in &ex.push[..ex.np] {
        n.tb[((n.th + n.tl) & RMASK) as usize] = e;
        n.tl += 1;
    }
    n.t = r.t + ex.np as u64;
    // Write-back: the tail buffer keeps `tail_keep` entries; the rest go to the RAM, two a cycle at most
    // (consecutive positions, so one per bank), after the REF flag writes. Not while the window could
    // still take them directly.
    if !(n.rf == n.wp && n.wv < wcap) {
        for _ in 0..2 {
            let b = (n.wp & 1) as usize;
            if n.tl > cfg.tail_keep && ports.wr[b].is_none() {
                ports.wr[b] = Some((n.wp, n.tb[n.th as usize]));
                n.th = (n.th + 1) & RMASK;
                n.tl -= 1;
                n.wp += 1;
            } else {
                break;
            }
        }
    }
}

/// RAM reads for the next cycle: first a REF's target (read a cycle ahead, from the next state), then
/// window refills in order, one per free bank.
pub(super) fn reads(n: &mut FcRegs, ports: &mut RamPorts, next_cmd: Option<&Cmd>, wcap: u32) {
    if let Some(c) = next_cmd {
        if c.op == Op::Ref {
            let len = n.t - n.h;
            if n.wv as u64 >= len.min(3) {
                if let Some(k) = ref_k(c.d, len) {
                    let p = n.h + k;
                    if p >= n.rf && p < n.wp {
                        ports.rd[(p & 1) as usize] = Some(p);
                    }
                    if c.flags & cmdflag::KILL_LEFT != 0 && p > n.rf && p - 1 < n.wp {
                        ports.rd[((p - 1) & 1) as usize] = Some(p - 1);
                    }
                }
            }
        }
    }
    let mut pos = n.rf;
    while pos < n.wp && pos - n.h < wcap as u64 && pos - n.rf < 2 {
        let b = (pos & 1) as usize;
        match ports.rd[b] {
            None => ports.rd[b] = Some(pos),
            Some(p) if p == pos => {}
            _ => break,
        }
        pos += 1;
    }
    n.rf = pos;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn apply_keeps_window_and_tail_buffer_contiguous() {
        // A frontier of 20 entries: window 0..4, RAM 4..14, tail buffer 14..20; pop 2, push 1.
        let cfg = FrontierConfig { depth: 64, head_window: 4, tail_buffer: 8, tail_keep: 2, max_skip: 4 };
        let mut r = FcRegs { h: 0, t: 20, rf: 4, wp: 14, wv: 4, tl: 6, live: 20, ..Default::default() };
        for i in 0..4 {
            r.win[i] = i as u32;
        }
        for i in 0..6 {
            r.tb[i] = 14 + i as u32;
        }
        let mut ex = Effect { pops: 2, ..Default::default() };
        ex.push(100);
        let mut n = r;
        let mut ports = RamPorts::default();
        apply(&r, &[RamQ::default(); 2], &ex, &cfg, &mut n, &mut ports);
        assert_eq!((n.h, n.t, n.wv, n.rf), (2, 21, 2, 4));
        assert_eq!((n.win[n.wh as usize], n.win[(n.wh as usize + 1) & 15]), (2, 3));
        // Drain: tail buffer 7 > keep 2, two a cycle.
        assert_eq!(ports.wr, [Some((14, 14)), Some((15, 15))]);
        assert_eq!((n.wp, n.tl), (16, 5));
        reads(&mut n, &mut ports, None, cfg.head_window);
        assert_eq!(ports.rd, [Some(4), Some(5)]);
        assert_eq!(n.rf, 6);
    }
}
