//! A run recorded as MCAP, the file format of rosbag2 and of Foxglove, with Foxglove's
//! well-known schemas, so that a recording opens in Foxglove, Lichtblick or rerun as it is:
//!
//! | topic | schema | what, when |
//! |---|---|---|
//! | `/coverage` | `foxglove.Grid` | the team's coverage `Λ` as a fraction of `Λ*` (field `coverage`, 0-255) and the walls (field `wall`, 255 where blocked), every `frame_every` time units |
//! | `/robots` | `foxglove.SceneUpdate` | every robot as a disc, its actuator's range `R`, a line to its objective `p_i^obj` (22), every recorded tick |
//! | `/team` | JSON | `e_Dx` (4) and every robot's record of the tick: position, `u_i` (11) and its local and global components (10), objective and its cell (Fig. 4's data) |
//! | `/coverage/robots` | JSON | the robots' positions and objectives at each `/coverage` grid (the animation's dots) |
//! | `/snapshot/team`, `/snapshot/robot/<i>` | `foxglove.Grid` | at the snapshot times: `Λ` and every robot's merged map (field `coverage`, float32; Figs. 5 and 6) |
//! | `/snapshot/robots` | JSON | the robots' positions at each snapshot |
//! | `/log` | `foxglove.Log` | the recording process's log lines (`swarm simulate`'s; under `swarm run`, the referee's), at the time of the tick each names |
//!
//! Every message is stamped with its tick's time (one time unit = one second), so that the
//! same scenario and seed give the same messages from `swarm simulate` and `swarm run`
//! (the `/log` lines aside: each process logs its own). The scenario is an attachment
//! (`scenario.toml`) and, with the seed and the completion time, the metadata record
//! `run`.
//!
//! [`Recording`] writes one (record by record, as the run goes, or a whole
//! [`outcome::Trace`] at once with [`write_trace`]); [`read`] reads one back into an
//! `outcome::Trace` for the figures, checked as a trace is. [`Live`] serves the same
//! channels over the Foxglove WebSocket protocol while a run goes (an
//! [`outcome::RecordSink`] of the run's recorder).

mod live;
mod messages;
mod publisher;
mod reader;
mod scene;
mod topics;
mod writer;

pub use live::{DEFAULT_ADDRESS, Live, recorder};
pub use reader::{from_bytes, read};
pub use topics::Topic;
pub use writer::{Recording, write_trace};

/// The file a run's recording is written to, in its output folder.
pub const FILE_NAME: &str = "run.mcap";

/// Why a recording could not be written or read.
#[derive(Debug)]
pub struct RecordingError(pub String);

impl std::fmt::Display for RecordingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RecordingError {}

#[cfg(test)]
mod tests;
