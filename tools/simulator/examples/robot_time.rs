//! Where the team's robot-time goes (`simulator::robot_time`), for runs of a scenario:
//!
//!     cargo run --release -p simulator --example robot_time -- scenarios/maze.toml --runs 40
//!
//! Prints, per strategy (`--strategy`, repeatable; default the paper's two), the mean time
//! over `--runs` runs from the seeds `swarm experiment` uses, the time per 10,000 of free
//! area, the shares of robot-time covering, misled, travelling and heading for covered
//! cells, and the covering time per 10,000 of free area (`--help` for every option).

use clap::Parser;
use coverage::StrategyKind;
use rayon::prelude::*;
use scenario::Scenario;
use simulator::{Activity, RobotTime, Simulation, run_seed};

/// Where the team's robot-time goes: covering, misled, travelling, heading for covered cells.
#[derive(Parser)]
struct Options {
    /// Scenario file (TOML); default: the paper's Section IV setup.
    scenario: Option<std::path::PathBuf>,
    /// Runs per strategy: seeds team.seed + 0 .. team.seed + N - 1, as `swarm experiment`.
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u64).range(1..))]
    runs: u64,
    /// A strategy to measure (repeatable; default: the paper's two).
    #[arg(long = "strategy", value_name = "STRATEGY", value_parser = |s: &str| s.parse::<StrategyKind>())]
    strategies: Vec<StrategyKind>,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
}

fn main() {
    let mut o = Options::parse();
    if o.strategies.is_empty() {
        o.strategies = vec![StrategyKind::Hierarchical, StrategyKind::Nearest];
    }
    let scenario = Scenario::load(o.scenario.as_deref()).unwrap_or_else(|e| {
        eprintln!("robot_time: {e}");
        std::process::exit(2)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.jobs)
        .build()
        .unwrap_or_else(|e| {
            eprintln!("robot_time: --jobs {}: {e}", o.jobs);
            std::process::exit(1)
        });
    let activities: Vec<String> = Activity::ALL
        .iter()
        .map(|a| format!(" {:>10}", a.name()))
        .collect();
    println!(
        "{:<13} {:>4} {:>4} {:>8} {:>8}{} {:>15}",
        "strategy",
        "runs",
        "done",
        "time",
        "per 1e4",
        activities.concat(),
        "covering/1e4"
    );
    for &strategy in &o.strategies {
        let mut s = scenario.clone();
        s.strategy.kind = strategy;
        let runs: Result<Vec<(RobotTime, Option<f64>, usize)>, String> = pool.install(|| {
            (0..o.runs)
                .into_par_iter()
                .map(|r| {
                    let seed = run_seed(scenario.team.seed, r);
                    let mut sim =
                        Simulation::new(&s, seed).map_err(|e| format!("seed {seed}: {e}"))?;
                    let time = RobotTime::of_run(&mut sim);
                    let free = sim.domain().free_space().free_count();
                    Ok((time, sim.summary().t_complete, free))
                })
                .collect()
        });
        let runs = runs.unwrap_or_else(|e| {
            eprintln!("robot_time: {e}");
            std::process::exit(1)
        });
        let free = runs[0].2 as f64;
        let done: Vec<f64> = runs.iter().filter_map(|r| r.1).collect();
        let mean = done.iter().sum::<f64>() / done.len().max(1) as f64;
        let total = runs
            .iter()
            .fold(RobotTime::default(), |sum, r| sum.plus(r.0));
        let shares: Vec<String> = total
            .fractions()
            .iter()
            .map(|f| format!(" {f:>10.3}"))
            .collect();
        let covering = total.fractions()[Activity::Covering as usize];
        println!(
            "{:<13} {:>4} {:>4} {:>8.1} {:>8.1}{} {:>15.1}",
            strategy.name(),
            o.runs,
            done.len(),
            mean,
            mean / free * 1e4,
            shares.concat(),
            covering * mean / free * 1e4,
        );
    }
}
