//! What a referee or monitor saw of a run, and the files it is written to: the swarm's
//! `summary.json` ([`SwarmSummary`]), `error.csv`, the trace.

use std::path::Path;

use anyhow::{Context, Result};
use outcome::{RunSummary, Trace};
use protocol::{Swarm, SwarmId};
use scenario::Scenario;

/// What a monitor saw of a run.
pub struct Observed {
    pub summary: RunSummary,
    /// The recorded trace, when recording.
    pub trace: Option<Trace>,
    /// The monitor's own log lines, for the recording's `/log` (set by whoever kept them).
    pub log: Vec<logs::KeptLine>,
    /// Lock-step ticks per second, from the first tick seen to the end (no start-up).
    pub ticks_per_second: f64,
    pub errors: Vec<(f64, f64)>,
    pub alive: Vec<bool>,
    pub dropped: u64,
    /// The first tick seen: above 0, the monitor attached late and its figures (path,
    /// times, ticks, the error curve) cover the run from there on only.
    pub first_tick: u64,
    /// A standby referee's: the referee it stood by for was gone at the end (it then
    /// writes the outputs).
    pub promoted: bool,
    /// The monitor's node, kept until its outputs are written: a standby takes the
    /// referee's node going away for its end (with 256 agents a referee's last write was
    /// seen as its death, and both wrote). Dropped after the node, the swarm's cleanup.
    pub attachment: Option<Attachment>,
}

/// A monitor's node in its swarm and the swarm's cleanup if it is the last one out, in the
/// order they go.
pub struct Attachment {
    pub(crate) _swarm: Swarm,
    pub(crate) _cleanup: protocol::LastOneOut,
}

/// A swarm's `summary.json`: the `simulate` contract plus the swarm's own keys.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SwarmSummary {
    #[serde(flatten)]
    pub run: RunSummary,
    pub wall_seconds: f64,
    pub lockstep_ticks_per_second: f64,
    pub swarm: String,
    pub agents_alive_at_end: Vec<bool>,
    pub invalid_messages_dropped: u64,
    /// The first tick the monitor saw, and whether that was after the run's start: a
    /// monitor attached late knows the run from there on only (its path, times and error
    /// curve are of that part; its error at the first ticks is 1 until it has the maps).
    #[serde(default)]
    pub first_tick: u64,
    #[serde(default)]
    pub partial: bool,
    pub scenario: Scenario,
}

impl SwarmSummary {
    /// Reads the `summary.json` a monitor wrote.
    pub fn read(path: &Path) -> Result<SwarmSummary> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))
    }
}

/// Writes `summary.json` ([`SwarmSummary`]) and `error.csv`, and the trace if recorded.
pub fn write_outputs(
    out: &Path,
    observed: &Observed,
    scenario: &Scenario,
    wall: f64,
    swarm: &SwarmId,
) -> Result<()> {
    let summary = SwarmSummary {
        run: observed.summary.clone(),
        wall_seconds: wall,
        lockstep_ticks_per_second: observed.ticks_per_second,
        swarm: swarm.as_str().to_string(),
        agents_alive_at_end: observed.alive.clone(),
        invalid_messages_dropped: observed.dropped,
        first_tick: observed.first_tick,
        partial: observed.first_tick > 0,
        scenario: scenario.clone(),
    };
    // summary.json last: a write that fails (a full disk) leaves the summary of the last
    // outputs written whole, whose error curve is there too.
    outcome::write_error_csv(&out.join("error.csv"), &observed.errors)?;
    if let Some(trace) = &observed.trace {
        recording::write_trace(&out.join(recording::FILE_NAME), trace, &observed.log)?;
    }
    outcome::write_json(&out.join("summary.json"), &summary)?;
    Ok(())
}
