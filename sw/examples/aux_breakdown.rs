//! Prints the editor's auxiliary data part by part for each stream given:
//! `cargo run --release -p cde-sw --example aux_breakdown -- A.bft [B.bft ...]`
fn main() {
    for path in std::env::args().skip(1) {
        let bytes = std::fs::read(&path).expect("read");
        let s = sw::edit::Session::open(&bytes, Default::default()).expect("open");
        println!("{path}: stream {} B, aux {} B", s.bytes().len(), s.auxiliary_bytes());
        for (name, n) in s.auxiliary_breakdown() {
            println!("  {name:16} {n:>10}");
        }
    }
}
