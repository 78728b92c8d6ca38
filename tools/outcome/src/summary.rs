//! The machine-readable results of a run: `summary.json` and `error.csv`.

use std::io::Write;
use std::path::Path;

use coverage::StrategyKind;
use scenario::Death;
use serde::{Deserialize, Serialize};

/// The summary of one run, written as `summary.json`. The keys are a contract that other
/// tools and tests read: `completed`, `t_complete`, `t_e1e-2`, `t_e1e-3`, `path_total`,
/// `path_per_robot`, `ticks`, `seed`, `strategy` (more may be added, none removed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Whether the completion criterion was met before the time cap.
    pub completed: bool,
    /// How the run ended.
    pub ended: Ending,
    /// Simulated time at completion.
    pub t_complete: Option<f64>,
    /// First time `e_{D_x}` fell below `1e-2`.
    #[serde(rename = "t_e1e-2")]
    pub t_e1e2: Option<f64>,
    /// First time `e_{D_x}` fell below `1e-3`.
    #[serde(rename = "t_e1e-3")]
    pub t_e1e3: Option<f64>,
    /// `T_LB`: the coverage required over the free cells divided by the team's full-disc
    /// rate, a lower bound of `t_complete` ([`scenario::Scenario::lower_bound_time`]).
    #[serde(default)]
    pub t_lower_bound: f64,
    /// `t_complete / T_LB`.
    #[serde(default)]
    pub t_over_lower_bound: Option<f64>,
    /// The mean of `Λ / Λ*` over the free cells at the end (1: no coverage wasted).
    #[serde(default)]
    pub over_coverage: f64,
    /// Sum of the robots' path lengths.
    pub path_total: f64,
    pub path_per_robot: Vec<f64>,
    pub ticks: u64,
    pub seed: u64,
    pub strategy: StrategyKind,
    /// `e_{D_x}` at the end.
    pub final_error: f64,
    pub robots: usize,
    /// Objective cells selected, at any level, by the whole team.
    pub selections: u64,
    /// Times a robot yielded its objective cell to a nearer one (conflict rule).
    pub conflicts: u64,
    /// Per agent: alive at the end, ticks it acted, path length, restarts.
    pub agents: Vec<AgentStats>,
    /// Which agents died when (fault injection), in order.
    pub deaths: Vec<Death>,
}

/// How a run ended, the same in `simulate` and `run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// The completion criterion held.
    Covered,
    /// The time cap (`time.max_time`) came first.
    TimeCap,
    /// Every agent died before either.
    AllAgentsDead,
    /// It was stopped before either (a signal, or a process of the swarm that failed).
    Interrupted,
    /// A swarm's world process died before either: the summary is what the referee saw
    /// until then (`swarm run` only).
    WorldDied,
    /// A swarm's referee monitor died (or stalled past the world's patience) before
    /// either: the summary is the run as the referee saw it at its last checkpoint, about
    /// a second before (`swarm run` only).
    RefereeLost,
}

impl std::fmt::Display for Ending {
    /// The name `summary.json` gives it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Ending::Covered => "covered",
            Ending::TimeCap => "time_cap",
            Ending::AllAgentsDead => "all_agents_dead",
            Ending::Interrupted => "interrupted",
            Ending::WorldDied => "world_died",
            Ending::RefereeLost => "referee_lost",
        })
    }
}

/// One agent's part of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentStats {
    pub alive: bool,
    pub ticks_alive: u64,
    pub path: f64,
    pub restarts: u32,
}

/// Writes `value` as pretty JSON to `path`.
pub fn write_json(path: &Path, value: &impl Serialize) -> std::io::Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    text.push('\n');
    write_whole(path, text.as_bytes())
}

/// Writes `bytes` to `path` whole or not at all: into a temporary file beside it, then
/// renamed over it (a reader never sees half a file, a failed write leaves none). The
/// folder is created if it went missing meanwhile. Errors name the path.
pub fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let named =
        |e: std::io::Error| std::io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(named)?;
    }
    let mut partial = path.as_os_str().to_owned();
    partial.push(format!(".partial-{}", std::process::id()));
    let partial = std::path::PathBuf::from(partial);
    let written = std::fs::write(&partial, bytes).and_then(|()| std::fs::rename(&partial, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written.map_err(named)
}

/// Writes `error.csv`: a header `t,e_Dx` and one row per tick.
pub fn write_error_csv(path: &Path, rows: &[(f64, f64)]) -> std::io::Result<()> {
    let mut out = Vec::with_capacity(24 * (rows.len() + 1));
    writeln!(out, "t,e_Dx")?;
    for (t, e) in rows {
        writeln!(out, "{t},{e}")?;
    }
    write_whole(path, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `simulate` prints of an ending is what `summary.json` says.
    #[test]
    fn an_ending_prints_as_its_json_name() {
        for e in [
            Ending::Covered,
            Ending::TimeCap,
            Ending::AllAgentsDead,
            Ending::Interrupted,
        ] {
            assert_eq!(serde_json::to_string(&e).unwrap(), format!("\"{e}\""));
        }
    }

    #[test]
    fn files_are_written_whole_and_errors_name_the_path() {
        let dir = std::env::temp_dir().join(format!("outcome-whole-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let file = dir.join("deeper").join("a.json");
        write_whole(&file, b"one").unwrap();
        write_whole(&file, b"two").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(file.parent().unwrap()).unwrap().collect();
        assert_eq!(names.len(), 1, "no partial file is left");
        // A folder in the way of the file: refused, naming it, and nothing left.
        let blocked = dir.join("deeper");
        let err = write_whole(&blocked, b"x").unwrap_err();
        assert!(
            err.to_string().contains(&blocked.display().to_string()),
            "{err}"
        );
        assert_eq!(std::fs::read_dir(&blocked).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
