//! `cde regress`: the golden regression cases (traces/cases/*.ron) replayed, every difference
//! reported; `--bless` rewrites their expectations on purpose.

use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use testbench::coverage::Coverage;
use testbench::files::{read_text, write_file};
use testbench::input::MAX_CONFIG_BYTES;
use testbench::regress::{case_files, diff, run_case, Case};

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Directory of cases.
    #[arg(default_value = "traces/cases")]
    dir: PathBuf,
    /// Rewrite the cases' expectations from this run (on purpose: review the diff).
    #[arg(long)]
    bless: bool,
    /// Print the suite's functional coverage table.
    #[arg(long)]
    coverage: bool,
    /// Also run every case on the Verilated RTL in lock-step with the model (`cde cosim`): a
    /// divergence fails the case.
    #[arg(long)]
    cosim: bool,
}

/// traces/cases -> traces/configs (or the cases' own configs/).
fn configs_dir_for(cases: &Path) -> PathBuf {
    let parent = cases.parent().unwrap_or(Path::new("."));
    let c = parent.join("configs");
    if c.is_dir() {
        c
    } else {
        cases.join("configs")
    }
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (dir, bless) = (a.dir.as_path(), a.bless);
    let configs = configs_dir_for(dir);
    let files = case_files(dir)?;
    if files.is_empty() {
        anyhow::bail!("no regression cases (*.ron) in {}", dir.display());
    }
    let mut failed = 0;
    let mut total = Coverage::default();
    let mut pool = a.cosim.then(|| testbench::cosim::Pool::new(Default::default()));
    for path in &files {
        let text = read_text(path, MAX_CONFIG_BYTES)?;
        let case = Case::parse(path, &text)?;
        let out = run_case(path, &case, &configs)?;
        total.merge(&out.verdict.coverage);
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        if bless {
            let blessed = Case { expect: Some(out.got.clone()), ..case.clone() };
            if blessed != case {
                write_file(path, blessed.to_ron().as_bytes())?;
                say!("blessed {name}: {} {}, {} cycles", out.got.scoreboard, out.got.outcome, out.got.cycles);
            } else {
                say!("unchanged {name}");
            }
            continue;
        }
        let mut problems = match &case.expect {
            None => vec!["no expectations recorded (run `cde regress --bless`)".to_string()],
            Some(want) => diff(want, &out.got),
        };
        if let Some(pool) = pool.as_mut() {
            let w = testbench::cosim::workloads::Workload {
                name: name.to_string(),
                config_name: case.config.clone(),
                config: testbench::regress::case_config(&case, &configs)?,
                stream: case.stream().map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?,
                stimulus: case.stimulus,
            };
            let r = pool.run(&w, &Default::default()).map_err(|e| anyhow::anyhow!("cosim: {e}"))?;
            match &r.first_divergence {
                None => say!("cosim {name}: 0 divergences in {} cycles", r.cycles),
                Some(d) => problems.push(format!("cosim: {d}")),
            }
        }
        if problems.is_empty() {
            say!(
                "ok    {name}: {} {}, {} triangles, {} cycles",
                out.got.scoreboard,
                out.got.outcome,
                out.got.triangles,
                out.got.cycles
            );
        } else {
            failed += 1;
            say!("FAIL  {name}");
            for p in problems {
                say!("      {p}");
            }
        }
    }
    if a.coverage || !bless {
        let missing = total.missing();
        if a.coverage {
            say!("{}", total.table());
        } else if !missing.is_empty() {
            say!("coverage bins not hit by the suite: {}", missing.join(", "));
        }
    }
    if bless {
        return Ok(ExitCode::SUCCESS);
    }
    say!("{} of {} cases passed", files.len() - failed, files.len());
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
