//! Statistics of many runs (Fig. 7) and the file of every run, `runs.csv`.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use coverage::StrategyKind;
use serde::Serialize;

use crate::summary::RunSummary;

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

/// Writes `runs.csv`, one row per run.
pub fn write_runs_csv(path: &Path, runs: &[RunSummary]) -> std::io::Result<()> {
    let mut out = Vec::new();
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
    crate::write_whole(path, &out)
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
