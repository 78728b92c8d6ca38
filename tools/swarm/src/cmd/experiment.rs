//! `swarm experiment`: the Monte-Carlo study of Section IV (Fig. 7), whole, in shards, or
//! merged from shards.

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result};
use outcome::{ExperimentFiles, StrategyStats};
use simulator::Experiment;

use crate::flags::{ExperimentArgs, MergeArgs, MergeCommand};
use crate::out_dir::OutDir;
use crate::say;

/// The files an experiment writes into its folder.
pub const FILES: [&str; 2] = ["runs.csv", "summary.json"];

/// `swarm experiment`.
pub fn run(args: &ExperimentArgs) -> Result<()> {
    if let Some(MergeCommand::Merge(m)) = &args.merge {
        return merge(m);
    }
    let runs = args.runs.runs.context("--runs is required")?;
    let scenario = args.scenario.load()?;
    let seed = args.runs.seed.or_scenario(&scenario);
    let jobs = args.runs.jobs.count()?;
    let shard = args.runs.shard.get();
    let claimed = args.out.claim("experiment", &FILES)?;
    let out = claimed.path();
    let experiment = Experiment {
        scenario,
        runs,
        seed,
        strategies: args.strategy.kinds(),
        shard,
        jobs,
    };
    let share = shard.range(runs);
    let bar = super::progress_bar((share.end - share.start) * experiment.strategies.len() as u64);
    let started = Instant::now();
    let files = experiment
        .run_unless(&|_| bar.inc(1), crate::interrupt::flag())
        .with_context(|| {
            format!(
                "nothing written to {} (what an earlier run left there is kept as it was)",
                out.display()
            )
        })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    files.write(out)?;
    print_table(&files.summary.strategies)?;
    let which = if shard.is_whole() {
        String::new()
    } else {
        format!(
            " (shard {shard}: runs {} to {})",
            share.start,
            share.end.saturating_sub(1)
        )
    };
    say!(
        "{} runs{which} in {wall:.1} s on {jobs} threads; wrote {}/summary.json and runs.csv",
        files.rows.len(),
        out.display()
    );
    Ok(())
}

/// `swarm experiment merge DIR... --out DIR`.
fn merge(args: &MergeArgs) -> Result<()> {
    args.check_out()?;
    let files = ExperimentFiles::merge(&args.dirs).map_err(anyhow::Error::msg)?;
    let claimed = OutDir::claim(args.out.clone(), &FILES)?;
    files.write(claimed.path())?;
    print_table(&files.summary.strategies)?;
    say!(
        "merged {} folders, {} runs; wrote {}/summary.json and runs.csv",
        args.dirs.len(),
        files.rows.len(),
        claimed.path().display()
    );
    Ok(())
}

/// The statistics of each strategy, one line each.
pub fn print_table(
    strategies: &std::collections::BTreeMap<coverage::StrategyKind, StrategyStats>,
) -> Result<()> {
    say!(
        "{:<13} {:>5} {:>10} {:>14} {:>9} {:>14} {:>9} {:>7} {:>5}",
        "strategy",
        "runs",
        "incomplete",
        "path mean±se",
        "path med",
        "time mean±se",
        "time med",
        "T/T_LB",
        "over"
    );
    for (kind, s) in strategies {
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.0}"));
        let pm = |v: Option<outcome::Stats>| {
            v.map_or("-".to_string(), |x| {
                format!("{:.0}±{:.0}", x.mean, x.std_error)
            })
        };
        let two =
            |v: Option<outcome::Stats>| v.map_or("-".to_string(), |x| format!("{:.2}", x.mean));
        say!(
            "{:<13} {:>5} {:>10} {:>14} {:>9} {:>14} {:>9} {:>7} {:>5}",
            kind.name(),
            s.runs,
            s.incomplete,
            pm(s.path),
            f(s.path.map(|p| p.median)),
            pm(s.time),
            f(s.time.map(|p| p.median)),
            two(s.time_over_lower_bound),
            two(s.over_coverage),
        );
    }
    Ok(())
}
