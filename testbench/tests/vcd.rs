use rtl_model::stream::{build, Spec, C};
use rtl_model::Config;
use testbench::vcd_out::*;
use testbench::gtkw::*;
use std::path::Path;

fn tetra() -> Vec<u8> {
    build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End])
}

#[test]
fn scratch() {
    let mut f = std::fs::File::create("/tmp/vexp/t.vcd").unwrap();
    let r = write_run_vcd(&Config::default(), &tetra(), |_| (true, true), None, &mut f).unwrap();
    eprintln!("{:?} {:?}", r.stats, r.result.perf.cycles);
    let g = gtkw_files(Path::new("/tmp/vexp/t.vcd"), Path::new("/tmp/vexp/t.gtkw"), rtl_model::signals(), &VcdOptions::default());
    std::fs::write("/tmp/vexp/t.gtkw", &g.gtkw).unwrap();
    for (p, c) in g.filters { std::fs::write(p, c).unwrap(); }
    let mut w = VcdOptions::default(); w.window = Some((40, 50));
    let mut f = std::fs::File::create("/tmp/vexp/w.vcd").unwrap();
    let r = run_with_vcd(&Config::default(), &tetra(), |_| (true, true), &RunOptions{vcd: w.clone(), ..Default::default()}, &mut f).unwrap();
    eprintln!("{:?}", r.stats);
    let g = gtkw_files(Path::new("/tmp/vexp/w.vcd"), Path::new("/tmp/vexp/w.gtkw"), rtl_model::signals(), &w);
    std::fs::write("/tmp/vexp/w.gtkw", &g.gtkw).unwrap();
    for (p, c) in g.filters { std::fs::write(p, c).unwrap(); }
    eprintln!("{:?}", testbench::vcd_check::check_file(Path::new("/tmp/vexp/t.vcd")).map(|s| (s.vars.len(), s.dumpvars_time, s.first_time, s.last_time)));
    eprintln!("{:?}", testbench::vcd_check::check_file(Path::new("/tmp/vexp/w.vcd")).map(|s| (s.vars.len(), s.dumpvars_time, s.first_time, s.last_time)));
}
