fn main() {
    for path in std::env::args().skip(1) {
        let m = sw::io::read_mesh_file(std::path::Path::new(&path)).unwrap().mesh;
        let enc = sw::compress(&m, &Default::default()).unwrap();
        let s = &enc.stats;
        let total: u64 = s.ref_offsets.values().sum();
        let mut v: Vec<_> = s.ref_offsets.iter().collect();
        v.sort_by_key(|(_, c)| std::cmp::Reverse(**c));
        let top: Vec<_> =
            v.iter().take(14).map(|(d, c)| format!("{d}:{:.1}%", **c as f64 * 100.0 / total as f64)).collect();
        let tot: u64 = s.ref_joint.values().sum();
        let mut j: Vec<_> = s.ref_joint.iter().collect();
        j.sort_by_key(|(_, c)| std::cmp::Reverse(**c));
        let ent: f64 = j
            .iter()
            .map(|(_, c)| {
                let p = **c as f64 / tot as f64;
                -p * p.log2()
            })
            .sum();
        println!(
            "joint entropy {ent:.2} bits; top {:?}",
            j.iter()
                .take(16)
                .map(|(k, c)| format!("{:?}:{:.1}%", k, **c as f64 * 100.0 / tot as f64))
                .collect::<Vec<_>>()
        );
        println!(
            "{path}\n  b/t {:.3} refs {} twin kills {}  top {:?}",
            s.bits_per_triangle(),
            total,
            s.twin_kills,
            top
        );
    }
}
