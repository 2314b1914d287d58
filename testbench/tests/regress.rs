//! The golden regression suite (traces/cases): every case replays exactly as blessed, the scoreboard
//! passes on each, and together they hit every functional coverage bin.

use std::path::Path;
use testbench::coverage::Coverage;
use testbench::regress::{case_files, diff, run_case, Case};

fn traces() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces")
}

#[test]
fn regression_cases_replay_as_blessed_and_cover_every_bin() {
    let dir = traces().join("cases");
    let files = case_files(&dir).unwrap();
    assert!(files.len() >= 15, "only {} cases", files.len());
    let mut total = Coverage::default();
    let mut problems = Vec::new();
    for path in &files {
        let case = Case::parse(path, &std::fs::read_to_string(path).unwrap()).unwrap();
        let out = run_case(path, &case, &traces().join("configs")).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        eprintln!("{name}: {} / {} / {} triangles / {} cycles", out.got.scoreboard, out.got.outcome, out.got.triangles, out.got.cycles);
        if out.got.scoreboard != "pass" {
            problems.push(format!("{name}: scoreboard: {}", out.got.scoreboard));
        }
        match &case.expect {
            None => problems.push(format!("{name}: not blessed")),
            Some(want) => problems.extend(diff(want, &out.got).into_iter().map(|d| format!("{name}: {d}"))),
        }
        total.merge(&out.verdict.coverage);
    }
    let missing = total.missing();
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(missing.is_empty(), "coverage bins the suite does not hit: {missing:?}\n{}", total.table());
}

#[test]
fn a_case_file_round_trips_through_ron() {
    let dir = traces().join("cases");
    for path in case_files(&dir).unwrap() {
        let text = std::fs::read_to_string(&path).unwrap();
        let case = Case::parse(&path, &text).unwrap();
        assert_eq!(Case::parse(&path, &case.to_ron()).unwrap(), case, "{}", path.display());
    }
}

#[test]
fn unknown_fields_in_a_case_are_errors() {
    let bad = "(about: \"x\", source: Mesh(generator: \"sphere\", size: 3, seed: 0, status_bits: false, max_frontier: None), config: \"default\", stimulus: (seed: 0, tri_ready: 256, vtx_ready: 256, burst: 1), colour: 3, expect: None)";
    let e = Case::parse(Path::new("bad.ron"), bad).unwrap_err().to_string();
    assert!(e.starts_with("bad.ron: ") && e.contains("colour"), "{e}");
}
