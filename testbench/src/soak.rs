//! Soak runs: random meshes x random edit scripts x random hardware configs x random back-pressure,
//! each scored against the golden decoder. One seed gives one run, so a failure replays from its seed.

use crate::golden::Golden;
use crate::scoreboard::{verify, Verdict};
use crate::stimulus::{random_config, Stimulus};
use rtl_model::Config;
use sw::edit::{EditOp, EditOptions, Session};
use sw::generate::SplitMix64;

/// What one soak run used.
#[derive(Clone, Debug)]
pub struct SoakRun {
    pub seed: u64,
    pub generator: &'static str,
    pub size: u32,
    pub status_bits: bool,
    /// The stream's format version (1 or 2).
    pub format_version: u16,
    /// The edits the editor applied (ops that failed, e.g. on a vertex already without faces, are
    /// dropped: a failed op changes nothing).
    pub edits: Vec<EditOp>,
    pub config: Config,
    pub stimulus: Stimulus,
    pub stream: Vec<u8>,
}

/// Builds the run for `seed`: a generated mesh, compressed, edited with random primitives (when the
/// stream has status bits), a random config deep enough for its frontier and random back-pressure.
pub fn build_run(seed: u64) -> Result<SoakRun, String> {
    let mut r = SplitMix64(seed);
    let gens = sw::generate::GENERATORS;
    let generator = gens[r.below(gens.len() as u64) as usize];
    let size = 2 + r.below(23) as u32;
    let mesh = sw::generate::by_name(generator, size, r.next_u64()).ok_or("unknown generator")?;
    let status_bits = r.below(4) != 0;
    // Format version 2 in half of the runs, with a random prediction window, from an RNG of its own
    // (the runs that stay in version 1 are what they were for their seed).
    let mut rv = SplitMix64(seed ^ 0x5eed_0002);
    let format_version = if rv.below(2) == 0 { 2 } else { 1 };
    let window_bits = 1 + rv.below(12) as u8;
    let enc =
        sw::compress(&mesh, &sw::EncodeOptions { status_bits, format_version, window_bits, ..Default::default() })
            .map_err(|e| e.to_string())?;
    let mut stream = enc.bytes;
    let mut edits = Vec::new();
    if status_bits && !mesh.triangles.is_empty() {
        let mut s = Session::open(&stream, EditOptions { recompress_threshold: None, ..Default::default() })
            .map_err(|e| e.to_string())?;
        let n = s.vertex_count();
        let h = *s.header();
        let faces: Vec<[u32; 3]> =
            sw::decode_all(&stream).map_err(|e| e.to_string())?.faces.iter().map(|f| f.0).collect();
        let ops = if faces.is_empty() { 0 } else { r.below(24) };
        for _ in 0..ops {
            let v = r.below(n as u64) as u32;
            let f = faces[r.below(faces.len() as u64) as usize];
            let op = match r.below(6) {
                0 | 1 => EditOp::DeleteVertex { v },
                2 => EditOp::DeleteFace { v0: f[0], v1: f[1], v2: f[2] },
                3 => EditOp::DeleteEdge { v0: f[0], v1: f[1] },
                4 => {
                    let (a, b) = (r.below(n as u64) as u32, r.below(n as u64) as u32);
                    EditOp::AddFace { v0: v, v1: a, v2: b }
                }
                _ => {
                    let t = |i: usize, r: &mut SplitMix64| {
                        h.bbox_min[i] + (h.bbox_max[i] - h.bbox_min[i]) * (r.below(1025) as f64 / 1024.0)
                    };
                    let to = (t(0, &mut r), t(1, &mut r), t(2, &mut r));
                    EditOp::MoveVertex { v, to }
                }
            };
            if s.apply(&op).is_ok() {
                edits.push(op);
            }
        }
        if r.below(4) == 0 && s.can_undo() {
            s.undo().map_err(|e| e.to_string())?;
            edits.pop();
        }
        stream = s.bytes().to_vec();
    }
    let depth = sw::Header::parse(&stream).map_err(|e| e.to_string())?.max_frontier;
    let mut config = random_config(r.next_u64(), depth.max(3));
    // The window RAM: at least the stream's window, in a fifth of the runs exactly it.
    config.vertex_window_bits = window_bits as u32 + rv.below(5) as u32;
    let stimulus = if r.below(4) == 0 {
        Stimulus { seed: r.next_u64(), ..Stimulus::ALWAYS_READY }
    } else {
        Stimulus::random(r.next_u64())
    };
    Ok(SoakRun { seed, generator, size, status_bits, format_version, edits, config, stimulus, stream })
}

/// Builds and scores the run for `seed`.
pub fn soak_one(seed: u64) -> Result<(SoakRun, Verdict), String> {
    let run = build_run(seed)?;
    let g = Golden::decode(&run.stream);
    let v = verify(&run.config, &run.stream, &g, &run.stimulus, false).map_err(|e| e.to_string())?;
    Ok((run, v))
}

/// Applies random primitives until `n` have succeeded (a failing one changes nothing).
pub fn random_edits(s: &mut Session, faces: &[[u32; 3]], n: usize, seed: u64) -> usize {
    let mut r = SplitMix64(seed);
    let nv = s.vertex_count() as u64;
    let h = *s.header();
    let (mut done, mut tries) = (0, 0);
    while done < n && tries < 20 * n {
        tries += 1;
        let f = faces[r.below(faces.len() as u64) as usize];
        let v = r.below(nv) as u32;
        let op = match r.below(8) {
            0..=2 => EditOp::DeleteVertex { v },
            3 | 4 => EditOp::DeleteFace { v0: f[0], v1: f[1], v2: f[2] },
            5 => EditOp::DeleteEdge { v0: f[1], v1: f[2] },
            6 => EditOp::AddFace { v0: f[0], v1: f[2], v2: v },
            _ => {
                let t = |i: usize, r: &mut SplitMix64| h.bbox_min[i] + (h.bbox_max[i] - h.bbox_min[i]) * r.unit();
                EditOp::MoveVertex { v, to: (t(0, &mut r), t(1, &mut r), t(2, &mut r)) }
            }
        };
        if s.apply(&op).is_ok() {
            done += 1;
        }
    }
    done
}
