//! The cycle model (rtl_model) against the golden decoder (sw), event by event: triangles in order,
//! suppressed (deleted) faces, and the vertex channel against the vertex array. On every real mesh, on
//! generated meshes, plain and with random status bits set, with the downstream always ready and with
//! seeded random back-pressure. Also: malformed streams end in the same command on both sides.

use rtl_model::{Config, Model, Triangle, VertexRecord};
use sw::generate::SplitMix64;
use sw::{EncodeOptions, Event, Header, Opcode};
use testbench::scoreboard::op_of;

/// What the golden decoder says a stream contains.
struct Golden {
    live: Vec<Triangle>,
    deleted: Vec<Triangle>,
    vertices: Vec<VertexRecord>,
    /// (command index, bit, opcode) of every face command, for setting status bits.
    faces: Vec<(u64, u64, Opcode)>,
}

fn golden(bytes: &[u8]) -> Golden {
    let mut d = sw::Decoder::new(bytes).expect("golden decoder accepts the stream");
    let mut g = Golden { live: Vec::new(), deleted: Vec::new(), vertices: Vec::new(), faces: Vec::new() };
    loop {
        match d.step().expect("golden decoder decodes the stream") {
            Event::Triangle { v, deleted, op, command, bit } => {
                let t = Triangle { v, op: op_of(op), command, deleted };
                if deleted {
                    g.deleted.push(t);
                } else {
                    g.live.push(t);
                }
                g.faces.push((command, bit, op));
            }
            Event::NullEdge { .. } => {}
            Event::Finished => break,
        }
    }
    let h = *d.header();
    if h.version >= 2 {
        // Version 2's records depend on the faces: the coded values, the overrides applied.
        let (mut values, overrides) = sw::decode::version2_values(bytes).expect("golden decoder decodes the stream");
        sw::positions::apply_overrides(&mut values, &overrides);
        for (i, v) in values.iter().enumerate() {
            let (q, colour) = sw::positions::record_of_values(v);
            g.vertices.push(VertexRecord { index: i as u32, q, colour: if h.colours() { colour } else { 0 } });
        }
        return g;
    }
    for i in 0..h.vertex_count {
        let (q, colour) = d.vertex_record(i).expect("record in range");
        g.vertices.push(VertexRecord { index: i, q, colour });
    }
    g
}

/// Runs the model; `p_ready` is the probability (in 1/256) that each downstream port is ready.
fn run_model(cfg: &Config, bytes: &[u8], p_ready: u64, seed: u64) -> rtl_model::RunResult {
    let mut m = Model::new(cfg, bytes).expect("valid config");
    let mut rng = SplitMix64(seed);
    if p_ready >= 256 {
        m.run(|_| (true, true), true)
    } else {
        m.run(|_| (rng.below(256) < p_ready, rng.below(256) < p_ready), true)
    }
}

#[track_caller]
fn check(name: &str, cfg: &Config, bytes: &[u8], g: &Golden, p_ready: u64, seed: u64) -> rtl_model::Perf {
    let r = run_model(cfg, bytes, p_ready, seed);
    assert!(r.done && r.error.is_none(), "{name}: model did not finish: {:?}", r.error);
    assert_eq!(r.triangles.len(), g.live.len(), "{name}: triangle count");
    if let Some(i) = (0..g.live.len()).find(|&i| r.triangles[i] != g.live[i]) {
        panic!("{name}: triangle {i} differs: model {:?}, golden {:?}", r.triangles[i], g.live[i]);
    }
    assert_eq!(r.suppressed, g.deleted, "{name}: suppressed faces");
    assert_eq!(r.vertices.len(), g.vertices.len(), "{name}: vertex records");
    if let Some(i) = (0..g.vertices.len()).find(|&i| r.vertices[i] != g.vertices[i]) {
        panic!("{name}: vertex record {i} differs: model {:?}, golden {:?}", r.vertices[i], g.vertices[i]);
    }
    assert_eq!(r.perf.commands, sw::Header::parse(bytes).unwrap().command_count as u64);
    r.perf
}

/// Sets the status bit of about `per_256`/256 of the face commands, then fixes the CRC.
fn set_random_status_bits(bytes: &mut [u8], g: &Golden, per_256: u64, seed: u64) -> usize {
    let h = Header::parse(bytes).unwrap();
    assert!(h.status_bits());
    let base = h.command_offset();
    let mut rng = SplitMix64(seed);
    let mut n = 0;
    for &(_, bit, op) in &g.faces {
        if rng.below(256) < per_256 {
            let b = bit + op.code_len() as u64;
            bytes[base + (b / 8) as usize] |= 0x80 >> (b % 8);
            n += 1;
        }
    }
    let len = bytes.len();
    let crc = crc32fast::hash(&bytes[..len - 4]);
    bytes[len - 4..].copy_from_slice(&crc.to_le_bytes());
    n
}

/// Plain, then status bits with random deletions; always-ready and back-pressured downstream.
fn check_mesh(name: &str, mesh: &sw::Mesh, cfg: &Config, seed: u64, backpressure: bool) {
    let plain = sw::compress(mesh, &EncodeOptions::default()).expect("compress");
    if Header::parse(&plain.bytes).unwrap().max_frontier > cfg.frontier.depth {
        eprintln!("{name}: skipped: frontier {} deeper than the RAM", plain.stats.max_frontier);
        return;
    }
    let g = golden(&plain.bytes);
    let perf = check(&format!("{name} plain"), cfg, &plain.bytes, &g, 256, 0);
    if backpressure {
        check(&format!("{name} plain, back-pressure"), cfg, &plain.bytes, &g, 160, seed);
    }
    let sb = sw::compress(mesh, &EncodeOptions { status_bits: true, ..Default::default() }).expect("compress");
    let mut bytes = sb.bytes.clone();
    let g0 = golden(&bytes);
    let n = set_random_status_bits(&mut bytes, &g0, 64, seed ^ 0x5eed);
    let g = golden(&bytes);
    assert_eq!(g.deleted.len(), n, "{name}: golden decoder sees the deleted faces");
    check(&format!("{name} status bits"), cfg, &bytes, &g, 256, 0);
    if backpressure {
        check(&format!("{name} status bits, back-pressure"), cfg, &bytes, &g, 128, seed + 1);
    }
    eprintln!(
        "{name}: {} commands, {} cycles, {:.3} commands/cycle, {} deleted",
        perf.commands,
        perf.cycles,
        perf.commands_per_cycle(),
        n
    );
}

#[test]
fn real_meshes_match_golden_decoder() {
    let Some(files) = sw::corpus::meshes_or_skip("real_meshes_match_golden_decoder") else {
        return;
    };
    let cfg = Config::default();
    for (i, f) in files.iter().enumerate() {
        let loaded = sw::io::read_mesh_file(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        check_mesh(&name, &loaded.mesh, &cfg, 1000 + i as u64, true);
    }
}

#[test]
fn generated_meshes_match_golden_decoder() {
    let cfg = Config::default();
    for (gi, gen) in sw::generate::GENERATORS.iter().enumerate() {
        for (si, size) in [3u32, 8, 21, 40].into_iter().enumerate() {
            let seed = (gi * 10 + si) as u64;
            let mesh = sw::generate::by_name(gen, size, seed).unwrap();
            if mesh.triangles.is_empty() {
                continue;
            }
            check_mesh(&format!("{gen} {size}"), &mesh, &cfg, seed, true);
        }
    }
}

/// Encoder options the default runs do not use: colours, coarse quantization, isolated vertices, a
/// frontier limit (forced NULLs), on every hardware variant.
#[test]
fn encoder_options_match_golden_decoder() {
    let mut mesh = sw::generate::by_name("torus_holes", 16, 5).unwrap();
    let n = mesh.positions.len();
    mesh.colors = Some((0..n).map(|i| [(i * 7) as u8, (i * 13) as u8, (i * 29) as u8]).collect());
    // Unreferenced vertices: kept as isolated records with keep_unreferenced.
    mesh.positions.push([9.0, 9.0, 9.0]);
    mesh.positions.push([-9.0, 9.0, 9.0]);
    if let Some(c) = mesh.colors.as_mut() {
        c.push([1, 2, 3]);
        c.push([4, 5, 6]);
    }
    let soup = sw::generate::by_name("soup", 50, 9).unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces/configs");
    for cfg_name in ["default.ron", "small_frontier.ron", "narrow_bus.ron"] {
        let cfg = Config::from_ron(&std::fs::read_to_string(dir.join(cfg_name)).unwrap()).unwrap();
        for (mi, m) in [&mesh, &soup].into_iter().enumerate() {
            for opts in [
                // Format version 1.
                EncodeOptions { quant_bits: 11, keep_unreferenced: true, format_version: 1, ..Default::default() },
                EncodeOptions {
                    quant_bits: 3,
                    status_bits: true,
                    keep_unreferenced: true,
                    format_version: 1,
                    ..Default::default()
                },
                EncodeOptions { max_frontier: 12, format_version: 1, ..Default::default() },
                EncodeOptions {
                    max_frontier: 5,
                    status_bits: true,
                    quant_bits: 1,
                    format_version: 1,
                    ..Default::default()
                },
                // Format version 2: predictions through a window of 2 vertices (most fall back), and
                // the default one with coarse quantization.
                EncodeOptions {
                    quant_bits: 11,
                    keep_unreferenced: true,
                    format_version: 2,
                    window_bits: 1,
                    ..Default::default()
                },
                EncodeOptions {
                    quant_bits: 3,
                    status_bits: true,
                    keep_unreferenced: true,
                    format_version: 2,
                    ..Default::default()
                },
                EncodeOptions {
                    max_frontier: 5,
                    status_bits: true,
                    format_version: 2,
                    window_bits: 3,
                    ..Default::default()
                },
            ] {
                let enc = sw::compress(m, &opts).expect("compress");
                let h = Header::parse(&enc.bytes).unwrap();
                if mi == 0 {
                    assert!(h.colours() && (h.isolated_vertices >= 2 || !opts.keep_unreferenced), "{h:?}");
                }
                let mut bytes = enc.bytes.clone();
                let mut g = golden(&bytes);
                if opts.status_bits {
                    set_random_status_bits(&mut bytes, &g, 90, mi as u64);
                    g = golden(&bytes);
                }
                let name = format!("mesh {mi} {opts:?} on {cfg_name}");
                check(&name, &cfg, &bytes, &g, 256, 0);
                check(&name, &cfg, &bytes, &g, 100, 3);
            }
        }
    }
}

#[test]
fn variant_configs_match_golden_decoder() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces/configs");
    let mesh = sw::generate::by_name("torus_holes", 30, 7).unwrap();
    let soup = sw::generate::by_name("soup", 60, 3).unwrap();
    for name in ["default.ron", "small_frontier.ron", "slow_memory.ron", "narrow_bus.ron"] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let cfg = Config::from_ron(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        check_mesh(&format!("torus_holes 30 on {name}"), &mesh, &cfg, 11, true);
        check_mesh(&format!("soup 60 on {name}"), &soup, &cfg, 12, true);
    }
}

/// Mutated streams (CRC fixed so the golden decoder reaches the commands): both decoders fail, or both
/// succeed with the same triangles; a failure happens at the same command.
#[test]
fn malformed_streams_fail_at_the_same_command() {
    let cfg = Config::default();
    let mut rng = SplitMix64(42);
    let meshes = [
        sw::generate::by_name("torus_holes", 12, 1).unwrap(),
        sw::generate::by_name("soup", 20, 2).unwrap(),
        sw::generate::by_name("grid", 10, 3).unwrap(),
    ];
    let mut agree_fail = 0;
    let mut vertex_first = 0;
    for mesh in &meshes {
        for (status_bits, format_version) in [(false, 1), (true, 1), (false, 2), (true, 2)] {
            let enc = sw::compress(mesh, &EncodeOptions { status_bits, format_version, ..Default::default() }).unwrap();
            let h = Header::parse(&enc.bytes).unwrap();
            let cmd0 = h.command_offset();
            let cmd_len = enc.bytes.len() - 4 - cmd0;
            for _ in 0..150 {
                let mut b = enc.bytes.clone();
                let flips = 1 + rng.below(3);
                for _ in 0..flips {
                    let bit = rng.below(cmd_len as u64 * 8);
                    b[cmd0 + (bit / 8) as usize] ^= 0x80 >> (bit % 8);
                }
                rtl_model::stream::fix_crc(&mut b);
                let gold = sw::decode_all(&b);
                let r = run_model(&cfg, &b, 256, 0);
                match (&gold, r.error) {
                    (Ok(d), None) => {
                        assert!(r.done);
                        let live: Vec<[u32; 3]> = d.faces.iter().filter(|f| !f.1).map(|f| f.0).collect();
                        let model: Vec<[u32; 3]> = r.triangles.iter().map(|t| t.v).collect();
                        assert_eq!(model, live);
                    }
                    // Version 2: a mutated command changes which vertices the faces introduce, so the
                    // vertex section may turn invalid (a value off the grid) before the command error;
                    // the model, decoding both at once, may then stop there first. The golden decoder
                    // rejects the stream too.
                    (Err(sw::StreamError::Command(e)), Some(me))
                        if format_version == 2
                            && me.code == rtl_model::ErrorCode::VertexInvalid
                            && me.command <= e.command =>
                    {
                        vertex_first += 1;
                    }
                    (Err(sw::StreamError::Format(sw::FormatError::BadVertex { .. })), Some(me))
                        if format_version == 2 && me.code == rtl_model::ErrorCode::VertexInvalid =>
                    {
                        vertex_first += 1;
                    }
                    (Err(sw::StreamError::Command(e)), Some(me)) => {
                        assert_eq!(me.command, e.command, "golden: {e}; model: {me}");
                        agree_fail += 1;
                    }
                    (Err(e), Some(me)) => {
                        panic!("golden fails outside the commands ({e}), model: {me}")
                    }
                    (Ok(_), Some(me)) => panic!("golden decodes, model fails: {me}"),
                    (Err(e), None) => panic!("golden fails ({e}), model decodes"),
                }
            }
        }
    }
    assert!(agree_fail > 200, "only {agree_fail} mutations failed at the same command");
    eprintln!("{agree_fail} failed at the same command, {vertex_first} in version 2's vertex section first");
}

/// Header mutations: the model rejects what the golden decoder rejects.
#[test]
fn hostile_headers_rejected_like_golden() {
    let cfg = Config::default();
    let mesh = sw::generate::by_name("torus", 6, 0).unwrap();
    for format_version in [1u16, 2] {
        hostile_headers_on(
            &cfg,
            &sw::compress(&mesh, &EncodeOptions { format_version, ..Default::default() }).unwrap(),
        );
    }
}

fn hostile_headers_on(cfg: &Config, enc: &sw::Encoded) {
    let head = if Header::parse(&enc.bytes).unwrap().version == 2 { 112 } else { 96 };
    let mut rng = SplitMix64(7);
    for i in 0..6 * head {
        let mut b = enc.bytes.clone();
        let byte = i % head;
        b[byte] ^= 1 << rng.below(8);
        if i % 3 == 0 {
            b[byte] = rng.below(256) as u8;
        }
        rtl_model::stream::fix_crc(&mut b);
        let gold = sw::Decoder::new(&b);
        let r = run_model(cfg, &b, 256, 0);
        match (gold, r.error) {
            (Err(_), Some(_)) => {}
            (Ok(_), None) => assert!(r.done),
            // The hardware's own limit: a version 2 window larger than its window RAM (check 16).
            (Ok(d), Some(me))
                if me.code == rtl_model::ErrorCode::HeaderInvalid
                    && me.detail == 16
                    && d.header().window_bits as u32 > cfg.vertex_window_bits => {}
            (Ok(_), Some(me)) => {
                // The golden decoder accepts the header but may fail on a command: then the model must
                // fail at the same command.
                match sw::decode_all(&b) {
                    Err(sw::StreamError::Command(e)) => {
                        assert_eq!(e.command, me.command, "byte {byte}: {e} / {me}")
                    }
                    // Version 2: or on the same vertex (vertex_bits or override_count mutated).
                    Err(sw::StreamError::Format(sw::FormatError::BadVertex { vertex, .. }))
                        if me.code == rtl_model::ErrorCode::VertexInvalid =>
                    {
                        assert_eq!(vertex as u64, me.detail, "byte {byte}: {me}")
                    }
                    other => panic!("byte {byte}: golden {:?}, model {me}", other.err()),
                }
            }
            (Err(e), None) => panic!("byte {byte}: golden rejects ({e}), model decodes"),
        }
    }
}

/// Hand-built streams at the corners of docs/format.md (see docs/rtl.md section 10): both decoders agree
/// on whether they decode and, if they do, on the triangles; if not, on the failing command.
#[test]
fn format_corner_cases_agree() {
    use rtl_model::stream::{build, Spec, C};
    let cfg = Config::default();
    let cases: Vec<(&str, u32, Vec<C>)> = vec![
        // CLOSE_RIGHT whose F[1] edge is dead: [3 2* 1 4 0 5] -> (3, 2, 1).
        ("close_right_dead_f1", 6, {
            let mut c = vec![C::start(), C::new(), C::Null, C::new(), C::new(), C::cr()];
            c.extend(std::iter::repeat_n(C::Null, 5));
            c.push(C::End);
            c
        }),
        ("null_outside_component", 3, vec![C::start(), C::Null, C::Null, C::Null, C::Null, C::End]),
        ("close_both_n4", 4, vec![C::start(), C::new(), C::cb(), C::End]),
        ("start_two_sided", 3, vec![C::start(), C::cb(), C::End]),
        ("ref_tail_n3", 3, vec![C::start(), C::rf(-1), C::End]),
        ("end_with_live_edge", 3, vec![C::start(), C::End]),
        ("empty_stream_end_only", 0, vec![C::End]),
    ];
    for (name, vc, cmds) in cases {
        let s = build(&Spec::plain(vc), &cmds);
        let gold = sw::decode_all(&s);
        let r = run_model(&cfg, &s, 256, 0);
        match (&gold, r.error) {
            (Ok(d), None) => {
                let live: Vec<[u32; 3]> = d.faces.iter().map(|f| f.0).collect();
                let model: Vec<[u32; 3]> = r.triangles.iter().map(|t| t.v).collect();
                assert_eq!(model, live, "{name}");
            }
            (Err(sw::StreamError::Command(e)), Some(me)) => assert_eq!(e.command, me.command, "{name}: {e} / {me}"),
            (g, m) => panic!("{name}: golden {:?}, model {:?}", g.as_ref().err(), m),
        }
        eprintln!(
            "{name}: golden {}",
            match &gold {
                Ok(_) => "ok".to_string(),
                Err(e) => e.to_string(),
            }
        );
    }
}
