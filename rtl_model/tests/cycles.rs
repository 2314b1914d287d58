//! Exact-cycle tests, one command type at a time, on streams built by hand from docs/format.md. The
//! cycle counts asserted here are the ones docs/rtl.md documents.

use rtl_model::stream::{build, RefForm, Spec, C};
use rtl_model::{Config, Inputs, Model, Op};

/// Retire cycle of every command, and the run's end.
struct Trace {
    retired: Vec<(u64, Op, u64)>,
    tris: usize,
    suppressed: usize,
    cycles: u64,
    done: bool,
    perf: rtl_model::Perf,
}

fn run_with(cfg: &Config, stream: &[u8], mut ready: impl FnMut(u64) -> bool) -> Trace {
    let mut m = Model::new(cfg, stream).unwrap();
    let mut t = Trace { retired: vec![], tris: 0, suppressed: 0, cycles: 0, done: false, perf: Default::default() };
    for _ in 0..100_000 {
        let c = m.cycle().0;
        let r = ready(c);
        let o = m.clock(Inputs { rst: false, tri_ready: r, vtx_ready: true, mem_ready: true });
        if let Some((i, op)) = o.retired {
            t.retired.push((i, op, c));
        }
        t.tris += o.tri.is_some() as usize;
        t.suppressed += o.suppressed.is_some() as usize;
        if o.done || o.error {
            assert!(o.done, "error: {:?}", m.error());
            t.done = true;
            break;
        }
    }
    t.cycles = m.perf().cycles;
    t.perf = *m.perf();
    t
}

fn run(stream: &[u8]) -> Trace {
    run_with(&Config::default(), stream, |_| true)
}

/// Cycles between consecutive retirements.
fn deltas(t: &Trace) -> Vec<u64> {
    t.retired.windows(2).map(|w| w[1].2 - w[0].2).collect()
}

/// `k` NULLs (kills every live edge of a k-entry all-live frontier), then END.
fn close_with_nulls(cmds: &mut Vec<C>, k: usize) {
    cmds.extend(std::iter::repeat_n(C::Null, k));
    cmds.push(C::End);
}

/// The first command retires at this cycle with default.ron (docs/rtl.md, "Start-up"): header words
/// requested in cycles 0..=11, the last back in 27; header check 28; fetch set-up 29; first command
/// word requested 30, back 46; into the aligner 47; decoded 48; executed 49.
const FIRST_RETIRE: u64 = 49;

#[test]
fn tetrahedron_one_command_per_cycle() {
    let s = build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End]);
    let t = run(&s);
    assert!(t.done);
    assert_eq!(t.retired[0], (0, Op::Start, FIRST_RETIRE));
    assert_eq!(deltas(&t), vec![1, 1, 1, 1]);
    assert_eq!(t.tris, 4);
}

#[test]
fn new_close_right_close_left_null_each_one_cycle() {
    // START [0 2 1]; NEW x3 -> [1 0 3 2 4 ...]; CLOSE_RIGHT; CLOSE_LEFT; NULLs; END.
    let mut cmds = vec![C::start(), C::new(), C::new(), C::new(), C::cr(), C::cl()];
    // Frontier length: 3 + 3 - 1 - 1 = 4, all live.
    close_with_nulls(&mut cmds, 4);
    let t = run(&build(&Spec::plain(6), &cmds));
    assert!(t.done);
    assert_eq!(t.retired[0].2, FIRST_RETIRE);
    assert!(deltas(&t).iter().all(|&d| d == 1), "{:?}", deltas(&t));
    assert_eq!(t.perf.stall_frontier_hazard, 0);
}

#[test]
fn old_and_second_start_one_cycle() {
    // Component 1: tetrahedron. Component 2: START with OLD corners 0, 1 and a NEW, then NULLs.
    let mut cmds = vec![C::start(), C::new(), C::cl(), C::cb()];
    cmds.push(C::Start { corners: [Some(0), Some(1), None], st: false });
    cmds.push(C::Old { id: 2, st: false });
    close_with_nulls(&mut cmds, 4);
    let t = run(&build(&Spec::plain(5), &cmds));
    assert!(t.done);
    assert!(deltas(&t).iter().all(|&d| d == 1), "{:?}", deltas(&t));
}

/// A frontier of 3 + `grow` live entries (START then `grow` NEWs).
fn grown(grow: usize) -> Vec<C> {
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), grow));
    cmds
}

#[test]
fn ref_in_window_one_cycle() {
    // n = 8: REF d = 3 (F[3] is in the head window).
    let mut cmds = grown(5);
    cmds.push(C::rf(3));
    close_with_nulls(&mut cmds, 9);
    let t = run(&build(&Spec::plain(8), &cmds));
    assert!(t.done);
    assert!(deltas(&t).iter().all(|&d| d == 1), "{:?}", deltas(&t));
    assert_eq!(t.perf.ref_ram_reads, 0);
}

#[test]
fn ref_from_ram_costs_one_stall_without_lead() {
    // n = 43: F[20] lies in the RAM (head window 16, tail buffer keeps 4). The decoder runs level with
    // the execute stage, so the REF is not queued early enough for its read to go out a cycle ahead.
    let grow = 40;
    let mut cmds = grown(grow);
    cmds.push(C::Ref { d: 20, kr: false, kl: false, st: false, form: RefForm::General });
    close_with_nulls(&mut cmds, 44);
    let t = run(&build(&Spec::plain(3 + grow as u32), &cmds));
    assert!(t.done);
    let d = deltas(&t);
    let r = 1 + grow; // index of the REF
    assert_eq!(d[r - 1], 2, "REF retires two cycles after the NEW before it");
    assert!(d.iter().enumerate().all(|(i, &x)| i == r - 1 || x == 1), "{d:?}");
    assert_eq!(t.perf.stall_frontier_hazard, 1);
    assert_eq!(t.perf.ref_ram_reads, 1);
    assert_eq!(t.perf.ref_ram_waits, 1);
}

#[test]
fn ref_from_ram_one_cycle_with_lead() {
    // Same REF, but the downstream holds the output for two cycles early on: the decoder runs ahead by
    // one command, the REF sits behind the NEW before it, and its read goes out a cycle ahead.
    let grow = 40;
    let mut cmds = grown(grow);
    cmds.push(C::Ref { d: 20, kr: true, kl: true, st: false, form: RefForm::General });
    // Live edges after it: 43 + 1 - 2 (kills) - 2 (a and w pushed dead) = 40.
    close_with_nulls(&mut cmds, 40);
    let s = build(&Spec::plain(3 + grow as u32), &cmds);
    let stall_at = FIRST_RETIRE + 3;
    let t = run_with(&Config::default(), &s, |c| !(stall_at..stall_at + 10).contains(&c));
    assert!(t.done);
    let r = 1 + grow;
    let d = deltas(&t);
    assert_eq!(d[r - 1], 1, "{d:?}");
    assert_eq!(t.perf.ref_ram_reads, 1);
    assert_eq!(t.perf.ref_ram_waits, 0);
    assert_eq!(t.perf.stall_frontier_hazard, 0);
}

#[test]
fn deleted_face_costs_one_cycle_and_is_not_emitted() {
    let mut spec = Spec::plain(4);
    spec.status_bits = true;
    let s = build(&spec, &[C::start(), C::New { st: true }, C::cl(), C::CloseBoth { st: true }, C::End]);
    let t = run(&s);
    assert!(t.done);
    assert_eq!(deltas(&t), vec![1, 1, 1, 1]);
    assert_eq!(t.tris, 2);
    assert_eq!(t.suppressed, 2);
    assert_eq!(t.perf.triangles, 2);
    assert_eq!(t.perf.suppressed, 2);
}

#[test]
fn short_dead_runs_are_skipped_within_the_command_cycle() {
    // [p q r s] -> NULL x3 -> [s p* q* r*] -> NEW: [p* q* r* s w]: rotate p, compact q and r (3 steps,
    // fused into the NEW's cycle: max_skip is 4).
    let mut cmds = vec![C::start(), C::new(), C::Null, C::Null, C::Null, C::new()];
    // After it: [s w p*], live 2.
    close_with_nulls(&mut cmds, 2);
    let t = run(&build(&Spec::plain(5), &cmds));
    assert!(t.done);
    assert!(deltas(&t).iter().all(|&d| d == 1), "{:?}", deltas(&t));
    assert_eq!(t.perf.implicit_steps, 3);
    assert_eq!(t.perf.rotations, 1);
    assert_eq!(t.perf.compactions, 2);
    assert_eq!(t.perf.stall_implicit_step, 0);
}

#[test]
fn long_dead_runs_cost_a_cycle_per_max_skip_steps() {
    // 9 entries, 8 NULLs -> [x8 x0* .. x7*], NEW -> [x0* .. x7* x8 w]: 8 steps (1 rotation, 7
    // compactions): 4 fused into the NEW's cycle, 4 in one extra cycle.
    let mut cmds = grown(6);
    cmds.extend(std::iter::repeat_n(C::Null, 8));
    cmds.push(C::new());
    close_with_nulls(&mut cmds, 2);
    let t = run(&build(&Spec::plain(10), &cmds));
    assert!(t.done);
    let d = deltas(&t);
    assert_eq!(d.iter().filter(|&&x| x == 2).count(), 1, "{d:?}");
    assert!(d.iter().all(|&x| x <= 2));
    assert_eq!(t.perf.implicit_steps, 8);
    assert_eq!(t.perf.stall_implicit_step, 1);
}

#[test]
fn back_pressure_stalls_and_counts() {
    let s = build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End]);
    let fast = run(&s);
    // Downstream not ready for 20 cycles from the first triangle on: the output FIFO (8) absorbs the 4
    // triangles, so the commands still retire one a cycle and only the drain waits.
    let t = run_with(&Config::default(), &s, |c| !(FIRST_RETIRE..FIRST_RETIRE + 20).contains(&c));
    assert_eq!(deltas(&t), vec![1, 1, 1, 1]);
    assert!(t.cycles > fast.cycles);
    assert!(t.perf.stall_output_backpressure > 0);
}
