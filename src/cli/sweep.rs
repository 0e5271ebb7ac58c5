//! `morphoplan sweep SCENARIOS… --seeds A..B [--set key=value …] [--jobs N] [--shard K/N]
//! --out results.csv`: every scenario × setting × seed flown on a pool of threads, one CSV row
//! per flight, a summary table on stdout, progress on stderr; `sweep --merge A.csv B.csv …
//! --out all.csv` joins shard files. `sim --all` flies its folder through the same engine.

use super::sweep_csv::{self, HEADER};
use super::sweep_plan::{self, Flight, Plan, Setting};
use anyhow::{ensure, Context, Result};
use morphoplan::config::Config;
use morphoplan::sim::metrics::{percentile, Metrics};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The arguments of `sweep`.
#[derive(clap::Args)]
pub struct SweepCmd {
    /// Scenario files (config/scenarios/*.toml).
    pub scenarios: Vec<PathBuf>,
    /// Seeds to fly, `A..B` with both ends included (or one seed `N`).
    #[arg(long, required_unless_present = "merge")]
    pub seeds: Option<String>,
    /// A setting to fly: `key.path=value[;key.path=value…]` with TOML values on top of the
    /// config (e.g. `sim.lidar_noise_std_m=0.02`), validated as a config file; repeat for
    /// more settings (each is flown for every scenario and seed); `--set ''` is the config
    /// itself. Default: the config alone. `sim.seed` is the seed's; `sim.wall_clock_budget =
    /// true` makes flights depend on machine load.
    #[arg(long = "set", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Fly only shard K of N (1-based): flights K, K+N, K+2N … of the whole sweep, for a
    /// cluster job array (e.g. `--shard $((SLURM_ARRAY_TASK_ID+1))/$SLURM_ARRAY_TASK_COUNT`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Base config file (default: the built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Join these shard CSV files (same header, no flight twice) into --out, in flight order.
    #[arg(long, num_args = 1.., conflicts_with_all = ["scenarios", "seeds", "set", "shard", "jobs", "config"])]
    pub merge: Vec<PathBuf>,
    /// The CSV to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// The number of worker threads: `--jobs`, else every core.
fn jobs(n: Option<usize>) -> Result<usize> {
    match n {
        Some(0) => anyhow::bail!("--jobs 0: at least one worker"),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, usize::from)),
    }
}

/// Runs `sweep`.
///
/// # Errors
/// Bad arguments, scenario or config files, or an unwritable --out.
pub fn run(cmd: &SweepCmd, base: &Config) -> Result<()> {
    if !cmd.merge.is_empty() {
        let text = sweep_csv::merge(&cmd.merge)?;
        write(&cmd.out, &text)?;
        eprintln!(
            "merged {} files into {}",
            cmd.merge.len(),
            cmd.out.display()
        );
        return Ok(());
    }
    let seeds = sweep_plan::parse_seeds(cmd.seeds.as_deref().unwrap_or_default())?;
    let shard = cmd
        .shard
        .as_deref()
        .map_or(Ok((1, 1)), sweep_plan::parse_shard)?;
    let texts = if cmd.set.is_empty() {
        vec![String::new()]
    } else {
        cmd.set.clone()
    };
    let settings = texts
        .iter()
        .map(|t| sweep_plan::setting(base, t))
        .collect::<Result<Vec<Setting>>>()?;
    let plan = Plan {
        worlds: sweep_plan::load_worlds(&cmd.scenarios)?,
        settings,
        seeds,
    };
    let flights = plan.flights(shard)?;
    let jobs = jobs(cmd.jobs)?;
    eprintln!(
        "sweep: {} flights (shard {}/{}) on {jobs} threads",
        flights.len(),
        shard.0,
        shard.1
    );
    let metrics = plan.fly(&flights, jobs, &|k, f, m| {
        progress(k, flights.len(), &plan, f, m)
    })?;
    let rows: Vec<Vec<String>> = flights
        .iter()
        .zip(&metrics)
        .map(|(f, m)| sweep_csv::row(f, &plan.settings[f.setting].label, m))
        .collect();
    write(&cmd.out, &sweep_csv::to_csv(&rows))?;
    println!("{}", summary(&rows));
    eprintln!("wrote {}", cmd.out.display());
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))
}

fn progress(k: usize, n: usize, plan: &Plan, f: &Flight, m: &Metrics) {
    let setting = &plan.settings[f.setting].label;
    let outcome = if m.success {
        format!("success in {:.1} s", m.time_to_goal_s.unwrap_or(f64::NAN))
    } else if m.collided {
        "collided".into()
    } else {
        "did not arrive".into()
    };
    eprintln!(
        "  [{k}/{n}] {} seed {}{}: {outcome}",
        m.scenario,
        f.seed,
        if setting.is_empty() {
            String::new()
        } else {
            format!(" ({setting})")
        }
    );
}

/// Flies every scenario of `files` once under `cfg` (its seed) on `jobs` threads: `sim --all`.
///
/// # Errors
/// Unreadable or duplicate scenarios.
pub fn fly_suite(files: &[PathBuf], cfg: &Config, jobs: usize) -> Result<Vec<Metrics>> {
    ensure!(jobs >= 1, "--jobs 0: at least one worker");
    let plan = Plan {
        worlds: sweep_plan::load_worlds(files)?,
        settings: vec![Setting {
            label: String::new(),
            config: cfg.clone(),
        }],
        seeds: vec![cfg.sim.seed],
    };
    let flights = plan.flights((1, 1))?;
    plan.fly(&flights, jobs, &|k, _, m| {
        eprintln!("  [{k}/{}] {} done", flights.len(), m.scenario);
    })
}

/// Per scenario and setting: flights, successes, contacts, the smallest clearance, the mean
/// deviation and time to goal, the median p50 and the largest p99 solve time.
pub fn summary(rows: &[Vec<String>]) -> String {
    let col = |name: &str| HEADER.iter().position(|h| *h == name).unwrap_or(0);
    let mut groups: BTreeMap<(String, String), Vec<&Vec<String>>> = BTreeMap::new();
    for r in rows {
        let key = (r[col("scenario")].clone(), r[col("settings")].clone());
        groups.entry(key).or_default().push(r);
    }
    let mut s = String::from(
        "| scenario | settings | flights | success | contact | min clearance (m) | mean dev (m) | time to goal (s) | solve p50 / p99 (ms) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for ((scenario, settings), g) in &groups {
        let vals = |name: &str| -> Vec<f64> {
            g.iter().filter_map(|r| r[col(name)].parse().ok()).collect()
        };
        let count = |name: &str| g.iter().filter(|r| r[col(name)] == "true").count();
        let mean = |v: Vec<f64>| match v.len() {
            0 => "-".to_string(),
            n => format!("{:.3}", v.iter().sum::<f64>() / n as f64),
        };
        let clear = vals("min_clearance_m").into_iter().reduce(f64::min);
        s += &format!(
            "| {scenario} | {} | {} | {} | {} | {} | {} | {} | {:.1} / {:.1} |\n",
            if settings.is_empty() { "-" } else { settings },
            g.len(),
            count("success"),
            count("collided"),
            clear.map_or("no obstacle".into(), |c| format!("{c:.3}")),
            mean(vals("mean_deviation_m")),
            mean(vals("time_to_goal_s")),
            percentile(&vals("solve_p50_ms"), 50.0),
            percentile(&vals("solve_p99_ms"), 100.0),
        );
    }
    s
}
