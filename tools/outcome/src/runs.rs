//! `runs.csv`, one row per run of an experiment, written and read back exactly: the
//! statistics of an experiment are computed from its rows, so an experiment run in shards
//! and merged gives the same files as one run in one go.

use std::io::Write;
use std::path::Path;

use coverage::StrategyKind;

use crate::summary::RunSummary;

/// The header of `runs.csv`.
pub const RUNS_CSV_HEADER: &str = "strategy,run,seed,completed,t_complete,t_e1e-2,t_e1e-3,path_total,ticks,final_error,path_per_robot,t_lower_bound,over_coverage";

/// One run of an experiment as `runs.csv` holds it: the fields the statistics need, and
/// the row's text (floats written in Rust's shortest round-trip form, so that reading a
/// row back gives the same values to the bit).
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    pub strategy: StrategyKind,
    /// The run's index in its experiment: it started from seed `base + run`.
    pub run: u64,
    pub seed: u64,
    pub completed: bool,
    pub t_complete: Option<f64>,
    pub path_total: f64,
    pub ticks: u64,
    /// `T_LB` of the run's scenario ([`RunSummary::t_lower_bound`]).
    pub t_lower_bound: f64,
    /// The mean final `Λ / Λ*` over the free cells.
    pub over_coverage: f64,
    line: String,
}

impl RunRow {
    /// The row of run `run` with summary `r`.
    pub fn new(run: u64, r: &RunSummary) -> RunRow {
        let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
        let per_robot: Vec<String> = r.path_per_robot.iter().map(|p| p.to_string()).collect();
        let line = format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
            per_robot.join(" "),
            r.t_lower_bound,
            r.over_coverage,
        );
        RunRow {
            strategy: r.strategy,
            run,
            seed: r.seed,
            completed: r.completed,
            t_complete: r.t_complete,
            path_total: r.path_total,
            ticks: r.ticks,
            t_lower_bound: r.t_lower_bound,
            over_coverage: r.over_coverage,
            line,
        }
    }

    /// Parses one line of `runs.csv` (without its newline).
    pub fn parse(line: &str) -> Result<RunRow, String> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != RUNS_CSV_HEADER.split(',').count() {
            return Err(format!(
                "{} fields where runs.csv has {}",
                f.len(),
                RUNS_CSV_HEADER.split(',').count()
            ));
        }
        let strategy: StrategyKind = f[0].parse()?;
        let num = |i: usize, name: &str| -> Result<f64, String> {
            f[i].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{name} is not a number: {:?}", f[i]))
        };
        let whole = |i: usize, name: &str| -> Result<u64, String> {
            f[i].parse::<u64>()
                .map_err(|_| format!("{name} is not a whole number: {:?}", f[i]))
        };
        let completed = match f[3] {
            "true" => true,
            "false" => false,
            other => return Err(format!("completed is neither true nor false: {other:?}")),
        };
        let t_complete = if f[4].is_empty() {
            None
        } else {
            Some(num(4, "t_complete")?)
        };
        if completed != t_complete.is_some() {
            return Err("completed and t_complete disagree".into());
        }
        Ok(RunRow {
            strategy,
            run: whole(1, "run")?,
            seed: whole(2, "seed")?,
            completed,
            t_complete,
            path_total: num(7, "path_total")?,
            ticks: whole(8, "ticks")?,
            t_lower_bound: num(11, "t_lower_bound")?,
            over_coverage: num(12, "over_coverage")?,
            line: line.to_string(),
        })
    }

    /// The row's text.
    pub fn line(&self) -> &str {
        &self.line
    }
}

/// Sorts rows into the order `runs.csv` has them: strategy by strategy, run by run.
pub fn sort_rows(rows: &mut [RunRow]) {
    rows.sort_by_key(|r| (r.strategy, r.run));
}

/// Writes `runs.csv` (whole or not at all), rows in the order given.
pub fn write_runs_csv(path: &Path, rows: &[RunRow]) -> std::io::Result<()> {
    let mut out = Vec::new();
    writeln!(out, "{RUNS_CSV_HEADER}")?;
    for r in rows {
        writeln!(out, "{}", r.line)?;
    }
    crate::write_whole(path, &out)
}

/// Reads `runs.csv`; the error names the file and the line.
pub fn read_runs_csv(path: &Path) -> Result<Vec<RunRow>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some(RUNS_CSV_HEADER) {
        return Err(format!(
            "{}: not a runs.csv of `swarm experiment` (its first line must be {RUNS_CSV_HEADER})",
            path.display()
        ));
    }
    lines
        .enumerate()
        .map(|(n, line)| {
            RunRow::parse(line).map_err(|e| format!("{}: line {}: {e}", path.display(), n + 2))
        })
        .collect()
}
