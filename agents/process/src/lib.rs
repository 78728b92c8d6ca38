//! The agent role: one robot of a coverage swarm as a process. It owns the robot's
//! collection of maps and its controller (the `coverage` core) and, in lock step with the
//! `world` process over iceoryx2: integrates its own coverage up to each tick's pose,
//! publishes its state (position, objective cell, and of its maps only the tiles that the
//! peers in range may lack: `protocol::delta`), reads the states of the peers within `r_c`
//! zero-copy from shared memory and merges them, applies the control law and sends its
//! velocity command.
//!
//! Which copy of a peer's map is merged at tick `k` is the one the peer published for tick
//! `k` (for tick `k − 1` under the scenario's `team.exchange = "next_tick"`, where the
//! whole tick is done at the poses, in one lock-step phase), whatever the scheduling: every
//! sample is labelled with its tick.
//!
//! | file | what |
//! |---|---|
//! | `args.rs` | [`AgentArgs`]: the command line, and its argv for whoever starts an agent |
//! | `robot.rs` | `Robot`: the agent's tick, `Robot::on_poses` (advance, publish) and `Robot::on_states` (meet, act, command) |
//! | `ports.rs` | the agent's iceoryx2 ports |
//!
//! The clock is followed by `protocol::ClockFollower`, as the referee follows it. Driving
//! a tick needs a world's clock and the peers' samples in shared memory, so the role is
//! tested as processes (`tests/` at the workspace's top); the core it drives is
//! `coverage`, tested on its own.

mod args;
mod ports;
mod robot;

use std::time::Duration;

use protocol::messages::Standing;
use protocol::{ClockFollower, Followed, Patience, Phase, Report, SwarmId};
use scenario::Scenario;

pub use args::AgentArgs;
use robot::Robot;

use ports::Ports;

/// How many `--world-timeout-s` an agent waits for its world's node to appear before it
/// gives up (20 s by default).
const WORLD_CHECKS: u32 = 20;

/// Runs an agent to the end of its run (the world's `OVER`); an error if the world is gone,
/// never appeared, the agent was refused, or it was asked to end.
pub fn run(args: &AgentArgs) -> Result<(), String> {
    let scenario = Scenario::load(args.scenario.as_deref())?;
    let team = scenario.team.robots;
    if args.id >= team {
        return Err(format!(
            "--id {} does not exist in a team of {team}",
            args.id
        ));
    }
    let id = SwarmId::new(&args.swarm)?;
    let digest = scenario.digest();
    let _cleanup = protocol::LastOneOut(id.clone());
    let tiles = scenario.build_domain().grid().tile_count();
    let (ports, subscriptions) =
        Ports::open(&id, args.id, team, tiles, args.rejoin).map_err(|e| e.to_string())?;
    let mut robot = Robot::new(scenario, &ports, args)?;
    let timeout = Duration::from_secs_f64(args.world_timeout_s);
    let patience = Patience {
        silence: timeout,
        world_wait: timeout * WORLD_CHECKS,
        wake_wait: Duration::from_millis(100),
    };
    let me = args.id;
    let mut clock = ClockFollower::new(
        subscriptions,
        (team, digest, &id),
        Box::new(standing_of(me, id.clone())),
        patience,
    );
    // Until the world answers this process by its pid. That the run started is not
    // enough: it started on another process's hello if this one's were lost (a second
    // process for one robot would run unnoticed), or on a dead process's (this one takes
    // its robot).
    let hello = || ports.report(Report::hello(me as u32, digest));
    loop {
        match clock.next(&ports.swarm, Some(&hello))? {
            Followed::Clock(phase, sample) => {
                let tick = sample.user_header().tick;
                match phase {
                    Phase::Over => {
                        robot.say_what_was_lost(clock.dropped());
                        return Ok(());
                    }
                    Phase::Poses { full_states } => {
                        robot.on_poses(&ports, tick, sample.payload(), full_states)?
                    }
                    Phase::States => robot.on_states(&ports, tick, sample.payload())?,
                    Phase::Kill { .. } => {} // a fault being injected elsewhere
                }
            }
            Followed::WorldGone => return Err("the world process is gone; stopping".into()),
            Followed::WorldEndedBeforeStart => {
                return Err(format!(
                    "the world process of swarm {} ended before it started the run",
                    id.as_str()
                ));
            }
            Followed::NoWorld => {
                return Err(format!(
                    "no world process of swarm {} appeared within {:.1} s",
                    id.as_str(),
                    patience.world_wait.as_secs_f64()
                ));
            }
            Followed::Terminated => return Err("terminated by signal".into()),
        }
    }
}

/// What a clock says of robot `me`'s agent: taken once it names this process for the
/// robot; refused when the poses name another live process for it.
fn standing_of(
    me: usize,
    swarm: SwarmId,
) -> impl Fn(&protocol::ClockHeader, &[protocol::RobotPose], Phase) -> Standing {
    let pid = std::process::id();
    move |_, poses, phase| {
        let mine = poses[me];
        if mine.pid == pid {
            Standing::Taken
        } else if matches!(phase, Phase::Poses { .. }) && mine.alive != 0 && mine.pid != 0 {
            Standing::Refused(format!(
                "robot {me} of swarm {} is run by another agent process (pid {}): this one \
                 was refused (each --id may run once)",
                swarm.as_str(),
                mine.pid
            ))
        } else {
            Standing::Unnamed
        }
    }
}
