//! What a monitor is to its swarm, and what a clock says of it.

use protocol::messages::{MONITOR, REFEREE_NODES, STANDBY, Standing};
use protocol::{ClockHeader, SwarmId};

/// What a monitor is to its swarm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Follows the run; the world does not wait for it.
    Follower,
    /// The referee: the world waits for its verdict every tick.
    Referee,
    /// The referee's standby: gives the same verdicts, and carries the run on if the
    /// referee dies.
    Standby,
}

impl Role {
    /// Its node's name and the robot id its reports go under.
    pub(crate) fn identity(self) -> (String, u32) {
        match self {
            Role::Follower => (format!("monitor-{}", std::process::id()), MONITOR),
            Role::Referee => (REFEREE_NODES[0].to_string(), MONITOR),
            Role::Standby => (REFEREE_NODES[1].to_string(), STANDBY),
        }
    }
}

impl Role {
    /// What a clock says of a monitor in this role of swarm `id`: a follower takes no part,
    /// so is always taken; a referee is taken once the clock names its process in its part,
    /// and refused if it names another.
    pub(crate) fn standing_of(self, id: SwarmId) -> impl Fn(&ClockHeader) -> Standing {
        let pid = std::process::id();
        move |h| {
            let k = match self {
                Role::Follower => return Standing::Taken,
                Role::Referee => 0,
                Role::Standby => 1,
            };
            match h.referee_pids[k] {
                0 => Standing::Unnamed,
                p if p == pid => Standing::Taken,
                p => Standing::Refused(format!(
                    "swarm {} has its {} already (pid {p}): this one was refused (`swarm \
                     monitor` without --referee follows a run without taking part)",
                    id.as_str(),
                    if self == Role::Standby {
                        "standby referee"
                    } else {
                        "referee"
                    }
                )),
            }
        }
    }
}
