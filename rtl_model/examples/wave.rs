//! Prints an ASCII waveform of chosen probe signals for a hand-built stream, as in docs/rtl.md.
//! `cargo run -p rtl_model --example wave -- CASE FROM TO SIGNAL...` with CASE one of
//! tetra, cr, ref_ram, ref_ahead, deleted; FROM/TO a cycle range.

use rtl_model::stream::{build, RefForm, Spec, C};
use rtl_model::{signals, Config, Inputs, Model};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let case = a.get(1).map(String::as_str).unwrap_or("tetra");
    let from: u64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(44);
    let to: u64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(60);
    let names: Vec<&str> =
        if a.len() > 4 { a[4..].iter().map(String::as_str).collect() } else { vec!["fc.retire", "fc.retire_opcode"] };
    let mut stall: Option<(u64, u64)> = None;
    let s = match case {
        "cr" => {
            let mut c = vec![C::start(), C::new(), C::new(), C::new(), C::cr(), C::cl()];
            c.extend(std::iter::repeat_n(C::Null, 4));
            c.push(C::End);
            build(&Spec::plain(6), &c)
        }
        "ref_ram" | "ref_ahead" => {
            let mut c = vec![C::start()];
            c.extend(std::iter::repeat_n(C::new(), 40));
            c.push(C::Ref { d: 20, kr: true, kl: true, st: false, form: RefForm::General });
            c.extend(std::iter::repeat_n(C::Null, 40));
            c.push(C::End);
            if case == "ref_ahead" {
                stall = Some((52, 62));
            }
            build(&Spec::plain(43), &c)
        }
        "deleted" => {
            let mut sp = Spec::plain(4);
            sp.status_bits = true;
            build(&sp, &[C::start(), C::New { st: true }, C::cl(), C::CloseBoth { st: true }, C::End])
        }
        _ => build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End]),
    };
    let sigs = signals();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| sigs.iter().position(|s| s.name == *n).unwrap_or_else(|| panic!("no signal {n}")))
        .collect();
    let mut rows: Vec<Vec<u64>> = vec![Vec::new(); idx.len()];
    let mut m = Model::new(&Config::default(), &s).unwrap();
    loop {
        let c = m.cycle().0;
        let ready = stall.is_none_or(|(a, b)| !(a..b).contains(&c));
        let o =
            m.clock_probed(Inputs { rst: false, tri_ready: ready, vtx_ready: true, mem_ready: true }, &mut |cy, v| {
                if (from..=to).contains(&cy.0) {
                    for (r, &i) in rows.iter_mut().zip(&idx) {
                        r.push(v[i]);
                    }
                }
            });
        if o.done || o.error || c > to + 200 {
            break;
        }
    }
    let w = 4;
    print!("{:<22}", "cycle");
    for c in from..=to {
        print!("{:>w$}", c);
    }
    println!();
    for (n, r) in names.iter().zip(&rows) {
        print!("{:<22}", n);
        for v in r {
            print!("{:>w$}", v);
        }
        println!();
    }
}
