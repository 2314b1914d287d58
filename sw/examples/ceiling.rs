// Experiment: a minimal decode loop over the same Frontier, to see the ceiling.
use sw::frontier::{offset_from_signed, Frontier};
use sw::command::{parse_command, CodeContext, Command};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let m = sw::io::read_mesh_file(std::path::Path::new(&path)).unwrap().mesh;
    let enc = sw::compress(&m, &Default::default()).unwrap();
    let h = sw::Header::parse(&enc.bytes).unwrap();
    let ctx = CodeContext { status_bits: h.status_bits(), vertex_id_bits: h.vertex_id_bits() };
    let cmds = &enc.bytes[h.command_offset()..enc.bytes.len() - 4];
    let t = std::time::Instant::now();
    let mut total = 0;
    for _ in 0..30 {
        let mut r = sw::bits::BitReader::new(cmds, h.command_bits);
        let mut f = Frontier::new();
        let mut out: Vec<[u32; 3]> = Vec::with_capacity(h.triangle_count as usize);
        let mut nv = 0u32;
        loop {
            f.settle();
            let c = parse_command(&mut r, &ctx).unwrap();
            let (a, b) = if f.len() >= 2 { (f.vertex(0), f.vertex(1)) } else { (0, 0) };
            match c {
                Command::New { .. } => { f.extend(nv); out.push([a, b, nv]); nv += 1; }
                Command::CloseRight { .. } => { let w = f.vertex(2); f.close_right(); out.push([a, b, w]); }
                Command::CloseLeft { .. } => { let w = f.vertex(f.len() - 1); f.close_left(); out.push([a, b, w]); }
                Command::Null => f.null(),
                Command::Ref { offset, kill_right, kill_left, .. } => { let k = offset_from_signed(offset, f.len()).unwrap(); let w = f.reference(k, kill_right, kill_left); out.push([a, b, w]); }
                Command::Start { .. } => { f.seed([nv, nv + 1, nv + 2]); out.push([nv, nv + 1, nv + 2]); nv += 3; }
                Command::End => break,
                _ => unimplemented!(),
            }
        }
        total += out.len();
    }
    let el = t.elapsed();
    eprintln!("ceiling loop {:.1} Mtri/s", total as f64 / el.as_secs_f64() / 1e6);
    let t = std::time::Instant::now();
    let mut total = 0;
    for _ in 0..30 {
        let mut r = sw::bits::BitReader::new(cmds, h.command_bits);
        let mut f = Frontier::new();
        let mut out: Vec<[u32; 3]> = Vec::with_capacity(h.triangle_count as usize);
        let mut nv = 0u32;
        loop {
            f.settle();
            let w64 = r.peek64();
            let ones = (!w64).leading_zeros();
            let (a, b) = if f.len() >= 2 { (f.vertex(0), f.vertex(1)) } else { (0, 0) };
            match ones {
                0 => { r.consume(1).unwrap(); f.extend(nv); out.push([a, b, nv]); nv += 1; }
                1 => { r.consume(2).unwrap(); let w = f.vertex(2); f.close_right(); out.push([a, b, w]); }
                2 => { r.consume(3).unwrap(); let w = f.vertex(f.len() - 1); f.close_left(); out.push([a, b, w]); }
                _ => {
                    let c = parse_command(&mut r, &ctx).unwrap();
                    match c {
                        Command::Null => f.null(),
                        Command::Ref { offset, kill_right, kill_left, .. } => { let k = offset_from_signed(offset, f.len()).unwrap(); let w = f.reference(k, kill_right, kill_left); out.push([a, b, w]); }
                        Command::Start { .. } => { f.seed([nv, nv + 1, nv + 2]); out.push([nv, nv + 1, nv + 2]); nv += 3; }
                        Command::End => break,
                        _ => unimplemented!(),
                    }
                }
            }
        }
        total += out.len();
    }
    let el = t.elapsed();
    eprintln!("fused loop {:.1} Mtri/s", total as f64 / el.as_secs_f64() / 1e6);
}
