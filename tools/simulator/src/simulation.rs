use coverage::{Action, Agent, Domain, TeamCoverage, TeamMeeting};
use nalgebra::Vector2;
use scenario::{Scenario, ScenarioError};
use std::sync::atomic::{AtomicBool, Ordering};
use world_physics::{World, WorldConfig, WorldError};

use outcome::{CoverageFigures, Recorder, RunSummary, Tally};
use scenario::Death;

mod recording;

/// Why a simulation could not start.
#[derive(Debug)]
pub enum SimError {
    Scenario(ScenarioError),
    World(WorldError),
    /// Stopped from outside (a signal) before the work was done.
    Interrupted,
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Scenario(e) => write!(f, "scenario: {e}"),
            SimError::World(e) => write!(f, "world: {e}"),
            SimError::Interrupted => write!(f, "interrupted before the runs were done"),
        }
    }
}

impl std::error::Error for SimError {}

/// What one tick did.
#[derive(Clone, Debug)]
pub struct TickReport {
    /// Ticks done so far.
    pub tick: u64,
    /// Simulated time after this tick.
    pub time: f64,
    /// `e_{D_x}` (4) after this tick: always with [`Simulation::report_error_every_tick`],
    /// otherwise only at ticks where it was needed.
    pub error: Option<f64>,
    /// Every robot's action of this tick.
    pub actions: Vec<Action>,
}

/// A whole team in one process.
pub struct Simulation {
    scenario: Scenario,
    seed: u64,
    domain: Domain,
    world: World,
    agents: Vec<Agent>,
    /// The meeting stage, holding the states of the last tick under `team.exchange =
    /// "next_tick"`.
    meeting: TeamMeeting,
    team: TeamCoverage,
    tick: u64,
    /// Path lengths, crossings, completion, deaths (the same tally as a swarm's monitor).
    tally: Tally,
    error_every_tick: bool,
    recorder: Option<Recorder>,
    /// Fault injection: which agents are alive, who is to die at which tick.
    alive: Vec<bool>,
    kills: Vec<Death>,
    /// Per agent, its objective selections and yields as its state of this tick says them
    /// (counted before it meets and acts): what a monitor last read of an agent that died.
    published: Vec<(u64, u64)>,
}

impl Simulation {
    /// Builds the world and the team of `scenario` with start positions from `seed` (or the
    /// scenario's fixed starts).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Simulation, SimError> {
        scenario.validate().map_err(SimError::Scenario)?;
        let starts = scenario.start_positions(seed).map_err(SimError::Scenario)?;
        let domain = scenario.build_domain();
        let world =
            World::new(&WorldConfig::of(scenario, starts.clone())).map_err(SimError::World)?;
        let team = starts.len();
        let mut tally = Tally::new(scenario);
        tally.moved(&world.positions());
        // Positions always come from the world (rapier stores them in f32), as they do for
        // agent processes.
        let agents = (0..team)
            .map(|i| {
                Agent::new(
                    &domain,
                    team,
                    i,
                    world.robot(i).position,
                    scenario.agent_params(i, &domain),
                )
            })
            .collect();
        Ok(Simulation {
            team: TeamCoverage::new(&domain),
            meeting: TeamMeeting::new(scenario.team.exchange),
            scenario: scenario.clone(),
            seed,
            domain,
            world,
            agents,
            tick: 0,
            tally,
            error_every_tick: false,
            recorder: None,
            alive: vec![true; team],
            kills: Vec::new(),
            published: vec![(0, 0); team],
        })
    }

    /// Fault injection: agent `kill.agent` dies at tick `kill.tick`, as `swarm run --kill`
    /// does it to a process: from that tick on its robot stands still, it neither acts nor
    /// shares maps, and the coverage it integrated until then still counts.
    pub fn with_kills(mut self, kills: &[Death]) -> Result<Simulation, SimError> {
        scenario::faults::check_kills(kills, self.agents.len()).map_err(|message| {
            SimError::Scenario(scenario::ScenarioError {
                field: "kill".into(),
                message,
            })
        })?;
        self.kills = kills.to_vec();
        self.kills.sort_by_key(|k| (k.tick, k.agent));
        self.kills.dedup_by_key(|k| k.agent);
        self.apply_kills(0);
        Ok(self)
    }

    /// Agents due to die at `tick` die now.
    fn apply_kills(&mut self, tick: u64) {
        for k in self.kills.iter().filter(|k| k.tick == tick) {
            self.alive[k.agent] = false;
        }
        self.tally.alive_at(tick, &self.alive);
    }

    /// Evaluate `e_{D_x}` at every tick (for a per-tick record), not only where a level
    /// may be crossed.
    pub fn report_error_every_tick(mut self) -> Simulation {
        self.error_every_tick = true;
        self
    }

    pub fn domain(&self) -> &Domain {
        &self.domain
    }
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }
    /// Per agent, whether it is alive (not killed by the fault plan).
    pub fn alive(&self) -> &[bool] {
        &self.alive
    }
    pub fn team_coverage(&self) -> &TeamCoverage {
        &self.team
    }
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Whether the completion criterion holds.
    pub fn is_complete(&self) -> bool {
        self.tally.completed_at().is_some()
    }

    /// Whether the run is over: complete, at the time cap, or with every agent dead (as a
    /// swarm's world stops then).
    pub fn is_over(&self) -> bool {
        self.tally.is_over()
    }

    /// One tick (see the crate documentation for its four phases).
    pub fn step(&mut self) -> TickReport {
        self.step_with(Simulation::meet)
    }

    /// One tick, top to bottom: the same four stages as a swarm's lock-step tick.
    fn step_with(&mut self, meet: fn(&mut Simulation)) -> TickReport {
        let dt = self.scenario.time.dt;
        for ((agent, alive), counts) in self.agents.iter().zip(&self.alive).zip(&mut self.published)
        {
            if *alive {
                *counts = (agent.selector().selections(), agent.selector().yields());
            }
        }
        self.record_maps();
        // 1. Meet: maps shared and the conflict rule applied, from the start of the tick.
        meet(self);
        // 2. Act: every live robot chooses its objective (22) and its action (5)-(11).
        let actions: Vec<Action> = self
            .agents
            .iter_mut()
            .zip(&self.alive)
            .map(|(a, alive)| {
                if *alive {
                    a.act(&self.domain)
                } else {
                    Action::still()
                }
            })
            .collect();
        self.tally.acted();
        self.record_robots(&actions);
        // 3. Move: the world integrates the commands, eq. (18), with contacts.
        let commands: Vec<Vector2<f64>> = actions.iter().map(|a| a.velocity).collect();
        self.world.step(&commands);
        self.tick += 1;
        // An agent killed at this tick dies before it integrates the way to it.
        self.apply_kills(self.tick);
        // 4. Cover: each live robot integrates (1) along its way; the team's coverage, the
        // error (4) and the run's tally follow.
        let label = self.tick;
        let samples = self.scenario.time.coverage_samples;
        let positions = self.world.positions();
        self.tally.moved(&positions);
        let mut changed = Vec::with_capacity(self.agents.len());
        for (i, ((agent, to), alive)) in self
            .agents
            .iter_mut()
            .zip(&positions)
            .zip(&self.alive)
            .enumerate()
        {
            if *alive {
                changed.push((i, agent.advance(&self.domain, *to, dt, samples, label)));
            }
        }
        for (i, written) in &changed {
            let agents = &self.agents;
            self.team
                .update(&self.domain, *i, |j| agents[j].memory().own(), written);
        }
        // The exact error is needed when it is reported, or when it may have crossed a
        // level of interest; otherwise its lower bound shows that it has not.
        let bound = self.team.error_lower_bound();
        let error = (self.error_every_tick || self.tally.needs_error(bound))
            .then(|| self.team.error(&self.domain));
        self.tally.covered(self.tick, error, self.team.noncovered());
        TickReport {
            tick: self.tick,
            time: self.tally.time(self.tick),
            error,
            actions,
        }
    }

    /// Phase 1: every live robot meets the live peers in range ([`TeamMeeting::meet`]).
    fn meet(&mut self) {
        self.meeting
            .meet(&self.domain, &mut self.agents, &self.alive);
    }

    /// Runs to completion or the time cap; `observe` sees every tick.
    pub fn run(&mut self, observe: impl FnMut(&TickReport)) -> RunSummary {
        let never = AtomicBool::new(false);
        self.run_unless(&never, observe)
            .expect("a flag never set stops nothing")
    }

    /// [`Simulation::run`], given up (`None`) at the first tick that finds `stop` set.
    pub fn run_unless(
        &mut self,
        stop: &AtomicBool,
        mut observe: impl FnMut(&TickReport),
    ) -> Option<RunSummary> {
        while !self.is_over() {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let report = self.step();
            observe(&report);
        }
        Some(self.summary())
    }

    /// The run's summary so far.
    pub fn summary(&mut self) -> RunSummary {
        self.tally.summary(
            self.seed,
            self.scenario.strategy.kind,
            self.team.error(&self.domain),
            CoverageFigures::of(&self.scenario, &self.domain, &self.team),
            self.counts().map(|c| c.0).sum(),
            self.counts().map(|c| c.1).sum(),
        )
    }

    /// Per agent, its selections and yields as the team's monitor knows them: a live
    /// agent's now, a dead one's as its last state said (a swarm's agent killed at tick
    /// `k` last published at `k - 1`, before its last act).
    fn counts(&self) -> impl Iterator<Item = (u64, u64)> + '_ {
        self.agents
            .iter()
            .zip(&self.alive)
            .zip(&self.published)
            .map(|((agent, alive), published)| match alive {
                true => (agent.selector().selections(), agent.selector().yields()),
                false => *published,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coverage::{CoverageMap, HeldMaps, PeerState, StrategyKind};

    fn scenario() -> Scenario {
        Scenario::default()
    }

    /// The reference meeting: every robot runs `Agent::meet` on a full copy of every
    /// robot's state and collection, as an agent process does with the states it reads.
    /// Dead robots neither read nor are read.
    fn meet_with_snapshots(sim: &mut Simulation) {
        let alive = sim.alive.clone();
        let peers: Vec<PeerState> = sim
            .agents
            .iter()
            .filter(|a| alive[a.id()])
            .map(Agent::peer_state)
            .collect();
        let copies: Vec<Vec<CoverageMap>> = sim
            .agents
            .iter()
            .map(|a| a.memory().maps().to_vec())
            .collect();
        let maps = HeldMaps(
            copies
                .iter()
                .zip(&alive)
                .map(|(c, alive)| alive.then_some(c.as_slice()))
                .collect(),
        );
        for agent in sim.agents.iter_mut().filter(|a| alive[a.id()]) {
            agent.meet(&sim.domain, &peers, &maps);
        }
    }

    #[test]
    fn meeting_without_snapshots_equals_meeting_with_them() {
        let kills = [
            Death {
                agent: 2,
                tick: 300,
            },
            Death {
                agent: 5,
                tick: 700,
            },
        ];
        for (seed, robots, kills) in [(11, 4, &[][..]), (5, 8, &[][..]), (3, 8, &kills[..])] {
            let mut s = scenario();
            s.team.robots = robots;
            s.team.comm_radius = 35.0;
            let mut fast = Simulation::new(&s, seed)
                .unwrap()
                .with_kills(kills)
                .unwrap();
            let mut reference = Simulation::new(&s, seed)
                .unwrap()
                .with_kills(kills)
                .unwrap();
            for _ in 0..1500 {
                fast.step();
                reference.step_with(meet_with_snapshots);
                for (a, b) in fast.agents.iter().zip(&reference.agents) {
                    assert_eq!(a.position(), b.position());
                    assert_eq!(a.memory().maps(), b.memory().maps());
                    assert_eq!(a.selector(), b.selector());
                }
            }
            assert!(
                fast.summary().conflicts > 0,
                "the run exercised the conflict rule"
            );
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_run_and_another_seed_another() {
        let s = scenario();
        let a = Simulation::new(&s, 5).unwrap().run(|_| {});
        let b = Simulation::new(&s, 5).unwrap().run(|_| {});
        let c = Simulation::new(&s, 6).unwrap().run(|_| {});
        assert_eq!(a, b);
        assert_ne!(a.path_total, c.path_total);
    }

    /// Proposition 2.1 and its proof, eqs. (12)-(17): `0 <= e_Dx <= 1`, it never increases,
    /// and the team completes coverage.
    #[test]
    fn the_domain_error_never_increases_and_reaches_zero() {
        for strategy in StrategyKind::ALL {
            let mut s = scenario();
            s.strategy.kind = strategy;
            let mut sim = Simulation::new(&s, 2).unwrap().report_error_every_tick();
            let mut last = 1.0;
            let summary = sim.run(|tick| {
                let e = tick.error.unwrap();
                assert!((0.0..=1.0).contains(&e));
                assert!(
                    e <= last,
                    "e_Dx rose from {last} to {e} at tick {}",
                    tick.tick
                );
                last = e;
            });
            assert!(summary.completed, "{strategy}: {summary:?}");
            assert_eq!(summary.final_error, 0.0);
            assert_eq!(sim.team_coverage().noncovered(), 0);
            let (t1, t2, t3) = (
                summary.t_e1e2.unwrap(),
                summary.t_e1e3.unwrap(),
                summary.t_complete.unwrap(),
            );
            assert!(t1 <= t2 && t2 <= t3);
        }
    }

    #[test]
    fn skipping_error_evaluations_finds_the_same_crossing_times() {
        let s = scenario();
        let lazy = Simulation::new(&s, 9).unwrap().run(|_| {});
        let eager = Simulation::new(&s, 9)
            .unwrap()
            .report_error_every_tick()
            .run(|_| {});
        assert_eq!(lazy, eager);
    }

    #[test]
    fn a_single_robot_covers_alone() {
        let mut s = scenario();
        s.team.robots = 1;
        s.domain.size = [40.0, 40.0];
        let summary = Simulation::new(&s, 1).unwrap().run(|_| {});
        assert!(summary.completed);
        assert_eq!(summary.conflicts, 0);
    }

    /// Rooms and walls (free space, line of sight, geodesic distances), and the readings
    /// options of the Fig. 7 study, change nothing in the paper's open square: these
    /// summaries were recorded from the build before the core knew walls (`swarm simulate
    /// --seed S --strategy K`, commit fbefdb0, whose default was the reading
    /// `before-study`) and must stay equal to the last digit. Re-recorded once, when the
    /// physics changed: rapier's contact recycling was turned off (`World`'s clear ticks
    /// need a tick's physics to depend on its start alone); the build before that change,
    /// eb53f71, still gave fbefdb0's values, and three of the four moved in the last digits
    /// (hierarchical seed 1: 888.2 -> 888.0).
    #[test]
    fn the_open_square_gives_the_results_recorded_before_walls_to_the_last_digit() {
        let recorded = [
            (
                StrategyKind::Hierarchical,
                1,
                888.0,
                1974.3268067882134,
                4440,
                1076,
                329,
            ),
            (
                StrategyKind::Hierarchical,
                2,
                851.2,
                1738.5680592485578,
                4256,
                130,
                13,
            ),
            (
                StrategyKind::Nearest,
                1,
                921.8000000000001,
                2258.326928728498,
                4609,
                128,
                88,
            ),
            (
                StrategyKind::Nearest,
                3,
                964.2,
                2310.8418427484066,
                4821,
                429,
                387,
            ),
        ];
        for (kind, seed, t, path, ticks, selections, conflicts) in recorded {
            let mut s = scenario();
            s.coverage.lack_source = coverage::LackSource::Memory.into();
            s.strategy.r_max = None;
            s.strategy.nearest.target = coverage::NearestTarget::Cell;
            s.strategy.kind = kind;
            let r = Simulation::new(&s, seed).unwrap().run(|_| {});
            assert_eq!(
                (
                    r.t_complete,
                    r.path_total,
                    r.ticks,
                    r.selections,
                    r.conflicts
                ),
                (Some(t), path, ticks, selections, conflicts),
                "{kind}, seed {seed}"
            );
        }
    }

    /// In the maze, seed 197 once left four robots in a room swapping two cells they
    /// could not see (an L-shaped piece's centroid fell in the room, behind a wall) until
    /// the time cap; the objective now moves into the piece. With the nearest baseline,
    /// seed 12 held a robot against the corner (79, 80) of a wall's end for 16,000 ticks:
    /// its heading's segment cleared the wall by half its radius, so its disc rubbed the
    /// corner; headings now keep the whole disc clear where they can.
    #[test]
    fn the_maze_completes_where_robots_once_sat_swapping_cells_behind_a_wall() {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/maze.toml");
        let s = Scenario::load(Some(std::path::Path::new(file))).unwrap();
        for (kind, seed, within) in [
            (StrategyKind::Hierarchical, 197, 1500.0),
            (StrategyKind::Nearest, 165, 1500.0),
            (StrategyKind::Nearest, 12, 2000.0),
        ] {
            let mut s = s.clone();
            s.strategy.kind = kind;
            let r = Simulation::new(&s, seed).unwrap().run(|_| {});
            assert!(r.completed, "{kind}, seed {seed}: {r:?}");
            assert!(r.t_complete.unwrap() < within, "{kind}: {:?}", r.t_complete);
        }
    }

    /// In the benchmark's `maze-32-32-2` (corridors 6 m wide), seed 180 of the paper's
    /// strategy once held two pairs of robots face to face in corridors, each pushing
    /// against the other, from t = 2000 to the time cap (e_Dx 0.066, 500 cells not
    /// covered in their maps); held robots now step to their right (`coverage::jam`).
    #[test]
    fn robots_head_on_in_a_corridor_step_aside_and_the_run_completes() {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/maps/maze-32-32-2.toml"
        );
        let s = Scenario::load(Some(std::path::Path::new(file))).unwrap();
        let r = Simulation::new(&s, 180).unwrap().run(|_| {});
        assert!(r.completed, "{r:?}");
        assert!(r.t_complete.unwrap() < 2000.0, "{:?}", r.t_complete);
    }

    /// The sweep strategy completes the paper's square far sooner than the paper's
    /// strategy, from the same starts, and with less path; also with a robot dead half way
    /// through its share (the others take it over) and in every shipped scenario among
    /// walls.
    #[test]
    fn the_sweep_completes_sooner_than_the_papers_strategy_its_dead_robots_share_included() {
        let sweep_with = |s: &Scenario, seed: u64, kills: &[Death]| {
            let mut s = s.clone();
            s.strategy.kind = StrategyKind::Sweep;
            let mut sim = Simulation::new(&s, seed)
                .unwrap()
                .with_kills(kills)
                .unwrap();
            sim.run(|_| {})
        };
        let sweep = |s: &Scenario, seed: u64| sweep_with(s, seed, &[]);
        for seed in [1, 2] {
            let paper = Simulation::new(&scenario(), seed).unwrap().run(|_| {});
            let r = sweep(&scenario(), seed);
            assert!(r.completed, "seed {seed}: {r:?}");
            let (t, t_paper) = (r.t_complete.unwrap(), paper.t_complete.unwrap());
            assert!(t < 0.7 * t_paper, "seed {seed}: {t} against {t_paper}");
            assert!(r.path_total < paper.path_total, "seed {seed}");
            assert!(r.t_over_lower_bound.unwrap() < 2.0, "seed {seed}: {r:?}");
            assert!(r.over_coverage < paper.over_coverage, "seed {seed}");
        }
        let r = sweep_with(
            &scenario(),
            3,
            &[Death {
                agent: 1,
                tick: 800,
            }],
        );
        assert!(r.completed && !r.agents[1].alive, "{r:?}");
        let scenarios = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
        for name in ["two_rooms", "office", "maze"] {
            let file = std::path::Path::new(scenarios).join(format!("{name}.toml"));
            let s = Scenario::load(Some(&file)).unwrap();
            let r = sweep(&s, 4);
            assert!(r.completed, "{name}: {r:?}");
        }
    }

    #[test]
    fn robots_never_enter_walls() {
        let mut s = scenario();
        s.walls.push(scenario::Box2 {
            min: [30.0, 0.0],
            max: [32.0, 70.0],
        });
        s.walls.push(scenario::Box2 {
            min: [60.0, 30.0],
            max: [62.0, 100.0],
        });
        s.time.max_time = 600.0;
        // The reading of this project's first walls (it presses robots against both).
        s.coverage.lack_source = coverage::LackSource::Memory.into();
        s.strategy.r_max = None;
        let mut sim = Simulation::new(&s, 4).unwrap();
        let walls = s.wall_boxes();
        let mut touched = 0;
        while !sim.is_over() {
            sim.step();
            for a in sim.agents() {
                let p = a.position();
                for wall in &walls {
                    let d = wall.distance(p);
                    assert!(
                        d > s.team.radius - 0.05,
                        "robot {} at {p:?} is in a wall",
                        a.id()
                    );
                    touched += usize::from(d < s.team.radius + 0.05);
                }
                assert!(p.x > 0.4 && p.y > 0.4 && p.x < 99.6 && p.y < 99.6);
            }
        }
        assert!(touched > 0, "robots did press against the walls");
    }
}
