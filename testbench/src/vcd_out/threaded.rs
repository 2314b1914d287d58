//! The model on one thread, its waveform writers on another: [`run_with_sink_threaded`].
//!
//! A traced run of every probe is bound by one core: the model and its sampling take about a third
//! of it, comparing and formatting the samples the rest. Here the run loop hands each sampled cycle's
//! values (and each run of unsampled cycles) over in chunks, and a second thread replays them into
//! the sink in the same order, so that the sink sees exactly the calls it would see on this thread.

use rtl_model::{Config, Inputs, Model, RunResult};

use crate::output::{chunk_pipe, ChunkPipe};

use super::run::{drive, Recorded, RunOptions, WaveSink};
use super::{VcdError, VcdOptions};

/// Words per chunk handed over (about 1 MB) and how many chunks may wait.
const CHUNK_WORDS: usize = 1 << 17;
const CHUNKS_WAITING: usize = 3;

/// Record tags in a chunk: a whole sample (`SAMPLE, cycle, values...`), a sample as its changes from
/// the previous one (`CHANGES, cycle, the changed-signal bit set's words, the changed values...`), or
/// a run of unsampled cycles (`SKIP, first, last`).
const SAMPLE: u64 = 0;
const CHANGES: u64 = 1;
const SKIP: u64 = 2;

/// The run loop's side: a [`WaveSink`] that records the calls and hands them to the sink's thread.
struct Forward<'a> {
    window: &'a VcdOptions,
    /// Values per sample (the signal count).
    n: usize,
    buf: Vec<u64>,
    /// The previous sample (after the first) and the bit set of what changed from it.
    prev: Option<Vec<u64>>,
    mask: Vec<u64>,
    /// Unsampled cycles not yet recorded: `first..=last`.
    skipped: Option<(u64, u64)>,
    pipe: ChunkPipe<u64>,
}

/// What the run loop sees once the sink's thread has stopped (its own error is returned instead).
fn stopped() -> VcdError {
    VcdError::Io(std::io::Error::other("the waveform thread stopped"))
}

impl Forward<'_> {
    fn hand_over(&mut self) -> Result<(), VcdError> {
        if self.pipe.send(&mut self.buf) {
            Ok(())
        } else {
            Err(stopped())
        }
    }

    /// Records the pending run of unsampled cycles.
    fn flush_skipped(&mut self) {
        if let Some((a, b)) = self.skipped.take() {
            self.buf.extend_from_slice(&[SKIP, a, b]);
        }
    }

    /// Hands over everything recorded.
    fn flush(&mut self) -> Result<(), VcdError> {
        self.flush_skipped();
        if self.buf.is_empty() {
            return Ok(());
        }
        self.hand_over()
    }
}

impl WaveSink for Forward<'_> {
    fn wants(&self, c: u64) -> bool {
        self.window.in_window(c)
    }
    fn skip(&mut self, c: u64) -> Result<(), VcdError> {
        match &mut self.skipped {
            Some((_, last)) if last.checked_add(1) == Some(c) => *last = c,
            _ => {
                self.flush_skipped();
                self.skipped = Some((c, c));
            }
        }
        Ok(())
    }
    fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError> {
        if values.len() != self.n {
            return Err(VcdError::SampleLength { cycle: c, expected: self.n, got: values.len() });
        }
        self.flush_skipped();
        // After the first, a sample goes as its changes: about half the words, and the sink's
        // thread (the busier one) need not compare.
        match &mut self.prev {
            Some(prev) => {
                super::writer::changed_signals(&mut self.mask, values, prev);
                self.buf.extend_from_slice(&[CHANGES, c]);
                self.buf.extend_from_slice(&self.mask);
                for (k, &word) in self.mask.iter().enumerate() {
                    let mut bits = word;
                    while bits != 0 {
                        let i = k * 64 + bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        self.buf.push(values[i]);
                    }
                }
                prev.copy_from_slice(values);
            }
            None => {
                self.buf.extend_from_slice(&[SAMPLE, c]);
                self.buf.extend_from_slice(values);
                self.prev = Some(values.to_vec());
            }
        }
        if self.buf.len() + self.n + self.mask.len() + 5 > CHUNK_WORDS {
            self.hand_over()?;
        }
        Ok(true)
    }
}

/// Replays one chunk's records into `sink`; `row` holds the previous sample (the changes apply to it).
fn replay<S: WaveSink>(sink: &mut S, chunk: &[u64], row: &mut [u64]) -> Result<(), VcdError> {
    let n = row.len();
    let words = n.div_ceil(64);
    let mut at = 0;
    while at < chunk.len() {
        match chunk[at] {
            SAMPLE => {
                row.copy_from_slice(&chunk[at + 2..at + 2 + n]);
                sink.sample(chunk[at + 1], row)?;
                at += 2 + n;
            }
            CHANGES => {
                let mask = &chunk[at + 2..at + 2 + words];
                let mut v = at + 2 + words;
                for (k, &word) in mask.iter().enumerate() {
                    let mut bits = word;
                    while bits != 0 {
                        row[k * 64 + bits.trailing_zeros() as usize] = chunk[v];
                        bits &= bits - 1;
                        v += 1;
                    }
                }
                sink.sample_changed(chunk[at + 1], row, mask)?;
                at = v;
            }
            _ => {
                for c in chunk[at + 1]..=chunk[at + 2] {
                    sink.skip(c)?;
                }
                at += 3;
            }
        }
    }
    Ok(())
}

/// [`super::run_with_sink`] with `sink` on a second thread: a model with configuration `cfg` runs
/// `stream` here, and every cycle of `opts.vcd`'s window is probed and its values handed to the sink
/// (the others as skipped cycles), in order; the sink must be made with the same window. Returns the
/// model's result, the recorded samples and the sink (to finish it), or the first error, the sink's
/// own when it failed (the run then stops within a chunk).
pub fn run_with_sink_threaded<S: WaveSink + Send, I: Into<Inputs>>(
    cfg: &Config,
    stream: &[u8],
    ready: impl FnMut(u64) -> I,
    opts: &RunOptions,
    sink: S,
) -> Result<(RunResult, Recorded, S), VcdError> {
    let mut m = Model::new(cfg, stream)?;
    let n = rtl_model::signals().len();
    std::thread::scope(|scope| {
        let (pipe, source) = chunk_pipe(CHUNK_WORDS, CHUNKS_WAITING);
        let consumer = scope.spawn(move || -> Result<S, VcdError> {
            let mut sink = sink;
            let mut row = vec![0; n];
            for chunk in source.chunks.iter() {
                replay(&mut sink, &chunk, &mut row)?;
                source.give_back(chunk);
            }
            Ok(sink)
        });
        let mut fwd = Forward {
            window: &opts.vcd,
            n,
            buf: pipe.fresh(),
            prev: None,
            mask: vec![0; n.div_ceil(64)],
            skipped: None,
            pipe,
        };
        let run = drive(&mut m, ready, opts, &mut fwd);
        let handed = fwd.flush();
        drop(fwd);
        let sink = consumer.join().unwrap_or_else(|p| std::panic::resume_unwind(p))?;
        let (result, recorded) = run?;
        handed?;
        Ok((result, recorded, sink))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vcd_out::{run_with_sink, VcdWriter};

    /// A sink that logs every call, failing at a given cycle.
    #[derive(Default)]
    struct Log {
        calls: Vec<(bool, u64, u64)>,
        fail_at: Option<u64>,
        window: VcdOptions,
    }
    impl WaveSink for Log {
        fn wants(&self, c: u64) -> bool {
            self.window.in_window(c)
        }
        fn skip(&mut self, c: u64) -> Result<(), VcdError> {
            self.calls.push((false, c, 0));
            Ok(())
        }
        fn sample(&mut self, c: u64, values: &[u64]) -> Result<bool, VcdError> {
            if self.fail_at == Some(c) {
                return Err(VcdError::TimeOverflow(c));
            }
            self.calls.push((true, c, values.iter().fold(0u64, |a, &v| a.wrapping_mul(31).wrapping_add(v))));
            Ok(true)
        }
    }

    fn stream() -> Vec<u8> {
        rtl_model::stream::synthetic_tetrahedra(3_000)
    }

    /// The sink on its own thread sees the same calls, with the same values, as on the run's thread:
    /// a whole run (several chunks) and a window inside it (runs of skipped cycles around it).
    #[test]
    fn the_threaded_sink_sees_the_same_calls() {
        let bytes = stream();
        let cfg = Config::default();
        for window in [None, Some((1_000, 1_500))] {
            let vo = VcdOptions { window, ..VcdOptions::default() };
            let opts = RunOptions { vcd: vo.clone(), ..RunOptions::default() };
            let mut here = Log { window: vo.clone(), ..Log::default() };
            let (r1, _) = run_with_sink(&cfg, &bytes, |_| (true, true), &opts, &mut here).unwrap();
            let there = Log { window: vo.clone(), ..Log::default() };
            let (r2, _, there) = run_with_sink_threaded(&cfg, &bytes, |_| (true, true), &opts, there).unwrap();
            assert!(r1.done && r2.done);
            assert_eq!(r1.perf, r2.perf);
            assert!(here.calls.len() as u64 == r1.perf.cycles && here.calls.len() > 2 * CHUNK_WORDS / 117);
            assert_eq!(here.calls, there.calls, "window {window:?}");
        }
    }

    /// The sink's error is the run's, and the run stops soon after it.
    #[test]
    fn the_sinks_error_reaches_the_caller() {
        let bytes = stream();
        let vo = VcdOptions::default();
        let opts = RunOptions { vcd: vo.clone(), ..RunOptions::default() };
        let log = Log { fail_at: Some(500), window: vo.clone(), ..Log::default() };
        let got = run_with_sink_threaded(&Config::default(), &bytes, |_| (true, true), &opts, log);
        assert!(matches!(got, Err(VcdError::TimeOverflow(500))), "{:?}", got.err());
    }

    /// A VCD written from the sink's thread is byte for byte the one written on the run's thread.
    #[test]
    fn a_threaded_vcd_is_the_same_file() {
        let bytes = stream();
        let cfg = Config::default();
        let sigs = rtl_model::signals();
        for window in [None, Some((700, 2_100))] {
            let vo = VcdOptions { window, ..VcdOptions::default() };
            let opts = RunOptions { vcd: vo.clone(), ..RunOptions::default() };
            let mut a = Vec::new();
            let mut w = VcdWriter::new(&mut a, sigs, &vo).unwrap();
            run_with_sink(&cfg, &bytes, |_| (true, true), &opts, &mut w).unwrap();
            w.finish().unwrap();
            let mut b = Vec::new();
            let w = VcdWriter::new(&mut b, sigs, &vo).unwrap();
            let (_, _, w) = run_with_sink_threaded(&cfg, &bytes, |_| (true, true), &opts, w).unwrap();
            w.finish().unwrap();
            assert!(a.len() > 100_000);
            assert!(a == b, "window {window:?}");
        }
    }
}
