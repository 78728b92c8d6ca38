//! `agent`: one robot of a coverage swarm as a process. It owns the robot's collection of
//! maps and its controller (the `coverage` core) and, in lock step with the `world`
//! process over iceoryx2: integrates its own coverage up to each tick's pose, publishes its
//! state (position, objective cell, and of its maps only the tiles that the peers in range
//! may lack: `protocol::delta`), reads the states of the peers within `r_c` zero-copy from
//! shared memory and merges them, applies the control law and sends its velocity command.
//!
//! Which copy of a peer's map is merged at tick `k` is the one the peer published for tick
//! `k` (for tick `k − 1` under the scenario's `team.exchange = "next_tick"`, where the
//! whole tick is done at the poses, in one lock-step phase), whatever the scheduling: every
//! sample is labelled with its tick.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use coverage::{Agent, CellId, Domain, Exchange, Meeting, PeerState, StrategyKind, within_range};
use nalgebra::Vector2;
use protocol::delta::{self, Delta, PeerDeltas};
use protocol::messages::{
    Admission, Standing, check_clock, check_clock_form, check_state, scenario_standing,
};
use protocol::services::{
    ClockSubscriber, Hello, IpcListener, IpcNotifier, ReportPublisher, StateSample,
};
use protocol::{
    IpcError, Phase, Report, RobotPose, StateInbox, StateMemory, StateOutbox, Swarm, SwarmId,
    report,
};
use scenario::Scenario;

#[derive(Parser)]
#[command(
    name = "agent",
    version,
    about = "One robot of a coverage swarm (iceoryx2, lock step with `world`)"
)]
struct Args {
    /// Scenario file (TOML); default: the paper's Section IV setup. Every process of a
    /// swarm must use the same.
    scenario: Option<PathBuf>,
    /// Swarm id (1-12 letters or digits), the same as the world's.
    #[arg(long)]
    swarm: String,
    /// Which robot this agent drives (0-based).
    #[arg(long)]
    id: usize,
    /// Coverage strategy: the paper's two, or the sweep (default: the scenario's strategy.kind).
    #[arg(long, value_parser = str::parse::<StrategyKind>)]
    strategy: Option<StrategyKind>,
    /// Seed of the start positions, the world's (default: the scenario's team.seed): the
    /// agent follows the peers near its start before tick 0 (with another seed than the
    /// world's it follows them from tick 0's poses, which only takes longer).
    #[arg(long)]
    seed: Option<u64>,
    /// This robot's agent died and this process takes over: it records no coverage until
    /// it has recovered its own map from a peer (the paper's sharing rule).
    #[arg(long)]
    rejoin: bool,
    /// Seconds without a word from the world before checking whether it is gone (at most
    /// 3600); a world not seen yet (still starting) is given 20 such checks.
    #[arg(long, default_value_t = 1.0, value_parser = protocol::bounds::seconds)]
    world_timeout_s: f64,
    /// Shared memory of this agent's state samples: `reserved` (sized for the longest
    /// delta up front), `grown` (growing with what is sent) or `auto` (reserved while the
    /// swarm's reservation stays within 2 GiB).
    #[arg(long, default_value_t = StateMemory::Auto, value_parser = str::parse::<StateMemory>)]
    state_memory: StateMemory,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("agent {}: error: {e}", args.id);
            ExitCode::FAILURE
        }
    }
}

struct Ports {
    clock: ClockSubscriber,
    reports: ReportPublisher,
    wake_world: IpcNotifier,
    listener: IpcListener,
    /// Last: the node outlives its ports.
    swarm: Swarm,
}

fn open(
    id: &SwarmId,
    me: usize,
    team: usize,
    tiles: usize,
    rejoin: bool,
) -> Result<Ports, IpcError> {
    let swarm = Swarm::join(id, &protocol::messages::agent_node(me), team, tiles)?;
    if rejoin {
        // The killed process's node is dead, its ports may linger: reclaimed before this
        // one opens its own (nobody else looks for dead nodes when a node is made).
        swarm.node().try_cleanup_dead_nodes();
    }
    Ok(Ports {
        clock: swarm.clock_subscriber()?,
        reports: swarm.report_publisher()?,
        wake_world: swarm.to_world_notifier()?,
        listener: swarm.from_world_listener()?,
        swarm,
    })
}

fn run(args: &Args) -> Result<(), String> {
    let mut scenario = Scenario::load(args.scenario.as_deref())?;
    if let Some(s) = args.strategy {
        scenario.strategy.kind = s;
    }
    let team = scenario.team.robots;
    if args.id >= team {
        return Err(format!(
            "--id {} does not exist in a team of {team}",
            args.id
        ));
    }
    let id = SwarmId::new(&args.swarm)?;
    let digest = scenario.digest();
    let domain = scenario.build_domain();
    let tiles = domain.grid().tile_count();
    let _cleanup = protocol::LastOneOut(id.clone());
    let ports = open(&id, args.id, team, tiles, args.rejoin).map_err(|e| e.to_string())?;
    let outbox = ports
        .swarm
        .state_outbox(args.id, args.state_memory)
        .map_err(|e| e.to_string())?;
    let follow_radius = scenario.follow_radius();
    let starts = scenario
        .start_positions(args.seed.unwrap_or(scenario.team.seed))
        .map_err(|e| e.to_string())?;
    let mut robot = Robot {
        me: args.id,
        team,
        tiles,
        exchange: scenario.team.exchange,
        scenario,
        domain,
        agent: None,
        last_tick: None,
        last_action: None,
        rejoin: args.rejoin,
        dropped: 0,
        writer: delta::Writer::new(team, args.id),
        unreachable: 0,
        inbox: StateInbox::new(team),
        outbox,
        follow_radius,
        missed: 0,
        sent_positions: Vec::new(),
    };
    // Subscribing takes a while (a service opened, a connection made to its publisher):
    // done before the hello, within the world's start-up wait, it is not in tick 0's.
    let me = args.id;
    robot
        .inbox
        .follow(&ports.swarm, |j, _| {
            j != me && (starts[j] - starts[me]).norm() <= follow_radius
        })
        .map_err(|e| e.to_string())?;
    let timeout = Duration::from_secs_f64(args.world_timeout_s);
    let (started, mut heard, mut world_seen) = (Instant::now(), Instant::now(), false);
    // Looked at once per `timeout` of silence (the start-up wait is one): a watch, not a
    // listing of every node each time.
    let mut world = protocol::NodeWatch::new("world");
    let mut hello = Hello::default();
    // Whether a clock has named this process as its robot's: until then it says hello.
    let mut answered = false;
    let mut admission = Admission::default();
    loop {
        // A report sent before the world subscribed is lost: say hello until the world
        // answers this process by its pid. That the run started is not enough: it started
        // on another process's hello if this one's were lost (a second process for one
        // robot would run unnoticed), or on a dead process's (this one takes its robot).
        if !answered && hello.due() {
            ports.report(Report::hello(args.id as u32, digest))?;
        }
        let wait = Hello::wait(answered, Duration::from_millis(100));
        ports
            .swarm
            .wait(&ports.listener, wait)
            .map_err(|e| e.to_string())?;
        let mut any = false;
        while let Some(sample) = ports
            .clock
            .receive()
            .map_err(|e| format!("reading the clock: {e:?}"))?
        {
            any = true;
            let header = *sample.user_header();
            // Another scenario's clock (a shape of its own, so looked at before the team's).
            let Ok(phase) = check_clock_form(&header, sample.payload()) else {
                robot.dropped += 1;
                continue;
            };
            if let Some(refused) = scenario_standing(&header, digest, id.as_str()) {
                admission.note_phase(refused, phase)?;
                robot.dropped += 1;
                continue;
            }
            if check_clock(&header, sample.payload(), team).is_err() {
                robot.dropped += 1;
                continue;
            }
            let mine = sample.payload()[args.id];
            let standing = if mine.pid == std::process::id() {
                Standing::Taken
            } else if matches!(phase, Phase::Poses { .. }) && mine.alive != 0 && mine.pid != 0 {
                Standing::Refused(format!(
                    "robot {} of swarm {} is run by another agent process (pid {}): this one \
                     was refused (each --id may run once)",
                    args.id,
                    id.as_str(),
                    mine.pid
                ))
            } else {
                Standing::Unnamed
            };
            if !admission.note_phase(standing, phase)? {
                robot.dropped += 1;
                continue;
            }
            answered |= mine.pid == std::process::id();
            match phase {
                Phase::Over => {
                    if robot.dropped > 0 {
                        eprintln!(
                            "agent {}: dropped {} invalid messages",
                            robot.me, robot.dropped
                        );
                    }
                    if robot.missed > 0 {
                        eprintln!(
                            "agent {}: {} samples of peers in range did not arrive",
                            robot.me, robot.missed
                        );
                    }
                    if robot.unreachable > 0 {
                        eprintln!(
                            "agent {}: {} newer maps could not be taken (their delta did not \
                             reach back to this agent's copy)",
                            robot.me, robot.unreachable
                        );
                    }
                    return Ok(());
                }
                Phase::Poses { full_states } => {
                    robot.on_poses(&ports, header.tick, sample.payload(), full_states)?
                }
                Phase::States => robot.on_states(&ports, header.tick, sample.payload())?,
                Phase::Kill { .. } => {} // a fault being injected elsewhere
            }
        }
        if any {
            heard = Instant::now();
            world_seen = true;
        } else if heard.elapsed() > timeout {
            if !world.gone(&ports.swarm) {
                world_seen = true;
            } else if world_seen {
                return Err("the world process is gone; stopping".into());
            } else if started.elapsed() > timeout * WORLD_CHECKS {
                // Started beside a world that is still starting (hundreds of processes on
                // a few cores start slowly) it waits a while, not for ever.
                return Err(format!(
                    "no world process of swarm {} appeared within {:.1} s",
                    id.as_str(),
                    (timeout * WORLD_CHECKS).as_secs_f64()
                ));
            }
            heard = Instant::now();
        }
        if ports.swarm.termination_requested() {
            return Err("terminated by signal".into());
        }
    }
}

impl Ports {
    fn report(&self, report: Report) -> Result<(), String> {
        self.reports
            .send_copy(report)
            .map_err(|e| format!("reporting to the world: {e:?}"))?;
        self.wake_world
            .notify()
            .map_err(|e| format!("waking the world: {e:?}"))?;
        Ok(())
    }
}

struct Robot {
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

/// How many `--world-timeout-s` an agent waits for its world's node to appear before it
/// gives up (20 s by default).
const WORLD_CHECKS: u32 = 20;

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
    /// Phase 1 of tick `k`: integrate coverage up to the pose of `k`, publish the state.
    /// Its delta reaches back to what the live peers within `r_c` (the readers of this
    /// tick) held at the last tick; `full` asks for every tile. Under
    /// [`Exchange::NextTick`] the whole tick: the peers' samples of `k − 1` read first,
    /// then the state published, the meeting, the action and the command.
    fn on_poses(
        &mut self,
        ports: &Ports,
        tick: u64,
        poses: &[RobotPose],
        full: bool,
    ) -> Result<(), String> {
        let here = position(&poses[self.me]);
        let alive = poses[self.me].alive != 0;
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
                    let t = &self.scenario.time;
                    agent.advance(&self.domain, here, t.dt, t.coverage_samples, tick);
                } else {
                    agent.move_without_covering(here, self.scenario.time.dt);
                }
            }
            (Some(agent), _) if self.rejoin || !alive => {
                agent.move_without_covering(here, self.scenario.time.dt)
            }
            (Some(_), last) => {
                return Err(format!("the world jumped from tick {last:?} to {tick}"));
            }
        }
        self.last_tick = Some(tick);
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
        let agent = self.agent.as_ref().expect("created above");
        // Follow the live peers near enough for the next ticks (from the samples of the
        // next tick on: the peers' samples of this one may be out already).
        let (me, reach) = (self.me, self.follow_radius);
        self.inbox
            .follow(&ports.swarm, |j, followed| {
                let slack = if followed { UNFOLLOW_SLACK } else { 0.0 };
                j != me && positions[j].is_some_and(|p| (p - here).norm() <= reach + slack)
            })
            .map_err(|e| e.to_string())?;
        let meetings = delta::Meetings {
            positions: &positions,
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
    fn on_states(&mut self, ports: &Ports, tick: u64, poses: &[RobotPose]) -> Result<(), String> {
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
            eprintln!(
                "agent {}: recovered its map (label {}) from a peer at tick {tick}",
                self.me,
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
