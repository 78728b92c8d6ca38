//! The world's figures of a run's lock step (`world --stats FILE`), read by `swarm bench
//! run` and the tests: one struct, written and read through serde.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// How long the world waited in each phase of the lock step, over a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LockStepStats {
    /// Ticks run.
    pub ticks: u64,
    /// Mean wait per tick for every live agent's state.
    pub mean_wait_states_us: f64,
    /// Mean wait per tick for every live agent's command.
    pub mean_wait_commands_us: f64,
    /// Mean wait per tick for the referees' verdicts once every command was in.
    pub mean_wait_verdicts_us: f64,
    /// The longest wait of one phase after start-up.
    pub longest_wait_ms: f64,
    /// The tick of that longest wait.
    pub longest_wait_tick: u64,
}

impl LockStepStats {
    /// Writes the figures as JSON, whole or not at all.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        crate::write_json(path, self)
    }

    /// Reads figures a world wrote; the error names the file.
    pub fn load(path: &Path) -> Result<LockStepStats, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_read_back_as_written_and_a_bad_file_is_named() {
        let dir = std::env::temp_dir().join(format!("lock-step-{}", std::process::id()));
        let path = dir.join("stats.json");
        let stats = LockStepStats {
            ticks: 4191,
            mean_wait_states_us: 61.5,
            mean_wait_commands_us: 88.25,
            mean_wait_verdicts_us: 3.0,
            longest_wait_ms: 12.5,
            longest_wait_tick: 17,
        };
        stats.save(&path).unwrap();
        assert_eq!(LockStepStats::load(&path).unwrap(), stats);
        std::fs::write(&path, "{\"ticks\": 3}").unwrap();
        let e = LockStepStats::load(&path).unwrap_err();
        assert!(
            e.contains("stats.json") && e.contains("missing field"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(dir);
    }
}
