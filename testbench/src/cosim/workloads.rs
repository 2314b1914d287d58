//! What co-simulation runs on: every mesh of the corpus under every configuration, plain and after
//! 200 random compression-domain edits; the golden regression cases (traces/cases); random soak runs.
//! The same inputs the model's own acceptance runs use (tests/verify_meshes.rs, `cde regress`,
//! `cde soak`), so the RTL is held to the same streams.

use rtl_model::Config;
use std::path::{Path, PathBuf};
use sw::edit::{EditOptions, Session};

use crate::regress::{case_config, case_files, Case};
use crate::soak::random_edits;
use crate::stimulus::Stimulus;

/// One run: a stream, a configuration and a stimulus.
#[derive(Clone, Debug)]
pub struct Workload {
    /// What it is (`bun_zipper.ply.gz edited on small_frontier`).
    pub name: String,
    /// The configuration's name (a `traces/configs` file stem, or `random-<seed>`).
    pub config_name: String,
    pub config: Config,
    pub stream: Vec<u8>,
    pub stimulus: Stimulus,
}

/// The configurations `traces/configs/*.ron` (not its subdirectories), sorted by name.
pub fn configs(dir: &Path) -> Result<Vec<(String, Config)>, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut v = Vec::new();
    for p in rd.filter_map(|e| e.ok().map(|e| e.path())) {
        if p.extension().is_some_and(|x| x == "ron") {
            let text = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            let c = Config::from_ron(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            v.push((p.file_stem().unwrap_or_default().to_string_lossy().into_owned(), c));
        }
    }
    v.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(v)
}

/// The mesh at `path` under each configuration, in both format versions, plain and after 200 random
/// edits (version 2's include move-vertex's override records), with random
/// back-pressure and memory jitter (seeded by `seed`, the configuration and the variant). A
/// configuration whose RAM is shallower than the frontier gets the stream compressed for it (the
/// encoder's frontier limit set to its depth), as a user of that hardware would.
pub fn mesh_workloads(path: &Path, seed: u64, configs: &[(String, Config)]) -> Result<Vec<Workload>, String> {
    let mesh = sw::io::read_mesh_file(path).map_err(|e| format!("{}: {e}", path.display()))?.mesh;
    let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
    let mut v = Vec::new();
    for (ci, (cname, cfg)) in configs.iter().enumerate() {
        // Both format versions: version 2 with its own stimuli (version 1's are what they were).
        for version in [1u16, 2] {
            let s = seed * 16 + ci as u64;
            let (tag, stim) =
                if version == 1 { (String::new(), s * 2) } else { (" v2".to_string(), (s * 2) ^ 0x2000_0000) };
            let opts = sw::EncodeOptions {
                status_bits: true,
                max_frontier: cfg.frontier.depth as usize,
                format_version: version,
                window_bits: cfg.vertex_window_bits.min(12) as u8,
                ..Default::default()
            };
            let plain = sw::compress(&mesh, &sw::EncodeOptions { status_bits: false, ..opts.clone() })
                .map_err(|e| format!("{name}: {e}"))?;
            v.push(Workload {
                name: format!("{name} plain{tag} on {cname}"),
                config_name: cname.clone(),
                config: cfg.clone(),
                stream: plain.bytes,
                stimulus: Stimulus::random(stim),
            });
            let sb = sw::compress(&mesh, &opts).map_err(|e| format!("{name}: {e}"))?;
            let faces: Vec<[u32; 3]> = sw::decode_all(&sb.bytes).map_err(|e| format!("{name}: {e}"))?.mesh.triangles;
            if faces.is_empty() {
                continue;
            }
            let mut sess = Session::open(&sb.bytes, EditOptions::default()).map_err(|e| format!("{name}: {e}"))?;
            let n = random_edits(&mut sess, &faces, 200, s);
            v.push(Workload {
                name: format!("{name} after {n} edits{tag} on {cname}"),
                config_name: cname.clone(),
                config: cfg.clone(),
                stream: sess.bytes().to_vec(),
                stimulus: Stimulus::random(stim + 1),
            });
        }
    }
    Ok(v)
}

/// Every golden regression case (`cases_dir`, with its configurations in `configs_dir`).
pub fn case_workloads(cases_dir: &Path, configs_dir: &Path) -> Result<Vec<Workload>, String> {
    let mut v = Vec::new();
    for path in case_files(cases_dir).map_err(|e| e.to_string())? {
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let case = Case::parse(&path, &text).map_err(|e| e.to_string())?;
        let config = case_config(&case, configs_dir).map_err(|e| e.to_string())?;
        let stream = case.stream().map_err(|e| format!("{}: {e}", path.display()))?;
        v.push(Workload {
            name: path.file_name().unwrap_or_default().to_string_lossy().into_owned(),
            config_name: case.config.clone(),
            config,
            stream,
            stimulus: case.stimulus,
        });
    }
    Ok(v)
}

/// A soak run's workload (`soak::build_run`): a generated mesh, random edits, a random configuration
/// and stimulus.
pub fn soak_workload(seed: u64) -> Result<Workload, String> {
    let r = crate::soak::build_run(seed)?;
    Ok(Workload {
        name: format!("soak seed {seed} ({} {})", r.generator, r.size),
        config_name: format!("random-{seed}"),
        config: r.config,
        stream: r.stream,
        stimulus: r.stimulus,
    })
}

/// The repository's `traces/` directory.
pub fn traces_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces")
}
