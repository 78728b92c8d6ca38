//! `swarm experiment`: the Monte-Carlo study of Section IV (Fig. 7).

use std::io::Write;
use std::time::Instant;

use anyhow::Result;
use coverage::StrategyKind;
use outcome::{write_json, write_runs_csv};
use scenario::Scenario;
use serde::Serialize;
use simulator::Experiment;

use crate::flags::ExperimentArgs;
use crate::say;

#[derive(Serialize)]
struct ExperimentOutput<'a> {
    strategies: &'a std::collections::BTreeMap<StrategyKind, outcome::StrategyStats>,
    runs_per_strategy: u64,
    seed: u64,
    wall_seconds: f64,
    jobs: usize,
    scenario: &'a Scenario,
}

/// `swarm experiment`.
pub fn run(args: &ExperimentArgs) -> Result<()> {
    let runs = args.runs;
    let scenario = args.scenario.load()?;
    let seed = args.seed.or_scenario(&scenario);
    let jobs = args.jobs.count()?;
    let claimed = args
        .out
        .claim("experiment", &["runs.csv", "summary.json"])?;
    let out = claimed.path();
    let experiment = Experiment {
        scenario: scenario.clone(),
        runs,
        seed,
        strategies: args.strategy.kinds(),
        jobs,
    };
    let bar = super::progress_bar(runs * experiment.strategies.len() as u64);
    let started = Instant::now();
    let result = experiment.run(&|_| bar.inc(1))?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    write_runs_csv(&out.join("runs.csv"), &result.runs)?;
    write_json(
        &out.join("summary.json"),
        &ExperimentOutput {
            strategies: &result.strategies,
            runs_per_strategy: runs,
            seed,
            wall_seconds: wall,
            jobs,
            scenario: &scenario,
        },
    )?;
    say!(
        "{:<13} {:>5} {:>10} {:>9} {:>9} {:>9} {:>9}",
        "strategy",
        "runs",
        "incomplete",
        "path mean",
        "path med",
        "time mean",
        "time med"
    );
    for (kind, s) in &result.strategies {
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.0}"));
        say!(
            "{:<13} {:>5} {:>10} {:>9} {:>9} {:>9} {:>9}",
            kind.name(),
            s.runs,
            s.incomplete,
            f(s.path.map(|p| p.mean)),
            f(s.path.map(|p| p.median)),
            f(s.time.map(|p| p.mean)),
            f(s.time.map(|p| p.median)),
        );
    }
    say!(
        "{} runs in {wall:.1} s on {jobs} threads; wrote {}/summary.json and runs.csv",
        result.runs.len(),
        out.display()
    );
    Ok(())
}
