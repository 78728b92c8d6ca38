//! The Monte-Carlo study of Section IV (Fig. 7): many random starts per strategy.

use std::collections::BTreeMap;

use crate::simulation::{SimError, Simulation};
use coverage::StrategyKind;
use outcome::{RunSummary, Stats, StrategyStats};
use rayon::prelude::*;
use scenario::Scenario;
use serde::Serialize;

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
            .num_threads(self.jobs.min(pairs.len()).max(1))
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
