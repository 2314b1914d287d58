//! Bit-packed storage of the editor's index: the location map, the jump method's fine resume points and
//! the REF side index. Every field is stored at the width of its largest value (frame of reference), so
//! the auxiliary data stays a small share of what an uncompressed editor holds (the paper's Table 2).

use super::MapEntry;
use crate::decode::ResumePoint;
use bitvec::field::BitField;
use bitvec::vec::BitVec;

/// `w` bits (`w <= 64`) from bit `at` of `words`, least significant first, as bitvec's `load_le` reads
/// them; `words` holds one word past the last bit (see [`padded`]) so the second word always exists.
/// (bitvec's general load is three times slower here, and the index is read on every resume.)
#[inline]
fn read(words: &[u64], at: usize, w: u32) -> u64 {
    if w == 0 {
        return 0;
    }
    let (i, o) = (at / 64, (at % 64) as u32);
    let lo = words[i] >> o;
    let v = if o + w > 64 { lo | (words[i + 1] << (64 - o)) } else { lo };
    if w == 64 {
        v
    } else {
        v & ((1u64 << w) - 1)
    }
}

/// Bits needed for `v` (0 for 0).
fn bit_width(v: u64) -> u8 {
    (u64::BITS - v.leading_zeros()) as u8
}

/// The words of `bits` and one zero word more (for [`read`]).
fn padded(bits: BitVec<u64>) -> Box<[u64]> {
    let mut words = bits.into_vec();
    words.push(0);
    words.into_boxed_slice()
}

/// Records of `F` unsigned fields, record `i`'s fields side by side from bit `i * stride`.
#[derive(Clone, Debug)]
pub(super) struct Packed<const F: usize> {
    words: Box<[u64]>,
    width: [u8; F],
    /// Bit offset of each field inside a record.
    offset: [u16; F],
    stride: usize,
    len: usize,
}

impl<const F: usize> Default for Packed<F> {
    fn default() -> Self {
        Packed { words: Box::new([0]), width: [0; F], offset: [0; F], stride: 0, len: 0 }
    }
}

impl<const F: usize> Packed<F> {
    pub(super) fn new<T: Copy + Into<u64>>(records: &[[T; F]]) -> Self {
        let mut width = [0u8; F];
        for r in records {
            for (w, &v) in width.iter_mut().zip(r) {
                *w = (*w).max(bit_width(v.into()));
            }
        }
        let mut offset = [0u16; F];
        let mut stride = 0usize;
        for (o, &w) in offset.iter_mut().zip(&width) {
            *o = stride as u16;
            stride += w as usize;
        }
        let mut bits: BitVec<u64> = BitVec::repeat(false, stride * records.len());
        for (i, r) in records.iter().enumerate() {
            for f in 0..F {
                let (at, w) = (i * stride + offset[f] as usize, width[f] as usize);
                if w > 0 {
                    bits[at..at + w].store_le::<u64>(r[f].into());
                }
            }
        }
        Packed { words: padded(bits), width, offset, stride, len: records.len() }
    }

    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// Field `f` of record `i`.
    #[inline]
    pub(super) fn field(&self, i: usize, f: usize) -> u64 {
        read(&self.words, i * self.stride + self.offset[f] as usize, self.width[f] as u32)
    }

    pub(super) fn get(&self, i: usize) -> [u64; F] {
        std::array::from_fn(|f| self.field(i, f))
    }

    pub(super) fn bytes(&self) -> usize {
        self.words.len() * 8
    }
}

fn zigzag(v: i64) -> u64 {
    ((v << 1) ^ (v >> 63)) as u64
}
fn unzigzag(u: u64) -> i64 {
    (u >> 1) as i64 ^ -((u & 1) as i64)
}

const IN_COMPONENT: u64 = 1;
const TAIL_DEAD: u64 = 2;

fn flags(in_component: bool, tail_dead: bool) -> u64 {
    (in_component as u64 * IN_COMPONENT) | (tail_dead as u64 * TAIL_DEAD)
}

// Fields of a location-map entry (its command is `j * interval`, so not stored).
const E_BIT: usize = 0;
const E_POPS: usize = 1;
const E_LEN: usize = 2;
const E_VERTEX: usize = 3;
const E_FLAGS: usize = 4;

/// The location map of the indexed stream (paper §4.1): the decoder's state every `interval` commands,
/// and between two entries `fine_per` fine resume points of the jump method, every `fine_interval`
/// commands, each stored as deltas from the checkpoint before it.
#[derive(Clone, Debug, Default)]
pub struct LocationMap {
    interval: u64,
    entries: Packed<5>,
    /// Command index of every START of the indexed stream (an entry's component start is the last one
    /// before it: a few per mesh, where a field per entry would cost 20 bits each).
    starts: Vec<u64>,
    fine_interval: u64,
    fine_per: usize,
    /// bit, pops, zigzag(frontier_len), vertices, flags: deltas from the checkpoint before.
    fine: Packed<5>,
    /// Fine points whose deltas did not fit 16 bits (rare: a run of implicit steps over thousands of
    /// dead entries), sorted: absent, and so are the later ones of the same entry (each is a delta from
    /// the one before).
    fine_absent: Vec<usize>,
    /// Where the entries of each range of pops and of next_vertex start: a search reads two adjacent
    /// words here and then binary-searches only the few packed entries between them, so a lookup on a
    /// large map misses the cache about as often as on a small one (delete-vertex at 64 times
    /// dragon_vrip), where a binary search over the whole map misses at most of its levels.
    by_pops: Buckets,
    by_vertex: Buckets,
}

/// Entries per bucket of [`Buckets`], on average.
const PER_BUCKET: usize = 32;

/// A radix index over the non-decreasing keys of `n` entries: bucket `b` holds the keys `k` with
/// `k >> shift == b`, and `first[b]` is its first entry, so the entries whose key is at most `x` are
/// all those before bucket `x >> shift` and a prefix of that bucket.
#[derive(Clone, Debug)]
struct Buckets {
    shift: u32,
    /// One word per bucket and one more (`n`); about one bucket per [`PER_BUCKET`] entries.
    first: Vec<u32>,
}

impl Default for Buckets {
    /// The index of no entry.
    fn default() -> Self {
        Buckets { shift: 0, first: vec![0] }
    }
}

impl Buckets {
    /// The index of the `n` keys `key(0)..key(n - 1)` (non-decreasing).
    fn new(n: usize, key: impl Fn(usize) -> u64) -> Buckets {
        if n == 0 {
            return Buckets::default();
        }
        let max = key(n - 1);
        let want = n.div_ceil(PER_BUCKET) as u64;
        // The smallest shift that puts every key in one of at most `want` buckets.
        let mut shift = 0;
        while shift < 63 && (max >> shift) >= want {
            shift += 1;
        }
        let buckets = (max >> shift) as usize + 1;
        let mut first = Vec::with_capacity(buckets + 1);
        let mut j = 0usize;
        for b in 0..buckets as u64 {
            while j < n && (key(j) >> shift) < b {
                j += 1;
            }
            first.push(j as u32);
        }
        first.push(n as u32);
        Buckets { shift, first }
    }

    /// The entries `lo..hi` among which the count of keys at most `x` ends: every entry before `lo`
    /// has a key at most `x`, none from `hi` on.
    #[inline]
    fn range(&self, x: u64) -> (usize, usize) {
        let b = x >> self.shift;
        let last = self.first.len() - 1;
        if b >= last as u64 {
            return (self.first[last] as usize, self.first[last] as usize);
        }
        (self.first[b as usize] as usize, self.first[b as usize + 1] as usize)
    }

    /// The number of entries whose key is at most `x`, reading `key(j)` only inside `x`'s bucket.
    #[inline]
    fn count_at_most(&self, x: u64, key: impl Fn(usize) -> u64) -> usize {
        let (lo, hi) = self.range(x);
        lo + partition(hi - lo, |k| key(lo + k) <= x)
    }

    fn bytes(&self) -> usize {
        self.first.capacity() * 4
    }
}

/// Collects the checkpoints of one indexing pass, in command order, into a [`LocationMap`].
#[derive(Debug, Default)]
pub(super) struct LocationMapBuilder {
    interval: u64,
    fine_interval: u64,
    entries: Vec<[u64; 5]>,
    starts: Vec<u64>,
    last: Option<ResumePoint>,
    /// 16-bit deltas while indexing: 10 bytes a fine point, where 64-bit ones made the indexing pass's
    /// peak 56 MB larger on a 56-M-triangle mesh (a fine point spans a few commands: its deltas are
    /// small but for a long run of implicit steps, which makes it absent).
    fine: Vec<[u16; 5]>,
    fine_absent: Vec<usize>,
}

impl LocationMapBuilder {
    /// `fine_interval` divides `interval` (equal: no fine points).
    pub(super) fn new(interval: u64, fine_interval: u64) -> Self {
        LocationMapBuilder { interval, fine_interval, ..Default::default() }
    }
    /// A START at command `c` (called in order).
    pub(super) fn start(&mut self, c: u64) {
        self.starts.push(c);
    }
    /// The checkpoint before command `p.command`, a multiple of `fine_interval`, called in order.
    pub(super) fn push(&mut self, p: &ResumePoint, tail_dead: bool) {
        debug_assert_eq!(p.command % self.fine_interval, 0);
        let last = self.last.replace(*p);
        if p.command.is_multiple_of(self.interval) {
            debug_assert_eq!(p.command, self.entries.len() as u64 * self.interval);
            self.entries.push([
                p.bit,
                p.pops,
                p.frontier_len as u64,
                p.next_vertex as u64,
                flags(p.in_component, tail_dead),
            ]);
        } else {
            let b = last.expect("command 0 has an entry");
            let d = [
                p.bit - b.bit,
                p.pops - b.pops,
                zigzag(p.frontier_len as i64 - b.frontier_len as i64),
                (p.next_vertex - b.next_vertex) as u64,
                flags(p.in_component, tail_dead),
            ];
            match d.map(u16::try_from) {
                [Ok(a), Ok(b), Ok(c), Ok(d), Ok(e)] => self.fine.push([a, b, c, d, e]),
                _ => {
                    self.fine_absent.push(self.fine.len());
                    self.fine.push([0; 5]);
                }
            }
        }
    }
    pub(super) fn finish(self) -> LocationMap {
        let fine_per = (self.interval / self.fine_interval) as usize - 1;
        LocationMap {
            interval: self.interval,
            entries: Packed::new(&self.entries),
            starts: {
                let mut s = self.starts;
                s.shrink_to_fit();
                s
            },
            fine_interval: self.fine_interval,
            fine_per,
            fine: Packed::new(&self.fine),
            fine_absent: self.fine_absent,
            by_pops: Buckets::new(self.entries.len(), |j| self.entries[j][E_POPS]),
            by_vertex: Buckets::new(self.entries.len(), |j| self.entries[j][E_VERTEX]),
        }
    }
}

impl LocationMap {
    /// Entries (one per `interval` commands).
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    /// No entries (a session before its indexing pass).
    pub fn is_empty(&self) -> bool {
        self.entries.len() == 0
    }
    /// Entry `j` (`j < len()`).
    pub fn get(&self, j: usize) -> MapEntry {
        let (point, tail_dead) = self.point(j);
        MapEntry { point, component_start: self.component_start(point.command), tail_dead }
    }
    /// Entry `j`'s point and tail flag (no component start: a search less).
    fn point(&self, j: usize) -> (ResumePoint, bool) {
        let r = self.entries.get(j);
        let point = ResumePoint {
            bit: r[E_BIT],
            command: j as u64 * self.interval,
            frontier_len: r[E_LEN] as u32,
            pops: r[E_POPS],
            next_vertex: r[E_VERTEX] as u32,
            in_component: r[E_FLAGS] & IN_COMPONENT != 0,
        };
        (point, r[E_FLAGS] & TAIL_DEAD != 0)
    }
    /// The START of the component that command `c` lies in: the last START before `c`, else 0.
    fn component_start(&self, c: u64) -> u64 {
        let i = self.starts.partition_point(|&s| s < c);
        i.checked_sub(1).map_or(0, |i| self.starts[i])
    }
    /// Every entry, in order.
    pub fn iter(&self) -> impl Iterator<Item = MapEntry> + '_ {
        (0..self.len()).map(|j| self.get(j))
    }
    /// Bytes held (entries with the component starts and the search buckets, and fine points).
    pub fn bytes(&self) -> (usize, usize) {
        let top = self.by_pops.bytes() + self.by_vertex.bytes();
        (self.entries.bytes() + self.starts.capacity() * 8 + top, self.fine.bytes() + self.fine_absent.capacity() * 8)
    }
    /// The number of leading entries whose pops is at most `x`.
    pub(super) fn count_pops_at_most(&self, x: u64) -> usize {
        self.by_pops.count_at_most(x, |j| self.entries.field(j, E_POPS))
    }
    /// The same on the entries' commands (`j * interval`, nothing decoded).
    pub(super) fn partition_by_command(&self, ok: impl Fn(u64) -> bool) -> usize {
        partition(self.len(), |j| ok(j as u64 * self.interval))
    }
    /// The number of leading entries whose `next_vertex` is at most `x`.
    pub(super) fn count_vertex_at_most(&self, x: u32) -> usize {
        self.by_vertex.count_at_most(x as u64, |j| self.entries.field(j, E_VERTEX))
    }
    /// The latest of entry `j` and its fine points that `ok` accepts (the entry when none does):
    /// its point and tail flag.
    pub(super) fn latest(&self, j: usize, ok: impl Fn(&ResumePoint) -> bool) -> (ResumePoint, bool) {
        let mut best = self.point(j);
        if (j + 1) * self.fine_per > self.fine.len() {
            return best;
        }
        let mut p = best.0;
        for k in j * self.fine_per..(j + 1) * self.fine_per {
            if !self.fine_absent.is_empty() && self.fine_absent.binary_search(&k).is_ok() {
                break;
            }
            p = self.fine_step(&p, k);
            if !ok(&p) {
                break; // ok is monotone over the checkpoints
            }
            best = (p, self.fine.field(k, 4) & TAIL_DEAD != 0);
        }
        best
    }

    fn fine_step(&self, p: &ResumePoint, k: usize) -> ResumePoint {
        let f = self.fine.get(k);
        ResumePoint {
            bit: p.bit + f[0],
            command: p.command + self.fine_interval,
            frontier_len: (p.frontier_len as i64 + unzigzag(f[2])) as u32,
            pops: p.pops + f[1],
            next_vertex: p.next_vertex + f[3] as u32,
            in_component: f[4] & IN_COMPONENT != 0,
        }
    }
}

/// The number of leading indices in `0..n` that `pred` accepts (`pred` true up to some index, false
/// after it).
fn partition(n: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

const REF_BLOCK: usize = 64;

/// The REF side index of the jump method: for a frontier entry (by push number), the REF commands that
/// name it before its head checkpoint. Sorted by entry, in blocks of `REF_BLOCK` REFs; per REF its
/// entry as an offset from the block's first and its distance `head - command` back from the entry's
/// head checkpoint (`head`, which the caller computes), both at the block's widths, so a lookup is two
/// binary searches. REFs of entries that reach the head only in the appended region, whose
/// checkpoints add-face moves, are kept whole in `late`.
#[derive(Clone, Debug, Default)]
pub(super) struct RefIndex {
    blocks: Vec<RefBlock>,
    words: Box<[u64]>,
    late: Vec<(u64, u64)>,
    /// The blocks by their first entry (a binary search over every block misses the cache at most of
    /// its levels on a large mesh).
    by_first: Buckets,
}

#[derive(Clone, Copy, Debug)]
struct RefBlock {
    first: u64,
    at: u64,
    len: u8,
    off_w: u8,
    back_w: u8,
}

impl RefBlock {
    fn stride(&self) -> usize {
        self.off_w as usize + self.back_w as usize
    }
}

impl RefIndex {
    /// `early`: (entry, head - command), sorted; `late`: (entry, command).
    pub(super) fn new(early: &[(u64, u64)], mut late: Vec<(u64, u64)>) -> Self {
        debug_assert!(early.windows(2).all(|w| w[0] <= w[1]));
        let mut blocks = Vec::with_capacity(early.len().div_ceil(REF_BLOCK));
        let mut bits: BitVec<u64> = BitVec::new();
        for chunk in early.chunks(REF_BLOCK) {
            let first = chunk[0].0;
            let off_w = bit_width(chunk[chunk.len() - 1].0 - first);
            let back_w = chunk.iter().map(|&(_, b)| bit_width(b)).max().unwrap_or(0);
            let at = bits.len() as u64;
            for &(e, back) in chunk {
                for (v, w) in [(e - first, off_w), (back, back_w)] {
                    let n = bits.len();
                    bits.resize(n + w as usize, false);
                    if w > 0 {
                        bits[n..].store_le(v);
                    }
                }
            }
            blocks.push(RefBlock { first, at, len: chunk.len() as u8, off_w, back_w });
        }
        blocks.shrink_to_fit();
        late.sort_unstable();
        late.shrink_to_fit();
        let by_first = Buckets::new(blocks.len(), |b| blocks[b].first);
        RefIndex { blocks, words: padded(bits), late, by_first }
    }

    /// REFs stored.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.blocks.iter().map(|b| b.len as usize).sum::<usize>() + self.late.len()
    }

    pub(super) fn bytes(&self) -> usize {
        self.blocks.len() * std::mem::size_of::<RefBlock>()
            + self.by_first.bytes()
            + self.words.len() * 8
            + self.late.len() * std::mem::size_of::<(u64, u64)>()
    }

    /// The REF commands naming entry `e` into `out` (cleared first), in index order; `head()` is the
    /// command of `e`'s head checkpoint (called at most once, and only if an early REF names `e`).
    pub(super) fn of(&self, e: u64, head: impl FnOnce() -> u64, out: &mut Vec<u64>) {
        out.clear();
        let mut head = Some(head);
        let mut h = 0;
        // A run of e's REFs may begin in the last block that starts before e.
        let before = e.checked_sub(1).map_or(0, |x| self.by_first.count_at_most(x, |b| self.blocks[b].first));
        debug_assert_eq!(before, self.blocks.partition_point(|b| b.first < e));
        let mut b = before.saturating_sub(1);
        while let Some(blk) = self.blocks.get(b).filter(|blk| blk.first <= e) {
            let off = e - blk.first;
            let entry = |i: usize| blk.at as usize + i * blk.stride();
            let mut i = partition(blk.len as usize, |i| self.load(entry(i), blk.off_w) < off);
            while i < blk.len as usize && self.load(entry(i), blk.off_w) == off {
                if let Some(f) = head.take() {
                    h = f();
                }
                out.push(h - self.load(entry(i) + blk.off_w as usize, blk.back_w));
                i += 1;
            }
            if i < blk.len as usize {
                break; // the block goes on past e
            }
            b += 1;
        }
        let lo = self.late.partition_point(|&(t, _)| t < e);
        out.extend(self.late[lo..].iter().take_while(|&&(t, _)| t == e).map(|&(_, c)| c));
    }

    fn load(&self, at: usize, w: u8) -> u64 {
        read(&self.words, at, w as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_round_trips_at_every_width() {
        let recs: Vec<[u64; 4]> =
            (0..300u64).map(|i| [i, i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (i % 64), 0, u64::MAX - i]).collect();
        let p = Packed::new(&recs);
        for (i, r) in recs.iter().enumerate() {
            assert_eq!(p.get(i), *r);
        }
        assert_eq!(Packed::<3>::new::<u64>(&[]).len(), 0);
    }

    #[test]
    fn fine_points_too_far_apart_are_absent() {
        let pt = |command: u64, bit: u64| ResumePoint {
            bit,
            command,
            frontier_len: 3 + command as u32,
            pops: command,
            next_vertex: command as u32,
            in_component: true,
        };
        let mut b = LocationMapBuilder::new(4, 1);
        for c in 0..8u64 {
            // the fine point before command 2 is 2^17 bits past the one before it
            b.push(&pt(c, if c < 2 { c } else { (1 << 17) + c }), false);
        }
        let m = b.finish();
        // entry 0: fine points 1 (present), 2 (absent), 3 (after the absent one): the latest reachable is 1
        assert_eq!(m.latest(0, |_| true).0, pt(1, 1));
        assert_eq!(m.latest(0, |p| p.command < 1).0, pt(0, 0));
        // entry 1 (command 4) has every fine point
        assert_eq!(m.latest(1, |_| true).0, pt(7, (1 << 17) + 7));
        assert_eq!(m.latest(1, |p| p.command <= 5).0, pt(5, (1 << 17) + 5));
    }

    /// A bucket range holds the partition point of every key, on even, clustered, repeated and
    /// gapped keys (what pops and next_vertex look like over a map with appended components).
    #[test]
    fn bucket_range_holds_the_partition_point() {
        let shapes: [fn(u64) -> u64; 5] =
            [|i| i * 5 + (i % 3), |i| i / 7, |i| if i < 40 { i } else { 1 << 30 }, |i| i * i, |_| 9];
        for n in [0usize, 1, 2, 31, 32, 33, 64, 65, 100, 1000] {
            for shape in shapes {
                let keys: Vec<u64> = (0..n as u64).map(shape).collect();
                let b = Buckets::new(n, |j| keys[j]);
                assert!(b.first.len() <= n.div_ceil(PER_BUCKET).max(1) + 1, "n {n}: {} buckets", b.first.len());
                let mut probes: Vec<u64> = keys.iter().flat_map(|&k| [k.saturating_sub(1), k, k + 1]).collect();
                probes.extend([0, u64::MAX, 1 << 31]);
                for x in probes {
                    let want = keys.partition_point(|&k| k <= x);
                    let (lo, hi) = b.range(x);
                    assert!(lo <= want && want <= hi && hi <= n, "n {n} x {x}: {want} not in {lo}..{hi}");
                    assert_eq!(b.count_at_most(x, |j| keys[j]), want, "n {n} x {x}");
                }
            }
        }
    }

    #[test]
    fn zigzag_round_trips() {
        for v in [0i64, 1, -1, 2, -2, i64::MAX, i64::MIN, 12345, -98765] {
            assert_eq!(unzigzag(zigzag(v)), v);
        }
    }

    #[test]
    fn ref_index_finds_every_ref_and_no_other() {
        // entries with runs across block boundaries, large gaps and distances
        let mut early = Vec::new();
        let mut e = 5u64;
        for i in 0..500u64 {
            e += [0, 0, 1, 3, 700, 0, 2][(i % 7) as usize];
            early.push((e, 1 + (i * 37) % 5000));
        }
        early.sort_unstable();
        let late = vec![(e + 10, 77), (3, 9), (e + 10, 78)];
        let idx = RefIndex::new(&early, late.clone());
        assert_eq!(idx.len(), early.len() + late.len());
        let head = |e: u64| 1_000_000 + e;
        let mut out = Vec::new();
        for t in 0..e + 20 {
            idx.of(t, || head(t), &mut out);
            let mut want: Vec<u64> = early.iter().filter(|r| r.0 == t).map(|r| head(t) - r.1).collect();
            let mut l: Vec<u64> = late.iter().filter(|r| r.0 == t).map(|r| r.1).collect();
            l.sort_unstable();
            want.extend(l);
            assert_eq!(out, want, "entry {t}");
        }
    }
}
