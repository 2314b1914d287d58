//! The acceptance run of the testbench: the cycle model passes the scoreboard on every mesh in
//! ../shared/meshes, plain and after a random edit script of at least 200 primitives applied by the
//! compression-domain editor, under every hardware config in traces/configs, with random back-pressure
//! and memory jitter. A config whose RAM is shallower than a mesh's frontier gets the stream compressed
//! for it (the encoder's frontier limit set to the RAM depth), as a user of that hardware would. Both
//! format versions: version 2's edits include moved vertices (override records).

use std::path::Path;
use sw::edit::{EditOptions, Session};
use testbench::scoreboard::{verify, Golden, Stimulus};
use testbench::soak::random_edits;

#[test]
fn every_mesh_plain_and_edited_on_every_config_passes_the_scoreboard() {
    let Some(files) = sw::corpus::meshes_or_skip("every_mesh_plain_and_edited_on_every_config_passes_the_scoreboard")
    else {
        return;
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces/configs");
    let mut configs: Vec<(String, rtl_model::Config)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| {
            (
                p.file_stem().unwrap().to_string_lossy().into_owned(),
                rtl_model::Config::from_ron(&std::fs::read_to_string(&p).unwrap()).unwrap(),
            )
        })
        .collect();
    configs.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(configs.len() >= 4);
    let mut runs = 0;
    for (i, path) in files.iter().enumerate() {
        let mesh = sw::io::read_mesh_file(path).unwrap().mesh;
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        for ((ci, (cname, cfg)), version) in configs.iter().enumerate().flat_map(|c| [(c, 1u16), (c, 2)]) {
            let seed = (i * 16 + ci) as u64 + 1000 * version as u64;
            let opts = sw::EncodeOptions {
                status_bits: true,
                max_frontier: cfg.frontier.depth as usize,
                format_version: version,
                ..Default::default()
            };
            let plain = sw::compress(&mesh, &sw::EncodeOptions { status_bits: false, ..opts.clone() }).unwrap();
            let sb = sw::compress(&mesh, &opts).unwrap();
            let faces: Vec<[u32; 3]> = sw::decode_all(&sb.bytes).unwrap().mesh.triangles;
            let mut edited = None;
            if !faces.is_empty() {
                let mut s = Session::open(&sb.bytes, EditOptions::default()).unwrap();
                let n = random_edits(&mut s, &faces, 200, seed);
                assert!(n >= 200 || faces.len() < 50, "{name}: only {n} primitives applied");
                edited = Some(s.bytes().to_vec());
            }
            for (what, bytes) in [("plain", Some(plain.bytes)), ("edited", edited)] {
                let Some(bytes) = bytes else { continue };
                let g = Golden::decode(&bytes);
                let stim = Stimulus::random(seed * 2 + (what == "edited") as u64);
                let v = verify(cfg, &bytes, &g, &stim, false).unwrap();
                assert!(v.passed(), "{name} v{version} {what} on {cname} (stimulus {stim:?}): {}", v.mismatch.unwrap());
                runs += 1;
            }
        }
    }
    eprintln!("{runs} runs passed the scoreboard");
}
