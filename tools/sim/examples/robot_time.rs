//! Where the team's robot-time goes (`simulator::robot_time`), for runs of a scenario:
//!
//!     cargo run --release -p simulator --example robot_time -- scenarios/maze.toml --runs 40
//!
//! Options: `--runs N` (seeds 0..N, default 40), `--strategy S` (repeatable; default the
//! paper's two), `--jobs J` (threads, default one per core). Prints, per strategy, the mean
//! time, the time per 10,000 of free area, and the shares of robot-time covering, misled,
//! travelling and heading for covered cells, with the covering time per 10,000 of free area.

use coverage::StrategyKind;
use rayon::prelude::*;
use scenario::Scenario;
use simulator::{Activity, RobotTime, Simulation, run_seed};

struct Options {
    scenario: Option<std::path::PathBuf>,
    runs: u64,
    strategies: Vec<StrategyKind>,
    jobs: usize,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        scenario: None,
        runs: 40,
        strategies: Vec::new(),
        jobs: 0,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        match a.as_str() {
            "--runs" => {
                let v = value("--runs")?;
                o.runs = v
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or_else(|| format!("--runs {v}: a number of runs, at least 1"))?;
            }
            "--strategy" => o.strategies.push(value("--strategy")?.parse()?),
            "--jobs" => {
                let v = value("--jobs")?;
                o.jobs = v
                    .parse()
                    .map_err(|_| format!("--jobs {v}: a number of threads"))?;
            }
            "-h" | "--help" => return Err(String::new()),
            flag if flag.starts_with('-') => return Err(format!("unknown option {flag}")),
            path if o.scenario.is_none() => o.scenario = Some(path.into()),
            extra => return Err(format!("one scenario only, not also {extra}")),
        }
    }
    if o.strategies.is_empty() {
        o.strategies = vec![StrategyKind::Hierarchical, StrategyKind::Nearest];
    }
    Ok(o)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let o = match parse(&args) {
        Ok(o) => o,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("robot_time: {e}");
            }
            eprintln!(
                "usage: robot_time [SCENARIO] [--runs N] [--strategy hierarchical|nearest|sweep]... [--jobs J]"
            );
            std::process::exit(if e.is_empty() { 0 } else { 2 });
        }
    };
    let scenario = Scenario::load(o.scenario.as_deref()).unwrap_or_else(|e| {
        eprintln!("robot_time: {e}");
        std::process::exit(2)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.jobs)
        .build()
        .expect("a thread pool");
    println!(
        "{:<13} {:>4} {:>4} {:>8} {:>8} {:>9} {:>7} {:>10} {:>10} {:>15}",
        "strategy",
        "runs",
        "done",
        "time",
        "per 1e4",
        "covering",
        "misled",
        "travelling",
        "to_covered",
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
        let f = total.fractions();
        let covering = f[Activity::Covering as usize];
        println!(
            "{:<13} {:>4} {:>4} {:>8.1} {:>8.1} {:>9.3} {:>7.3} {:>10.3} {:>10.3} {:>15.1}",
            strategy.name(),
            o.runs,
            done.len(),
            mean,
            mean / free * 1e4,
            covering,
            f[1],
            f[2],
            f[3],
            covering * mean / free * 1e4,
        );
    }
}
