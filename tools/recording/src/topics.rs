//! The recording's topics, named once for the writer, the reader and the docs.

/// A topic of a recording (see the crate's table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topic {
    Coverage,
    CoverageRobots,
    Robots,
    Team,
    SnapshotTeam,
    SnapshotRobots,
    Log,
}

impl Topic {
    pub const fn name(self) -> &'static str {
        match self {
            Topic::Coverage => "/coverage",
            Topic::CoverageRobots => "/coverage/robots",
            Topic::Robots => "/robots",
            Topic::Team => "/team",
            Topic::SnapshotTeam => "/snapshot/team",
            Topic::SnapshotRobots => "/snapshot/robots",
            Topic::Log => "/log",
        }
    }
}

/// The topic of robot `i`'s merged map at the snapshots.
pub fn snapshot_robot(i: usize) -> String {
    format!("/snapshot/robot/{i}")
}

/// The robot whose merged map `topic` holds, if it is such a topic.
pub fn snapshot_robot_of(topic: &str) -> Option<usize> {
    topic.strip_prefix("/snapshot/robot/")?.parse().ok()
}

/// The frame every grid and scene entity is in: the domain, origin at its corner `(0, 0)`.
pub const FRAME: &str = "domain";

/// The metadata record of a recording.
pub const METADATA: &str = "run";

/// The attachment holding the scenario.
pub const SCENARIO_ATTACHMENT: &str = "scenario.toml";
