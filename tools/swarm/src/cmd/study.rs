//! `swarm study`: the Fig. 7 experiment under each reading of a readings file, whole, in
//! shards, or merged from shards.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use outcome::study::{Readings, Study, StudyFiles};
use simulator::Experiment;

use crate::flags::{MergeArgs, MergeCommand, StudyArgs};
use crate::out_dir::OutDir;
use crate::say;

/// `swarm study`.
pub fn run(args: &StudyArgs) -> Result<()> {
    if let Some(MergeCommand::Merge(m)) = &args.merge {
        return merge(m);
    }
    let runs = args.runs.runs.context("--runs is required")?;
    let readings_path = args.readings.as_deref().context("READINGS is required")?;
    let base = args.scenario.load()?;
    let (readings, readings_text) = Readings::load(readings_path).map_err(anyhow::Error::msg)?;
    let scenarios = readings.scenarios(&base).map_err(anyhow::Error::msg)?;
    let seed = args.runs.seed.or_scenario(&base);
    let jobs = args.runs.jobs.count()?;
    let shard = args.runs.shard.get();
    let out = claim(args.out.out.clone(), &readings)?;
    let share = shard.range(runs);
    let strategies = args.strategy.kinds();
    let bar = super::progress_bar(
        (share.end - share.start) * strategies.len() as u64 * scenarios.len() as u64,
    );
    let started = Instant::now();
    let mut experiments = Vec::new();
    for (reading, scenario) in readings.reading.iter().zip(scenarios) {
        let experiment = Experiment {
            scenario,
            runs,
            seed,
            strategies: strategies.clone(),
            shard,
            jobs,
        };
        let files = experiment
            .run_unless(&|_| bar.inc(1), crate::interrupt::flag())
            .with_context(|| {
                format!(
                    "reading {}: nothing written for it; the readings before it are in {}",
                    reading.name,
                    out.path().display()
                )
            })?;
        // Each reading's folder as soon as it is done: a long study interrupted keeps them.
        files.write(&out.path().join(&reading.name))?;
        bar.suspend(|| {
            eprintln!(
                "reading {}: {} runs done at {:.0} s",
                reading.name,
                files.rows.len(),
                started.elapsed().as_secs_f64()
            )
        });
        experiments.push(files);
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let files = StudyFiles {
        readings_text,
        readings,
        experiments,
    };
    let study = files.write_study(out.path()).map_err(anyhow::Error::msg)?;
    report(&study, out.path())?;
    say!(
        "{} readings x {} strategies x {} runs{} in {wall:.0} s on {jobs} threads",
        files.readings.reading.len(),
        strategies.len(),
        share.end - share.start,
        if shard.is_whole() {
            String::new()
        } else {
            format!(" (shard {shard})")
        }
    );
    Ok(())
}

/// `swarm study merge DIR... --out DIR`.
fn merge(args: &MergeArgs) -> Result<()> {
    args.check_out()?;
    let files = StudyFiles::merge(&args.dirs).map_err(anyhow::Error::msg)?;
    let out = claim(Some(args.out.clone()), &files.readings)?;
    let study = files.write(out.path()).map_err(anyhow::Error::msg)?;
    report(&study, out.path())?;
    say!("merged {} folders", args.dirs.len());
    Ok(())
}

/// Claims the study's folder: its own files, each reading's experiment files, and those
/// of the readings of an earlier study there (from its `readings.toml`) are cleared.
fn claim(out: Option<std::path::PathBuf>, readings: &Readings) -> Result<OutDir> {
    let out = out.unwrap_or_else(|| std::path::PathBuf::from("swarm-out").join("study"));
    let earlier = Readings::load(&out.join("readings.toml"))
        .map(|(r, _)| r.reading)
        .unwrap_or_default();
    let names: Vec<&str> = readings
        .reading
        .iter()
        .chain(&earlier)
        .map(|r| r.name.as_str())
        .collect();
    let mut outputs: Vec<String> = StudyFiles::FILES.iter().map(|f| f.to_string()).collect();
    for name in &names {
        outputs.extend(
            super::experiment::FILES
                .iter()
                .map(|f| format!("{name}/{f}")),
        );
    }
    let refs: Vec<&str> = outputs.iter().map(String::as_str).collect();
    let claimed = OutDir::claim(out, &refs)?;
    for name in &names {
        // An earlier reading's folder, now empty, goes too (a folder with other files stays).
        let _ = std::fs::remove_dir(claimed.path().join(name));
    }
    Ok(claimed)
}

/// Prints study.md's table and where the files are.
fn report(study: &Study, out: &Path) -> Result<()> {
    say!("{}", study.markdown());
    say!(
        "wrote {}/study.md, study.json, readings.toml and one folder per reading",
        out.display()
    );
    Ok(())
}
