//! The referee role: attaches to a running swarm and aggregates the true team coverage
//! from the agents' own maps, as they publish them, into the domain error `e_Dx` (4), live,
//! exactly as the simulator keeps it (`outcome::Tally`, `coverage::TeamCoverage`). The
//! referee (the one `swarm run` starts, beside a standby) also takes part in the lock step:
//! the world waits for its verdict every tick and stops the run at completion. A monitor
//! without that part follows a run, records it, or draws it. `swarm monitor` is its
//! command line.
//!
//! | file | what |
//! |---|---|
//! | `monitor.rs` | [`monitor`]: the clock followed to the run's end; a tick's `STATES` read top to bottom |
//! | `aggregate.rs` | the team's coverage and the run's tally, tick by tick |
//! | `role.rs` | [`Role`]: follower, referee, standby; what a clock says of each |
//! | `observed.rs` | [`Observed`]: what was seen; [`SwarmSummary`] and the files it is written to |
//!
//! Following a run needs a world's clock and the agents' samples in shared memory, so the
//! role is tested as processes (`tests/` at the workspace's top).

mod aggregate;
mod monitor;
mod observed;
mod role;

pub use monitor::{Checkpoint, Following, monitor};
pub use observed::{Attachment, Observed, SwarmSummary, write_outputs};
pub use role::Role;
