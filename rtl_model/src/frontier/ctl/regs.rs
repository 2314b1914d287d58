//! FC's registers (a leaf of FC's files: the view, the command functions and the bookkeeping read them).

/// Register arrays are 16 entries; the configured window and buffer use a prefix of them.
pub(crate) const RING: u32 = 16;
/// Ring index mask of the register arrays.
pub(crate) const RMASK: u32 = RING - 1;

/// The frontier controller's registers. Positions are push numbers: F[i] is at position `h + i`.
/// `[h, h+wv)` head window, `[h+wv, rf)` refill reads landing this cycle (in the RAM read registers),
/// `[rf, wp)` RAM only, `[wp, t)` tail buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FcRegs {
    /// Head position: F[0] is at `h`.
    pub h: u64,
    /// Tail position + 1: F[n-1] is at `t - 1`, `n = t - h`.
    pub t: u64,
    /// Refill pointer: `[h+wv, rf)` are the refill reads landing this cycle.
    pub rf: u64,
    /// Write-back pointer: `[rf, wp)` are in the RAM only, `[wp, t)` in the tail buffer.
    pub wp: u64,
    /// Head window registers (a ring; F[0] at `wh`).
    pub win: [u32; RING as usize],
    /// Head window: ring index of F[0].
    pub wh: u32,
    /// Head window: valid entries.
    pub wv: u32,
    /// Tail buffer registers (a ring; the oldest entry, at position `wp`, at `th`).
    pub tb: [u32; RING as usize],
    /// Tail buffer: ring index of the oldest entry.
    pub th: u32,
    /// Tail buffer: valid entries.
    pub tl: u32,
    /// Entries whose edge is live.
    pub live: u64,
    /// next_vertex: the id the next NEW introduces.
    pub nv: u32,
    /// Triangles enumerated (for END's count check).
    pub tris: u64,
    /// Components started (for END's count check).
    pub comps: u64,
    /// Commands retired (for END's count check).
    pub cmds: u64,
    /// END has retired.
    pub ended: bool,
}

impl FcRegs {
    /// `*self = *n`, field by field (kept inline: no call to memcpy on every clock edge).
    #[inline(always)]
    pub(super) fn copy_from(&mut self, n: &FcRegs) {
        let FcRegs { h, t, rf, wp, win, wh, wv, tb, th, tl, live, nv, tris, comps, cmds, ended } = *n;
        self.h = h;
        self.t = t;
        self.rf = rf;
        self.wp = wp;
        self.win = win;
        self.wh = wh;
        self.wv = wv;
        self.tb = tb;
        self.th = th;
        self.tl = tl;
        self.live = live;
        self.nv = nv;
        self.tris = tris;
        self.comps = comps;
        self.cmds = cmds;
        self.ended = ended;
    }
}

impl Default for FcRegs {
    fn default() -> Self {
        FcRegs {
            h: 0,
            t: 0,
            rf: 0,
            wp: 0,
            win: [0; RING as usize],
            wh: 0,
            wv: 0,
            tb: [0; RING as usize],
            th: 0,
            tl: 0,
            live: 0,
            nv: 0,
            tris: 0,
            comps: 0,
            cmds: 0,
            ended: false,
        }
    }
}
