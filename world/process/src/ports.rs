//! The world's iceoryx2 ports, and the clock it publishes on them.

use coverage::Exchange;
use protocol::services::{ClockPublisher, IpcListener, IpcNotifier, ReportSubscriber};
use protocol::{IpcError, RobotPose, Swarm, SwarmId, phase};
use world_physics::World;

use crate::roll::Roll;

/// The world's ports.
pub(crate) struct Ports {
    clock: ClockPublisher,
    pub(crate) reports: ReportSubscriber,
    /// Wakes the agents (and the launcher) and, apart, the monitors.
    wake: IpcNotifier,
    wake_monitors: IpcNotifier,
    /// Whether the agents read the `STATES` phase (they do not when they meet the states
    /// at the next tick: it is then the monitors' alone, and wakes only them).
    agents_read_states: bool,
    pub(crate) listener: IpcListener,
    /// Last: the node outlives its ports.
    pub(crate) swarm: Swarm,
}

impl Ports {
    pub(crate) fn open(
        id: &SwarmId,
        team: usize,
        tiles: usize,
        exchange: Exchange,
    ) -> Result<Ports, IpcError> {
        let swarm = Swarm::join(id, "world", team, tiles)?;
        Ok(Ports {
            clock: swarm.clock_publisher()?,
            reports: swarm.report_subscriber()?,
            wake: swarm.from_world_notifier()?,
            wake_monitors: swarm.to_monitors_notifier()?,
            agents_read_states: exchange == Exchange::SameTick,
            listener: swarm.to_world_listener()?,
            swarm,
        })
    }

    /// Publishes phase `phase` of tick `tick` with every robot's pose.
    pub(crate) fn publish(
        &self,
        world: &World,
        roll: &Roll,
        tick: u64,
        phase: u32,
    ) -> Result<(), String> {
        self.publish_subject(world, roll, (tick, phase), 0, 0)
    }

    /// Publishes a clock sample: the phase, its subject (the agent of a `KILL`), its flags
    /// (`FULL_STATES`), the referees' pids and the scenario's digest, then wakes who reads
    /// it.
    pub(crate) fn publish_subject(
        &self,
        world: &World,
        roll: &Roll,
        (tick, phase): (u64, u32),
        subject: u32,
        flags: u32,
    ) -> Result<(), String> {
        let mut sample = self
            .clock
            .loan_slice_uninit(world.len())
            .map_err(|e| format!("loaning a clock sample: {e:?}"))?;
        let h = sample.user_header_mut();
        h.tick = tick;
        h.phase = phase;
        h.robots = world.len() as u32;
        h.subject = subject;
        h.flags = flags;
        h.referee_pids = roll.referee_pid.map(|p| p.unwrap_or(0));
        h.digest = roll.digest;
        let sample = sample.write_from_fn(|i| {
            let p = world.robot(i).position;
            RobotPose {
                x: p.x,
                y: p.y,
                alive: u32::from(roll.alive[i]),
                pid: roll.pid[i].unwrap_or(0),
            }
        });
        sample
            .send()
            .map_err(|e| format!("sending the clock: {e:?}"))?;
        if phase != phase::STATES || self.agents_read_states {
            self.wake
                .notify()
                .map_err(|e| format!("waking the swarm: {e:?}"))?;
        }
        self.wake_monitors
            .notify()
            .map_err(|e| format!("waking the monitors: {e:?}"))?;
        Ok(())
    }
}
