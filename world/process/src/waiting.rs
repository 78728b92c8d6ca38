//! The world's waits: reports taken in until a condition holds or a time passes, every
//! wait bounded, and a wait long enough to be a dead agent's looked into.

use std::time::{Duration, Instant};

use crate::hearing;
use crate::ports::Ports;
use crate::roll::Roll;

/// How long a wait goes before the world asks iceoryx2 which agents' processes are alive.
pub(crate) const NODE_CHECK_EVERY: Duration = Duration::from_millis(200);

/// Processes reports until `done` holds or `until` passes (or a termination request); the
/// longest wait of the run is noted.
pub(crate) fn wait_until(
    ports: &Ports,
    roll: &mut Roll,
    until: Instant,
    done: impl Fn(&Roll) -> bool,
) -> Result<(), String> {
    let entered = Instant::now();
    let result = wait_loop(ports, roll, until, &done);
    if roll.started && entered.elapsed() > roll.longest_wait.0 {
        roll.longest_wait = (entered.elapsed(), roll.last_tick);
    }
    result
}

fn wait_loop(
    ports: &Ports,
    roll: &mut Roll,
    until: Instant,
    done: &impl Fn(&Roll) -> bool,
) -> Result<(), String> {
    let mut checked = Instant::now();
    loop {
        hearing::drain(&ports.reports, roll);
        if done(roll) {
            return Ok(());
        }
        let now = Instant::now();
        if now >= until || ports.swarm.termination_requested() {
            return Ok(());
        }
        // A wait this long may be a dead agent: its ended process says so before the
        // deadline does.
        if now - checked > NODE_CHECK_EVERY {
            checked = now;
            mark_gone(ports, roll);
            if done(roll) {
                return Ok(());
            }
        }
        let wait = (until - now).min(Duration::from_millis(100));
        ports
            .swarm
            .wait(&ports.listener, wait)
            .map_err(|e| e.to_string())?;
    }
}

/// Marks dead the live agents whose process is gone.
fn mark_gone(ports: &Ports, roll: &mut Roll) {
    // At most one listing for all (and none once every live agent is watched); a listing
    // that failed says nothing.
    let mut listing = None;
    let mut any_gone = false;
    for i in 0..roll.team() {
        if roll.alive[i] && roll.watch[i].gone_in(&ports.swarm, &mut listing) {
            roll.alive[i] = false;
            any_gone = true;
            tracing::warn!(agent = i, "agent {i}'s process is gone: its robot stops");
        }
    }
    if any_gone {
        // Its ports are reclaimed here (the swarm's iceoryx2 does not look for dead nodes at
        // every open: `SwarmId::config`).
        ports.swarm.node().try_cleanup_dead_nodes();
    }
}

/// The end of a lock-step phase of `tick`: `false` when a termination was requested;
/// otherwise the agents that `missed` their `what` are marked dead and `true`.
pub(crate) fn close_phase(
    ports: &Ports,
    roll: &mut Roll,
    tick: u64,
    missed: impl Fn(&Roll, usize) -> bool,
    what: &str,
) -> bool {
    if ports.swarm.termination_requested() {
        return false;
    }
    roll.mark_dead(tick, missed, what);
    true
}
