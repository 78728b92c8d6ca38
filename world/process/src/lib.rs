//! The world role: the swarm's physics process. It builds the rapier2d world of a scenario
//! and runs it in lock step with one agent process per robot over iceoryx2: publish the
//! poses of tick `k`, wait (woken by events) until every live agent has published its
//! state, say so, wait for every live agent's command (and the referee monitor's verdict),
//! step, repeat ([`LockStep::tick`], read top to bottom). Under the scenario's
//! `team.exchange = "next_tick"` the agents do the whole tick at the poses: the world waits
//! for their commands, then tells the monitors alone that the states are out and waits for
//! the verdict. An agent that misses a deadline is marked dead and its robot stops; the
//! rest go on.
//!
//! | file | what |
//! |---|---|
//! | `args.rs` | [`WorldArgs`]: the command line, and its argv for whoever starts a world |
//! | `lock_step.rs` | [`LockStep`]: start-up, the tick and its phases, the end |
//! | `roll.rs` | `Roll`: what the world knows of every process of the run |
//! | `hearing.rs` | the reports it takes in, by sender |
//! | `waiting.rs` | waits for reports, bounded, watching for dead processes |
//! | `referees.rs` | the referees' verdict on a tick |
//! | `ports.rs` | the world's iceoryx2 ports and the clock it publishes |
//!
//! Driving a tick needs the agents' and referees' processes (or code speaking for them over
//! iceoryx2), so the role is tested as processes (`tests/` at the workspace's top); the
//! physics it steps is `world_physics`, tested on its own.

mod args;
mod hearing;
mod lock_step;
mod ports;
mod referees;
mod roll;
mod waiting;

pub use args::WorldArgs;
pub use lock_step::LockStep;

/// Runs a world to the end of its run: start-up, every tick, the end said to everybody.
pub fn run(args: &WorldArgs) -> Result<(), String> {
    let mut lock_step = LockStep::start(args)?;
    let outcome = loop {
        match lock_step.tick() {
            Ok(None) => {}
            Ok(Some(why)) => break Ok(why),
            Err(e) => break Err(e),
        }
    };
    lock_step.finish(outcome)
}
