//! `swarm monitor`: attaches to a running swarm and aggregates the true team coverage from
//! the agents' own maps, as they publish them, into the domain error `e_Dx` (4), live. The
//! referee monitor (the one `swarm run` starts) also takes part in the lock step: the world
//! waits for its verdict every tick and stops the run at completion.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use coverage::{CellSet, CoverageMap, Domain, TeamCoverage};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector2;
use outcome::trace::RobotRecord;
use outcome::{Ending, RecordOptions, Recorder, RunSummary, Tally, Trace};
use protocol::delta::{self, Delta};
use protocol::messages::{
    Admission, MONITOR, REFEREE_NODES, STANDBY, Standing, check_clock, check_clock_form,
    check_state, scenario_standing,
};
use protocol::services::Hello;
use protocol::{ClockHeader, Phase, Report, StateHeader, Swarm, SwarmId, report};
use scenario::Scenario;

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

/// What a monitor saw of a run.
pub struct Observed {
    pub summary: RunSummary,
    /// The recorded trace, when recording.
    pub trace: Option<Trace>,
    /// Lock-step ticks per second, from the first tick seen to the end (no start-up).
    pub ticks_per_second: f64,
    pub errors: Vec<(f64, f64)>,
    pub alive: Vec<bool>,
    pub dropped: u64,
    /// The first tick seen: above 0, the monitor attached late and its figures (path,
    /// times, ticks, the error curve) cover the run from there on only.
    pub first_tick: u64,
    /// A standby referee's: the referee it stood by for was gone at the end (it then
    /// writes the outputs).
    pub promoted: bool,
    /// The monitor's node, kept until its outputs are written: a standby takes the
    /// referee's node going away for its end (with 256 agents a referee's last write was
    /// seen as its death, and both wrote). Dropped after the node, the swarm's cleanup.
    pub attachment: Option<Attachment>,
}

/// A monitor's node in its swarm and the swarm's cleanup if it is the last one out, in the
/// order they go.
pub struct Attachment {
    _swarm: Swarm,
    _cleanup: protocol::LastOneOut,
}

/// What a monitor is to its swarm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Follows the run; the world does not wait for it.
    Follower,
    /// The referee: the world waits for its verdict every tick.
    Referee,
    /// The referee's standby: gives the same verdicts, and carries the run on if the
    /// referee dies.
    Standby,
}

impl Role {
    /// Its node's name and the robot id its reports go under.
    fn identity(self) -> (String, u32) {
        match self {
            Role::Follower => (format!("monitor-{}", std::process::id()), MONITOR),
            Role::Referee => (REFEREE_NODES[0].to_string(), MONITOR),
            Role::Standby => (REFEREE_NODES[1].to_string(), STANDBY),
        }
    }
}

/// What a monitor hands the run as seen so far to (to write it).
pub type Checkpoint<'a> = &'a dyn Fn(&Observed) -> Result<()>;

/// How a monitor follows its swarm (see [`monitor`]).
pub struct Following<'a> {
    pub role: Role,
    /// Show a progress bar.
    pub progress: bool,
    pub record: Option<RecordOptions>,
    pub checkpoint: Option<Checkpoint<'a>>,
    /// How long a world not seen yet may take to appear.
    pub world_wait: Duration,
}

/// How long a standby waits at the end for the referee to write its outputs and end.
const STANDBY_PATIENCE: Duration = Duration::from_secs(10);

/// How often a monitor with a checkpoint writes the run as seen so far.
const CHECKPOINT_EVERY: Duration = Duration::from_secs(1);

/// Follows swarm `id` to its end, in role `how.role`, and returns what it saw (`seed` only
/// labels the summary). With `how.checkpoint`, the run as seen so far is handed to it
/// about every [`CHECKPOINT_EVERY`] (`ended`: `referee_lost`, which is what it is if this
/// monitor dies before the end); a standby checkpoints only once the referee is gone. A
/// world that has not appeared within `how.world_wait` is an error (no swarm is running).
pub fn monitor(id: &SwarmId, scenario: &Scenario, seed: u64, how: Following) -> Result<Observed> {
    let Following {
        role,
        progress,
        record,
        checkpoint,
        world_wait,
    } = how;
    let domain = scenario.build_domain();
    let team = scenario.team.robots;
    let tiles = domain.grid().tile_count();
    let referee = role != Role::Follower;
    let (name, me) = role.identity();
    let cleanup = protocol::LastOneOut(id.clone());
    let swarm = Swarm::join(id, &name, team, tiles)?;
    let clock = swarm.clock_subscriber()?;
    // Every robot's states (the referee sums every own map; a follower draws them all).
    let mut inbox = protocol::StateInbox::new(team);
    inbox.follow(&swarm, |_, _| true)?;
    let listener = swarm.to_monitors_listener()?;
    // Every monitor may ask for whole collections (`SYNC`); only the referee says hello and
    // gives verdicts.
    let reporter = {
        let publisher = swarm.report_publisher()?;
        let notifier = swarm.to_world_notifier()?;
        move |report: Report| -> Result<()> {
            publisher
                .send_copy(report)
                .map_err(|e| anyhow!("reporting to the world: {e:?}"))?;
            notifier
                .notify()
                .map_err(|e| anyhow!("waking the world: {e:?}"))?;
            Ok(())
        }
    };

    let bar = if progress {
        ProgressBar::new(scenario.max_ticks())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} tick {pos}/{len} {msg}")
            .expect("a valid template"),
    );
    let mut agg = Aggregate::new(&domain, scenario);
    let mut recorder = record.map(|o| Recorder::new(scenario, seed, o));
    let mut previous: Option<(Vec<[f64; 2]>, f64)> = None;
    let (joined, mut heard) = (Instant::now(), Instant::now());
    let mut hello = Hello::default();
    let mut clock_seen = false;
    let mut admission = Admission::default();
    // The world, and for a standby the referee: watched, not looked up in a listing of
    // every node each time (protocol::NodeWatch).
    let (mut world, mut referee_node) = (
        protocol::NodeWatch::new("world"),
        protocol::NodeWatch::new(REFEREE_NODES[0]),
    );
    // The first tick is checkpointed at once.
    let mut checkpointed: Option<Instant> = None;
    let mut checkpoint_failed = false;
    loop {
        // A report sent before the world subscribed is lost: say hello until it answers.
        if referee && !clock_seen && hello.due() {
            reporter(Report::hello(me, scenario.digest()))?;
        }
        swarm.wait(
            &listener,
            Hello::wait(clock_seen, Duration::from_millis(100)),
        )?;
        let mut any = false;
        while let Some(sample) = clock
            .receive()
            .map_err(|e| anyhow!("reading the clock: {e:?}"))?
        {
            any = true;
            let h = *sample.user_header();
            let Ok(phase) = check_clock_form(&h, sample.payload()) else {
                agg.dropped += 1;
                continue;
            };
            let standing = scenario_standing(&h, scenario.digest(), id.as_str())
                .unwrap_or_else(|| referee_standing(&h, role, id));
            if !admission
                .note_phase(standing, phase)
                .map_err(anyhow::Error::msg)?
            {
                agg.dropped += 1;
                continue;
            }
            if check_clock(&h, sample.payload(), team).is_err() {
                agg.dropped += 1;
                continue;
            }
            clock_seen = true;
            agg.first_tick
                .get_or_insert_with(|| (h.tick, Instant::now()));
            match phase {
                Phase::Over => {
                    bar.finish_and_clear();
                    let mut observed = agg.finish(&domain, scenario, seed);
                    observed.trace = recorder.map(|r| r.finish(observed.summary.t_complete));
                    if role == Role::Standby {
                        // The referee writes its outputs and ends: give it a while to.
                        let until = Instant::now() + STANDBY_PATIENCE;
                        while !referee_node.gone(&swarm) && Instant::now() < until {
                            std::thread::sleep(Duration::from_millis(20));
                        }
                        observed.promoted = referee_node.gone(&swarm);
                    }
                    observed.attachment = Some(Attachment {
                        _swarm: swarm,
                        _cleanup: cleanup,
                    });
                    return Ok(observed);
                }
                Phase::States => {
                    let poses: Vec<Vector2<f64>> = sample
                        .payload()
                        .iter()
                        .map(|p| Vector2::new(p.x, p.y))
                        .collect();
                    let alive: Vec<bool> = sample.payload().iter().map(|p| p.alive != 0).collect();
                    agg.observe_alive(h.tick, &alive);
                    let wants_maps = recorder.as_ref().is_some_and(|r| r.wants_maps(h.tick));
                    let mut headers: Vec<Option<StateHeader>> = vec![None; team];
                    let mut merged: Vec<Vec<f32>> = vec![Vec::new(); team];
                    // Under the next-tick exchange the agents may be at the next tick
                    // already: their samples of it are held for its STATES.
                    let drained = inbox.drain_for(h.tick, true, tiles)?;
                    agg.dropped += drained.refused;
                    for (owner, s) in drained.samples {
                        let sh = *s.user_header();
                        if check_state(&sh, s.payload().len(), team, tiles).is_err()
                            || sh.tick != h.tick
                            || sh.robot as usize != owner
                        {
                            agg.dropped +=
                                u64::from(sh.tick != h.tick || sh.robot as usize != owner);
                            continue;
                        }
                        let r = sh.robot as usize;
                        let Ok(d) = Delta::parse(s.payload(), team, tiles, h.tick) else {
                            agg.dropped += 1;
                            continue;
                        };
                        agg.take_state(&domain, r, &d, sh.selections, sh.yields);
                        if wants_maps {
                            match delta::whole_collection(&d, domain.grid()) {
                                Ok(maps) => {
                                    merged[r] = coverage::map_memory::acted_on_row_major(
                                        domain.grid(),
                                        &maps,
                                        scenario.coverage.lack_source.objective,
                                        r,
                                    )
                                }
                                Err(e) => bail!(
                                    "agent {r}'s state of tick {} lacks maps to record: {e}",
                                    h.tick
                                ),
                            }
                        }
                        headers[r] = Some(sh);
                    }
                    // Whole collections when maps are recorded next, or to catch up. Asked
                    // two ticks ahead too: under the next-tick exchange the world may have
                    // sent the next tick's poses before this request reaches it.
                    let wants = |k: u64| recorder.as_ref().is_some_and(|r| r.wants_maps(k));
                    if wants(h.tick + 1) || std::mem::take(&mut agg.behind) {
                        reporter(Report::new(me, report::SYNC, h.tick + 1))?;
                    }
                    if wants(h.tick + 2) {
                        reporter(Report::new(me, report::SYNC, h.tick + 2))?;
                    }
                    let (error, complete) = agg.tick(&domain, h.tick, &poses);
                    if let Some(rec) = recorder.as_mut() {
                        let here: Vec<[f64; 2]> = poses.iter().map(|p| [p.x, p.y]).collect();
                        // The robots of the previous tick: this tick's states carry their actions.
                        if let Some((positions, e)) = &previous {
                            let records = (0..team)
                                .map(|r| robot_record_from(headers[r].as_ref(), positions[r]))
                                .collect();
                            rec.robots(h.tick - 1, *e, records);
                        }
                        // The simulator records no maps at the tick the run ends.
                        let over = complete || h.tick >= scenario.max_ticks();
                        if wants_maps && !over {
                            let objectives: Vec<Option<[f64; 2]>> = headers
                                .iter()
                                .map(|h| h.filter(|h| h.has_objective != 0).map(|h| h.objective))
                                .collect();
                            let team_coverage = &agg.team;
                            rec.maps(
                                &domain,
                                h.tick,
                                &|i| team_coverage.coverage(i),
                                &|r| merged[r].clone(),
                                &here,
                                &objectives,
                            );
                        }
                        previous = Some((here, error));
                    }
                    if let Some(save) = checkpoint
                        && checkpointed.is_none_or(|at| at.elapsed() >= CHECKPOINT_EVERY)
                    {
                        checkpointed = Some(Instant::now());
                        if role != Role::Standby || referee_node.gone(&swarm) {
                            let mut so_far = agg.snapshot(&domain, scenario, seed);
                            so_far.summary.ended = Ending::RefereeLost;
                            // A checkpoint that cannot be written (a full disk) leaves
                            // the last one; the referee goes on judging, and its final
                            // write says what failed.
                            match save(&so_far) {
                                Ok(()) => checkpoint_failed = false,
                                Err(e) if !checkpoint_failed => {
                                    checkpoint_failed = true;
                                    eprintln!(
                                        "swarm: cannot write the checkpoint of tick {} ({e:#}); \
                                         the run goes on, the last checkpoint stays",
                                        h.tick
                                    );
                                }
                                Err(_) => {}
                            }
                        }
                    }
                    if referee {
                        reporter(Report::verdict(me, h.tick, error, complete))?;
                    }
                    if h.tick % 50 == 0 {
                        bar.set_position(h.tick);
                        let live = agg.tally.alive().iter().filter(|a| **a).count();
                        bar.set_message(format!("e_Dx {error:.5}, {live}/{team} agents alive"));
                    }
                }
                Phase::Poses { .. } | Phase::Kill { .. } => {}
            }
        }
        if any {
            heard = Instant::now();
        } else if heard.elapsed() > Duration::from_secs(1) {
            // A world not seen yet may still be starting, for `world_wait`.
            let starting = !clock_seen && joined.elapsed() < world_wait;
            if !starting && world.gone(&swarm) {
                if !clock_seen && world.watching() {
                    bail!(
                        "the world process of swarm {} ended before it started the run (a \
                         world waits a while for its launcher, agents and referees, then \
                         ends: its own message says which it lacked)",
                        id.as_str()
                    );
                }
                if !clock_seen {
                    bail!(
                        "no world process of swarm {} is running (nothing heard from one within \
                         {:.1} s): start the swarm first (swarm run, or world --swarm {})",
                        id.as_str(),
                        world_wait.as_secs_f64().max(1.0),
                        id.as_str()
                    );
                }
                // What was seen until then is the run's record: written, and said.
                bar.finish_and_clear();
                let attachment = Attachment {
                    _swarm: swarm,
                    _cleanup: cleanup,
                };
                let seen = (agg, recorder, attachment);
                return Ok(ended_early(
                    seen,
                    &domain,
                    scenario,
                    seed,
                    Ending::WorldDied,
                ));
            }
            heard = Instant::now();
        }
        if swarm.termination_requested() {
            if !clock_seen {
                bail!("terminated by signal");
            }
            // Asked to end (its launcher died, or a user's signal): what was seen until now
            // is the run's record, ended by the interruption.
            bar.finish_and_clear();
            let attachment = Attachment {
                _swarm: swarm,
                _cleanup: cleanup,
            };
            let seen = (agg, recorder, attachment);
            return Ok(ended_early(
                seen,
                &domain,
                scenario,
                seed,
                Ending::Interrupted,
            ));
        }
    }
}

/// What a clock says of a monitor in `role` of swarm `id`: a follower takes no part, so is
/// always taken; a referee is taken once the clock names its process in its part, and
/// refused if it names another.
fn referee_standing(h: &ClockHeader, role: Role, id: &SwarmId) -> Standing {
    let k = match role {
        Role::Follower => return Standing::Taken,
        Role::Referee => 0,
        Role::Standby => 1,
    };
    match h.referee_pids[k] {
        0 => Standing::Unnamed,
        p if p == std::process::id() => Standing::Taken,
        p => Standing::Refused(format!(
            "swarm {} has its {} already (pid {p}): this one was refused (`swarm monitor` \
             without --referee follows a run without taking part)",
            id.as_str(),
            if role == Role::Standby {
                "standby referee"
            } else {
                "referee"
            }
        )),
    }
}

/// The run as a monitor saw it until it ended before the world's `OVER` (`ending` says
/// why): the summary until then and the trace so far.
fn ended_early(
    (agg, recorder, attachment): (Aggregate, Option<Recorder>, Attachment),
    domain: &Domain,
    scenario: &Scenario,
    seed: u64,
    ending: Ending,
) -> Observed {
    let mut observed = agg.finish(domain, scenario, seed);
    observed.summary.ended = ending;
    observed.trace = recorder.map(|r| r.finish(observed.summary.t_complete));
    observed.attachment = Some(attachment);
    observed
}

/// The team's coverage and the run's tally, tick by tick, as the simulator keeps them.
struct Aggregate {
    own: Vec<CoverageMap>,
    team: TeamCoverage,
    tally: Tally,
    /// Whether a tick was seen: the agents acted at it, since another followed.
    seen: bool,
    selections: Vec<u64>,
    yields: Vec<u64>,
    errors: Vec<(f64, f64)>,
    dropped: u64,
    /// A delta did not reach back to a copy of an own map: whole collections are needed.
    behind: bool,
    first_tick: Option<(u64, Instant)>,
}

impl Aggregate {
    fn new(domain: &Domain, scenario: &Scenario) -> Aggregate {
        let team = scenario.team.robots;
        Aggregate {
            own: vec![CoverageMap::new(domain.grid()); team],
            team: TeamCoverage::new(domain),
            tally: Tally::new(scenario),
            seen: false,
            selections: vec![0; team],
            yields: vec![0; team],
            errors: Vec::new(),
            dropped: 0,
            behind: false,
            first_tick: None,
        }
    }

    /// The world's alive flags at `tick`. The agents alive at the tick before acted then
    /// (a tick followed it; at the last tick of a run nobody acts).
    fn observe_alive(&mut self, tick: u64, alive: &[bool]) {
        if std::mem::replace(&mut self.seen, true) {
            self.tally.acted();
        }
        self.tally.alive_at(tick, alive);
    }

    fn take_state(
        &mut self,
        domain: &Domain,
        robot: usize,
        delta: &Delta<'_>,
        sel: u64,
        yields: u64,
    ) {
        match delta::own_map_into(&mut self.own[robot], delta, robot) {
            Ok(changed) => {
                let changed = CellSet::whole_tiles(domain.grid(), changed);
                let own = &self.own;
                self.team.update(domain, robot, |j| &own[j], &changed);
                self.selections[robot] = sel;
                self.yields[robot] = yields;
            }
            Err(protocol::Invalid::Gap { .. }) => self.behind = true,
            Err(_) => self.dropped += 1,
        }
    }

    /// The end of tick `tick`: path lengths, error, crossings, completion.
    fn tick(&mut self, domain: &Domain, tick: u64, poses: &[Vector2<f64>]) -> (f64, bool) {
        self.tally.moved(poses);
        let error = self.team.error(domain);
        if tick == 0 {
            return (error, false);
        }
        self.errors.push((self.tally.time(tick), error));
        let done = self
            .tally
            .covered(tick, Some(error), self.team.noncovered());
        (error, done)
    }

    /// What was seen until now.
    fn finish(mut self, domain: &Domain, scenario: &Scenario, seed: u64) -> Observed {
        let mut observed = self.summary_now(domain, scenario, seed);
        observed.errors = std::mem::take(&mut self.errors);
        observed
    }

    /// What was seen until now, the error rows left out (the caller sets them).
    fn summary_now(&mut self, domain: &Domain, scenario: &Scenario, seed: u64) -> Observed {
        let summary = self.tally.summary(
            seed,
            scenario.strategy.kind,
            self.team.error(domain),
            outcome::CoverageFigures::of(scenario, domain, &self.team),
            self.selections.iter().sum(),
            self.yields.iter().sum(),
        );
        let ticks = self.tally.ticks();
        let ticks_per_second = match self.first_tick {
            Some((first, at)) if ticks > first => {
                (ticks - first) as f64 / at.elapsed().as_secs_f64()
            }
            _ => 0.0,
        };
        Observed {
            summary,
            trace: None,
            ticks_per_second,
            errors: Vec::new(),
            alive: self.tally.alive().to_vec(),
            dropped: self.dropped,
            first_tick: self.first_tick.map_or(0, |(first, _)| first),
            promoted: false,
            attachment: None,
        }
    }

    /// What was seen until now, the error rows included.
    fn snapshot(&mut self, domain: &Domain, scenario: &Scenario, seed: u64) -> Observed {
        let mut observed = self.summary_now(domain, scenario, seed);
        observed.errors = self.errors.clone();
        observed
    }
}

/// A swarm's `summary.json`: the `simulate` contract plus the swarm's own keys.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SwarmSummary {
    #[serde(flatten)]
    pub run: RunSummary,
    pub wall_seconds: f64,
    pub lockstep_ticks_per_second: f64,
    pub swarm: String,
    pub agents_alive_at_end: Vec<bool>,
    pub invalid_messages_dropped: u64,
    /// The first tick the monitor saw, and whether that was after the run's start: a
    /// monitor attached late knows the run from there on only (its path, times and error
    /// curve are of that part; its error at the first ticks is 1 until it has the maps).
    #[serde(default)]
    pub first_tick: u64,
    #[serde(default)]
    pub partial: bool,
    pub scenario: Scenario,
}

impl SwarmSummary {
    /// Reads the `summary.json` a monitor wrote.
    pub fn read(path: &Path) -> Result<SwarmSummary> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))
    }
}

/// Writes `summary.json` ([`SwarmSummary`]) and `error.csv`, and the trace if recorded.
pub fn write_outputs(
    out: &Path,
    observed: &Observed,
    scenario: &Scenario,
    wall: f64,
    swarm: &SwarmId,
) -> Result<()> {
    let summary = SwarmSummary {
        run: observed.summary.clone(),
        wall_seconds: wall,
        lockstep_ticks_per_second: observed.ticks_per_second,
        swarm: swarm.as_str().to_string(),
        agents_alive_at_end: observed.alive.clone(),
        invalid_messages_dropped: observed.dropped,
        first_tick: observed.first_tick,
        partial: observed.first_tick > 0,
        scenario: scenario.clone(),
    };
    // summary.json last: a write that fails (a full disk) leaves the summary of the last
    // outputs written whole, whose error curve is there too.
    outcome::write_error_csv(&out.join("error.csv"), &observed.errors)?;
    if let Some(trace) = &observed.trace {
        trace.save(&out.join("trace.postcard"))?;
    }
    outcome::write_json(&out.join("summary.json"), &summary)?;
    Ok(())
}
