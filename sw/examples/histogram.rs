//! Prints the command histogram of each mesh given, as a markdown table (docs/format.md).
fn main() {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    println!(
        "| command | {} |",
        paths
            .iter()
            .map(|p| p.rsplit('/').next().unwrap().split('.').next().unwrap().to_string())
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---|{}", "---:|".repeat(paths.len()));
    let stats: Vec<_> = paths
        .iter()
        .map(|p| {
            sw::compress(&sw::io::read_mesh_file(std::path::Path::new(p)).unwrap().mesh, &Default::default())
                .unwrap()
                .stats
        })
        .collect();
    for op in sw::Opcode::ALL {
        let cells: Vec<String> = stats
            .iter()
            .map(|s| {
                let c = s.histogram.get(&op).copied().unwrap_or(0);
                let tot: u64 = s.histogram.values().sum();
                format!("{} ({:.1}%)", c, c as f64 * 100.0 / tot as f64)
            })
            .collect();
        println!("| {} | {} |", op.name(), cells.join(" | "));
    }
    println!(
        "| bits/triangle | {} |",
        stats.iter().map(|s| format!("{:.3}", s.bits_per_triangle())).collect::<Vec<_>>().join(" | ")
    );
    println!("| max frontier | {} |", stats.iter().map(|s| s.max_frontier.to_string()).collect::<Vec<_>>().join(" | "));
    println!("| twin kills | {} |", stats.iter().map(|s| s.twin_kills.to_string()).collect::<Vec<_>>().join(" | "));
}
