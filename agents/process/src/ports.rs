//! The agent's iceoryx2 ports.

use protocol::services::{ClockSubscriber, IpcListener, IpcNotifier, ReportPublisher};
use protocol::{IpcError, Report, Swarm, SwarmId};

/// The ports an agent speaks on (the clock it follows is the follower's).
pub(crate) struct Ports {
    reports: ReportPublisher,
    wake_world: IpcNotifier,
    /// Last: the node outlives its ports.
    pub(crate) swarm: Swarm,
}

impl Ports {
    /// Robot `me`'s agent's ports in swarm `id`, and the clock and wake-ups it follows.
    pub(crate) fn open(
        id: &SwarmId,
        me: usize,
        team: usize,
        tiles: usize,
        rejoin: bool,
    ) -> Result<(Ports, (ClockSubscriber, IpcListener)), IpcError> {
        let swarm = Swarm::join(id, &protocol::messages::agent_node(me), team, tiles)?;
        if rejoin {
            // The killed process's node is dead, its ports may linger: reclaimed before this
            // one opens its own (nobody else looks for dead nodes when a node is made).
            swarm.node().try_cleanup_dead_nodes();
        }
        let clock = (swarm.clock_subscriber()?, swarm.from_world_listener()?);
        let ports = Ports {
            reports: swarm.report_publisher()?,
            wake_world: swarm.to_world_notifier()?,
            swarm,
        };
        Ok((ports, clock))
    }

    /// Sends `report` to the world and wakes it.
    pub(crate) fn report(&self, report: Report) -> Result<(), String> {
        self.reports
            .send_copy(report)
            .map_err(|e| format!("reporting to the world: {e:?}"))?;
        self.wake_world
            .notify()
            .map_err(|e| format!("waking the world: {e:?}"))?;
        Ok(())
    }
}
