//! The Monte-Carlo study of Section IV (Fig. 7): many random starts per strategy.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use coverage::StrategyKind;
use rayon::prelude::*;
use scenario::Scenario;
use serde::Serialize;

use crate::report::RunSummary;
use crate::simulation::{SimError, Simulation};

/// The seed of run `run` of an experiment with base seed `base`: `base + run`, so that
/// `swarm simulate --seed <base + run>` replays that run alone.
pub fn run_seed(base: u64, run: u64) -> u64 {
    base.wrapping_add(run)
}

/// `runs` random starts for each strategy in `strategies`; run `r` of every strategy starts
/// from the same positions (paired comparison).
#[derive(Clone, Debug)]
pub struct Experiment {
    pub scenario: Scenario,
    pub runs: u64,
    pub seed: u64,
    pub strategies: Vec<StrategyKind>,
    /// Worker threads (0: one per core).
    pub jobs: usize,
}

/// Mean, median and quartiles of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub mean: f64,
    pub median: f64,
    pub p25: f64,
    pub p75: f64,
    pub min: f64,
    pub max: f64,
}

impl Stats {
    /// `None` for an empty sample. Percentiles interpolate linearly between order statistics.
    pub fn of(values: &[f64]) -> Option<Stats> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
        };
        Some(Stats {
            mean: v.iter().sum::<f64>() / v.len() as f64,
            median: q(0.5),
            p25: q(0.25),
            p75: q(0.75),
            min: v[0],
            max: v[v.len() - 1],
        })
    }
}

/// Per strategy: how many runs, how many did not complete, and the statistics of time to
/// completion and total path length over the completed runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrategyStats {
    pub runs: usize,
    pub incomplete: usize,
    pub time: Option<Stats>,
    pub path: Option<Stats>,
}

/// Every run's summary (strategy by strategy, run by run) and the statistics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExperimentResult {
    pub strategies: BTreeMap<StrategyKind, StrategyStats>,
    #[serde(skip)]
    pub runs: Vec<RunSummary>,
}

impl Experiment {
    /// Runs every (strategy, run) pair on `jobs` threads; `progress` is called after each
    /// run. The result does not depend on `jobs` or on the order runs finish in.
    pub fn run(
        &self,
        progress: &(dyn Fn(&RunSummary) + Sync),
    ) -> Result<ExperimentResult, SimError> {
        let pairs: Vec<(StrategyKind, u64)> = self
            .strategies
            .iter()
            .flat_map(|s| (0..self.runs).map(move |r| (*s, r)))
            .collect();
        let work = || {
            pairs
                .par_iter()
                .map(|(strategy, run)| {
                    let mut scenario = self.scenario.clone();
                    scenario.strategy.kind = *strategy;
                    let mut sim = Simulation::new(&scenario, run_seed(self.seed, *run))?;
                    let summary = sim.run(|_| {});
                    progress(&summary);
                    Ok(summary)
                })
                .collect::<Result<Vec<RunSummary>, SimError>>()
        };
        let runs = rayon::ThreadPoolBuilder::new()
            .num_threads(self.jobs)
            .build()
            .map_err(|e| {
                SimError::Scenario(scenario::ScenarioError {
                    field: "jobs".into(),
                    message: e.to_string(),
                })
            })?
            .install(work)?;
        let mut strategies = BTreeMap::new();
        for s in &self.strategies {
            let mine: Vec<&RunSummary> = runs.iter().filter(|r| r.strategy == *s).collect();
            let done: Vec<&&RunSummary> = mine.iter().filter(|r| r.completed).collect();
            let times: Vec<f64> = done.iter().filter_map(|r| r.t_complete).collect();
            let paths: Vec<f64> = done.iter().map(|r| r.path_total).collect();
            strategies.insert(
                *s,
                StrategyStats {
                    runs: mine.len(),
                    incomplete: mine.len() - done.len(),
                    time: Stats::of(&times),
                    path: Stats::of(&paths),
                },
            );
        }
        Ok(ExperimentResult { strategies, runs })
    }
}

/// Writes `runs.csv`, one row per run.
pub fn write_runs_csv(path: &Path, runs: &[RunSummary]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        out,
        "strategy,run,seed,completed,t_complete,t_e1e-2,t_e1e-3,path_total,ticks,final_error,path_per_robot"
    )?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    let mut counters: BTreeMap<StrategyKind, u64> = BTreeMap::new();
    for r in runs {
        let run = counters.entry(r.strategy).or_default();
        let per_robot: Vec<String> = r.path_per_robot.iter().map(|p| p.to_string()).collect();
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{}",
            r.strategy,
            run,
            r.seed,
            r.completed,
            opt(r.t_complete),
            opt(r.t_e1e2),
            opt(r.t_e1e3),
            r.path_total,
            r.ticks,
            r.final_error,
            per_robot.join(" ")
        )?;
        *run += 1;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_known_sample() {
        let s = Stats::of(&[4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert_eq!(
            (s.mean, s.median, s.p25, s.p75, s.min, s.max),
            (3.0, 3.0, 2.0, 4.0, 1.0, 5.0)
        );
        let s = Stats::of(&[1.0, 2.0]).unwrap();
        assert_eq!((s.median, s.p25, s.p75), (1.5, 1.25, 1.75));
        assert_eq!(Stats::of(&[]), None);
    }
}
