//! The stimulus of a run: a seeded downstream back-pressure and memory-jitter pattern, and random
//! hardware configurations for soak runs. The same seed gives the same cycles.

use rtl_model::Config;
use serde::{Deserialize, Serialize};
use sw::generate::SplitMix64;

/// The seeded stimulus of a run: how often each downstream port is ready, in runs of random length
/// (bursts of back-pressure, as a real consumer gives). The same seed gives the same pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stimulus {
    pub seed: u64,
    /// Probability (per 256) that the triangle port is ready in a run; 256 = always ready.
    pub tri_ready: u32,
    pub vtx_ready: u32,
    /// Mean run length in cycles (1 = independent every cycle).
    pub burst: u32,
    /// Probability (per 256) that the memory accepts a request in a run (latency jitter); 256, the
    /// default, = always.
    #[serde(default = "always_ready")]
    pub mem_ready: u32,
}

fn always_ready() -> u32 {
    256
}

impl Stimulus {
    pub const ALWAYS_READY: Stimulus = Stimulus { seed: 0, tri_ready: 256, vtx_ready: 256, burst: 1, mem_ready: 256 };

    /// A random back-pressure and memory-jitter pattern drawn from `seed`.
    pub fn random(seed: u64) -> Stimulus {
        let mut r = SplitMix64(seed ^ 0x5717_0000);
        Stimulus {
            seed,
            tri_ready: 64 + r.below(193) as u32,
            vtx_ready: 64 + r.below(193) as u32,
            burst: 1 + r.below(16) as u32,
            mem_ready: 96 + r.below(161) as u32,
        }
    }

    /// The ready pattern: call once per cycle, in order.
    pub fn pattern(&self) -> ReadyPattern {
        ReadyPattern { s: *self, rng: SplitMix64(self.seed), left: [0; 3], state: [true; 3] }
    }
}

/// A [`Stimulus`] unrolled cycle by cycle.
#[derive(Clone, Debug)]
pub struct ReadyPattern {
    s: Stimulus,
    rng: SplitMix64,
    left: [u32; 3],
    state: [bool; 3],
}

impl ReadyPattern {
    /// (tri_ready, vtx_ready, mem_ready) for the next cycle.
    pub fn next_cycle(&mut self) -> (bool, bool, bool) {
        let p = [self.s.tri_ready, self.s.vtx_ready, self.s.mem_ready];
        for (i, &p) in p.iter().enumerate() {
            if p >= 256 {
                self.state[i] = true;
                continue;
            }
            if self.left[i] == 0 {
                self.state[i] = (self.rng.below(256) as u32) < p;
                self.left[i] = 1 + self.rng.below(2 * self.s.burst.max(1) as u64 - 1) as u32;
            }
            self.left[i] -= 1;
        }
        (self.state[0], self.state[1], self.state[2])
    }
}

/// A random hardware configuration (valid, with a RAM deep enough for a frontier of `min_depth`).
pub fn random_config(seed: u64, min_depth: u32) -> Config {
    let mut r = SplitMix64(seed ^ 0xc0f1_9000);
    let mut c = Config::default();
    c.mem.word_bytes = [1, 2, 4, 8, 16][r.below(5) as usize];
    c.mem.read_latency = 1 + r.below(48) as u32;
    c.mem.max_outstanding = 1 + r.below(24) as u32;
    c.cmd_fifo_words = 2 + r.below(30) as u32;
    c.vtx_fifo_words = 2 + r.below(40) as u32;
    c.cmd_queue = 2 + r.below(7) as u32;
    let depth_min = min_depth.max(8).next_power_of_two();
    c.frontier.depth = (depth_min << r.below(3)).min(1 << 24);
    c.frontier.head_window = 4 + r.below(13) as u32;
    c.frontier.tail_buffer = 6 + r.below(11) as u32;
    c.frontier.tail_keep = 1 + r.below(c.frontier.tail_buffer as u64 - 3) as u32;
    c.frontier.max_skip = 1 + r.below(16) as u32;
    c.out_fifo = 2 + r.below(30) as u32;
    c.vtx_out_fifo = 2 + r.below(30) as u32;
    c.vertex_before_triangle = r.below(2) == 0;
    // Drawn last, so that the fields above stay what they were for a seed.
    c.ovr_fifo_words = 2 + r.below(14) as u32;
    c.vertex_window_bits = 12 + r.below(5) as u32;
    debug_assert!(c.validate().is_ok(), "{c:?}");
    c
}
