//! The in-process simulator: a whole team (every robot's coverage core and the rapier2d
//! world) stepped in lock step in one process, with no inter-process communication; and the
//! Monte-Carlo experiment of Section IV (many random starts per strategy, in parallel).
//!
//! A tick, the same in this simulator and in the multi-process swarm:
//! 1. every robot meets the peers within `r_c`, reading their states of this tick
//!    (position, objective cell, maps): maps are merged, the conflict rule applied;
//! 2. every robot chooses its objective and computes its action (5)-(11), (22);
//! 3. the world moves every robot by its command (one tick of sub-steps);
//! 4. every robot integrates its own coverage (1) along the way, and the team's true
//!    coverage and the domain error (4) are updated.

#![forbid(unsafe_code)]

//!
//! What a run gives (its summary, trace and statistics) is the `outcome` crate's, shared
//! with the swarm's monitor and the figures.

mod experiment;
pub mod robot_time;
mod simulation;

pub use experiment::Experiment;
pub use outcome::run_seed;
pub use robot_time::{Activity, RobotTime};
pub use simulation::{SimError, Simulation, TickReport};
