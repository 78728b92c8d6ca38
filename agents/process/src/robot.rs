//! The agent's tick: at the poses, advance and publish ([`Robot::on_poses`]); at the states,
//! meet, act and command ([`Robot::on_states`]). Under the next-tick exchange the whole
//! tick is done at the poses.

use coverage::{Agent, CellId, Domain, Exchange, Meeting, PeerState, within_range};
use nalgebra::Vector2;
use protocol::delta::{self, Delta, PeerDeltas};
use protocol::messages::check_state;
use protocol::services::StateSample;
use protocol::{Report, RobotPose, StateInbox, StateOutbox, report};
use scenario::Scenario;

use crate::args::AgentArgs;
use crate::ports::Ports;

/// One robot's agent: its core ([`Agent`]) and what it keeps of the lock step.
pub(crate) struct Robot {
    me: usize,
    team: usize,
    tiles: usize,
    /// When the peers' states are met: at the tick they are sent (two phases a tick) or at
    /// the next (one phase: everything is done at the poses).
    exchange: Exchange,
    scenario: Scenario,
    domain: Domain,
    agent: Option<Agent>,
    last_tick: Option<u64>,
    last_action: Option<coverage::Action>,
    rejoin: bool,
    dropped: u64,
    /// What this agent's samples' readers hold at least.
    writer: delta::Writer,
    /// Newer maps of peers that could not be taken (see `coverage::Taken::unreachable`).
    unreachable: u64,
    /// The peers whose states this agent follows ([`Scenario::follow_radius`]).
    inbox: StateInbox,
    /// Where this agent's states go out.
    outbox: StateOutbox,
    follow_radius: f64,
    /// Samples of live peers in range that did not arrive after tick 0.
    missed: u64,
    /// Under [`Exchange::NextTick`]: where the robots were at the last tick (`None`: not
    /// alive then), where the samples met at this one were sent from.
    sent_positions: Vec<Option<Vector2<f64>>>,
}

/// How much farther than [`Scenario::follow_radius`] a followed peer may go before it is dropped
/// (a length).
const UNFOLLOW_SLACK: f64 = 8.0;

fn v2(v: Option<Vector2<f64>>) -> [f64; 2] {
    v.map_or([0.0; 2], |v| [v.x, v.y])
}

fn position(p: &RobotPose) -> Vector2<f64> {
    Vector2::new(p.x, p.y)
}

impl Robot {
    /// Robot `args.id`'s agent of `scenario`, following the peers near its start. Subscribing
    /// takes a while (a service opened, a connection made to its publisher): done before
    /// the hello, within the world's start-up wait, it is not in tick 0's.
    pub(crate) fn new(
        scenario: Scenario,
        ports: &Ports,
        args: &AgentArgs,
    ) -> Result<Robot, String> {
        let me = args.id;
        let team = scenario.team.robots;
        let domain = scenario.build_domain();
        let outbox = ports
            .swarm
            .state_outbox(me, args.state_memory)
            .map_err(|e| e.to_string())?;
        let follow_radius = scenario.follow_radius();
        let starts = scenario
            .start_positions(scenario.team.seed)
            .map_err(|e| e.to_string())?;
        let mut robot = Robot {
            me,
            team,
            tiles: domain.grid().tile_count(),
            exchange: scenario.team.exchange,
            scenario,
            domain,
            agent: None,
            last_tick: None,
            last_action: None,
            rejoin: args.rejoin,
            dropped: 0,
            writer: delta::Writer::new(team, me),
            unreachable: 0,
            inbox: StateInbox::new(team),
            outbox,
            follow_radius,
            missed: 0,
            sent_positions: Vec::new(),
        };
        robot
            .inbox
            .follow(&ports.swarm, |j, _| {
                j != me && (starts[j] - starts[me]).norm() <= follow_radius
            })
            .map_err(|e| e.to_string())?;
        Ok(robot)
    }

    /// At the end of the run: what was dropped or missed, if anything (`clock_dropped`:
    /// the clock samples the follower dropped).
    pub(crate) fn say_what_was_lost(&self, clock_dropped: u64) {
        let dropped = self.dropped + clock_dropped;
        if dropped > 0 {
            tracing::warn!(dropped, "dropped {dropped} invalid messages");
        }
        if self.missed > 0 {
            tracing::warn!("{} samples of peers in range did not arrive", self.missed);
        }
        if self.unreachable > 0 {
            tracing::warn!(
                "{} newer maps could not be taken (their delta did not reach back \
                 to this agent's copy)",
                self.unreachable
            );
        }
    }

    /// Phase 1 of tick `k`: integrate coverage up to the pose of `k`, publish the state.
    /// Its delta reaches back to what the live peers within `r_c` (the readers of this
    /// tick) held at the last tick; `full` asks for every tile. Under
    /// [`Exchange::NextTick`] the whole tick: the peers' samples of `k − 1` read first,
    /// then the state published, the meeting, the action and the command.
    pub(crate) fn on_poses(
        &mut self,
        ports: &Ports,
        tick: u64,
        poses: &[RobotPose],
        full: bool,
    ) -> Result<(), String> {
        let here = position(&poses[self.me]);
        let alive = poses[self.me].alive != 0;
        self.advance(tick, here, alive)?;
        if !alive {
            return Ok(()); // not (or no longer) part of the run: the world ignores this robot
        }
        let positions: Vec<Option<Vector2<f64>>> = poses
            .iter()
            .map(|p| (p.alive != 0).then(|| position(p)))
            .collect();
        // At the next tick, the samples of the last are met at this one: every peer's is out
        // (it was published before the peer's command). Read before this tick's sample is
        // planned, so that the plan knows what its readers held then.
        let sent = match (self.exchange, tick) {
            (Exchange::NextTick, 1..) => self.collect(tick - 1)?,
            _ => Vec::new(),
        };
        self.follow_near(ports, here, &positions)?;
        self.publish_state(ports, tick, here, &positions, full)?;
        match self.exchange {
            Exchange::SameTick => ports.report(Report::new(self.me as u32, report::STATE, tick)),
            Exchange::NextTick => {
                let from = std::mem::replace(&mut self.sent_positions, positions.clone());
                // Met: the live peers of now that were alive at the last tick, where they
                // were then.
                let sent_from: Vec<Option<Vector2<f64>>> = (0..self.team)
                    .map(|j| {
                        from.get(j)
                            .copied()
                            .flatten()
                            .filter(|_| positions[j].is_some())
                    })
                    .collect();
                self.meet_and_act(ports, tick, tick.saturating_sub(1), &sent_from, sent)
            }
        }
    }

    /// Stage 4 of the last tick: (1) integrated along the segment moved to `here`, or the
    /// robot moved without covering (dead, or rejoined and not yet holding its own map).
    fn advance(&mut self, tick: u64, here: Vector2<f64>, alive: bool) -> Result<(), String> {
        let dt = self.scenario.time.dt;
        match (&mut self.agent, self.last_tick) {
            (None, _) => {
                self.agent = Some(Agent::new(
                    &self.domain,
                    self.team,
                    self.me,
                    here,
                    self.scenario.agent_params(self.me, &self.domain),
                ));
            }
            (Some(agent), Some(last)) if tick == last + 1 => {
                let recovering = self.rejoin && agent.memory().own().label() == 0;
                if alive && !recovering {
                    let samples = self.scenario.time.coverage_samples;
                    agent.advance(&self.domain, here, dt, samples, tick);
                } else {
                    agent.move_without_covering(here, dt);
                }
            }
            (Some(agent), _) if self.rejoin || !alive => agent.move_without_covering(here, dt),
            (Some(_), last) => {
                return Err(format!("the world jumped from tick {last:?} to {tick}"));
            }
        }
        self.last_tick = Some(tick);
        Ok(())
    }

    /// Follows the live peers near enough for the next ticks (from the samples of the next
    /// tick on: the peers' samples of this one may be out already).
    fn follow_near(
        &mut self,
        ports: &Ports,
        here: Vector2<f64>,
        positions: &[Option<Vector2<f64>>],
    ) -> Result<(), String> {
        let (me, reach) = (self.me, self.follow_radius);
        self.inbox
            .follow(&ports.swarm, |j, followed| {
                let slack = if followed { UNFOLLOW_SLACK } else { 0.0 };
                j != me && positions[j].is_some_and(|p| (p - here).norm() <= reach + slack)
            })
            .map_err(|e| e.to_string())
    }

    /// Publishes this tick's state: the header (pose, objective, the last action) and the
    /// maps as a delta planned for this tick's readers.
    fn publish_state(
        &mut self,
        ports: &Ports,
        tick: u64,
        here: Vector2<f64>,
        positions: &[Option<Vector2<f64>>],
        full: bool,
    ) -> Result<(), String> {
        let agent = self.agent.as_ref().expect("created at the poses");
        let meetings = delta::Meetings {
            positions,
            comm_radius: agent.params().comm_radius,
            // At the next tick a peer may die before its sample is read: where a reader
            // takes a map from is then not certain either.
            certain: agent.params().meeting == Meeting::WhileInRange
                && self.exchange == Exchange::SameTick,
        };
        let maps = agent.memory().maps();
        let from = self.writer.plan(maps, tick, &meetings, full);
        let mut sample = self
            .outbox
            .loan(&ports.swarm, delta::words(maps, &from))
            .map_err(|e| e.to_string())?;
        let cell = agent.selector().current_cell();
        *sample.user_header_mut() = protocol::StateHeader {
            tick,
            robot: self.me as u32,
            team: self.team as u32,
            x: here.x,
            y: here.y,
            cell_level: cell.map_or(0, |c| u32::from(c.level)),
            cell_ix: cell.map_or(0, |c| c.ix),
            cell_iy: cell.map_or(0, |c| c.iy),
            cell_part: cell.map_or(0, |c| u32::from(c.part)),
            tiles_per_map: self.tiles as u32,
            selections: agent.selector().selections(),
            yields: agent.selector().yields(),
            action: v2(self.last_action.map(|a| a.velocity)),
            action_local: v2(self.last_action.map(|a| a.local)),
            action_global: v2(self.last_action.map(|a| a.global)),
            objective: v2(agent.objective().map(|o| o.point)),
            has_objective: u32::from(agent.objective().is_some()),
            objective_cell: agent
                .objective()
                .map_or([0; 3], |o| [u32::from(o.cell.level), o.cell.ix, o.cell.iy]),
        };
        delta::write(maps, &from, sample.payload_mut());
        // SAFETY: `delta::write` wrote every word of the payload.
        #[allow(unsafe_code)]
        let sample = unsafe { sample.assume_init() };
        self.writer.published(maps);
        sample
            .send()
            .map_err(|e| format!("publishing the state: {e:?}"))?;
        Ok(())
    }

    /// Every valid sample waiting (and those held from the last tick) of the tick `sent`,
    /// one per peer: what the meeting may read; what their labels say their writers hold
    /// is noted for the plan. Under [`Exchange::NextTick`] the samples of the tick after
    /// are held for the next meeting (by the inbox, [`StateInbox::drain_for`]); any other
    /// is dropped.
    fn collect(&mut self, sent: u64) -> Result<Vec<(usize, StateSample)>, String> {
        // At the next tick a peer's sample of `sent + 1` may be out already: held for then.
        let drained = self
            .inbox
            .drain_for(sent, self.exchange == Exchange::NextTick, self.tiles)
            .map_err(|e| e.to_string())?;
        self.dropped += drained.refused;
        let mut taken = vec![false; self.team];
        let mut samples = Vec::new();
        for (owner, sample) in drained.samples {
            let h = *sample.user_header();
            if check_state(&h, sample.payload().len(), self.team, self.tiles).is_err()
                || h.robot as usize != owner
            {
                self.dropped += 1;
                continue;
            }
            if h.tick != sent {
                continue;
            }
            let Ok(labels) = delta::labels(sample.payload(), self.team, sent) else {
                self.dropped += 1;
                continue;
            };
            self.writer.heard(owner, sent, labels);
            if !std::mem::replace(&mut taken[owner], true) {
                samples.push((owner, sample));
            }
        }
        Ok(samples)
    }

    /// Phase 2 of tick `k` (at the same tick only): meet the peers in range from their
    /// states of `k`, act, command.
    pub(crate) fn on_states(
        &mut self,
        ports: &Ports,
        tick: u64,
        poses: &[RobotPose],
    ) -> Result<(), String> {
        if self.exchange == Exchange::NextTick || self.agent.is_none() {
            return Ok(()); // met at the poses; or joined between the phases: wait for the next tick
        }
        if self.last_tick != Some(tick) {
            return Err(format!("states of tick {tick} before its poses"));
        }
        if poses[self.me].alive == 0 {
            return Ok(());
        }
        let positions: Vec<Option<Vector2<f64>>> = poses
            .iter()
            .map(|p| (p.alive != 0).then(|| position(p)))
            .collect();
        let samples = self.collect(tick)?;
        self.meet_and_act(ports, tick, tick, &positions, samples)
    }

    /// Tick `tick`'s meeting and action, then the command: the live peers in range
    /// (`sent_from`: where each robot sent its sample of tick `sent` from, `None` if it is
    /// not to be met) from `samples`, their samples of `sent`.
    fn meet_and_act(
        &mut self,
        ports: &Ports,
        tick: u64,
        sent: u64,
        sent_from: &[Option<Vector2<f64>>],
        samples: Vec<(usize, StateSample)>,
    ) -> Result<(), String> {
        let agent = self.agent.as_mut().expect("on the poses of this tick");
        // Dead agents neither read nor are read. The objective cells come with the samples.
        let mut peers: Vec<PeerState> = sent_from
            .iter()
            .enumerate()
            .filter_map(|(j, p)| {
                p.map(|position| PeerState {
                    id: j,
                    position,
                    objective_cell: None,
                })
            })
            .collect();
        // The samples of the peers in range (those the meeting may read), held until the
        // meeting has taken what it needs of them.
        let r_c = agent.params().comm_radius;
        let mut wanted: Vec<bool> = vec![false; self.team];
        if let Some(at) = agent.meeting_position() {
            for p in &peers {
                wanted[p.id] = p.id != self.me && within_range(at, p.position, r_c);
            }
        }
        let mut cells: Vec<Option<CellId>> = vec![None; self.team];
        let samples: Vec<(usize, StateSample)> = samples
            .into_iter()
            .filter(|(j, _)| std::mem::take(&mut wanted[*j]))
            .collect();
        for (j, sample) in &samples {
            let h = sample.user_header();
            let cell = (h.cell_level > 0 && h.cell_level <= u32::from(u8::MAX)).then(|| CellId {
                level: h.cell_level as u8,
                ix: h.cell_ix,
                iy: h.cell_iy,
                part: h.cell_part.min(u32::from(u16::MAX)) as u16,
            });
            // A cell the hierarchy does not have (hostile or corrupt) is no objective.
            cells[*j] = cell.filter(|c| self.domain.hierarchy().index(*c).is_some());
        }
        // Tick 0's samples carry nothing (no map is labelled yet, no objective chosen) and
        // the peers were followed from its poses on.
        if sent > 0 {
            self.missed += wanted.iter().filter(|w| **w).count() as u64;
        }
        let mut deltas = PeerDeltas::new(self.team);
        for (j, sample) in &samples {
            match Delta::parse(sample.payload(), self.team, self.tiles, sent) {
                Ok(d) => deltas.insert(*j, d),
                Err(_) => {
                    self.dropped += 1; // corrupt or hostile: nothing of it is taken
                    cells[*j] = None;
                }
            }
        }
        for p in &mut peers {
            p.objective_cell = cells[p.id];
        }
        let report = agent.meet(&self.domain, &peers, &deltas);
        self.unreachable += report.taken.unreachable as u64;
        self.dropped += report.taken.refused as u64;
        drop(deltas);
        drop(samples);
        if self.rejoin && agent.memory().own().label() > 0 {
            tracing::info!(
                tick,
                "recovered its map (label {}) from a peer at tick {tick}",
                agent.memory().own().label()
            );
            self.rejoin = false;
        }
        let action = agent.act(&self.domain);
        self.last_action = Some(action);
        ports.report(Report::command(
            self.me as u32,
            tick,
            [action.velocity.x, action.velocity.y],
        ))
    }
}
