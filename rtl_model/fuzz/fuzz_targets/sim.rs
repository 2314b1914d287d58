//! Fuzz target for the cycle model: any input must end in `done` or the error register, never a panic
//! or an endless run. Run: `cd rtl_model/fuzz && cargo +nightly fuzz run sim -- -max_total_time=600`.
//!
//! Byte 0 picks the hardware (bits 0..=1: default, a minimal part, a narrow slow bus, small windows) and
//! the mode (bits 2..=3):
//!  0. the rest is the whole stream;
//!  1. the rest is a command-stream body behind a valid header (vertex count from byte 1, status bits
//!     from byte 2) with a correct CRC, so the decoder gets past the integrity and length checks;
//!  2. each further byte is one structured command (opcode, status bit, REF offsets and kills, OLD ids,
//!     START corners), encoded behind such a header: streams deep in the frontier semantics.

#![no_main]

use libfuzzer_sys::fuzz_target;
use rtl_model::config::{Config, FrontierConfig, MemConfig};
use rtl_model::stream::{build, encode_commands, fix_crc, RefForm, Spec, C};
use rtl_model::Model;

fn config(sel: u8) -> Config {
    let d = Config::default();
    match sel & 3 {
        0 => d,
        1 => Config {
            mem: MemConfig { word_bytes: 1, read_latency: 1, max_outstanding: 1 },
            cmd_fifo_words: 2,
            vtx_fifo_words: 2,
            cmd_queue: 2,
            frontier: FrontierConfig { depth: 16, head_window: 4, tail_buffer: 6, tail_keep: 1, max_skip: 1 },
            out_fifo: 2,
            vtx_out_fifo: 2,
            watchdog_idle_cycles: 1024,
            ..d
        },
        2 => Config { mem: MemConfig { word_bytes: 2, read_latency: 7, max_outstanding: 3 }, ..d },
        _ => Config {
            frontier: FrontierConfig { depth: 64, head_window: 5, tail_buffer: 7, tail_keep: 2, max_skip: 2 },
            cmd_queue: 3,
            ..d
        },
    }
}

fn spec(vc: u32, status: bool) -> Spec {
    let mut s = Spec::plain(vc);
    s.status_bits = status;
    s
}

/// A stream with `body` as its command bits, header counts loose but consistent, CRC correct.
fn behind_header(vc: u32, status: bool, body: &[u8], cut: u32) -> Vec<u8> {
    let mut s = build(&spec(vc, status), &[]);
    let n = s.len();
    s.truncate(n - 4);
    s.extend_from_slice(body);
    let bits = (body.len() as u64 * 8).saturating_sub(cut as u64 % 8).max(if body.is_empty() { 0 } else { 1 });
    s[88..96].copy_from_slice(&bits.to_le_bytes());
    let cmds = bits.min(u32::MAX as u64) as u32;
    s[72..76].copy_from_slice(&cmds.to_le_bytes());
    s[68..72].copy_from_slice(&(cmds / 2).to_le_bytes());
    s[76..80].copy_from_slice(&(cmds / 8).to_le_bytes());
    s[80..84].copy_from_slice(&cmds.saturating_add(3).min(60).to_le_bytes());
    s.extend_from_slice(&[0; 4]);
    fix_crc(&mut s);
    s
}

fn structured(bytes: &[u8], vc: u32) -> Vec<C> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        let x = *bytes.get(i + 1).unwrap_or(&0);
        let st = b & 0x80 != 0;
        let c = match b & 0x0f {
            0..=4 => C::New { st },
            5 | 6 => C::CloseRight { st },
            7 | 8 => C::CloseLeft { st },
            9 => {
                i += 1;
                let d = (x as i8) as i64;
                C::Ref {
                    d,
                    kr: b & 0x10 != 0,
                    kl: b & 0x20 != 0,
                    st,
                    form: if b & 0x40 != 0 { RefForm::General } else { RefForm::Auto },
                }
            }
            10 | 11 => C::Null,
            12 => {
                i += 1;
                C::Old { id: x as u32 % vc.max(1), st }
            }
            13 => C::CloseBoth { st },
            14 => {
                i += 1;
                let corner = |k: u8| if x & (1 << k) != 0 { Some((x >> 4) as u32 + k as u32) } else { None };
                C::Start { corners: [corner(0), corner(1), corner(2)], st }
            }
            _ => C::End,
        };
        out.push(c);
        i += 1;
    }
    out
}

fuzz_target!(|data: &[u8]| {
    if data.is_empty() {
        return;
    }
    let cfg = config(data[0]);
    let rest = &data[1..];
    let stream = match (data[0] >> 2) & 3 {
        0 => rest.to_vec(),
        1 if rest.len() >= 2 => behind_header(rest[0] as u32, rest[1] & 1 != 0, &rest[2..], rest[1] as u32 >> 1),
        2 | 3 if rest.len() >= 2 => {
            let vc = rest[0] as u32 % 64 + 3;
            let sp = spec(vc, rest[1] & 1 != 0);
            let mut cmds = vec![C::start()];
            cmds.extend(structured(&rest[2..], vc));
            if rest[1] & 2 != 0 {
                cmds.push(C::End);
            }
            let body = encode_commands(&sp, &cmds);
            let mut s = build(&sp, &cmds);
            // Counts from the builder; optionally drop a byte of the body (and fix the length).
            if rest[1] & 4 != 0 && !body.bytes.is_empty() {
                let n = s.len();
                s.remove(n - 5);
                let bits = (body.bytes.len() as u64 - 1) * 8;
                s[88..96].copy_from_slice(&bits.to_le_bytes());
                fix_crc(&mut s);
            }
            s
        }
        _ => rest.to_vec(),
    };
    let mut m = Model::new(&cfg, &stream).expect("valid config");
    let ready_bits = data.get(1).copied().unwrap_or(0xff) | 1;
    let r = m.run(
        |c| {
            let b = (ready_bits >> (c.0 % 8)) & 1 != 0;
            (b, true)
        },
        false,
    );
    assert!(r.done != r.error.is_some(), "done xor error");
    if let Some(e) = r.error {
        assert!(e.cycle.0 < r.perf.cycles + 1);
        // The downstream is ready at least one cycle in eight: a watchdog error would be a model bug.
        assert!(e.code != rtl_model::ErrorCode::Watchdog, "{e}");
    }
    assert_eq!(r.perf.cycles, r.perf.commands + r.perf.stalls());
});
