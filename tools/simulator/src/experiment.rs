//! The Monte-Carlo study of Section IV (Fig. 7): many random starts per strategy.

use crate::simulation::{SimError, Simulation};
use coverage::StrategyKind;
use outcome::{ExperimentFiles, RunRow, RunSummary, Shard, run_seed};
use rayon::prelude::*;
use scenario::Scenario;
use std::sync::atomic::AtomicBool;

/// `runs` random starts for each strategy in `strategies`; run `r` of every strategy starts
/// from the same positions (paired comparison), seed `seed + r` ([`run_seed`]).
#[derive(Clone, Debug)]
pub struct Experiment {
    pub scenario: Scenario,
    pub runs: u64,
    pub seed: u64,
    pub strategies: Vec<StrategyKind>,
    /// The share of the runs to make (all: [`Shard::WHOLE`]).
    pub shard: Shard,
    /// Worker threads (0: one per core).
    pub jobs: usize,
}

impl Experiment {
    /// Runs every (strategy, run) pair of the shard on `jobs` threads; `progress` is called
    /// after each run. The result does not depend on `jobs` or on the order runs finish in.
    pub fn run(
        &self,
        progress: &(dyn Fn(&RunSummary) + Sync),
    ) -> Result<ExperimentFiles, SimError> {
        self.run_unless(progress, &AtomicBool::new(false))
    }

    /// [`Experiment::run`], given up with [`SimError::Interrupted`] within a tick of `stop`
    /// being set (a signal handler's flag, say): nothing of a run stopped half-way is kept.
    pub fn run_unless(
        &self,
        progress: &(dyn Fn(&RunSummary) + Sync),
        stop: &AtomicBool,
    ) -> Result<ExperimentFiles, SimError> {
        let pairs: Vec<(StrategyKind, u64)> = self
            .strategies
            .iter()
            .flat_map(|s| self.shard.range(self.runs).map(move |r| (*s, r)))
            .collect();
        let work = || {
            pairs
                .par_iter()
                .map(|(strategy, run)| {
                    let mut scenario = self.scenario.clone();
                    scenario.strategy.kind = *strategy;
                    let mut sim = Simulation::new(&scenario, run_seed(self.seed, *run))?;
                    let summary = sim.run_unless(stop, |_| {}).ok_or(SimError::Interrupted)?;
                    progress(&summary);
                    Ok(RunRow::new(*run, &summary))
                })
                .collect::<Result<Vec<RunRow>, SimError>>()
        };
        let rows = rayon::ThreadPoolBuilder::new()
            .num_threads(self.jobs.min(pairs.len()).max(1))
            .build()
            .map_err(|e| {
                SimError::Scenario(scenario::ScenarioError {
                    field: "jobs".into(),
                    message: e.to_string(),
                })
            })?
            .install(work)?;
        Ok(ExperimentFiles::new(
            rows,
            &self.strategies,
            self.runs,
            self.seed,
            self.shard,
            self.scenario.clone(),
        ))
    }
}
