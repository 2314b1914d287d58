//! `cde vectors`: the files an external HDL testbench reads, checked by reading them back in Rust and by
//! running the Verilog snippet of docs/vectors.md under Icarus Verilog (required under CI=true; skipped
//! with a printed reason elsewhere when iverilog is missing).

use std::path::Path;
use std::process::Command;

const CDE: &str = env!("CARGO_BIN_EXE_cde");

fn hex_words(text: &str) -> Vec<u128> {
    text.lines()
        .filter(|l| !l.starts_with("//") && !l.trim().is_empty())
        .map(|l| u128::from_str_radix(l.trim(), 16).unwrap())
        .collect()
}

#[test]
fn vectors_read_back_and_run_under_icarus() {
    vectors_on(1);
}

#[test]
fn vectors_of_a_version2_stream_read_back_and_run_under_icarus() {
    vectors_on(2);
}

fn vectors_on(version: u16) {
    let dir = std::env::temp_dir().join(format!("cde-vectors-{}-v{version}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // An edited stream: status bits, deleted faces, an appended face (and in version 2 two override
    // records).
    let mesh = sw::generate::torus_with_holes(24, 12, 3, 2);
    let enc =
        sw::compress(&mesh, &sw::EncodeOptions { status_bits: true, format_version: version, ..Default::default() })
            .unwrap();
    let mut s = sw::edit::Session::open(&enc.bytes, Default::default()).unwrap();
    let script = if version == 1 {
        "[ DeleteVertex(v: 10), DeleteVertex(v: 30), AddFace(v0: 1, v1: 50, v2: 90) ]"
    } else {
        "[ DeleteVertex(v: 10), MoveVertex(v: 40, to: (0.5, 0.25, 0.125)), AddFace(v0: 1, v1: 50, v2: 90), MoveVertex(v: 7, to: (0.0, 0.0, 0.0)) ]"
    };
    let ops = sw::edit::script::parse_script(script).unwrap();
    s.apply_script(&ops).unwrap();
    let bft = dir.join("e.bft");
    std::fs::write(&bft, s.bytes()).unwrap();
    let out = dir.join("vec");
    let o = Command::new(CDE).args(["vectors"]).arg(&bft).arg("-o").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // Read back: the stream, the golden outputs, the model's cycles.
    let read = |n: &str| std::fs::read_to_string(out.join(n)).unwrap();
    let stream: Vec<u8> = hex_words(&read("stream.hex")).into_iter().map(|b| b as u8).collect();
    assert_eq!(stream, s.bytes());
    let d = sw::decode_all(&stream).unwrap();
    let tris: Vec<[u32; 3]> =
        hex_words(&read("triangles.hex")).into_iter().map(|w| [(w >> 64) as u32, (w >> 32) as u32, w as u32]).collect();
    assert_eq!(tris, d.mesh.triangles);
    let suppressed = hex_words(&read("suppressed.hex")).len() as u64;
    assert_eq!(suppressed, d.stats.deleted);
    let counts = hex_words(&read("counts.hex"));
    let cycles = rtl_model::simulate(&rtl_model::Config::default(), &stream, false).unwrap().perf.cycles;
    assert_eq!(
        counts[..6],
        [
            stream.len() as u128,
            tris.len() as u128,
            suppressed as u128,
            d.mesh.positions.len() as u128,
            counts[4],
            cycles as u128
        ]
    );

    // The Verilog snippet.
    let have = Command::new("iverilog").arg("-V").output().is_ok();
    if !have {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "iverilog is missing under CI=true (.ci/run installs it)"
        );
        eprintln!("skipping the Icarus Verilog run: iverilog not installed");
        return;
    }
    let v = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hdl/read_vectors.v");
    let c = Command::new("iverilog").arg("-o").arg(out.join("tb")).arg(&v).output().unwrap();
    assert!(c.status.success(), "iverilog: {}", String::from_utf8_lossy(&c.stderr));
    let r = Command::new("vvp").arg("tb").current_dir(&out).output().unwrap();
    let text = String::from_utf8_lossy(&r.stdout).into_owned();
    assert!(r.status.success(), "vvp: {text} {}", String::from_utf8_lossy(&r.stderr));
    let byte_sum = stream.iter().fold(0u32, |a, &b| a.wrapping_add(b as u32));
    let tri_sum = tris.iter().flatten().fold(0u32, |a, &v| a.wrapping_add(v));
    let h = sw::Header::parse(&stream).unwrap();
    let vert_sum = if version == 1 {
        // Straight from the vertex array's records.
        let varray = &stream[h.vertex_array_offset()..h.command_offset()];
        (0..h.vertex_count).fold(0u32, |a, i| {
            let (q, _) = sw::decode::read_vertex_record(&h, varray, i).unwrap();
            a.wrapping_add(q[0]).wrapping_add(q[1]).wrapping_add(q[2])
        })
    } else {
        // The vertex section's values with the override records applied.
        let (mut values, overrides) = sw::decode::version2_values(&stream).unwrap();
        assert_eq!(overrides.len(), 2);
        sw::positions::apply_overrides(&mut values, &overrides);
        values.iter().fold(0u32, |a, v| a.wrapping_add(v[0]).wrapping_add(v[1]).wrapping_add(v[2]))
    };
    assert!(text.contains("magic CDEB"), "{text}");
    assert!(
        text.contains(&format!("bytes {} triangles {} suppressed {suppressed}", stream.len(), tris.len())),
        "{text}"
    );
    assert!(text.contains(&format!("cycles {cycles}")), "{text}");
    assert!(
        text.contains(&format!("sums {byte_sum} {tri_sum} {vert_sum}")),
        "{text} / want sums {byte_sum} {tri_sum} {vert_sum}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
