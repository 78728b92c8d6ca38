//! An experiment's files, `runs.csv` and `summary.json`, written by one machine or by
//! several in shards and merged: the merge of every shard writes the same bytes as the
//! whole experiment run in one go.

use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;
use std::path::{Path, PathBuf};

use coverage::StrategyKind;
use scenario::Scenario;
use serde::{Deserialize, Serialize};

use crate::runs::{RunRow, read_runs_csv, sort_rows, write_runs_csv};
use crate::stats::StrategyStats;
use crate::summary::write_json;

/// The seed of run `run` of an experiment with base seed `base`: `base + run`, so that
/// `swarm simulate --seed <base + run>` replays that run alone.
pub fn run_seed(base: u64, run: u64) -> u64 {
    base.wrapping_add(run)
}

/// Share `index` of `count` of an experiment's runs (`--shard K/N`, 1-based): runs
/// `floor((K-1) M / N)` to `floor(K M / N) - 1` of every strategy, so that the shards of
/// one `N` cover every run once.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// All the runs.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// The runs of this shard among `runs`.
    pub fn range(&self, runs: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(runs) / u128::from(self.count)) as u64;
        at(self.index - 1)..at(self.index)
    }

    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("must be K/N with 1 <= K <= N <= 100000, e.g. 2/8; got {s:?}");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse::<u64>().map_err(|_| bad())?,
            n.trim().parse::<u64>().map_err(|_| bad())?,
        );
        if index == 0 || index > count || count > 100_000 {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `summary.json` of an experiment (or of one shard of it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentSummary {
    /// The statistics of the runs in this folder, per strategy.
    pub strategies: BTreeMap<StrategyKind, StrategyStats>,
    /// Runs per strategy of the whole experiment.
    pub runs_per_strategy: u64,
    /// Run `r` started from seed `seed + r`.
    pub seed: u64,
    /// Which share of the runs this folder holds; absent: all of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    pub scenario: Scenario,
}

/// An experiment's runs and summary, as in its folder.
#[derive(Clone, Debug, PartialEq)]
pub struct ExperimentFiles {
    pub rows: Vec<RunRow>,
    pub summary: ExperimentSummary,
}

impl ExperimentFiles {
    /// The files of `rows` (any order) of strategies `strategies`, share `shard` of an
    /// experiment of `runs_per_strategy` runs per strategy from seed `seed` on `scenario`.
    pub fn new(
        mut rows: Vec<RunRow>,
        strategies: &[StrategyKind],
        runs_per_strategy: u64,
        seed: u64,
        shard: Shard,
        scenario: Scenario,
    ) -> ExperimentFiles {
        sort_rows(&mut rows);
        let summary = ExperimentSummary {
            strategies: StrategyStats::by_strategy(&rows, strategies),
            runs_per_strategy,
            seed,
            shard: (!shard.is_whole()).then_some(shard),
            scenario,
        };
        ExperimentFiles { rows, summary }
    }

    /// Writes `runs.csv` and `summary.json` into `dir`, each whole or not at all.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        write_runs_csv(&dir.join("runs.csv"), &self.rows)?;
        write_json(&dir.join("summary.json"), &self.summary)
    }

    /// Reads an experiment folder written by [`ExperimentFiles::write`], checking that its
    /// runs are the ones its summary says (the share, the seeds, each run once).
    pub fn read(dir: &Path) -> Result<ExperimentFiles, String> {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let summary: ExperimentSummary = serde_json::from_str(&text).map_err(|e| {
            format!(
                "{}: not the summary.json of `swarm experiment`: {e}",
                path.display()
            )
        })?;
        summary
            .scenario
            .validate()
            .map_err(|e| format!("{}: scenario: {e}", path.display()))?;
        let rows = read_runs_csv(&dir.join("runs.csv"))?;
        let shard = summary.shard.unwrap_or(Shard::WHOLE);
        let range = shard.range(summary.runs_per_strategy);
        let mut seen = BTreeSet::new();
        for r in &rows {
            let at = || format!("{}: run {} of {}", dir.display(), r.run, r.strategy);
            if !summary.strategies.contains_key(&r.strategy) {
                return Err(format!("{}: a strategy summary.json does not list", at()));
            }
            if !range.contains(&r.run) {
                return Err(format!(
                    "{}: outside shard {shard} (runs {} to {})",
                    at(),
                    range.start,
                    range.end.saturating_sub(1)
                ));
            }
            if r.seed != run_seed(summary.seed, r.run) {
                return Err(format!(
                    "{}: seed {} is not {} + run",
                    at(),
                    r.seed,
                    summary.seed
                ));
            }
            if !seen.insert((r.strategy, r.run)) {
                return Err(format!("{}: listed twice", at()));
            }
        }
        let expected = (range.end - range.start) as usize * summary.strategies.len();
        if rows.len() != expected {
            return Err(format!(
                "{}: {} runs where shard {shard} of {} runs per strategy has {expected}",
                dir.display(),
                rows.len(),
                summary.runs_per_strategy
            ));
        }
        Ok(ExperimentFiles { rows, summary })
    }

    /// The whole experiment from the folders of all its shards (each once, any order).
    /// The result equals the experiment run in one go: same rows, same summary.
    pub fn merge(dirs: &[PathBuf]) -> Result<ExperimentFiles, String> {
        let parts = dirs
            .iter()
            .map(|d| ExperimentFiles::read(d))
            .collect::<Result<Vec<_>, String>>()?;
        let Some(first) = parts.first() else {
            return Err("no experiment folders to merge".into());
        };
        let s0 = &first.summary;
        let count = s0.shard.unwrap_or(Shard::WHOLE).count;
        let mut indexes = BTreeMap::new();
        for (dir, p) in dirs.iter().zip(&parts) {
            let s = &p.summary;
            let differs = |what: &str| {
                format!(
                    "{} and {} are not shards of one experiment: their {what} differ",
                    dirs[0].display(),
                    dir.display()
                )
            };
            if s.scenario != s0.scenario {
                return Err(differs("scenarios"));
            }
            if s.seed != s0.seed {
                return Err(differs("seeds"));
            }
            if s.runs_per_strategy != s0.runs_per_strategy {
                return Err(differs("runs per strategy"));
            }
            if s.strategies.keys().ne(s0.strategies.keys()) {
                return Err(differs("strategies"));
            }
            let shard = s.shard.unwrap_or(Shard::WHOLE);
            if shard.count != count {
                return Err(differs("shard counts (--shard K/N: N)"));
            }
            if let Some(other) = indexes.insert(shard.index, dir) {
                return Err(format!(
                    "{} and {} are both shard {shard}",
                    other.display(),
                    dir.display()
                ));
            }
        }
        let missing: Vec<String> = (1..=count)
            .filter(|k| !indexes.contains_key(k))
            .map(|k| format!("{k}/{count}"))
            .collect();
        if !missing.is_empty() {
            return Err(format!("shards missing: {}", missing.join(", ")));
        }
        let strategies: Vec<StrategyKind> = s0.strategies.keys().copied().collect();
        let (runs, seed, scenario) = (s0.runs_per_strategy, s0.seed, s0.scenario.clone());
        let rows = parts.into_iter().flat_map(|p| p.rows).collect();
        Ok(ExperimentFiles::new(
            rows,
            &strategies,
            runs,
            seed,
            Shard::WHOLE,
            scenario,
        ))
    }
}
