//! Statistics of many runs (Fig. 7).

use std::collections::BTreeMap;

use coverage::StrategyKind;
use serde::{Deserialize, Serialize};

use crate::runs::RunRow;

/// Mean (with its standard error), median and quartiles of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    pub mean: f64,
    /// The standard error of the mean, `s / sqrt(n)` with the sample standard deviation
    /// `s` (divisor `n - 1`); 0 for a single value.
    pub std_error: f64,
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
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let std_error = if v.len() > 1 {
            (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0) / n).sqrt()
        } else {
            0.0
        };
        Some(Stats {
            mean,
            std_error,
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrategyStats {
    pub runs: usize,
    pub incomplete: usize,
    pub time: Option<Stats>,
    pub path: Option<Stats>,
    /// `t_complete / T_LB` of the completed runs.
    #[serde(default)]
    pub time_over_lower_bound: Option<Stats>,
    /// The over-coverage factor (mean final `Λ / Λ*` over the free cells) of the completed
    /// runs.
    #[serde(default)]
    pub over_coverage: Option<Stats>,
}

impl StrategyStats {
    /// The statistics of `strategy`'s runs among `rows`.
    pub fn of(rows: &[RunRow], strategy: StrategyKind) -> StrategyStats {
        let mine: Vec<&RunRow> = rows.iter().filter(|r| r.strategy == strategy).collect();
        let times: Vec<f64> = mine.iter().filter_map(|r| r.t_complete).collect();
        let of_completed = |f: fn(&RunRow) -> f64| {
            let v: Vec<f64> = mine.iter().filter(|r| r.completed).map(|r| f(r)).collect();
            Stats::of(&v)
        };
        StrategyStats {
            runs: mine.len(),
            incomplete: mine.len() - times.len(),
            time: Stats::of(&times),
            path: of_completed(|r| r.path_total),
            time_over_lower_bound: of_completed(|r| {
                r.t_complete.unwrap_or(f64::NAN) / r.t_lower_bound
            }),
            over_coverage: of_completed(|r| r.over_coverage),
        }
    }

    /// [`StrategyStats::of`] for every strategy in `strategies`.
    pub fn by_strategy(
        rows: &[RunRow],
        strategies: &[StrategyKind],
    ) -> BTreeMap<StrategyKind, StrategyStats> {
        strategies
            .iter()
            .map(|s| (*s, StrategyStats::of(rows, *s)))
            .collect()
    }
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
        // s^2 = 2.5 for 1..5, so the standard error is sqrt(2.5 / 5).
        let s = Stats::of(&[4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert!((s.std_error - 0.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(Stats::of(&[7.0]).unwrap().std_error, 0.0);
    }
}
