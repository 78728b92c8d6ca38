//! Transport 1: the project's delta exchange over iceoryx2 shared memory.

use std::time::{Duration, Instant};

use crate::{ExchangeAgent, LockStep, WorkerArgs, cpu_seconds};
use anyhow::{Result, anyhow, bail};
use protocol::delta;
use protocol::messages::{check_clock, check_report, check_state};
use protocol::services::Hello;
use protocol::{Phase, Report, StateHeader, Swarm, SwarmId, phase, report};

pub(crate) struct IceoryxCoordinator {
    pub(crate) clock: protocol::services::ClockPublisher,
    pub(crate) reports: protocol::services::ReportSubscriber,
    pub(crate) wake: protocol::services::IpcNotifier,
    pub(crate) listener: protocol::services::IpcListener,
    pub(crate) swarm: Swarm,
    pub(crate) team: usize,
}

pub(crate) struct IceoryxLockStep(pub(crate) IceoryxCoordinator);

/// How long any agent may take for one phase.
pub(crate) const PHASE_DEADLINE: Duration = Duration::from_secs(60);

impl IceoryxLockStep {
    pub(crate) fn publish(&self, tick: u64, phase: u32) -> Result<()> {
        let c = &self.0;
        let mut sample = c
            .clock
            .loan_slice_uninit(c.team)
            .map_err(|e| anyhow!("{e:?}"))?;
        let h = sample.user_header_mut();
        h.tick = tick;
        h.phase = phase;
        h.robots = c.team as u32;
        sample
            .write_from_fn(|_| protocol::RobotPose {
                x: 50.0,
                y: 50.0,
                alive: 1,
                pid: 0,
            })
            .send()
            .map_err(|e| anyhow!("{e:?}"))?;
        c.wake.notify().map_err(|e| anyhow!("{e:?}"))?;
        Ok(())
    }

    /// Waits for a report of `kind` for `tick` from every agent.
    pub(crate) fn collect(&self, tick: u64, kind: u32) -> Result<Vec<f64>> {
        let c = &self.0;
        let mut got: Vec<Option<f64>> = vec![None; c.team];
        let until = Instant::now() + PHASE_DEADLINE;
        while got.iter().any(Option::is_none) {
            while let Some(s) = c.reports.receive().map_err(|e| anyhow!("{e:?}"))? {
                let r: Report = *s.payload();
                if check_report(&r, c.team).is_ok()
                    && r.kind == kind
                    && r.tick == tick
                    && (r.robot as usize) < c.team
                {
                    got[r.robot as usize] = Some(r.amount);
                }
            }
            if got.iter().all(Option::is_some) {
                break;
            }
            if Instant::now() > until || c.swarm.termination_requested() {
                bail!("iceoryx2 agents did not answer at tick {tick}");
            }
            c.swarm.wait(&c.listener, Duration::from_millis(100))?;
        }
        Ok(got.into_iter().map(|v| v.unwrap_or(0.0)).collect())
    }
}

impl LockStep for IceoryxLockStep {
    fn phase(&mut self, tick: u64, read: bool) -> Result<Vec<f64>> {
        if tick == 1 && !read {
            // Every agent says hello first (repeatedly, until the first clock sample).
            self.collect(0, report::HELLO)?;
        }
        let (p, kind) = if read {
            (phase::STATES, report::COMMAND)
        } else {
            (phase::POSES, report::STATE)
        };
        self.publish(tick, p)?;
        self.collect(tick, kind)
    }

    fn end(&mut self, tick: u64) -> Result<Vec<f64>> {
        self.publish(tick, phase::OVER)?;
        self.collect(tick, report::GONE)
    }
}

#[allow(unsafe_code)] // the loaned sample's `assume_init`
pub(crate) fn iceoryx_worker(args: &WorkerArgs, agent: &mut ExchangeAgent) -> Result<()> {
    let id = SwarmId::new(&args.rendezvous).map_err(|e| anyhow!(e))?;
    let _cleanup = protocol::LastOneOut(id.clone());
    let team = args.workload.agents;
    let tiles = agent.tiles();
    let swarm = Swarm::join(&id, &protocol::messages::agent_node(args.id), team, tiles)?;
    let clock = swarm.clock_subscriber()?;
    // Sized for whole collections: the benchmark also sends them.
    let states_out = swarm.state_publisher(args.id, protocol::StateMemory::Reserved)?;
    // Every peer is in range of every other here: each follows all.
    let mut states_in = protocol::StateInbox::new(team);
    states_in.follow(&swarm, |j, _| j != args.id)?;
    let reports = swarm.report_publisher()?;
    let wake = swarm.to_world_notifier()?;
    let listener = swarm.from_world_listener()?;
    let report = |kind: u32, tick: u64, amount: f64| -> Result<()> {
        reports
            .send_copy(Report {
                amount,
                ..Report::new(args.id as u32, kind, tick)
            })
            .map_err(|e| anyhow!("{e:?}"))?;
        wake.notify().map_err(|e| anyhow!("{e:?}"))?;
        Ok(())
    };
    let mut started = false;
    let mut hello = Hello::default();
    let give_up = Instant::now() + PHASE_DEADLINE;
    loop {
        // A report sent before the coordinator subscribed is lost: say hello until it answers.
        if !started && hello.due() {
            report(report::HELLO, 0, 0.0)?;
        }
        swarm.wait(&listener, Hello::wait(started, Duration::from_millis(50)))?;
        while let Some(sample) = clock.receive().map_err(|e| anyhow!("{e:?}"))? {
            let h = *sample.user_header();
            let Ok(phase) = check_clock(&h, sample.payload(), team) else {
                continue;
            };
            started = true;
            match phase {
                Phase::Poses { .. } => {
                    agent.advance(h.tick);
                    let from = agent.plan(h.tick);
                    let written = delta::words(agent.maps(), &from);
                    let mut sample = states_out
                        .loan_slice_uninit(written)
                        .map_err(|e| anyhow!("{e:?}"))?;
                    delta::write(agent.maps(), &from, sample.payload_mut());
                    agent.published();
                    *sample.user_header_mut() = StateHeader {
                        tick: h.tick,
                        robot: args.id as u32,
                        team: team as u32,
                        tiles_per_map: tiles as u32,
                        ..StateHeader::default()
                    };
                    // SAFETY: `delta::write` wrote every word.
                    unsafe { sample.assume_init() }
                        .send()
                        .map_err(|e| anyhow!("{e:?}"))?;
                    report(report::STATE, h.tick, (4 * written) as f64)?;
                }
                Phase::States => {
                    let mut held = Vec::with_capacity(team);
                    for (_, s) in states_in.drain()? {
                        let sh = *s.user_header();
                        if check_state(&sh, s.payload().len(), team, tiles).is_ok()
                            && sh.tick == h.tick
                            && sh.robot as usize != args.id
                        {
                            held.push((sh.robot as usize, s));
                        }
                    }
                    if held.len() != team - 1 {
                        bail!("tick {}: {} of {} samples", h.tick, held.len(), team - 1);
                    }
                    let peers: Vec<(usize, &[u32])> =
                        held.iter().map(|(j, s)| (*j, s.payload())).collect();
                    let updated = agent.take(h.tick, &peers)?;
                    report(report::COMMAND, h.tick, updated as f64)?;
                }
                Phase::Over => {
                    std::hint::black_box(agent.memory());
                    return report(report::GONE, h.tick, cpu_seconds());
                }
                Phase::Kill { .. } => {}
            }
        }
        if !started && Instant::now() > give_up {
            bail!("the benchmark's coordinator did not start");
        }
        if swarm.termination_requested() {
            bail!("terminated by signal");
        }
    }
}
