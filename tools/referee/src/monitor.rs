//! Following a swarm to its end ([`monitor`]): the clock followed as the agents follow it
//! (`protocol::ClockFollower`), and at each tick's `STATES` every robot's own map taken in
//! ([`Watch::on_states`], read top to bottom), the error (4) and the verdict given.

use std::time::{Duration, Instant};

use anyhow::{Result, anyhow, bail};
use coverage::Domain;
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector2;
use outcome::trace::RobotRecord;
use outcome::{Ending, RecordOptions, Recorder};
use protocol::delta::{self, Delta};
use protocol::messages::{REFEREE_NODES, check_state};
use protocol::services::{IpcNotifier, ReportPublisher};
use protocol::{
    ClockFollower, Followed, NodeWatch, Patience, Phase, Report, RobotPose, StateHeader,
    StateInbox, Swarm, SwarmId, report,
};
use scenario::Scenario;

use crate::aggregate::Aggregate;
use crate::observed::{Attachment, Observed};
use crate::role::Role;

/// What a monitor hands the run as seen so far to (to write it).
pub type Checkpoint<'a> = &'a dyn Fn(&Observed) -> Result<()>;

/// How a monitor follows its swarm (see [`monitor`]).
pub struct Following<'a> {
    pub role: Role,
    /// Show a progress bar.
    pub progress: bool,
    pub record: Option<RecordOptions>,
    /// Serve the run live here (a recorder runs for it, recording or not).
    pub live: Option<std::net::SocketAddr>,
    pub checkpoint: Option<Checkpoint<'a>>,
    /// How long a world not seen yet may take to appear.
    pub world_wait: Duration,
}

/// How long a standby waits at the end for the referee to write its outputs and end.
const STANDBY_PATIENCE: Duration = Duration::from_secs(10);

/// How often a monitor with a checkpoint writes the run as seen so far.
const CHECKPOINT_EVERY: Duration = Duration::from_secs(1);

/// How long the world may be silent before a monitor looks for its process.
const WORLD_SILENCE: Duration = Duration::from_secs(1);

/// Follows swarm `id` to its end, in role `how.role`, and returns what it saw (the
/// scenario's `team.seed` labels the summary). With `how.checkpoint`, the run as seen so
/// far is handed to it about every second (`ended`: `referee_lost`, which is
/// what it is if this monitor dies before the end); a standby checkpoints only once the
/// referee is gone. A world that has not appeared within `how.world_wait` is an error (no
/// swarm is running).
pub fn monitor(id: &SwarmId, scenario: &Scenario, how: Following) -> Result<Observed> {
    let team = scenario.team.robots;
    let tiles = scenario.grid().tile_count();
    let role = how.role;
    let (name, me) = role.identity();
    let cleanup = protocol::LastOneOut(id.clone());
    let swarm = Swarm::join(id, &name, team, tiles)?;
    let clock = (swarm.clock_subscriber()?, swarm.to_monitors_listener()?);
    // Every monitor may ask for whole collections (`SYNC`); only the referee says hello and
    // gives verdicts.
    let reporter = Reporter {
        publisher: swarm.report_publisher()?,
        notifier: swarm.to_world_notifier()?,
    };
    let mut watch = Watch::new(&swarm, scenario, me, &how)?;
    let standing = role.standing_of(id.clone());
    let patience = Patience {
        silence: WORLD_SILENCE,
        world_wait: how.world_wait,
        wake_wait: Duration::from_millis(100),
    };
    let mut follower = ClockFollower::new(
        clock,
        (team, scenario.digest(), id),
        Box::new(move |h, _, _| standing(h)),
        patience,
    );
    let hello = || {
        reporter
            .send(Report::hello(me, scenario.digest()))
            .map_err(|e| format!("{e:#}"))
    };
    let say_hello: Option<&dyn Fn() -> Result<(), String>> =
        (role != Role::Follower).then_some(&hello);
    let ending = loop {
        match follower
            .next(&swarm, say_hello)
            .map_err(anyhow::Error::msg)?
        {
            Followed::Clock(phase, sample) => {
                let tick = sample.user_header().tick;
                watch
                    .agg
                    .first_tick
                    .get_or_insert_with(|| (tick, Instant::now()));
                match phase {
                    Phase::Over => break None,
                    Phase::States => watch.on_states(&swarm, &reporter, tick, sample.payload())?,
                    Phase::Poses { .. } | Phase::Kill { .. } => {}
                }
            }
            // What was seen until then is the run's record: written, and said.
            Followed::WorldGone => break Some(Ending::WorldDied),
            // Asked to end (its launcher died, or a user's signal): what was seen until now
            // is the run's record, ended by the interruption.
            Followed::Terminated if follower.seen() => break Some(Ending::Interrupted),
            Followed::Terminated => bail!("terminated by signal"),
            Followed::WorldEndedBeforeStart => bail!(
                "the world process of swarm {} ended before it started the run (a world waits \
                 a while for its launcher, agents and referees, then ends: its own message \
                 says which it lacked)",
                id.as_str()
            ),
            Followed::NoWorld => bail!(
                "no world process of swarm {} is running (nothing heard from one within {:.1} \
                 s): start the swarm first (swarm run, or world --swarm {})",
                id.as_str(),
                how.world_wait.as_secs_f64().max(1.0),
                id.as_str()
            ),
        }
    };
    watch.bar.finish_and_clear();
    watch.agg.dropped += follower.dropped();
    let mut observed = watch.finish(ending);
    if ending.is_none() && role == Role::Standby {
        // The referee writes its outputs and ends: give it a while to.
        let until = Instant::now() + STANDBY_PATIENCE;
        let mut referee = NodeWatch::new(REFEREE_NODES[0]);
        while !referee.gone(&swarm) && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(20));
        }
        observed.promoted = referee.gone(&swarm);
    }
    // The node is kept until the outputs are written (its ports go here).
    observed.attachment = Some(Attachment {
        _swarm: swarm,
        _cleanup: cleanup,
    });
    Ok(observed)
}

/// A monitor's reports to the world: hello, verdicts, requests for whole collections.
struct Reporter {
    publisher: ReportPublisher,
    notifier: IpcNotifier,
}

impl Reporter {
    fn send(&self, report: Report) -> Result<()> {
        self.publisher
            .send_copy(report)
            .map_err(|e| anyhow!("reporting to the world: {e:?}"))?;
        self.notifier
            .notify()
            .map_err(|e| anyhow!("waking the world: {e:?}"))?;
        Ok(())
    }
}

/// What a monitor keeps of the run it follows.
struct Watch<'a> {
    scenario: &'a Scenario,
    domain: Domain,
    role: Role,
    /// The robot id its reports go under.
    me: u32,
    agg: Aggregate,
    recorder: Option<Recorder>,
    /// The positions and error of the last tick: this tick's states carry its actions.
    previous: Option<(Vec<[f64; 2]>, f64)>,
    /// Every robot's states (the referee sums every own map; a follower draws them all).
    inbox: StateInbox,
    checkpoint: Option<Checkpoint<'a>>,
    /// When the last checkpoint was written (the first tick is checkpointed at once).
    checkpointed: Option<Instant>,
    checkpoint_failed: bool,
    /// For a standby: the referee, watched (`protocol::NodeWatch`).
    referee_node: NodeWatch,
    bar: ProgressBar,
}

/// What the states of one tick gave: each robot's header, and its merged map when maps are
/// recorded at this tick.
struct TakenStates {
    headers: Vec<Option<StateHeader>>,
    merged: Vec<Vec<f32>>,
}

impl<'a> Watch<'a> {
    fn new(
        swarm: &Swarm,
        scenario: &'a Scenario,
        me: u32,
        how: &Following<'a>,
    ) -> Result<Watch<'a>> {
        let domain = scenario.build_domain();
        let mut inbox = StateInbox::new(scenario.team.robots);
        inbox.follow(swarm, |_, _| true)?;
        let bar = if how.progress {
            ProgressBar::new(scenario.max_ticks())
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} tick {pos}/{len} {msg}")
                .expect("a valid template"),
        );
        let recorder =
            recording::recorder(scenario, scenario.team.seed, how.record.clone(), how.live)?;
        Ok(Watch {
            agg: Aggregate::new(&domain, scenario),
            recorder,
            scenario,
            domain,
            role: how.role,
            me,
            previous: None,
            inbox,
            checkpoint: how.checkpoint,
            checkpointed: None,
            checkpoint_failed: false,
            referee_node: NodeWatch::new(REFEREE_NODES[0]),
            bar,
        })
    }

    /// The `STATES` of tick `tick`, top to bottom: every robot's state taken in, whole
    /// collections asked for when needed, the error (4), the trace, a checkpoint, the
    /// verdict, the progress bar.
    fn on_states(
        &mut self,
        swarm: &Swarm,
        reporter: &Reporter,
        tick: u64,
        poses: &[RobotPose],
    ) -> Result<()> {
        let alive: Vec<bool> = poses.iter().map(|p| p.alive != 0).collect();
        self.agg.observe_alive(tick, &alive);
        let taken = self.take_states(tick)?;
        self.ask_for_whole_states(reporter, tick)?;
        let poses: Vec<Vector2<f64>> = poses.iter().map(|p| Vector2::new(p.x, p.y)).collect();
        let (error, complete) = self.agg.tick(&self.domain, tick, &poses);
        self.record(tick, &poses, &taken, error, complete);
        self.checkpoint(swarm, tick);
        if self.role != Role::Follower {
            reporter.send(Report::verdict(self.me, tick, error, complete))?;
        }
        if tick.is_multiple_of(50) {
            self.bar.set_position(tick);
            let live = self.agg.tally.alive().iter().filter(|a| **a).count();
            let team = self.scenario.team.robots;
            self.bar
                .set_message(format!("e_Dx {error:.5}, {live}/{team} agents alive"));
        }
        Ok(())
    }

    fn wants_maps(&self, tick: u64) -> bool {
        self.recorder.as_ref().is_some_and(|r| r.wants_maps(tick))
    }

    /// Whether every robot's merged map is recorded at `tick` (a snapshot: whole collections
    /// are asked for it; a frame of the team's coverage needs none).
    fn wants_merged_maps(&self, tick: u64) -> bool {
        self.recorder
            .as_ref()
            .is_some_and(|r| r.wants_merged_maps(tick))
    }

    /// Every robot's state of `tick`: its own map into the team's coverage; its merged map
    /// when a snapshot is recorded at this tick.
    fn take_states(&mut self, tick: u64) -> Result<TakenStates> {
        let (team, tiles) = (self.scenario.team.robots, self.domain.grid().tile_count());
        let wants_maps = self.wants_merged_maps(tick);
        let mut taken = TakenStates {
            headers: vec![None; team],
            merged: vec![Vec::new(); team],
        };
        // Under the next-tick exchange the agents may be at the next tick already: their
        // samples of it are held for its STATES.
        let drained = self.inbox.drain_for(tick, true, tiles)?;
        self.agg.dropped += drained.refused;
        for (owner, s) in drained.samples {
            let sh = *s.user_header();
            if check_state(&sh, s.payload().len(), team, tiles).is_err()
                || sh.tick != tick
                || sh.robot as usize != owner
            {
                self.agg.dropped += u64::from(sh.tick != tick || sh.robot as usize != owner);
                continue;
            }
            let r = sh.robot as usize;
            let Ok(d) = Delta::parse(s.payload(), team, tiles, tick) else {
                self.agg.dropped += 1;
                continue;
            };
            self.agg
                .take_state(&self.domain, r, &d, sh.selections, sh.yields);
            if wants_maps {
                let maps = delta::whole_collection(&d, self.domain.grid()).map_err(|e| {
                    anyhow!("agent {r}'s state of tick {tick} lacks maps to record: {e}")
                })?;
                taken.merged[r] = coverage::map_memory::acted_on_row_major(
                    self.domain.grid(),
                    &maps,
                    self.scenario.coverage.lack_source.objective,
                    r,
                );
            }
            taken.headers[r] = Some(sh);
        }
        Ok(taken)
    }

    /// Whole collections when a snapshot is recorded next, or to catch up. Asked two ticks ahead
    /// too: under the next-tick exchange the world may have sent the next tick's poses
    /// before this request reaches it.
    fn ask_for_whole_states(&mut self, reporter: &Reporter, tick: u64) -> Result<()> {
        if self.wants_merged_maps(tick + 1) || std::mem::take(&mut self.agg.behind) {
            reporter.send(Report::new(self.me, report::SYNC, tick + 1))?;
        }
        if self.wants_merged_maps(tick + 2) {
            reporter.send(Report::new(self.me, report::SYNC, tick + 2))?;
        }
        Ok(())
    }

    /// The trace: the robots of the previous tick (this tick's states carry their actions),
    /// and the maps of this one when wanted.
    fn record(
        &mut self,
        tick: u64,
        poses: &[Vector2<f64>],
        taken: &TakenStates,
        error: f64,
        complete: bool,
    ) {
        let wants_maps = self.wants_maps(tick);
        let Some(rec) = self.recorder.as_mut() else {
            return;
        };
        let here: Vec<[f64; 2]> = poses.iter().map(|p| [p.x, p.y]).collect();
        if let Some((positions, e)) = &self.previous {
            let records = (0..positions.len())
                .map(|r| robot_record_from(taken.headers[r].as_ref(), positions[r]))
                .collect();
            rec.robots(tick - 1, *e, records);
        }
        // The simulator records no maps at the tick the run ends.
        let over = complete || tick >= self.scenario.max_ticks();
        if wants_maps && !over {
            let objectives: Vec<Option<[f64; 2]>> = taken
                .headers
                .iter()
                .map(|h| h.filter(|h| h.has_objective != 0).map(|h| h.objective))
                .collect();
            let team_coverage = &self.agg.team;
            let cells = self.domain.grid().cell_count();
            rec.maps(
                &self.domain,
                tick,
                &|i| team_coverage.coverage(i),
                // A robot whose state did not come (a dead one) is recorded with no memory.
                &|r| match taken.merged[r].is_empty() {
                    true => vec![0.0; cells],
                    false => taken.merged[r].clone(),
                },
                &here,
                &objectives,
            );
        }
        self.previous = Some((here, error));
    }

    /// The run as seen so far, handed to the checkpoint about every [`CHECKPOINT_EVERY`]
    /// (by a standby only once the referee is gone).
    fn checkpoint(&mut self, swarm: &Swarm, tick: u64) {
        let Some(save) = self.checkpoint else {
            return;
        };
        if self
            .checkpointed
            .is_some_and(|at| at.elapsed() < CHECKPOINT_EVERY)
        {
            return;
        }
        self.checkpointed = Some(Instant::now());
        if self.role == Role::Standby && !self.referee_node.gone(swarm) {
            return;
        }
        let seed = self.scenario.team.seed;
        let mut so_far = self.agg.snapshot(&self.domain, self.scenario, seed);
        so_far.summary.ended = Ending::RefereeLost;
        // A checkpoint that cannot be written (a full disk) leaves the last one; the
        // referee goes on judging, and its final write says what failed.
        match save(&so_far) {
            Ok(()) => self.checkpoint_failed = false,
            Err(e) if !self.checkpoint_failed => {
                self.checkpoint_failed = true;
                tracing::warn!(
                    tick,
                    "cannot write the checkpoint of tick {tick} ({e:#}); the run goes \
                     on, the last checkpoint stays"
                );
            }
            Err(_) => {}
        }
    }

    /// What was seen: to the world's `OVER` (`ending` `None`), or until the run ended
    /// before it (`ending` says why).
    fn finish(self, ending: Option<Ending>) -> Observed {
        let seed = self.scenario.team.seed;
        let mut observed = self.agg.finish(&self.domain, self.scenario, seed);
        if let Some(ending) = ending {
            observed.summary.ended = ending;
        }
        observed.trace = self
            .recorder
            .and_then(|r| r.finish(observed.summary.t_complete));
        observed
    }
}

/// A robot's record of the previous tick from the state it published at this one.
fn robot_record_from(h: Option<&StateHeader>, position: [f64; 2]) -> RobotRecord {
    match h {
        Some(h) => RobotRecord {
            position,
            velocity: h.action,
            local: h.action_local,
            global: h.action_global,
            objective: (h.has_objective != 0).then_some(h.objective),
            cell: (h.has_objective != 0).then_some(h.objective_cell),
        },
        // A dead agent's robot stands still and acts no more.
        None => RobotRecord {
            position,
            velocity: [0.0; 2],
            local: [0.0; 2],
            global: [0.0; 2],
            objective: None,
            cell: None,
        },
    }
}
