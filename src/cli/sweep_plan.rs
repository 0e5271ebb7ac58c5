//! What a sweep flies: scenarios × settings × seeds, numbered in one fixed order (scenario,
//! then setting, then seed), optionally one shard of them, flown on a rayon pool. Each flight
//! is deterministic given its config and seed (the simulator runs without a wall-clock
//! budget unless `sim.wall_clock_budget` is set), so the pool size changes solve times only.

use anyhow::{bail, ensure, Context, Result};
use morphoplan::config::Config;
use morphoplan::mpc::WallClock;
use morphoplan::sim::metrics::Metrics;
use morphoplan::sim::runner;
use morphoplan::sim::World;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most flights one sweep may plan (a typo in `--seeds` should not queue a year of flying).
const MAX_FLIGHTS: usize = 1_000_000;

/// One `--set` value: `key.path=value[;key.path=value…]` (TOML values), applied to the base.
#[derive(Debug, Clone)]
pub struct Setting {
    /// As given (trimmed); empty for the base config.
    pub label: String,
    pub config: Config,
}

/// One flight of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Flight {
    /// Position in the whole (unsharded) plan.
    pub index: usize,
    pub scenario: usize,
    pub setting: usize,
    pub seed: u64,
}

/// Everything to fly.
pub struct Plan {
    pub worlds: Vec<World>,
    pub settings: Vec<Setting>,
    pub seeds: Vec<u64>,
}

/// `A..B` (both ends included) or a single seed `N`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    let num = |t: &str| {
        t.trim()
            .parse::<u64>()
            .with_context(|| format!("--seeds {s:?}: {t:?} is not a whole number ≥ 0"))
    };
    let (a, b) = match s.split_once("..") {
        Some((a, b)) => (num(a)?, num(b.strip_prefix('=').unwrap_or(b))?),
        None => (num(s)?, num(s)?),
    };
    ensure!(
        a <= b,
        "--seeds {s:?}: the first seed must not exceed the last"
    );
    ensure!(
        b - a < MAX_FLIGHTS as u64,
        "--seeds {s:?}: more than {MAX_FLIGHTS} seeds"
    );
    Ok((a..=b).collect())
}

/// `K/N` with 1 ≤ K ≤ N: flights whose index is K − 1 modulo N.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || format!("--shard {s:?}: expected K/N with 1 <= K <= N (e.g. 2/8)");
    let (k, n) = s.split_once('/').with_context(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().with_context(bad)?,
        n.trim().parse().with_context(bad)?,
    );
    ensure!(n >= 1 && (1..=n).contains(&k), bad());
    Ok((k, n))
}

/// Applies one `--set` value to `base`, validated as a config file would be: each
/// assignment alone (so an unknown key or a bad value is named as given), then the result.
pub fn setting(base: &Config, text: &str) -> Result<Setting> {
    let label = text.trim().to_string();
    let lines: Vec<String> = label
        .split(';')
        .map(str::trim)
        .filter(|a| !a.is_empty())
        .map(|a| match a.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => Ok(format!("{} = {}", k.trim(), v.trim())),
            _ => bail!("--set {a:?}: expected key.path=value (a TOML value, e.g. sim.seed=3 or sim.flag=true)"),
        })
        .collect::<Result<_>>()?;
    let name = PathBuf::from(format!("--set '{label}'"));
    let doc = lines.join("\n");
    // Alone against the defaults: the key path must exist and the value fit it.
    Config::from_toml_str(&doc, &name)?;
    let overrides: toml::Table = toml::from_str(&doc).context("--set")?;
    let mut table = toml::Table::try_from(base).context("the base config")?;
    merge(&mut table, overrides);
    let text = toml::to_string(&table).context("the combined config")?;
    let config = Config::from_toml_str(&text, &name)?;
    Ok(Setting { label, config })
}

/// Deep-merges `over` into `into` (tables merge, other values replace).
fn merge(into: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Loads the scenario files; their names must differ (they key the result rows).
pub fn load_worlds(paths: &[PathBuf]) -> Result<Vec<World>> {
    ensure!(!paths.is_empty(), "no scenario given");
    let mut worlds: Vec<World> = Vec::new();
    for p in paths {
        let w = World::load(p)?;
        if let Some(k) = worlds.iter().position(|o| o.name == w.name) {
            bail!(
                "{}: scenario name {:?} is also the name of {}",
                p.display(),
                w.name,
                paths[k].display()
            );
        }
        worlds.push(w);
    }
    Ok(worlds)
}

/// The `*.toml` files of a folder, sorted.
pub fn scenario_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot read folder", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    ensure!(
        !files.is_empty(),
        "{}: no scenario files (*.toml)",
        dir.display()
    );
    Ok(files)
}

impl Plan {
    /// The flights of shard `k` of `n` (1-based; `(1, 1)`: all), in plan order.
    pub fn flights(&self, (k, n): (usize, usize)) -> Result<Vec<Flight>> {
        let total = self.worlds.len() * self.settings.len() * self.seeds.len();
        ensure!(
            total <= MAX_FLIGHTS,
            "{total} flights: more than {MAX_FLIGHTS}"
        );
        let mut out = Vec::new();
        for scenario in 0..self.worlds.len() {
            for setting in 0..self.settings.len() {
                for &seed in &self.seeds {
                    out.push(Flight {
                        index: out.len(),
                        scenario,
                        setting,
                        seed,
                    });
                }
            }
        }
        Ok(out.into_iter().filter(|f| f.index % n == k - 1).collect())
    }

    /// Flies `flights` on `jobs` threads; results in the order of `flights`. `done` is called
    /// from the workers after each flight with the count finished so far.
    pub fn fly(
        &self,
        flights: &[Flight],
        jobs: usize,
        done: &(dyn Fn(usize, &Flight, &Metrics) + Sync),
    ) -> Result<Vec<Metrics>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .build()
            .context("cannot start the worker threads")?;
        let finished = AtomicUsize::new(0);
        Ok(pool.install(|| {
            flights
                .par_iter()
                .map(|f| {
                    let m = self.fly_one(f);
                    done(finished.fetch_add(1, Ordering::Relaxed) + 1, f, &m);
                    m
                })
                .collect()
        }))
    }

    fn fly_one(&self, f: &Flight) -> Metrics {
        let mut cfg = self.settings[f.setting].config.clone();
        cfg.sim.seed = f.seed;
        let clock = WallClock::new();
        runner::run(&self.worlds[f.scenario], &cfg, &clock, &mut |_| {}).metrics
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_and_shards_parse_or_say_why_not() {
        assert_eq!(parse_seeds("1..3").unwrap(), vec![1, 2, 3]);
        assert_eq!(parse_seeds("4..=5").unwrap(), vec![4, 5]);
        assert_eq!(parse_seeds("7").unwrap(), vec![7]);
        for bad in ["3..1", "a..2", "-1..2", "1..", "0..99999999999"] {
            assert!(parse_seeds(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_shard("2/8").unwrap(), (2, 8));
        for bad in ["0/3", "4/3", "1/0", "x", "1/2/3"] {
            let e = parse_shard(bad).unwrap_err().to_string();
            assert!(e.contains("--shard"), "{e}");
        }
    }

    #[test]
    fn set_names_a_bad_key_or_value_and_merges_a_good_one() {
        let base = Config::default();
        let s = setting(&base, "sim.lidar_noise_std_m=0.02; cost.crf=false").unwrap();
        assert_eq!(s.config.sim.lidar_noise_std_m, 0.02);
        assert!(!s.config.cost.crf);
        assert_eq!(s.config.mpc, base.mpc, "the rest is the base");
        for (bad, names) in [
            ("sim.no_such_key=1", "no_such_key"),
            ("sim.lidar_noise_std_m=-1", "lidar_noise_std_m"),
            (
                "sim.lidar_noise_std_m=abc",
                "--set 'sim.lidar_noise_std_m=abc'",
            ),
            ("just-a-word", "just-a-word"),
        ] {
            let e = format!("{:#}", setting(&base, bad).unwrap_err());
            assert!(e.contains(names), "{bad}: {e}");
        }
        assert_eq!(setting(&base, "").unwrap().config, base);
    }
}
