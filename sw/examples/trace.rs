//! Prints each command of a small generated mesh with the frontier after it (for docs/format.md).
use sw::{command::parse_command, Event};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("grid".into());
    let size: u32 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(2);
    let mesh = match name.as_str() {
        "tetra" => sw::Mesh {
            positions: vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
            colors: None,
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
        },
        n => sw::generate::by_name(n, size, 1).unwrap(),
    };
    let enc = sw::compress(&mesh, &Default::default()).unwrap();
    let mut d = sw::Decoder::new(&enc.bytes).unwrap();
    let h = *d.header();
    let ctx = sw::command::CodeContext { status_bits: h.status_bits(), vertex_id_bits: h.vertex_id_bits() };
    let cmd_bytes = &enc.bytes[h.command_offset()..enc.bytes.len() - 4];
    loop {
        let bit = d.bit();
        let mut r = sw::bits::BitReader::at(cmd_bytes, h.command_bits, bit);
        // Show the command at the decoder's next position (after implicit skips the decoder does first).
        let mut dd = d.clone();
        let ev = dd.step().unwrap();
        let start = bit;
        let mut r2 = sw::bits::BitReader::at(cmd_bytes, h.command_bits, start);
        let cmd = parse_command(&mut r2, &ctx).unwrap();
        let code: String = (start..r2.pos())
            .map(|b| {
                let mut x = sw::bits::BitReader::at(cmd_bytes, h.command_bits, b);
                if x.read_bit().unwrap() {
                    '1'
                } else {
                    '0'
                }
            })
            .collect();
        let _ = &mut r;
        d = dd;
        let f = d.frontier();
        let ring: Vec<String> =
            (0..f.len()).map(|k| format!("{}{}", f.vertex(k), if f.is_dead(k) { "*" } else { "" })).collect();
        let tri = match ev {
            Event::Triangle { v, .. } => format!("{:?}", v),
            _ => "-".into(),
        };
        println!(
            "{:>4} {:<10} {:<60} tri {:<14} frontier [{}]",
            start,
            code,
            format!("{:?}", cmd),
            tri,
            ring.join(" ")
        );
        if ev == Event::Finished {
            break;
        }
    }
    println!("{:?}", enc.stats.histogram);
}
