//! The referees' verdict on a tick: whether coverage is complete, as the referee monitor
//! (and its standby, while both live) computes it from every robot's own map.

use std::time::{Duration, Instant};

use protocol::messages::{MONITOR, REFEREE_NODES, STANDBY};

use crate::hearing;
use crate::ports::Ports;
use crate::roll::Roll;
use crate::waiting::{NODE_CHECK_EVERY, wait_until};

/// How long the world waits for a live referee monitor's verdict past the phase deadline.
const REFEREE_PATIENCE: Duration = Duration::from_secs(60);

/// Which referees a run has.
#[derive(Clone, Copy)]
pub(crate) struct Referees {
    pub(crate) referee: bool,
    pub(crate) standby: bool,
}

/// The referees' verdict on `tick`: whether coverage is complete. A referee that is alive
/// but late (stopped, swapped out, descheduled) is waited for, up to [`REFEREE_PATIENCE`];
/// a dead one is left out, and the run goes on with the other. Only the loss of both, one
/// later than that, or a disagreement ends the run (the error).
pub(crate) fn verdict(
    ports: &Ports,
    roll: &mut Roll,
    tick: u64,
    referees: Referees,
) -> Result<bool, String> {
    // Only a referee still silent after a wait is looked for.
    let entered = Instant::now();
    let mut waited = false;
    loop {
        if waited {
            leave_out_dead_referees(ports, roll, tick);
        }
        if roll.verdicts_in(tick)
            || entered.elapsed() >= REFEREE_PATIENCE
            || !roll.referee_live.iter().any(|l| *l)
            || ports.swarm.termination_requested()
        {
            break;
        }
        wait_until(ports, roll, Instant::now() + NODE_CHECK_EVERY, |r| {
            r.verdicts_in(tick)
        })?;
        waited = true;
    }
    roll.phase_wait[2] += entered.elapsed();
    if referees.referee && !roll.referee_live.iter().any(|l| *l) {
        return Err(format!(
            "the referee monitor{} died before {} verdict on tick {tick}",
            if referees.standby {
                " and its standby"
            } else {
                ""
            },
            if referees.standby { "their" } else { "its" }
        ));
    }
    if !roll.verdicts_in(tick) {
        return Err(format!(
            "the referee monitor gave no verdict on tick {tick} within {} s",
            REFEREE_PATIENCE.as_secs()
        ));
    }
    let verdicts: Vec<bool> = (0..2)
        .filter(|&k| roll.referee_live[k])
        .filter_map(|k| roll.verdict[k].map(|v| v.1))
        .collect();
    if verdicts.windows(2).any(|w| w[0] != w[1]) {
        return Err(format!(
            "the referee monitor and its standby disagree on tick {tick}"
        ));
    }
    Ok(verdicts.first().copied().unwrap_or(false))
}

/// A live referee still silent on `tick` whose process is gone takes no part any more.
fn leave_out_dead_referees(ports: &Ports, roll: &mut Roll, tick: u64) {
    for k in 0..REFEREE_NODES.len() {
        if roll.referee_live[k]
            && roll.verdict[k].is_none_or(|v| v.0 != tick)
            && roll.referee_watch[k].gone(&ports.swarm)
        {
            roll.referee_live[k] = false;
            // The ports it held (its subscriptions to every robot) are reclaimed.
            ports.swarm.node().try_cleanup_dead_nodes();
            if roll.referee_live.iter().any(|l| *l) {
                tracing::warn!(
                    tick,
                    "{} died at tick {tick}; the run goes on with the other referee",
                    hearing::who([MONITOR, STANDBY][k])
                );
            }
        }
    }
}
