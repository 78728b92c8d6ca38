//! The swarm's shared contract over iceoryx2: the zero-copy message types, the validation
//! of everything read from shared memory, every service definition with its QoS sized from
//! the team, and the per-swarm namespace. Every process (world, agents, monitors) uses this
//! crate and builds no service of its own.
//!
//! A tick in lock step (`k` = tick):
//! 1. world → clock `POSES(k)`: every robot's pose; agents integrate their coverage up to
//!    it and publish their state of tick `k` (position, objective cell, their maps as a
//!    delta: only the tiles the peers in range may lack, see [`delta`]), then report
//!    `STATE`;
//! 2. world → clock `STATES(k)` once every live agent has: agents meet the peers in range
//!    (reading their states from shared memory), act, and report `COMMAND`; the referee
//!    monitor aggregates the agents' own maps into `e_Dx` and reports its verdict;
//! 3. the world steps the physics with the commands, or announces `OVER`.

pub mod argv;
pub mod bounds;
pub mod delta;
pub mod error;
pub mod follow;
pub mod futex_event;
pub mod invalid;
pub mod live_nodes;
pub mod messages;
pub mod namespace;
pub mod node_watch;
pub mod said;
pub mod services;

pub use follow::{ClockFollower, Followed, Patience};
pub use messages::{ClockHeader, Invalid, Phase, Report, RobotPose, StateHeader, phase, report};
pub use namespace::{LastOneOut, SwarmId};
pub use node_watch::NodeWatch;
pub use said::{AgentSaid, LauncherSaid, RefereeSaid, RefereeSeat, Said};
/// The iceoryx2 service type of every port of a swarm ([`futex_event::Service`]).
pub type SwarmService = futex_event::Service;
pub use services::{IpcError, StateInbox, StateMemory, StateOutbox, Swarm};

#[cfg(test)]
mod tests;
